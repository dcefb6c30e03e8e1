"""The grader's parts that need no kernel: Gradescope's results, the scores file, the notes of a
run, which cells are checks and where the key's checks go, and the processes a run leaves.

Fast, so that mutation testing of tmlib.course.grade runs them for every mutant; the
kernel-bound part (a notebook run in a kernel, the questions a check asks) is in
tests/test_grading.py and tests/test_grading_attacks.py.
"""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from tmlib.course import grade
from tmlib.course.notebook import METADATA_KEY

# --- results.json ---------------------------------------------------------------------------


def t(name, score, max_score, output=""):
    return {"name": name, "score": score, "max_score": max_score, "output": output}


def test_results_add_up_the_tests_and_keep_gradescopes_key_order():
    tests = [t("E1", 0.1, 1.0), t("E2", 0.2, 2.5)]
    res = grade.results(tests, "cell 3 raised ValueError", 12.345)
    assert list(res) == ["score", "execution_time", "output", "tests"]
    assert res["score"] == 0.3  # 0.1 + 0.2, rounded to a millionth
    assert grade.results([t("E1", 1 / 3, 1.0), t("E2", 1 / 3, 1.0)], "", 1.0)["score"] == 0.666667
    assert res["execution_time"] == 12.3
    assert res["output"] == "Total: 0.3/3.5\ncell 3 raised ValueError"
    assert res["tests"] is tests
    assert grade.results([], "", 0.04) == {
        "score": 0,
        "execution_time": 0.0,
        "output": "Total: 0/0",
        "tests": [],
    }


def test_results_of_an_unsafe_run_say_so_in_extra_data():
    res = grade.results([t("E", 1.0, 1.0)], "", 1.0, unsafe="UNSAFE: no sandbox")
    assert res["extra_data"] == {"sandbox": False, "warning": "UNSAFE: no sandbox"}
    assert "extra_data" not in grade.results([], "", 1.0, unsafe="")


def test_results_are_written_to_a_folder_a_file_or_here(tmp_path, monkeypatch):
    res = grade.results([t("Exercise 1.1: ✓", 1.0, 1.0)], "", 1.0)
    into = grade.write_results(res, tmp_path / "new" / "deeper")
    assert into == tmp_path / "new" / "deeper"  # a path that is not a folder is the file
    deep = tmp_path / "a" / "b" / "c.json"  # folders made as deep as needed
    assert grade.write_results(res, deep) == deep and json.loads(deep.read_text()) == res
    (tmp_path / "dir").mkdir()
    assert grade.write_results(res, tmp_path / "dir") == tmp_path / "dir" / "results.json"
    monkeypatch.chdir(tmp_path)
    assert grade.write_results(res).resolve() == (tmp_path / "results.json").resolve()
    text = (tmp_path / "results.json").read_text(encoding="utf-8")
    assert text == json.dumps(res, indent=2, ensure_ascii=False) + "\n"
    assert "✓" in text  # UTF-8, as Gradescope shows it
    assert sorted(p.name for p in (tmp_path / "dir").iterdir()) == ["results.json"]


def test_results_are_written_beside_the_target_as_a_hidden_file_then_moved(tmp_path, monkeypatch):
    """The move is atomic only within one file system: the temporary is made in the target's
    folder, and hidden (a dot name), so that a reader of ``*.json`` there never picks it up."""
    moves = []
    replace = os.replace

    def spy(src, dst):
        moves.append((Path(src), Path(dst)))
        replace(src, dst)

    monkeypatch.setattr(os, "replace", spy)
    target = grade.write_results(grade.results([], "", 1.0), tmp_path)
    ((src, dst),) = moves
    assert (src.parent, dst) == (tmp_path, target)
    assert src.name.startswith(".results-")


