"""Geometric forward and inverse kinematics of the Teachmover (thesis Chapter 4).

Two levels:

* ``forward`` / ``inverse`` work in the geometric model's own units: joint
  vectors ``[theta1, theta2, theta3, P, R, G]`` (see ``tmlib.joints``) and poses
  ``[x, y, z, P, R, G]``, lengths in inches and angles in radians, roll
  relative to the arm.
* ``cart_cmd`` / ``cart_disp`` are the thesis' robot-level functions: poses in
  inches and degrees, ``[x, y, z, pitch, roll, grip]``, and integer motor
  half-steps from Home. They check the workspace and every joint range and
  raise ``Unreachable`` rather than clip.

Everything is vectorised: pass an (N, 6) array and get an (N, 6) array back,
computed with whole-array numpy operations (no loop over points).

The shoulder-elbow-wrist triangle has two solutions, elbow up (theta2 = alpha +
beta, the thesis' Eqns 20-21) and elbow down. The robot functions use elbow up:
the Teachmover's elbow cannot bend backwards past straight, so elbow down is
never within its ranges; ``inverse(..., elbow="down")`` is there for teaching.
"""

from __future__ import annotations

import numpy as np

from . import _checks, arm, joints
from .errors import BadValue, Unreachable

__all__ = [
    "Unreachable",
    "hand_length",
    "forward",
    "inverse",
    "joint_positions",
    "cart_cmd",
    "cart_disp",
    "named_pose_steps",
    "check_steps",
    "within_ranges",
    "ROLL_FRAMES",
]

ROLL_FRAMES = ("arm", "cartesian")  #: Eqn 10: R1 = 0 for "arm", 1 for "cartesian"
_ANGLE_EPS = 1e-9  # radians of slack at a range's end, for rounding only
#: Half a half-step of the finest-geared motor (the wrists), in radians; also
#: more than half a hand step in inches (0.5 / 371).
_HALF_STEP = 0.5 / arm.STEPS_PER_RAD["right wrist"]
_TINY = np.finfo(float).tiny  # x = y = 0 divides by this, not by 0
_MAX_HALF = arm.L + 0.5 * arm.REACH_TOLERANCE  # b at the longest reach, Eqn 17
_min, _max = np.minimum.reduce, np.maximum.reduce
_BLOCK = 8192  # poses per block of cart_cmd (see there why it works in blocks)
_RADIANS_PER_DEGREE = np.pi / 180  # np.radians' own factor: the same product, vectorised


def _poses(values):
    """One pose or an (N, 6) array of them, as floats."""
    pose = "[x, y, z, pitch, roll, grip]"
    return _checks.vectors(values, "a pose", 6, describe=pose, max_ndim=2)


# --- Eqn 22 ------------------------------------------------------------------------


def hand_length(grip):
    """Hand length LL (inches) for a finger opening G (inches), Eqn 22.

    LL = L1 + sqrt(L2**2 + (G - G0)**2 / 5), with Table 4-4's constants.

    >>> round(float(hand_length(1.52)), 3)   # fingers about parallel: Table 4-2's LL
    3.797
    >>> hand_length(np.array([0.0, 3.0])).round(3)
    array([3.928, 3.921])
    """
    g = np.asarray(grip, dtype=float)
    return arm.L1 + np.sqrt(arm.L2**2 + (g - arm.G0) ** 2 / arm.HAND_LENGTH_DIVISOR)


def _hand_lengths(grip, fixed):
    return hand_length(grip) if fixed is None else fixed


# --- Eqns 6-9 ----------------------------------------------------------------------


def _in_arm_plane(t2, t3, p, ll):
    """Eqns 6-7 term by term, in the arm's vertical plane: (r, z) of the elbow, the
    wrist and the finger centre (r from the base axis, z above the table)."""
    elbow = (arm.L * np.cos(t2), arm.H + arm.L * np.sin(t2))
    wrist = (elbow[0] + arm.L * np.cos(t3), elbow[1] + arm.L * np.sin(t3))
    end = (wrist[0] + ll * np.cos(p), wrist[1] + ll * np.sin(p))
    return elbow, wrist, end


