"""Grade a submitted notebook: run it in a real Jupyter kernel under time limits, collect scores.

The grader runs every cell in a fresh ``python3`` kernel, with the notebook's
folder as the working directory, a per-cell and a total time limit, and the
environment variable ``TMLIB_COURSE_SCORES`` naming a scratch file. Each check
cell that finishes appends its exercise's score to that file
(``tmlib.course.check``); the grader reads it afterwards. That makes the grade
robust to what a submission does:

* a cell that raises does not stop the run (later exercises are still graded),
  and the error is reported;
* a cell that runs past the per-cell limit is interrupted, and the run goes on;
  if the kernel does not answer the interrupt, it is killed at the total limit;
* an exercise whose check never reported scores 0 with the reason: its check
  cell is missing (deleted, or its ``check.exercise`` line changed), it raised,
  it timed out, or the run stopped before it.

Which exercises there are comes from the notebook's metadata, written by the
release (``tmlib-course release``), together with the check cells found in it;
each exercise's maximum is the one declared there, whatever a check cell claims.

``results(...)`` is Gradescope's ``results.json``: ``score``,
``execution_time``, ``output`` and ``tests`` (``name``, ``score``,
``max_score``, ``output``), keys always in that order.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

from .check import SCORES_ENV
from .notebook import METADATA_KEY, exercise_calls, exercises
from .variants import SECRET_ENV

__all__ = [
    "CELL_TIMEOUT",
    "TOTAL_TIMEOUT",
    "Refused",
    "grade",
    "grade_with_key",
    "sandbox_problem",
    "write_results",
    "summary",
    "execute",
]

CELL_TIMEOUT = 60.0  #: seconds a cell may run before it is interrupted
TOTAL_TIMEOUT = 600.0  #: seconds the whole notebook may run
_WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
_START_ATTEMPTS = 3  # tries to start a kernel before giving up
_KILL_GRACE = 10.0  # seconds past the total before a kernel that ignores interrupts is killed


def _client(nb, cwd, timeout, **kwargs):
    from nbclient import NotebookClient

    return NotebookClient(
        nb,
        timeout=timeout,
        kernel_name="python3",
        record_timing=False,
        startup_timeout=120,  # a loaded grading machine can be slow to start a kernel
        resources={"metadata": {"path": str(cwd)}},
        **kwargs,
    )


def _cell_name(nb, index: int) -> str:
    """'cell 31 (\'1 / 0\')': its place among all cells, and its first line to find it by."""
    line = next((s.strip() for s in nb.cells[index].source.splitlines() if s.strip()), "")
    line = line if len(line) <= 40 else line[:37] + "..."
    return f"cell {index + 1} ({line!r})"


def _cell_errors(cell) -> str | None:
    for out in cell.get("outputs", []):
        if out.get("output_type") == "error":
            value = str(out.get("evalue", "")).strip()
            return f"{out.get('ename', 'Error')}: {value}" if value else out.get("ename", "Error")
    return None


def _run_notes(nb, events, check_cells, stopped) -> list[str]:
    """What went wrong outside the check cells (time limits, errors), and an early stop."""
    notes = []
    for index, event in sorted(events.items()):
        if index in check_cells:
            continue
        where = _cell_name(nb, index)
        if event["timed_out"]:
            notes.append(f"{where} was stopped at the time limit of {event['limit']:g} s.")
        elif event["error"]:
            notes.append(f"{where} raised {event['error']}")
    if stopped:
        notes.append(f"The run stopped early: {stopped}.")
    return notes


class _NoKernel(RuntimeError):
    """The kernel did not start: worth another try, it says nothing about the submission."""


def _run(nb, cwd, env, cell_timeout, total_timeout, checks=None, kernel=None):
    """Run ``nb`` in place. Returns (per-cell events, why the run stopped early or None).

    A kernel that fails to start (on a busy machine, two kernels can race for a
    port) is started again, up to ``_START_ATTEMPTS`` times.
    """
    for attempt in range(1, _START_ATTEMPTS + 1):
        try:
            return _run_once(nb, cwd, env, cell_timeout, total_timeout, checks or {}, kernel)
        except _NoKernel as e:
            if attempt == _START_ATTEMPTS:
                return {}, f"the notebook could not be run: the kernel did not start ({e})"
    raise AssertionError("unreachable")


def _run_once(nb, cwd, env, cell_timeout, total_timeout, checks, kernel):
    """Run the cells in the kernel, and each of ``checks`` (index -> run) in this process.

    The total time limit starts when the kernel is up: a slow start is the
    machine's, not the submission's.
    """

    with contextlib.ExitStack() as stack:
        km = None
        if kernel is not None:
            try:
                km = stack.enter_context(kernel()).km
            except Exception as e:  # the sandbox did not start: the machine's trouble
                raise _NoKernel(f"{type(e).__name__}: {e}") from e
        return _run_in(nb, cwd, env, cell_timeout, total_timeout, checks, km)


def _run_in(nb, cwd, env, cell_timeout, total_timeout, checks, km):
    from nbclient.exceptions import DeadKernelError

    client = _client(
        nb,
        cwd,
        cell_timeout,
        allow_errors=True,
        interrupt_on_timeout=True,
        **({"km": km} if km is not None else {}),
    )
    names = [_cell_name(nb, i) for i in range(len(nb.cells))]
    events: dict[int, dict] = {}
    watchdog_fired = threading.Event()
    started = False

    def kill():
        watchdog_fired.set()
        process = getattr(getattr(client.km, "provisioner", None), "process", None)
        if process is not None:
            process.kill()
        elif km is not None:  # a sandboxed kernel's manager
            km.shutdown_kernel(now=True)

    grace = min(_KILL_GRACE, max(1.0, total_timeout / 4))
    watchdog = threading.Timer(total_timeout + grace, kill)
    watchdog.daemon = True
    try:
        with client.setup_kernel(env=env, stderr=subprocess.DEVNULL):
            started = True
            start = time.monotonic()
            watchdog.start()
            for index, cell in enumerate(nb.cells):
                if cell.cell_type != "code" or not cell.source.strip():
                    continue
                left = total_timeout - (time.monotonic() - start)
                if left <= 0:
                    return events, f"the total time limit of {total_timeout:g} s was reached"
                client.timeout = max(1, int(min(cell_timeout, left)))
                began = time.monotonic()
                try:
                    if index in checks:
                        deadline = began + min(cell_timeout, left)
                        events[index] = checks[index](client, index, deadline)
                        continue
                    client.execute_cell(cell, index)
                except DeadKernelError:
                    if watchdog_fired.is_set():
                        return events, (
                            f"the kernel was stopped at the total time limit of "
                            f"{total_timeout:g} s, in {names[index]}"
                        )
                    return events, f"the kernel died in {names[index]}"
                took = time.monotonic() - began
                events[index] = {
                    "error": _cell_errors(cell),
                    "timed_out": took >= client.timeout,
                    "limit": client.timeout,
                }
    except Exception as e:  # the run broke in a way the submission cannot be blamed for
        if not started and not watchdog_fired.is_set():
            raise _NoKernel(f"{type(e).__name__}: {e}") from e
        return events, f"the notebook could not be run: {type(e).__name__}: {e}"
    finally:
        watchdog.cancel()
    return events, None


def _read_scores(path: Path) -> dict[str, dict]:
    scores = {}
    if not path.exists():
        return scores
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            record = json.loads(line)
            scores[str(record["id"])] = record  # a check run twice: the last one counts
        except (ValueError, KeyError, TypeError):
            continue
    return scores


def _expected(nb) -> list[dict]:
    declared = nb.metadata.get(METADATA_KEY, {}).get("exercises", [])
    found = {e["id"]: e for e in exercises(nb)}
    listed = []
    for e in declared:
        try:
            listed.append(
                {"id": str(e["id"]), "points": float(e["points"]), "title": e.get("title")}
            )
        except (KeyError, TypeError, ValueError):
            continue
    ids = {e["id"] for e in listed}
    listed += [e for i, e in found.items() if i not in ids]
    return listed


def _test_name(e: dict) -> str:
    return f"Exercise {e['id']}" + (f": {e['title']}" if e.get("title") else "")


def _unscored(e, found, events, stopped):
    """Why exercise ``e`` has no score, as the test's output."""
    call = f'check.exercise("{e["id"]}", ...)'
    if e["id"] not in found:
        return (
            f"check cell missing: no cell runs {call}, so this exercise scores 0. "
            f"Copy the check cell back from the released notebook."
        )
    index = found[e["id"]]["cell"]
    event = events.get(index)
    if event is None:
        return f"not run: {stopped or 'the run stopped before its check cell'}."
    if event["timed_out"]:
        return (
            f"the check cell was stopped at the time limit of {event['limit']:g} s: "
            f"does your code loop forever?"
        )
    if event["error"]:
        hint = ""
        if event["error"].startswith("NameError"):
            hint = " (was a cell above it deleted, or did it fail?)"
        return f"the check cell failed: {event['error']}{hint}"
    return "the check cell ran but reported no score (did it change?)."