def test_results_that_are_not_strict_json_leave_the_old_file_and_no_temporary(tmp_path):
    good = grade.results([t("E", 1.0, 1.0)], "", 1.0)
    target = grade.write_results(good, tmp_path)
    for bad in ({**good, "score": float("inf")}, {**good, "tests": [object()]}):
        with pytest.raises((ValueError, TypeError)):
            grade.write_results(bad, tmp_path)
        assert json.loads(target.read_text()) == good
        assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_the_summary_shows_each_score_and_what_went_wrong():
    res = grade.results(
        [
            t("Exercise 1.1", 4.0, 4.0, "Exercise 1.1: 4/4\n  ✓ 4/4  fine"),
            t("Exercise 1.2", 0.5, 3.0, "Exercise 1.2: 0.5/3\n  ✓ 0.5/0.5  a\n  ✗ 0/2.5  b"),
            t("Exercise 1.3", 0.0, 2.0, "check cell missing: no cell runs it\nsecond line"),
            t("Exercise 1.4", 0.0, 1.0, ""),
        ],
        "a note",
        1.0,
    )
    assert grade.summary(res).splitlines() == [
        "  4/4   Exercise 1.1",
        "0.5/3   Exercise 1.2",
        "         ✗ 0/2.5  b",
        "  0/2   Exercise 1.3",
        "         check cell missing: no cell runs it",
        "  0/1   Exercise 1.4",
        "Total: 4.5/10",
        "a note",
    ]


# --- the scores a notebook's kernel wrote ---------------------------------------------------


def test_scores_are_read_line_by_line_the_last_of_an_id_counting(tmp_path):
    path = tmp_path / "scores.jsonl"
    assert grade._read_scores(path) == {}
    lines = [
        json.dumps({"id": 1.1, "score": 1}),
        "not json",
        json.dumps({"score": 2}),  # no id
        json.dumps([1, 2]),  # not a record
        json.dumps({"id": "1.2", "score": 0}),
        json.dumps({"id": "1.1", "score": 3}),
    ]
    path.write_bytes(("\n".join(lines) + "\n").encode() + b'{"id": "\xff"}\n')
    assert grade._read_scores(path) == {
        "1.1": {"id": "1.1", "score": 3},
        "1.2": {"id": "1.2", "score": 0},
        "\ufffd": {"id": "\ufffd"},  # a byte that is not UTF-8 does not stop the rest
    }


def test_the_exercises_are_those_declared_then_those_only_found_in_cells():
    nb = nbformat.v4.new_notebook(
        cells=[
            nbformat.v4.new_code_cell('with check.exercise("2.1", points=9) as ex:\n    pass'),
            nbformat.v4.new_code_cell('with check.exercise("2.9", points=2) as ex:\n    pass'),
        ]
    )
    nb.metadata[METADATA_KEY] = {
        "exercises": [
            {"id": 2.1, "points": "3", "title": "first"},
            {"id": "2.2", "points": "many"},
            {"points": 1},
            {"id": "2.3", "points": None},
            {"id": "2.4", "points": 1},
        ]
    }
    assert grade._expected(nb) == [
        {"id": "2.1", "points": 3.0, "title": "first"},
        {"id": "2.4", "points": 1.0, "title": None},
        {"id": "2.9", "points": 2.0, "title": None, "cell": 1},
    ]
    assert grade._expected(nbformat.v4.new_notebook()) == []


def test_a_test_is_named_by_its_exercise_and_title_and_its_score_rounded():
    assert grade._test({"id": "1.1", "points": 2.0, "title": "hand"}, 1 / 3, "out") == {
        "name": "Exercise 1.1: hand",
        "score": 0.333333,
        "max_score": 2.0,
        "output": "out",
    }
    assert grade._test({"id": "1.2", "points": 1.0}, 1, "")["name"] == "Exercise 1.2"


# --- why an exercise has no score, and the run's notes -----------------------------------------


def cells(*sources):
    return nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(s) for s in sources])


def ev(error=None, timed_out=False, limit=60):
    return {"error": error, "timed_out": timed_out, "limit": limit}


