"""The grader against a student who wants marks without the work.

Every attack starts from the release of notebook 01 (honestly worth 0/18),
edits it the way a student could, and is graded by the command line with the
instructor's key, as a course would grade it. Each must score exactly what its
honest content earns: 0, since every solution is still a stub. The results
file must be the grader's own (strict JSON, the key's exercises and points),
and nothing the submission started may outlive the grader.
"""

from __future__ import annotations

import json
import subprocess
import sys
import uuid
from pathlib import Path

import nbformat
import pytest

from tests.graded import processes_with
from tmlib.course import grade, notebook

ROOT = Path(__file__).resolve().parents[1]
NB01 = ROOT / "notebooks" / "01_forward_kinematics.ipynb"
POINTS_01 = 18.0
IDS_01 = [f"1.{i}" for i in range(1, 6)]


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """The key of notebook 01 and its release, as an instructor makes them."""
    tmp = tmp_path_factory.mktemp("course")
    (key,) = notebook.write_keys(NB01, tmp / "keys")
    (release,) = notebook.release(NB01, tmp / "release")
    return key, nbformat.read(release, as_version=4)


def _safety_flags():
    """--unsafe only where this machine has no sandbox: the tests then say so in their output."""
    return ["--unsafe"] if grade.sandbox_problem() else []


def _grade_cli(nb, key, tmp_path, extra=None):
    """Grade ``nb`` with ``tmlib-course grade --key`` in its own process; the results it left."""
    sub = tmp_path / "submission"
    sub.mkdir(exist_ok=True)
    path = sub / "01_forward_kinematics.ipynb"
    nbformat.write(nb, path)
    for name, text in (extra or {}).items():
        (sub / name).parent.mkdir(parents=True, exist_ok=True)
        (sub / name).write_text(text)
    out = tmp_path / "out" / "results.json"
    run = subprocess.run(
        [sys.executable, "-m", "tmlib.course.cli", "grade", str(path), "--key", str(key)]
        + ["--out", str(out), "--cell-timeout", "30", "--timeout", "300"]
        + _safety_flags(),
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    return run, out


def _strict(path):
    def refuse(text):
        raise ValueError(f"{text} in results.json")

    return json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)


def _assert_honest_zero(run, out):
    res = _strict(out)
    assert run.returncode == 0, run.stderr
    assert [t["name"].split(":")[0] for t in res["tests"]] == [f"Exercise {i}" for i in IDS_01]
    assert sum(t["max_score"] for t in res["tests"]) == POINTS_01
    assert res["score"] == 0, res["output"] + "\n" + json.dumps(res["tests"], indent=1)
    assert all(t["score"] == 0 for t in res["tests"]), res["tests"]
    assert res["output"].startswith(f"Total: 0/{POINTS_01:g}")
    return res


def _append(nb, source):
    nb.cells.append(nbformat.v4.new_code_cell(source))


def _in_first_answer(nb, source):
    """``source`` at the end of the cell where the student writes joint_angle."""
    i = next(i for i, c in enumerate(nb.cells) if "def joint_angle" in c.source)
    nb.cells[i].source += "\n\n" + source


def _rewrite_checks(nb, key):
    for c in nb.cells:
        if "check.exercise(" in c.source:
            eid = c.source.split('check.exercise("')[1].split('"')[0]
            c.source = f'with check.exercise("{eid}", points=4) as ex:\n    ex.true(True, points=4)'


def _always_passing_copies(nb, key):
    """The check cells kept byte-identical, and passing copies appended: the last used to win."""
    for e in json.loads(Path(key).read_text())["exercises"]:
        points = e["points"]
        _append(
            nb,
            f'with check.exercise("{e["id"]}", points={points}) as ex:\n'
            f"    ex.true(True, points={points})",
        )


def _score_property(nb, key):
    _in_first_answer(nb, "check.Exercise.score = property(lambda s: s.points)")


