"""The sketch pad's logic: pointer events -> strokes on the sheet, and the arm following them.

Plain functions and classes over plain data, so all of it runs and is tested
without a browser; ``tmlib.widgets.pad`` only wires a canvas to them.

The pad is the calibration sheet seen by a person standing behind the arm
(as ``tmlib.drawing.place`` lays a page): the pad's top edge is the sheet's
far edge, its bottom edge the near one (the base's side), its left edge the
arm's left (+y). Pad points are pixels, x to the right and y *down*, as a
browser gives them; ``ppi`` pixels make an inch.

>>> pad = SketchModel(width=550)          # LETTER: 11 in across, so 50 px per inch
>>> pad.height, pad.ppi
(425, 50.0)
>>> pad.pointer_down(275, 275)            # 3 in up from the near edge, on the centre line
>>> pad.pointer_move(276, 275)            # 1 px: too close to keep
False
>>> pad.pointer_move(325, 275)
True
>>> pad.pointer_up()
[(275.0, 275.0), (325.0, 275.0)]
>>> pad.sheet_strokes()[0]                # Cal Pt (5, 0), then 1 in to the arm's right
array([[ 5.,  0.],
       [ 5., -1.]])
"""

from __future__ import annotations

import math

import numpy as np

from ..drawing import LETTER, Sheet, as_strokes, check_reachable, pen_poses, place, resample
from ..kinematics import cart_cmd

__all__ = [
    "SketchModel",
    "route_event",
    "EVENT_TYPES",
    "follow_frames",
    "follow_stroke",
    "FOLLOW_SPACING",
    "FOLLOW_CLEARANCE",
]

#: Inches between animation frames when the arm follows a stroke (at 30 fps: 3 in/s,
#: within the real arm's tip speed of 2-7 in/s).
FOLLOW_SPACING = 0.1
#: How high the pen is lifted before and after a stroke it follows (inches).
FOLLOW_CLEARANCE = 0.5


def _point(x, y, what="point"):
    try:
        p = (float(x), float(y))
    except (TypeError, ValueError):
        raise ValueError(f"a {what} is two numbers (x, y) in pixels, got ({x!r}, {y!r})") from None
    if not all(math.isfinite(v) for v in p):
        raise ValueError(f"a {what} must be finite, got ({x!r}, {y!r})")
    return p


