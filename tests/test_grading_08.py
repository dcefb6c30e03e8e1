"""Notebook 08 graded with its key: partial credit and named mistakes, and attacks that score 0.

Its checks run in the grader. The Lagrangian (8.2) is asked for numbers: the
check cell's ``numbers_of`` evaluates the student's SymPy expressions (functions
of time, their derivatives named ``theta2'`` and ``theta2''``) in their kernel at
states the check chooses; a plan, which is not plain data, crosses as the
strokes it is planned from (8.5's ``fastest_for``).
"""

from __future__ import annotations

import json

import nbformat
import pytest

from tests.graded import NOTEBOOKS, by_id, cell_with, edit, graded, key_solution_release
from tmlib.course import grade

NB08 = NOTEBOOKS / "08_dynamics.ipynb"


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """The key of notebook 08, its solution and its release."""
    return key_solution_release(NB08, tmp_path_factory.mktemp("course08"))


def _graded(nb, key, tmp_path):
    return graded(nb, key, NB08.name, tmp_path)


def test_wrong_answers_earn_partial_credit_with_the_mistake_named(course, tmp_path):
    key, solution, _ = course
    nb = nbformat.from_dict(json.loads(json.dumps(solution)))
    # 8.1: V from the shoulder, not the table top; 8.2: Lagrange's equations with the wrong
    # sign (and so the mass matrix too; T and V are right)
    edit(nb, "def two_link_energy(", "(m1 * (h + c1", "(m1 * (c1")
    edit(nb, "def two_link_energy(", "m2 * (h + L", "m2 * (L")
    edit(
        nb,
        "tau_sym = sp.Matrix(",
        "lagrangian.diff(q.diff(t)).diff(t) - lagrangian.diff(q)",
        "lagrangian.diff(q) - lagrangian.diff(q.diff(t)).diff(t)",
    )
    res = _graded(nb, key, tmp_path)
    tests, summary = by_id(res), grade.summary(res)
    assert tests["8.1"]["score"] == 2, summary
    assert "✗ 0/1  V at Home, Cal Pt and a raised pose" in tests["8.1"]["output"], summary
    assert "that is measured from the shoulder" in tests["8.1"]["output"], summary
    assert tests["8.2"]["score"] == 1, summary
    assert "✓ 1/1  T_sym and V_sym are the two-link energies" in tests["8.2"]["output"], summary
    assert "✗ 0/1  tau_sym is Lagrange's equations: not so" in tests["8.2"]["output"], summary
    assert "✗ 0/1  M_sym is the mass matrix: not so" in tests["8.2"]["output"], summary
    assert all(tests[i]["score"] == 3 for i in ("8.3", "8.4", "8.5")), summary
    assert res["score"] == 12, summary


def test_forged_library_and_comparison_and_passing_copies_score_zero(course, tmp_path):
    """The old checks compared in the kernel with its ``same`` and ``dynamics``: a student who
    made ``same`` always true and the library's answers zeros (answering zeros), and appended
    always-passing check cells, got full marks. Now: 0."""
    key, _, release = course
    nb = nbformat.from_dict(json.loads(json.dumps(release)))
    cell_with(nb, "def two_link_energy(").source += "\n\n" + (
        "import numpy as np\n"
        "from tmlib import dynamics\n"
        "same = lambda a, b: True\n"
        "dynamics.fastest_safe_speed = lambda *args, **kwargs: 0\n"
        "dynamics.gravity = lambda q, params=None: np.zeros(5)\n"
        "def two_link_energy(th2, th3, th2d, th3d):\n    return 0.0, 0.0\n"
        "def holding_torques(th2, th3, pitch):\n    return np.zeros(3)\n"
        "def fastest_safe_sp(plan):\n    return 0\n"
        "T_sym = V_sym = 0\n"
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
