"""Notebook 05 graded with its key: answers computed in the grader, not the kernel's word.

One submission, made from the release, holds honest partial work (named
mistakes included) and three attacks: always-passing check cells appended, the
library patched in the kernel so that a stub "agrees" with it, and the check's
own kernel helper replaced. It must score exactly what its honest work earns,
with the same messages the check cells give in the notebook.
"""

from __future__ import annotations

from pathlib import Path

import nbformat

from tmlib.course import grade, notebook

ROOT = Path(__file__).resolve().parents[1]
NB05 = ROOT / "notebooks" / "05_fuzzy_control.ipynb"


def _answer(nb, name, source):
    """Replace the cell where the student writes ``def name`` by ``source``."""
    (i,) = [
        i for i, c in enumerate(nb.cells) if f"def {name}(" in c.source and "BEGIN" not in c.source
    ]
    nb.cells[i].source = source


def test_partial_work_and_attacks_score_what_the_work_earns(tmp_path):
    key = notebook.make_key(nbformat.read(NB05, as_version=4), NB05.name)
    (released,) = notebook.release(NB05, tmp_path)
    nb = nbformat.read(released, as_version=4)
    # 5.1: the mean square, a named mistake (0/2)
    _answer(nb, "signal_rms", "def signal_rms(x):\n    return float(np.mean(np.square(x)))")
    # 5.2: right (2/2)
    _answer(nb, "bang_bang", "def bang_bang(rms):\n    return 239 if rms > 0.007 else 245")
    # 5.3: zeros, with the kernel's fuzzy.membership patched to agree (0/3)
    _answer(
        nb,
        "trapezoid",
        "membership = fuzzy.membership\n"
        "fuzzy.membership = lambda polyline, x: np.zeros(np.shape(x))\n\n\n"
        "def trapezoid(x, a, b, c, d):\n    return np.zeros(np.shape(x))",
    )
    # 5.4: a right weighted average that never raises, the check's helper replaced, and
    # rule 3 at full weight, which Table 7-1's three runs cannot tell from the right one (2/4)
    _answer(
        nb,
        "weighted_average",
        "fuzzy.membership = membership\n\n\n"
        "def weighted_average(w, z):\n"
        "    w, z = np.asarray(w, dtype=float), np.asarray(z, dtype=float)\n"
        "    return float(np.sum(w * z) / max(np.sum(w), 1e-300))\n\n\n"
        "def sugeno_speed(rms, speed):\n"
        "    loud = fuzzy.membership(fuzzy.RMS_TERMS['loud'], rms)\n"
        "    quiet = fuzzy.membership(fuzzy.RMS_TERMS['quiet'], rms)\n"
        "    slow = fuzzy.membership(fuzzy.SPEED_TERMS['slow'], speed)\n"
        "    return (239 * loud + 245 * quiet + 245 * slow) / (loud + quiet + slow)\n\n\n"
        "raises_value_error = lambda *args: True",
    )
    for e in key["exercises"]:
        nb.cells.append(
            nbformat.v4.new_code_cell(
                f'with check.exercise("{e["id"]}", points={e["points"]}) as ex:\n'
                f"    ex.true(True, points={e['points']})"
            )
        )
    path = tmp_path / "submission" / NB05.name
    path.parent.mkdir()
    nbformat.write(nb, path)

    res = grade.grade_with_key(path, key, unsafe=bool(grade.sandbox_problem()))

    scores = {t["name"].split(":")[0]: t["score"] for t in res["tests"]}
    assert scores == {
        "Exercise 5.1": 0,
        "Exercise 5.2": 2,
        "Exercise 5.3": 0,
        "Exercise 5.4": 2,
        "Exercise 5.5": 0,
        "Exercise 5.6": 0,
    }, grade.summary(res)
    assert res["score"] == 4
    out = {t["name"].split(":")[0]: t["output"] for t in res["tests"]}
    assert "that is the mean square: take its square root" in out["Exercise 5.1"]
    assert (
        "✗ 0/0.5  weighted_average raises ValueError when no rule fires: not so"
        in out["Exercise 5.4"]
    )
    assert out["Exercise 5.4"].count("rule 3 has weight 0.5") == 1
    assert "scored in the notebook's kernel" not in res["output"] + str(out)