def forward(q, hand_length=None) -> np.ndarray:
    """Joint angles -> pose, Eqns 6-9 (radians, inches, roll relative to the arm).

    ``hand_length`` fixes LL; by default it follows the opening (Eqn 22).

    >>> forward([0.0, 0.0, 0.0, 0.0, 0.0, 1.52]).round(3)   # Home, fingers parallel
    array([17.797,  0.   ,  7.68 ,  0.   ,  0.   ,  1.52 ])
    >>> forward([0.3, 0.46, -1.75, -np.pi / 2, 0.0, 0.0], hand_length=3.8).round(2)
    array([ 4.8 ,  1.48,  0.1 , -1.57,  0.  ,  0.  ])
    """
    q = np.asarray(q, dtype=float)
    t1, t2, t3, p, r, g = np.moveaxis(q, -1, 0)
    ll = _hand_lengths(g, hand_length)
    _, _, (rr, z) = _in_arm_plane(t2, t3, p, ll)  # Eqns 6-7
    return np.stack([rr * np.cos(t1), rr * np.sin(t1), z, p, r, g], axis=-1)  # Eqns 8-9


def joint_positions(q, hand_length=None) -> np.ndarray:
    """Points of the arm for drawing it: base, shoulder, elbow, wrist, finger centre.

    Returns shape (..., 5, 3), inches.

    >>> joint_positions([0, 0, 0, 0, 0, 1.52]).round(2)[:, 0]
    array([ 0. ,  0. ,  7. , 14. , 17.8])
    """
    q = np.asarray(q, dtype=float)
    t1, t2, t3, p, _, g = np.moveaxis(q, -1, 0)
    ll = _hand_lengths(g, hand_length)
    (r_elbow, z_elbow), (r_wrist, z_wrist), (r_end, z_end) = _in_arm_plane(t2, t3, p, ll)
    zero = np.zeros_like(t1)
    r = np.stack([zero, zero, r_elbow, r_wrist, r_end], axis=-1)
    z = np.stack([zero, zero + arm.H, z_elbow, z_wrist, z_end], axis=-1)
    c, s = np.cos(t1)[..., None], np.sin(t1)[..., None]
    return np.stack([r * c, r * s, z], axis=-1)


# --- Eqns 11-21 --------------------------------------------------------------------


