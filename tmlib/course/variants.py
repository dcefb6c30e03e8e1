"""Per-student variants: each student's own numbers, derived from a course secret.

A notebook states the numbers its exercises work with in one cell, each with
its default (today's number) and the recipe a student's number is drawn from:

>>> numbers(steps=(1000, draw.integers(600, 1400)), move=(200, draw.integers(100, 400)))
Numbers(steps=1000, move=200)

Outside a draw (the instructor's notebook, a plain release, a student's
kernel) that is the defaults. A per-student release (``tmlib-course release
--roster``) and the grader draw them with the seed of one student, which comes
from the course secret, the student's id and the notebook's name
(HMAC-SHA256), never from anything in the notebook:

>>> s = seed("a course secret of some length", "ab12", "01_forward_kinematics.ipynb")
>>> s
4866402982038608456
>>> with drawing(s):
...     numbers(steps=(1000, draw.integers(600, 1400)), move=(200, draw.integers(100, 400)))
Numbers(steps=749, move=244)

A value that is not a ``(default, recipe)`` pair is the number itself: that is
how the release writes a student's numbers into their notebook. ``where``, a
function of the ``Numbers``, keeps only draws for which the exercise still
makes sense (reachable, inside the joint ranges): a draw it refuses (False, or a
``ValueError`` such as the library's ``Unreachable``) is drawn again.

>>> numbers(steps=873, move=237)
Numbers(steps=873, move=237)
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import math
import os
from pathlib import Path

from ..errors import BadValue

__all__ = [
    "SECRET_ENV",
    "MIN_SECRET",
    "Numbers",
    "draw",
    "numbers",
    "drawing",
    "seed",
    "course_secret",
]

#: The environment variable that may hold the course secret.
SECRET_ENV = "TMLIB_COURSE_SECRET"
#: The shortest course secret accepted, in characters: a short one could be guessed.
MIN_SECRET = 16
_TRIES = 200  # draws tried before a recipe whose ``where`` refuses them all is an error

#: The seed of the student whose numbers are drawn now, or None (the defaults).
_seed: int | None = None


def seed(secret: str, student: str, notebook: str) -> int:
    """The seed of ``student``'s numbers in ``notebook``: HMAC-SHA256 with the course secret.

    ``notebook`` is the notebook's file name (a path is taken by its name).

    >>> seed("a course secret of some length", "cd34", "01_forward_kinematics.ipynb")
    5615339520337815058
    >>> seed("short", "cd34", "01_forward_kinematics.ipynb")
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: the course secret must be at least 16 characters, got 5
    """
    _check_secret(secret)
    for name, value in (("student", student), ("notebook", notebook)):
        if not isinstance(value, str) or not value.strip():
            raise BadValue(f"{name} must be a non-empty string, got {value!r}")
    message = f"tmlib-course variant\0{Path(notebook).name}\0{student.strip()}".encode()
    digest = hmac.new(secret.encode("utf-8"), message, hashlib.sha256).digest()
    return int.from_bytes(digest[:8], "big") >> 1  # 63 bits: an int every tool reads


def _check_secret(secret) -> None:
    if not isinstance(secret, str):
        raise BadValue(f"the course secret must be a string, got {type(secret).__name__}")
    if len(secret) < MIN_SECRET:
        raise BadValue(
            f"the course secret must be at least {MIN_SECRET} characters, got {len(secret)}"
        )


def course_secret(secret_file=None, environ=None) -> str:
    """The course secret: ``secret_file``'s text (ends stripped), else ``$TMLIB_COURSE_SECRET``.

    >>> course_secret(environ={SECRET_ENV: "0123456789abcdef"})
    '0123456789abcdef'
    >>> course_secret(environ={})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: no course secret: give --secret-file PATH or set TMLIB_COURSE_SECRET ...
    """
    environ = os.environ if environ is None else environ
    if secret_file is not None:
        try:
            secret = Path(secret_file).read_text(encoding="utf-8").strip()
        except OSError as e:
            raise BadValue(f"cannot read the secret file {str(secret_file)!r}: {e}") from None
        where = f"the secret file {str(secret_file)!r}"
    elif environ.get(SECRET_ENV):
        secret, where = environ[SECRET_ENV].strip(), SECRET_ENV
    else:
        raise BadValue(
            f"no course secret: give --secret-file PATH or set {SECRET_ENV} (at least "
            f"{MIN_SECRET} characters, the same for the release and the grader)"
        )
    try:
        _check_secret(secret)
    except BadValue as e:
        raise BadValue(f"{where}: {e}") from None
    return secret


@contextlib.contextmanager
def drawing(student_seed: int | None):
    """While it lasts, ``numbers`` draws with ``student_seed`` (None: the defaults).

    >>> with drawing(None):
    ...     numbers(x=(1, draw.integers(2, 3)))
    Numbers(x=1)
    """
    global _seed
    if student_seed is not None and (
        isinstance(student_seed, bool) or not isinstance(student_seed, int)
    ):
        raise BadValue(f"a seed is an int, got {student_seed!r}")
    before, _seed = _seed, student_seed
    try:
        yield
    finally:
        _seed = before


def _unit(student_seed: int, name: str, attempt: int) -> float:
    """A number in [0, 1) from the seed, the number's name and the try: the same everywhere."""
    digest = hashlib.sha256(f"{student_seed}:{name}:{attempt}".encode()).digest()
    return int.from_bytes(digest[:7], "big") / 2**56


class _Recipe:
    def pick(self, u: float):
        raise NotImplementedError


