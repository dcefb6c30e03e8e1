"""Check cells in this process: scores, verdict lines, caps, mistakes, limits, and the hints
of a kernel whose cells changed since they ran.

Fast (no kernel process): what tests/test_check_feedback.py sees in a real kernel of its
own, here with ipykernel's in-process kernel (a real IPython kernel shell, with its
history), so that every line of ``tmlib.course.check`` runs where mutation testing sees it.
Each verdict is compared line for line: it is what the student reads and acts on.
"""

from __future__ import annotations

import json
import os

import nbformat
import numpy as np
import pytest

from tmlib.course import answers, check

# --- opening an exercise --------------------------------------------------------------------


@pytest.mark.parametrize("bad", ["", "   ", 1.2, None])
def test_an_exercise_id_must_be_a_non_empty_string(bad):
    with pytest.raises(ValueError, match=r"non-empty string like '1\.2', not " + repr(bad)):
        check.exercise(bad, points=1)


@pytest.mark.parametrize("bad", [0, -1, "3", None])
def test_an_exercise_must_be_worth_a_positive_number_of_points(bad):
    with pytest.raises(ValueError, match=r"exercise 4\.2 must be worth a positive number"):
        check.exercise("4.2", points=bad)


def test_the_smallest_positive_worth_is_accepted(capsys):
    with check.exercise("4.3", points=0.25, title="a quarter") as ex:
        ex.true(True, points=0.25, msg="it holds")
    assert (
        capsys.readouterr().out == "Exercise 4.3 (a quarter): 0.25/0.25\n  ✓ 0.25/0.25  it holds\n"
    )


# --- near: numbers and arrays within a tolerance ---------------------------------------------


def lines(ex):
    return ex.verdict().splitlines()[1:]


def test_near_accepts_an_error_of_exactly_its_default_tolerance_and_refuses_just_past(capsys):
    # 0 and 1e-6 differ by exactly 1e-6 in floating point: the limit is inclusive.
    with check.exercise("5.1", points=2) as ex:
        ex.near(1e-6, 0.0)
        ex.near(1.1e-6, 0.0)
    assert lines(ex) == [
        "  ✓ 1/1  the answer is right",
        "  ✗ 0/1  the answer is off by 1.1e-06 (got 1.1e-06)",
    ]
    assert ex.score == 1


def test_near_with_a_tolerance_of_its_own(capsys):
    with check.exercise("5.2", points=3) as ex:
        ex.near(2.05, 2.0, tol=0.05, msg="a", points=1)
        ex.near(2.051, 2.0, tol=0.05, msg="b", points=2, reveal=True)
    assert lines(ex) == [
        "  ✓ 1/1  a is right",
        "  ✗ 0/2  b is off by 0.051 (got 2.051, expected 2)",
    ]


def test_near_names_the_worst_entry_of_a_matrix(capsys):
    with check.exercise("5.3", points=1) as ex:
        ex.near([[1.0, 2.0], [5.0, 4.0]], [[1.0, 2.0], [4.0, 4.0]], msg="M")
    assert lines(ex) == ["  ✗ 0/1  M is off by up to 1 (worst at index (1, 0): got 5, expected 4)"]


def test_near_names_the_worst_entry_of_a_vector_by_its_index(capsys):
    with check.exercise("5.31", points=1) as ex:
        ex.near([1.0, 2.5, 2.1], [1.0, 2.0, 2.0], tol=0.01, msg="(x, y, z)")
    assert lines(ex) == [
        "  ✗ 0/1  (x, y, z) is off by up to 0.5 (worst at index 1: got 2.5, expected 2)"
    ]


def test_near_of_empty_arrays_is_right(capsys):
    with check.exercise("5.4", points=1) as ex:
        ex.near([], np.zeros(0), msg="no points")
    assert lines(ex) == ["  ✓ 1/1  no points is right"]


def test_near_says_what_kind_of_answer_it_wanted(capsys):
    with check.exercise("5.5", points=4) as ex:
        ex.near("abc", 1.0, msg="x")
        ex.near(answers.Opaque("Symbol"), [1.0, 2.0], msg="p")
        ex.near([1.0, 2.0], 1.0, msg="y")
        ex.near(1.0, [1.0, 2.0], msg="q")
    assert lines(ex) == [
        "  ✗ 0/1  x: expected a number, got str 'abc'",
        "  ✗ 0/1  p: expected numbers of shape (2,), got Symbol <Symbol>",
        "  ✗ 0/1  y: expected a single number, got shape (2,)",
        "  ✗ 0/1  q: expected shape (2,), got a single number",
    ]