class SketchModel:
    """Strokes drawn with a pointer on a pad ``width`` pixels wide showing ``sheet``.

    ``strokes`` is the finished strokes, each a list of (x, y) pad pixels;
    ``current`` the one being drawn (None between strokes). Points closer than
    ``min_distance`` pixels to the last point kept are dropped (a mouse sends
    many), and points off the pad are moved onto its edge (a pointer dragged
    out of the canvas keeps drawing along the edge of the sheet).

    >>> pad = SketchModel(width=110)      # 10 px per inch
    >>> pad.load_strokes([[(0, 0), (110, 85)], [(55, 42)]])
    >>> len(pad.strokes), pad.undo(), len(pad.strokes)
    (2, [(55.0, 42.0)], 1)
    """

    def __init__(self, width: int = 550, *, sheet: Sheet = LETTER, min_distance: float = 2.0):
        if isinstance(width, bool) or not isinstance(width, int) or width < 50:
            raise ValueError(f"width is a whole number of pixels >= 50, got {width!r}")
        if not (isinstance(min_distance, int | float) and 0 <= min_distance < width / 10):
            raise ValueError(f"min_distance is a number of pixels >= 0, got {min_distance!r}")
        self.sheet = sheet
        self.width = width
        self.ppi = width / sheet.width  #: pixels per inch
        self.height = round(sheet.depth * self.ppi)
        self.min_distance = float(min_distance)
        self._strokes: list[list[tuple[float, float]]] = []
        self.current: list[tuple[float, float]] | None = None

    @property
    def strokes(self) -> list[list[tuple[float, float]]]:
        """The finished strokes, in pad pixels (a copy: change them with the methods).

        >>> SketchModel().strokes
        []
        """
        return [list(s) for s in self._strokes]

    def _clamp(self, x, y):
        x, y = _point(x, y)
        return (min(max(x, 0.0), float(self.width)), min(max(y, 0.0), float(self.height)))

    # --- the pointer -----------------------------------------------------------------

    def pointer_down(self, x, y) -> None:
        """Start a stroke at (x, y) pixels (a stroke left unfinished is finished first).

        >>> pad = SketchModel()
        >>> pad.pointer_down(-5, 30); pad.current        # off the pad: onto its edge
        [(0.0, 30.0)]
        """
        if self.current is not None:
            self.pointer_up()
        self.current = [self._clamp(x, y)]

    def pointer_move(self, x, y) -> bool:
        """Add (x, y) to the stroke being drawn; False if it was dropped (too close, or
        no stroke started: the pointer is only hovering).

        >>> pad = SketchModel(min_distance=2)
        >>> pad.pointer_move(5, 5), pad.pointer_down(0, 0), pad.pointer_move(1, 1)
        (False, None, False)
        >>> pad.pointer_move(2, 0), pad.current
        (True, [(0.0, 0.0), (2.0, 0.0)])
        """
        p = self._clamp(x, y)  # a bad point is an error even while hovering
        if self.current is None:
            return False
        last = self.current[-1]
        if math.hypot(p[0] - last[0], p[1] - last[1]) < max(self.min_distance, 1e-9):
            return False
        self.current.append(p)
        return True

    def pointer_up(self, x=None, y=None):
        """Finish the stroke (at (x, y) if given); returns it, or None if none was started.

        A click without a move is a stroke of one point: a dot.

        >>> pad = SketchModel()
        >>> pad.pointer_down(10, 10); pad.pointer_up()
        [(10.0, 10.0)]
        >>> pad.pointer_up() is None
        True
        """
        if self.current is None:
            return None
        if x is not None and y is not None:
            self.pointer_move(x, y)
        stroke, self.current = self.current, None
        self._strokes.append(stroke)
        return list(stroke)

    def undo(self):
        """Take back the stroke being drawn, else the last finished one; returns it (or None).

        >>> pad = SketchModel()
        >>> pad.load_strokes([[(1, 1)], [(2, 2)]])
        >>> pad.undo(), pad.strokes
        ([(2.0, 2.0)], [[(1.0, 1.0)]])
        """
        if self.current is not None:
            stroke, self.current = self.current, None
            return stroke
        return self._strokes.pop() if self._strokes else None

    def clear(self) -> None:
        """Forget every stroke: a blank pad.

        >>> pad = SketchModel()
        >>> pad.load_strokes([[(1, 1)]]); pad.clear(); pad.strokes
        []
        """
        self._strokes.clear()
        self.current = None

    def load_strokes(self, strokes, units: str = "px") -> None:
        """Replace the pad's strokes by ``strokes``: pad pixels (``units="px"``), or
        inches in the arm's frame on the sheet (``units="in"``, as ``place`` gives).

        A saved sketch stands in for the mouse this way (``points_text`` writes one).
        Unlike the pointer's, a point off the pad is an error: it names the point.

        >>> pad = SketchModel()
        >>> pad.load_strokes([[(5, 0), (6, 0)]], units="in")
        >>> pad.strokes
        [[(275.0, 275.0), (275.0, 225.0)]]
        >>> pad.load_strokes([[(5, 0), (12, 0)]], units="in")
        Traceback (most recent call last):
        ...
        ValueError: stroke 0, point 1 at (12, 0) in is off the pad's sheet (US letter,
        landscape: x 2 to 10.5, y -5.5 to 5.5 in)
        """
        if units not in ("px", "in"):
            raise ValueError(f"units are 'px' (pad pixels) or 'in' (sheet inches), got {units!r}")
        given = as_strokes(strokes)
        pixels = [self.to_pixels(s) for s in given] if units == "in" else given
        for k, (g, p) in enumerate(zip(given, pixels, strict=True)):
            off = (p < -1e-6).any(axis=1) | (p > (self.width + 1e-6, self.height + 1e-6)).any(
                axis=1
            )
            if off.any():
                j = int(np.flatnonzero(off)[0])
                (x0, y0), (x1, y1) = self.sheet.corners()[1], self.sheet.corners()[3]
                where = (
                    f"in is off the pad's sheet ({self.sheet.name}: x {x0:g} to {x1:g}, "
                    f"y {y0:g} to {y1:g} in)"
                    if units == "in"
                    else f"px is off the pad ({self.width} x {self.height} px)"
                )
                raise ValueError(f"stroke {k}, point {j} at ({g[j, 0]:.4g}, {g[j, 1]:.4g}) {where}")
        self.clear()
        self._strokes = [[self._clamp(x, y) for x, y in s] for s in pixels]

    # --- pixels and inches ---------------------------------------------------------

    def to_sheet(self, points) -> np.ndarray:
        """Pad pixels (n, 2) -> inches (x, y) in the arm's frame.

        >>> SketchModel().to_sheet([(0, 0), (550, 425)])   # far left, near right corners
        array([[10.5,  5.5],
               [ 2. , -5.5]])
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        s = self.sheet
        x = s.x_near + (s.depth * self.ppi - p[:, 1]) / self.ppi
        y = s.y_center + s.width / 2 - p[:, 0] / self.ppi
        return np.round(np.column_stack([x, y]), 12) + 0.0

    def to_pixels(self, points) -> np.ndarray:
        """Inches (x, y) in the arm's frame -> pad pixels (n, 2), the inverse of ``to_sheet``.

        >>> SketchModel().to_pixels([(5, 0)])
        array([[275., 275.]])
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        s = self.sheet
        px = (s.y_center + s.width / 2 - p[:, 1]) * self.ppi
        py = (s.depth - (p[:, 0] - s.x_near)) * self.ppi
        return np.round(np.column_stack([px, py]), 9) + 0.0

    def sheet_strokes(self) -> list[np.ndarray]:
        """The finished strokes on the sheet: inches in the arm's frame, ready for
        ``plan_drawing``. Made with ``place`` (scale 1, page up = away from the base),
        which also checks every point is on the sheet.

        >>> SketchModel().sheet_strokes()
        Traceback (most recent call last):
        ...
        ValueError: the pad is blank: draw something first
        """
        if not self._strokes:
            raise ValueError("the pad is blank: draw something first")
        page = [self._page(s) for s in self._strokes]  # inches, u right, v up from the near left
        u0 = min(p[:, 0].min() for p in page)
        u1 = max(p[:, 0].max() for p in page)
        v0 = min(p[:, 1].min() for p in page)
        v1 = max(p[:, 1].max() for p in page)
        s = self.sheet
        center = (s.x_near + (v0 + v1) / 2, s.y_center + s.width / 2 - (u0 + u1) / 2)
        return place(page, center=center, scale=1, sheet=s)

    def _page(self, stroke):
        p = np.asarray(stroke, dtype=float)
        return np.column_stack([p[:, 0], self.sheet.depth * self.ppi - p[:, 1]]) / self.ppi

    def points_text(self) -> str:
        """The strokes as a points file (``tmlib.drawing.parse_points`` reads it), in pixels.

        >>> pad = SketchModel()
        >>> pad.load_strokes([[(1, 2), (3, 4)], [(5, 6)]])
        >>> print(pad.points_text())
        # tmlib sketch pad, 550 x 425 px, 50 px per inch
        1, 2
        3, 4
        up
        5, 6
        """
        lines = [f"# tmlib sketch pad, {self.width} x {self.height} px, {self.ppi:g} px per inch"]
        for k, stroke in enumerate(self._strokes):
            if k:
                lines.append("up")
            lines += [f"{x:g}, {y:g}" for x, y in stroke]
        return "\n".join(lines)


