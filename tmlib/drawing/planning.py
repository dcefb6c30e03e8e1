"""Path planning: strokes on the table -> ``@STEP`` waypoints within a tolerance.

Between two waypoints the Teachmover's controller moves every motor at once,
each linearly in half-steps, all finishing together (joint-interpolated
motion, ``shared/teachmover-facts.md``). So between registers A and B the pen
tip follows ``cart_disp(A + s (B - A))`` for s from 0 to 1: a curve, not the
straight line from A's point to B's. ``plan_drawing`` picks waypoints so that
this curve stays within ``tolerance`` of the intended line (a distance in
space: the pen pressing into the paper or lifting off it counts as much as
straying sideways), with as few moves as it can:

* every stroke is cut into candidate points ``spacing`` apart (its own points
  are always among them, so corners stay sharp);
* each candidate gets the integer registers the arm will really be given
  (``nearest_registers``: of the 3**5 register vectors around ``cart_cmd``'s
  rounding, the one that puts the pen nearest the point);
* from the current waypoint, the next is the farthest candidate whose move
  keeps the pen within ``tolerance`` of the stroke between them, measured
  both ways (the pen's curve near the stroke, and the stroke near the
  pen's curve), with the curve sampled densely and every candidate tested in
  one vectorised ``cart_disp`` call (greedy longest step);
* then a few candidates farther on are tried with the other register vectors
  round them (the 24 nearest of the 243): one that misses its point a little
  on the side the curve bows away from can keep a longer move within the
  tolerance. This saves about one move in six.

The pen goes down and up straight, vertically, through ``clearance`` inches
(planned the same way), and travels between strokes at that height, where
the tolerance is half the clearance so it never comes nearer the paper than
that. ``Move.kind`` says which a move is: ``"travel"`` (pen up, in the air),
``"lower"`` (the pen going down onto the paper: a drawing job may replace
these moves by the thesis' ``approach`` with the touch sensor), ``"draw"``
(pen on the paper) and ``"lift"``.

A plan is a list of moves, each the absolute motor registers ``[base,
shoulder, elbow, right wrist, left wrist, grip]`` after it, so consecutive
differences are the relative ``@STEP`` arguments (``Plan.relative_steps``).
The grip motor keeps the opening (J6 - J3) the same in every move: the pen is
held as it was when the plan started.

>>> from tmlib.drawing import SHAPES, place
>>> p = plan_drawing(place(SHAPES["square"], size=2))
>>> p.counts()
{'travel': 2, 'lower': 1, 'draw': 12, 'lift': 1}
>>> p.deviation <= p.tolerance
True
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from .. import Unreachable, arm, cart_cmd, cart_disp, joints, kinematics
from ..errors import BadValue
from ..paths import joint_move_problem  # the check the client makes too
from .strokes import LETTER, as_strokes, check_reachable, pen_poses, resample

__all__ = [
    "DEFAULT_TOLERANCE",
    "DEFAULT_CLEARANCE",
    "KINDS",
    "nearest_registers",
    "interpolate",
    "waypoint_deviations",
    "bow_floor",
    "Move",
    "Plan",
    "plan_drawing",
    "plot_plan",
]

#: The arm's resolution at the hand, rounded (the public figure is 0.011 in).
DEFAULT_TOLERANCE = 0.01
#: How far the pen is lifted above the paper between strokes (inches).
DEFAULT_CLEARANCE = 0.5
KINDS = ("travel", "lower", "draw", "lift")

_SPACING = 0.05  # inches between candidate waypoints along a stroke
_SAMPLES = 25  # points on the pen's curve per candidate move, while planning
_CHECK_SAMPLES = 101  # ... and when a plan reports its deviation
_BATCH = 48  # candidates tested in one vectorised call
_VARIANTS = 24  # register vectors tried per candidate beyond the farthest nearest one
_OFFSETS = np.array(list(itertools.product((-1, 0, 1), repeat=5)), dtype=np.int64)
# Offsets that differ only in how a change of J4 + J5 is split between the two wrist
# motors only roll the hand: the finger centre (the pen tip) is at the same point. Each
# such class shares its first member's miss, so that a tie of exact arithmetic stays a
# tie on every machine (computed apart, last-bit rounding would order them at random),
# and is broken by the split nearest cart_cmd's own rounding, then by the offsets' order.
_CLASS = np.column_stack([_OFFSETS[:, :3], _OFFSETS[:, 3] + _OFFSETS[:, 4]])
_SHARED = np.array([np.flatnonzero((_CLASS == c).all(axis=1))[0] for c in _CLASS])
_SPLIT = np.abs(_OFFSETS[:, 3]) + np.abs(_OFFSETS[:, 4])
#: Deviations closer than this (inches) are a tie: only rounding tells them apart.
_TIE = 1e-9


# --- registers ------------------------------------------------------------------------


def _in_ranges(steps):
    """Which register vectors (..., 6) are inside every joint range of ``arm.JOINT_LIMITS``."""
    return kinematics.within_ranges(joints.steps_to_angles(steps))


def nearest_registers(poses, roll_frame="arm") -> np.ndarray:
    """Integer registers that put the pen nearest each pose's point.

    ``cart_cmd`` rounds each motor on its own, which can leave the pen up to
    about 0.009 in from the point. Of the 3**5 = 243 register vectors within
    one half-step of that rounding (base, shoulder, elbow and the two wrist
    motors), this takes the one whose ``cart_disp`` (x, y, z) is nearest,
    among those inside every joint range; the grip motor is set so the opening
    J6 - J3 is the pose's grip, rounded. Vectors that differ only in how the
    wrist's half-steps are split between its two motors roll the hand but put
    the pen at the same point: of those, it takes the split nearest
    ``cart_cmd``'s (a rule, not the last bit of a rounding error, decides).
    Raises ``Unreachable`` as ``cart_cmd`` does.

    >>> pose = [7.0, -1.4, 0, -90, 0, 0]
    >>> cart_cmd(pose), nearest_registers(pose)
    (array([-222, -532,  953,  384,  384,  953]), array([-222, -532,  952,  385,  385,  952]))
    >>> def miss(steps):
    ...     return round(float(np.linalg.norm(cart_disp(steps)[:3] - pose[:3])), 4)
    >>> miss(cart_cmd(pose)), miss(nearest_registers(pose))
    (0.0065, 0.0013)
    """
    poses = np.asarray(poses, dtype=float)
    cand, miss = _register_options(poses, roll_frame)
    return cand[:, 0].reshape(poses.shape)


def _register_options(poses, roll_frame):
    """The 243 register vectors round each pose, nearest first, and how far each misses.

    Returns (options (n, 243, 6), miss (n, 243) inches, inf past a joint range).
    """
    rounded = cart_cmd(poses, roll_frame).reshape(-1, 6)  # checks the poses, names a bad one
    flat = poses.reshape(-1, 6)
    grip = np.rint(flat[:, 5] * arm.GRIP_STEPS_PER_INCH).astype(np.int64)
    cand = np.empty((len(flat), len(_OFFSETS), 6), dtype=np.int64)
    cand[:, :, :5] = rounded[:, None, :5] + _OFFSETS[None]
    cand[:, :, 5] = cand[:, :, 2] + grip[:, None]
    where = cart_disp(cand.reshape(-1, 6))[:, :3].reshape(len(flat), len(_OFFSETS), 3)
    miss = np.linalg.norm(where - flat[:, None, :3], axis=2)[:, _SHARED]
    miss[~_in_ranges(cand)] = np.inf
    # nearest first; among options at the same point, the wrist split cart_cmd rounded
    # to (then the offsets' order: lexsort is stable)
    order = np.lexsort((np.broadcast_to(_SPLIT, miss.shape), miss), axis=1)
    rows = np.arange(len(flat))[:, None]
    return cand[rows, order], miss[rows, order]


def interpolate(registers, samples=_CHECK_SAMPLES) -> np.ndarray:
    """Register vectors along each joint-interpolated move between consecutive rows.

    Returns shape (moves, samples, 6), floats: move k from ``registers[k]``
    to ``registers[k + 1]``, including both ends.

    >>> interpolate([[0, 0, 0, 0, 0, 0], [10, 0, -4, 0, 0, 0]], samples=3)
    array([[[ 0.,  0.,  0.,  0.,  0.,  0.],
            [ 5.,  0., -2.,  0.,  0.,  0.],
            [10.,  0., -4.,  0.,  0.,  0.]]])
    """
    r = np.asarray(registers, dtype=float)
    if r.ndim != 2 or r.shape[1] != 6 or len(r) < 2:
        raise BadValue(f"registers must be an (n >= 2, 6) array, got shape {r.shape}")
    s = np.linspace(0.0, 1.0, samples)[None, :, None]
    return r[:-1, None, :] + s * (r[1:] - r[:-1])[:, None, :]


# --- distances ------------------------------------------------------------------------


def segment_distances(p, a, b):
    """Distances from points p (..., P, 3) to segments a-b (..., M, 3): (..., P, M).

    >>> points, a, b = np.array([[0.0, 1, 0], [3, 0, 0]]), np.zeros((1, 3)), np.array([[2.0, 0, 0]])
    >>> segment_distances(points, a, b)     # above the segment; past its end
    array([[1.],
           [1.]])

    Written with matrix products (|p - a - t ab|^2 expanded), so the big
    (points x segments) arrays come out of BLAS rather than from broadcasting
    every coordinate; centre the coordinates near the points for accuracy.
    """
    ab = b - a
    den = np.einsum("...mk,...mk->...m", ab, ab)[..., None, :]
    ab_t, a_t = np.swapaxes(ab, -1, -2), np.swapaxes(a, -1, -2)
    dot = p @ ab_t - np.einsum("...mk,...mk->...m", a, ab)[..., None, :]  # (p - a) . ab
    t = np.clip(dot / np.where(den > 0, den, 1.0), 0.0, 1.0)
    ap2 = (
        np.einsum("...pk,...pk->...p", p, p)[..., :, None]
        - 2 * (p @ a_t)
        + np.einsum("...mk,...mk->...m", a, a)[..., None, :]
    )
    return np.sqrt(np.maximum(ap2 - t * (2 * dot - t * den), 0.0))


def _hausdorff(curve, path):
    """Two-way distance between a pen curve (S, 3) and a path polyline (T >= 2, 3)."""
    origin = path[0]
    curve, path = curve - origin, path - origin
    to_path = segment_distances(curve, path[:-1], path[1:]).min(axis=1)
    to_curve = segment_distances(path, curve[:-1], curve[1:]).min(axis=1)
    return float(max(to_path.max(), to_curve.max()))


def waypoint_deviations(points, registers, waypoints, samples=_CHECK_SAMPLES) -> np.ndarray:
    """How far the pen strays from a polyline on each move between waypoints (inches).

    ``points`` is the intended polyline (n, 3), ``registers`` (n, 6) the
    registers at its points, ``waypoints`` increasing indices into both (the
    first and last normally 0 and n - 1). Move k goes joint-interpolated from
    waypoint k to k + 1; its deviation is the larger of the farthest the pen's
    curve gets from the polyline between them, and the farthest that piece of
    polyline gets from the curve. All curves come from one ``cart_disp`` call.

    >>> pts = np.array([[6.0, -1, 0], [6, 1, 0]])
    >>> regs = nearest_registers(pen_poses(pts))
    >>> waypoint_deviations(pts, regs, [0, 1]).round(3)   # one @STEP across 2 in
    array([0.082])
    """
    points = np.asarray(points, dtype=float)
    registers = np.asarray(registers)
    w = np.asarray(waypoints, dtype=np.int64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) != len(registers):
        raise BadValue("points must be (n, 3) and registers (n, 6), with the same n")
    if len(w) < 2 or (np.diff(w) <= 0).any() or w[0] < 0 or w[-1] >= len(points):
        raise BadValue(f"waypoints must be increasing indices into the points, got {w}")
    curves = cart_disp(interpolate(registers[w], samples).reshape(-1, 6))[:, :3]
    curves = curves.reshape(len(w) - 1, samples, 3)
    return np.array([_hausdorff(curves[k], points[w[k] : w[k + 1] + 1]) for k in range(len(w) - 1)])


def _deviation_batch(points, start, i, js, ends, samples=_SAMPLES):
    """Deviations of the moves from registers ``start`` (at point i) to ``ends[k]``
    (at point ``js[k]``), all at once."""
    span = int(js.max()) - i  # segments of the polyline in play
    a, b = points[i : i + span], points[i + 1 : i + span + 1]
    s = np.linspace(0.0, 1.0, samples)[None, :, None]
    start = np.asarray(start, dtype=float)
    regs = start + s * (ends - start)[:, None, :]  # (J, S, 6)
    curve = cart_disp(regs.reshape(-1, 6))[:, :3].reshape(len(js), samples, 3)
    origin = points[i]
    curve, a, b = curve - origin, a - origin, b - origin
    length = (js - i)[:, None]  # segments of move j's piece of the polyline
    # the pen's curve -> the piece of polyline
    d = segment_distances(curve.reshape(-1, 3), a, b).reshape(len(js), samples, span)
    d[np.broadcast_to(np.arange(span)[None, None] >= length[:, :, None], d.shape)] = np.inf
    to_path = d.min(axis=2).max(axis=1)
    # the piece of polyline -> the pen's curve
    q = points[i : i + span + 1] - origin
    e = segment_distances(q[None], curve[:, :-1], curve[:, 1:]).min(axis=2)  # (J, span + 1)
    e[np.arange(span + 1)[None] > length] = 0.0
    return np.maximum(to_path, e.max(axis=1))


def _greedy(points, options, miss, start, tol, what):
    """Waypoints along a polyline, each as far as a move within ``tol`` can go.

    ``options``/``miss`` are ``_register_options`` of the points; ``start`` the
    registers the arm is at (near point 0). Returns (waypoint indices, the
    registers at every point: the nearest, or at a waypoint the one chosen).
    """
    n = len(points)
    registers = options[:, 0].copy()
    registers[0] = start
    waypoints = [0]
    i = 0
    while i < n - 1:
        here = registers[i]
        # 1. the farthest point whose nearest registers keep the move within tol
        passed, lo = [], i + 1
        while lo < n:
            js = np.arange(lo, min(lo + _BATCH, n))
            ok = _deviation_batch(points, here, i, js, registers[js]) <= tol
            passed.extend(int(j) for j in js[ok])
            if not ok[-min(8, len(ok)) :].any():
                break  # the last few fail too: longer moves will not come back
            lo = int(js[-1]) + 1
        best = None
        while passed and best is None:
            # the farthest few again, the curve sampled as densely as a plan reports it
            top, passed = np.array(passed[-8:]), passed[:-8]
            fine = _deviation_batch(points, here, i, top, registers[top], _CHECK_SAMPLES) <= tol
            best = (int(top[fine][-1]), registers[top[fine][-1]]) if fine.any() else None
        if best is None:
            err = float(miss[i + 1, 0])
            raise Unreachable(
                f"{what}: no move from ({_xyz(points[i])}) in stays within the tolerance "
                f"{tol:g} in: at ({_xyz(points[i + 1])}) the nearest half-step registers "
                f"already put the pen {err:.4f} in away (the arm's resolution is about "
                f"{arm.RESOLUTION} in)"
            )
        # 2. a little farther, with registers other than the nearest: one that misses
        # its point a little on the side the curve bows away from keeps the move closer
        better = _farther(points, options, miss, here, i, best[0], tol)
        j, registers[j] = better or best
        waypoints.append(j)
        i = j
    return waypoints, registers


def _farther(points, options, miss, here, i, j, tol):
    """A waypoint beyond j, with any of its nearest _VARIANTS register vectors, or None."""
    js = np.arange(j + 1, min(len(points), j + 1 + max(2, (j - i) // 2)))
    if not len(js):
        return None
    ends = options[js, :_VARIANTS]  # (J, V, 6)
    dev = _deviation_batch(points, here, i, np.repeat(js, _VARIANTS), ends.reshape(-1, 6))
    # (a waypoint that misses its point by nearly tol would leave the next move no room)
    good = (dev.reshape(len(js), _VARIANTS) <= tol) & (miss[js, :_VARIANTS] <= 0.8 * tol)
    for r in np.flatnonzero(good.any(axis=1))[::-1]:  # the farthest first
        cands = ends[r, good[r]]
        fine = _deviation_batch(points, here, i, np.full(len(cands), js[r]), cands, _CHECK_SAMPLES)
        if (fine <= tol).any():
            # the first (nearest its point) of those within a rounding error of the
            # least deviation: candidates that differ only in the hand's roll deviate
            # the same, and argmin alone would pick between them by last-bit rounding
            return int(js[r]), cands[np.flatnonzero(fine <= fine.min() + _TIE)[0]]
    return None


def _xyz(p):
    return ", ".join(f"{c:.4g}" for c in p)


def _check_inches(**values):
    for name, value in values.items():
        if not (np.isfinite(value) and value > 0):
            raise BadValue(f"{name} must be a positive number of inches, got {value!r}")


def bow_floor(a, b, tolerance=DEFAULT_TOLERANCE, *, grip=0.0, step=0.01) -> int:
    """The fewest joint-interpolated moves *any* plan can draw the straight line a-b with.

    A move whose pen stays within ``tolerance`` of a straight line bows at most
    2 ``tolerance`` away from its own chord: the curve and its chord both lie in
    the tube of that radius round the line. So cut the line, at points ``step``
    inches apart, into the fewest pieces whose moves bow no more than that,
    with real-valued joint angles (``kinematics.inverse``, no rounding to
    half-steps) and the pen straight down at the ``grip`` opening (a dynamic
    programme). A plan in whole half-steps cannot do with fewer; the one
    liberty taken is that the pieces' ends are on the line, where a plan's
    waypoints may be anywhere in the tube (which changes a move's bow only a
    little). ``a`` and ``b`` are (x, y) on the paper, inches, arm frame.

    >>> bow_floor((5.5, -2), (5.5, 2))   # 4 in across the arm: it swings round the base
    5
    >>> bow_floor((5.5, 0), (9.5, 0))    # 4 in straight out
    4
    >>> lines = [[(5.5, -2), (5.5, 2)], [(5.5, 0), (9.5, 0)]]
    >>> [plan_drawing([line]).counts()["draw"] for line in lines]   # the planner's moves
    [6, 5]
    """
    try:
        ends = np.array([a, b], dtype=float)
    except (TypeError, ValueError):
        ends = None
    if ends is None or ends.shape != (2, 2) or not np.isfinite(ends).all():
        raise BadValue(f"a and b are (x, y) points on the paper, inches; got {a!r}, {b!r}")
    _check_inches(tolerance=tolerance, step=step)
    check_reachable([ends], grip=grip, spacing=step)  # names a point the pen cannot reach
    points, _ = resample(ends, step)
    poses = pen_poses(points, 0.0, grip)
    poses[:, 3] = -0.5 * np.pi  # kinematics works in radians
    q = kinematics.inverse(poses)
    s = np.linspace(0.0, 1.0, 41)[None, :, None]
    fewest = np.full(len(points), np.inf)  # moves to reach each point
    fewest[0] = 0
    for i in range(len(points) - 1):
        js = np.arange(i + 1, len(points))
        curves = kinematics.forward(q[i] + s * (q[js] - q[i])[:, None, :])[..., :3]
        curves -= curves[:, :1]  # from the piece's start: segment_distances wants that
        bows = segment_distances(curves, curves[:, :1], curves[:, -1:]).max(axis=(1, 2))
        ok = js[bows <= 2 * tolerance]
        fewest[ok] = np.minimum(fewest[ok], fewest[i] + 1)
    if not np.isfinite(fewest[-1]):
        raise BadValue(f"no cut of the line into pieces {step:g} in apart bows little enough")
    return int(fewest[-1])


# --- plans ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Move:
    """One ``@STEP``: the absolute registers after it, and what the pen does on the way.

    ``kind`` is one of ``KINDS``; ``stroke`` the index of the stroke the move
    belongs to (None for the final park); ``deviation`` how far the pen strays
    from the line it should follow in this move (inches; NaN for a move with
    no line to follow: from the start pose and to the park pose).

    >>> m = Move((0, -522, 1159, 384, 384, 1159), "draw", 0, 0.004)
    >>> m.pen_down
    True
    """

    registers: tuple[int, int, int, int, int, int]
    kind: str
    stroke: int | None
    deviation: float

    @property
    def pen_down(self) -> bool:
        """Is the pen on the paper during this move?"""
        return self.kind == "draw"


@dataclass(frozen=True, eq=False)
class Plan:
    """A drawing as ``@STEP`` moves (see the module docstring).

    ``start`` is the registers before the first move; ``moves`` the moves;
    ``strokes`` the drawing as planned (inches, arm frame); the rest are the
    settings it was planned with.

    >>> from tmlib.drawing import SHAPES, place
    >>> plan_drawing(place(SHAPES["palm tree"]))
    <Plan: 59 moves (11 travel, 10 lower, 28 draw, 10 lift) for 10 strokes, within 0.0099 in>
    """

    start: tuple[int, int, int, int, int, int]
    moves: tuple[Move, ...]
    strokes: tuple[np.ndarray, ...]
    tolerance: float
    clearance: float
    roll: float
    roll_frame: str
    grip: float

    def __len__(self):
        return len(self.moves)

    def __repr__(self):
        counts = ", ".join(f"{n} {k}" for k, n in self.counts().items())
        return (
            f"<Plan: {len(self)} moves ({counts}) for {len(self.strokes)} "
            f"stroke{'' if len(self.strokes) == 1 else 's'}, "
            f"within {self.deviation:.4f} in>"
        )

    @property
    def registers(self) -> np.ndarray:
        """(moves, 6) integer registers after each move.

        >>> from tmlib.drawing import place
        >>> plan_drawing(place([[(0, 0), (1, 0)]], size=0.2)).registers[:2]
        array([[  15, -606,  899,  383,  383,  899],
               [  15, -523,  922,  383,  384,  922]])
        """
        return np.array([m.registers for m in self.moves], dtype=np.int64).reshape(-1, 6)

    def relative_steps(self) -> np.ndarray:
        """(moves, 6) relative half-steps: the arguments of each ``@STEP`` in turn.

        >>> from tmlib.drawing import place
        >>> p = plan_drawing(place([[(0, 0), (1, 0)]], size=0.2))
        >>> p.relative_steps()[0]   # Cal Pt-- to 0.5 in above the line's start
        array([  15,  585, -277,   -1,   -1, -277])
        >>> bool((p.relative_steps().cumsum(axis=0) + p.start == p.registers).all())
        True
        """
        r = np.vstack([np.asarray(self.start, dtype=np.int64)[None], self.registers])
        return np.diff(r, axis=0)

    @property
    def kinds(self) -> tuple[str, ...]:
        """The kind of every move.

        >>> from tmlib.drawing import place
        >>> plan_drawing(place([[(0, 0), (1, 0)]], size=0.5)).kinds
        ('travel', 'lower', 'draw', 'lift', 'travel')
        """
        return tuple(m.kind for m in self.moves)

    @property
    def pen_down(self) -> np.ndarray:
        """Boolean (moves,): is the pen on the paper during each move?

        >>> from tmlib.drawing import place
        >>> plan_drawing(place([[(0, 0), (1, 0)]], size=0.5)).pen_down
        array([False, False,  True, False, False])
        """
        return np.array([m.pen_down for m in self.moves], dtype=bool)

    @property
    def deviation(self) -> float:
        """The worst deviation of the pen near the paper (draw, lower and lift), inches.

        >>> from tmlib.drawing import place
        >>> round(plan_drawing(place([[(0, 0), (1, 0)]], size=0.5)).deviation, 4)
        0.0051
        """
        devs = [m.deviation for m in self.moves if m.kind != "travel"]
        return float(max(devs)) if devs else 0.0

    def counts(self) -> dict[str, int]:
        """How many moves of each kind.

        >>> from tmlib.drawing import place
        >>> plan_drawing(place([[(0, 0), (1, 0)], [(0, 1)]], size=0.5)).counts()
        {'travel': 3, 'lower': 2, 'draw': 1, 'lift': 2}
        """
        return {k: sum(m.kind == k for m in self.moves) for k in KINDS}

    def trace(self, samples=21) -> np.ndarray:
        """The pen tip along every move, (moves, samples, 3) inches (one cart_disp call).

        >>> from tmlib.drawing import place
        >>> plan = plan_drawing(place([[(0, 0), (1, 0)]], size=0.5))
        >>> plan.trace(samples=3)[2].round(2) + 0.0   # the pen-down move: start, middle, end
        array([[ 7.5 ,  0.25,  0.  ],
               [ 7.5 ,  0.  ,  0.  ],
               [ 7.5 , -0.25,  0.  ]])
        """
        r = np.vstack([np.asarray(self.start)[None], self.registers])
        pts = cart_disp(interpolate(r, samples).reshape(-1, 6))[:, :3]
        return pts.reshape(len(self.moves), samples, 3)


def _pose_registers(pose, roll_frame, grip, what):
    """Registers of a start or park pose, holding the pen at opening ``grip``.

    A named pose (Figure 6-16) is a place for the hand; the opening is the
    pen's. Given registers must hold the hand at that opening already.
    """
    opening = round(grip * arm.GRIP_STEPS_PER_INCH)
    if pose is None:
        return None
    if isinstance(pose, str):
        r = kinematics.named_pose_steps(pose, roll_frame=roll_frame)  # checks the name
        if pose != "Home":
            held = list(arm.CARTESIAN_POSES[pose][:5]) + [grip]
            r = cart_cmd(held, roll_frame)
        r[5] = r[2] + opening
        return r
    r = np.asarray(pose)
    if r.shape != (6,) or not np.issubdtype(r.dtype, np.integer):
        raise BadValue(
            f"a {what} pose is a name {arm.POSE_NAMES} or 6 integer registers, got {pose!r}"
        )
    if r[5] - r[2] != opening:
        raise BadValue(
            f"the {what} registers hold the hand {(r[5] - r[2]) / arm.GRIP_STEPS_PER_INCH:.3f} "
            f"in open (J6 - J3 = {r[5] - r[2]}), but grip={grip:g} in ({opening} half-steps): "
            "the plan would open or close the hand on the pen; pass the grip it holds"
        )
    return r.astype(np.int64)


def _options(points, roll, grip, roll_frame, what):
    """_register_options for pen points (n, 3), an Unreachable naming the first bad one."""
    poses = pen_poses(points, roll, grip)
    try:
        return _register_options(poses, roll_frame)
    except Unreachable:
        pass
    for pose in poses:  # only on the way to an error
        try:
            cart_cmd(pose, roll_frame)
        except Unreachable as err:
            raise Unreachable(f"{what} at ({_xyz(pose[:3])}) in: {err}") from None
    raise AssertionError("cart_cmd refused the block, no row alone")  # pragma: no cover, no mutate


def plan_drawing(
    strokes,
    *,
    tolerance=DEFAULT_TOLERANCE,
    clearance=DEFAULT_CLEARANCE,
    roll=0.0,
    roll_frame="arm",
    grip=0.0,
    start="Cal Pt--",
    park="Cal Pt--",
    spacing=_SPACING,
) -> Plan:
    """Plan a placed drawing (strokes in inches, arm frame; see ``place``) as moves.

    The pen is straight down (pitch -90 deg) with the given ``roll`` (in
    ``roll_frame``, 'arm' or 'cartesian', Figure 6-13), held at the ``grip``
    opening (inches; 0 is the hand closed, as at Cal Pt), which every move
    keeps. The plan starts from the registers of ``start`` (a named pose of
    Figure 6-16, with the hand at ``grip``; or 6 integer registers, which must
    hold the hand at ``grip``; None starts above the first stroke), travels
    ``clearance`` inches above the paper between strokes, and ends at
    ``park`` (the same choices; None stays above the last stroke). Every
    pen-down point is checked first: an ``Unreachable`` names the first that
    is not, in ``cart_cmd``'s words.

    >>> from tmlib.drawing import SHAPES, place
    >>> p = plan_drawing(place(SHAPES["circle"]))
    >>> p.counts()["draw"], p.deviation <= 0.01
    (28, True)
    >>> plan_drawing([[(5, 0), (14, 0)]])
    Traceback (most recent call last):
    ...
    tmlib.errors.Unreachable: stroke 0, point 1 at (14, 0) in cannot be drawn:
    pose [14, 0, 0, -90, 0, 0] is out of reach: its wrist would be 14.494 in from the
    shoulder, and the arm reaches 14 in (2L)
    """
    strokes = as_strokes(strokes)
    _check_inches(tolerance=tolerance, clearance=clearance, spacing=spacing)
    check_reachable(
        strokes, roll=roll, roll_frame=roll_frame, grip=grip, clearance=clearance, spacing=spacing
    )
    settings = (roll, grip, roll_frame)
    moves: list[Move] = []

    def here():
        return np.asarray(moves[-1].registers) if moves else start_regs

    def follow(points, kind, stroke, tol, what):
        """Moves along a polyline from where the arm is (near its first point)."""
        dense, _ = resample(points, spacing)
        options, miss = _options(dense, *settings, what)
        way, regs = _greedy(dense, options, miss, here(), tol, what)
        devs = waypoint_deviations(dense, regs, way)
        for j, dev in zip(way[1:], devs, strict=True):
            if not np.array_equal(regs[j], here()):  # a move of no steps is no move
                moves.append(Move(tuple(int(v) for v in regs[j]), kind, stroke, float(dev)))

    def jump(b, stroke, what):
        problem = joint_move_problem(here(), b, tolerance)
        if problem:
            raise Unreachable(f"{what}: {problem}")
        moves.append(Move(tuple(int(v) for v in b), "travel", stroke, float("nan")))

    start_regs = _pose_registers(start, roll_frame, grip, "start")
    up = float(clearance)
    previous = None  # the point above the last stroke's end
    for k, s in enumerate(strokes):
        above = np.array([*s[0], up])
        on = np.array([*s[0], 0.0])
        if previous is None:
            first = _options(above[None], *settings, f"stroke {k}, above its start")[0][0, 0]
            if start_regs is None:
                start_regs = first
            else:
                jump(first, k, f"the move from the start to above stroke {k}")
        else:
            follow(np.array([previous, above]), "travel", k, up / 2, f"travel to stroke {k}")
        follow(np.array([above, on]), "lower", k, tolerance, f"lowering onto stroke {k}")
        if len(s) > 1:
            flat = np.column_stack([s, np.zeros(len(s))])
            follow(flat, "draw", k, tolerance, f"stroke {k}")
        previous = np.array([*s[-1], up])
        follow(np.array([[*s[-1], 0.0], previous]), "lift", k, tolerance, f"lifting off {k}")
    if park is not None:
        jump(_pose_registers(park, roll_frame, grip, "park"), None, "the move to the park pose")
    return Plan(
        start=tuple(int(v) for v in start_regs),
        moves=tuple(moves),
        strokes=tuple(strokes),
        tolerance=float(tolerance),
        clearance=up,
        roll=float(roll),
        roll_frame=roll_frame,
        grip=float(grip),
    )


# --- plotting -------------------------------------------------------------------------


# How plot_plan's figure looks, apart from what it shows: the tests check what it shows, its
# sizes and greys are taste. The pen's path is solid, not the course style's dash cycle.
_PLOT_SIZE = (6, 5)
_PLOT_STYLE = {
    "sheet": {"color": "0.7", "lw": 1, "ls": "-"},
    "base": {"color": "0.85"},
    "pen": {"color": "k", "lw": 1.5, "ls": "-"},
    "travel": {"color": "C0", "lw": 0.8, "ls": "--"},
    "waypoint": {"marker": "o", "ls": "", "color": "C1", "ms": 2.5},
    "dot": {"marker": "o", "ls": "", "color": "k", "ms": 4},
}


def plot_plan(plan: Plan, ax=None, sheet=LETTER):
    """Plot a plan on the table as seen from behind the arm. Returns the axes.

    The pen's path on the paper is drawn solid (a stroke of one point as a
    black dot), the travel in the air dashed (colour C0), and the waypoints of
    the drawing as dots (colour C1); the colours are the style's own (the
    course's is colour-blind-safe), and the vertical axis is x (away
    from the base) and the horizontal y, growing to the left, so the picture
    is upright. The sheet's outline and the base (a circle at the origin) are
    drawn too.

    >>> from tmlib.drawing import SHAPES, place
    >>> ax = plot_plan(plan_drawing(place(SHAPES["square"], size=2)))
    >>> ax.get_xlabel(), ax.get_ylabel()
    ('y (in)', 'x (in)')
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=_PLOT_SIZE)
    if sheet is not None:
        c = np.vstack([sheet.corners(), sheet.corners()[:1]])
        ax.plot(c[:, 1], c[:, 0], **_PLOT_STYLE["sheet"])
    ax.add_patch(plt.Circle((0, 0), arm.BODY_RADIUS, **_PLOT_STYLE["base"]))
    trace = plan.trace()
    for move, pts in zip(plan.moves, trace, strict=True):
        if move.pen_down:
            ax.plot(pts[:, 1], pts[:, 0], **_PLOT_STYLE["pen"])
        elif move.kind == "travel":
            ax.plot(pts[:, 1], pts[:, 0], **_PLOT_STYLE["travel"])
    down = np.array([pts[-1] for m, pts in zip(plan.moves, trace, strict=True) if m.pen_down])
    if len(down):
        ax.plot(down[:, 1], down[:, 0], **_PLOT_STYLE["waypoint"])
    dots = np.array([s[0] for s in plan.strokes if len(s) == 1])
    if len(dots):
        ax.plot(dots[:, 1], dots[:, 0], **_PLOT_STYLE["dot"])
    ax.set_aspect("equal")
    ax.invert_xaxis()
    ax.set_xlabel("y (in)")
    ax.set_ylabel("x (in)")
    ax.set_title(f"{plan.counts()['draw']} pen-down moves, {len(plan)} in all")
    return ax
