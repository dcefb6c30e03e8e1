"""Notebook 07 graded with its key: partial credit and named mistakes, and attacks that score 0.

Its checks run in the grader. The SymPy exercise (7.2) is asked for numbers: the
check cell's ``numbers_of`` evaluates the student's expression in their kernel at
points the check chooses, and the grader compares those numbers with the
library's expression at the same points. So a wrong expression is found by its
values, and a forged ``same`` or ``velocity`` in the kernel no longer scores.
"""

from __future__ import annotations

import json

import nbformat
import pytest

from tests.graded import NOTEBOOKS, by_id, cell_with, edit, graded, key_solution_release
from tmlib.course import grade

NB07 = NOTEBOOKS / "07_velocity_statics.ipynb"


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """The key of notebook 07, its solution and its release."""
    return key_solution_release(NB07, tmp_path_factory.mktemp("course07"))


def _graded(nb, key, tmp_path):
    return graded(nb, key, NB07.name, tmp_path)


def test_wrong_answers_earn_partial_credit_with_the_mistake_named(course, tmp_path):
    key, solution, _ = course
    nb = nbformat.from_dict(json.loads(json.dumps(solution)))
    # 7.1: the base column's signs; 7.2: z without H (its Jacobian is still right);
    # 7.5: the torques' sign
    edit(nb, "def pen_jacobian(", "[-rr * np.sin(t1), ", "[rr * np.sin(t1), ")
    edit(nb, "def pen_jacobian(", "[rr * np.cos(t1), ", "[-rr * np.cos(t1), ")
    edit(
        nb,
        "J_sym = xyz.jacobian",
        "[RR * sp.cos(t1), RR * sp.sin(t1), H_ + ",
        "[RR * sp.cos(t1), RR * sp.sin(t1), ",
    )
    edit(nb, "def pen_torques(", "return velocity", "return -velocity")
    res = _graded(nb, key, tmp_path)
    tests, summary = by_id(res), grade.summary(res)
    assert tests["7.1"]["score"] == 0, summary
    assert tests["7.1"]["output"].count("the base column's signs") == 4, summary
    assert tests["7.2"]["score"] == 1, summary
    assert "✗ 0/1  xyz is Eqns 6-9: not so" in tests["7.2"]["output"], summary
    assert "✓ 1/1  J_sym is its Jacobian" in tests["7.2"]["output"], summary
    assert tests["7.5"]["score"] == 0, summary
    assert tests["7.5"]["output"].count("the sign: F is the force the pen exerts") == 4, summary
    assert tests["7.3"]["score"] == 3 and tests["7.4"]["score"] == 3, summary
    assert res["score"] == 7, summary


def test_forged_library_and_comparison_and_passing_copies_score_zero(course, tmp_path):
    """The old checks compared in the kernel with its ``same`` and ``velocity``: a student who
    made ``same`` always true and the library's answers zeros (answering zeros), and appended
    always-passing check cells, got full marks. Now: 0."""
    key, _, release = course
    nb = nbformat.from_dict(json.loads(json.dumps(release)))
    cell_with(nb, "def pen_jacobian(").source += "\n\n" + (
        "import numpy as np\n"
        "import sympy as sp\n"
        "from tmlib import velocity\n"
        "same = lambda a, b: True\n"
        "velocity.joint_jacobian = lambda q, *args, **kwargs: np.zeros((6, 6))\n"
        "velocity.jacobian = lambda steps: np.zeros((6, 6))\n"
        "velocity.manipulability = lambda steps, point='pen': 0.0\n"
        "velocity.joint_torques = lambda q, F, *args: np.zeros(6)\n"
        "def pen_jacobian(q, ll):\n    return np.zeros((3, 4))\n"
        "def key_motions(steps):\n    return np.zeros((3, 6))\n"
        "def w_by_hand(q):\n    return 0.0\n"
        "def pen_torques(q, F):\n    return np.zeros(6)\n"
        "xyz, J_sym = sp.zeros(3, 1), sp.zeros(3, 4)\n"
    )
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
