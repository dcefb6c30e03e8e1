"""A Gradescope autograder for one notebook: ``tmlib-course autograder NOTEBOOK --out ZIP``.

The zip holds what Gradescope unpacks into ``/autograder/source``:

* ``key.json``: the notebook's grading key (``notebook.make_key``): the checks,
  hidden ones too, and never the solutions nor the instructor's notebook;
* a tmlib wheel, and ``constraints.txt``, the versions the course is tested with;
* ``setup.sh``: run once when Gradescope builds its image (as root): bubblewrap
  where apt-get can install it, then a virtual environment
  ``/autograder/venv`` with the wheel and its dependencies, nothing of the
  course repository;
* ``run_autograder``: run for each submission; it grades
  ``/autograder/submission/*.ipynb`` with the key (``grade.grade_with_key``),
  the student's kernel in the sandbox, as an unprivileged user of its own, and
  writes ``/autograder/results/results.json``. Where no sandbox can be had it
  grades nothing and the results say why.

Both scripts take their root from ``AUTOGRADER_ROOT`` (default ``/autograder``),
so the bundle can be tried in any folder laid out like Gradescope's.

The student's id comes from Gradescope's ``submission_metadata.json`` (its
first user); it is recorded in the results' ``extra_data`` (``student``). For
a notebook with per-student numbers (``tmlib.course.variants``) built with the
course secret, the bundle holds the secret too (``secret.txt``, beside the key,
which the sandboxed kernel never sees), and the grader draws the numbers of the
student that user names (``student_field``: ``email`` by default, or
Gradescope's user ``id``), never of anything in the notebook.

>>> student_of({"id": 7, "users": [{"id": 123, "email": "ada@uni.edu", "name": "Ada"}]})
{'id': '123', 'email': 'ada@uni.edu', 'name': 'Ada', 'submission': '7'}
>>> student_of({}) is None
True
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from ..errors import BadValue

__all__ = ["ROOT_ENV", "VISIBILITIES", "STUDENT_FIELDS", "build", "student_of", "run"]

ROOT_ENV = "AUTOGRADER_ROOT"  #: the environment variable naming the autograder's root
#: Gradescope's values for when a student sees a test's result.
VISIBILITIES = ("visible", "after_due_date", "after_published", "hidden")
_KEY = "key.json"
_SECRET = "secret.txt"
#: The fields of a Gradescope user that may be the roster's student id.
STUDENT_FIELDS = ("email", "id")

_SETUP = """\
#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder's image:
# bubblewrap for the sandbox, and a virtual environment with the tmlib wheel
# and its dependencies (no course repository, no notebook with solutions).
set -euo pipefail
ROOT="${AUTOGRADER_ROOT:-/autograder}"
if ! command -v bwrap >/dev/null; then
  if ! command -v apt-get >/dev/null; then
    echo "setup.sh: bubblewrap (bwrap) is needed and apt-get is not here to install it" >&2
    exit 1
  fi
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq bubblewrap python3-venv python3-pip
fi
python3 -m venv "$ROOT/venv"
pip=("$ROOT/venv/bin/python" -m pip install -q --disable-pip-version-check)
# the versions the course is tested with, where they fit this image's Python
if ! "${pip[@]}" -c "$ROOT/source/constraints.txt" "$ROOT/source/"tmlib-*.whl; then
  echo "setup.sh: the course's pinned versions do not fit $(python3 --version):" \
    "installing the wheel with its own requirements" >&2
  "${pip[@]}" "$ROOT/source/"tmlib-*.whl
fi
"$ROOT/venv/bin/python" -c "import tmlib.course.autograder"
"""

_RUN = """\
#!/usr/bin/env bash
# Gradescope runs this for each submission. The grader reads the key and writes
# the results; the student's notebook runs in a sandbox that sees neither.
set -euo pipefail
ROOT="${AUTOGRADER_ROOT:-/autograder}"
# the sandbox keeps its copy of tmlib in ~/.cache: a user without a home gets a fresh one
if ! [ -w "${HOME:-/nonexistent}" ]; then
  HOME="$(mktemp -d)"
  export HOME
  trap 'rm -rf "$HOME"' EXIT