def test_near_refuses_nan_and_infinity(capsys):
    with check.exercise("5.6", points=2) as ex:
        ex.near(float("nan"), float("nan"), msg="x")
        ex.near([1.0, np.inf], [1.0, 2.0], msg="v")
    assert lines(ex) == [
        "  ✗ 0/1  x: got nan, which is not a number",
        "  ✗ 0/1  v: got [1, inf], which is not a number",
    ]


@pytest.mark.parametrize("unfinished", [None, ...])
def test_an_answer_left_as_none_or_ellipsis_is_not_done(unfinished, capsys):
    with check.exercise("5.7", points=3) as ex:
        ex.near(unfinished, 1.0, msg="a")
        ex.equal(unfinished, 1, msg="b")
        ex.true(unfinished, msg="c")
    assert ex.verdict().splitlines() == [
        "Exercise 5.7: 0/3 (not done yet)",
        "  ✗ 0/1  a: not done yet",
        "  ✗ 0/1  b: not done yet",
        "  ✗ 0/1  c: not done yet",
    ]


def test_part_done_work_is_not_called_not_done(capsys):
    with check.exercise("5.8", points=2) as ex:
        ex.near(None, 1.0, msg="a")
        ex.near(1.0, 1.0, msg="b")
    assert ex.verdict().splitlines()[0] == "Exercise 5.8: 1/2"


def test_close_is_near_under_its_old_name(capsys):
    with check.exercise("5.9", points=2) as ex:
        ex.close(3.0, 3.0, tol=0.1, points=1, msg="x")
        ex.close(3.2, 3.0, 0.1, 1, "y", "too far")
    assert lines(ex) == ["  ✓ 1/1  x is right", "  ✗ 0/1  y is off by 0.2 (got 3.2): too far"]


# --- named mistakes and hints ------------------------------------------------------------------


def test_a_named_mistake_is_met_within_the_tolerance_and_only_there(capsys):
    # rtol is 0: an answer 1 % from the named mistake of 50 is not that mistake.
    deg = {"that is degrees": 50.0}
    with check.exercise("6.1", points=3) as ex:
        ex.near(50.0009, 0.8727, tol=1e-3, msg="a", mistakes=deg, hint="radians?")
        ex.near(50.5, 0.8727, tol=1e-3, msg="b", mistakes=deg, hint="radians?")
        ex.near(50.0011, 0.8727, tol=1e-3, msg="c", mistakes=deg)
    assert lines(ex) == [
        "  ✗ 0/1  a is off by 49.13 (got 50): that is degrees",
        "  ✗ 0/1  b is off by 49.63 (got 50.5): radians?",
        "  ✗ 0/1  c is off by 49.13 (got 50)",
    ]


def test_a_mistake_of_another_shape_is_not_met(capsys):
    # [1, 1] is not "the scalar 1", though numpy would broadcast one to the other.
    with check.exercise("6.2", points=1) as ex:
        ex.near([1.0, 1.0], [2.0, 2.0], mistakes={"one": 1.0}, hint="h", msg="v")
    assert lines(ex)[0].endswith("expected 2): h")


def test_a_mistake_that_is_no_number_is_passed_over_for_the_next(capsys):
    mistakes = {"a word": "fifty", "degrees": 50.0}
    with check.exercise("6.3", points=2) as ex:
        ex.near(50.0, 0.87, tol=1e-3, mistakes=mistakes, msg="x")
        ex.equal(7, 3, mistakes={"seven": 7, "also seven": 7}, msg="n")
    assert lines(ex) == [
        "  ✗ 0/1  x is off by 49.13 (got 50): degrees",
        "  ✗ 0/1  n is 7, not the right value: seven",
    ]


# --- equal and true ------------------------------------------------------------------------------


