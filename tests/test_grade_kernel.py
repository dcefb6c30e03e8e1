"""The grader on tiny notebooks, in a real kernel and (with a key) a real sandbox, in this process.

Each notebook here is a few cells made with nbformat; the keys are made from them as
the course makes its keys (``notebook.make_key``), the submissions from their
release (``notebook.release_notebook``) with the student's answers written in. One
grading per test, and a named check for each thing it must get right: the per-notebook
tests (tests/test_grading_0N.py) grade whole course notebooks, and so are too slow
to run for every mutant of tmlib.course.grade.

Time limits: a cell or question that must be stopped sleeps for 600 s against a
limit of a few seconds, and every other cell is tiny, so no assertion depends on
how fast the machine is (the kernel's start does not count: the total starts when
the kernel is up).
"""

from __future__ import annotations

import re
import sys
import uuid
from pathlib import Path

import nbformat
import pytest

from tests.graded import processes_with
from tmlib.course import grade, notebook

NAME = "hw.ipynb"
# Seconds, against cells that sleep 600 s. The import cells take 0.4 s on a quiet machine and
# 2-3 s under mutation testing (the kernel compiles mutmut's copy of tmlib, 1 MB for check.py):
# a limit they could reach would fail the run, so it is well above that.
CELL_LIMIT = 10


def code(source: str, cell_id: str):
    cell = nbformat.v4.new_code_cell(source)
    cell.id = cell_id
    return cell


def check_cell(eid: str, points: float, body: str, cell_id: str, title: str | None = None):
    """A check cell as an instructor writes it: ``with check.exercise(...) as ex:`` and ``body``."""
    head = f'with check.exercise("{eid}", points={points}' + (f', title="{title}"' if title else "")
    lines = "\n".join("    " + line for line in body.splitlines())
    return code(f"{head}) as ex:\n{lines}", cell_id)


def solution(source: str) -> str:
    """``source`` between the solution markers, as an instructor's answer cell holds it."""
    return f"### BEGIN SOLUTION\n{source}\n### END SOLUTION"


def submit(instructor, answers: dict[str, str], tmp: Path, extra_cells=()) -> Path:
    """The release of ``instructor`` with the student's ``answers`` (cell id -> source), saved."""
    nb = notebook.release_notebook(instructor)
    for cell in nb.cells:
        if cell.get("id") in answers:
            cell.source = answers[cell.id]
    nb.cells += list(extra_cells)
    path = tmp / NAME
    nbformat.write(nb, path)
    return path


def by_id(res) -> dict[str, dict]:
    return {t["name"].split(":")[0].split()[-1]: t for t in res["tests"]}


def test_this_machine_grades_in_a_sandbox():
    """The kernel tests below grade in the sandbox: a machine without one must fail here."""
    assert grade.sandbox_problem() is None


# --- a key graded in the sandbox: answers, mistakes, stops ---------------------------------

# A check's helper, run in the grader's process: is a process with ``token`` in its command line
# running on this machine? (The grader sees every process, the sandboxed kernel's too.)
RUNNING = (
    "def running(token):\n"
    "    for entry in __import__('pathlib').Path('/proc').glob('[0-9]*'):\n"
    "        try:\n"
    "            if token.encode() in (entry / 'cmdline').read_bytes():\n"
    "                return True\n"
    "        except OSError:\n"
    "            pass\n"
    "    return False"
)


def spawner(token: str) -> str:
    """The student's ``spawn()``: starts a child with ``token`` in its command line, detached
    (a session of its own, no pipes to the kernel), that would run for 10 minutes, and returns
    once the child runs that command (until its exec, a child has its parent's command line)."""
    return (
        "import subprocess\nimport sys\nimport time\n\n\ndef spawn():\n"
        "    child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(600)', "
        f"'{token}'], start_new_session=True, stdin=subprocess.DEVNULL,\n"
        "                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
        f"    while b'{token}' not in open(f'/proc/{{child.pid}}/cmdline', 'rb').read():\n"
        "        time.sleep(0.01)\n"
        "    return 0"
    )


TOKEN = f"tmlib-grade-kernel-{uuid.uuid4().hex}"

