"""Strokes, units, the calibration sheet and placement on the table.

A *stroke* is a list of (x, y) points drawn with the pen down; the pen is
lifted between strokes. A *drawing* is a list of strokes. Inside tmlib a stroke
is an (n, 2) float array; ``as_strokes`` turns lists of tuples into that and
says what is wrong with anything else. A stroke of one point is a dot.

Drawings are made in page coordinates: u to the right, v up, any unit.
``place`` puts one on the table in the arm's frame (inches, x away from the
base, y to the arm's left, z up), as a person standing behind the arm sees
it: the top of the page lies away from the base (+x) and its right edge on
the arm's right (-y).

The sheet. The manual's calibration grid (the thesis' Figure 4-1) is only an
image, so tmlib defines its own: a US-letter sheet in landscape, long edge
across the arm (y from -5.5 to 5.5 in), near edge at x = 2 in, 3/8 in in front
of the base (whose front is at x = 1 5/8 in), far edge at x = 10.5 in. The
calibration point Cal Pt (x 5, y 0) is then on the centre line, 3 in in from
the near edge. Every point of that sheet is reachable with the pen down and
pitch -90 deg (the reach at z = 0 runs from about 1.75 to 13.25 in from the
base axis). The default drawing is 4 in across, centred at (7.5, 0).

>>> square = [[(0, 0), (1, 0), (1, 1), (0, 1), (0, 0)]]
>>> place(square, size=2, center=(8, 0))[0]
array([[ 7.,  1.],
       [ 7., -1.],
       [ 9., -1.],
       [ 9.,  1.],
       [ 7.,  1.]])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import Unreachable, cart_cmd
from ..errors import BadValue

__all__ = [
    "MM_PER_INCH",
    "UNITS",
    "to_inches",
    "as_strokes",
    "bounding_box",
    "fit_unit_box",
    "Sheet",
    "LETTER",
    "A4",
    "DEFAULT_CENTER",
    "DEFAULT_SIZE",
    "place",
    "resample",
    "pen_poses",
    "check_reachable",
    "plot_strokes",
]

MM_PER_INCH = 25.4
#: Length units (Figure 6-12): the name, and how many of it make an inch.
UNITS = {"in": 1.0, "mm": MM_PER_INCH}
_UNIT_ALIASES = {
    "in": "in",
    "inch": "in",
    "inches": "in",
    "mm": "mm",
    "millimetre": "mm",
    "millimetres": "mm",
    "millimeter": "mm",
    "millimeters": "mm",
}


def _unit(units: str) -> str:
    try:
        return _UNIT_ALIASES[str(units).strip().lower()]
    except KeyError:
        raise BadValue(f"units must be 'in' or 'mm', not {units!r}") from None


def to_inches(value, units="in"):
    """A length, or an array of them, in ``units`` ('in' or 'mm') -> inches.

    >>> to_inches(25.4, "mm")
    1.0
    >>> to_inches([2, 3], "in")
    array([2., 3.])
    """
    per_inch = UNITS[_unit(units)]
    if np.ndim(value) == 0:
        return float(value) / per_inch
    return np.asarray(value, dtype=float) / per_inch


# --- strokes ------------------------------------------------------------------------


def as_strokes(strokes) -> list[np.ndarray]:
    """A drawing as a list of (n, 2) float arrays, checked.

    ``strokes`` is a list of strokes, each a list of (x, y) points (or an
    (n, 2) array). Raises ``BadValue`` (a ValueError) naming the first stroke
    that is not a list of finite (x, y) points.

    >>> as_strokes([[(0, 0), (1, 2)], [(3, 3)]])
    [array([[0., 0.],
           [1., 2.]]), array([[3., 3.]])]
    >>> as_strokes([(0, 0), (1, 2)])
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: stroke 0 has shape (2,): a stroke is a list of (x, y) points, and a
    drawing a list of strokes (for one list of points use connect_the_dots)
    """
    try:
        items = list(strokes)
    except TypeError:
        raise BadValue(f"a drawing is a list of strokes, not {type(strokes).__name__}") from None
    if not items:
        raise BadValue("a drawing needs at least one stroke, got none")
    out = []
    for k, stroke in enumerate(items):
        try:
            a = np.array(stroke, dtype=float)
        except (TypeError, ValueError):
            raise BadValue(f"stroke {k} is not a list of (x, y) numbers: {stroke!r}") from None
        if a.ndim != 2 or a.shape[1] != 2 or len(a) == 0:
            raise BadValue(
                f"stroke {k} has shape {a.shape}: a stroke is a list of (x, y) points, and a "
                "drawing a list of strokes (for one list of points use connect_the_dots)"
            )
        if not np.isfinite(a).all():
            j = int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])
            raise BadValue(f"stroke {k}, point {j} is not finite: {tuple(a[j])}")
        out.append(a)
    return out


def bounding_box(strokes):
    """(u_min, v_min, u_max, v_max) of a drawing.

    >>> bounding_box([[(0, 1), (2, 5)], [(-1, 3)]])
    (-1.0, 1.0, 2.0, 5.0)
    """
    allpts = np.vstack(as_strokes(strokes))
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def fit_unit_box(strokes, decimals=4) -> list[np.ndarray]:
    """Scale and shift a drawing so its larger side is 1 and it starts at (0, 0).

    The aspect ratio is kept; coordinates are rounded to ``decimals``.

    >>> fit_unit_box([[(2, 2), (6, 2), (6, 4)]])[0]
    array([[0. , 0. ],
           [1. , 0. ],
           [1. , 0.5]])
    """
    strokes = as_strokes(strokes)
    u0, v0, u1, v1 = bounding_box(strokes)
    side = max(u1 - u0, v1 - v0)
    if side == 0:
        raise BadValue("the drawing is a single point: it has no size to fit")
    return [np.round((s - (u0, v0)) / side, decimals) + 0.0 for s in strokes]


# --- the sheet and placement ----------------------------------------------------------


@dataclass(frozen=True)
class Sheet:
    """A sheet of paper on the table, in the arm's frame (inches).

    ``x_near`` is its edge nearest the base; it is centred on y = ``y_center``
    with ``width`` across (along y) and ``depth`` away from the base (along x).

    >>> LETTER.corners()
    array([[ 2. ,  5.5],
           [ 2. , -5.5],
           [10.5, -5.5],
           [10.5,  5.5]])
    >>> LETTER.contains([(5, 0), (11, 0)])
    array([ True, False])
    """

    name: str
    width: float
    depth: float
    x_near: float
    y_center: float = 0.0

    def corners(self) -> np.ndarray:
        """The four corners (x, y), counterclockwise seen from above from the near left."""
        x0, x1 = self.x_near, self.x_near + self.depth
        y0, y1 = self.y_center - self.width / 2, self.y_center + self.width / 2
        return np.array([[x0, y1], [x0, y0], [x1, y0], [x1, y1]], dtype=float)

    def contains(self, points, margin=0.0) -> np.ndarray:
        """Which (x, y) points lie on the sheet, at least ``margin`` in from its edges."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        x, y = p[:, 0], p[:, 1] - self.y_center
        return (
            (x >= self.x_near + margin)
            & (x <= self.x_near + self.depth - margin)
            & (np.abs(y) <= self.width / 2 - margin)
        )


