"""The simulated Teachmover's physical world: what the motors really do and what they touch.

The firmware (``tmlib.sim.firmware``) counts half-steps in its registers; this
module keeps the *true* motor positions, which differ from the registers once
steps are lost, and everything that depends on where the arm really is:

* **The table** is the plane z = 0 (inches, the kinematics' frame).
* **The pen** of thesis Figure 3-3 sits in the hand with its tip at the finger
  centre. It is spring-loaded: the tip touches the paper when the finger centre
  is at or below the table top (within ``PEN_CONTACT``, one step of
  resolution), and the touch switch closes once the spring is compressed by
  ``PEN_SWITCH_TRAVEL``. The switch is user input ``TOUCH_INPUT`` (bit 1),
  active low as in the thesis' decode.m. While the tip touches, its (x, y)
  path is the ink (``World.ink``, one array per stroke).
* **Blocks** are cubes of known width on the table. A block whose footprint
  holds the finger centre, between its bottom and top, stops the fingers at its
  width: ``@CLOSE`` ends there with the grip switch (input bit 0) closed, and
  the block moves with the hand until the fingers open past it, then drops
  onto whatever is below (the table or another block).
* **Lost steps.** Above SP ``STABLE_SPEED`` the arm goes unstable (Chapter 7):
  each half-step of each motor is lost with a probability that grows to
  ``LOST_STEP_RATE`` at SP 245. A lost step is counted by the register but
  not made by the motor. That is the default ``slip_model="probability"``;
  ``slip_model="physics"`` decides from the torque instead
  (``physics_lost_steps``): a ``@STEP`` move slips when a motor needs more
  torque than it gives at that step rate, by ``tmlib.dynamics.step_move``.
* **The microphone** (``World.last_audio``, ``SAMPLE_RATE`` = 11025 Hz as in
  the thesis): during a move, a tone at the leading motor's step rate whose
  level grows with the rate, a little room noise, and above ``STABLE_SPEED``
  broadband noise and a 1200 Hz component that grow with the speed (thesis
  Figures 7-9 and 7-10). The RMS is about 0.0045 at SP 239-240 and 0.008 at
  245, so the thesis' bang-bang rule ``if RMS > .007: 239 else 245`` works.

Every random draw comes from one seeded generator, so a run repeats.

>>> w = World(start="Cal Pt", seed=1)
>>> round(w.pen_z(), 3), w.touch_closed()
(-0.003, False)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import arm, kinematics, protocol
from ..errors import BadValue

SAMPLE_RATE = 11025  #: Hz, the thesis' sound-card rate
GRIP_INPUT = protocol.GRIP_INPUT  #: input bit of the grip switch (0)
TOUCH_INPUT = protocol.TOUCH_INPUT  #: input bit of the pen's touch switch (1)
PEN_CONTACT = arm.RESOLUTION  #: inches: the tip touches the paper when z <= this
PEN_SWITCH_TRAVEL = 0.05  #: inches of spring compression that close the touch switch
STABLE_SPEED = 240  #: above this SP the arm is unstable: loud, and it loses steps
LOST_STEP_RATE = 0.02  #: chance per half-step of losing it, at SP 245
#: How lost steps are decided: a chance per half-step above SP 240 (the
#: default), or the motors' torque against what the move needs.
SLIP_MODELS = ("probability", "physics")
#: Microphone levels (RMS, sound-card units): the motor tone at SP 240, room
#: noise, and the broadband noise and 1200 Hz spike at full instability (SP 245).
TONE_RMS, ROOM_RMS, NOISE_RMS, SPIKE_RMS = 0.0045, 0.0008, 0.005, 0.004
SPIKE_HZ = 1200.0
_GRIP = arm.GRIP_STEPS_PER_INCH


@dataclass
class Block:
    """A cube of side ``width`` inches, its bottom centre at (x, y, z)."""

    width: float
    x: float
    y: float
    z: float = 0.0

    @property
    def top(self) -> float:
        """Height of its top face.

        >>> Block(1.5, 5, 0).top
        1.5
        """
        return self.z + self.width

    def covers(self, x: float, y: float) -> bool:
        """True if (x, y) is over its footprint.

        >>> Block(1.0, 5, 0).covers(5.4, -0.4), Block(1.0, 5, 0).covers(5.6, 0)
        (True, False)
        """
        h = self.width / 2
        return abs(x - self.x) <= h and abs(y - self.y) <= h


def instability(sp: int) -> float:
    """0 at or below ``STABLE_SPEED``, rising to 1 at SP 245.

    >>> instability(240), instability(245)
    (0.0, 1.0)
    """
    return min(max((sp - STABLE_SPEED) / (arm.MAX_SPEED - STABLE_SPEED), 0.0), 1.0)


def check_slip_model(slip_model) -> str:
    """``slip_model`` if it is one of ``SLIP_MODELS``, else a ``BadValue`` naming them.

    >>> check_slip_model("physics")
    'physics'
    >>> check_slip_model("torque")
    Traceback (most recent call last):
    ...
    tmlib.errors.BadValue: slip_model must be 'probability' or 'physics', got 'torque'
    """
    if not (isinstance(slip_model, str) and slip_model in SLIP_MODELS):
        raise BadValue(f"slip_model must be 'probability' or 'physics', got {slip_model!r}")
    return slip_model


def physics_lost_steps(start, delta, sp: int, params=None, pen=True) -> np.ndarray:
    """Half-steps each motor loses in ``@STEP sp,delta`` from true motors ``start``, by torque.

    ``tmlib.dynamics.step_move`` gives each motor's torque along the move
    and at its start against its pull-out torque at its rate; a motor whose
    margin is negative slips (the rule of ``plan_margins``), and loses:

    * **at the start**, the lag it cannot make up. To stay within
      ``lag_limit`` half-steps of the commanded steps a rotor must reach its
      rate with acceleration a = rate^2 / (2 lag_limit); the torque for
      that is holding torque + a's inertial torque. With less torque
      available it reaches only the fraction s of a at which the two meet,
      so it falls rate^2 / (2 s a) = lag_limit / s behind: the
      ``lag_limit`` it may hold is the load angle it keeps, the rest,
      ``lag_limit (1/s - 1)``, is lost. A motor that cannot even hold the
      load at that rate (s <= 0) stalls: the whole move is lost;
    * **along the move**, where the torque at the rate exceeds what the
      motor gives, the share of the steps it cannot pay for:
      |delta| x the mean over the move of (|torque| - available) / |torque|.

    The sum is rounded up, so a move that slips loses at least one half-step,
    and it is at most the motor's |delta|. The hand motor (6) carries no
    load in the model and never slips. ``pen``: is the pen in the hand? Only
    then does its mass count, and its push on the paper only where its tip
    touches (``tmlib.dynamics.pen_touches``). SymPy is imported (and the
    equations compiled, some seconds, once per process and arm) on the first call.

    >>> calpt = [0, -522, 1159, 384, 384, 1159]
    >>> lift = [0, -300, 0, 0, 0, 0]
    >>> physics_lost_steps(calpt, lift, 200), physics_lost_steps(calpt, lift, 245)
    (array([0, 0, 0, 0, 0, 0]), array([0, 7, 0, 0, 0, 0]))
    >>> physics_lost_steps(calpt, lift, 240), physics_lost_steps(calpt, lift, 240, pen=False)
    (array([0, 2, 0, 0, 0, 0]), array([0, 6, 0, 0, 0, 0]))

    (At Cal Pt the pen's spring pushes the hand up and helps the lift.)
    """
    from .. import arm_data, dynamics  # imports SymPy when first used: only this model

    p = arm_data.DEFAULT if params is None else params
    if not pen:  # no pen in the hand: neither its mass nor its push on the paper
        p = p.replace(pen=0.0, pen_force=0.0)
    start = np.asarray(start, dtype=float)
    delta = np.asarray(delta, dtype=np.int64)
    lost = np.zeros(6, dtype=np.int64)
    if not delta[:5].any():
        return lost
    m = dynamics.step_move(start, delta, int(sp), p)
    size = np.abs(delta[:5]).astype(float)
    # along the move: the share of the torque the motor lacks, averaged over the move
    need = np.abs(m.torque)
    short = np.where(need > m.available, (need - m.available) / np.where(need > 0, need, 1), 0)
    excess = size * short.mean(axis=0)
    # at the start: the lag beyond lag_limit the rotor falls behind while catching up
    hold = m.start_hold  # what holds the start pose: gravity, and the pen where it touches
    inertial = m.start_torque - hold
    stalled = np.zeros(5, dtype=bool)
    for i in np.flatnonzero(m.start_margin < 0):
        side = math.copysign(m.available[i], m.start_torque[i])
        s = (side - hold[i]) / inertial[i] if inertial[i] != 0 else 0.0
        if abs(hold[i]) >= m.available[i] or not 0 < s < 1:
            stalled[i] = True
        else:
            excess[i] += p.lag_limit * (1 / s - 1)
    lost[:5] = np.where(stalled, size, np.minimum(np.ceil(np.round(excess, 9)), size))
    return lost


class World:
    """The arm's true motor positions and its surroundings (see the module docstring).

    ``start`` is a named pose (``"Home"``, ``"Cal Pt"``, ``"Cal Pt--"``) or six
    half-steps from Home: where the arm physically is at power-on.
    ``lost_steps`` turns lost steps on or off; ``slip_model`` says how they
    are decided: ``"probability"`` (the default, the chance above SP 240) or
    ``"physics"`` (``physics_lost_steps``: torque against pull-out torque;
    deterministic, and it imports SymPy on the first move).

    >>> w = World(start="Cal Pt--", pen=False)
    >>> w.motors
    array([    0, -1191,  1176,   384,   384,  1176])
    >>> w.input_byte(0)   # the hand is shut, so the grip switch (bit 0) is closed
    254
    """

    def __init__(
        self, *, start="Home", seed=0, lost_steps=True, pen=True, slip_model="probability"
    ):
        self.slip_model = check_slip_model(slip_model)
        if isinstance(start, str):
            start = kinematics.named_pose_steps(start)
        self.motors = np.array(start, dtype=np.int64)  #: true half-steps from Home
        self.rng = np.random.default_rng(seed)
        self.lose_steps = bool(lost_steps)
        self.pen = bool(pen)
        self.blocks: list[Block] = []
        self.held: Block | None = None
        self.last_audio = np.zeros(0)  #: microphone samples of the last motion command
        self.last_lost = np.zeros(6, dtype=np.int64)  #: half-steps lost in that command
        self._strokes: list[list[tuple[float, float]]] = []
        self._inking = False
        self._audio: list[np.ndarray] = []

    # --- where things are ------------------------------------------------------------

    def pose(self) -> np.ndarray:
        """Where the hand really is: ``cart_disp`` of the true motors.

        >>> World(start="Cal Pt").pose().round(2) + 0
        array([  5.,   0.,   0., -90.,   0.,   0.])
        """
        return kinematics.cart_disp(self.motors)

    def pen_z(self) -> float:
        """Height of the finger centre (the pen tip when the spring is relaxed), inches.

        >>> round(World(start="Cal Pt--").pen_z(), 2)
        3.0
        """
        return float(self.pose()[2])

    def touching(self, z=None) -> bool:
        """True if the pen tip touches the paper (and so inks).

        >>> World(start="Cal Pt").touching(), World(start="Home").touching()
        (True, False)
        """
        return self.pen and (self.pen_z() if z is None else z) <= PEN_CONTACT

    def touch_closed(self) -> bool:
        """True if the pen's spring is pressed far enough to close its touch switch.

        >>> w = World(start="Cal Pt")
        >>> w.touch_closed()
        False
        >>> w.motors[1] += 30          # the shoulder lowers the pen 0.16 in into the paper
        >>> w.touch_closed(), w.input_byte(0)   # input 1 goes low, as the grip's bit 0
        (True, 252)
        """
        return self.pen and self.pen_z() <= -PEN_SWITCH_TRAVEL

    def motor_opening(self) -> float:
        """Finger opening the hand motor is at, inches ((J6 - J3) / 371).

        >>> World(start=[0, 0, 100, 0, 0, 471]).motor_opening()
        1.0
        """
        return float(self.motors[5] - self.motors[2]) / _GRIP

    def block_between_fingers(self) -> Block | None:
        """The block the fingers would close on, if any.

        >>> w = World(start=[0, 0, 0, 0, 0, 742])          # Home, fingers 2 in apart
        >>> w.blocks.append(Block(1.0, 17.9, 0, z=7.0))
        >>> w.block_between_fingers()
        Block(width=1.0, x=17.9, y=0, z=7.0)
        """
        if self.held is not None:
            return self.held
        x, y, z = self.pose()[:3]
        opening = self.motor_opening()
        for b in self.blocks:
            # a step's slack: @CLOSE's last half-step may go a fraction past the block
            if b.covers(x, y) and b.z <= z <= b.top and opening >= b.width - 1 / _GRIP:
                return b
        return None

    def contact_width(self) -> float:
        """Opening at which the grip switch closes: a block's width, or 0 (fingers shut).

        >>> World().contact_width()
        0.0
        """
        b = self.block_between_fingers()
        return 0.0 if b is None else b.width

    def grip_closed(self) -> bool:
        """True if the grip switch is closed (the fingers press on something).

        >>> World().grip_closed(), World(start=[0, 0, 0, 0, 0, 100]).grip_closed()
        (True, False)
        """
        return self.motor_opening() <= self.contact_width() + 0.5 / _GRIP

    def close_steps(self) -> int:
        """Half-steps the hand motor must close until the grip switch closes.

        >>> w = World(pen=False)
        >>> w.motors[5] += 371          # open 1 inch
        >>> w.close_steps()
        371
        >>> w.blocks.append(Block(0.75, *w.pose()[:2], z=w.pose()[2] - 0.3))
        >>> w.close_steps()             # stops on the block
        93
        """
        gap = self.motor_opening() - self.contact_width()
        return max(0, math.ceil(round(gap * _GRIP, 6)))

    def input_byte(self, user_closed: int) -> int:
        """The input byte of ``@READ``: bits high unless closed (active low).

        ``user_closed`` is a mask of user inputs closed from outside (a test or
        a widget); the grip switch (bit 0) and the touch switch (bit 1) add theirs.

        >>> World(start=[0, 0, 0, 0, 0, 100]).input_byte(0b100)   # user input 2 closed
        251
        """
        closed = user_closed
        if self.grip_closed():
            closed |= 1 << GRIP_INPUT
        if self.touch_closed():
            closed |= 1 << TOUCH_INPUT
        return 255 & ~closed

    @property
    def ink(self) -> list[np.ndarray]:
        """The pen's strokes on the paper: one (N, 2) array of (x, y) inches each.

        >>> w = World(start="Cal Pt")
        >>> w.move([20, 0, 0, 0, 0, 0], [0] * 6, 200, 0.1, 200)
        >>> w.ink[0][[0, -1]].round(3)
        array([[5.003, 0.   ],
               [5.003, 0.089]])
        """
        return [np.array(s) for s in self._strokes if s]

    def clear_ink(self) -> None:
        """Start on a fresh sheet of paper.

        >>> w = World(start="Cal Pt")
        >>> w.move([20, 0, 0, 0, 0, 0], [0] * 6, 200, 0.1, 200)
        >>> w.clear_ink()
        >>> w.ink
        []
        """
        self._strokes = []
        self._inking = False

    def set_by_hand(self, steps) -> None:
        """Hands put the arm at ``steps`` (half-steps from Home), its motors off.

        The stroke the pen was drawing ends where the hands lifted it (no line
        to the new place); a pen that lands on the paper leaves one dot there,
        and the next move goes on from that dot.

        >>> w = World(start="Home")
        >>> w.set_by_hand([0, -522, 1159, 384, 384, 1159])    # Cal Pt: the pen on the paper
        >>> [s.round(3).tolist() for s in w.ink]
        [[[5.003, 0.0]]]
        """
        self.motors = np.array(steps, dtype=np.int64)
        self._inking = False
        if self.touching():
            x, y = self.pose()[:2]
            self._strokes.append([(float(x), float(y))])
            self._inking = True
        self._carry()

    # --- moving ------------------------------------------------------------------------

    def lost_steps(self, delta, sp: int) -> np.ndarray:
        """How many of each motor's half-steps this move will lose (seeded draw, or torque).

        Under ``slip_model="physics"`` the move starts from the true motors
        (``physics_lost_steps``, with the pen's mass and push only if ``pen``);
        no random draw is made.

        >>> w = World(seed=0)
        >>> move = [1000, -1000, 0, 0, 0, 0]
        >>> w.lost_steps(move, 240), w.lost_steps(move, 245)     # 2% at SP 245
        (array([0, 0, 0, 0, 0, 0]), array([21, 17,  0,  0,  0,  0]))
        """
        if self.lose_steps and self.slip_model == "physics":
            return physics_lost_steps(self.motors, delta, sp, pen=self.pen)
        u = instability(sp)
        if not self.lose_steps or u == 0:
            return np.zeros(6, dtype=np.int64)
        return self.rng.binomial(np.abs(np.asarray(delta)), LOST_STEP_RATE * u * u)

    def begin_command(self) -> None:
        """A motion command starts: a fresh microphone recording (see ``end_command``)."""
        self._audio = []
        self.last_lost = np.zeros(6, dtype=np.int64)

    def end_command(self) -> None:
        """The motion command is over: its recording becomes ``last_audio``.

        >>> w = World()
        >>> w.begin_command()
        >>> w.move([100, 0, 0, 0, 0, 0], [0] * 6, 240, 0.225, 444.4)
        >>> w.end_command()
        >>> len(w.last_audio)             # 0.225 s at 11025 Hz
        2481
        """
        self.last_audio = np.concatenate(self._audio) if self._audio else np.zeros(0)

    def move(self, delta, lost, sp: int, duration: float, rate: float, unstable=True) -> None:
        """Turn the motors by ``delta`` half-steps of which ``lost`` were lost.

        Inks the paper along the joint-interpolated path, records the sound of a
        move of ``duration`` seconds whose leading motor steps at ``rate`` per
        second, and carries or drops a held block.

        >>> w = World(pen=False)
        >>> w.move([100, -50, 0, 0, 0, 0], [3, 0, 0, 0, 0, 0], 245, 0.2, 500)
        >>> w.motors, w.last_lost
        (array([ 97, -50,   0,   0,   0,   0]), array([3, 0, 0, 0, 0, 0]))
        """
        delta = np.asarray(delta, dtype=np.int64)
        lost = np.minimum(np.asarray(lost, dtype=np.int64), np.abs(delta))
        true = delta - np.sign(delta) * lost
        self.last_lost += lost
        self._ink_along(true)
        self.motors = self.motors + true
        u = instability(sp) if unstable else 0.0
        self._audio.append(self.sound(duration, rate, u))
        self._carry()

    def _ink_along(self, true) -> None:
        if not self.pen:
            return
        n = int(np.clip(np.abs(true).max() // 2 + 2, 2, 400))
        path = self.motors + np.outer(np.linspace(0.0, 1.0, n), true)
        xyz = kinematics.cart_disp(path)[:, :3]
        for x, y, z in xyz:
            if z <= PEN_CONTACT:
                if not self._inking:
                    self._strokes.append([])
                    self._inking = True
                point = (float(x), float(y))
                if not self._strokes[-1] or self._strokes[-1][-1] != point:
                    self._strokes[-1].append(point)
            else:
                self._inking = False

    def grab(self) -> None:
        """After ``@CLOSE``: if the fingers closed on a block, it is now held.

        >>> w = World(start=[0, 0, 0, 0, 0, 371], pen=False)    # Home, 1 in open
        >>> w.blocks.append(Block(1.0, 17.9, 0, z=7.0))
        >>> w.grab()
        >>> w.held
        Block(width=1.0, x=17.9, y=0, z=7.0)
        """
        b = self.block_between_fingers()
        if b is not None and self.grip_closed():
            self.held = b

    def _carry(self) -> None:
        b = self.held
        if b is None:
            return
        x, y, z = self.pose()[:3]
        b.x, b.y = float(x), float(y)
        if self.motor_opening() > b.width + 0.5 / _GRIP:  # the fingers let go: it drops
            self.held = None
            below = [o.top for o in self.blocks if o is not b and o.covers(x, y)]
            b.z = max(below, default=0.0)
        else:  # held between the finger pads, centred on them
            b.z = float(z) - b.width / 2

    def sound(self, duration: float, rate: float, u: float) -> np.ndarray:
        """Microphone samples of a move: motor tone, room noise, and instability ``u``.

        >>> w = World(seed=1)
        >>> quiet, loud = w.sound(1.0, 444.4, 0.0), w.sound(1.0, 500.0, 1.0)
        >>> len(quiet), bool(np.std(quiet) < 0.007 < np.std(loud))
        (11025, True)
        """
        n = int(round(duration * SAMPLE_RATE))
        if n == 0:
            return np.zeros(0)
        t = np.arange(n) / SAMPLE_RATE
        gain = self.rng.uniform(0.9, 1.1)  # no two runs sound quite the same
        fast = 1.0 / protocol.step_period(STABLE_SPEED)
        tone = np.sin(2 * np.pi * rate * t) + 0.5 * np.sin(4 * np.pi * rate * t)
        tone *= TONE_RMS * (rate / fast) / math.sqrt(0.625)  # 0.625: that sum's mean square
        noise = self.rng.normal(0.0, math.hypot(ROOM_RMS, NOISE_RMS * u), n)
        spike = (
            SPIKE_RMS
            * u
            * math.sqrt(2)
            * np.sin(2 * np.pi * SPIKE_HZ * t + self.rng.uniform(0, 6.3))
        )
        return gain * (tone + noise + spike)
