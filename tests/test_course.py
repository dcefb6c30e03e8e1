"""tmlib.course: checks, the student release and the grader, in real Jupyter kernels.

The notebook tests run notebooks/01_forward_kinematics.ipynb itself: as written
(full marks), as released (zero, and nothing crashes), with wrong answers
(partial credit with the right message), and with a crash and a deleted check
cell. Small made-up notebooks cover the hangs.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from tmlib import joints
from tmlib.course import check, cli, grade, notebook

ROOT = Path(__file__).resolve().parents[1]
NB01 = ROOT / "notebooks" / "01_forward_kinematics.ipynb"
POINTS_01 = 18.0


def _code(source):
    return nbformat.v4.new_code_cell(source)


def _cell_index(nb, text):
    hits = [i for i, c in enumerate(nb.cells) if text in c.source]
    assert len(hits) == 1, f"{text!r} is in cells {hits}"
    return hits[0]


def _replace(nb, old, new):
    i = _cell_index(nb, old)
    nb.cells[i].source = nb.cells[i].source.replace(old, new)


def _by_name(res):
    return {t["name"].split(":")[0]: t for t in res["tests"]}


# --- checks, without a kernel --------------------------------------------------------


def _run_check(capsys, body, points=3):
    with check.exercise("9.9", points=points) as ex:
        body(ex)
    return ex, capsys.readouterr().out


def test_partial_credit_names_the_mistake(capsys):
    def body(ex):
        ex.near(17.8, 17.8, points=1, msg="x")
        ex.near(0.0, 7.68, points=2, msg="z", mistakes={"did you add H?": 0.0})

    ex, out = _run_check(capsys, body)
    assert ex.score == 1.0
    assert out.splitlines()[0] == "Exercise 9.9: 1/3"
    assert "✗ 0/2  z is off by 7.68 (got 0): did you add H?" in out


def test_a_mistake_is_only_named_when_it_was_made(capsys):
    def body(ex):
        ex.near(5.0, 7.68, points=3, msg="z", hint="look at Eqn 6", mistakes={"add H": 0.0})

    _, out = _run_check(capsys, body)
    assert out.rstrip().endswith("(got 5): look at Eqn 6")
    assert "add H" not in out


def test_arrays_report_the_worst_entry_and_wrong_shapes(capsys):
    def body(ex):
        ex.near([1.0, 2.0, 3.5], [1.0, 2.0, 3.0], points=1, msg="v")
        ex.near([1.0, 2.0], [1.0, 2.0, 3.0], points=1, msg="w")
        ex.near("abc", 1.0, points=1, msg="s")

    ex, out = _run_check(capsys, body)
    assert ex.score == 0
    assert "v is off by up to 0.5 (worst at index 2: got 3.5, expected 3)" in out
    assert "w: expected shape (3,), got shape (2,)" in out
    assert "s: expected a number, got str 'abc'" in out


def test_stubs_score_zero_as_not_done(capsys):
    def stub():
        raise NotImplementedError("Exercise 9.9: write stub")

    def body(ex):
        ex.equal(..., 200, points=1, msg="follow")
        ex.near(stub(), 1.0, points=2, msg="never reached")

    ex, out = _run_check(capsys, body)
    assert ex.score == 0
    assert out.splitlines() == [
        "Exercise 9.9: 0/3 (not done yet)",
        "  ✗ 0/1  follow: not done yet",
        "  ✗ 0/2  not done yet: Exercise 9.9: write stub",
    ]


def test_an_error_keeps_what_was_earned_and_says_where(capsys):
    def joint_angle(steps):
        return steps.upper()

    def body(ex):
        ex.true(True, points=1, msg="warm-up")
        ex.near(joint_angle(3), 1.0, points=2, msg="angle")

    ex, out = _run_check(capsys, body)
    assert ex.score == 1.0
    assert "✗ 0/2  your code raised AttributeError: 'int' object has no attribute 'upper'" in out
    assert "(in joint_angle, line " in out


def test_an_error_inside_tmlib_is_placed_in_the_students_code(capsys):
    # the student's function is in a cell of its own, as in a notebook (an error reached from
    # the check's own cell alone is the check's: tests/test_check_failed.py)
    student = "def pitch_roll(j4, j5):\n    return joints.steps_to_angles([j4, j5])[3:5]\n"
    ns = {"joints": joints}
    exec(compile(student, "<cell 2>", "exec"), ns)  # raises inside tmlib.joints when called
    pitch_roll = ns["pitch_roll"]

    def body(ex):
        ex.near(pitch_roll(384, 384), [-1.5708, 0.0], points=3, msg="(P, R)")

    _, out = _run_check(capsys, body)
    assert "raised BadValue: motor steps must be 6 numbers" in out
    assert "(in pitch_roll, line " in out


def test_points_that_do_not_add_up_are_the_instructors_error():
    with pytest.raises(ValueError, match="worth 3 points but its checks add up to 2"):
        with check.exercise("9.9", points=3) as ex:
            ex.true(True, points=2, msg="half")
    with pytest.raises(ValueError, match="positive number of points"):
        check.exercise("9.9", points=0)


def test_scores_go_to_the_file_the_environment_names(tmp_path, monkeypatch, capsys):
    scores = tmp_path / "scores.jsonl"
    monkeypatch.setenv(check.SCORES_ENV, str(scores))
    with check.exercise("9.1", points=2, title="t") as ex:
        ex.equal(1, 1, points=2, msg="one")
    with pytest.raises(KeyboardInterrupt):  # the grader's interrupt: recorded, then passed on
        with check.exercise("9.2", points=1) as ex:
            raise KeyboardInterrupt
    first, second = (json.loads(line) for line in scores.read_text().splitlines())
    assert first == {
        "id": "9.1",
        "title": "t",
        "score": 2.0,
        "max_score": 2.0,
        "output": "Exercise 9.1 (t): 2/2\n  ✓ 2/2  one is right",
    }
    assert second["score"] == 0 and "stopped by KeyboardInterrupt" in second["output"]
    monkeypatch.delenv(check.SCORES_ENV)
    with check.exercise("9.3", points=1) as ex:
        ex.true(True, msg="x")
    assert len(scores.read_text().splitlines()) == 2


# --- finding exercises, releasing ---------------------------------------------------


def _instructor_nb():
    return nbformat.v4.new_notebook(
        cells=[
            _code("%matplotlib inline\nfrom tmlib.course import check"),
            _code(
                "# NBVAL_IGNORE_OUTPUT\ndef f(x):\n"
                '    """Doc."""\n    ### BEGIN SOLUTION\n    return 2 * x\n    ### END SOLUTION'
            ),
            _code("y0 = 1\n### BEGIN SOLUTION\nanswer = 42\nother: int = 7\n### END SOLUTION"),
            nbformat.v4.new_markdown_cell("Why?\n### BEGIN SOLUTION\nBecause.\n### END SOLUTION"),
            _code(
                'with check.exercise("2.1", points=3, title="f and answer") as ex:\n'
                "    ex.near(f(1), 2, points=2)\n    ex.equal(answer, 42)"
            ),
        ]
    )


def test_exercises_are_read_from_the_check_cells():
    nb = _instructor_nb()
    assert notebook.exercises(nb) == [
        {"id": "2.1", "points": 3.0, "title": "f and answer", "cell": 4}
    ]
    broken = nbformat.v4.new_notebook(
        cells=[_code('with check.exercise("3.2", points=2) as ex:\n')]
    )
    assert notebook.exercises(broken) == [{"id": "3.2", "points": 2.0, "title": None, "cell": 0}]


def test_release_stubs_solutions_and_clears_outputs():
    nb = _instructor_nb()
    nb.cells[1].outputs = [nbformat.v4.new_output("stream", text="4\n")]
    nb.cells[1].execution_count = 3
    nb.metadata["widgets"] = {"state": {}}
    student = notebook.release_notebook(nb)
    assert student.cells[1].source == (
        'def f(x):\n    """Doc."""\n    raise NotImplementedError("Exercise 2.1: write f")'
    )
    assert student.cells[2].source == (
        "y0 = 1\nanswer = ...  # Exercise 2.1: your answer here\n"
        "other = ...  # Exercise 2.1: your answer here"
    )
    assert student.cells[3].source == "Why?\n*Your answer here.*"
    assert student.cells[1].outputs == [] and student.cells[1].execution_count is None
    assert "widgets" not in student.metadata
    assert student.metadata["tmlib_course"] == {
        "exercises": [{"id": "2.1", "points": 3.0, "title": "f and answer"}]
    }
    assert nb.cells[1].outputs, "the instructor's notebook is left as it was"
    nbformat.validate(student)


@pytest.mark.parametrize(
    "source, message",
    [
        ("### BEGIN SOLUTION\nx = 1", "line 1 has no '### END SOLUTION'"),
        ("x = 1\n### END SOLUTION", "line 2 has no '### BEGIN SOLUTION'"),
        ("### BEGIN SOLUTION\n### BEGIN SOLUTION\n### END SOLUTION", "inside the solution"),
    ],
)
def test_unbalanced_markers_are_refused(source, message):
    nb = nbformat.v4.new_notebook(cells=[_code("x = 0"), _code(source)])
    with pytest.raises(ValueError, match=f"cell 1: .*{message}"):
        notebook.release_notebook(nb)


def test_release_refuses_to_overwrite_the_solutions(tmp_path):
    nbformat.write(_instructor_nb(), tmp_path / "02_x.ipynb")
    with pytest.raises(ValueError, match="would overwrite the instructor's notebooks"):
        notebook.release(tmp_path, tmp_path)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no notebooks"):
        notebook.release(tmp_path / "empty", tmp_path / "elsewhere")


# --- results ----------------------------------------------------------------------------


def test_results_keep_a_stable_key_order(tmp_path):
    tests = [grade._test({"id": "1.1", "points": 4.0, "title": "t"}, 2.5, "half")]
    res = grade.results(tests, "cell 3 raised ZeroDivisionError: division by zero", 1.23)
    written = grade.write_results(res, tmp_path)
    assert written == tmp_path / "results.json"
    text = written.read_text()
    loaded = json.loads(text)
    assert list(loaded) == ["score", "execution_time", "output", "tests"]
    assert list(loaded["tests"][0]) == ["name", "score", "max_score", "output"]
    assert loaded["score"] == 2.5 and loaded["tests"][0]["name"] == "Exercise 1.1: t"
    assert loaded["output"].startswith("Total: 2.5/4\ncell 3 raised")
    assert grade.write_results(res, tmp_path / "a" / "r.json").read_text() == text


# --- notebook 01 in real kernels ----------------------------------------------------------


@pytest.fixture(scope="module")
def solution():
    return nbformat.read(NB01, as_version=4)


def _grade_nb(nb, tmp_path, name="submission.ipynb", **limits):
    path = tmp_path / name
    nbformat.write(nb, path)
    return grade.grade(path, **limits)


def test_the_solution_scores_full_marks(solution, tmp_path):
    res = _grade_nb(solution, tmp_path)
    assert res["output"] == f"Total: {POINTS_01:g}/{POINTS_01:g}", res  # and no cell failed
    assert res["score"] == POINTS_01
    assert [t["name"].split(":")[0] for t in res["tests"]] == [
        f"Exercise 1.{i}" for i in range(1, 6)
    ]
    for t in res["tests"]:
        assert t["score"] == t["max_score"] > 0, t
        assert "✗" not in t["output"]


def test_the_release_has_no_solutions_and_scores_zero_without_crashing(solution, tmp_path):
    written = notebook.release(NB01, tmp_path / "release")
    assert written == [tmp_path / "release" / NB01.name]
    student = nbformat.read(written[0], as_version=4)
    text = "\n".join(c.source for c in student.cells)
    assert notebook.BEGIN not in text and "NBVAL_IGNORE_OUTPUT" not in text
    assert "(j6 - j3) / arm.GRIP_STEPS_PER_INCH" not in text
    assert "follow = numbers.elbow_move" not in text
    assert all(not c.get("outputs") for c in student.cells)
    res = grade.grade(written[0])
    assert res["output"] == f"Total: 0/{POINTS_01:g}", res  # no cell raised
    assert res["score"] == 0 and len(res["tests"]) == 5
    for t in res["tests"]:
        assert "(not done yet)" in t["output"].splitlines()[0], t


@pytest.fixture(scope="module")
def flawed(solution, tmp_path_factory):
    """Notebook 01 handed in with three wrong answers, a deleted check cell and a crash."""
    nb = nbformat.from_dict(json.loads(json.dumps(solution)))
    nb.metadata["tmlib_course"] = notebook.release_notebook(nb).metadata["tmlib_course"]
    _replace(nb, '"elbow": -1}', '"elbow": 1}')  # a sign slip on one motor
    _replace(nb, "follow = numbers.elbow_move", "follow = 0")  # the hand motor left alone
    _replace(  # math.sin: right for numbers, a TypeError for arrays
        nb,
        "    z = arm.H + arm.L",
        "    import math\n    z = arm.H + arm.L * math.sin(theta2) + 0 * arm.L",
    )
    del nb.cells[_cell_index(nb, 'check.exercise("1.2"')]
    nb.cells.insert(_cell_index(nb, "def forward_xyz") + 1, _code("1 / 0"))
    res = _grade_nb(nb, tmp_path_factory.mktemp("flawed"))
    return res, _by_name(res)


def test_wrong_answers_score_partial_credit_with_the_right_message(flawed):
    _, tests = flawed
    assert tests["Exercise 1.1"]["score"] == 2
    assert (
        "✗ 0/1  elbow at 1159 half-steps is off by 3.503 (got 1.751): "
        "check the sign: Eqns 2-3 say theta = -J" in tests["Exercise 1.1"]["output"]
    )
    assert tests["Exercise 1.3"]["score"] == 2
    assert (
        "the hand motor must move too: its cable runs over the elbow"
        in (tests["Exercise 1.3"]["output"])
    )
    assert tests["Exercise 1.4"]["score"] == 3  # scalars pass; the array case raises
    assert "your code raised TypeError" in tests["Exercise 1.4"]["output"]
    assert "(in forward_xyz, line " in tests["Exercise 1.4"]["output"]
    assert tests["Exercise 1.5"]["score"] == 4


def test_a_crash_and_a_deleted_check_still_give_results(flawed):
    res, tests = flawed
    assert res["score"] == POINTS_01 - 2 - 1 - 1 - 3  # 1.1, 1.3, 1.4 partial; 1.2 gone
    assert tests["Exercise 1.2"]["score"] == 0
    assert tests["Exercise 1.2"]["output"].startswith("check cell missing")
    assert "raised ZeroDivisionError: division by zero" in res["output"]
    assert tests["Exercise 1.4"]["score"] == 3  # graded after the crash: the run went on


# --- hangs ----------------------------------------------------------------------------------


def _hanging_nb(hang_source):
    nb = nbformat.v4.new_notebook(
        cells=[
            _code("from tmlib.course import check"),
            _code(hang_source),
            _code('with check.exercise("8.1", points=1) as ex:\n    ex.equal(spin(), 1)'),
            _code('with check.exercise("8.2", points=2) as ex:\n    ex.equal(1 + 1, 2, points=2)'),
        ]
    )
    nb.metadata["tmlib_course"] = {
        "exercises": [{"id": "8.1", "points": 1}, {"id": "8.2", "points": 2}]
    }
    return nb


def test_a_hanging_cell_is_interrupted_and_the_rest_graded(tmp_path):
    nb = _hanging_nb("def spin():\n    while True:\n        pass")
    path = tmp_path / "hang.ipynb"
    nbformat.write(nb, path)
    out = tmp_path / "results"
    out.mkdir()
    run = subprocess.run(
        [
            str(Path(sys.executable).with_name("tmlib-course")),
            "grade",
            str(path),
            "--out",
            str(out),
            "--cell-timeout",
            "5",
            "--timeout",
            "60",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    res = json.loads((out / "results.json").read_text())
    tests = _by_name(res)
    assert tests["Exercise 8.1"]["score"] == 0
    assert "stopped by KeyboardInterrupt" in tests["Exercise 8.1"]["output"]
    assert "stopped at the time limit of 5 s" in tests["Exercise 8.1"]["output"]
    assert tests["Exercise 8.2"]["score"] == 2
    assert "Total: 2/3" in run.stdout and "results written to" in run.stdout


def test_a_kernel_that_ignores_interrupts_is_stopped_at_the_total_limit(tmp_path):
    nb = _hanging_nb(
        "import signal\n\n\ndef spin():\n    signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
        "    while True:\n        pass"
    )
    res = _grade_nb(nb, tmp_path, cell_timeout=3, total_timeout=6)
    tests = _by_name(res)
    assert res["score"] == 0
    assert "stopped at the total time limit of 6 s, in cell 3 ('with check" in res["output"]
    assert tests["Exercise 8.2"]["output"].startswith("not run: the kernel was stopped")


def test_a_dead_kernel_is_reported_and_later_exercises_score_zero(tmp_path):
    nb = _hanging_nb("import os\n\n\ndef spin():\n    return 1")
    nb.cells.insert(3, _code("os._exit(3)"))
    res = _grade_nb(nb, tmp_path)
    tests = _by_name(res)
    assert tests["Exercise 8.1"]["score"] == 1
    died = "the kernel died in cell 4 ('os._exit(3)')"
    assert tests["Exercise 8.2"]["output"] == f"not run: {died}."
    assert res["output"].endswith(f"The run stopped early: {died}.")


# --- the command line -------------------------------------------------------------------------


def test_release_on_the_command_line(tmp_path, capsys):
    assert cli.main(["release", str(NB01), str(tmp_path / "out")]) == 0
    assert capsys.readouterr().out == f"released {tmp_path / 'out' / NB01.name}\n"
    assert cli.main(["release", str(tmp_path / "nothing"), str(tmp_path / "out")]) == 1
    assert "is neither a directory of notebooks nor a notebook" in capsys.readouterr().err


def test_execute_saves_outputs_without_timings_and_keeps_a_failing_notebook(tmp_path, capsys):
    good, bad = tmp_path / "good.ipynb", tmp_path / "bad.ipynb"
    cells = [_code("print(6 * 7)"), _code("import ipywidgets\nipywidgets.IntSlider(value=3)")]
    nbformat.write(nbformat.v4.new_notebook(cells=cells), good)
    nbformat.write(nbformat.v4.new_notebook(cells=[_code("1 / 0")]), bad)
    before = bad.read_text()
    assert cli.main(["execute", str(good)]) == 0
    first = good.read_text()
    printed, slider = nbformat.read(good, as_version=4).cells
    assert printed.outputs[0]["text"] == "42\n" and "execution" not in printed.metadata
    assert list(slider.outputs[0]["data"]) == ["text/plain"]  # the view's model id is gone
    assert cli.main(["execute", str(good)]) == 0
    assert good.read_text() == first  # nothing changes from run to run
    assert cli.main(["execute", str(bad)]) == 1
    assert "ZeroDivisionError" in capsys.readouterr().err
    assert bad.read_text() == before


def test_the_checks_import_light():
    code = "import sys, tmlib.course.check; print({'nbclient', 'nbformat'} & set(sys.modules))"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert run.stdout == "set()\n"


def test_a_kernel_that_never_starts_gives_results_that_say_so(tmp_path, monkeypatch):
    broken = tmp_path / "broken-site"
    broken.mkdir()
    (broken / "sitecustomize.py").write_text('raise SystemExit("no kernel today")\n')
    monkeypatch.setenv("PYTHONPATH", str(broken))  # the kernel inherits it; this process is up
    res = _grade_nb(_hanging_nb("def spin():\n    return 1"), tmp_path, total_timeout=60)
    assert res["score"] == 0 and len(res["tests"]) == 2
    assert "the notebook could not be run: the kernel did not start" in res["output"]
    assert all(t["output"].startswith("not run:") for t in res["tests"])


def test_the_old_name_close_still_checks_for_one_release(capsys):
    with check.exercise("9.8", points=1) as ex:
        ex.close(1.0, 1.0, msg="x")
    assert ex.score == 1.0 and "✓ 1/1  x is right" in capsys.readouterr().out
