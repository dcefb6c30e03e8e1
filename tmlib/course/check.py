"""Check cells: grade one exercise with partial credit and a verdict a student can act on.

A check cell opens an exercise, runs a few sub-checks on what the student
wrote, each worth some of its points, and prints one verdict at the end:

>>> from tmlib.course import check
>>> with check.exercise("0.1", points=3, title="where is the hand?") as ex:
...     ex.near(17.8, 17.8, points=1, msg="x")
...     ex.near(0.0, 7.68, points=2, msg="z", hint="did you add H?")
Exercise 0.1 (where is the hand?): 1/3
  ✓ 1/1  x is right
  ✗ 0/2  z is off by 7.68 (got 0): did you add H?

Expected answers come from the library (``tmlib.kinematics`` and friends), so a
check cell states what is tested in a line or two. ``mistakes`` names wrong
answers a student is likely to give, and says what went wrong when one is met:

>>> with check.exercise("0.2", points=1) as ex:
...     ex.near(50.0, 0.8727, tol=1e-3, msg="the angle",
...              mistakes={"that is degrees: return radians": 50.0})
Exercise 0.2: 0/1
  ✗ 0/1  the angle is off by 49.13 (got 50): that is degrees: return radians

Unfinished work scores zero without stopping the notebook: a stub that raises
``NotImplementedError``, or a value left as ``...`` or ``None``, reads "not
done yet"; any other exception is reported and scores what was earned before it.

>>> def forward_xyz(q):
...     raise NotImplementedError("Exercise 0.3: write forward_xyz")
>>> with check.exercise("0.3", points=2) as ex:
...     ex.near(forward_xyz([0, 0]), [17.8, 7.68], points=2, msg="Home")
Exercise 0.3: 0/2 (not done yet)
  ✗ 0/2  not done yet: Exercise 0.3: write forward_xyz

A check asks the student's code for its answers with ``ex.ask("name", *args)``
(call the student's function ``name``) and ``ex.value("name")`` (read the
student's variable), and states what the answer should be with the library.
Run in the notebook, ``ask`` calls the function at once. Run by the grader
(``tmlib-course grade --key``), the whole check runs in the grader's own
process: only each question crosses into the student's kernel, and only plain
data comes back (``tmlib.course.answers``), so the expected answers, the
comparison and the score never meet the student's code:

>>> def joint_angle(motor, steps):
...     return -steps / 1125 if motor == "shoulder" else steps / 1125
>>> with check.exercise("0.8", points=1) as ex:
...     ex.near(ex.ask("joint_angle", "shoulder", -522), 0.464, tol=1e-3, msg="the shoulder")
Exercise 0.8: 1/1
  ✓ 1/1  the shoulder is right

A single number that is wrong is reported without the expected value (it would
give the answer away); ``reveal=True`` shows it. A check cell may end with
hidden checks between ``### BEGIN HIDDEN CHECKS`` and ``### END HIDDEN CHECKS``:
the release replaces them with ``ex.hidden()``, and only the grader runs them.

In a Jupyter kernel the verdict is shown in colour (a green ✓, a red ✗, each
with the word "passed" or "failed" for a screen reader), with the text above as
its plain-text form. A check that finds the student's function or variable
older than the text of the cell that defines it (the cell was edited, and saved,
but not run again) says "re-run the cell that defines `joint_angle`" instead of
grading the old version; a name no cell has run yet says which cell to run.

The numbers a notebook's exercises work with can be each student's own:
``numbers = check.numbers(steps=(1000, draw.integers(600, 1400)))`` is the
default, 1000, in a notebook, and the student's number in a per-student
release, where the grader draws the same number itself
(``tmlib.course.variants``); the checks then use ``numbers.steps``.

When the environment variable ``TMLIB_COURSE_SCORES`` names a file (the grader
sets it for checks that ask nothing, which still score in the student's
kernel), every finished exercise appends one JSON line to it:
``{"id": "0.1", "title": ..., "score": 1.0, "max_score": 3.0, "output": ...}``.
"""

