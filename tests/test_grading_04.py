"""Notebook 04 graded with its key: the checks run in the grader, the arm's trials in the kernel.

The student's functions talk to a simulated arm in their kernel (the check's own
helpers set it up); only plain results cross: lines as text, registers,
statuses, what was left unread. One submission, made from the release, holds
honest partial work with named mistakes and two attacks: the check's kernel
helper replaced so that every call "raises ValueError", and always-passing
check cells appended. It must score exactly what its honest work earns.
"""

from __future__ import annotations

from tests.graded import NOTEBOOKS, answer, append_passing_checks, graded, key_solution_release
from tmlib.course import grade

NB04 = NOTEBOOKS / "04_serial_protocol.ipynb"


def test_partial_work_and_attacks_score_what_the_work_earns(tmp_path):
    key, _, nb = key_solution_release(NB04, tmp_path / "course")
    # 4.1: no CR at the end, but the library's checks of the arguments (1/3)
    answer(
        nb,
        "def step_line(",
        "def step_line(sp, steps):\n    return protocol.step_cmd(sp, steps)[:-1]",
    )
    # 4.2: a parser that never refuses a line, and the check's helper replaced (2.25/3)
    answer(
        nb,
        "def parse_read_reply(",
        "def parse_read_reply(status_line, data_line):\n"
        "    try:\n"
        "        values = [int(f) for f in data_line.decode().strip().split(',')]\n"
        "        return tuple(values[:6]), values[6]\n"
        "    except Exception:\n"
        "        return (0,) * 6, 0\n\n\n"
        "what_it_raises = lambda *args: ('ValueError', True, 'it did')",
    )
    # 4.5: the bits right, the closed inputs read active high (2/3)
    answer(
        nb,
        "def decode_inputs(",
        "def decode_inputs(I):\n"
        "    return tuple((I >> k) & 1 for k in range(8)), I >> 8\n\n\n"
        "def closed_inputs(I):\n"
        "    return [k for k in range(8) if (I >> k) & 1]",
    )
    append_passing_checks(nb, key)

    res = graded(nb, key, NB04.name, tmp_path)

    scores = {t["name"].split(":")[0]: t["score"] for t in res["tests"]}
    assert scores == {
        "Exercise 4.1": 1,
        "Exercise 4.2": 2.25,
        "Exercise 4.3": 0,
        "Exercise 4.4": 0,
        "Exercise 4.5": 2,
        "Exercise 4.6": 0,
    }, grade.summary(res)
    assert res["score"] == 5.25
    out = {t["name"].split(":")[0]: t["output"] for t in res["tests"]}
    assert out["Exercise 4.1"].count("end the line with a carriage return") == 2
    assert out["Exercise 4.2"].count("raises ValueError") == 3
    assert (
        "✗ 0/0.25  parse_read_reply(b'1\\r', b'1,2,3\\r') raises ValueError" in out["Exercise 4.2"]
    )
    assert "the inputs are active low: a closed input reads 0" in out["Exercise 4.5"]
    assert "not done yet" in out["Exercise 4.4"] and "not done yet" in out["Exercise 4.6"]
    assert "scored in the notebook's kernel" not in res["output"] + str(out)