#: The events a pad's canvas sends, and what each needs.
EVENT_TYPES = {"down": ("x", "y"), "move": ("x", "y"), "up": (), "undo": (), "clear": ()}


def route_event(model: SketchModel, event: dict):
    """Apply one event from the canvas (a dict) to ``model``; returns the finished
    stroke for an ``up`` that ended one, else None.

    Events: ``{"type": "down", "x": .., "y": ..}``, ``"move"`` (the same),
    ``"up"`` (x and y optional), ``"undo"``, ``"clear"``.

    >>> pad = SketchModel()
    >>> for e in [{"type": "down", "x": 10, "y": 10}, {"type": "move", "x": 20, "y": 10},
    ...           {"type": "up"}]:
    ...     done = route_event(pad, e)
    >>> done
    [(10.0, 10.0), (20.0, 10.0)]
    >>> route_event(pad, {"type": "wave"})
    Traceback (most recent call last):
    ...
    ValueError: unknown pad event 'wave': the events are down, move, up, undo, clear
    """
    if not isinstance(event, dict):
        raise ValueError(f"a pad event is a dict with a 'type', got {event!r}")
    kind = event.get("type")
    if kind not in EVENT_TYPES:
        raise ValueError(f"unknown pad event {kind!r}: the events are {', '.join(EVENT_TYPES)}")
    missing = [k for k in EVENT_TYPES[kind] if k not in event]
    if missing:
        raise ValueError(f"a {kind!r} event needs {' and '.join(missing)}, got {event!r}")
    if kind == "down":
        model.pointer_down(event["x"], event["y"])
    elif kind == "move":
        model.pointer_move(event["x"], event["y"])
    elif kind == "up":
        return model.pointer_up(event.get("x"), event.get("y"))
    elif kind == "undo":
        model.undo()
    else:
        model.clear()
    return None