#: US letter in landscape in front of the arm (see the module docstring).
LETTER = Sheet("US letter, landscape", width=11.0, depth=8.5, x_near=2.0)
#: A4 in landscape, laid the same way (297 x 210 mm); it is reachable all over too.
A4 = Sheet("A4, landscape", width=297 / MM_PER_INCH, depth=210 / MM_PER_INCH, x_near=2.0)
#: Where a drawing goes by default (inches, arm frame), and how big it is.
DEFAULT_CENTER = (7.5, 0.0)
DEFAULT_SIZE = 4.0


def place(
    strokes,
    center=None,
    size=None,
    *,
    scale=None,
    rotation=0.0,
    units="in",
    sheet=LETTER,
) -> list[np.ndarray]:
    """Put a drawing on the table: strokes in inches in the arm's frame.

    The drawing's bounding box is centred at ``center`` (x, y) and scaled so
    its larger side is ``size``; or, with ``scale``, its coordinates are
    multiplied by ``scale`` and read as lengths in ``units`` (``scale=1``
    keeps a drawing made in real units as it is). Give ``size`` or ``scale``,
    not both; with neither the size is ``DEFAULT_SIZE`` (4 in), and without
    ``center`` it is ``DEFAULT_CENTER`` (7.5, 0) in. ``center`` and ``size``
    are in ``units`` ('in' or 'mm', Figure 6-12). ``rotation`` turns the
    drawing counterclockwise, seen from above, by that many degrees. The page's
    up is +x, away from the base, and its right is -y (the arm's right).

    With a ``sheet`` (the default is ``LETTER``) every point must land on it:
    a ``BadValue`` (a ValueError) names the first that does not. ``sheet=None``
    skips that.

    >>> line = [[(0, 0), (10, 0)]]
    >>> place(line, center=(200, 0), size=50, units="mm")[0].round(3)
    array([[ 7.874,  0.984],
           [ 7.874, -0.984]])
    >>> place(line, rotation=90)[0]
    array([[5.5, 0. ],
           [9.5, 0. ]])
    >>> place(line, size=20)
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: stroke 0, point 0 lands at (7.5, 10) in, off the US letter, landscape
    sheet (x 2 to 10.5, y -5.5 to 5.5 in); at that centre the largest size that fits is 11 in
    """
    strokes = as_strokes(strokes)
    if size is not None and scale is not None:
        raise BadValue("give size or scale, not both")
    u0, v0, u1, v1 = bounding_box(strokes)
    side = max(u1 - u0, v1 - v0)
    if scale is not None:
        factor = to_inches(scale, units)
    else:
        size_in = DEFAULT_SIZE if size is None else to_inches(size, units)
        if not size_in > 0:
            raise BadValue(f"size must be positive, got {size!r}")
        if side == 0:
            raise BadValue("the drawing is a single point: give scale=, not size=")
        factor = size_in / side
    if center is None:
        cx, cy = DEFAULT_CENTER
    else:
        c = np.asarray(center, dtype=float)
        if c.shape != (2,) or not np.isfinite(c).all():
            raise BadValue(f"center must be two numbers (x, y), got {center!r}")
        cx, cy = to_inches(c, units)
    a = math.radians(rotation)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    mid = np.array([(u0 + u1) / 2, (v0 + v1) / 2])
    placed = []
    for s in strokes:
        uv = (s - mid) @ rot.T * factor
        placed.append(np.round(np.column_stack([cx + uv[:, 1], cy - uv[:, 0]]), 12) + 0.0)
    if sheet is not None:
        _check_on_sheet(placed, sheet, (cx, cy), factor * side, units)
    return placed


