"""The Microbot Teachmover as numbers (thesis Chapter 4).

Every constant here comes from the thesis' tables or from the public material
collected in ``shared/teachmover-facts.md``; where a figure had to be chosen the
comment says why. Lengths are inches, angles radians unless a name says
``_DEG``. Nothing here computes anything: ``joints`` and ``kinematics`` do.

>>> H, L, LL
(7.68, 7.0, 3.8)
>>> STEPS_PER_REV["elbow"]
4158
"""

from __future__ import annotations

import math

# --- Table 4-2: link lengths (inches) ----------------------------------------
H = 7.68  #: table top to the shoulder axis
L = 7.00  #: shoulder to elbow, and elbow to wrist
LL = 3.80  #: wrist to the finger centre, fingers 1.5 in apart (Eqn 22 refines it)

# --- Table 4-1: motor half-steps per revolution of each joint ----------------
# The per-radian column of Table 4-1 is rounded (1125, 661.2, 241); the
# per-revolution one is exact, so every conversion is derived from it.
STEPS_PER_REV = {
    "base": 7072,
    "shoulder": 7072,
    "elbow": 4158,
    "right wrist": 1536,
    "left wrist": 1536,
}
STEPS_PER_RAD = {name: n / (2 * math.pi) for name, n in STEPS_PER_REV.items()}

#: Hand motor half-steps per inch of finger opening (Eqn 22's text; 14.6 per mm).
GRIP_STEPS_PER_INCH = 371.0

# --- Table 4-4: the varying hand length, Eqn 22 -------------------------------
L1 = 2.097  #: fixed part of the hand length (inches)
L2 = 1.7  #: the four-bar's other leg (inches)
G0 = 1.52  #: the opening at which the variable part is shortest (inches)
HAND_LENGTH_DIVISOR = 5.0  #: the thesis' denominator in Eqn 22 (the manual's differs)

# --- Motor order of every register vector and @STEP command ------------------
MOTORS = ("base", "shoulder", "elbow", "right wrist", "left wrist", "grip")
#: Order of a Cartesian pose, as in the thesis' cart_cmd: inches and degrees.
POSE_FIELDS = ("x", "y", "z", "pitch", "roll", "grip")

# --- Joint ranges --------------------------------------------------------------
# The public figures (facts file): base +-90, shoulder +144/-35, elbow 0/-149,
# wrist pitch +-90, wrist roll +-360, hand 0-3 in. The arm has no limit
# switches, so these are the only thing between a bad command and a hard stop.
#
# How the elbow figure is read is a decision. Read as the bend relative to the
# upper arm, it forbids the thesis' own Cal Pt-- (x 2, z 3 in, pen down), which
# needs a 162 deg bend. Read as the angle the elbow motor sets through its
# cables -- the forearm's angle to the horizontal, theta3 of Eqns 3 and 6 -- it
# admits Home, Cal Pt, Cal Pt-- and every row of Table A-2, so that is the
# reading used. Separately the elbow never bends backwards past straight
# (theta3 <= theta2: the thesis' elbow-up branch). The wrist's hard stop is
# between the hand and the forearm, so the pitch range is relative to the
# forearm (P - theta3).
_DEG = math.pi / 180
JOINT_LIMITS = {
    # name: (low, high, what is measured)
    "base": (-90 * _DEG, 90 * _DEG, "base angle theta1"),
    "shoulder": (-35 * _DEG, 144 * _DEG, "upper arm above the horizontal, theta2"),
    "elbow": (-149 * _DEG, 0.0, "forearm above the horizontal, theta3"),
    "elbow bend": (-math.pi, 0.0, "forearm relative to the upper arm, theta3 - theta2"),
    "pitch": (-90 * _DEG, 90 * _DEG, "hand relative to the forearm, P - theta3"),
    "roll": (-360 * _DEG, 360 * _DEG, "roll relative to the arm, R"),
    "grip": (0.0, 3.0, "finger opening in inches, G"),
}

# --- Workspace -----------------------------------------------------------------
#: Reach tolerance (inches): Home puts the wrist exactly 2L from the shoulder,
#: so a point a rounding error beyond it is still Home.
REACH_TOLERANCE = 1e-9
#: The body is kept out as a vertical cylinder round the base axis, from the
#: table up to the shoulder. Its radius is the front of the base, x = 1 5/8 in.
#: The manual's BASIC program uses a 2.25 in margin, which would refuse the
#: thesis' own Cal Pt-- (hand at 2 in); the thesis' arm went there, so the
#: measured base front is the limit and the margin is left to the user.
BODY_RADIUS = 1.625
#: Nothing of the hand goes below the table top (z = 0) by more than this.
TABLE_TOLERANCE = 1e-9

# --- Named poses (Figure 6-16), as [x, y, z, pitch, roll, grip] in inches/deg --
# Home is defined by its joints, not by a point: every joint angle zero and the
# hand closed, so every register reads 0 there (the arm stretched out).
HOME_ANGLES = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
CAL_PT = (5.0, 0.0, 0.0, -90.0, 0.0, 0.0)  #: the calibration point of Figure 4-1, hand closed
CAL_PT_MINUS = (2.0, 0.0, 3.0, -90.0, 0.0, 0.0)  #: pen off the paper, arm retracted
#: The Cartesian named poses; Home is ``HOME_ANGLES`` (see ``kinematics.named_pose_steps``).
CARTESIAN_POSES = {"Cal Pt": CAL_PT, "Cal Pt--": CAL_PT_MINUS}
POSE_NAMES = ("Home", "Cal Pt", "Cal Pt--")

# --- Motion (used by the simulator's speed model and the docs) ----------------
#: Resolution at the hand (inches), the public specification.
RESOLUTION = 0.011
#: The largest speed argument of @STEP / @CLOSE.
MAX_SPEED = 245
