"""Exercises in a notebook, and the student release of an instructor's notebook.

The instructor's notebook holds each solution between two marker lines::

    def hand_opening(j3, j6):
        \"\"\"Finger opening in inches from the elbow and hand registers.\"\"\"
        ### BEGIN SOLUTION
        return (j6 - j3) / arm.GRIP_STEPS_PER_INCH
        ### END SOLUTION

and after it a check cell, ``with check.exercise("1.3", points=3) as ex: ...``.
The release replaces what is between the markers (markers included) with a
stub, clears every output and records the exercises in the notebook's metadata:

* inside a function: ``raise NotImplementedError("Exercise 1.3: write hand_opening")``,
  so the check cell reports "not done yet" and the notebook still runs;
* at the top level of a cell: each assigned name becomes ``name = ...`` with a
  comment (``...`` also reads "not done yet" in a check);
* in a Markdown cell: "*Your answer here.*".

Lines that only carry an nbval marker (``# NBVAL_IGNORE_OUTPUT``) are removed:
they are for CI, not for students.

>>> import nbformat
>>> nb = nbformat.v4.new_notebook(cells=[
...     nbformat.v4.new_code_cell("def double(x):\\n    ### BEGIN SOLUTION\\n"
...                               "    return 2 * x\\n    ### END SOLUTION"),
...     nbformat.v4.new_code_cell('with check.exercise("0.1", points=2) as ex:\\n    pass'),
... ])
>>> print(release_notebook(nb).cells[0].source)
def double(x):
    raise NotImplementedError("Exercise 0.1: write double")
>>> exercises(nb)
[{'id': '0.1', 'points': 2.0, 'title': None, 'cell': 1}]
"""

from __future__ import annotations

import ast
import copy
import re
from pathlib import Path

__all__ = ["BEGIN", "END", "METADATA_KEY", "exercises", "release_notebook", "release"]

BEGIN = "### BEGIN SOLUTION"
END = "### END SOLUTION"
#: Key of the notebook metadata the release writes: ``{"exercises": [...]}``.
METADATA_KEY = "tmlib_course"

_NBVAL_LINE = re.compile(r"^\s*#\s*NBVAL_\w+\s*$")
_EXERCISE_RE = re.compile(r"""exercise\(\s*["']([^"']+)["']\s*,\s*points\s*=\s*([0-9.]+)""")


def _python_source(source: str) -> str:
    """Cell source with IPython's ``%magic`` and ``!shell`` lines commented out."""
    return "\n".join(
        "#" + line if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines()
    )


def _calls_in(source: str) -> list[dict]:
    """The ``check.exercise(id, points=..., title=...)`` calls in one cell's source."""
    try:
        tree = ast.parse(_python_source(source))
    except SyntaxError:  # a student's broken cell: the call may still be readable
        return [
            {"id": m[1], "points": float(m[2]), "title": None}
            for m in _EXERCISE_RE.finditer(source)
        ]
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
        if name != "exercise" or not node.args or not isinstance(node.args[0], ast.Constant):
            continue
        kw = {k.arg: k.value.value for k in node.keywords if isinstance(k.value, ast.Constant)}
        points = node.args[1].value if len(node.args) > 1 else kw.get("points")
        if isinstance(node.args[0].value, str) and isinstance(points, int | float):
            title = kw["title"] if isinstance(kw.get("title"), str) else None
            at = (node.lineno, node.col_offset)
            found.append((at, {"id": node.args[0].value, "points": float(points), "title": title}))
    return [call for _, call in sorted(found, key=lambda f: f[0])]


def exercises(nb) -> list[dict]:
    """The exercises a notebook's check cells grade, in order: id, points, title, cell index.

    An exercise checked in two cells is listed once, at its first cell.
    """
    seen: dict[str, dict] = {}
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        for call in _calls_in(cell.source):
            seen.setdefault(call["id"], {**call, "cell": index})
    return list(seen.values())


def _next_exercise(nb, index: int, after_line: int) -> str | None:
    """Id of the first exercise checked after line ``after_line`` of cell ``index``."""
    first = "\n".join(nb.cells[index].source.splitlines()[after_line:])
    for source in [first] + [c.source for c in nb.cells[index + 1 :] if c.cell_type == "code"]:
        calls = _calls_in(source)
        if calls:
            return calls[0]["id"]
    return None


