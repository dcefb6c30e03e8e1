"""A whole class graded in one command: ``tmlib-course grade-all``.

Every submission is graded by its own grader process (``tmlib-course grade
--key``, each kernel in its own sandbox), ``jobs`` at a time; on Linux and
macOS each is forked from one process that imported the grader once for the
class, and reads the key from a file made once. A grader that
crashes or hangs costs its student the marks it could not give and nobody
else's: it is killed at its time limit and the gradebook says why. The output
folder holds, per student, ``ID/results.json`` and ``ID/feedback.txt``, and
for the class ``gradebook.csv``: one row per student, the total and each
exercise's score.

Submissions are ``SUBMISSIONS/ID.ipynb`` or ``SUBMISSIONS/ID/*.ipynb`` (one
notebook in the student's folder, as Gradescope and most LMS exports lay
them out). A roster (CSV with an ``id`` column) adds a row for each student
who handed nothing in, and marks submissions from ids it does not list.

Where the key has per-student numbers (``tmlib.course.variants``), each
submission is graded with the numbers of the student its name says, drawn by
its grader from the course ``secret`` (handed to it in its environment, never
to the kernel); without a secret every one is graded with the defaults.

>>> read_roster_text("id,name\\nab12,Ada\\ncd34,Carl\\n")
['ab12', 'cd34']
"""

from __future__ import annotations

import ast
import csv
import io
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ..errors import BadValue

__all__ = ["find_submissions", "folder_name", "read_roster", "read_roster_text", "grade_all"]

_GRADER = ["tmlib.course.grade", "tmlib.course.sandbox", "nbclient"]  # what a grader imports
_MARGIN = 120.0  # seconds a grader may run past its notebook's limit: kernel start, sandbox


def read_roster_text(text: str) -> list[str]:
    """The student ids of a roster's CSV text (its ``id`` column, in order)."""
    rows = list(csv.DictReader(io.StringIO(text)))
    if rows and "id" not in rows[0]:
        raise BadValue(f"a roster needs an 'id' column; its columns are {list(rows[0])}")
    ids = [r["id"].strip() for r in rows if (r.get("id") or "").strip()]
    twice = sorted({i for i in ids if ids.count(i) > 1})
    if twice:
        raise BadValue(f"the roster lists {twice} more than once")
    return ids


def read_roster(path) -> list[str]:
    """The student ids of roster file ``path``."""
    return read_roster_text(Path(path).read_text(encoding="utf-8-sig"))


def find_submissions(folder) -> dict[str, Path]:
    """Student id -> submitted notebook, from ``folder`` (see the module doc)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BadValue(f"submissions must be a directory, got {str(folder)!r}")
    found: dict[str, Path] = {}
    for entry in sorted(folder.iterdir()):
        if entry.is_file() and entry.suffix == ".ipynb":
            found[entry.stem] = entry
        elif entry.is_dir():
            notebooks = sorted(entry.glob("*.ipynb"))
            if notebooks:
                found[entry.name] = notebooks[0]
    return found


def folder_name(student: str) -> str:
    """The folder a student's files go in: their id, with what a path cannot hold replaced.

    >>> folder_name("ada@uni.edu"), folder_name("a/b c")
    ('ada@uni.edu', 'a_b_c')
    """
    return "".join(c if c.isalnum() or c in "-_.@" else "_" for c in student) or "_"


def _imported(key: dict) -> list[str]:
    """The modules the key's checks import (its context, its checks' own imports).

    >>> _imported({"context": "import numpy as np\\nfrom tmlib import arm",
    ...            "checks": [{"source": "from . import x\\nimport sympy"}]})
    ['numpy', 'tmlib', 'sympy']
    """
    names = []
    for source in [key.get("context", "")] + [c.get("source", "") for c in key.get("checks", [])]:
        try:
            tree = ast.parse(source)
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names += [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                names.append(node.module)
    return list(dict.fromkeys(names))


def _processes():
    """Where grader processes come from: on Linux and macOS, forks of one server
    process that has imported the grader (``_preload``); else each a fresh interpreter."""
    import multiprocessing

    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    return multiprocessing.get_context(method)


def _preload(key: dict) -> None:
    """Have the server that grader processes are forked from import the grader and
    what the key's checks import: once for the class, not once a submission (a fresh
    interpreter's start and these imports are seconds of CPU, more than the grader's
    own work). Each fork is a process of its own, as alone as a started one: what
    one grader does dies with it. The server starts with the first class graded in
    this process, with that class's imports."""
    processes = _processes()
    if processes.get_start_method() == "forkserver":
        processes.set_forkserver_preload([*_GRADER, *_imported(key)])


def _grader(argv: list[str], env: dict, out: str, err: str) -> None:
    """A grader process: ``tmlib-course grade ARGV`` in ``env``, printing into files."""
    os.setsid()  # its own session, as a grader started on its own has
    os.environ.clear()
    os.environ.update(env)
    for fd, path in ((1, out), (2, err)):
        f = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        os.dup2(f, fd)
        os.close(f)
    from . import cli

    sys.exit(cli.main(argv))