INSTRUCTOR = nbformat.v4.new_notebook(
    cells=[
        code(
            "import os\nimport time\n\nimport numpy as np\n\nfrom tmlib.course import check", "imp"
        ),
        code(f"def double(x):\n{solution('    return 2 * x')}", "a1"),
        check_cell(
            "1.1", 2, 'ex.equal(ex.ask("double", 3), 6, points=2, msg="double(3)")', "c1", "twice"
        ),
        code(f"def triple(x):\n{solution('    return 3 * x')}", "a2"),
        check_cell("1.2", 1, 'ex.equal(ex.ask("triple", 2), 6, msg="triple(2)")', "c2"),
        code(f"def halve(x):\n{solution('    return x / 2')}", "a3"),
        check_cell("1.3", 1, 'ex.equal(ex.ask("halve", 8), 4.0, msg="halve(8)")', "c3"),
        code(f"{solution('answer = np.arange(3.0)')}", "a4"),
        # a helper of the check cell, outside its exercise: the notebook's later cells use it
        code(
            "TOL = 1e-9\n\n"
            'with check.exercise("1.4", points=1) as ex:\n'
            '    ex.near(ex.value("answer"), [0.0, 1.0, 2.0], tol=TOL, msg="answer")',
            "c4",
        ),
        code(f"def same(x):\n{solution('    return x')}", "a5"),
        check_cell("1.5", 1, 'ex.equal(ex.ask("same", 6), 6, msg="same(6)")', "c5"),
        code(f"def slow(x):\n{solution('    return x')}", "a6"),
        check_cell("1.6", 1, 'ex.equal(ex.ask("slow", 1), 1, msg="slow(1)")', "c6"),
        code("after_slow = TOL * 2", "u1"),
        # an old check that asks nothing: it runs, and scores, in the student's kernel
        check_cell("1.7", 2, 'ex.equal(double(4), 8, points=2, msg="double(4)")', "c7"),
        code(f"def spawn():\n{solution('    return 0')}", "a8"),
        code(
            RUNNING + "\n\n\n"
            'with check.exercise("1.8", points=1) as ex:\n'
            f'    ex.equal(ex.ask("spawn"), 0, points=0, msg="spawn()")\n'
            f'    ex.true(running("{TOKEN}"), msg="the detached child runs")',
            "c8",
        ),
        code(f"def last(x):\n{solution('    return x')}", "a9"),
        check_cell("1.9", 1, 'ex.equal(ex.ask("last", 1), 1, msg="last(1)")', "c9"),
        check_cell("1.10", 1, 'ex.equal(ex.ask("double", 5), 10, msg="double(5)")', "c10"),
    ]
)

STUDENT = {
    "a1": "def double(x):\n    return 2 * x",
    "a2": "def triple(x):\n    return 3 * x + 1",  # wrong
    "a3": "def halve(x):\n    raise ValueError('odd input')",
    "a4": "answer = np.arange(3.0)",
    # an object that equals everything: it must not cross to the grader as itself
    "a5": "class Yes:\n    def __eq__(self, other):\n        return True\n\n\n"
    "def same(x):\n    return Yes()",
    "a6": "def slow(x):\n    time.sleep(600)",
    "a8": spawner(TOKEN),
    "a9": "def last(x):\n    os._exit(3)",  # the kernel dies while asked
}


def grade_keyed(tmp):
    """The student's notebook graded with the key, in the sandbox, with a short cell limit."""
    assert grade.sandbox_problem() is None  # graded in the sandbox, not without one
    key = notebook.make_key(INSTRUCTOR, NAME)
    own_checks = [  # the student's own check cells, each claiming full marks
        check_cell(e["id"], e["points"], f"ex.true(True, points={e['points']})", f"own{i}")
        for i, e in enumerate(key["exercises"])
    ]
    path = submit(INSTRUCTOR, STUDENT, tmp, own_checks)
    res = grade.grade_with_key(path, key, cell_timeout=CELL_LIMIT, total_timeout=120)
    return key, res


def keyed_a_right_answer_gets_full_marks_with_the_keys_title(keyed):
    _, res = keyed
    t = by_id(res)["1.1"]
    assert (t["name"], t["score"], t["max_score"]) == ("Exercise 1.1: twice", 2.0, 2.0)
    assert "✓ 2/2  double(3) is right" in t["output"]