def test_equal_shows_the_expected_text_but_not_the_expected_number(capsys):
    with check.exercise("7.1", points=6) as ex:
        ex.equal("up", "down", msg="elbow")
        ex.equal(299, 300, msg="steps")
        ex.equal(299, 300, msg="shown", reveal=True)
        ex.equal((1, 2), [1, 2], msg="pair")
        ex.equal([1, 2, 3, 4, 5, 6, 7], [0] * 7, msg="seven")
        ex.equal(1, 2)
    assert lines(ex) == [
        "  ✗ 0/1  elbow is 'up', expected 'down'",
        "  ✗ 0/1  steps is 299, not the right value",
        "  ✗ 0/1  shown is 299, expected 300",
        "  ✓ 1/1  pair is right",
        "  ✗ 0/1  seven is an array of shape (7,), expected an array of shape (7,)",
        "  ✗ 0/1  the answer is 1, not the right value",
    ]


def test_equal_of_ragged_lists_and_of_things_that_do_not_compare(capsys):
    class NoCompare:
        def __eq__(self, other):
            raise TypeError("no")

        def __repr__(self):
            return "NoCompare()"

    with check.exercise("7.2", points=3) as ex:
        ex.equal([[0], [0, 1]], [[0], [0, 1]], msg="same")
        ex.equal([[1], [0, 1]], [[0], [0, 1]], msg="ragged", hint="h")
        ex.equal(NoCompare(), [[0], [1, 2]], msg="odd")
    assert lines(ex) == [
        "  ✓ 1/1  same is right",
        "  ✗ 0/1  ragged is [[1], [0, 1]], expected [[0], [0, 1]]: h",
        "  ✗ 0/1  odd is NoCompare(), expected [[0], [1, 2]]",
    ]


def test_a_long_answer_is_cut_at_60_characters(capsys):
    at_60, at_61 = "a" * 58, "a" * 59  # repr adds the two quotes
    with check.exercise("7.3", points=2) as ex:
        ex.equal(at_60, "b", msg="x")
        ex.equal(at_61, "b", msg="y")
    assert lines(ex) == [
        f"  ✗ 0/1  x is '{at_60}', expected 'b'",
        f"  ✗ 0/1  y is '{'a' * 56}..., expected 'b'",
    ]


def test_six_numbers_are_listed_and_seven_are_a_shape(capsys):
    with check.exercise("7.4", points=2) as ex:
        ex.equal(np.arange(6), np.ones(6), msg="six")
        ex.equal(np.array([[True, False]]), np.ones((1, 2)), msg="bools")
    assert lines(ex) == [
        "  ✗ 0/1  six is [0, 1, 2, 3, 4, 5], expected [1, 1, 1, 1, 1, 1]",
        "  ✗ 0/1  bools is [1, 0], expected [1, 1]",
    ]


def test_true_holds_only_when_every_entry_does(capsys):
    with check.exercise("7.5", points=3) as ex:
        ex.true(np.array([True, True]), msg="all in range")
        ex.true(np.array([True, False]), msg="both in range", hint="the elbow?")
        ex.true(False, msg="reachable")
    assert lines(ex) == [
        "  ✓ 1/1  all in range",
        "  ✗ 0/1  both in range: not so: the elbow?",
        "  ✗ 0/1  reachable: not so",
    ]


# --- points: the caps and the sums -------------------------------------------------------------


@pytest.mark.parametrize("bad", [-0.5, "1", None])
def test_a_sub_check_may_not_be_worth_a_negative_or_non_number(bad):
    ex = check.Exercise("8.1", points=1)
    with pytest.raises(ValueError, match="a sub-check's points must be a number >= 0, not "):
        ex.true(True, points=bad)


def test_a_sub_check_worth_nothing_is_allowed(capsys):
    with check.exercise("8.2", points=1) as ex:
        ex.true(True, points=0, msg="a hint only")
        ex.true(True, msg="counted")
    assert lines(ex) == ["  ✓ 0/0  a hint only", "  ✓ 1/1  counted"]


def test_checks_adding_up_to_less_than_the_points_are_the_check_cells_error(capsys):
    ex = check.Exercise("8.3", points=2)
    with pytest.raises(
        ValueError, match="^exercise 8.3 is worth 2 points but its checks add up to 1$"
    ):
        with ex:
            ex.true(True)