def _run_grader(argv, env, timeout) -> subprocess.CompletedProcess:
    """Run ``tmlib-course grade ARGV`` in a grader process of its own, as
    ``subprocess.run`` would (its output captured, ``TimeoutExpired`` past ``timeout``)."""
    with tempfile.TemporaryDirectory(prefix="tmlib-grader-") as tmp:
        out, err = Path(tmp) / "stdout", Path(tmp) / "stderr"
        process = _processes().Process(target=_grader, args=(argv, env, str(out), str(err)))
        process.start()
        process.join(timeout)
        if process.exitcode is None:
            process.kill()
            process.join()
            raise subprocess.TimeoutExpired(argv, timeout)
        said = [
            f.read_text(encoding="utf-8", errors="replace") if f.exists() else ""
            for f in (out, err)
        ]
        return subprocess.CompletedProcess(argv, process.exitcode, *said)


def _grade_one(
    notebook, key, out_dir, cell_timeout, total_timeout, unsafe, student=None, secret=None
) -> dict:
    """Grade one submission in a grader process of its own; never raises."""
    from .variants import SECRET_ENV

    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / "results.json"
    target.unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "tmlib.course.cli", "grade", str(notebook), "--key", str(key)]
    cmd += ["--out", str(target), "--cell-timeout", f"{cell_timeout:g}"]
    cmd += ["--timeout", f"{total_timeout:g}"] + (["--unsafe"] if unsafe else [])
    env = {k: v for k, v in os.environ.items() if k != SECRET_ENV}
    if secret is not None:  # in the grader's environment, not on its command line
        cmd += ["--student", student]
        env[SECRET_ENV] = secret
    began = time.monotonic()
    try:
        # the arguments after "-m tmlib.course.cli", to a grader forked ready to run them
        run = _run_grader(cmd[3:], env, timeout=total_timeout + _MARGIN)
        problem = None if run.returncode == 0 else (run.stderr.strip()[-400:] or "no message")
    except subprocess.TimeoutExpired:
        problem = f"the grader ran past {total_timeout + _MARGIN:g} s and was stopped"
    seconds = time.monotonic() - began
    if problem is None:
        try:
            res = json.loads(target.read_text(encoding="utf-8"))
            (out_dir / "feedback.txt").write_text(run.stdout, encoding="utf-8")
            return {"status": "graded", "results": res, "seconds": seconds}
        except (OSError, ValueError) as e:
            problem = f"the grader left no readable results ({e})"
    (out_dir / "feedback.txt").write_text(f"not graded: {problem}\n", encoding="utf-8")
    return {"status": f"grader failed: {problem}", "results": None, "seconds": seconds}


def grade_all(
    submissions,
    key,
    out_dir,
    *,
    roster=None,
    jobs: int = 1,
    cell_timeout: float = 60.0,
    total_timeout: float = 600.0,
    unsafe: bool = False,
    progress=None,
    secret: str | None = None,
) -> Path:
    """Grade every submission in ``submissions`` with ``key``; returns the gradebook's path.

    ``secret``: the course secret, for a key with per-student numbers (each
    submission's name is its student's id).

    ``progress(done, total, student, row)`` is called as each one finishes
    (default: a line on standard error).
    """
    from .notebook import load_key

    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise BadValue(f"jobs must be a whole number >= 1, got {jobs!r}")
    loaded = load_key(key)
    exercises = loaded["exercises"]
    if secret is not None:
        from .variants import seed

        seed(secret, "probe", "probe.ipynb")  # a secret too short: refused before any grading
    elif loaded.get("numbers"):
        print(
            "grade-all: this key has per-student numbers and no course secret was given: "
            "every submission is graded with the default numbers",
            file=sys.stderr,
        )
    found = find_submissions(submissions)
    listed = read_roster(roster) if roster is not None else None
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    students = list(listed or []) + sorted(set(found) - set(listed or []))
    todo = [s for s in students if s in found]
    rows: dict[str, dict] = {}
    lock = threading.Lock()
    if progress is None:

        def progress(done, total, student, row):
            score = row["score"] if row["results"] else "-"
            print(
                f"[{done}/{total}] {student}: {score} ({row['status']}, {row['seconds']:.1f} s)",
                file=sys.stderr,
                flush=True,
            )

    def one(student):
        row = _grade_one(
            found[student],
            key_file,
            out_dir / folder_name(student),
            cell_timeout,
            total_timeout,
            unsafe,
            student,
            secret if loaded.get("numbers") else None,
        )
        row["score"] = row["results"]["score"] if row["results"] else 0.0
        with lock:
            rows[student] = row
            progress(len(rows), len(todo), student, row)

    _preload(loaded)
    with tempfile.TemporaryDirectory(prefix="tmlib-grade-all-") as private:
        key_file = Path(private) / "key.json"  # made once: no grader makes it from a notebook
        key_file.write_text(json.dumps(loaded), encoding="utf-8")
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            list(pool.map(one, todo))

    gradebook = out_dir / "gradebook.csv"
    names = [f"Exercise {e['id']}" for e in exercises]
    with open(gradebook, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["id", "score", "max_score", *names, "status"])
        total = sum(float(e["points"]) for e in exercises)
        for student in students:
            row = rows.get(student)
            if row is None:
                w.writerow([student, 0, f"{total:g}", *[0] * len(names), "no submission"])
                continue
            by_name = {}
            for t in (row["results"] or {}).get("tests", []):
                by_name[t["name"].split(":")[0]] = t["score"]
            status = row["status"]
            if listed is not None and student not in listed:
                status += "; not on the roster"
            w.writerow(
                [
                    student,
                    f"{row['score']:g}",
                    f"{total:g}",
                    *[f"{by_name.get(n, 0):g}" for n in names],
                    status,
                ]
            )
    return gradebook