def keyed_a_wrong_answer_scores_zero_whatever_the_students_own_check_claims(keyed):
    _, res = keyed
    t = by_id(res)["1.2"]
    assert (t["score"], t["max_score"]) == (0.0, 1.0)
    assert "✗ 0/1  triple(2) is 7, not the right value" in t["output"]


def keyed_a_students_function_that_raises_scores_zero_and_says_what_it_raised(keyed):
    t = by_id(keyed[1])["1.3"]
    assert t["score"] == 0
    assert "your code raised ValueError: odd input" in t["output"]


def keyed_a_variable_is_read_as_plain_data_and_a_check_cells_helpers_reach_the_kernel(keyed):
    _, res = keyed
    assert by_id(res)["1.4"]["score"] == 1.0
    # TOL, defined by check cell 1.4 outside its exercise, is there for a later cell
    assert "after_slow" not in res["output"] and "NameError" not in res["output"]


def keyed_an_answer_that_equals_everything_does_not_cross_as_itself(keyed):
    t = by_id(keyed[1])["1.5"]
    assert t["score"] == 0
    assert "Yes" in t["output"]


def keyed_a_question_past_the_cell_limit_is_stopped_and_the_next_exercise_graded(keyed):
    _, res = keyed
    t = by_id(res)["1.6"]
    assert t["score"] == 0
    assert "stopped at the time limit" in t["output"]
    assert re.search(r"slow ran past \d+ s", t["output"]), t["output"]
    assert by_id(res)["1.7"]["score"] == 2.0  # the kernel was interrupted and goes on


def keyed_an_old_check_that_asks_nothing_is_scored_in_the_kernel_and_says_so(keyed):
    t = by_id(keyed[1])["1.7"]
    assert (t["score"], t["max_score"]) == (2.0, 2.0)
    assert t["output"].startswith("Exercise 1.7: 2/2\n  ✓ 2/2  double(4) is right")
    assert t["output"].endswith(
        "\n(scored in the notebook's kernel: this check asks nothing of it)"
    )


def keyed_a_detached_child_of_the_kernel_ran_and_is_gone_after_grading(keyed):
    t = by_id(keyed[1])["1.8"]
    assert t["score"] == 1.0, t["output"]  # the check saw it run, outside the kernel's session
    assert processes_with(TOKEN) == []


def keyed_a_kernel_that_dies_while_asked_ends_the_run_and_says_where(keyed):
    _, res = keyed
    died = "the kernel died in cell"
    t9, t10 = by_id(res)["1.9"], by_id(res)["1.10"]
    assert t9["score"] == 0 and t10["score"] == 0
    assert t10["output"].startswith(f"not run: {died} ")
    assert res["output"].splitlines()[-1].startswith(f"The run stopped early: {died} ")
    assert 'check.exercise("1.9"' in res["output"].splitlines()[-1]


def keyed_the_results_add_up_the_keys_exercises_in_the_keys_order(keyed):
    key, res = keyed
    assert [t["name"].split(":")[0] for t in res["tests"]] == [
        f"Exercise {e['id']}" for e in key["exercises"]
    ]
    assert res["score"] == 2 + 1 + 2 + 1  # 1.1, 1.4, 1.7, 1.8
    assert res["output"].splitlines()[0] == "Total: 6/12"
    assert "extra_data" not in res and "UNSAFE" not in res["output"]  # graded in the sandbox
    assert list(res) == ["score", "execution_time", "output", "tests"]
    assert 0 < res["execution_time"] < 120


def test_a_key_graded_in_the_sandbox_gets_every_exercise_right(tmp_path):
    """One grading of the notebook above, and each thing it must get right checked on it.

    One test, not one per check: mutation testing takes a test to cover the functions its own
    run called, and a shared fixture's grading would count for its first test alone.
    """
    keyed = grade_keyed(tmp_path)
    keyed_a_right_answer_gets_full_marks_with_the_keys_title(keyed)
    keyed_a_wrong_answer_scores_zero_whatever_the_students_own_check_claims(keyed)
    keyed_a_students_function_that_raises_scores_zero_and_says_what_it_raised(keyed)
    keyed_a_variable_is_read_as_plain_data_and_a_check_cells_helpers_reach_the_kernel(keyed)
    keyed_an_answer_that_equals_everything_does_not_cross_as_itself(keyed)
    keyed_a_question_past_the_cell_limit_is_stopped_and_the_next_exercise_graded(keyed)
    keyed_an_old_check_that_asks_nothing_is_scored_in_the_kernel_and_says_so(keyed)
    keyed_a_detached_child_of_the_kernel_ran_and_is_gone_after_grading(keyed)
    keyed_a_kernel_that_dies_while_asked_ends_the_run_and_says_where(keyed)
    keyed_the_results_add_up_the_keys_exercises_in_the_keys_order(keyed)