def grade(notebook, cell_timeout: float = CELL_TIMEOUT, total_timeout: float = TOTAL_TIMEOUT):
    """Run a submitted notebook and return Gradescope's results as a dict (see the module doc).

    Never raises for a bad submission: an unreadable notebook, a crash, a hang
    or deleted checks all give a results dict that says so.
    """
    import nbformat

    start = time.monotonic()
    path = Path(notebook)
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as e:
        msg = f"could not read {path.name} as a notebook: {type(e).__name__}: {e}"
        return results([], msg, time.monotonic() - start)
    expected = _expected(nb)
    found = {e["id"]: e for e in exercises(nb)}
    with tempfile.TemporaryDirectory(prefix="tmlib-grade-") as tmp:
        scores_file = Path(tmp) / "scores.jsonl"
        env = {**os.environ, SCORES_ENV: str(scores_file)}
        events, stopped = _run(nb, path.parent.resolve(), env, cell_timeout, total_timeout)
        scores = _read_scores(scores_file)

    tests = []
    for e in expected:
        record = scores.get(e["id"])
        if record is None:
            tests.append(_test(e, 0.0, _unscored(e, found, events, stopped)))
            continue
        try:
            score = min(max(float(record.get("score", 0.0)), 0.0), e["points"])
        except (TypeError, ValueError):
            score = 0.0
        output = str(record.get("output", ""))
        event = events.get(found.get(e["id"], {}).get("cell"))
        if event and event["timed_out"]:
            output += f"\n(this cell was stopped at the time limit of {event['limit']:g} s)"
        tests.append(_test(e, score, output))

    notes = _run_notes(nb, events, {e["cell"] for e in found.values()}, stopped)
    return results(tests, "\n".join(notes), time.monotonic() - start)