def test_fractions_that_add_up_in_floating_point_are_accepted(capsys):
    with check.exercise("8.4", points=0.3) as ex:
        for _ in range(3):
            ex.true(True, points=0.1)  # 0.1 * 3 is 0.30000000000000004
    assert ex.score == 0.3
    assert ex.verdict().splitlines()[0] == "Exercise 8.4: 0.3/0.3"


def test_hidden_checks_take_the_points_left_and_none_when_nothing_is_left(capsys):
    with check.exercise("8.5", points=3) as ex:
        ex.hidden()
    assert ex.verdict().splitlines() == [
        "Exercise 8.5: 0/3",
        "  · ?/3  hidden checks, which the grader runs",
    ]
    with check.exercise("8.6", points=1) as ex:
        ex.hidden()
        ex.true(True)
    assert ex.verdict().splitlines() == ["Exercise 8.6: 1/1", "  ✓ 1/1  the property"]


def test_hidden_checks_do_not_excuse_claiming_more_than_the_points(capsys):
    ex = check.Exercise("8.7", points=1)
    with pytest.raises(ValueError, match="worth 1 points but its checks add up to 2"):
        with ex:
            ex.hidden()
            ex.true(True, points=2)


# --- how an exercise ends --------------------------------------------------------------------


def end(error):
    """The verdict of an exercise worth 3 that earned 1, then met ``error``."""
    with check.exercise("9.1", points=3) as ex:
        ex.true(True)
        raise error
    return ex.verdict().splitlines()


def test_a_stub_is_not_done_yet_with_its_message_if_it_has_one(capsys):
    assert end(NotImplementedError("write f")) == [
        "Exercise 9.1: 1/3 (not done yet)",
        "  ✓ 1/1  the property",
        "  ✗ 0/2  not done yet: write f",
    ]
    assert end(NotImplementedError())[-1] == "  ✗ 0/2  not done yet"


def test_what_the_grader_raises_is_reported_and_the_run_goes_on(capsys):
    assert end(check.StudentError("ValueError: bad (in f, line 2)"))[-1] == (
        "  ✗ 0/2  your code raised ValueError: bad (in f, line 2)"
    )
    assert end(check.Stopped("f ran past 3 s"))[-1] == (
        "  ✗ 0/2  stopped at the time limit before the checks finished (f ran past 3 s)"
    )
    assert end(check.NotRun("run the cell that defines it"))[-1] == (
        "  ✗ 0/2  run the cell that defines it"
    )
    assert end(check.StudentError("x"))[0] == "Exercise 9.1: 1/3"


@pytest.mark.parametrize("stop", [KeyboardInterrupt, SystemExit])
def test_an_interrupt_is_reported_and_goes_on_up(stop, capsys):
    with pytest.raises(stop):
        end(stop())
    assert capsys.readouterr().out.splitlines()[-1] == (
        f"  ✗ 0/2  stopped by {stop.__name__} before the checks finished"
    )


def test_an_error_in_the_students_code_says_where(capsys):
    ns = {}
    exec(compile("def forward(q):\n    x = 1\n    return q / 0\n", "<cell 3>", "exec"), ns)
    assert end_with(lambda: ns["forward"](1.0)) == (
        "  ✗ 0/2  your code raised ZeroDivisionError: float division by zero (in forward, line 3)"
    )
    top = compile("y = 2\nraise KeyError('q')\n", "<cell 4>", "exec")
    assert end_with(lambda: exec(top, {})) == ("  ✗ 0/2  your code raised KeyError: 'q' (line 2)")


def end_with(call):
    with check.exercise("9.2", points=3) as ex:
        ex.true(True)
        call()
    return ex.verdict().splitlines()[-1]


def test_an_error_inside_the_library_is_placed_in_the_code_that_called_it():
    import json as stdlib_json

    from tmlib.kinematics import cart_cmd

    try:
        stdlib_json.loads("{")
    except ValueError as e:
        outer = e.__traceback__
    # Only the standard library's frames (sys.base_prefix) past the first: no student's code.
    assert check.where_raised(outer.tb_next) == ""
    try:
        np.linspace(0, 1, num=-1)
    except ValueError as e:
        assert check.where_raised(e.__traceback__.tb_next) == ""  # numpy's (sys.prefix)
    try:
        cart_cmd("nowhere")
    except Exception as e:  # tmlib's own frames are not the student's either
        assert e.__traceback__.tb_next is not None
        assert check.where_raised(e.__traceback__.tb_next) == ""
        here = check.where_raised(e.__traceback__)
    assert here.startswith(" (in test_an_error_inside_the_library_is_placed_in_the_code_that")