class _Integers(_Recipe):
    def __init__(self, lo: int, hi: int):
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (lo, hi)) or lo > hi:
            raise BadValue(f"draw.integers needs whole numbers lo <= hi, got {lo!r}, {hi!r}")
        self.lo, self.hi = lo, hi

    def pick(self, u):
        return self.lo + min(int(u * (self.hi - self.lo + 1)), self.hi - self.lo)

    def __repr__(self):
        return f"draw.integers({self.lo}, {self.hi})"


class _Uniform(_Recipe):
    def __init__(self, lo: float, hi: float, step: float):
        values = (lo, hi, step)
        if not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
            raise BadValue(f"draw.uniform needs finite numbers, got {lo!r}, {hi!r}, {step!r}")
        if not (lo <= hi and step > 0):
            raise BadValue(
                f"draw.uniform needs lo <= hi and step > 0, got {lo!r}, {hi!r}, {step!r}"
            )
        self.lo, self.hi, self.step = float(lo), float(hi), float(step)
        self.count = int(math.floor((self.hi - self.lo) / self.step + 1e-9)) + 1
        self.digits = max(0, -math.floor(math.log10(self.step)) + 2)

    def pick(self, u):
        k = min(int(u * self.count), self.count - 1)
        return round(self.lo + k * self.step, self.digits) + 0.0  # + 0.0: never -0.0

    def __repr__(self):
        return f"draw.uniform({self.lo:g}, {self.hi:g}, {self.step:g})"


class _Choice(_Recipe):
    def __init__(self, options):
        options = tuple(options)
        if not options or not all(_is_plain(o) for o in options):
            raise BadValue(f"draw.choice needs numbers or strings to choose from, got {options!r}")
        self.options = options

    def pick(self, u):
        return self.options[min(int(u * len(self.options)), len(self.options) - 1)]

    def __repr__(self):
        return f"draw.choice({list(self.options)!r})"


class draw:
    """The recipes a student's number is drawn from (each value equally likely).

    >>> draw.integers(-3, 3), draw.uniform(4.0, 9.0, 0.5), draw.choice(["up", "down"])
    (draw.integers(-3, 3), draw.uniform(4, 9, 0.5), draw.choice(['up', 'down']))
    """

    integers = _Integers  #: ``integers(lo, hi)``: a whole number from lo to hi, both included
    uniform = (
        _Uniform  #: ``uniform(lo, hi, step)``: lo, lo + step, ... up to hi, rounded to the step
    )
    choice = _Choice  #: ``choice(options)``: one of the options


def _is_plain(value) -> bool:
    if isinstance(value, bool | str) or value is None:
        return True
    if isinstance(value, int | float):
        return math.isfinite(value)
    return False


class Numbers:
    """The numbers a student works with, by name: ``numbers.steps``. Made by ``numbers``.

    >>> n = Numbers({"steps": 1000, "x": 4.5})
    >>> n.steps, n["x"], dict(n.items()), n
    (1000, 4.5, {'steps': 1000, 'x': 4.5}, Numbers(steps=1000, x=4.5))
    """

    __slots__ = ("_values",)

    def __init__(self, values: dict):
        object.__setattr__(self, "_values", dict(values))

    def __getattr__(self, name):
        try:
            return object.__getattribute__(self, "_values")[name]
        except KeyError:
            known = ", ".join(object.__getattribute__(self, "_values")) or "none"
            raise AttributeError(f"no number named {name!r} (the numbers are: {known})") from None

    def __setattr__(self, name, value):
        raise AttributeError("the numbers are read-only: change the numbers cell instead")

    def __getitem__(self, name):
        return self._values[name]

    def items(self):
        return self._values.items()

    def __eq__(self, other):
        return isinstance(other, Numbers) and self._values == other._values

    def __hash__(self):
        return hash(tuple(self._values.items()))

    def __repr__(self):
        return "Numbers(" + ", ".join(f"{k}={v!r}" for k, v in self._values.items()) + ")"


def numbers(where=None, **spec) -> Numbers:
    """The numbers of ``spec``: each ``name=(default, recipe)`` or ``name=value``.

    Outside ``drawing`` each is its default (or value); inside, each recipe is
    drawn from the seed, again until ``where(numbers)`` accepts them.

    >>> numbers(x=(5.0, draw.uniform(4.0, 9.0, 0.5)), where=lambda n: n.x < 4)
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: the default numbers Numbers(x=5.0) do not pass the numbers cell's where=
    """
    defaults, recipes = {}, {}
    for name, value in spec.items():
        if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], _Recipe):
            default, recipes[name] = value
        else:
            default = value
        if not _is_plain(default):
            raise BadValue(
                f"number {name!r} must be a finite number, a string or a bool (or a pair "
                f"(default, draw....)), got {default!r}"
            )
        defaults[name] = default
    if where is not None and not callable(where):
        raise BadValue(f"where must be a function of the numbers, got {where!r}")
    if _seed is None or not recipes:
        found = Numbers(defaults)
        if where is not None and not _accepts(where, found):
            raise BadValue(f"the default numbers {found!r} do not pass the numbers cell's where=")
        return found
    for attempt in range(_TRIES):
        values = {
            name: recipes[name].pick(_unit(_seed, name, attempt)) if name in recipes else value
            for name, value in defaults.items()
        }
        found = Numbers(values)
        if where is None or _accepts(where, found):
            return found
    raise BadValue(
        f"no draw of {sorted(recipes)} passed the numbers cell's where= in {_TRIES} tries: "
        f"widen the recipes or loosen where"
    )


def _accepts(where, found: Numbers) -> bool:
    try:
        return bool(where(found))
    except ValueError:  # the library refusing the numbers (Unreachable is one)
        return False