def _solve(x, y, z, p, g, elbow, fixed_ll):
    """The triangle solution on separate arrays, and what the checks need.

    Four transcendental functions per pose, one per angle that needs one: an
    arctangent for theta1 (Eqn 12), a tangent for the pitch's cosine and sine
    (Eqns 15-16), atan2 and arccos for the triangle (Eqns 18-19); and three
    square roots, which are cheap."""
    if elbow not in ("up", "down"):
        raise BadValue(f"elbow must be 'up' or 'down', not {elbow!r}")
    ll = _hand_lengths(g, fixed_ll)
    rr = x * x
    rr += y * y
    np.sqrt(rr, out=rr)  # Eqn 11
    # Eqn 12 is theta1 = atan2(y, x), but the base turns only +-90 deg: a point
    # behind it (x < 0) is reached over the top, with the base turned half a turn,
    # which negates x, y and RR. With x >= 0 after that, tan(theta1 / 2) =
    # y / (RR + x): one arctangent, no quadrants, and RR + |x| never cancels.
    behind = x < 0
    den = np.abs(x)
    den += rr
    np.maximum(den, _TINY, out=den)  # x = y = 0, on the base axis: theta1 = 0, not 0/0
    t1 = np.divide(y, den, out=den)
    np.negative(t1, out=t1, where=behind)
    np.arctan(t1, out=t1)
    t1 *= 2
    np.negative(rr, out=rr, where=behind)
    # Eqns 15-16 need LL cos P and LL sin P. One tangent gives both: with
    # t = tan(P / 2), cos P = (1 - t^2) / (1 + t^2) and sin P = 2 t / (1 + t^2).
    t = np.multiply(p, 0.5)
    np.tan(t, out=t)
    tt = t * t
    k = tt + 1
    np.divide(ll, k, out=k)  # LL / (1 + t^2)
    r0 = np.subtract(1, tt, out=tt)
    r0 *= k
    np.subtract(rr, r0, out=r0)  # Eqn 15: the wrist, measured from the base axis ...
    t *= k
    t *= 2
    zw = np.subtract(z, t, out=t)  # Eqn 16
    z0 = zw - arm.H  # ... and from the shoulder
    half = r0 * r0
    half += z0 * z0
    np.sqrt(half, out=half)
    half *= 0.5  # Eqn 17: b, half the shoulder-wrist distance
    beta = np.arctan2(z0, r0, out=z0)  # Eqn 18
    # Eqn 19; beyond reach is checked apart, so the cosine is only kept <= 1 here.
    alpha = np.multiply(half, 1 / arm.L)
    np.minimum(alpha, 1.0, out=alpha)
    np.arccos(alpha, out=alpha)
    if elbow == "up":  # Eqns 20-21, theta3 above the horizontal
        t2, t3 = beta + alpha, np.subtract(beta, alpha, out=beta)
    else:
        t2, t3 = beta - alpha, np.add(beta, alpha, out=beta)
    return (t1, t2, t3), {"rr": rr, "r0": r0, "zw": zw, "half": half}


def _columns(a):
    """The six fields of an (..., 6) array as contiguous 1-D arrays."""
    return np.ascontiguousarray(a.reshape(-1, 6).T)


def inverse(pose, elbow="up", hand_length=None) -> np.ndarray:
    """Pose -> joint angles, Eqns 11-21 (radians, inches, roll relative to the arm).

    Raises ``Unreachable`` for a non-finite pose or one beyond the arm's reach;
    joint ranges are checked by ``cart_cmd``, not here, so both elbow branches
    can be looked at.

    >>> inverse([5.0, 1.0, 2.0, -np.pi / 2, 0.0, 0.0]).round(4)
    array([ 0.1974,  0.8445, -1.5064, -1.5708,  0.    ,  0.    ])
    >>> inverse([5.0, 1.0, 2.0, -np.pi / 2, 0.0, 0.0], elbow="down").round(4)
    array([ 0.1974, -1.5064,  0.8445, -1.5708,  0.    ,  0.    ])
    """
    pose = _poses(pose)
    _check_finite(pose, pose, "pose")
    x, y, z, p, r, g = _columns(pose)
    angles, parts = _solve(x, y, z, p, g, elbow, hand_length)
    _raise_first(_reach_problems(parts), pose, _format_si)
    return np.stack([*angles, p, r, g], axis=-1).reshape(pose.shape)


# --- checks ------------------------------------------------------------------------


def _first(mask):
    """Index of the first True in a boolean array of any shape, or None."""
    if not mask.any():
        return None
    return int(np.flatnonzero(mask)[0])


def _row(shown, i, offset=0):
    """(label, the row as given) for row ``i`` of a block starting at ``offset``."""
    flat = shown.reshape(-1, 6)
    where = f"row {i + offset}: " if shown.ndim == 2 else ""
    return where, flat[i + offset]


def _format_deg(v):
    return "[" + ", ".join(f"{c:g}" for c in np.round(v, 4)) + "]"


def _format_si(v):
    v = np.array(v, dtype=float)
    v[3:5] = np.degrees(v[3:5])
    return _format_deg(v)


def _check_finite(values, shown, what):
    if np.isfinite(values).all():  # the common case, without a per-row pass
        return
    where, row = _row(shown, _first(~np.isfinite(values).all(axis=-1)))
    raise Unreachable(f"{where}{what} {_format_deg(row)} is not a finite number")


