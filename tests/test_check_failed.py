"""A check whose own code raises says so: the student's code is not blamed for it.

"your code raised ..." is for what the student's code raised; an error in the
checking code (the library computing the expected answer, a helper of the check
cell), in the notebook or in the grader, reads "the check itself failed".
"""

from __future__ import annotations

import numpy as np

from tmlib import kinematics
from tmlib.course import check

UNREACHABLE = [30.0, 0.0, 0.0, -np.pi / 2, 0.0, 0.0]


def _verdict(source: str, ns: dict) -> list[str]:
    """Run check-cell ``source`` as a cell of its own, in ``ns``; the verdict's lines."""
    exec(compile(source, "<check cell>", "exec"), ns)
    return ns["ex"].verdict().splitlines()


CHECK = """
def library_theta1(x):
    # the check's helper: the library's answer for a pen-down pose at x
    return kinematics.inverse([x, 0.0, 0.0, -np.pi / 2, 0.0, 0.0])[0]


with check.exercise("9.2", points=2) as ex:
    ex.near(ex.ask("theta1", 5.0), library_theta1(5.0), msg="at 5 in")
    ex.near(ex.ask("theta1", 30.0), library_theta1(30.0), msg="at 30 in")
"""


def test_the_library_raising_in_a_checks_helper_is_the_checks_failure(capsys):
    ns = {"check": check, "kinematics": kinematics, "np": np}
    exec(compile("def theta1(x):\n    return 0.0\n", "<cell 3>", "exec"), ns)
    lines = _verdict(CHECK, ns)
    assert lines[1] == "  ✓ 1/1  at 5 in is right"
    assert lines[2].startswith("  ✗ 0/1  the check itself failed, not your code (Unreachable: ")
    assert "your code" not in lines[2].replace("not your code", "")


def test_the_library_raising_in_the_students_code_is_still_theirs(capsys):
    ns = {"check": check, "kinematics": kinematics, "np": np}
    student = "def theta1(x):\n    return kinematics.inverse([x, 0, 0, -1.5708, 0, 0])[0]\n"
    exec(compile(student, "<cell 3>", "exec"), ns)
    source = CHECK.replace("library_theta1(30.0)", "0.0")
    lines = _verdict(source, ns)
    assert lines[2].startswith("  ✗ 0/1  your code raised Unreachable: "), lines
    assert lines[2].endswith("(in theta1, line 2)"), lines


def test_while_grading_what_raises_in_the_grader_is_the_checks_failure(capsys):
    # the student's code runs in their kernel: its errors come back as StudentError
    def asker(name, args):
        if args == (7.0,):
            raise check.StudentError("ZeroDivisionError: division by zero (in theta1, line 2)")
        return 0.0

    ns = {"check": check, "kinematics": kinematics, "np": np}
    with check.grading(asker) as finished:
        exec(compile(CHECK, "<check 1>", "exec"), ns)
        exec(
            compile(CHECK.replace("30.0", "7.0").replace('"9.2"', '"9.3"'), "<check 2>", "exec"), ns
        )
    broken, theirs = (ex.verdict().splitlines()[2] for ex in finished)
    assert broken.startswith("  ✗ 0/1  the check itself failed, not your code (Unreachable: ")
    assert theirs == (
        "  ✗ 0/1  your code raised ZeroDivisionError: division by zero (in theta1, line 2)"
    )
