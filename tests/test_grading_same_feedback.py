"""The same partial work, run by the student and graded with the key, gets the same verdicts.

In the notebook a check calls the student's code at once; under ``grade --key``
it runs in the grader and asks the kernel, the answers crossing as plain data
(lists as arrays, bytes as text, SymPy expressions as their numbers at the
grader's points). Both must read the same: every line the student saw, the
grader says too, with the same marks. Only the hidden checks (which the release
leaves out) may add lines and points.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

from tmlib.course import grade, notebook

ROOT = Path(__file__).resolve().parents[1]

# Honest partial work with the named mistakes: (a line of the answer cell, its new source).
PARTIAL = {
    "03_dh_parameters": [
        (
            "def my_dh_matrix(",
            "def my_dh_matrix(a, alpha, d, theta):\n"
            "    m = rot_z(theta) * trans_z(d) * trans_x(a) * rot_x(alpha)\n"
            "    m[:3, :3] = m[:3, :3].T\n"
            "    return m",
        ),
        (
            "x_expr = ",
            "P = theta2 + theta3 + theta44\n"
            "rr = L * sp.cos(theta2) + L * sp.cos(theta2 + theta3) + LL * sp.cos(P)\n"
            "x_expr = rr * sp.cos(theta1)\n"
            "y_expr = rr * sp.cos(theta1)\n"
            "z_expr = L * sp.sin(theta2) + L * sp.sin(theta2 + theta3) + LL * sp.sin(P)",
        ),
        (
            "def to_dh(",
            "def to_dh(q):\n"
            "    t1, t2, t3, p, r, _ = q\n"
            "    return np.array([t1, t2, t3 - t2, p - t3, -r])\n\n\n"
            "def to_geometric(q_dh, grip):\n"
            "    t1, t2, t3, t44, t5 = q_dh\n"
            "    return np.array([t1, t2, t2 + t3, t2 + t3 + t44, t5, grip])",
        ),
        (
            "table_a1_values = ",
            "T5, rows5 = dh.general_chain(5)\n"
            "((a1, alpha1, d1, _), (a2, alpha2, d2, _), (a3, alpha3, d3, _),\n"
            " (a4, alpha4, d4, theta4), (a5, alpha5, d5, _)) = rows5\n"
            "table_a1_values = {a1: 0, alpha1: sp.pi / 2, d1: h, theta1: theta1, a2: L,\n"
            "    alpha2: 0, d2: 0, theta2: theta2, a3: L, alpha3: 0, d3: 0, theta3: theta3,\n"
            "    a4: 0, alpha4: sp.pi / 2, d4: 0, theta4: theta44, a5: 0, alpha5: 0, d5: LL}",
        ),
    ],
    "04_serial_protocol": [
        (
            "def step_line(",
            "def step_line(sp, steps):\n    return protocol.step_cmd(sp, list(steps))[:-1]",
        ),
        (
            "def parse_read_reply(",
            "def parse_read_reply(status_line, data_line):\n"
            "    values = [int(f) for f in data_line.decode().strip().split(',')]\n"
            "    return tuple(values[:6]), values[6]",
        ),
        (
            "def decode_inputs(",
            "def decode_inputs(I):\n"
            "    return tuple((I >> k) & 1 for k in range(8))[::-1], I % 256\n\n\n"
            "def closed_inputs(I):\n"
            "    return [k for k in range(8) if (I >> k) & 1]",
        ),
    ],
    "05_fuzzy_control": [
        ("def signal_rms(", "def signal_rms(x):\n    return float(np.mean(np.abs(x)))"),
        ("def bang_bang(", "def bang_bang(rms):\n    return 239 if rms >= 0.007 else 245"),
        (
            "def trapezoid(",
            "def trapezoid(x, a, b, c, d):\n"
            "    x = np.asarray(x, dtype=float)\n"
            "    with np.errstate(divide='ignore', invalid='ignore'):\n"
            "        up, down = (x - a) / (b - a), (d - x) / (d - c)\n"
            "    return np.clip(np.minimum(up, down), 0, 1)",
        ),
    ],
}


def _submission(name, tmp_path):
    src = ROOT / "notebooks" / f"{name}.ipynb"
    (released,) = notebook.release(src, tmp_path / "release")
    nb = nbformat.read(released, as_version=4)
    for marker, source in PARTIAL[name]:
        (i,) = [
            i
            for i, c in enumerate(nb.cells)
            if c.cell_type == "code" and marker in c.source and "check.exercise" not in c.source
        ]
        nb.cells[i].source = source
    path = tmp_path / "submission" / src.name
    path.parent.mkdir()
    nbformat.write(nb, path)
    return src, path


@pytest.mark.parametrize("name", sorted(PARTIAL))
def test_the_student_and_the_grader_read_the_same_verdicts(name, tmp_path):
    src, path = _submission(name, tmp_path)
    key = notebook.make_key(nbformat.read(src, as_version=4), src.name)
    own = grade.grade(path)  # the check cells in the student's kernel, as the student runs them
    keyed = grade.grade_with_key(path, key, unsafe=bool(grade.sandbox_problem()))
    hidden = {c["exercises"][0] for c in key["checks"] if "BEGIN HIDDEN CHECKS" in c["source"]}
    assert [t["name"] for t in own["tests"]] == [t["name"] for t in keyed["tests"]]
    assert 0 < own["score"] < sum(e["points"] for e in key["exercises"])
    for mine, theirs in zip(own["tests"], keyed["tests"], strict=True):
        seen = [line for line in mine["output"].splitlines()[1:] if "hidden checks" not in line]
        graded = theirs["output"].splitlines()[1:]
        assert all(line in graded for line in seen), (mine["output"], theirs["output"])
        eid = mine["name"].split(":")[0].split()[-1]
        if eid in hidden:
            assert theirs["score"] >= mine["score"] - 1e-9 or "not done" in mine["output"]
        else:
            assert mine["output"] == theirs["output"]
            assert mine["score"] == theirs["score"]
