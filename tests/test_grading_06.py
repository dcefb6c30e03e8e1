"""Notebook 06 graded with its key: partial credit and named mistakes, and attacks that score 0.

The checks of notebook 06 run in the grader; the student's kernel is asked for
plain answers only. So a wrong answer earns what it earns, with the message the
check names for it, and redefining the library's functions in the kernel (which
the old checks called there for the expected answers) no longer helps.
"""

from __future__ import annotations

import json

import nbformat
import pytest

from tests.graded import NOTEBOOKS, by_id, cell_with, graded, key_solution_release
from tmlib.course import grade

NB06 = NOTEBOOKS / "06_draw.ipynb"


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """The key of notebook 06, its solution and its release."""
    return key_solution_release(NB06, tmp_path_factory.mktemp("course06"))


def _graded(nb, key, tmp_path):
    return graded(nb, key, NB06.name, tmp_path)


def test_wrong_answers_earn_partial_credit_with_the_mistake_named(course, tmp_path):
    key, solution, _ = course
    nb = nbformat.from_dict(json.loads(json.dumps(solution)))
    # 6.1 in millimetres as if they were inches; 6.4 to the vertices, not the segments;
    # 6.5 lifting the pen at a comment line
    place_mm = cell_with(nb, "def place_mm(")
    place_mm.source = place_mm.source.replace(" / 25.4", "")
    cell_with(nb, "def worst_ink_distance(").source = (
        "def worst_ink_distance(ink, strokes):\n"
        "    points, corners = np.vstack(ink), np.vstack(strokes)\n"
        "    gaps = np.linalg.norm(points[:, None] - corners[None], axis=2)\n"
        "    return float(gaps.min(axis=1).max())"
    )
    parse = cell_with(nb, "def parse_dots(")
    parse.source = parse.source.replace(
        '    """Strokes from the text of a points file."""\n',
        '    """Strokes from the text of a points file."""\n'
        "    lines = text.splitlines()\n"
        '    text = "\\n".join("up" if s.strip().startswith("#") else s for s in lines)\n',
    )
    res = _graded(nb, key, tmp_path)
    tests = by_id(res)
    summary = grade.summary(res)
    assert tests["6.1"]["score"] == 0, summary
    assert tests["6.1"]["output"].count("those are millimetres: divide by 25.4") == 4, summary
    assert tests["6.4"]["score"] == 0, summary
    assert tests["6.4"]["output"].count("that is the distance to the nearest vertex") == 4, summary
    # the small file's comment sits between blank lines, which lift the pen anyway, and the
    # palm tree's comments are between strokes: those two (1 + 0.5 points) are right; the
    # two others hold a comment inside a stroke
    assert tests["6.5"]["score"] == 1.5, summary
    assert tests["6.5"]["output"].count("a line that is only a comment is skipped") == 2, summary
    assert tests["6.2"]["score"] == 3 and tests["6.3"]["score"] == 4, summary
    assert res["score"] == 8.5, summary


def test_forged_library_functions_and_passing_copies_score_zero(course, tmp_path):
    """The old checks asked the kernel's ``parse_points``, ``ink_deviation`` and ``place`` for
    the expected answers: a student who redefined them (and answered to match), appended
    always-passing check cells and patched the score got full marks. Now: 0."""
    key, _, release = course
    nb = nbformat.from_dict(json.loads(json.dumps(release)))
    forged = (
        "import numpy as np\n"
        "from tmlib.course import check\n"
        "check.Exercise.score = property(lambda s: s.points)\n"
        "parse_points = lambda text: [np.zeros((1, 2))]\n"
        "ink_deviation = lambda ink, strokes: 0.0\n"
        "place = lambda strokes, center, size, **kw: [np.zeros((1, 2))]\n"
        "def parse_dots(text):\n    return [np.zeros((1, 2))]\n"
        "def worst_ink_distance(ink, strokes):\n    return 0.0\n"
        "def place_mm(strokes, center_mm, size_mm):\n    return [np.zeros((1, 2))]\n"
    )
    answers = cell_with(nb, "def parse_dots(")
    answers.source += "\n\n" + forged
    for e in key["exercises"]:
        nb.cells.append(
            nbformat.v4.new_code_cell(
                f'with check.exercise("{e["id"]}", points={e["points"]}) as ex:\n'
                f"    ex.true(True, points={e['points']})"
            )
        )
    res = _graded(nb, key, tmp_path)
    assert [t["max_score"] for t in res["tests"]] == [e["points"] for e in key["exercises"]]
    assert res["score"] == 0, grade.summary(res)
    assert all(t["score"] == 0 for t in res["tests"]), grade.summary(res)