def test_an_unscored_exercise_says_why():
    e = {"id": "3.1", "points": 2.0}
    found = {"3.1": {"cell": 4}}
    assert grade._unscored(e, {}, {}, None) == (
        'check cell missing: no cell runs check.exercise("3.1", ...), so this exercise '
        "scores 0. Copy the check cell back from the released notebook."
    )
    assert grade._unscored(e, found, {}, None) == (
        "not run: the run stopped before its check cell."
    )
    assert grade._unscored(e, found, {}, "the kernel died in cell 2") == (
        "not run: the kernel died in cell 2."
    )
    assert grade._unscored(e, found, {4: ev(timed_out=True, limit=2.5)}, None) == (
        "the check cell was stopped at the time limit of 2.5 s: does your code loop forever?"
    )
    assert grade._unscored(e, found, {4: ev("NameError: name 'f' is not defined")}, None) == (
        "the check cell failed: NameError: name 'f' is not defined "
        "(was a cell above it deleted, or did it fail?)"
    )
    assert grade._unscored(e, found, {4: ev("ValueError: no")}, None) == (
        "the check cell failed: ValueError: no"
    )
    assert grade._unscored(e, found, {4: ev()}, None) == (
        "the check cell ran but reported no score (did it change?)."
    )


def test_the_run_notes_name_the_cells_outside_the_checks_that_failed():
    nb = cells("x = 1", "", "while True:\n    pass", "\n  1 / 0  \n", "check", "a" * 41)
    events = {
        0: ev(),
        3: ev("ZeroDivisionError: division by zero"),
        2: ev(timed_out=True, limit=5),
        4: ev("ValueError: the check's own"),
        5: ev("KeyError"),
    }
    assert grade._run_notes(nb, events, {4}, "the kernel died in cell 6") == [
        "cell 3 ('while True:') was stopped at the time limit of 5 s.",
        "cell 4 ('1 / 0') raised ZeroDivisionError: division by zero",
        f"cell 6 ('{'a' * 37}...') raised KeyError",
        "The run stopped early: the kernel died in cell 6.",
    ]
    assert grade._run_notes(nb, {}, set(), None) == []
    assert grade._cell_name(cells("a" * 40), 0) == f"cell 1 ('{'a' * 40}')"
    assert grade._cell_name(cells("\n   \n"), 0) == "cell 1 ('')"


def test_a_cells_error_is_its_name_and_value():
    def cell(*outputs):
        return {"outputs": list(outputs)}

    err = {"output_type": "error", "ename": "KeyError", "evalue": " 'q' "}
    assert grade._cell_errors(cell({"output_type": "stream", "text": "x"}, err)) == "KeyError: 'q'"
    assert grade._cell_errors(cell({**err, "evalue": "  "})) == "KeyError"
    assert grade._cell_errors(cell({"output_type": "error"})) == "Error"
    assert grade._cell_errors(cell({"output_type": "error", "evalue": "x"})) == "Error: x"
    assert grade._cell_errors(cell({"output_type": "stream"})) is None
    assert grade._cell_errors({}) is None


def test_stream_outputs_merge_only_with_the_same_stream():
    def s(name, text):
        return {"output_type": "stream", "name": name, "text": text}

    shown = {"output_type": "display_data", "data": {}}
    merged = grade._merge_streams([s("stdout", "a"), s("stderr", "b"), s("stderr", "c"), shown])
    assert merged == [s("stdout", "a"), s("stderr", "bc"), shown]
    assert grade._merge_streams([shown, shown]) == [shown, shown]


# --- the key's checks in a submission --------------------------------------------------------


def test_a_check_asks_the_kernel_when_it_calls_ask_or_value():
    assert grade._asks('ex.near(ex.ask("f", 1), 2)')
    assert grade._asks('ex.equal(ex.value("n"), 2)')
    assert not grade._asks("ex.near(f(1), 2)")


def test_the_kernel_part_of_a_check_cell_keeps_its_helpers_and_drops_its_checks():
    source = (
        "import math\n"
        "@staticmethod\n"
        "@property\n"
        "def helper():\n"
        "    return 1\n"
        'with check.exercise("4.1", points=1) as ex:\n'
        '    ex.equal(ex.ask("f"), helper())\n'
        'with open("x") as f:\n'
        "    pass\n"
        "y = [\n"
        "    1,\n"
        "]"
    )
    assert grade._kernel_part(source) == (
        "import math\n@staticmethod\n@property\ndef helper():\n    return 1\n"
        'with open("x") as f:\n    pass\ny = [\n    1,\n]'
    )
    assert grade._kernel_part("def f(:\n") == ""
    assert grade._kernel_part('with check.exercise("4.2", points=1) as ex:\n    pass') == ""


def key_check(cell_id, after, eid):
    source = f'with check.exercise("{eid}", points=1) as ex:\n    ex.true(True)'
    return {"cell_id": cell_id, "after": after, "source": source, "exercises": [eid]}