def _check_on_sheet(strokes, sheet, center, size, units):
    for k, s in enumerate(strokes):
        off = ~sheet.contains(s, margin=-1e-9)
        if off.any():
            j = int(np.flatnonzero(off)[0])
            (x0, y0), (x1, y1) = sheet.corners()[1], sheet.corners()[3]
            fits = _largest_size(strokes, sheet, center, size)
            per_unit = float(to_inches(1, units))
            # rounded down, so the size printed does fit
            advice = (
                f"; at that centre the largest size that fits is "
                f"{math.floor(fits / per_unit * 100) / 100:g} {units}"
                if fits > 0
                else "; that centre is itself off the sheet"
            )
            raise BadValue(
                f"stroke {k}, point {j} lands at ({s[j, 0]:.4g}, {s[j, 1]:.4g}) in, off the "
                f"{sheet.name} sheet (x {x0:.3g} to {x1:.3g}, y {y0:.3g} to {y1:.3g} in)" + advice
            )


def _largest_size(strokes, sheet, center, size) -> float:
    """The largest size (inches) at which ``strokes``, placed at ``size`` about
    ``center``, would land on ``sheet``: placement scales every point about the
    centre, so each point and each edge bound the scale."""
    cx, cy = center
    (x0, y0), (x1, y1) = sheet.corners()[1], sheet.corners()[3]
    if not (x0 <= cx <= x1 and y0 <= cy <= y1):
        return 0.0
    d = np.concatenate(strokes) - (cx, cy)  # each point's offset at this size
    limits = [np.inf]
    for offset, low, high in ((d[:, 0], x0 - cx, x1 - cx), (d[:, 1], y0 - cy, y1 - cy)):
        limits += list(high / offset[offset > 0]) + list(low / offset[offset < 0])
    return float(min(limits) * size)


def resample(stroke, spacing):
    """A stroke's points with extra points so no two are more than ``spacing`` apart.

    Every original point is kept (corners stay corners); each segment is cut
    into equal parts. Returns (points, index): ``index[j]`` is the position in
    the result of the stroke's point j.

    >>> pts, index = resample([(0, 0), (1, 0), (1, 0.5)], 0.4)
    >>> pts.round(4)
    array([[0.    , 0.    ],
           [0.3333, 0.    ],
           [0.6667, 0.    ],
           [1.    , 0.    ],
           [1.    , 0.25  ],
           [1.    , 0.5   ]])
    >>> index
    array([0, 3, 5])
    """
    s = np.asarray(stroke, dtype=float)
    if not spacing > 0:
        raise BadValue(f"spacing must be positive, got {spacing!r}")
    if len(s) == 1:
        return s.copy(), np.zeros(1, dtype=np.int64)
    seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
    parts = np.maximum(np.ceil(seg / spacing - 1e-9), 1).astype(np.int64)
    index = np.concatenate([[0], np.cumsum(parts)])
    seg_of = np.repeat(np.arange(len(seg)), parts)
    frac = (np.arange(index[-1]) - index[seg_of]) / parts[seg_of]
    body = s[seg_of] + frac[:, None] * (s[seg_of + 1] - s[seg_of])
    return np.round(np.vstack([body, s[-1:]]), 12), index