def _reach_problems(parts):
    """[(mask, why)]: where the wrist is beyond 2L; ``why(i)`` explains row i."""
    far = parts["half"] > _MAX_HALF
    return [
        (
            far,
            lambda i: (
                f"is out of reach: its wrist would be {2 * parts['half'][i]:.3f} in "
                f"from the shoulder, and the arm reaches {2 * arm.L:g} in (2L)"
            ),
        )
    ]


def _workspace_bounds(below_table=0.0, slack=0.0):
    """(lowest z, the shoulder height, the body's radius) that the checks compare with."""
    return -arm.TABLE_TOLERANCE - below_table - slack, arm.H - slack, arm.BODY_RADIUS - slack


def _workspace_problems(z, parts, below_table=0.0, slack=0.0):
    """The table and the body: the finger centre and the wrist stay out of both.

    ``slack`` (inches) forgives that much at every boundary, for rounded steps."""
    zw, rr, r0, rb = parts["zw"], parts["rr"], parts["r0"], arm.BODY_RADIUS
    floor, top, inside = _workspace_bounds(below_table, slack)
    below = (z < floor) | (zw < floor)
    body = ((np.abs(rr) < inside) & (z < top)) | ((np.abs(r0) < inside) & (zw < top))
    return [
        (
            below,
            lambda i: (
                f"puts the hand in the table: its lowest point would be at "
                f"z = {min(z[i], zw[i]):.3f} in, and the table top is z = 0"
            ),
        ),
        (
            body,
            lambda i: (
                f"runs the hand into the body: it would be "
                f"{min(abs(rr[i]), abs(r0[i])):.3f} in from the base axis, and below the "
                f"shoulder the body reaches out to {rb:g} in"
            ),
        ),
    ]


def _clearly_fine(z, parts, q):
    """True when no row of a block can fail ``cart_cmd``'s checks, judged from each
    checked quantity's extremes alone (reductions, no per-row masks). False, the
    block goes through the full checks, which find and name the first offending
    row (or find none: the extremes of the body check are only a first sieve).
    Any comparison with a NaN is False, so a NaN extreme never vouches for a block."""
    rr, r0, zw = parts["rr"], parts["r0"], parts["zw"]
    if not _max(parts["half"]) <= _MAX_HALF:
        return False
    z_min, zw_min = _min(z), _min(zw)
    floor, top, inside = _workspace_bounds()
    if not (z_min >= floor and zw_min >= floor):
        return False
    for radius, low in [(rr, z_min), (r0, zw_min)]:  # all above the body, or all clear of it
        if not (low >= top or _min(radius) >= inside or _max(radius) <= -inside):
            return False
    for name, value in _limit_values(*q).items():
        lo, hi, _ = arm.JOINT_LIMITS[name]
        if not (_min(value) >= lo - _ANGLE_EPS and _max(value) <= hi + _ANGLE_EPS):
            return False
    return True


def _limit_values(t1, t2, t3, p, r, g):
    """What each range of ``arm.JOINT_LIMITS`` limits, in the order they are checked."""
    return {
        "base": t1,
        "shoulder": t2,
        "elbow bend": t3 - t2,
        "elbow": t3,
        "pitch": p - t3,
        "roll": r,
        "grip": g,
    }


def _limit_problems(t1, t2, t3, p, r, g, eps=_ANGLE_EPS):
    problems = []
    for name, value in _limit_values(t1, t2, t3, p, r, g).items():
        lo, hi, what = arm.JOINT_LIMITS[name]
        if name == "grip":
            unit, scale = "in", 1.0
        else:
            unit, scale = "deg", 180 / np.pi
        problems.append(
            (
                (value < lo - eps) | (value > hi + eps),
                lambda i, name=name, value=value, lo=lo, hi=hi, what=what, unit=unit, k=scale: (
                    f"needs the {name} at {value[i] * k:.1f} {unit}, past its range of "
                    f"{lo * k:g} to {hi * k:g} {unit} ({what})"
                ),
            )
        )
    return problems


