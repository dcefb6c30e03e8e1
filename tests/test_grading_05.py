"""Notebook 05 graded with its key: answers computed in the grader, not the kernel's word.

One submission, made from the release, holds honest partial work (named
mistakes included) and three attacks: always-passing check cells appended, the
library patched in the kernel so that a stub "agrees" with it, and the check's
own kernel helper replaced. It must score exactly what its honest work earns,
with the same messages the check cells give in the notebook.
"""

from __future__ import annotations

from tests.graded import NOTEBOOKS, answer, append_passing_checks, graded, key_solution_release
from tmlib.course import grade

NB05 = NOTEBOOKS / "05_fuzzy_control.ipynb"


def test_partial_work_and_attacks_score_what_the_work_earns(tmp_path):
    key, _, nb = key_solution_release(NB05, tmp_path / "course")
    # 5.1: the mean square, a named mistake (0/2)
    answer(nb, "def signal_rms(", "def signal_rms(x):\n    return float(np.mean(np.square(x)))")
    # 5.2: right (2/2)
    answer(nb, "def bang_bang(", "def bang_bang(rms):\n    return 239 if rms > 0.007 else 245")
    # 5.3: zeros, with the kernel's fuzzy.membership patched to agree (0/3)
    answer(
        nb,
        "def trapezoid(",
        "membership = fuzzy.membership\n"
        "fuzzy.membership = lambda polyline, x: np.zeros(np.shape(x))\n\n\n"
        "def trapezoid(x, a, b, c, d):\n    return np.zeros(np.shape(x))",
    )
    # 5.4: a right weighted average that never raises, the check's helper replaced, and
    # rule 3 at full weight, which Table 7-1's three runs cannot tell from the right one (2/4)
    answer(
        nb,
        "def weighted_average(",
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
    append_passing_checks(nb, key)

    res = graded(nb, key, NB05.name, tmp_path)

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
