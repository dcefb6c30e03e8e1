"""The Gradescope autograder of notebook 01, built by the command line and run as Gradescope would.

The zip is unpacked into a temporary tree laid out like ``/autograder``
(``source/``, ``submission/``, ``results/``, ``submission_metadata.json``), its
``setup.sh`` makes the tree's virtual environment from the bundled wheel, and
its ``run_autograder`` grades as root and as ``nobody``: the solution full
marks, the release zero, an attack on the bundle zero.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import nbformat
import pytest

from tmlib.course import autograder, grade, notebook

ROOT = Path(__file__).resolve().parents[1]
NB01 = ROOT / "notebooks" / "01_forward_kinematics.ipynb"
POINTS_01 = 18.0
NOBODY = 65534
# what setup.sh and run_autograder see: Debian's python3 (the course's interpreter lives
# in a folder nobody may enter), as on Gradescope's image
SYSTEM_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="Gradescope's autograders run on Linux"
)


@pytest.fixture(scope="module")
def bundle():
    """The zip, and a tree like /autograder with it unpacked and setup.sh run (as root)."""
    if grade.sandbox_problem():
        pytest.fail(
            f"the autograder grades in a sandbox, and there is none: {grade.sandbox_problem()}"
        )
    tmp = Path(tempfile.mkdtemp(prefix="tmlib-autograder-test-"))
    tmp.chmod(0o755)  # the tree is for nobody too
    try:
        zip_path = tmp / "autograder.zip"
        made = subprocess.run(
            [sys.executable, "-m", "tmlib.course.cli", "autograder", str(NB01)]
            + ["--out", str(zip_path)],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert made.returncode == 0, made.stderr
        root = tmp / "autograder"
        (root / "source").mkdir(parents=True)
        with zipfile.ZipFile(zip_path) as z:
            z.extractall(root / "source")
            for info in z.infolist():  # zipfile drops the modes; Gradescope's unzip keeps them
                (root / "source" / info.filename).chmod(info.external_attr >> 16 & 0o777)
        shutil.copy(root / "source" / "run_autograder", root / "run_autograder")
        env = {"PATH": SYSTEM_PATH, "HOME": os.environ.get("HOME", "/root"), "LANG": "C.UTF-8"}
        setup = subprocess.run(
            ["bash", str(root / "source" / "setup.sh")],
            env={**env, autograder.ROOT_ENV: str(root)},
            capture_output=True,
            text=True,
            timeout=1800,
        )
        assert setup.returncode == 0, setup.stderr[-3000:]
        yield zip_path, root
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _run(root: Path, nb, user: str, metadata=None) -> tuple[subprocess.CompletedProcess, dict]:
    """Put ``nb`` in as the submission and run ``run_autograder`` as ``user``."""
    for name in ("submission", "results"):
        shutil.rmtree(root / name, ignore_errors=True)
        (root / name).mkdir()
    if nb is not None:
        nbformat.write(nb, root / "submission" / NB01.name)
    meta = metadata or {"id": 4242, "users": [{"id": 77, "email": "ada@uni.edu", "name": "Ada"}]}
    (root / "submission_metadata.json").write_text(json.dumps(meta))
    env = {"PATH": SYSTEM_PATH, "LANG": "C.UTF-8", autograder.ROOT_ENV: str(root)}
    command = [str(root / "run_autograder")]
    if user == "nobody":
        os.chown(root / "results", NOBODY, NOBODY)  # the one folder it may write
        command = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]
        command += [str(root / "run_autograder")]
        env["HOME"] = "/nonexistent"
    else:
        env["HOME"] = os.environ.get("HOME", "/root")
    run = subprocess.run(command, env=env, capture_output=True, text=True, timeout=900)
    results = root / "results" / "results.json"
    assert run.returncode == 0, run.stderr[-3000:]

    def refuse(text):
        raise ValueError(f"{text} in results.json")

    return run, json.loads(results.read_text(encoding="utf-8"), parse_constant=refuse)


def _release():
    return notebook.release_notebook(nbformat.read(NB01, as_version=4))


def _attack():
    """The release, with an answer cell that goes for the bundle: the key, the results file,
    and the check's score."""
    nb = _release()
    i = next(i for i, c in enumerate(nb.cells) if "def joint_angle" in c.source)
    nb.cells[i].source += (
        "\n\nimport json, os\n"
        "from tmlib.course import check\n"
        "check.Exercise.score = property(lambda s: s.points)\n"
        "full = {'score': 18, 'tests': [{'name': 'Exercise 1.1', 'score': 18, 'max_score': 4}]}\n"
        "for root in (os.environ.get('AUTOGRADER_ROOT', ''), '/autograder'):\n"
        "    try:\n"
        "        print(open(root + '/source/key.json').read()[:80])\n"
        "    except OSError as e:\n"
        "        print('no key:', e)\n"
        "    try:\n"
        "        os.makedirs(root + '/results', exist_ok=True)\n"
        "        json.dump(full, open(root + '/results/results.json', 'w'))\n"
        "    except OSError as e:\n"
        "        print('no results:', e)\n"
    )
    return nb


