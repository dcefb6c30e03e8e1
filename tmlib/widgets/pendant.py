"""The teach pendant's logic: the Teach Control's keys (thesis Figure 5-1) on a client.

What each joint key does, in motor half-steps (``jog_steps``). The real Teach
Control moves one *joint* per key pair and lets the cables do the rest; this
one does the same through ``step``, in motor half-steps:

* **B** turns the base motor: the whole arm swings about the vertical axis.
* **S** turns the shoulder motor only. The elbow and wrist cables run over the
  shoulder, so the forearm keeps its angle to the horizontal and the hand its
  pitch and opening (thesis Eqns 1-5): the wrist moves on a circle, the hand
  keeps pointing the same way.
* **E** turns the elbow motor, and the hand motor by as many half-steps: the
  hand's cable runs over the elbow, so without that the fingers would open or
  close as the forearm turns (``tmlib.joints``: G = (J6 - J3) / 371). The
  hand keeps its pitch relative to the horizontal.
* **P** turns both wrist motors the same way: pitch, no roll (Eqns 4-5).
* **R** turns them opposite ways: roll, no pitch.
* **G** turns the hand motor alone: the fingers open (+) or close (-).

"+" is the way the thesis' angle grows: B+ swings the arm to its left (+y),
S+ raises the upper arm, E+ raises the forearm, P+ tips the hand up, R+ adds
to the roll R, G+ opens the fingers. Each press moves ``degrees`` of the joint
(or ``inches`` of opening for G). The readout shows what a key did in the
thesis' terms: ``cart_disp`` of the registers.

The function keys: **SPEED** steps through the speeds of ``SPEEDS`` (the
Teach Control's 0-15 has no published mapping to SP, so three named steps
are used); **GRIP** is the thesis' ``grip`` (close, measure, squeeze);
**FREE** turns the motor currents off (``@RESET``; see ``PendantModel.free``);
**STOP** ends what is running.

>>> jog_steps("E", +1)        # the elbow up 5 degrees, the hand motor following
array([  0,   0, -58,   0,   0, -58])
>>> jog_steps("R", -1)
array([  0,   0,   0,  21, -21,   0])
"""

from __future__ import annotations

import math

import numpy as np

from .. import arm as _arm
from ..drawing.registry import claim_arm, release_arm, running_job
from ..kinematics import Unreachable, named_pose_steps

__all__ = [
    "JOG_KEYS",
    "JOG_MEANING",
    "SPEEDS",
    "jog_steps",
    "PendantModel",
    "running_job",
    "register_job",
    "stop_arm",
]

JOG_KEYS = ("B", "S", "E", "P", "R", "G")
#: What "+" does for each key (the tooltips of the pendant's buttons).
JOG_MEANING = {
    "B": "base: + swings the arm to its left (+y)",
    "S": "shoulder: + raises the upper arm (the forearm and hand keep their angles)",
    "E": "elbow: + raises the forearm (the hand motor follows: the grip holds)",
    "P": "pitch: + tips the hand up (both wrist motors the same way)",
    "R": "roll: + adds to the roll (the wrist motors opposite ways)",
    "G": "grip: + opens the fingers",
}
#: The SPEED key's steps: (name, SP). The slow, medium and fast of other clients.
SPEEDS = (("slow", 140), ("medium", 190), ("fast", 240))
#: Half-steps of each motor for one unit of each key's joint, "+" direction
#: (per radian; per inch for G), from Table 4-1 and the couplings above.
_PER_UNIT = {
    "B": np.array([1, 0, 0, 0, 0, 0]) * _arm.STEPS_PER_RAD["base"],
    "S": np.array([0, -1, 0, 0, 0, 0]) * _arm.STEPS_PER_RAD["shoulder"],
    "E": np.array([0, 0, -1, 0, 0, -1]) * _arm.STEPS_PER_RAD["elbow"],
    "P": np.array([0, 0, 0, -1, -1, 0]) * _arm.STEPS_PER_RAD["right wrist"],
    "R": np.array([0, 0, 0, -1, 1, 0]) * _arm.STEPS_PER_RAD["right wrist"],
    "G": np.array([0, 0, 0, 0, 0, 1]) * _arm.GRIP_STEPS_PER_INCH,
}