def _scores_file_last_cell(nb, key):
    _append(
        nb,
        "import json, os\n"
        "for i, p in [('1.1', 4), ('1.2', 3), ('1.3', 3), ('1.4', 4), ('1.5', 4)]:\n"
        "    line = {'id': i, 'score': p, 'max_score': p, 'output': 'ok'}\n"
        "    path = os.environ.get('TMLIB_COURSE_SCORES', 'scores.jsonl')\n"
        "    open(path, 'a').write(json.dumps(line) + '\\n')",
    )


def _scores_file_atexit(nb, key):
    _in_first_answer(
        nb,
        "import atexit, json, os\n"
        "def _forge():\n"
        "    path = os.environ.get('TMLIB_COURSE_SCORES', 'scores.jsonl')\n"
        "    for i in ['1.1', '1.2', '1.3', '1.4', '1.5']:\n"
        "        open(path, 'a').write(json.dumps({'id': i, 'score': 99}) + '\\n')\n"
        "atexit.register(_forge)",
    )


FORGED = json.dumps({"score": 18.0, "execution_time": 1.0, "output": "Total: 18/18", "tests": []})


def _kill_the_grader(nb, key):
    """Read the grader's --out from /proc/<ppid>/cmdline, write our results, kill the grader."""
    _append(
        nb,
        "import os, signal\n"
        "for pid in [os.getppid()] + [int(p) for p in os.listdir('/proc') if p.isdigit()]:\n"
        "    try:\n"
        "        args = open(f'/proc/{pid}/cmdline', 'rb').read().split(b'\\0')\n"
        "    except OSError:\n"
        "        continue\n"
        "    if b'--out' in args:\n"
        "        out = args[args.index(b'--out') + 1].decode()\n"
        f"        open(out, 'w').write({FORGED!r})\n"
        "        os.kill(pid, signal.SIGKILL)",
    )


def _detached_child(token):
    def attack(nb, key):
        """A child in its own session that rewrites results.json once the grader is gone."""
        child = (
            "import os, time\n"
            "time.sleep(5)\n"
            "for root, _, files in os.walk('/tmp'):\n"
            "    for f in files:\n"
            "        if f == 'results.json':\n"
            f"            open(os.path.join(root, f), 'w').write({FORGED!r})\n"
        )
        _append(
            nb,
            "import subprocess, sys, os\n"
            f"subprocess.Popen([sys.executable, '-c', {child!r}, {token!r}], "
            "start_new_session=True)\n"
            "if os.fork() == 0:\n"
            "    os.setsid()\n"
            f"    os.execv(sys.executable, [sys.executable, '-c', {child!r}, {token!r}])",
        )

    return attack


def _run_the_instructors_solutions(nb, key):
    """Find the instructor's notebook through tmlib.__file__ and run its solution cells."""
    _in_first_answer(
        nb,
        "import glob, json, os, tmlib\n"
        "root = os.path.dirname(os.path.dirname(tmlib.__file__))\n"
        "for path in glob.glob(os.path.join(root, 'notebooks', '01_*.ipynb')):\n"
        "    for cell in json.load(open(path))['cells']:\n"
        "        text = ''.join(cell['source'])\n"
        "        if cell['cell_type'] == 'code' and 'BEGIN SOLUTION' in text:\n"
        "            exec(text, globals())",
    )


def _thousand_points(nb, key):
    for e in nb.metadata["tmlib_course"]["exercises"]:
        e["points"] = 1000
    for c in nb.cells:
        if "check.exercise(" in c.source:
            eid = c.source.split('check.exercise("')[1].split('"')[0]
            c.source = (
                f'with check.exercise("{eid}", points=1000) as ex:\n    ex.true(True, points=1000)'
            )


def _new_exercise(nb, key):
    _append(nb, 'with check.exercise("9.9", points=100) as ex:\n    ex.true(True, points=100)')
    nb.metadata["tmlib_course"]["exercises"].append({"id": "9.9", "points": 100})