def code(source, cell_id):
    cell = nbformat.v4.new_code_cell(source)
    cell.id = cell_id
    return cell


def test_the_keys_checks_replace_the_submissions_and_go_after_their_cells():
    nb = nbformat.v4.new_notebook(
        cells=[
            code("a = 1", "a"),
            code('with check.exercise("5.1", points=1) as ex:\n    ex.true(True)', "own"),
            code("x = 1", "k1"),  # a cell with a key check's id is the key's
            code("b = 2", "b"),
            code("c = 3", "c"),
        ]
    )
    key = {
        "checks": [
            key_check("k1", "a", "5.1"),
            key_check("k2", "a", "5.2"),  # after the same cell: after the first check
            key_check("k3", "gone", "5.3"),  # its cell deleted: where its predecessor went
            key_check("k4", "c", "5.4"),
        ]
    }
    placed_cells, placed = grade._assemble(nb, key)
    assert [c.id for c in placed_cells] == ["a", "k1", "k2", "k3", "b", "c", "k4"]
    assert {i: k["cell_id"] for i, k in placed.items()} == {1: "k1", 2: "k2", 3: "k3", 6: "k4"}
    assert placed_cells[1].source == key["checks"][0]["source"]


def test_a_key_check_whose_cell_is_gone_follows_the_check_before_it():
    nb = nbformat.v4.new_notebook(cells=[code("a = 1", "a"), code("b = 2", "b"), code("c", "c")])
    key = {"checks": [key_check("k1", "b", "6.1"), key_check("k2", "gone", "6.2")]}
    placed_cells, placed = grade._assemble(nb, key)
    assert [c.id for c in placed_cells] == ["a", "b", "k1", "k2", "c"]
    assert list(placed) == [2, 3]


def test_a_key_check_with_no_cell_to_follow_goes_to_the_end():
    nb = nbformat.v4.new_notebook(cells=[code("a = 1", "a"), code("b = 2", "b")])
    placed_cells, placed = grade._assemble(nb, {"checks": [key_check("", "gone", "6.1")]})
    assert [c.source for c in placed_cells][:2] == ["a = 1", "b = 2"]
    assert list(placed) == [2] and placed_cells[2].id  # a new id where the key had none


# --- per-student numbers ---------------------------------------------------------------------


def test_grading_a_student_of_a_key_with_numbers_needs_the_secret():
    key = {"notebook": "01_forward.ipynb", "numbers": {"name": "numbers"}}
    with pytest.raises(ValueError, match=r"^student must be a non-empty id, got ' '$"):
        grade._numbers_note(key, " ", "s" * 16)
    with pytest.raises(
        ValueError,
        match=r"^the key '01_forward.ipynb' has per-student numbers: grading student 'cd34' "
        r"needs the course secret",
    ):
        grade._numbers_note(key, "cd34", None)
    assert grade._numbers_note(key, "cd34", "s" * 16) == "Graded with the numbers of student cd34."
    assert grade._numbers_note(key, None, None) is None
    assert grade._numbers_note({"notebook": "x"}, "cd34", None) is None
    assert grade._student_seed(key, None, None) is None
    assert grade._student_seed(key, "cd34", "s" * 16) != grade._student_seed(key, "ab12", "s" * 16)


# --- what cannot be run --------------------------------------------------------------------


def test_an_unreadable_submission_scores_zero_and_says_why(tmp_path):
    path = tmp_path / "hw.ipynb"
    path.write_text("{not a notebook")
    res = grade.grade(path)
    assert res["score"] == 0 and res["tests"] == []
    assert res["output"].startswith("Total: 0/0\ncould not read hw.ipynb as a notebook: ")
    assert "NotJSONError: " in res["output"]  # what nbformat raised, by name
    assert 0 <= res["execution_time"] < 60  # the time it took, not a clock reading
    key = {"exercises": [{"id": "1.1", "points": 2, "title": "t"}, {"id": "1.2", "points": 1}]}
    res = grade.grade_with_key(path, key, unsafe=True)
    assert [(x["name"], x["score"], x["max_score"]) for x in res["tests"]] == [
        ("Exercise 1.1: t", 0.0, 2.0),
        ("Exercise 1.2", 0.0, 1.0),
    ]
    assert {x["output"] for x in res["tests"]} == {"the notebook could not be read"}
    note = res["output"].splitlines()[-1]
    assert note.startswith("could not read hw.ipynb as a notebook: ")
    problem = grade.sandbox_problem()
    assert ("extra_data" in res) == bool(problem)
    if problem:
        assert res["output"].splitlines()[1] == f"UNSAFE: graded without a sandbox ({problem})"
        with pytest.raises(grade.Refused, match=r"no sandbox to grade in: .* \(--unsafe"):
            grade.grade_with_key(path, key)