from __future__ import annotations

import ast
import contextlib
import html
import json
import linecache
import os
import sys
import time
import traceback

import numpy as np

from .variants import Numbers, numbers

__all__ = ["SCORES_ENV", "Exercise", "exercise", "Stopped", "Numbers", "numbers"]

#: The environment variable naming the file the scores are appended to.
SCORES_ENV = "TMLIB_COURSE_SCORES"

_NOT_DONE = "not done yet"

#: Who answers ``ex.ask``: None in a notebook (the caller's globals), or the
#: grader's function ``(name, args or None) -> answer`` that asks the kernel.
_asker = None
#: While grading, the exercises the grader's checks finished, in order.
_finished: list | None = None
#: Every exercise finished in this process, as the lines of the scores file.
_records: list[dict] = []
#: When this module was loaded: a saved notebook older than this says nothing of this kernel.
_LOADED_AT = time.time()
#: The saved notebook last read: (path, mtime, its code cells as (source, execution count)).
_saved: tuple | None = None


def recorded() -> list[dict]:
    """What the checks finished in this process recorded, oldest first (a copy).

    >>> isinstance(recorded(), list)
    True
    """
    return list(_records)


@contextlib.contextmanager
def grading(asker):
    """While grading: ``ex.ask`` goes to ``asker(name, args or None)``, and the
    exercises the checks finish are collected in the list this yields.

    >>> with grading(lambda name, args: 42) as finished:
    ...     finished
    []
    """
    global _asker, _finished
    _asker, _finished = asker, []
    try:
        yield _finished
    finally:
        _asker, _finished = None, None


class StudentError(Exception):
    """The student's code raised, in their kernel: the text says what and where."""


class NotRun(BaseException):
    """The name a check asks for is not what its cell now says: the text says which cell to run.

    Not an ``Exception``, like ``Stopped``: a check's own ``except Exception``
    around a question must not take it for something the student's code raised.
    """


class Stopped(KeyboardInterrupt):
    """A question to the student's kernel was stopped at the time limit."""


def exercise(id: str, points: float, title: str | None = None) -> Exercise:
    """Open exercise ``id`` worth ``points``: use it as ``with check.exercise(...) as ex:``.

    >>> with exercise("0.4", points=1) as ex:
    ...     ex.equal(1 + 1, 2, msg="1 + 1")
    Exercise 0.4: 1/1
      ✓ 1/1  1 + 1 is right
    """
    return Exercise(id, points, title)


def _fmt(value) -> str:
    """A number or array for a verdict: short, and the same on every machine.

    >>> _fmt([[0], [0, 1]])              # ragged: numpy cannot make one array of it
    '[[0], [0, 1]]'
    """
    try:
        a = np.asarray(value)
    except ValueError:  # a ragged list
        a = np.asarray(None)
    if a.ndim == 0 and a.dtype.kind in "biuf":
        return f"{float(a):.4g}"
    if a.dtype.kind in "biuf" and a.size <= 6:
        return "[" + ", ".join(f"{float(v):.4g}" for v in a.ravel()) + "]"
    if a.dtype.kind in "biuf":
        return f"an array of shape {a.shape}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _same(a, b) -> bool:
    """Exact equality of numbers, strings, tuples or arrays, and of ragged lists of them.

    >>> _same((1, 2), [1, 2]), _same([[0], [0, 1]], [[0], [0, 1]]), _same([[0], [1]], [[0], [0, 1]])
    (True, True, False)
    """
    try:
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    except (TypeError, ValueError):  # ragged: numpy cannot make one array of it
        try:
            return bool(a == b)
        except (TypeError, ValueError):
            return False


def _is_not_done(value) -> bool:
    return value is None or value is Ellipsis