def within_ranges(q) -> np.ndarray:
    """Which joint vectors (..., 6) are inside every range of ``arm.JOINT_LIMITS``.

    The same checks ``cart_cmd`` makes, as a mask instead of an error.

    >>> within_ranges([[0, 0.5, -1.7, -1.57, 0, 0], [0, 0.5, 0.3, 0, 0, 0]])
    array([ True, False])
    """
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 6)
    bad = np.zeros(len(flat), dtype=bool)
    for mask, _ in _limit_problems(*np.ascontiguousarray(flat.T)):
        bad |= mask
    return ~bad.reshape(q.shape[:-1])


def _raise_first(problems, shown, fmt=None, offset=0):
    """Raise ``Unreachable`` for the first row with any problem, naming its first."""
    bad = problems[0][0].copy()
    for mask, _ in problems[1:]:
        bad |= mask
    i = _first(bad)
    if i is None:
        return
    why = next(why for mask, why in problems if mask[i])
    where, row = _row(shown, i, offset)
    raise Unreachable(f"{where}pose {(fmt or _format_deg)(row)} {why(i)}")


# --- the thesis' robot functions -----------------------------------------------------


def _roll_r1(roll_frame):
    if roll_frame not in ROLL_FRAMES:
        raise BadValue(f"roll_frame must be one of {ROLL_FRAMES}, not {roll_frame!r}")
    return 1.0 if roll_frame == "cartesian" else 0.0


def cart_cmd(pos, roll_frame="arm", *, elbow="up", hand_length=None) -> np.ndarray:
    """Cartesian pose -> motor half-steps from Home, as the thesis' ``cart_cmd``.

    ``pos`` is ``[x, y, z, pitch, roll, grip]`` in inches and degrees, or an
    (N, 6) array of them; the result is integer ``[base, shoulder, elbow,
    right wrist, left wrist, grip]`` half-steps, rounded to the nearest step.
    ``roll_frame`` says what roll is measured from: the arm (R1 = 0 in Eqn 10)
    or the Cartesian x axis (R1 = 1). Raises ``Unreachable`` (naming the point,
    and for an array its first offending row) for a pose out of reach, inside
    the body or the table, past a joint range, or not finite.

    >>> cart_cmd([5, 0, 0, -90, 0, 0])   # Cal Pt
    array([   0, -522, 1159,  384,  384, 1159])
    >>> cart_cmd([[5, 1.5, 0, -90, 0, 0], [5, 2, 0, -90, 0, 0]], "cartesian")
    array([[ 328, -530, 1136,  455,  313, 1136],
           [ 428, -534, 1119,  477,  291, 1119]])
    """
    shown = _poses(pos)
    _check_finite(shown, shown, "pose")
    r1 = _roll_r1(roll_frame)
    flat = shown.reshape(-1, 6)
    steps = np.empty(flat.shape, dtype=np.int64)
    # Blocks small enough to stay in cache: numpy would otherwise map fresh
    # pages for every temporary of a large array, which costs more than the math.
    for start in range(0, len(flat), _BLOCK):
        block = slice(start, start + _BLOCK)
        _cart_cmd_block(flat[block], r1, elbow, hand_length, shown, start, steps[block])
    return steps.reshape(shown.shape)


def _cart_cmd_block(rows, r1, elbow, hand_length, shown, offset, out):
    """``cart_cmd`` on the rows of one block, its steps written into ``out``."""
    cols = rows.T.copy()  # contiguous columns, and a copy: angles turn to radians in place
    cols[3:5] *= _RADIANS_PER_DEGREE
    x, y, z, p, r, g = cols
    (t1, t2, t3), parts = _solve(x, y, z, p, g, elbow, hand_length)
    if r1:
        r -= t1  # Eqn 10: arm roll = Cartesian roll - theta1
    q = (t1, t2, t3, p, r, g)
    if not _clearly_fine(z, parts, q):
        problems = _reach_problems(parts) + _workspace_problems(z, parts) + _limit_problems(*q)
        _raise_first(problems, shown, offset=offset)
    for k, column in enumerate(joints.angle_columns_to_steps(*q)):
        np.rint(column, out=out[:, k], casting="unsafe")