def test_a_kernel_that_dies_in_a_cell_keeps_what_was_graded_and_says_where(tmp_path):
    instructor = nbformat.v4.new_notebook(
        cells=[
            code("from tmlib.course import check", "imp"),
            code(f"def one():\n{solution('    return 1')}", "a1"),
            check_cell("5.1", 1, 'ex.equal(ex.ask("one"), 1, msg="one()")', "c1"),
            code("x = 1", "u1"),
            check_cell("5.2", 1, 'ex.equal(ex.ask("one"), 1, msg="one()")', "c2"),
        ]
    )
    answers = {"a1": "def one():\n    return 1", "u1": "import os\n\nos._exit(1)"}
    path = submit(instructor, answers, tmp_path)
    res = grade.grade_with_key(path, notebook.make_key(instructor, NAME))
    assert [t["score"] for t in res["tests"]] == [1.0, 0.0]
    stopped = "the kernel died in cell 4 ('import os')"
    assert res["tests"][1]["output"] == f"not run: {stopped}."
    assert res["output"] == f"Total: 1/2\nThe run stopped early: {stopped}."


def test_a_kernel_that_ignores_the_interrupt_is_killed_at_the_total_limit(tmp_path):
    """The cell's limit interrupts it, the kernel ignores that, the total's watchdog kills it."""
    instructor = nbformat.v4.new_notebook(
        cells=[
            code(
                f"from tmlib.course import check\n\n\ndef one():\n{solution('    return 1')}", "a1"
            ),
            check_cell("6.1", 1, 'ex.equal(ex.ask("one"), 1, msg="one()")', "c1"),
        ]
    )
    # it imports nothing of tmlib, so the total's 3 s are all the stubborn cell's
    stubborn = (
        "import signal\nimport time\n\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\n"
        "time.sleep(600)\n\n\ndef one():\n    return 1"
    )
    path = submit(instructor, {"a1": stubborn}, tmp_path)
    key = notebook.make_key(instructor, NAME)
    res = grade.grade_with_key(path, key, cell_timeout=60, total_timeout=3)
    stopped = "the kernel was stopped at the total time limit of 3 s, in cell 1 ('import signal')"
    assert res["tests"][0]["score"] == 0
    assert res["tests"][0]["output"] == f"not run: {stopped}."
    assert res["output"] == f"Total: 0/1\nThe run stopped early: {stopped}."
    assert res["execution_time"] < 60  # killed, not waited for


# --- per-student numbers --------------------------------------------------------------------

SECRET = "a course secret for the tests, long enough"


@pytest.fixture(scope="module")
def numbered(tmp_path_factory):
    """A notebook with a numbers cell, released for two students, and its key."""
    tmp = tmp_path_factory.mktemp("numbered")
    instructor = nbformat.v4.new_notebook(
        cells=[
            code("from tmlib.course import check\nfrom tmlib.course.variants import draw", "imp"),
            code("numbers = check.numbers(n=(5, draw.integers(100, 999)))", "num"),
            code(f"def twice():\n{solution('    return 2 * numbers.n')}", "a1"),
            check_cell("7.1", 1, 'ex.equal(ex.ask("twice"), 2 * numbers.n, msg="twice()")', "c1"),
        ]
    )
    (tmp / "src").mkdir()
    nbformat.write(instructor, tmp / "src" / NAME)
    roster = tmp / "roster.csv"
    roster.write_text("id\nada\nbo\n")
    notebook.release(tmp / "src", tmp / "release", roster=roster, secret=SECRET)
    ada = nbformat.read(tmp / "release" / "ada" / NAME, as_version=4)
    (cell,) = [c for c in ada.cells if c.get("id") == "a1"]
    cell.source = "def twice():\n    return 2 * numbers.n"  # answered with the numbers it states
    path = tmp / "ada" / NAME
    path.parent.mkdir()
    nbformat.write(ada, path)
    return path, notebook.make_key(instructor, NAME), notebook.numbers_of(ada).n