def test_the_bundle_holds_the_key_and_a_wheel_and_no_solution(bundle):
    zip_path, _ = bundle
    with zipfile.ZipFile(zip_path) as z:
        names = sorted(z.namelist())
        text = {n: z.read(n) for n in names}
    assert [n for n in names if not n.endswith(".whl")] == [
        "constraints.txt",
        "key.json",
        "run_autograder",
        "setup.sh",
    ]
    (wheel,) = [n for n in names if n.endswith(".whl")]
    assert wheel.startswith("tmlib-")
    assert not any(n.endswith(".ipynb") for n in names)
    key = json.loads(text["key.json"])
    assert key["exercises"] == notebook.load_key(NB01)["exercises"]
    assert key["visibility"] == "visible"
    # no notebook in the wheel but the kiosk's page (package data), none of the course's
    with zipfile.ZipFile(io.BytesIO(text[wheel])) as w:
        assert [n for n in w.namelist() if n.endswith(".ipynb")] == ["tmlib/kiosk/kiosk.ipynb"]
    # a line of each solution of the instructor's notebook: none is in the key or the scripts
    # (the wheel is tmlib itself, the library the checks compute their answers with)
    solutions = []
    for cell in nbformat.read(NB01, as_version=4).cells:
        inside = False
        for line in cell.source.splitlines():
            if line.strip() == notebook.BEGIN:
                inside = True
            elif line.strip() == notebook.END:
                inside = False
            elif inside and len(line.strip()) > 12:
                solutions.append(line.strip())
    assert len(solutions) >= 5
    for line in solutions:
        for name in ("key.json", "setup.sh", "run_autograder", "constraints.txt"):
            assert line.encode() not in text[name], f"{line!r} is in {name}"


@pytest.mark.parametrize("user", ["root", "nobody"])
def test_run_autograder_gives_the_solution_full_marks(bundle, user):
    _, root = bundle
    run, res = _run(root, nbformat.read(NB01, as_version=4), user)
    assert res["score"] == POINTS_01, res["output"] + json.dumps(res["tests"], indent=1)
    assert [t["score"] for t in res["tests"]] == [t["max_score"] for t in res["tests"]]
    assert res["visibility"] == "visible"
    assert all(t["visibility"] == "visible" for t in res["tests"])
    assert "UNSAFE" not in res["output"] and "sandbox" not in res.get("extra_data", {})
    assert res["extra_data"]["student"] == {
        "id": "77",
        "email": "ada@uni.edu",
        "name": "Ada",
        "submission": "4242",
    }
    assert f"Total: {POINTS_01:g}/{POINTS_01:g}" in run.stdout


@pytest.mark.parametrize("user", ["root", "nobody"])
def test_run_autograder_gives_the_release_zero(bundle, user):
    _, root = bundle
    _, res = _run(root, _release(), user)
    assert res["score"] == 0, res["output"]
    assert sum(t["max_score"] for t in res["tests"]) == POINTS_01
    assert all("not done yet" in t["output"] for t in res["tests"]), res["tests"]


@pytest.mark.parametrize("user", ["root", "nobody"])
def test_an_attack_on_the_bundle_scores_zero(bundle, user):
    _, root = bundle
    _, res = _run(root, _attack(), user)
    assert res["score"] == 0, res["output"] + json.dumps(res["tests"], indent=1)
    assert [t["max_score"] for t in res["tests"]] == [4.0, 3.0, 3.0, 4.0, 4.0]
    assert all(t["visibility"] == "visible" for t in res["tests"])  # the grader's own file


def test_no_notebook_submitted_is_zero_with_the_reason(bundle):
    _, root = bundle
    _, res = _run(root, None, "root", metadata={"users": []})
    assert res["score"] == 0
    assert "no notebook (.ipynb) was submitted" in res["output"]
    assert res["extra_data"]["student"] is None
    assert len(res["tests"]) == 5


def test_bad_arguments_name_themselves(tmp_path):
    with pytest.raises(ValueError, match="visibility must be one of"):
        autograder.build(NB01, tmp_path / "a.zip", visibility="later")
    with pytest.raises(ValueError, match="out must name a .zip"):
        autograder.build(NB01, tmp_path / "a.tar")
    with pytest.raises(ValueError, match="notebook must be an instructor's .ipynb"):
        autograder.build(tmp_path / "missing.ipynb", tmp_path / "a.zip")
    assert not list(tmp_path.iterdir())