def cart_disp(steps, roll_frame="arm", *, hand_length=None) -> np.ndarray:
    """Motor half-steps from Home -> Cartesian pose, as the thesis' ``cart_disp``.

    The inverse of ``cart_cmd``: ``[x, y, z, pitch, roll, grip]`` in inches and
    degrees, for a register vector or an (N, 6) array of them. It reports where
    the registers say the arm is, so it checks nothing but the shape.

    >>> cart_disp([0, -522, 1159, 384, 384, 1159]).round(2) + 0   # Cal Pt
    array([  5.,   0.,   0., -90.,   0.,   0.])
    >>> cart_disp([0, 0, 0, 0, 0, 0]).round(3)   # Home, hand closed
    array([17.928,  0.   ,  7.68 ,  0.   ,  0.   ,  0.   ])
    """
    q = joints.steps_to_angles(steps)
    if _roll_r1(roll_frame):
        q[..., 4] += q[..., 0]  # Eqn 10
    pose = forward(q, hand_length=hand_length)
    pose[..., 3:5] = np.degrees(pose[..., 3:5])
    return pose + 0.0  # no negative zeros in what students print


def named_pose_steps(name: str, **kwargs) -> np.ndarray:
    """Registers (half-steps from Home) of a named pose of Figure 6-16.

    >>> named_pose_steps("Home")
    array([0, 0, 0, 0, 0, 0])
    >>> named_pose_steps("Cal Pt--")
    array([    0, -1191,  1176,   384,   384,  1176])
    """
    if name == "Home":
        return np.zeros(6, dtype=np.int64)
    try:
        pose = arm.CARTESIAN_POSES[name]
    except KeyError:
        raise BadValue(f"unknown pose {name!r}: the named poses are {arm.POSE_NAMES}") from None
    return cart_cmd(pose, **kwargs)


def check_steps(steps, *, below_table=0.0) -> None:
    """Refuse motor half-steps from Home that put a joint past its range or the hand
    into the table or the body: raises ``Unreachable``, returns None if all is well.

    The check ``cart_cmd`` makes, for a register vector (or an (N, 6) array)
    instead of a pose, with the slack of whole steps: a range's end may be
    passed by half a step of its motor, the table top and the body by the arm's
    resolution (``cart_cmd`` rounds to the nearest step, so its answers must pass).
    ``below_table`` (inches) lets the finger centre go that much further below
    the table top, for a spring-loaded pen pressed onto the paper.

    >>> check_steps([0, -522, 1159, 384, 384, 1159])   # Cal Pt
    >>> check_steps([1800, -522, 1159, 384, 384, 1159])
    Traceback (most recent call last):
    ...
    tmlib.errors.Unreachable: pose [-0.1422, 5.0014, -0.0028, -90, 0, 0] needs the base at \
91.6 deg, past its range of -90 to 90 deg (base angle theta1)
    >>> check_steps([0, -500, 1159, 384, 384, 1159], below_table=0.2)   # pen 0.13 in down
    """
    s = _checks.vectors(steps, "motor steps", 6)
    _check_finite(s, s, "motor steps")  # named as given: the pose of a NaN is all NaN
    shown = cart_disp(s)
    q = joints.steps_to_angles(s).reshape(-1, 6)
    t1, t2, t3, p, r, g = np.ascontiguousarray(q.T)
    ll = hand_length(g)
    _, (r0, zw), (rr, z) = _in_arm_plane(t2, t3, p, ll)  # the wrist, from the base axis
    parts = {"zw": zw, "rr": rr, "r0": r0}
    problems = _workspace_problems(z, parts, below_table, slack=arm.RESOLUTION)
    problems += _limit_problems(t1, t2, t3, p, r, g, eps=_HALF_STEP)
    _raise_first(problems, shown)