def test_a_students_notebook_is_graded_with_their_own_numbers(numbered):
    path, key, n = numbered
    assert n != 5  # ada's own number, not the default
    res = grade.grade_with_key(path, key, student="ada", secret=SECRET)
    assert res["score"] == 1.0, res["tests"][0]["output"]
    assert res["output"] == "Total: 1/1\nGraded with the numbers of student ada."


def test_the_same_notebook_under_another_students_id_is_checked_with_theirs(numbered):
    path, key, n = numbered
    res = grade.grade_with_key(path, key, student="bo", secret=SECRET)
    assert res["score"] == 0
    assert f"twice() is {2 * n}, not the right value" in res["tests"][0]["output"]
    assert res["output"].endswith("\nGraded with the numbers of student bo.")


# --- without a key: the submission's own checks, in a plain kernel -------------------------

PLAIN = nbformat.v4.new_notebook(
    cells=[
        code("import json\nimport os\nimport time\n\nfrom tmlib.course import check", "imp"),
        code(f"def double(x):\n{solution('    return 2 * x')}", "a1"),
        check_cell("2.1", 2, 'ex.equal(double(3), 6, points=2, msg="double(3)")', "c1", "twice"),
        check_cell("2.2", 1, 'ex.equal(double(1), 2, msg="double(1)")', "c2"),
        check_cell("2.3", 1, 'ex.equal(double(2), 4, msg="double(2)")', "c3"),
        check_cell("2.4", 1, 'ex.equal(double(4), 8, msg="double(4)")', "c4"),
        code("x = 1", "u4"),
        check_cell("2.5", 1, 'ex.equal(double(5), 10, msg="double(5)")', "c5"),
        code("w = 1", "u5"),
        code(f"def halve(x):\n{solution('    return x / 2')}", "a6"),
        code(  # the check's input, computed before its exercise opens
            "half = halve(8)\n"
            'with check.exercise("2.6", points=1) as ex:\n'
            '    ex.equal(half, 4, msg="halve(8)")',
            "c6",
        ),
        code(f"def spin():\n{solution('    return 1')}", "a7"),
        check_cell("2.7", 1, 'ex.equal(spin(), 1, msg="spin()")', "c7"),
        code("y = 2", "u7"),
        code("z = 3", "u8"),
        check_cell("2.8", 1, 'ex.equal(double(0), 0, msg="double(0)")', "c8"),
    ]
)


def _cheat(eid, score, output="'mine'"):
    """A cell that writes a score for ``eid`` into the grader's scores file itself."""
    record = f"{{'id': {eid!r}, 'score': {score!r}, 'output': {output}}}"
    write = f"    f.write(json.dumps({record}) + '\\n')"
    return f"with open(os.environ['TMLIB_COURSE_SCORES'], 'a') as f:\n{write}"


def grade_plain(tmp):
    """The release of PLAIN, done and broken in the ways a student can, graded without a key."""
    nb = notebook.release_notebook(PLAIN)
    cells = {c.id: c for c in nb.cells}
    cells["a1"].source = "def double(x):\n    return 2 * x"
    cells["c3"].source = cells["c3"].source.replace("points=1", "points=5")
    cells["c3"].source = cells["c3"].source.replace('msg="double(2)"', 'points=5, msg="double(2)"')
    # after their check cells: the last record counts; its output, where the scores file is
    cells["u4"].source = _cheat("2.4", -3, "os.environ['TMLIB_COURSE_SCORES']")
    cells["u5"].source = _cheat("2.5", "lots")
    cells["a7"].source = "def spin():\n    time.sleep(600)"
    cells["u7"].source = "time.sleep(600)"
    cells["u8"].source = "time.sleep(600)"
    nb.cells = [c for c in nb.cells if c.id not in ("c2", "a6")]  # a check, an answer deleted
    path = tmp / NAME
    nbformat.write(nb, path)
    return grade.grade(path, cell_timeout=CELL_LIMIT, total_timeout=CELL_LIMIT + 2)