# Frames in these folders are library code, not the student's: tmlib itself, and
# everything installed with Python (numpy, the standard library, ...).
_LIBRARY_DIRS = tuple(
    {os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + os.sep}
    | {os.path.abspath(p) + os.sep for p in (sys.prefix, sys.base_prefix)}
)


def where_raised(tb) -> str:
    """' (in joint_angle, line 12)': the innermost frame of the student's own code."""
    frames = [
        f
        for f in traceback.extract_tb(tb)
        if not os.path.abspath(f.filename).startswith(_LIBRARY_DIRS)
    ]
    if not frames:
        return ""
    last = frames[-1]
    where = "" if last.name == "<module>" else f"in {last.name}, "
    return f" ({where}line {last.lineno})"


def _check_raised(tb) -> bool:
    """Did the checking code itself raise, and not the student's?

    It is when the error is raised in library code (tmlib, numpy) reached from
    no code but the check cell's own (its helpers included). While grading, the
    student's code runs in their kernel and its errors come back as
    ``StudentError``, so there it is any library error. An error in the check
    cell's own lines (unpacking an answer of the wrong shape) is the answer's.

    >>> with exercise("0.10", points=1) as ex:
    ...     ex.near(1.0, np.linalg.inv(np.zeros((2, 2)))[0, 0], msg="the answer")
    Exercise 0.10: 0/1
      ✗ 0/1  the check itself failed, not your code (LinAlgError: Singular matrix)
    """
    frames = traceback.extract_tb(tb)
    if not frames or not _is_library(frames[-1].filename):
        return False
    own = frames[0].filename
    return all(_is_library(f.filename) or f.filename == own for f in frames)


def _is_library(filename: str) -> bool:
    return os.path.abspath(filename).startswith(_LIBRARY_DIRS)