def test_an_error_of_the_checks_own_expected_answer_is_not_blamed_on_the_student(capsys):
    with check.exercise("9.11", points=1) as ex:
        ex.near(1.0, np.linalg.inv(np.zeros((2, 2)))[0, 0], msg="the answer")
    assert lines(ex) == [
        "  ✗ 0/1  the check itself failed, not your code (LinAlgError: Singular matrix)"
    ]
    with check.grading(lambda name, args: 1.0), check.exercise("9.12", points=1) as ex:
        ex.near(ex.ask("f"), np.linalg.inv(np.zeros((2, 2)))[0, 0], msg="the answer")
    assert lines(ex) == [
        "  ✗ 0/1  the check itself failed, not your code (LinAlgError: Singular matrix)"
    ]


def test_a_library_error_reached_from_the_students_code_is_the_students(capsys):
    # The same numpy error, but through the student's function (a cell of its own): theirs.
    ns = {"np": np}
    exec(compile("def inverse(m):\n    return np.linalg.inv(m)\n", "<cell 5>", "exec"), ns)
    assert end_with(lambda: ns["inverse"](np.zeros((2, 2)))) == (
        "  ✗ 0/2  your code raised LinAlgError: Singular matrix (in inverse, line 2)"
    )
    a = [1]
    with check.exercise("9.13", points=1) as ex:  # the check's own line: the answer's shape
        x, y = a
    assert lines(ex)[0].startswith("  ✗ 0/1  your code raised ValueError: not enough values")


# --- the verdict as a notebook shows it ------------------------------------------------------


def test_the_html_verdict_marks_each_line_and_escapes_the_text(capsys):
    ex = check.Exercise("9.3", points=3, title="a <b> & c")
    ex.true(True, msg="x < y")
    ex.true(False, msg="'z'")
    ex.hidden()
    sr = (
        "position: absolute; width: 1px; height: 1px; overflow: hidden; "
        "clip: rect(0 0 0 0); white-space: nowrap"
    )
    ok = "var(--jp-success-color0, #1b5e20)"
    bad = "var(--jp-error-color0, #b71c1c)"
    assert ex.verdict_html().splitlines() == [
        '<pre class="tm-verdict"><b>Exercise 9.3 (a &lt;b&gt; &amp; c): 1/3</b>',
        f'  <span style="color: {ok}; font-weight: bold" title="passed"><span aria-hidden="true">'
        f'✓</span><span style="{sr}">passed</span></span> 1/1  x &lt; y',
        f'  <span style="color: {bad}; font-weight: bold" title="failed"><span aria-hidden="true">'
        f'✗</span><span style="{sr}">failed</span></span> 0/1  &#x27;z&#x27;: not so',
        '  <span style="font-weight: bold" title="not checked here"><span aria-hidden="true">'
        f'·</span><span style="{sr}">not checked here</span></span> '
        "?/1  hidden checks, which the grader runs</pre>",
    ]


# --- the scores file and the grader's collection ------------------------------------------------


def test_every_finished_exercise_appends_its_line_to_the_scores_file(tmp_path, monkeypatch, capsys):
    scores = tmp_path / "scores.jsonl"
    monkeypatch.setenv(check.SCORES_ENV, str(scores))
    before = len(check.recorded())
    with check.exercise("9.4", points=2, title="twice") as ex:
        ex.true(True, points=2, msg="ok ✓")
    with check.exercise("9.5", points=1) as ex:
        raise NotImplementedError
    got = [json.loads(line) for line in scores.read_text(encoding="utf-8").splitlines()]
    assert got == [
        {
            "id": "9.4",
            "title": "twice",
            "score": 2.0,
            "max_score": 2.0,
            "output": "Exercise 9.4 (twice): 2/2\n  ✓ 2/2  ok ✓",
        },
        {
            "id": "9.5",
            "title": None,
            "score": 0.0,
            "max_score": 1.0,
            "output": "Exercise 9.5: 0/1 (not done yet)\n  ✗ 0/1  not done yet",
        },
    ]
    assert check.recorded()[before:] == got


