"""The 3D view in words: the arm's pose and the pen's place, for a screen reader.

A view in the notebook (``NotebookWindow``) keeps a text alternative beside its
canvas: a polite live region saying the joint angles, the hand's opening and
where the pen's tip is, in inches in the arm's frame. ``pose_text`` writes it
for one joint vector; ``motion_texts`` for an animation, as a timeline of
(seconds from its start, text) that the browser steps through while the
animation plays, no more often than every ``EVERY_S`` seconds of it (and never
faster than the view's own throttle lets a screen reader hear).

>>> import numpy as np
>>> from tmlib import joints, kinematics
>>> print(pose_text(joints.steps_to_angles(kinematics.named_pose_steps("Cal Pt"))))
base 0.0°, shoulder 26.6°, forearm -100.3°, pitch -90.0°, roll 0.0°, hand open 0.00 in;
pen tip at x 5.00, y 0.00, z 0.00 in (on the paper)
"""

from __future__ import annotations

import math

import numpy as np

from .. import kinematics

__all__ = ["pose_text", "motion_texts", "EVERY_S", "PEN_ON_PAPER"]

#: The seconds of an animation between two texts of its timeline.
EVERY_S = 1.0
#: A pen tip this close to the paper (inches) is said to be on it (``scene.PEN_CONTACT``).
PEN_ON_PAPER = 0.02
_JOINTS = ("base", "shoulder", "forearm", "pitch", "roll")


def _number(value: float, digits: int) -> str:
    """``value`` to ``digits`` places, with no "-0.0" (a screen reader says "minus zero")."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def pose_text(q) -> str:
    """The joint vector ``q`` = [theta1, theta2, theta3, P, R, G] (radians, inches) in words:
    the angles in degrees (the forearm's above the horizontal, as the cables set it),
    the hand's opening, and the pen tip's place (``kinematics.forward``), in inches.

    >>> print(pose_text([0, 0, 0, 0, 0, 1.5]))
    base 0.0°, shoulder 0.0°, forearm 0.0°, pitch 0.0°, roll 0.0°, hand open 1.50 in;
    pen tip at x 17.80, y 0.00, z 7.68 in (7.68 in above the paper)
    >>> pose_text([0, 0, 0])
    Traceback (most recent call last):
    ...
    ValueError: a pose is 6 finite numbers [theta1, theta2, theta3, P, R, G], got [0, 0, 0]
    """
    a = np.asarray(q, dtype=float)
    if a.shape != (6,) or not np.isfinite(a).all():
        raise ValueError(
            f"a pose is 6 finite numbers [theta1, theta2, theta3, P, R, G], got {list(q)!r}"
        )
    angles = ", ".join(
        f"{name} {_number(math.degrees(v), 1)}°" for name, v in zip(_JOINTS, a[:5], strict=True)
    )
    x, y, z = kinematics.forward(a)[:3]
    where = "on the paper" if z <= PEN_ON_PAPER else f"{_number(z, 2)} in above the paper"
    return (
        f"{angles}, hand open {_number(a[5], 2)} in;\n"
        f"pen tip at x {_number(x, 2)}, y {_number(y, 2)}, z {_number(max(z, 0.0), 2)} in ({where})"
    )


def motion_texts(frames, fps: float, every: float = EVERY_S) -> list[list]:
    """The timeline of an animation of joint vectors ``frames`` (N, 6) at ``fps``:
    ``[seconds, text]`` pairs, one every ``every`` seconds of it, and the last frame's
    at its end, leaving out a text that says the same as the one before.

    >>> q = np.linspace([0, 0, 0, 0, 0, 0], [np.pi / 2, 0, 0, 0, 0, 0], 61)   # 2 s at 30 fps
    >>> [(t, text.split(",")[0]) for t, text in motion_texts(q, 30)]
    [(0.0, 'base 0.0°'), (1.0, 'base 45.0°'), (2.0, 'base 90.0°')]
    """
    q = np.asarray(frames, dtype=float)
    if q.ndim != 2 or q.shape[1] != 6 or not len(q):
        raise ValueError(f"frames are (N, 6) joint vectors, got shape {q.shape}")
    if not (isinstance(fps, int | float) and 0 < fps < math.inf):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    if not (isinstance(every, int | float) and 0 < every < math.inf):
        raise ValueError(f"every must be a positive number of seconds, got {every!r}")
    step = max(1, round(every * fps))
    picks = sorted({*range(0, len(q), step), len(q) - 1})
    timeline = []
    for k in picks:
        text = pose_text(q[k])
        if not timeline or timeline[-1][1] != text:
            timeline.append([round(k / fps, 3), text])
    return timeline