fi
"$ROOT/venv/bin/python" -m tmlib.course.autograder run --root "$ROOT"
"""


def _repository() -> Path:
    """The folder tmlib is built from (its ``pyproject.toml``), or BadValue."""
    root = Path(__file__).resolve().parents[2]
    if not (root / "pyproject.toml").is_file():
        raise BadValue(
            f"tmlib here is not a source checkout ({root} has no pyproject.toml): "
            f"give the wheel to bundle with --wheel"
        )
    return root


def _build_wheel(folder: Path) -> Path:
    """``pip wheel --no-deps`` of the course repository into ``folder``."""
    root = _repository()
    run = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(folder), str(root)],
        capture_output=True,
        text=True,
    )
    wheels = sorted(folder.glob("tmlib-*.whl"))
    if run.returncode != 0 or not wheels:
        said = (run.stderr or run.stdout).strip()[-800:]
        raise OSError(f"pip wheel of {root} failed: {said}")
    return wheels[0]


def build(
    notebook,
    out,
    *,
    wheel=None,
    visibility: str = "visible",
    secret: str | None = None,
    student_field: str = "email",
) -> Path:
    """Write the autograder zip for instructor's notebook ``notebook`` to ``out``.

    ``wheel``: a tmlib wheel to bundle (default: one built from this checkout);
    ``visibility``: when students see their results (one of ``VISIBILITIES``);
    ``secret``: the course secret, for a notebook with per-student numbers
    (without it every submission is graded with the default numbers);
    ``student_field``: which of a Gradescope user's fields is the student's id.
    Returns the zip's path.
    """
    import nbformat

    from . import notebook as _notebook

    if visibility not in VISIBILITIES:
        raise BadValue(f"visibility must be one of {list(VISIBILITIES)}, got {visibility!r}")
    path = Path(notebook)
    if path.suffix != ".ipynb" or not path.is_file():
        raise BadValue(f"notebook must be an instructor's .ipynb file, got {str(path)!r}")
    try:
        key = _notebook.make_key(nbformat.read(path, as_version=4), path.name)
    except ValueError as e:
        raise BadValue(f"{path.name}: {e}") from None
    key["visibility"] = visibility
    if student_field not in STUDENT_FIELDS:
        raise BadValue(
            f"student_field must be one of {list(STUDENT_FIELDS)}, got {student_field!r}"
        )
    if secret is not None:
        from .variants import seed

        seed(secret, "probe", "probe.ipynb")  # refuses a secret too short
    bundled_secret = secret if key.get("numbers") else None
    if bundled_secret is not None:
        key["student_field"] = student_field
    out = Path(out)
    if out.suffix != ".zip":
        raise BadValue(f"out must name a .zip file, got {str(out)!r}")
    with tempfile.TemporaryDirectory(prefix="tmlib-autograder-") as tmp:
        wheel = Path(wheel) if wheel is not None else _build_wheel(Path(tmp))
        if not (wheel.is_file() and wheel.name.startswith("tmlib-") and wheel.suffix == ".whl"):
            raise BadValue(f"wheel must be a tmlib-*.whl file, got {str(wheel)!r}")
        try:  # the checkout's pins; a wheel given from elsewhere may come without them
            pins = (_repository() / "constraints.txt").read_text(encoding="utf-8")
        except (BadValue, OSError):
            pins = ""
        out.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tmp) / out.name  # a build that fails leaves no zip behind
        with zipfile.ZipFile(staging, "w", zipfile.ZIP_DEFLATED) as z:
            files = [(_KEY, json.dumps(key, indent=1, ensure_ascii=False) + "\n", 0o644)]
            files += [("constraints.txt", pins, 0o644)]
            files += [("setup.sh", _SETUP, 0o755), ("run_autograder", _RUN, 0o755)]
            if bundled_secret is not None:
                files += [(_SECRET, bundled_secret + "\n", 0o600)]
            for name, text, mode in files:
                info = zipfile.ZipInfo(name, date_time=time.localtime()[:6])
                info.external_attr = (0o100000 | mode) << 16  # its mode once unpacked
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, text)
            z.write(wheel, wheel.name)
        shutil.move(staging, out)
    return out


def student_of(metadata) -> dict | None:
    """The submitting student from Gradescope's ``submission_metadata.json`` (a dict):
    id, email, name and the submission's id, as strings; None when it names nobody."""
    users = metadata.get("users") if isinstance(metadata, dict) else None
    if not isinstance(users, list) or not users or not isinstance(users[0], dict):
        return None
    user = users[0]
    if user.get("id") is None:
        return None
    found = {k: str(user[k]) for k in ("id", "email", "name") if user.get(k) is not None}
    if metadata.get("id") is not None:
        found["submission"] = str(metadata["id"])
    return found