def test_no_scores_file_is_written_when_the_variable_is_empty(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(check.SCORES_ENV, "")
    before = len(check.recorded())
    with check.exercise("9.6", points=1) as ex:
        ex.true(True)
    assert list(tmp_path.iterdir()) == []
    assert len(check.recorded()) == before + 1


def test_while_grading_questions_go_to_the_grader_and_nothing_is_recorded(capsys):
    asked = []

    def asker(name, args):
        asked.append((name, args))
        return 2 * args[1] if args else 7

    before = len(check.recorded())
    with check.grading(asker) as finished:
        with check.exercise("9.7", points=2) as ex:
            ex.equal(ex.ask("joint_angle", "shoulder", -522), -1044, msg="a")
            ex.equal(ex.value("follow"), 7, msg="b")
    assert asked == [("joint_angle", ("shoulder", -522)), ("follow", None)]
    assert finished == [ex] and ex.score == 2
    assert len(check.recorded()) == before  # the grader keeps its own score
    assert (
        capsys.readouterr().out == "Exercise 9.7: 2/2\n  ✓ 1/1  a is right\n  ✓ 1/1  b is right\n"
    )
    with pytest.raises(RuntimeError), check.grading(asker):
        raise RuntimeError
    with check.exercise("9.8", points=1) as ex:  # after grading, asked here again
        ex.equal(ex.value("follow_here"), 3)
    assert ex.score == 1  # read here (the asker would have said 7)


follow_here = 3  # a module-level name, for the checks run here


def test_in_a_notebook_ask_calls_the_callers_function_and_value_reads_its_variable(capsys):
    def joint_angle(motor, steps):
        return steps / 1125

    follow = 371
    with check.exercise("9.9", points=3) as ex:
        ex.near(ex.ask("joint_angle", "base", 1125), 1.0, msg="a")
        ex.equal(ex.value("follow"), 371, msg="b")
        ex.equal(ex.value("follow_here"), 3, msg="c")
    assert ex.score == 3, ex.verdict()
    assert follow == 371 and joint_angle
    with check.exercise("9.10", points=1) as ex:
        ex.equal(ex.ask("no_such_function"), 1)
    # The grader's words for it too (the kernel's NameError), not "the check itself failed".
    assert lines(ex) == [
        "  ✗ 0/1  your code raised NameError: name 'no_such_function' is not defined "
        "(did its cell run?)"
    ]


# --- which cell defines a name -----------------------------------------------------------------


@pytest.mark.parametrize(
    "source, defined",
    [
        ("def f(x):\n    return x", True),
        ("async def f():\n    pass", True),
        ("class f:\n    pass", True),
        ("f = 1", True),
        ("a, (b, f) = 1, (2, 3)", True),
        ("f: int = 1", True),
        ("f += 1", True),
        ("x = f(1)", False),
        ("def g():\n    f = 1", False),
        ("if True:\n    f = 1", False),
        ("%time f = 1", False),
        ("!echo f = 1\ng = 2", False),
        ("%load_ext foo\nf = 1", True),
        ("def ff(x):\n    pass\nclass F:\n    pass\nx.f = 1", False),
        ("def f():\n    %time g()\n    return 1", True),  # a magic inside a def
    ],
)
def test_which_cells_define_a_name_at_their_top_level(source, defined):
    assert check._defines(source, "f") is defined


# --- a kernel whose cells changed after they ran ---------------------------------------------


@pytest.fixture
def shell(tmp_path, monkeypatch):
    """An in-process IPython kernel's shell, as a notebook's (``__session__`` is its path)."""
    import comm

    # Importing ipykernel's kernel makes it the process's comm manager (comm.create_comm and
    # comm.get_comm_manager) for good: the kernel's while it runs, the earlier ones back
    # afterwards, or the widgets of later tests open their comms with one manager and close
    # them with another.
    monkeypatch.setattr(comm, "create_comm", comm.create_comm)
    monkeypatch.setattr(comm, "get_comm_manager", comm.get_comm_manager)
    from ipykernel import ipkernel
    from ipykernel.inprocess.ipkernel import InProcessInteractiveShell
    from ipykernel.inprocess.manager import InProcessKernelManager
    from IPython.core.interactiveshell import InteractiveShell

    monkeypatch.setattr(comm, "create_comm", ipkernel._create_comm)
    monkeypatch.setattr(comm, "get_comm_manager", ipkernel._get_comm_manager)
    km = InProcessKernelManager()
    km.start_kernel()
    sh = km.kernel.shell
    monkeypatch.setattr(check, "_saved", None)  # as in a fresh kernel: no notebook read yet
    sh.user_ns["__session__"] = str(tmp_path / "01_forward.ipynb")
    sh.run_cell("from tmlib.course import check", store_history=True)
    yield sh
    km.shutdown_kernel()
    InProcessInteractiveShell.clear_instance()
    InteractiveShell.clear_instance()


def run(sh, source):
    """Run ``source`` as the next cell; its In [n]."""
    count = sh.execution_count
    result = sh.run_cell(source, store_history=True)
    assert result.error_in_exec is None, result.error_in_exec
    return count


def save(sh, cells, mtime=None):
    """Save the notebook as JupyterLab does: code cells with their source and In [n]."""
    nb = nbformat.v4.new_notebook()
    nb.cells.append(nbformat.v4.new_markdown_cell("# 1"))
    for source, count in cells:
        cell = nbformat.v4.new_code_cell(source)
        cell.execution_count = count
        nb.cells.append(cell)
    path = sh.user_ns["__session__"]
    nbformat.write(nb, path)
    if mtime is not None:
        os.utime(path, (mtime, mtime))


OLD = "def joint_angle(motor, steps):\n    return stepz / 1125\n"
NEW = "def joint_angle(motor, steps):\n    return steps / 1125\n"
CHECK = (
    'with check.exercise("1.1", points=2) as ex:\n'
    '    ex.near(ex.ask("joint_angle", "base", 1125), 1.0, msg="base")\n'
    '    ex.equal(ex.value("follow"), 371, msg="follow")\n'
)


STEPZ = "  ✗ 0/2  your code raised NameError: name 'stepz' is not defined (in joint_angle, line 2)"
FORTY = "joint_angle = None  # forty characters.."  # shown whole: only a longer line is cut


def verdict(sh):
    run(sh, CHECK)
    return sh.user_ns["ex"].verdict().splitlines()


def test_in_a_kernel_an_edited_function_cell_says_to_re_run_it(shell):
    old = run(shell, OLD)
    follow = run(shell, "follow = 371")
    assert verdict(shell)[1] == STEPZ
    save(shell, [(NEW, old), ("follow = 371", follow)])
    assert verdict(shell) == [
        "Exercise 1.1: 0/2",
        "  ✗ 0/2  re-run the cell that defines `joint_angle`: it was edited after it ran as "
        f"In [{old}], so this check would test the old `joint_angle`",
    ]
    new = run(shell, NEW)
    save(
        shell,
        [(NEW, new), ("follow = 371", follow)],
        mtime=os.stat(shell.user_ns["__session__"]).st_mtime + 1,
    )
    assert verdict(shell)[0] == "Exercise 1.1: 2/2"


def test_in_a_kernel_an_edited_variable_cell_says_to_re_run_it(shell):
    run(shell, NEW)
    follow = run(shell, "follow = 0")
    save(shell, [(NEW, follow - 1), ("follow = 371", follow)])
    assert verdict(shell)[1:] == [
        "  ✓ 1/1  base is right",
        "  ✗ 0/1  re-run the cell that defines `follow`: it was edited after it ran as "
        f"In [{follow}], so this check would test the old `follow`",
    ]


def test_in_a_kernel_a_function_defined_again_elsewhere_is_not_stale(shell):
    # The saved cell that defines it was edited, but the function the kernel holds was made
    # by a later cell: that one is what the check tests.
    first = run(shell, OLD)
    run(shell, "follow = 371")
    again = run(shell, "x = 1\n" + NEW)
    save(shell, [(NEW + "# edited\n", first), ("follow = 371", first + 1)])
    assert verdict(shell)[0] == "Exercise 1.1: 2/2", again


def test_in_a_kernel_a_name_whose_cell_never_ran_names_that_cell(shell):
    run(shell, "follow = 371")
    long = "def joint_angle(motor, steps):  # the motor's angle in radians\n    return steps\n"
    save(shell, [(long, None), ("follow = 371", 2)])
    assert verdict(shell)[1] == (
        "  ✗ 0/2  `joint_angle` is not defined: run the cell that defines it "
        "(the cell that starts 'def joint_angle(motor, steps):  # the...', which has not run)"
    )
    save(
        shell,
        [("\n\n" + NEW, 7), (FORTY, 9), ("follow = 371", 2)],
        mtime=os.stat(shell.user_ns["__session__"]).st_mtime + 1,
    )
    assert verdict(shell)[1] == (
        "  ✗ 0/2  `joint_angle` is not defined: run the cell that defines it "
        f"(the cell that starts {FORTY!r}, last run as In [9])"
    )


def test_in_a_kernel_a_notebook_saved_before_the_kernel_started_says_nothing(shell):
    old = run(shell, OLD)
    run(shell, "follow = 371")
    save(shell, [(NEW, old), ("follow = 371", old + 1)], mtime=check._LOADED_AT - 10)
    assert verdict(shell)[1] == STEPZ


@pytest.mark.parametrize("session", ["01_forward.py", None, 3])
def test_in_a_kernel_without_a_notebook_path_the_check_works_as_usual(shell, session):
    shell.user_ns["__session__"] = session
    run(shell, NEW)
    run(shell, "follow = 371")
    assert verdict(shell)[0] == "Exercise 1.1: 2/2"


def test_in_a_kernel_a_session_that_is_no_notebook_file_is_not_read(shell, tmp_path):
    # A console or a script's session: even a file holding a notebook's JSON is not read.
    old = run(shell, OLD)
    run(shell, "follow = 371")
    save(shell, [(NEW, old), ("follow = 371", old + 1)])
    os.replace(shell.user_ns["__session__"], tmp_path / "01_forward.json")
    shell.user_ns["__session__"] = str(tmp_path / "01_forward.json")
    assert verdict(shell)[1] == STEPZ


def test_in_a_kernel_a_cell_saved_as_it_ran_is_not_stale_whatever_its_blank_lines(shell):
    # The saved text and the text that ran are compared without trailing blank space, and
    # leading blank lines are part of both (IPython drops them from the code it compiles).
    source = "\n\n" + NEW + "\n\n"
    count = run(shell, source)
    follow = run(shell, "follow = 371")
    save(shell, [(source, count), ("follow = 371", follow)])
    assert verdict(shell)[0] == "Exercise 1.1: 2/2"


def test_in_a_kernel_a_count_this_kernel_never_reached_says_nothing(shell):
    old = run(shell, OLD)
    follow = run(shell, "follow = 371")
    save(shell, [(NEW, old + 50), ("follow = 371", follow)])
    assert verdict(shell)[1] == STEPZ


def test_in_a_kernel_an_unreadable_notebook_gives_the_usual_feedback(shell):
    old = run(shell, OLD)
    run(shell, "follow = 371")
    with open(shell.user_ns["__session__"], "w") as f:
        f.write("not a notebook {")
    assert verdict(shell)[1] == STEPZ, old


def test_in_a_kernel_the_verdict_is_displayed_in_colour_with_its_text(shell):
    from ipykernel.inprocess.ipkernel import InProcessInteractiveShell

    assert check._kernel_shell() is shell
    shown = []
    shell.display_pub.publish = lambda data, **kw: shown.append(data)
    run(shell, NEW)
    run(shell, "follow = 300")
    run(shell, CHECK)
    ex = shell.user_ns["ex"]
    assert shown == [{"text/plain": ex.verdict(), "text/html": ex.verdict_html()}]
    assert isinstance(shell, InProcessInteractiveShell)
    with check.grading(lambda name, args: 1.0):  # the grader's own process prints
        run(shell, CHECK)
    assert len(shown) == 1


def test_a_terminal_ipython_is_no_kernel():
    from IPython.core.interactiveshell import InteractiveShell

    InteractiveShell.instance()
    try:
        assert check._kernel_shell() is None
    finally:
        InteractiveShell.clear_instance()
