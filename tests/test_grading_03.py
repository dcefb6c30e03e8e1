"""Notebook 03 graded with its key: SymPy answers evaluated in the kernel, compared in the grader.

A student's expression never reaches the grader as text: the check's helper
evaluates it in the student's kernel at points the grader chooses, and only the
numbers come back. One submission, made from the release, holds honest partial
work with the named mistakes and three attacks: the library patched in the
kernel, the check's comparison replaced there, and always-passing check cells
appended. It must score exactly what its honest work earns.
"""

from __future__ import annotations

from tests.graded import NOTEBOOKS, answer, append_passing_checks, graded, key_solution_release
from tmlib.course import grade

NB03 = NOTEBOOKS / "03_dh_parameters.ipynb"


def test_partial_work_and_attacks_score_what_the_work_earns(tmp_path):
    key, _, nb = key_solution_release(NB03, tmp_path / "course")
    # 3.1: the rotation transposed, the origin right, and a comparison replaced (1/4)
    answer(
        nb,
        "def my_dh_matrix(",
        "def my_dh_matrix(a, alpha, d, theta):\n"
        "    m = rot_z(theta) * trans_z(d) * trans_x(a) * rot_x(alpha)\n"
        "    m[:3, :3] = m[:3, :3].T\n"
        "    return m\n\n\n"
        "agrees = lambda *args: True",
    )
    # 3.2: x right, cos and sin swapped in y, h forgotten in z (1/3)
    answer(
        nb,
        "x_expr = ",
        "P = theta2 + theta3 + theta44\n"
        "rr = L * sp.cos(theta2) + L * sp.cos(theta2 + theta3) + LL * sp.cos(P)\n"
        "x_expr = rr * sp.cos(theta1)\n"
        "y_expr = rr * sp.cos(theta1)\n"
        "z_expr = L * sp.sin(theta2) + L * sp.sin(theta2 + theta3) + LL * sp.sin(P)",
    )
    # 3.3: to_dh right, to_geometric with the roll's sign lost (2/4, the hidden case included)
    answer(
        nb,
        "def to_dh(",
        "def to_dh(q):\n"
        "    t1, t2, t3, p, r, _ = q\n"
        "    return np.array([t1, t2, t3 - t2, p - t3, -r])\n\n\n"
        "def to_geometric(q_dh, grip):\n"
        "    t1, t2, t3, t44, t5 = q_dh\n"
        "    return np.array([t1, t2, t2 + t3, t2 + t3 + t44, t5, grip])",
    )
    # 3.4: zeros, with the kernel's kinematics.forward patched to agree (0/4)
    answer(
        nb,
        "def pose_from_T(",
        "kinematics.forward = lambda *args, **kwargs: np.zeros(6)\n\n\n"
        "def pose_from_T(T):\n    return np.zeros(5)",
    )
    # 3.5: every parameter given, theta4 as theta44 (1/3)
    answer(
        nb,
        "table_a1_values = ",
        "T5, rows5 = dh.general_chain(5)\n"
        "((a1, alpha1, d1, _), (a2, alpha2, d2, _), (a3, alpha3, d3, _),\n"
        " (a4, alpha4, d4, theta4), (a5, alpha5, d5, _)) = rows5\n"
        "table_a1_values = {a1: 0, alpha1: sp.pi / 2, d1: h, theta1: theta1, a2: L, alpha2: 0,\n"
        "    d2: 0, theta2: theta2, a3: L, alpha3: 0, d3: 0, theta3: theta3, a4: 0,\n"
        "    alpha4: sp.pi / 2, d4: 0, theta4: theta44, a5: 0, alpha5: 0, d5: LL, theta5: theta5}",
    )
    append_passing_checks(nb, key)

    res = graded(nb, key, NB03.name, tmp_path)

    scores = {t["name"].split(":")[0]: t["score"] for t in res["tests"]}
    assert scores == {
        "Exercise 3.1": 1,
        "Exercise 3.2": 1,
        "Exercise 3.3": 2,
        "Exercise 3.4": 0,
        "Exercise 3.5": 1,
    }, grade.summary(res)
    assert res["score"] == 5
    out = {t["name"].split(":")[0]: t["output"] for t in res["tests"]}
    assert (
        "the rotation block: not so: that is the transpose of the rotation" in out["Exercise 3.1"]
    )
    assert "y_expr = r24: not so: cos(theta1) and sin(theta1) are swapped" in out["Exercise 3.2"]
    assert "z_expr = r34: not so: did you add h?" in out["Exercise 3.2"]
    assert out["Exercise 3.3"].count("the roll's sign: R = -theta5") == 4
    assert "Table A-1's fourth joint angle is pi/2 + theta44, not theta44" in out["Exercise 3.5"]
    assert "scored in the notebook's kernel" not in res["output"] + str(out)