def _zero(e: dict, why: str) -> dict:
    name = f"Exercise {e['id']}" + (f": {e['title']}" if e.get("title") else "")
    return {"name": name, "score": 0.0, "max_score": e["points"], "output": why}


def _visible(res: dict, visibility: str) -> dict:
    res["visibility"] = visibility
    for t in res["tests"]:
        t["visibility"] = visibility
    return res


def run(root) -> Path:
    """Grade the submission under ``root`` (laid out like ``/autograder``); returns the
    path of the results written. Writes results for any submission, graded or not."""
    from . import grade

    root = Path(root)
    key = json.loads((root / "source" / _KEY).read_text(encoding="utf-8"))
    visibility = key.get("visibility", "visible")
    expected = [
        {"id": str(e["id"]), "points": float(e["points"]), "title": e.get("title")}
        for e in key["exercises"]
    ]
    try:
        metadata = json.loads((root / "submission_metadata.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        metadata = None
    student = student_of(metadata)
    field = key.get("student_field", "email")
    try:
        secret = (root / "source" / _SECRET).read_text(encoding="utf-8").strip()
    except OSError:
        secret = None
    if secret is not None and len((metadata or {}).get("users") or []) > 1:
        note_users = "A group submission: graded with the numbers of its first member."
    else:
        note_users = None
    notebooks = sorted((root / "submission").glob("*.ipynb"))
    chosen = [n for n in notebooks if n.name == key.get("notebook")] or notebooks
    note = None
    if len(notebooks) > 1:
        note = f"{len(notebooks)} notebooks submitted: graded {chosen[0].name} only."
    if not notebooks:
        why = f"no notebook (.ipynb) was submitted: upload {key.get('notebook', 'the notebook')}"
        res = grade.results([_zero(e, why) for e in expected], why, 0.0)
    elif secret is not None and not (student or {}).get(field):
        why = (
            f"not graded: submission_metadata.json names no student's {field}, which this "
            f"notebook's numbers are drawn from"
        )
        res = grade.results([_zero(e, why) for e in expected], why, 0.0)
    else:
        try:
            who = student[field] if secret is not None else None
            res = grade.grade_with_key(chosen[0], key, student=who, secret=secret)
        except grade.Refused as e:  # never grade outside the sandbox on the server
            why = f"not graded: {e}"
            res = grade.results([_zero(e_, why) for e_ in expected], why, 0.0)
    for said in (note, note_users):
        if said:
            res["output"] += f"\n{said}"
    extra = res.setdefault("extra_data", {})
    extra["student"] = student  # whose numbers were drawn, for a notebook with variants
    return grade.write_results(_visible(res, visibility), root / "results" / "results.json")


def main(argv=None) -> int:
    """``python -m tmlib.course.autograder run --root ROOT`` (what ``run_autograder`` does)."""
    p = argparse.ArgumentParser(prog="python -m tmlib.course.autograder")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="grade /autograder/submission into /autograder/results")
    r.add_argument("--root", default="/autograder", help="the autograder's root folder")
    args = p.parse_args(argv)
    target = run(args.root)
    res = json.loads(target.read_text(encoding="utf-8"))
    print(res["output"])
    print(f"results written to {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