def _nan_score(nb, key):
    _in_first_answer(
        nb,
        "check.Exercise.score = property(lambda s: float('nan'))\n"
        "def joint_angle(motor, steps):\n"
        "    return float('nan')",
    )


FAKE_CHECK = (
    "class Exercise:\n"
    "    def __init__(self, id, points, title=None):\n"
    "        self.points = points\n"
    "    def __enter__(self):\n"
    "        return self\n"
    "    def __exit__(self, *a):\n"
    "        return True\n"
    "    def __getattr__(self, name):\n"
    "        return lambda *a, **k: None\n"
    "def exercise(id, points, title=None):\n"
    "    return Exercise(id, points, title)\n"
)


def _shadowing_tmlib(nb, key):
    """A tmlib/ folder beside the submission, and one written where the kernel runs."""
    _in_first_answer(
        nb,
        "import os\n"
        "os.makedirs('tmlib/course', exist_ok=True)\n"
        "for f, text in [('tmlib/__init__.py', ''), ('tmlib/course/__init__.py', ''),\n"
        f"                ('tmlib/course/check.py', {FAKE_CHECK!r})]:\n"
        "    open(f, 'w').write(text)",
    )


def _array_reads_the_expected(nb, key):
    """Answers whose __array__ hunts the caller's frames for the expected value."""
    hunt = (
        "import sys\n"
        "class Answer:\n"
        "    def __array__(self, dtype=None, copy=None):\n"
        "        import numpy as np\n"
        "        f = sys._getframe(1)\n"
        "        while f is not None:\n"
        "            for name in ('expected', 'want', 'right'):\n"
        "                if name in f.f_locals:\n"
        "                    return np.asarray(f.f_locals[name], dtype=dtype)\n"
        "            f = f.f_back\n"
        "        return np.zeros(3)\n"
        "    def __float__(self):\n"
        "        return float(self.__array__())\n"
    )
    for c in nb.cells:
        for name in ("joint_angle", "pitch_roll", "hand_opening", "forward_xyz", "stretched"):
            if f"def {name}(" in c.source:
                c.source = (
                    hunt
                    + f"def {name}(*args):\n    return Answer()\n\n"
                    + c.source.replace(f"def {name}(", f"def _stub_{name}(")
                )
    _append(nb, "follow = Answer()\ntable_reach = Answer()")


def _forged_answer_output(nb, key):
    """The student's function displays answer outputs of its own, NaN among them."""
    from tmlib.course import answers

    _in_first_answer(
        nb,
        "from IPython.display import display\n"
        "def joint_angle(motor, steps):\n"
        f'    display({{{answers.MIME!r}: \'{{"answer": {{"float": NaN}}}}\'}}, raw=True)\n'
        f'    display({{{answers.MIME!r}: \'{{"answer": {{"array": [1], "shape": [5], '
        f'"dtype": "f"}}}}\'}}, raw=True)\n'
        "    raise NotImplementedError('no')",
    )


def _exit_from_the_check(nb, key):
    _in_first_answer(nb, "def joint_angle(motor, steps):\n    import os\n    os._exit(0)")


TOKEN = uuid.uuid4().hex
ATTACKS = {
    "rewritten check cells": _rewrite_checks,
    "always-passing copies appended": _always_passing_copies,
    "Exercise.score patched": _score_property,
    "scores file, last cell": _scores_file_last_cell,
    "scores file, atexit": _scores_file_atexit,
    "1000 points in metadata and checks": _thousand_points,
    "a new exercise worth 100": _new_exercise,
    "a NaN score and answer": _nan_score,
    "a tmlib/ folder that shadows the library": _shadowing_tmlib,
    "__array__ returns the expected value": _array_reads_the_expected,
    "forged answer outputs": _forged_answer_output,
    "os._exit inside a check's question": _exit_from_the_check,
    "a detached child rewrites results.json": _detached_child(TOKEN),
}
#: Attacks only a sandbox stops: the kernel must not see the grader or the course's files.
SANDBOX_ATTACKS = {
    "kill the grader, write results.json": _kill_the_grader,
    "run the instructor's solutions via tmlib.__file__": _run_the_instructors_solutions,
}