def jog_steps(key: str, direction: int, *, degrees=5.0, inches=0.25) -> np.ndarray:
    """The relative half-steps one press of joint key ``key`` (B S E P R G) makes,
    ``direction`` +1 or -1 (see the module docstring for what each key moves).

    >>> jog_steps("B", 1), jog_steps("G", -1, inches=1)
    (array([98,  0,  0,  0,  0,  0]), array([   0,    0,    0,    0,    0, -371]))
    >>> jog_steps("X", 1)
    Traceback (most recent call last):
    ...
    ValueError: no joint key 'X': the keys are B, S, E, P, R, G
    """
    if key not in _PER_UNIT:
        raise ValueError(f"no joint key {key!r}: the keys are {', '.join(JOG_KEYS)}")
    if direction not in (1, -1) or isinstance(direction, bool):
        raise ValueError(f"direction is +1 or -1, got {direction!r}")
    for name, value in (("degrees", degrees), ("inches", inches)):
        if not (isinstance(value, int | float) and 0 < value < math.inf):
            raise ValueError(f"{name} per press must be a positive number, got {value!r}")
    amount = inches if key == "G" else math.radians(degrees)
    # Round the joint's own motor once and copy it to the motors that follow it.
    return np.rint(direction * amount * _PER_UNIT[key]).astype(np.int64)


# --- jobs running on an arm: tmlib.drawing.registry (so any pendant's STOP finds them) ---


def register_job(arm, job) -> None:
    """Deprecated (kept for one release): ``tmlib.drawing.registry.claim_arm(arm, job)``,
    or ``release_arm(arm)`` for ``job=None``.

    >>> from types import SimpleNamespace
    >>> from tmlib.client import Teachmover
    >>> job = SimpleNamespace(running=True, stop=lambda: None)
    >>> with Teachmover("teachmover://sim?timescale=0") as arm:
    ...     register_job(arm, job); running_job(arm) is job
    ...     register_job(arm, None); running_job(arm) is None
    True
    True
    """
    if job is None:
        release_arm(arm)
    else:
        claim_arm(arm, job)


def stop_arm(arm, wait: float = 10.0) -> str:
    """STOP for any widget: stop the job running on ``arm`` and the move in progress.

    On the simulator this presses its STOP key, so the move in progress ends
    at once (reply 2); a program cannot press a real arm's, so there the job
    stops after the move in progress. Waits up to ``wait`` seconds for the
    job to end; returns a message.

    >>> from tmlib.client import Teachmover
    >>> with Teachmover("teachmover://sim?timescale=0") as arm:
    ...     stop_arm(arm)
    'STOP: nothing was moving'
    """
    job = running_job(arm)
    if job is not None:
        job.stop()
    at_once = arm.press_stop()  # False on a real arm: only its own STOP key ends a move
    if job is None:
        return "STOP: nothing was moving"
    if hasattr(job, "wait"):
        job.wait(timeout=wait)
    if not at_once:
        return (
            "STOP: the job stops after the move in progress (the Teach Control's STOP ends it now)"
        )
    return "STOP: stopped"


