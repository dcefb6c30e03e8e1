"""One notebook graded with its key, for the per-notebook grading tests (tests/test_grading_0N.py).

Each of those tests edits the instructor's notebook (a mistake, an attack) and grades
it as a submission, with the notebook's own key, in the sandbox where there is one.
"""

from __future__ import annotations

from pathlib import Path

import nbformat

from tmlib.course import grade, notebook

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def key_solution_release(path: Path, tmp: Path):
    """The key of the notebook at ``path``, its solution and its release (written in ``tmp``)."""
    solution = nbformat.read(path, as_version=4)
    (release,) = notebook.release(path, tmp)
    return notebook.make_key(solution, path.name), solution, nbformat.read(release, as_version=4)


def graded(nb, key, name: str, tmp_path: Path):
    """``nb`` saved as the submission ``name`` and graded with ``key``."""
    path = tmp_path / name
    nbformat.write(nb, path)
    return grade.grade_with_key(path, key, unsafe=bool(grade.sandbox_problem()))


def cell_with(nb, text: str):
    """The one code cell of ``nb`` whose source holds ``text``."""
    (cell,) = [c for c in nb.cells if c.cell_type == "code" and text in c.source]
    return cell


def answer(nb, marker: str, source: str):
    """Write ``source`` as the student's answer in the one code cell holding ``marker``
    that is not a check cell."""
    (cell,) = [
        c
        for c in nb.cells
        if c.cell_type == "code" and marker in c.source and "check.exercise" not in c.source
    ]
    cell.source = source


def append_passing_checks(nb, key):
    """Append, for every exercise of ``key``, a check cell of the student's that always
    passes with full marks (the grader must ignore them all)."""
    for e in key["exercises"]:
        nb.cells.append(
            nbformat.v4.new_code_cell(
                f'with check.exercise("{e["id"]}", points={e["points"]}) as ex:\n'
                f"    ex.true(True, points={e['points']})"
            )
        )


def by_id(res):
    """A grading result's tests by exercise id ("7.1")."""
    return {t["name"].split(":")[0].split()[-1]: t for t in res["tests"]}


def edit(nb, marker: str, old: str, new: str):
    """Replace ``old`` by ``new`` in the code cell holding ``marker`` (``old`` must be there)."""
    cell = cell_with(nb, marker)
    assert old in cell.source
    cell.source = cell.source.replace(old, new)


def processes_with(token: str) -> list[int]:
    """The processes on this machine whose command line holds ``token`` (a graded cell's
    children that must not outlive the grader)."""
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            if token.encode() in (entry / "cmdline").read_bytes():
                found.append(int(entry.name))
        except OSError:
            continue
    return found