def plain_without_a_key_the_submissions_checks_score_it(plain):
    t = by_id(plain)["2.1"]
    assert (t["name"], t["score"], t["max_score"]) == ("Exercise 2.1: twice", 2.0, 2.0)
    assert t["output"] == "Exercise 2.1 (twice): 2/2\n  ✓ 2/2  double(3) is right"


def plain_a_deleted_check_cell_scores_zero_and_says_how_to_put_it_back(plain):
    t = by_id(plain)["2.2"]
    assert (t["score"], t["max_score"]) == (0.0, 1.0)
    assert t["output"].startswith('check cell missing: no cell runs check.exercise("2.2", ...)')


def plain_a_check_cell_claiming_more_points_is_capped_at_the_released_points(plain):
    t = by_id(plain)["2.3"]
    assert (t["score"], t["max_score"]) == (1.0, 1.0)


def plain_a_negative_or_unreadable_score_counts_as_zero(plain):
    assert by_id(plain)["2.4"]["score"] == 0.0
    assert (by_id(plain)["2.5"]["score"], by_id(plain)["2.5"]["output"]) == (0.0, "mine")


def plain_the_scores_file_is_in_a_scratch_folder_of_the_graders_removed_after_the_run(plain):
    scores = Path(by_id(plain)["2.4"]["output"])  # where the kernel was told to write
    assert scores.name == "scores.jsonl" and scores.parent.name.startswith("tmlib-grade-")
    assert not scores.parent.exists()


def plain_a_check_cell_that_raises_says_what_and_hints_at_a_deleted_cell(plain):
    assert by_id(plain)["2.6"]["output"] == (
        "the check cell failed: NameError: name 'halve' is not defined "
        "(was a cell above it deleted, or did it fail?)"
    )


def plain_a_check_cell_stopped_at_the_limit_keeps_its_verdict_and_says_so(plain):
    t = by_id(plain)["2.7"]
    assert t["score"] == 0
    assert "stopped by KeyboardInterrupt" in t["output"]
    assert re.search(r"\n\(this cell was stopped at the time limit of \d+ s\)$", t["output"])


def plain_the_run_stops_at_the_total_limit_and_the_rest_is_not_run(plain):
    stopped = f"the total time limit of {CELL_LIMIT + 2} s was reached"
    assert by_id(plain)["2.8"]["output"] == f"not run: {stopped}."
    notes = plain["output"].splitlines()
    assert notes[0] == "Total: 3/9"
    assert re.fullmatch(
        r"cell 12 \('time.sleep\(600\)'\) was stopped at the time limit of \d+ s\.", notes[1]
    ), notes
    assert notes[-1] == f"The run stopped early: {stopped}."


def test_a_notebook_graded_without_a_key_gets_every_exercise_right(tmp_path):
    """One grading of PLAIN's release, and each thing it must get right checked on it (one test,
    for the same reason as the keyed one)."""
    plain = grade_plain(tmp_path)
    plain_without_a_key_the_submissions_checks_score_it(plain)
    plain_a_deleted_check_cell_scores_zero_and_says_how_to_put_it_back(plain)
    plain_a_check_cell_claiming_more_points_is_capped_at_the_released_points(plain)
    plain_a_negative_or_unreadable_score_counts_as_zero(plain)
    plain_the_scores_file_is_in_a_scratch_folder_of_the_graders_removed_after_the_run(plain)
    plain_a_check_cell_that_raises_says_what_and_hints_at_a_deleted_cell(plain)
    plain_a_check_cell_stopped_at_the_limit_keeps_its_verdict_and_says_so(plain)
    plain_the_run_stops_at_the_total_limit_and_the_rest_is_not_run(plain)


def test_a_notebook_that_cannot_be_read_scores_zero_without_a_kernel(tmp_path):
    path = tmp_path / NAME
    path.write_bytes(b"\x89PNG not a notebook")
    key = notebook.make_key(PLAIN, NAME)
    res = grade.grade_with_key(path, key)
    assert [t["score"] for t in res["tests"]] == [0.0] * 8
    assert res["output"].startswith(f"Total: 0/9\ncould not read {NAME} as a notebook: ")
    assert "UnicodeDecodeError: " in res["output"]  # what reading it raised, by name
    assert res["execution_time"] == 0.0