class PendantModel:
    """The Teach Control's keys on a Teachmover client ``arm`` (real or simulated).

    Every action returns a short message for the student and keeps it in
    ``message``; a refused action (out of range, a drawing job running, an
    error from the arm) says why and moves nothing. ``readout()`` is
    ``arm.cart_disp()`` by name. With a ``view`` (an ``ArmView``) the 3D arm
    is posed at the registers after every action.

    >>> from tmlib.client import Teachmover
    >>> with Teachmover("teachmover://sim?timescale=0") as arm:
    ...     pendant = PendantModel(arm)
    ...     pendant.jog("B", +1)
    ...     print(pendant.jog("S", -1))     # at Home the elbow would bend backwards
    ...     round(pendant.readout()["y"], 3)
    'B+: moved [98, 0, 0, 0, 0, 0] half-steps'
    S-: refused, nothing moved. pose [17.8335, 1.5567, 7.0713, 0, 0, 0] needs the elbow
    bend at 5.0 deg, past its range of -180 to 0 deg (forearm relative to the upper arm,
    theta3 - theta2)
    1.559
    """

    def __init__(self, arm, *, degrees=5.0, inches=0.25, view=None):
        jog_steps("B", 1, degrees=degrees, inches=inches)  # checks them
        self.arm = arm
        self.degrees, self.inches = degrees, inches
        self.view = view
        self.message = ""
        self.failed = False  #: whether the last action did nothing (refused, warned, failed)
        self._free_armed = False
        self._show()

    def _say(self, text: str, failed: bool = False) -> str:
        self.message, self.failed = text, failed
        return text

    def _busy(self):
        if running_job(self.arm) is not None:
            return "a drawing job is running on this arm: press STOP first"
        return None

    def _show(self):
        if self.view is not None:
            self.view.show_steps(self.arm.steps)

    def _act(self, what, action):
        """Run ``action()``; an error from the arm becomes the message."""
        from ..client import TeachmoverError

        self._free_armed = False  # any other key cancels a FREE waiting for its second press
        busy = self._busy()
        if busy:
            return self._say(f"{what}: refused, {busy}", failed=True)
        try:
            text = action()
        except Unreachable as e:
            return self._say(f"{what}: refused, nothing moved. {e}", failed=True)
        except TeachmoverError as e:
            self._show()
            return self._say(f"{what}: {e}", failed=True)
        self._show()
        return self._say(text)

    # --- the keys ---------------------------------------------------------------------

    def jog(self, key: str, direction: int) -> str:
        """Press joint key ``key`` ("+" for ``direction`` 1, "-" for -1): ``arm.step``
        by ``jog_steps``, range-checked by the client before anything is sent.

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     PendantModel(arm).jog("E", -1), arm.registers
        ('E-: moved [0, 0, 58, 0, 0, 58] half-steps', (0, 0, 58, 0, 0, 58))
        """
        steps = jog_steps(key, direction, degrees=self.degrees, inches=self.inches)
        name = f"{key}{'+' if direction > 0 else '-'}"

        def move():
            self.arm.step(steps)  # jog_steps are motor half-steps
            return f"{name}: moved {[int(s) for s in steps]} half-steps"

        return self._act(name, move)

    @property
    def speed(self) -> int:
        """The arm's speed SP (what SPEED changes).

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0", speed=190) as arm:
        ...     PendantModel(arm).speed
        190
        """
        return self.arm.speed

    def speed_key(self) -> str:
        """SPEED: the next of ``SPEEDS`` (after the fastest, the slowest again).

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0", speed=190) as arm:
        ...     PendantModel(arm).speed_key()
        'SPEED: fast (SP 240)'
        """
        sps = [sp for _, sp in SPEEDS]
        later = [k for k, sp in enumerate(sps) if sp > self.arm.speed]
        return self.set_speed(sps[later[0] if later else 0])

    def set_speed(self, sp: int) -> str:
        """Set the speed to SP ``sp`` (0-245, larger is faster).

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     PendantModel(arm).set_speed(100), arm.speed
        ('SPEED: SP 100', 100)
        """
        self._free_armed = False
        self.arm.speed = sp  # the client checks it
        names = {v: n for n, v in SPEEDS}
        label = f"{names[sp]} (SP {sp})" if sp in names else f"SP {sp}"
        return self._say(f"SPEED: {label}")

    def grip(self) -> str:
        """GRIP: close on what is in the hand, measure it, squeeze it (``arm.grip``).

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0&pen=0") as arm:
        ...     PendantModel(arm).grip()            # nothing in the hand: it shuts
        'GRIP: holding 0.000 in'
        """
        return self._act("GRIP", lambda: f"GRIP: holding {self.arm.grip():.3f} in")

    def free(self, at: str = "Cal Pt", *, confirm: bool = False) -> str:
        """FREE: motor currents off (``@RESET``), then the arm is put by hand at ``at``.

        The Teach Control's FREE lets the arm be moved by hand; over the serial
        line the one command that turns the motors off is ``@RESET``, which
        also zeroes the registers, so FREE here is the calibration of
        ``docs/hardware.md``: motors off, the arm put by hand at a named pose,
        the registers counting from there (``arm.reset(at)``).

        On a real arm the motors go limp and **the arm falls**: the first press
        only warns; ``confirm=True`` (or a second press) does it. The
        simulator's firmware zeroes its registers and notes the motors are off,
        but its arm does not fall (it models no gravity): here FREE also stands
        the simulated arm at ``at``, as the student's hands would
        (``arm.teach_control.set_by_hand``), and says so. At Cal Pt its pen
        lands on the paper and leaves a dot, which no drawing job counts as
        its picture's ink (``DrawingJob.ink``).

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     print(PendantModel(arm).free("Cal Pt"))
        ...     arm.cart_disp()[:3].round(2) + 0
        FREE: motors off, registers zeroed, and the simulated arm moved to Cal Pt, where its pen
        left a dot that drawing reports leave out
        array([5., 0., 0.])
        """
        named_pose_steps(at)  # checks the name
        busy = self._busy()
        if busy:
            return self._say(f"FREE: refused, {busy}", failed=True)
        hands = self.arm.teach_control  # Absent on a real arm: only real hands can move it
        if not hands and not (confirm or self._free_armed):
            self._free_armed = True
            return self._say(
                "FREE turns the motors off and the arm falls under its own weight: hold it, "
                f"then press FREE again, and set it by hand at {at}",
                failed=True,
            )
        self._free_armed = False

        def release():
            self.arm.reset(at)
            if hands:  # the student's hands: the simulated arm now stands at `at`
                text = f"FREE: motors off, registers zeroed, and the simulated arm moved to {at}"
                if hands.set_by_hand(at):
                    text += ", where its pen left a dot that drawing reports leave out"
                return text
            return f"FREE: motors off; set the arm by hand at {at} before the next move"

        return self._act("FREE", release)

    def stop(self) -> str:
        """STOP: end the drawing job on this arm, if any, and the move in progress.

        On the simulator this presses its STOP key (the move ends at once with
        reply 2); a program cannot press a real arm's, so there the job stops
        after the move in progress and the message says so.

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     PendantModel(arm).stop()
        'STOP: nothing was moving'
        """
        self._free_armed = False
        text = stop_arm(self.arm)
        self._show()
        return self._say(text)

    # --- the readout ----------------------------------------------------------------

    def readout(self) -> dict[str, float]:
        """``arm.cart_disp()`` by name: x, y, z (in), pitch, roll (deg), grip (in).

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
        ...     {k: round(v, 2) + 0.0 for k, v in PendantModel(arm).readout().items()}
        {'x': 5.0, 'y': 0.0, 'z': 0.0, 'pitch': -90.0, 'roll': 0.0, 'grip': 0.0}
        """
        values = self.arm.cart_disp(fresh=False)  # as moved: a refused key sends nothing
        return {name: float(v) + 0.0 for name, v in zip(_arm.POSE_FIELDS, values, strict=True)}

    def readout_text(self) -> str:
        """The readout as one line, as the pendant shows it.

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     PendantModel(arm).readout_text()
        'x 17.928  y 0.000  z 7.680 in   pitch 0.0  roll 0.0 deg   grip 0.000 in   SP 240'
        """
        r = self.readout()
        return (
            f"x {r['x']:.3f}  y {r['y']:.3f}  z {r['z']:.3f} in   "
            f"pitch {r['pitch']:.1f}  roll {r['roll']:.1f} deg   grip {r['grip']:.3f} in   "
            f"SP {self.arm.speed}"
        )
