"""Notebook 01 through nbgrader's own pipeline: ``generate_assignment``, then ``autograde``.

The course folder is made here (its ``nbgrader_config.py`` too); the source
notebook is written by ``tmlib-course nbgrader`` from the instructor's. Two students
hand in: one the solution (full marks), one nbgrader's release untouched
(zero). nbgrader scores in the student's kernel: this path is for courses
already on nbgrader, not the trusted one (``tmlib-course grade --key``).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from tmlib.course import notebook

ROOT = Path(__file__).resolve().parents[1]
NB01 = ROOT / "notebooks" / "01_forward_kinematics.ipynb"
POINTS_01 = 18.0
ASSIGNMENT = "ps1"

CONFIG = """\
c = get_config()  # noqa: F821 (nbgrader's config loader defines it)
c.CourseDirectory.root = {root!r}
c.CourseDirectory.course_id = "teachmover"
c.Execute.timeout = 300  # seconds per cell, for a loaded machine
c.Execute.startup_timeout = 120
"""


def _path() -> str:
    """PATH with this interpreter's scripts first: nbgrader runs ``alembic`` from it."""
    return f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"


def _db(course: Path, mp) -> str:
    mp.setenv("PATH", _path())
    return f"sqlite:///{course / 'gradebook.db'}"


def _nbgrader(course: Path, *args: str) -> subprocess.CompletedProcess:
    run = subprocess.run(
        [sys.executable, "-m", "nbgrader", *args],
        cwd=course,
        capture_output=True,
        text=True,
        timeout=1200,
        env={**os.environ, "PATH": _path()},
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    return run


def _nbgrader_cells(nb) -> dict[str, dict]:
    return {c.metadata["nbgrader"]["grade_id"]: c for c in nb.cells if "nbgrader" in c.metadata}


def test_the_release_carries_nbgraders_cell_metadata(tmp_path):
    (released,) = notebook.release(NB01, tmp_path)
    nb = nbformat.read(released, as_version=4)
    cells = _nbgrader_cells(nb)
    checks = {k: c for k, c in cells.items() if k.startswith("check_")}
    answers = {k: c for k, c in cells.items() if k.startswith("answer_")}
    assert sorted(checks) == [f"check_1_{i}" for i in range(1, 6)]
    assert sorted(answers) == [f"answer_1_{i}" for i in range(1, 6)]
    for c in checks.values():
        meta = c.metadata["nbgrader"]
        assert (meta["grade"], meta["solution"], meta["locked"]) == (True, False, True)
        assert meta["schema_version"] == 3
        assert c.metadata["jupyter"]["source_hidden"] is True  # the grading code collapsed
        assert "check.exercise(" in c.source
    for c in answers.values():
        meta = c.metadata["nbgrader"]
        assert (meta["grade"], meta["solution"], meta["locked"]) == (False, True, False)
        assert "points" not in meta
        assert "jupyter" not in c.metadata
    assert sum(c.metadata["nbgrader"]["points"] for c in checks.values()) == POINTS_01
    points = {e["id"]: e["points"] for e in notebook.exercises(nbformat.read(NB01, as_version=4))}
    for k, c in checks.items():
        assert c.metadata["nbgrader"]["points"] == points[k[len("check_") :].replace("_", ".")]


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """A course folder after generate_assignment and autograde of two students."""
    from nbgrader.api import Gradebook

    course = tmp_path_factory.mktemp("course")
    (course / "nbgrader_config.py").write_text(CONFIG.format(root=str(course)))
    source = course / "source" / ASSIGNMENT
    made = subprocess.run(
        [sys.executable, "-m", "tmlib.course.cli", "nbgrader", str(NB01), str(source)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert made.returncode == 0, made.stderr
    assert made.stdout.strip() == f"nbgrader source written to {source / NB01.name}"
    _nbgrader(course, "generate_assignment", ASSIGNMENT, "--force")
    released = course / "release" / ASSIGNMENT / NB01.name
    for student, path in (("solution", source / NB01.name), ("untouched", released)):
        folder = course / "submitted" / student / ASSIGNMENT
        folder.mkdir(parents=True)
        (folder / NB01.name).write_bytes(path.read_bytes())
    _nbgrader(course, "autograde", ASSIGNMENT, "--force")
    with pytest.MonkeyPatch.context() as mp, Gradebook(_db(course, mp)) as gb:
        found = {s: gb.find_submission(ASSIGNMENT, s) for s in ("solution", "untouched")}
        scores = {s: (sub.score, sub.max_score) for s, sub in found.items()}
    return course, released, scores


def test_nbgraders_release_strips_the_solutions_and_hidden_checks(graded):
    _, released, _ = graded
    nb = nbformat.read(released, as_version=4)
    text = "\n".join(c.source for c in nb.cells)
    assert notebook.BEGIN not in text and "BEGIN HIDDEN" not in text
    assert text.count("raise NotImplementedError") >= 5
    assert sorted(k for k in _nbgrader_cells(nb) if k.startswith("check_")) == [
        f"check_1_{i}" for i in range(1, 6)
    ]


def test_nbgraders_autograde_gives_the_solution_full_marks_and_its_release_zero(graded):
    _, _, scores = graded
    assert scores["solution"] == (POINTS_01, POINTS_01)
    assert scores["untouched"] == (0.0, POINTS_01)