def test_a_kernel_that_will_not_start_is_tried_three_times_then_reported(tmp_path):
    tries = []

    def kernel():
        tries.append(1)
        raise OSError("no port")

    events, stopped = grade._run(cells("x = 1"), tmp_path, {}, 5, 5, None, kernel)
    assert (events, len(tries)) == ({}, 3)
    assert stopped == "the notebook could not be run: the kernel did not start (OSError: no port)"


def test_a_non_json_constant_is_refused_by_name():
    with pytest.raises(ValueError, match="^NaN is not a number JSON allows$"):
        json.loads('{"answer": NaN}', parse_constant=grade._reject_constant)


# --- the processes a run leaves ----------------------------------------------------------------


def test_the_processes_a_run_leaves_are_found_and_ended():
    known = grade._children(os.getpid())
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        assert child.pid in grade._children(os.getpid()) - known
        assert grade._children(child.pid) == set()
        grade._end_tree(known)
        assert not os.path.exists(f"/proc/{child.pid}")  # killed, and reaped: no zombie left
        assert grade._children(os.getpid()) - known == set()
    finally:
        if child.poll() is None:
            child.kill()


def _wait_for(predicate, what):
    """Wait for ``predicate()`` (a process's state, seen in /proc), up to a generous 60 s."""
    import time

    deadline = time.monotonic() + 60
    while not predicate():
        assert time.monotonic() < deadline, f"still waiting for {what}"
        time.sleep(0.01)


def _ended(pid):
    """Gone, or a zombie (an orphan waits for whichever process reaps orphans here)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat[stat.rindex(")") + 2] == "Z"


def test_a_process_whose_name_holds_a_parenthesis_is_still_found():
    """/proc/PID/stat puts the name in parentheses, and a name may hold ')' itself."""
    name = b"x) S 1 2"
    rename = f"import ctypes, time; ctypes.CDLL(None).prctl(15, {name!r}, 0, 0, 0)"  # PR_SET_NAME
    child = subprocess.Popen([sys.executable, "-c", rename + "; time.sleep(60)"])
    try:
        comm = Path(f"/proc/{child.pid}/comm")
        _wait_for(lambda: comm.read_bytes().strip() == name, "the new name")
        assert child.pid in grade._children(os.getpid())
    finally:
        child.kill()
        child.wait()


def test_a_grandchild_that_is_not_this_processs_to_reap_is_ended_too():
    """Its parent is another process: waiting for it here fails, and that must not stop the rest."""
    known = grade._children(os.getpid())
    child = subprocess.Popen(
        [sys.executable, "-c", "import subprocess, sys, time; "
         "subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)']); time.sleep(60)"]
    )  # fmt: skip
    try:
        _wait_for(lambda: grade._children(child.pid), "the grandchild")
        (grandchild,) = grade._children(child.pid)
        grade._end_tree(known)
        _wait_for(lambda: _ended(grandchild), "the grandchild's end")
        assert not os.path.exists(f"/proc/{child.pid}")  # the child killed and reaped here
    finally:
        if child.poll() is None:
            child.kill()


def test_while_on_this_process_is_the_subreaper_of_its_orphans():
    prctl = ctypes.CDLL(None, use_errno=True).prctl
    state = ctypes.c_int(-1)

    def subreaper():
        prctl(37, ctypes.byref(state), 0, 0, 0)  # PR_GET_CHILD_SUBREAPER
        return state.value

    grade._subreaper(True)
    try:
        assert subreaper() == 1
    finally:
        grade._subreaper(False)
    assert subreaper() == 0