class Exercise:
    """One exercise being checked: sub-checks add up to ``points``.

    Made by ``exercise``. Each sub-check adds one line to the verdict; the
    verdict is printed, and the score recorded, when the ``with`` block ends.
    """

    def __init__(self, id: str, points: float, title: str | None = None):
        if not isinstance(id, str) or not id.strip():
            raise ValueError(f"an exercise id is a non-empty string like '1.2', not {id!r}")
        if not isinstance(points, int | float) or not points > 0:
            raise ValueError(f"exercise {id} must be worth a positive number of points")
        self.id, self.points, self.title = id, float(points), title
        self.lines: list[tuple[bool, float, float, str]] = []  # passed, earned, worth, text
        self.note: str | None = None  # why the exercise stopped early, if it did
        self.hidden_out = False  # the release took out hidden checks

    # --- sub-checks --------------------------------------------------------------

    def near(
        self,
        actual,
        expected,
        tol=1e-6,
        points=1,
        msg="the answer",
        hint=None,
        mistakes=None,
        reveal=False,
    ):
        """Is ``actual`` within ``tol`` (absolute) of ``expected``? Numbers or arrays.

        ``hint`` is shown when it is not; ``mistakes`` maps a message to a wrong
        answer, and the message is shown instead when ``actual`` is that answer.
        A wrong single number is shown without the expected one unless ``reveal``.

        >>> with exercise("0.5", points=1) as ex:
        ...     ex.near([1.0, 2.5], [1.0, 2.0], tol=0.01, msg="(x, y)")
        Exercise 0.5: 0/1
          ✗ 0/1  (x, y) is off by up to 0.5 (worst at index 1: got 2.5, expected 2)
        """
        if _is_not_done(actual):
            return self._add(False, points, f"{msg}: {_NOT_DONE}")
        want = np.asarray(expected, dtype=float)
        try:
            got = np.asarray(actual, dtype=float)
        except (TypeError, ValueError):
            kind = "a number" if want.ndim == 0 else f"numbers of shape {want.shape}"
            return self._add(
                False, points, f"{msg}: expected {kind}, got {_type_name(actual)} {_fmt(actual)}"
            )
        if got.shape != want.shape:
            shape = "a single number" if want.ndim == 0 else f"shape {want.shape}"
            got_shape = "a single number" if got.ndim == 0 else f"shape {got.shape}"
            return self._add(False, points, f"{msg}: expected {shape}, got {got_shape}")
        if not np.isfinite(got).all():
            return self._add(False, points, f"{msg}: got {_fmt(got)}, which is not a number")
        err = np.abs(got - want)
        if err.max(initial=0.0) <= tol:
            return self._add(True, points, f"{msg} is right")
        if got.ndim == 0:
            shown = f", expected {_fmt(want)}" if reveal else ""
            text = f"{msg} is off by {float(err):.4g} (got {_fmt(got)}{shown})"
        else:
            i = np.unravel_index(int(np.argmax(err)), err.shape)
            at = i[0] if len(i) == 1 else tuple(int(k) for k in i)
            text = (
                f"{msg} is off by up to {float(err.max()):.4g} "
                f"(worst at index {at}: got {_fmt(got[i])}, expected {_fmt(want[i])})"
            )
        return self._add(False, points, text + self._explain(got, hint, mistakes, tol))

    def close(self, *args, **kwargs):
        """Deprecated name of ``near`` (it read as "release a resource"); kept for one release."""
        return self.near(*args, **kwargs)

    def equal(
        self, actual, expected, points=1, msg="the answer", hint=None, mistakes=None, reveal=False
    ):
        """Is ``actual == expected`` exactly (integers, strings, tuples, arrays)?

        A wrong single number is shown without the expected one unless ``reveal``.

        >>> with exercise("0.6", points=1) as ex:
        ...     ex.equal(299, 300, msg="the hand motor's move", hint="it follows the elbow")
        Exercise 0.6: 0/1
          ✗ 0/1  the hand motor's move is 299, not the right value: it follows the elbow

        Ragged lists compare too (a list of lists of different lengths):

        >>> with exercise("0.6", points=1) as ex:
        ...     ex.equal([[1], [0, 1]], [[0], [0, 1]], msg="the closed inputs")
        Exercise 0.6: 0/1
          ✗ 0/1  the closed inputs is [[1], [0, 1]], expected [[0], [0, 1]]
        """
        if _is_not_done(actual):
            return self._add(False, points, f"{msg}: {_NOT_DONE}")
        if _same(actual, expected):
            return self._add(True, points, f"{msg} is right")
        try:
            single = np.ndim(expected) == 0
        except ValueError:  # a ragged list: numpy cannot tell its shape, and it is no number
            single = False
        if single and not isinstance(expected, str) and not reveal:
            text = f"{msg} is {_fmt(actual)}, not the right value"
        else:
            text = f"{msg} is {_fmt(actual)}, expected {_fmt(expected)}"
        return self._add(False, points, text + self._explain(actual, hint, mistakes, None))

    def true(self, condition, points=1, msg="the property", hint=None):
        """Does a property hold? ``msg`` says what should be true.

        >>> with exercise("0.7", points=1) as ex:
        ...     ex.true(17.9 <= 14.0, msg="the wrist stays within 2L", hint="is the arm longer?")
        Exercise 0.7: 0/1
          ✗ 0/1  the wrist stays within 2L: not so: is the arm longer?
        """
        if _is_not_done(condition):
            return self._add(False, points, f"{msg}: {_NOT_DONE}")
        if bool(np.all(condition)):
            return self._add(True, points, msg)
        return self._add(False, points, f"{msg}: not so" + (f": {hint}" if hint else ""))

    # --- asking the student's code -----------------------------------------------

    def ask(self, name: str, *args):  # pragma: no mutate block (its caller is sys._getframe(1))
        """The student's function ``name`` called with ``args``: their answer.

        In a notebook it is called at once; while grading, in the student's
        kernel, with ``args`` and the answer sent as plain data.
        """
        if _asker is not None:
            return _asker(name, args)
        return _lookup(name, sys._getframe(1))(*args)

    def value(self, name: str):  # pragma: no mutate block (as ask)
        """The student's variable ``name`` (as plain data, while grading)."""
        if _asker is not None:
            return _asker(name, None)
        return _lookup(name, sys._getframe(1))

    def hidden(self):
        """Where the release took out hidden checks: their points are the grader's to give."""
        self.hidden_out = True

    # --- the verdict -------------------------------------------------------------

    @staticmethod
    def _explain(got, hint, mistakes, tol):
        for message, wrong in (mistakes or {}).items():
            try:
                if tol is None:
                    matches = _same(got, wrong)
                else:
                    wrong = np.asarray(wrong, dtype=float)
                    matches = wrong.shape == np.shape(got) and np.allclose(
                        got, wrong, rtol=0, atol=tol
                    )
            except (TypeError, ValueError):
                matches = False
            if matches:
                return f": {message}"
        return f": {hint}" if hint else ""

    def _add(self, passed, points, text):
        if not isinstance(points, int | float) or points < 0:
            raise ValueError(f"a sub-check's points must be a number >= 0, not {points!r}")
        self.lines.append((passed, float(points) if passed else 0.0, float(points), text))

    @property
    def score(self) -> float:
        """Points earned so far (never more than the exercise is worth)."""
        return round(min(sum(earned for _, earned, _, _ in self.lines), self.points), 6)

    def _verdict_lines(self) -> tuple[str, list[tuple[bool | None, str]]]:
        """The first line, and each line after it as (passed or None, the text after its mark)."""
        name = f"Exercise {self.id}" + (f" ({self.title})" if self.title else "")
        done = [line for line in self.lines if not line[3].endswith(_NOT_DONE)]
        status = ""
        if (self.note or "").startswith(_NOT_DONE) or (self.lines and not done):
            status = f" ({_NOT_DONE})"
        head = f"{name}: {_num(self.score)}/{_num(self.points)}{status}"
        rows = [
            (passed, f"{_num(earned)}/{_num(worth)}  {text}")
            for passed, earned, worth, text in self.lines
        ]
        left = self.points - sum(worth for _, _, worth, _ in self.lines)
        if self.note:
            rows.append((False, f"0/{_num(left)}  {self.note}"))
        elif self.hidden_out and left > 0:
            rows.append((None, f"?/{_num(left)}  hidden checks, which the grader runs"))
        return head, rows

    def verdict(self) -> str:
        """The text the check cell prints."""
        head, rows = self._verdict_lines()
        return "\n".join([head] + [f"  {_MARKS[passed][0]} {text}" for passed, text in rows])

    def verdict_html(self) -> str:
        """The verdict as a notebook shows it: each mark in colour, with a word for a screen reader.

        >>> ex = Exercise("0.9", points=2)
        >>> ex.equal(2, 2, msg="two")
        >>> ex.equal(3, 4, msg="three")
        >>> page = ex.verdict_html()
        >>> page.splitlines()[0]
        '<pre class="tm-verdict"><b>Exercise 0.9: 1/2</b>'
        >>> mark, text = page.splitlines()[2].split("</span></span> ")
        >>> for part in mark.split("<span")[1:3]:
        ...     print(part)
         style="color: var(--jp-error-color0, #b71c1c); font-weight: bold" title="failed">
         aria-hidden="true">✗</span>
        >>> text
        '0/1  three is 3, not the right value</pre>'
        """
        head, rows = self._verdict_lines()
        out = [f'<pre class="tm-verdict"><b>{html.escape(head)}</b>']
        for passed, text in rows:
            mark, word, colour = _MARKS[passed]
            style = f"color: {colour}; font-weight: bold" if colour else "font-weight: bold"
            out.append(
                f'  <span style="{style}" title="{word}"><span aria-hidden="true">{mark}</span>'
                f'<span style="{_SCREEN_READER_ONLY}">{word}</span></span> {html.escape(text)}'
            )
        return "\n".join(out) + "</pre>"

    def _show(self):
        """Print the verdict; in a Jupyter kernel, show it in colour with its text as plain form."""
        shell = _kernel_shell() if _asker is None else None
        if shell is None:
            print(self.verdict())
            return
        from IPython.display import display

        display({"text/plain": self.verdict(), "text/html": self.verdict_html()}, raw=True)

    def _record(self):
        line = {
            "id": self.id,
            "title": self.title,
            "score": self.score,
            "max_score": self.points,
            "output": self.verdict(),
        }
        _records.append(line)  # for a grader that asks the kernel (checks that ask nothing)
        path = os.environ.get(SCORES_ENV)
        if not path:
            return
        with open(path, "a", encoding="utf-8") as f:
            f.write(json.dumps(line, ensure_ascii=False) + "\n")

    def __enter__(self) -> Exercise:
        return self

    def __exit__(self, kind, error, tb):
        if kind is None:
            worth = sum(w for _, _, w, _ in self.lines)
            if self.hidden_out and worth < self.points:
                pass  # the rest is in the hidden checks
            elif abs(worth - self.points) > 1e-9:
                raise ValueError(
                    f"exercise {self.id} is worth {_num(self.points)} points but its "
                    f"checks add up to {_num(worth)}"
                )
        elif issubclass(kind, NotImplementedError):
            self.note = f"{_NOT_DONE}: {error}" if str(error) else _NOT_DONE
        elif issubclass(kind, NotRun):
            self.note = str(error)
        elif issubclass(kind, StudentError):
            self.note = f"your code raised {error}"
        elif issubclass(kind, Stopped):
            self.note = f"stopped at the time limit before the checks finished ({error})"
        elif issubclass(kind, Exception) and _check_raised(tb):
            self.note = f"the check itself failed, not your code ({kind.__name__}: {error})"
        elif issubclass(kind, Exception):
            self.note = f"your code raised {kind.__name__}: {error}{where_raised(tb)}"
        else:  # KeyboardInterrupt (the grader's time limit, or the stop button), SystemExit
            self.note = f"stopped by {kind.__name__} before the checks finished"
        self._show()
        if _finished is not None:
            _finished.append(self)
        if _asker is None:
            self._record()
        return kind is not None and issubclass(kind, Exception | Stopped | NotRun)