# --- reachability ---------------------------------------------------------------------


def pen_poses(xyz, roll=0.0, grip=0.0):
    """Poses ``[x, y, z, pitch, roll, grip]`` for pen points, the pen straight down.

    ``xyz`` is an (n, 2) array (z = 0, the paper) or (n, 3); pitch is -90 deg.

    >>> pen_poses([(5, 0)])
    array([[  5.,   0.,   0., -90.,   0.,   0.]])
    """
    p = np.asarray(xyz, dtype=float)
    p = p.reshape(-1, p.shape[-1])
    if p.shape[1] == 2:
        p = np.column_stack([p, np.zeros(len(p))])
    n = len(p)
    return np.column_stack([p[:, :3], np.full(n, -90.0), np.full(n, roll), np.full(n, grip)])


def check_reachable(strokes, *, roll=0.0, roll_frame="arm", grip=0.0, clearance=0.0, spacing=None):
    """Check every pen-down point of a placed drawing (inches, arm frame) is reachable.

    Pen down means z = 0 (the paper), pitch -90 deg, the given roll (in
    ``roll_frame``, Figure 6-13) and grip. With ``clearance`` > 0 the points
    that far above each stroke's ends (where the pen is lifted) are checked
    too; with ``spacing`` the lines between the points are checked every
    ``spacing`` inches. Returns the motor half-steps of every stroke's points;
    raises ``Unreachable`` naming the first point that is not reachable and
    why, in ``cart_cmd``'s words.

    >>> check_reachable([[(5, 0), (6, 1)]])[0]
    array([[   0, -522, 1159,  384,  384, 1159],
           [ 186, -543, 1051,  384,  384, 1051]])
    >>> check_reachable([[(5, 0), (14, 0)]])
    Traceback (most recent call last):
    ...
    tmlib.errors.Unreachable: stroke 0, point 1 at (14, 0) in cannot be drawn:
    pose [14, 0, 0, -90, 0, 0] is out of reach: its wrist would be 14.494 in from the
    shoulder, and the arm reaches 14 in (2L)
    """
    strokes = as_strokes(strokes)
    steps = []
    for k, s in enumerate(strokes):
        steps.append(_checked(s, roll, roll_frame, grip, lambda j, k=k: f"stroke {k}, point {j}"))
        if spacing is not None:
            dense, index = resample(s, spacing)
            seg = np.searchsorted(index, np.arange(len(dense)), side="right") - 1

            def where(j, k=k, seg=seg):
                return f"stroke {k}, on the line from point {seg[j]} to {seg[j] + 1},"

            _checked(dense, roll, roll_frame, grip, where)
        if clearance:
            ends = np.column_stack([s[[0, -1]], np.full(2, float(clearance))])
            _checked(
                ends,
                roll,
                roll_frame,
                grip,
                lambda j, k=k: (
                    f"stroke {k}, {clearance:g} in above its {('first', 'last')[j]} point,"
                ),
            )
    return steps


def _checked(points, roll, roll_frame, grip, where):
    """cart_cmd on all points at once; on failure find the first bad one and say where."""
    poses = pen_poses(points, roll, grip)
    try:
        return cart_cmd(poses, roll_frame)
    except Unreachable:
        pass
    for j, pose in enumerate(poses):  # only on the way to an error
        try:
            cart_cmd(pose, roll_frame)
        except Unreachable as err:
            xy = ", ".join(f"{c:.4g}" for c in pose[: 3 if pose[2] else 2])
            raise Unreachable(f"{where(j)} at ({xy}) in cannot be drawn: {err}") from None
    raise AssertionError("cart_cmd refused the block but no single row")  # pragma: no cover


# --- plotting -------------------------------------------------------------------------


def plot_strokes(strokes, ax=None, **style):
    """Plot a drawing: one line per stroke, equal axes. Returns the axes.

    ``style`` goes to ``ax.plot`` (e.g. ``color="k"``).

    >>> ax = plot_strokes([[(0, 0), (1, 1)], [(1, 0), (0, 1)]])
    >>> len(ax.lines)
    2
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    # solid unless asked: a style whose cycle steps through dash patterns (the course's)
    # would draw each stroke of one picture in another
    style = {"color": "k", "lw": 1.5, "ls": "-", **style}
    for s in as_strokes(strokes):
        marker = "o" if len(s) == 1 else None
        ax.plot(s[:, 0], s[:, 1], marker=marker, **style)
    ax.set_aspect("equal")
    return ax