def _enclosing_def(lines: list[str], begin: int, indent: str) -> str | None:
    for line in reversed(lines[:begin]):
        m = re.match(r"^(\s*)(?:async\s+)?def\s+(\w+)\s*\(", line)
        if m and len(m[1]) < len(indent):
            return m[2]
    return None


def _assigned_names(solution: list[str]) -> list[str]:
    try:
        tree = ast.parse("\n".join(line.strip() for line in solution))
    except SyntaxError:
        return []
    names = []
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else []
        if isinstance(node, ast.AnnAssign):
            targets = [node.target]
        for t in targets:
            if isinstance(t, ast.Name) and t.id not in names:
                names.append(t.id)
    return names


def _stub(kind, lines, begin, end, exercise_id):
    """The lines that replace ``lines[begin:end + 1]`` (the markers included)."""
    label = f"Exercise {exercise_id}" if exercise_id else "Exercise"
    if kind == "markdown":
        return ["*Your answer here.*"]
    indent = re.match(r"^\s*", lines[begin])[0]
    function = _enclosing_def(lines, begin, indent)
    if function:
        return [f'{indent}raise NotImplementedError("{label}: write {function}")']
    names = _assigned_names(lines[begin + 1 : end])
    if names:
        return [f"{indent}{name} = ...  # {label}: your answer here" for name in names]
    return [f"{indent}...  # {label}: your code here"]


def _release_source(nb, index: int) -> str:
    cell = nb.cells[index]
    lines = cell.source.splitlines()
    out, begin = [], None
    for n, line in enumerate(lines):
        text = line.strip()
        if text == BEGIN:
            if begin is not None:
                raise ValueError(
                    f"cell {index}: {BEGIN!r} on line {n + 1} inside the solution "
                    f"begun on line {begin + 1}"
                )
            begin = n
        elif text == END:
            if begin is None:
                raise ValueError(f"cell {index}: {END!r} on line {n + 1} has no {BEGIN!r}")
            out += _stub(cell.cell_type, lines, begin, n, _next_exercise(nb, index, n))
            begin = None
        elif begin is None and not (cell.cell_type == "code" and _NBVAL_LINE.match(line)):
            out.append(line)
    if begin is not None:
        raise ValueError(f"cell {index}: {BEGIN!r} on line {begin + 1} has no {END!r}")
    return "\n".join(out)


def release_notebook(nb):
    """The student version of an instructor's notebook (a new notebook; ``nb`` is untouched).

    Raises ``ValueError`` naming the cell and line of an unbalanced marker.
    """
    student = copy.deepcopy(nb)
    for index, cell in enumerate(student.cells):
        cell.source = _release_source(nb, index)
        cell.metadata.pop("execution", None)
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
    student.metadata.pop("widgets", None)
    student.metadata[METADATA_KEY] = {
        "exercises": [{k: e[k] for k in ("id", "points", "title")} for e in exercises(nb)]
    }
    return student


def release(src, out_dir) -> list[Path]:
    """Release every notebook of directory ``src`` (or the one notebook ``src``) into ``out_dir``.

    Returns the paths written. Refuses to write over the source notebooks.
    """
    import nbformat

    src, out_dir = Path(src), Path(out_dir)
    if src.is_dir():
        sources = sorted(src.glob("*.ipynb"))
        if not sources:
            raise ValueError(f"no notebooks (*.ipynb) in {src}")
    elif src.suffix == ".ipynb" and src.is_file():
        sources = [src]
    else:
        raise ValueError(f"{src} is neither a directory of notebooks nor a notebook")
    if any((out_dir / s.name).resolve() == s.resolve() for s in sources):
        raise ValueError(
            f"the release would overwrite the instructor's notebooks in {src}: "
            f"choose another output directory than {out_dir}"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for path in sources:
        nb = nbformat.read(path, as_version=4)
        try:
            student = release_notebook(nb)
        except ValueError as e:
            raise ValueError(f"{path.name}: {e}") from None
        nbformat.validate(student)
        target = out_dir / path.name
        nbformat.write(student, target)
        written.append(target)
    return written