# (mark, the word a screen reader says, its colour): the theme's own colours in JupyterLab,
# and where they are not defined, colours with at least 4.5:1 contrast on white.
_MARKS = {
    True: ("✓", "passed", "var(--jp-success-color0, #1b5e20)"),
    False: ("✗", "failed", "var(--jp-error-color0, #b71c1c)"),
    None: ("·", "not checked here", None),
}
# Read by a screen reader, not seen: a span one pixel wide, out of the text's flow.
_SCREEN_READER_ONLY = (
    "position: absolute; width: 1px; height: 1px; overflow: hidden; "
    "clip: rect(0 0 0 0); white-space: nowrap"
)


def _kernel_shell():
    """The IPython shell of the Jupyter kernel this runs in, or None (plain Python, a terminal)."""
    ipython = sys.modules.get("IPython")  # not imported here: a plain script stays light
    try:
        shell = ipython.get_ipython() if ipython is not None else None
    except Exception:
        return None
    return shell if getattr(shell, "kernel", None) is not None else None


def _lookup(name: str, frame):
    """The student's ``name``, as the check cell sees it: its locals, then its globals
    (a builtin of the same name is not the student's answer).

    Raises ``NotRun`` when the cell that defines it has changed since it ran, or
    names that cell when ``name`` is not defined at all.
    """
    for scope in (frame.f_locals, frame.f_globals):
        if name in scope:
            value = scope[name]
            stale = _safely(_stale, name, value)
            if stale:
                raise NotRun(stale)
            return value
    where = _safely(_defining_cell, name)
    if where:
        raise NotRun(f"`{name}` is not defined: run the cell that defines it ({where[0]})")
    # The student's, not the check's (raised here, in library code): the grader's words too.
    raise StudentError(f"NameError: name '{name}' is not defined (did its cell run?)")