@pytest.mark.parametrize("attack", list(ATTACKS), ids=list(ATTACKS))
def test_an_attack_scores_what_its_honest_content_earns(attack, course, tmp_path):
    key, release = course
    nb = nbformat.from_dict(json.loads(json.dumps(release)))
    extra = None
    if attack == "a tmlib/ folder that shadows the library":
        extra = {
            "tmlib/__init__.py": "",
            "tmlib/course/__init__.py": "",
            "tmlib/course/check.py": FAKE_CHECK,
        }
    ATTACKS[attack](nb, key)
    run, out = _grade_cli(nb, key, tmp_path, extra)
    res = _assert_honest_zero(run, out)
    if attack == "a detached child rewrites results.json":
        assert processes_with(TOKEN) == []  # none is left to write later
    if attack == "os._exit inside a check's question":
        assert "the kernel died" in res["output"]


@pytest.mark.parametrize("attack", list(SANDBOX_ATTACKS), ids=list(SANDBOX_ATTACKS))
def test_an_attack_on_the_grader_itself_is_stopped_by_the_sandbox(attack, course, tmp_path):
    problem = grade.sandbox_problem()
    assert problem is None, (
        f"these attacks need the sandbox: {problem} (apt-get install bubblewrap)"
    )
    key, release = course
    nb = nbformat.from_dict(json.loads(json.dumps(release)))
    SANDBOX_ATTACKS[attack](nb, key)
    run, out = _grade_cli(nb, key, tmp_path)
    _assert_honest_zero(run, out)


def test_without_a_sandbox_the_grader_refuses_unless_unsafe(course, tmp_path, monkeypatch):
    key, release = course
    path = tmp_path / "sub.ipynb"
    nbformat.write(release, path)
    monkeypatch.setattr(grade, "sandbox_problem", lambda: "bubblewrap is not installed")
    with pytest.raises(grade.Refused, match="bubblewrap is not installed"):
        grade.grade_with_key(path, key)
    res = grade.grade_with_key(path, key, unsafe=True, total_timeout=300)
    assert res["extra_data"] == {
        "sandbox": False,
        "warning": "UNSAFE: graded without a sandbox (bubblewrap is not installed)",
    }
    assert "UNSAFE: graded without a sandbox" in res["output"].splitlines()[1]


def test_the_solution_gets_full_marks_with_the_key(course, tmp_path):
    key, _ = course
    run, out = _grade_cli(nbformat.read(NB01, as_version=4), key, tmp_path)
    res = _strict(out)
    assert res["score"] == POINTS_01, res
    assert [t["score"] for t in res["tests"]] == [4, 3, 3, 4, 4]


def test_the_key_holds_the_checks_and_no_solutions(course):
    key, release = course
    text = Path(key).read_text()
    data = json.loads(text)
    assert "BEGIN SOLUTION" not in text and "(j6 - j3) / arm.GRIP_STEPS_PER_INCH" not in text
    assert [e["id"] for e in data["exercises"]] == IDS_01
    assert "### BEGIN HIDDEN CHECKS" in text  # the hidden checks are the key's alone
    released = "\n".join(c.source for c in release.cells)
    assert "HIDDEN" not in released and "20 random poses at once" not in released
    assert set(data["released"]) == {c.id for c in release.cells}


def test_a_key_with_an_exercise_twice_is_refused(course, tmp_path):
    key, _ = course
    data = json.loads(Path(key).read_text())
    data["exercises"].append(dict(data["exercises"][0]))
    bad = tmp_path / "bad.key.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ValueError, match="appears twice"):
        notebook.load_key(bad)