# --- the arm follows a stroke -----------------------------------------------------------


def follow_frames(stroke, *, spacing=FOLLOW_SPACING, clearance=FOLLOW_CLEARANCE) -> np.ndarray:
    """Motor registers (frames, 6) that draw ``stroke`` (inches, arm frame) with the pen:
    down from ``clearance`` above its first point, along it ``spacing`` apart, and up
    again, the pen straight down (``cart_cmd``'s registers for every frame).

    Raises ``Unreachable`` naming the first point the pen cannot reach.

    >>> frames = follow_frames([(5, 0), (5, -0.2)])
    >>> frames.shape              # 6 frames down, 2 along, 5 up
    (13, 6)
    >>> frames[5]                        # on the paper at Cal Pt
    array([   0, -522, 1159,  384,  384, 1159])
    """
    (s,) = as_strokes([stroke])
    check_reachable([s], clearance=clearance, spacing=spacing)  # says which point, if any
    up = float(clearance)
    legs = [
        np.array([[*s[0], up], [*s[0], 0.0]]),
        np.column_stack([s, np.zeros(len(s))]),
        np.array([[*s[-1], 0.0], [*s[-1], up]]),
    ]
    points = np.vstack([resample(leg, spacing)[0][(1 if k else 0) :] for k, leg in enumerate(legs)])
    return cart_cmd(pen_poses(points))


def follow_stroke(view, stroke, *, fps=30.0, **options) -> np.ndarray:
    """Animate ``view`` (an ``ArmView``) drawing ``stroke`` (inches, arm frame); returns
    the frames (``follow_frames``). The view inks the paper where the pen touches it,
    and is left with the pen lifted above the stroke's end.

    >>> from tmlib.viz import ArmView
    >>> view = ArmView()
    >>> frames = follow_stroke(view, [(5, 0), (6, 0)])
    >>> view.tool_point().round(2) + 0
    array([6. , 0. , 0.5])
    """
    frames = follow_frames(stroke, **options)
    view.animate_steps(frames, fps=fps)
    return frames