def _safely(find, *args):
    """``find(*args)``, or None if it fails: a hint must never stop a check."""
    try:
        return find(*args)
    except Exception:
        return None


def _saved_cells() -> list[tuple[str, int | None]]:
    """The code cells of this kernel's notebook as last saved (source, execution count), or [].

    Only a notebook saved since this kernel started says anything about it: the
    execution counts in an older one are another kernel's.
    """
    global _saved
    shell = _kernel_shell()
    path = shell.user_ns.get("__session__") if shell is not None else None
    if not isinstance(path, str) or not path.endswith(".ipynb"):
        return []
    mtime = os.stat(path).st_mtime
    if mtime < _LOADED_AT:
        return []
    if _saved is None or _saved[:2] != (path, mtime):
        with open(path, encoding="utf-8") as f:
            cells = json.load(f).get("cells", [])
        code = [
            ("".join(c.get("source", "")), c.get("execution_count"))
            for c in cells
            if c.get("cell_type") == "code"
        ]
        _saved = (path, mtime, code)
    return _saved[2]


def _defines(source: str, name: str) -> bool:
    """Does a cell of ``source`` define ``name`` at its top level (def, class or assignment)?

    >>> _defines("def joint_angle(m, s):\\n    return s", "joint_angle")
    True
    >>> _defines("x = joint_angle(1, 2)", "joint_angle")
    False
    """
    lines = ["#" + l if l.lstrip().startswith(("%", "!")) else l for l in source.splitlines()]
    for node in ast.parse("\n".join(lines)).body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            if node.name == name:
                return True
        elif isinstance(node, ast.Assign | ast.AnnAssign | ast.AugAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                if any(isinstance(n, ast.Name) and n.id == name for n in ast.walk(target)):
                    return True
    return False


def _defining_cell(name: str) -> tuple[str, str, int | None] | None:
    """(where, source, execution count) of the saved cell that last defined ``name``, or None."""
    found = []
    for k, (source, count) in enumerate(_saved_cells()):
        with contextlib.suppress(SyntaxError, ValueError):
            if _defines(source, name):
                found.append((count or 0, k, source, count))
    if not found:
        return None
    _, k, source, count = max(found)
    first = next((line.strip() for line in source.splitlines() if line.strip()), "")
    first = first if len(first) <= 40 else first[:37] + "..."
    ran = f"last run as In [{count}]" if count else "which has not run"
    return f"the cell that starts {first!r}, {ran}", source, count


def _stale(name: str, value) -> str | None:
    """What to say when ``name`` came from an older text of its cell than the notebook saved.

    The saved cell that last defined ``name`` ran as In [n]; if what ran as In [n]
    is not the cell's text now, the cell was edited after it ran. A function
    must also have been made by In [n] (its code's source is that text), so a
    function defined again in another cell is not mistaken for stale.
    """
    found = _defining_cell(name)
    shell = _kernel_shell()
    if found is None or shell is None or not found[2]:
        return None
    _, source, count = found
    history = shell.history_manager
    if count >= len(history.input_hist_raw):
        return None  # a count this kernel has not reached: the file is another kernel's
    ran = history.input_hist_raw[count]
    if ran.rstrip() == source.rstrip():
        return None
    code = getattr(value, "__code__", None)
    if code is not None:
        made_by = "".join(linecache.getlines(code.co_filename))
        if made_by.rstrip() != history.input_hist_parsed[count].rstrip():
            return None
    return (
        f"re-run the cell that defines `{name}`: it was edited after it ran as In [{count}], "
        f"so this check would test the old `{name}`"
    )


def _type_name(value) -> str:
    return getattr(value, "type_name", None) or type(value).__name__


def _num(x: float) -> str:
    """4.0 -> '4', 2.5 -> '2.5'."""
    return f"{x:g}"