def _test(e, score, output):
    return {
        "name": _test_name(e),
        "score": round(score, 6),
        "max_score": e["points"],
        "output": output,
    }


def results(tests: list[dict], notes: str, seconds: float, unsafe: str | None = None) -> dict:
    """Gradescope's results dict from the tests, with the total and a summary first.

    >>> results([{"name": "Exercise 1.1", "score": 2.0, "max_score": 4.0, "output": ""}],
    ...         "", 3.14159)  # doctest: +ELLIPSIS
    {'score': 2.0, 'execution_time': 3.1, 'output': 'Total: 2/4', 'tests': [...]}
    """
    score = round(sum(t["score"] for t in tests), 6)
    total = sum(t["max_score"] for t in tests)
    output = f"Total: {score:g}/{total:g}" + (f"\n{notes}" if notes else "")
    res = {
        "score": score,
        "execution_time": round(seconds, 1),
        "output": output,
        "tests": tests,
    }
    if unsafe:  # Gradescope keeps extra_data with the submission
        res["extra_data"] = {"sandbox": False, "warning": unsafe}
    return res


def write_results(res: dict, out=None) -> Path:
    """Write ``results.json`` to ``out`` (a file, or a directory to put it in; default: here)."""
    target = Path(out) if out is not None else Path("results.json")
    if target.is_dir():
        target = target / "results.json"
    target.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(res, indent=2, ensure_ascii=False, allow_nan=False) + "\n"
    # written whole or not at all: a reader never sees half a file
    fd, tmp = tempfile.mkstemp(prefix=".results-", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target


def summary(res: dict) -> str:
    """A few lines for the terminal: each exercise's score, and what went wrong where it did.

    >>> print(summary(results([
    ...     {"name": "Exercise 1.1", "score": 4.0, "max_score": 4.0, "output": "..."},
    ...     {"name": "Exercise 1.2", "score": 0.0, "max_score": 3.0,
    ...      "output": "Exercise 1.2: 0/3\\n  ✗ 0/3  not done yet"}], "", 1.0)))
      4/4  Exercise 1.1
      0/3  Exercise 1.2
             ✗ 0/3  not done yet
    Total: 4/7
    """
    lines = []
    for t in res["tests"]:
        lines.append(f"{t['score']:>3g}/{t['max_score']:<3g} {t['name']}")
        if t["score"] < t["max_score"]:
            wrong = [s.strip() for s in t["output"].splitlines() if s.strip().startswith("✗")]
            for text in wrong or t["output"].splitlines()[:1]:
                lines.append(f"         {text}")
    lines.append(res["output"])
    return "\n".join(lines)


def _merge_streams(outputs) -> list:
    """Consecutive stream outputs of one name as one: where the kernel splits a cell's
    printing into messages varies from run to run.

    >>> _merge_streams([{"output_type": "stream", "name": "stdout", "text": "a"},
    ...                 {"output_type": "stream", "name": "stdout", "text": "b\\n"}])
    [{'output_type': 'stream', 'name': 'stdout', 'text': 'ab\\n'}]
    """
    merged = []
    for out in outputs:
        last = merged[-1] if merged else {}
        streams = out.get("output_type") == last.get("output_type") == "stream"
        if streams and out.get("name") == last.get("name"):
            last["text"] += out["text"]
        else:
            merged.append(out)
    return merged


def execute(notebook, timeout: float = CELL_TIMEOUT) -> None:
    """Run an instructor's notebook and save it with its outputs, for nbval to check.

    Saves nothing that changes from run to run: no cell timings, no stream output
    split where the kernel happened to send it (consecutive pieces are joined), no
    widget state and no widget views, whose model ids are new on every run (a widget's text
    form stays; nbval compares that and skips the view). nbclient keeps widget
    state while it runs, since an ``interact``'s output widget fails without it.
    Raises ``nbclient.exceptions.CellExecutionError`` (and leaves the file as it
    was) if a cell fails.
    """
    import nbformat

    path = Path(notebook)
    nb = nbformat.read(path, as_version=4)
    _client(nb, path.parent.resolve(), int(timeout)).execute(stderr=subprocess.DEVNULL)
    nb.metadata.pop("widgets", None)
    for cell in nb.cells:
        cell.metadata.pop("execution", None)
        if "outputs" in cell:
            cell.outputs = _merge_streams(cell.outputs)
        for out in cell.get("outputs", []):  # a fresh model id every run, and no state to show
            out.get("data", {}).pop(_WIDGET_VIEW, None)
    nbformat.write(nb, path)


# --- grading with the instructor's key ----------------------------------------------------


class Refused(RuntimeError):
    """The grader will not run a submission here (no sandbox, and not told ``unsafe``)."""


def sandbox_problem() -> str | None:
    """None when submissions can run in a sandbox here, else why not."""
    try:
        from . import sandbox
    except ImportError as e:
        return f"the sandbox module could not be loaded ({e})"
    return sandbox.unavailable()


def _assemble(nb, key):
    """The submission's cells with every check cell taken out and the key's put in.

    Returns (cells, {index: the key's check}). A cell is a check cell when it has a
    key check's id, or calls ``check.exercise`` at all: a submission's own checks
    never run. Each key check goes after the cell the instructor put it after
    (by cell id), else where its predecessor went, else at the end.
    """
    import nbformat

    key_ids = {c["cell_id"] for c in key["checks"]}
    cells = [
        c
        for c in nb.cells
        if c.get("id") not in key_ids and not (c.cell_type == "code" and exercise_calls(c.source))
    ]
    placed: list[tuple[object, dict | None]] = [(c, None) for c in cells]
    last = None
    for check_ in key["checks"]:
        want = check_["after"]
        after = [i + 1 for i, (c, k) in enumerate(placed) if not k and c.get("id") == want]
        at = after[0] if after else None
        if at is None:
            at = last if last is not None else len(placed)
        while at < len(placed) and placed[at][1] is not None:  # after checks already there
            at += 1
        cell = nbformat.v4.new_code_cell(check_["source"])
        cell.id = check_["cell_id"] or cell.id
        placed.insert(at, (cell, check_))
        last = at + 1
    return [c for c, _ in placed], {i: k for i, (_, k) in enumerate(placed) if k is not None}


def _asks(source: str) -> bool:
    """Does a check ask the kernel (``ex.ask``/``ex.value``), or score inside it (an old check)?"""
    return ".ask(" in source or ".value(" in source


def _kernel_part(source: str) -> str:
    """A check cell without its ``with check.exercise(...)`` blocks: its helpers and inputs.

    They run in the kernel too, so that the notebook's later cells find what the
    check cell defines; the checking itself (expected answers, scores) stays here.

    >>> print(_kernel_part('def f():\\n    return 1\\n\\n\\n'
    ...                    'with check.exercise("0.1", points=1) as ex:\\n'
    ...                    '    ex.equal(ex.ask("g"), f())\\nx = 2'))
    def f():
        return 1
    x = 2
    """
    import ast

    try:
        tree = ast.parse(source)
    except SyntaxError:
        return ""
    lines = source.splitlines()
    keep = []
    for node in tree.body:
        segment = ast.get_source_segment(source, node) or ""
        if isinstance(node, ast.With) and exercise_calls(segment):
            continue
        start = min([node.lineno] + [d.lineno for d in getattr(node, "decorator_list", [])])
        keep.append("\n".join(lines[start - 1 : node.end_lineno]))
    return "\n".join(keep)


def _reject_constant(text):
    raise ValueError(f"{text} is not a number JSON allows")


class KernelDied(BaseException):
    """The student's kernel died while a check asked it: no check may go on as if it had not."""


class _Asker:
    """Sends a check's questions to the student's kernel, and reads back plain answers."""

    def __init__(self, client, index, deadline):
        self.client, self.index, self.deadline = client, index, deadline

    def __call__(self, name, args):
        import nbformat
        from nbclient.exceptions import DeadKernelError

        from . import answers
        from .check import Stopped, StudentError

        left = self.deadline - time.monotonic()
        if left <= 0:
            raise Stopped("its time was up")
        question = nbformat.v4.new_code_cell(answers.request_code(name, args))
        self.client.timeout = max(1, int(left))
        began = time.monotonic()
        try:
            self.client.execute_cell(question, self.index, store_history=False)
        except DeadKernelError as e:
            raise KernelDied(f"the kernel died while asked for {name}") from e
        error = _cell_errors(question)
        if time.monotonic() - began >= self.client.timeout or (error or "").startswith(
            "KeyboardInterrupt"
        ):
            raise Stopped(f"{name} ran past {self.client.timeout:g} s")
        replies = [
            o["data"][answers.MIME]
            for o in question.get("outputs", [])
            if o.get("output_type") == "display_data" and answers.MIME in o.get("data", {})
        ]
        if not replies:
            raise StudentError(error or f"{name} gave no answer")
        reply = replies[-1]
        try:
            if isinstance(reply, str):
                reply = json.loads(reply, parse_constant=_reject_constant)
            if "answer" in reply:
                return answers.from_plain(reply["answer"])
            not_done, text = answers.format_exception(reply)
        except (TypeError, ValueError, AttributeError) as e:
            raise StudentError(f"an answer that is not plain data ({e})") from None
        if not_done:
            raise NotImplementedError(text)
        raise StudentError(text)


def _check_runner(key_check, ns, verdicts):
    """Run one key check in this process: the kernel is only asked for answers."""

    def run(client, index, deadline):
        import contextlib
        import io

        import nbformat
        from nbclient.exceptions import DeadKernelError

        from . import check

        helpers = _kernel_part(key_check["source"])
        if helpers.strip():  # errors here are the notebook's, seen again in its later cells
            client.execute_cell(nbformat.v4.new_code_cell(helpers), index, store_history=False)
        with check.grading(_Asker(client, index, deadline)) as finished:
            printed = io.StringIO()
            error = None
            try:
                code = compile(key_check["source"], f"<check {key_check['cell_id']}>", "exec")
                with contextlib.redirect_stdout(printed):
                    exec(code, ns)
            except KernelDied as e:
                raise DeadKernelError(str(e)) from e
            except DeadKernelError:
                raise
            except check.Stopped as e:
                error = f"stopped at the time limit ({e})"
            except Exception as e:  # the check itself failed: the key's fault, or a lost kernel
                error = f"{type(e).__name__}: {e}"
        for ex in finished:
            verdicts.setdefault(ex.id, ex)
        return {"error": error, "timed_out": False, "limit": 0, "check": True}

    return run


def _legacy_runner(key_check, scores):
    """Run an old check (one that asks nothing) in the kernel, then ask what it recorded.

    Its score is the kernel's word, and the results say so; it is kept between 0
    and the key's points, and anything but a finite number scores 0.
    """

    def run(client, index, deadline):
        import nbformat

        from . import answers

        cell = nbformat.v4.new_code_cell(key_check["source"])
        client.execute_cell(cell, index)
        error = _cell_errors(cell)
        ids = json.dumps(key_check["exercises"])
        question = nbformat.v4.new_code_cell(
            f"__import__('tmlib.course.answers', fromlist=['records']).records({ids!r})"
        )
        client.timeout = max(1, int(deadline - time.monotonic()))
        client.execute_cell(question, index, store_history=False)
        replies = [
            o["data"][answers.MIME]
            for o in question.get("outputs", [])
            if o.get("output_type") == "display_data" and answers.MIME in o.get("data", {})
        ]
        try:
            reply = json.loads(replies[-1]) if isinstance(replies[-1], str) else replies[-1]
            for r in reply["records"]:
                score = float(r["score"])
                if r["id"] in key_check["exercises"] and math.isfinite(score):
                    scores[str(r["id"])] = {"score": score, "output": str(r.get("output", ""))}
        except (IndexError, KeyError, TypeError, ValueError):
            pass
        return {"error": error, "timed_out": False, "limit": 0, "check": True}

    return run


def _end_tree(known: set[int]) -> None:
    """Kill every process this one started that is still alive, except ``known``.

    A plain kernel's forked children outlive it; with this process their
    subreaper (Linux), even those that left the kernel's session come back here.
    """
    for _ in range(3):
        alive = _children(os.getpid()) - known
        if not alive:
            return
        for pid in alive:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
        for pid in alive:  # reap those that are now ours, so that no zombie is left
            with contextlib.suppress(OSError):
                os.waitpid(pid, 0)


def _children(pid: int) -> set[int]:
    """All descendants of ``pid``, from /proc (empty where there is no /proc)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            stat = (entry / "stat").read_text()
            parents[int(entry.name)] = int(stat[stat.rindex(")") + 2 :].split()[1])
        except (OSError, ValueError, IndexError):
            continue
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _subreaper(on: bool) -> None:
    """While on, orphans of the kernel's tree are re-parented to this process (Linux)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(36, int(on), 0, 0, 0)  # PR_SET_CHILD_SUBREAPER
    except (OSError, AttributeError):
        pass


def grade_with_key(
    notebook,
    key,
    cell_timeout: float = CELL_TIMEOUT,
    total_timeout: float = TOTAL_TIMEOUT,
    unsafe: bool = False,
    student: str | None = None,
    secret: str | None = None,
) -> dict:
    """Grade a submission with the instructor's key (a dict from ``load_key``, or its path).

    The submission's own check cells are dropped and the key's run: the ids and
    points are the key's; a check that asks (``ex.ask``) runs here, in the
    grader, and only its questions reach the kernel. The kernel runs in a
    sandbox (``tmlib.course.sandbox``); where there is none, ``Refused`` is
    raised unless ``unsafe``, and then the results say so.

    A key with a numbers cell (per-student variants) has its numbers drawn here
    for ``student``, with the course ``secret`` (``tmlib.course.variants``);
    the checks use them, whatever numbers the submission holds. Without a
    ``student`` the checks use the defaults (a plain release's numbers).
    """
    import nbformat

    from .notebook import load_key, run_numbers

    start = time.monotonic()
    if not isinstance(key, dict):
        key = load_key(key)
    numbers_note = _numbers_note(key, student, secret)
    problem = sandbox_problem()
    if problem and not unsafe:
        raise Refused(f"no sandbox to grade in: {problem} (--unsafe grades without one)")
    warning = f"UNSAFE: graded without a sandbox ({problem})" if problem else None
    path = Path(notebook)
    expected = [
        {"id": str(e["id"]), "points": float(e["points"]), "title": e.get("title")}
        for e in key["exercises"]
    ]
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as e:
        msg = f"could not read {path.name} as a notebook: {type(e).__name__}: {e}"
        tests = [_test(e_, 0.0, "the notebook could not be read") for e_ in expected]
        return results(tests, "\n".join(filter(None, [warning, msg])), 0.0, warning)
    nb.cells, placed = _assemble(nb, key)

    ns: dict = {"__name__": "__tmlib_check__"}
    exec(compile(key.get("context", ""), "<check imports>", "exec"), ns)
    if key.get("numbers"):  # the student's numbers, drawn here: never read from the submission
        recipe = key["numbers"]
        ns[recipe["name"]] = run_numbers(
            recipe["source"],
            recipe["name"],
            key.get("context", ""),
            _student_seed(key, student, secret),
        )
    verdicts: dict = {}
    scores: dict = {}
    checks = {
        i: _check_runner(k, ns, verdicts) if _asks(k["source"]) else _legacy_runner(k, scores)
        for i, k in placed.items()
    }
    legacy = {e for k in placed.values() if not _asks(k["source"]) for e in k["exercises"]}
    found = {eid: {"cell": i} for i, k in placed.items() for eid in k["exercises"]}

    with tempfile.TemporaryDirectory(prefix="tmlib-grade-") as tmp:
        tmp = Path(tmp)
        work = tmp / "work"
        work.mkdir()
        (work / path.name).write_bytes(path.read_bytes())  # the one file the kernel sees
        env = {k: v for k, v in os.environ.items() if k not in (SCORES_ENV, SECRET_ENV)}
        if problem:  # no sandbox: this process collects and ends what the kernel leaves
            known = _children(os.getpid())
            _subreaper(True)
            try:
                events, stopped = _run(nb, work, env, cell_timeout, total_timeout, checks)
            finally:
                _end_tree(known)
                _subreaper(False)
        else:
            from .sandbox import SandboxedKernel

            events, stopped = _run(
                nb, work, env, cell_timeout, total_timeout, checks, lambda: SandboxedKernel(work)
            )

    tests = []
    for e in expected:
        ex = verdicts.get(e["id"])
        if ex is not None:
            tests.append(_test(e, min(max(ex.score, 0.0), e["points"]), ex.verdict()))
        elif e["id"] in legacy and e["id"] in scores:
            record = scores[e["id"]]
            try:
                score = min(max(float(record.get("score", 0.0)), 0.0), e["points"])
            except (TypeError, ValueError):
                score = 0.0
            note = "\n(scored in the notebook's kernel: this check asks nothing of it)"
            tests.append(_test(e, score if score == score else 0.0, str(record["output"]) + note))
        else:
            event = events.get(found.get(e["id"], {}).get("cell"))
            if event and event.get("check"):
                why = f"the check did not finish: {event['error'] or 'no verdict'}"
            else:
                why = _unscored(e, found, events, stopped)
            tests.append(_test(e, 0.0, why))

    notes = [warning] if warning else []
    notes += ([numbers_note] if numbers_note else []) + _run_notes(nb, events, placed, stopped)
    return results(tests, "\n".join(notes), time.monotonic() - start, warning)


def _numbers_note(key, student, secret) -> str | None:
    """What the results say of the numbers graded with; ValueError for a student without secret."""
    if student is not None and not (isinstance(student, str) and student.strip()):
        raise ValueError(f"student must be a non-empty id, got {student!r}")
    if not key.get("numbers") or student is None:  # no student: the defaults, everyone's
        return None
    if secret is None:
        raise ValueError(
            f"the key {key.get('notebook')!r} has per-student numbers: grading student "
            f"{student!r} needs the course secret (--secret-file PATH or {SECRET_ENV})"
        )
    return f"Graded with the numbers of student {student}."


def _student_seed(key, student, secret) -> int | None:
    from . import variants

    if student is None:
        return None
    return variants.seed(secret, student, key["notebook"])