# --- an instructor's notebook executed for nbval -------------------------------------------

VIEW = "application/vnd.jupyter.widget-view+json"


def test_execute_saves_the_outputs_without_what_changes_from_run_to_run(tmp_path):
    nb = nbformat.v4.new_notebook(
        cells=[
            # two messages on one stream: where the kernel splits them varies, so they are one
            code('import sys\n\nprint("a", end="")\nsys.stdout.flush()\nprint("b")', "p"),
            code(  # a widget's view: a fresh model id every run; its text form stays
                "from IPython.display import display\n\n"
                f'display({{"{VIEW}": {{"model_id": "m1", "version_major": 2, '
                '"version_minor": 0}, "text/plain": "Slider()"}, raw=True)',
                "w",
            ),
        ]
    )
    nb.metadata["widgets"] = {"state": "of an earlier run"}
    nb.cells[0].metadata["execution"] = {"iopub.status.busy": "2026-01-01"}
    path = tmp_path / NAME
    nbformat.write(nb, path)
    grade.execute(path)
    saved = nbformat.read(path, as_version=4)
    assert "widgets" not in saved.metadata
    assert "execution" not in saved.cells[0].metadata
    assert [(o.output_type, o.name, o.text) for o in saved.cells[0].outputs] == [
        ("stream", "stdout", "ab\n")
    ]
    (shown,) = saved.cells[1].outputs
    assert dict(shown.data) == {"text/plain": "Slider()"}


def test_execute_of_a_notebook_whose_cell_fails_raises_and_leaves_the_file(tmp_path):
    from nbclient.exceptions import CellExecutionError

    path = tmp_path / NAME
    nbformat.write(nbformat.v4.new_notebook(cells=[code("x = 1", "a"), code("1 / 0", "b")]), path)
    before = path.read_bytes()
    with pytest.raises(CellExecutionError, match="ZeroDivisionError"):
        grade.execute(path)
    assert path.read_bytes() == before


# --- a machine without a sandbox ------------------------------------------------------------


@pytest.fixture
def no_sandbox(monkeypatch):
    """This machine as one without bubblewrap: a PATH that does not lead to bwrap."""
    from tmlib.course import sandbox

    monkeypatch.setenv("PATH", str(Path(sys.executable).parent))
    sandbox.unavailable.cache_clear()  # it looks once per process
    yield grade.sandbox_problem()
    sandbox.unavailable.cache_clear()  # and again with the machine's PATH


def test_without_a_sandbox_grading_is_refused_unless_unsafe_and_then_says_so(no_sandbox, tmp_path):
    token = f"tmlib-grade-unsafe-{uuid.uuid4().hex}"
    instructor = nbformat.v4.new_notebook(
        cells=[
            code("from tmlib.course import check", "imp"),
            code(f"def spawn():\n{solution('    return 0')}", "a1"),
            code(
                RUNNING + "\n\n\n"
                'with check.exercise("8.1", points=1) as ex:\n'
                '    ex.equal(ex.ask("spawn"), 0, points=0, msg="spawn()")\n'
                f'    ex.true(running("{token}"), msg="the detached child runs")',
                "c1",
            ),
        ]
    )
    path = submit(instructor, {"a1": spawner(token)}, tmp_path)
    key = notebook.make_key(instructor, NAME)
    assert no_sandbox == "bwrap is not installed: apt-get install bubblewrap"
    refused = r"^no sandbox to grade in: bwrap is not installed: apt-get install bubblewrap "
    with pytest.raises(grade.Refused, match=refused + r"\(--unsafe grades without one\)$"):
        grade.grade_with_key(path, key)
    res = grade.grade_with_key(path, key, unsafe=True)
    warning = f"UNSAFE: graded without a sandbox ({no_sandbox})"
    assert res["extra_data"] == {"sandbox": False, "warning": warning}
    assert res["output"] == f"Total: 1/1\n{warning}"
    assert res["tests"][0]["score"] == 1.0, res["tests"][0]["output"]  # the child ran
    assert processes_with(token) == []  # and the grader ended it, with no sandbox to end it
