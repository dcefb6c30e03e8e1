"""A drawing job: a ``Plan`` sent to a Teachmover, simulated or real, move by move.

``DrawingJob(arm, plan)`` drives any ``tmlib.Teachmover`` through a plan's
``@STEP`` moves (``arm.pabs`` of each move's registers) and reports what it
did: ``run()`` blocks until the picture is done or the STOP key ends it,
``stop()`` (from another thread: a widget's STOP button) asks for that,
``resume()`` carries on after a STOP. The report (``JobReport``) gives the
moves sent, the arm's time and, on the simulator, how far the ink on the
paper is from the planned strokes.

Where the arm starts. The job starts from the registers the arm has
(``arm.steps``: half-steps from Home, from the named pose the client was told
it was reset at, Figure 6-16), not from where the planner assumed
(``plan.start``):

* if the pen is lower than half the plan's clearance (at Cal Pt it rests on
  the paper), it is first lifted straight up to the clearance, so it leaves
  no streak as it travels (even when the plan starts there: the planner's
  move from its start pose is a single joint move);
* if the arm is not at ``plan.start``, its first move goes straight to the
  plan's first target at clearance height, as a planned travel does, with the
  planner's check that the hand stays clear of the table and the base all the
  way (a joint move from low near the base to far out dips towards the
  table); if that way is not clear it goes to ``plan.start`` first, from
  where the planner checked the way on; if neither is, an ``Unreachable``
  says why, before anything is sent.

The hand must hold the pen at the plan's ``grip``: a ``BadValue`` (a
ValueError) says so if the registers hold it otherwise (the job would open or
close the hand).

With ``use_approach=True`` the pen finds the paper with its touch sensor
(thesis ``approach``): the moves that lower the pen onto a stroke are replaced
by one move to ``APPROACH_HEIGHT`` above the stroke's start and
``arm.approach()``, which ends with the pen on the paper, its spring just
short of the switch, wherever the paper really is.

Speed. ``speed=None`` uses ``arm.speed``; an integer SP (0-245) that speed.
``controller=``, a speed controller of ``tmlib.speed``, sets the speed stroke
by stroke instead: each stroke (its travel, lowering, drawing and lift) is one
run of Chapter 7's loop, ``tmlib.speed.run_listen_adjust``, which hands the
stroke's microphone signal to the controller for the next stroke's speed. The
first stroke goes at the controller's ``initial_speed``
(``tmlib.speed.INITIAL_SPEED``, an ``UncontrolledController`` at its own
speed), or at ``initial_speed=``. The microphone is the simulator's
(``tmlib.speed.SimulatorMicrophone``), or ``microphone(perform)``, as in
``tmlib.speed.closed_loop``: it starts recording, calls ``perform()`` (which
sends the stroke's moves) and returns the samples it heard at
``tmlib.speed.FS``. On a real arm a controller needs a ``microphone``.
Deprecated, kept for one release: a controller passed as ``speed=`` (the old
form, ``speed=number | controller``) is taken as ``controller=``.

STOP. On the simulator ``stop()`` presses the STOP key: the running ``@STEP``
ends at once (reply 2) and the client re-reads the registers. On a real arm
(no key to press from the host) the job stops after the move in progress.
Either way ``run()`` returns a report with ``stopped=True`` and
``next_move`` is the move that was interrupted (or the next one); a STOP
pressed on the real arm's Teach Control does the same. ``resume()`` first
moves from wherever the registers are to that move's target, checked like
the start, then sends the rest.

>>> from tmlib import Teachmover
>>> from tmlib.drawing import SHAPES, place, plan_drawing
>>> plan = plan_drawing(place(SHAPES["square"], size=2))
>>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--") as arm:
...     report = DrawingJob(arm, plan).run()
>>> report
<JobReport: 16 moves in 5.6 s; ink within 0.0096 in of the picture, 100% of it drawn>
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from .. import _checks, cart_disp
from .. import arm as _arm
from ..client import APPROACH_STEP, Stopped, Teachmover
from ..errors import BadType, BadValue
from ..kinematics import Unreachable, check_steps
from ..protocol import move_time
from ..speed.controllers import SpeedController
from ..speed.loop import run_listen_adjust
from .planning import Plan, joint_move_problem, nearest_registers, segment_distances
from .strokes import pen_poses, resample

__all__ = [
    "APPROACH_HEIGHT",
    "JobMove",
    "JobReport",
    "DrawingJob",
    "ink_deviation",
    "ink_coverage",
    "ink_gap",
    "text_progress",
]

#: Inches above the paper from which ``approach`` looks for it (two of its steps).
APPROACH_HEIGHT = 2 * APPROACH_STEP
_CHUNK = 1 << 21  # distances computed at once (points x segments), to bound the memory
_COVERAGE_SPACING = 0.02  # inches between the points of the picture checked for ink


# --- comparing the ink with the picture ------------------------------------------------


def _polylines(lines, what):
    """Each polyline as an (n, 2) float array (a third column, z, is dropped)."""
    out = []
    for k, line in enumerate(lines):
        p = np.asarray(line, dtype=float)
        if p.ndim != 2 or p.shape[1] not in (2, 3) or not len(p):
            raise BadValue(f"{what} {k} must be an (n, 2) or (n, 3) array, got shape {p.shape}")
        out.append(p[:, :2])
    return out


def _segments(lines):
    """The segments (a, b) of polylines; a one-point line is a segment of no length."""
    a = np.vstack([p[:-1] if len(p) > 1 else p for p in lines])
    b = np.vstack([p[1:] if len(p) > 1 else p for p in lines])
    return a, b


def _nearest(points, lines):
    """Distance from each point (P, 2) to the nearest segment of ``lines``."""
    a, b = _segments(lines)
    origin = a.mean(axis=0)  # centred coordinates keep the expanded distances accurate
    p, a, b = points - origin, a - origin, b - origin
    rows = max(1, _CHUNK // len(a))
    return np.concatenate(
        [segment_distances(p[i : i + rows], a, b).min(axis=1) for i in range(0, len(p), rows)]
    )


def ink_deviation(ink, strokes) -> float:
    """The worst distance (inches) from an ink sample to the nearest segment of ``strokes``.

    ``ink`` is what the simulator recorded (``Simulator.ink``: a list of (n, 2)
    pen-tip paths), ``strokes`` the intended picture (``plan.strokes``). One-sided:
    ink where it should not be counts, a line never drawn does not (see
    ``ink_coverage``). NaN if there is no ink at all.

    >>> picture = [np.array([[5.0, -1], [5, 1]])]
    >>> ink_deviation([np.array([[5.0, -1], [5.003, 0], [5, 1]])], picture)
    0.003
    >>> ink_deviation([], picture)
    nan
    """
    ink, strokes = _polylines(ink, "ink stroke"), _polylines(strokes, "stroke")
    if not ink:
        return math.nan
    return round(float(_nearest(np.vstack(ink), strokes).max()), 12)


def _picture_to_ink(ink, strokes):
    """The picture sampled every 0.02 in: each sample's weight (the length it stands
    for) and its distance to the nearest ink (inf with no ink)."""
    samples = [resample(s, _COVERAGE_SPACING)[0] for s in strokes]
    weights = []
    for s in samples:  # half of each neighbouring segment; a dot counts as one
        seg = np.linalg.norm(np.diff(s, axis=0), axis=1)
        weights.append(np.r_[seg, 0] / 2 + np.r_[0, seg] / 2 if len(s) > 1 else np.ones(1))
    points = np.vstack(samples)
    far = _nearest(points, ink) if ink else np.full(len(points), np.inf)
    return np.concatenate(weights), far


def ink_coverage(ink, strokes, within) -> float:
    """The fraction of the picture's length that has ink within ``within`` inches.

    The strokes are sampled every 0.02 in (a dot is one sample); each sample
    counts if some segment of the ink passes within ``within`` of it.

    >>> picture = [np.array([[5.0, -1], [5, 1]])]
    >>> ink_coverage([np.array([[5.0, -1], [5, 0.5]])], picture, within=0.02)  # 1.5 in + 0.02
    0.765
    >>> ink_coverage([], picture, within=0.02)
    0.0
    """
    ink, strokes = _polylines(ink, "ink stroke"), _polylines(strokes, "stroke")
    if not within >= 0:
        raise BadValue(f"within must be a distance >= 0 in inches, got {within!r}")
    w, far = _picture_to_ink(ink, strokes)
    return round(float(w[far <= within].sum() / w.sum()), 12)


def ink_gap(ink, strokes) -> float:
    """The worst distance (inches) from a point of the picture to the nearest ink.

    The other side of ``ink_deviation``: a line drawn in the wrong place or not at
    all counts here. Together they are the two-way (Hausdorff) distance between
    the picture and the drawing; inf with no ink.

    >>> picture = [np.array([[5.0, -1], [5, 1]])]
    >>> ink_gap([np.array([[5.0, -1], [5, 0.5]])], picture)
    0.5
    """
    ink, strokes = _polylines(ink, "ink stroke"), _polylines(strokes, "stroke")
    return round(float(_picture_to_ink(ink, strokes)[1].max()), 12)


# --- the job -----------------------------------------------------------------------------


@dataclass(frozen=True)
class JobMove:
    """One move of a job: a plan's move, or one the job added.

    ``kind`` is one of the plan's ``KINDS`` or ``"approach"`` (``arm.approach()``,
    with no registers known in advance); ``registers`` the target, half-steps
    from Home; ``stroke`` the stroke it belongs to (None for the park); ``start``
    True for the moves from where the arm was to the plan's first target.
    """

    kind: str
    registers: tuple[int, ...] | None
    stroke: int | None
    start: bool = False


@dataclass(frozen=True)
class JobReport:
    """What a drawing job did, over all its ``run`` and ``resume`` calls so far.

    ``done`` of ``total`` moves are made; ``moves_sent`` counts the moves
    started (an interrupted one is sent again by ``resume``); ``stopped`` is
    True if the job ended on a STOP before its last move; ``seconds`` is the
    arm's time (the simulator's modelled time, on a real arm the wall clock).

    On the simulator, ``ink_deviation`` is the worst distance (inches) of the
    job's ink (what the pen drew after the start moves: a mark where it rested
    at Cal Pt is not the picture's) from the planned strokes (NaN with no
    ink); ``ink_coverage`` the fraction of the strokes with ink within
    ``within`` (the plan's tolerance plus ``arm.RESOLUTION``); ``ink_gap`` the
    worst distance from the strokes to the ink (a line not drawn; inf with no
    ink); ``lost_steps`` the true motor positions minus the registers
    (half-steps). All four are None on a real arm. ``speeds`` is the speed of
    each stroke in turn (a stroke with its travel, lowering and lift; the park
    counts as one; a stroke resumed after a STOP counts again).
    """

    moves_sent: int
    done: int
    total: int
    stopped: bool
    seconds: float
    ink_deviation: float | None
    ink_coverage: float | None
    ink_gap: float | None
    lost_steps: np.ndarray | None
    within: float
    speeds: tuple[int, ...]

    def __repr__(self):
        what = f"{self.done} moves" if self.done == self.total else f"{self.done}/{self.total}"
        text = f"<JobReport: {what} in {self.seconds:.1f} s"
        if self.stopped:
            text += ", stopped"
        if self.ink_deviation is not None:
            if math.isnan(self.ink_deviation):
                text += "; no ink on the paper"
            else:
                text += (
                    f"; ink within {self.ink_deviation:.4f} in of the picture, "
                    f"{self.ink_coverage:.0%} of it drawn"
                )
        if self.lost_steps is not None and self.lost_steps.any():
            text += f"; {int(np.abs(self.lost_steps).sum())} half-steps lost"
        return text + ">"


class _Halt(Exception):
    """stop() was asked for between two moves."""


class DrawingJob:
    """Send ``plan`` to ``arm`` (see the module docstring for what each option does).

    ``viewer`` (a ``tmlib.viz.ArmView``) follows the arm: each move is animated
    as it is sent, over the time the arm takes (when that is a frame or more of
    wall clock: not on a simulator at ``timescale=0``), from where the arm is;
    after each move it is posed at the registers, and on the simulator shown the new ink (its own
    trail is switched off meanwhile, so the ink is the simulator's, not a
    straight line between poses). ``progress(done, total)`` is called when
    ``run``/``resume`` starts and after every move. ``speed`` is one SP for
    every move (None: ``arm.speed``); ``controller`` a speed controller of
    ``tmlib.speed`` that sets it stroke by stroke, with ``microphone`` and
    ``initial_speed`` (the module docstring). Deprecated, for one release: a
    controller given as ``speed=`` is taken as ``controller=``.

    ``moves`` are the job's moves (``JobMove``: the plan's, with the start moves
    and approaches), ``total`` how many, ``done`` how many are made,
    ``next_move`` the index of the next (after a STOP, the interrupted one),
    ``finished`` whether all are.

    >>> from tmlib import Teachmover
    >>> from tmlib.drawing import place, plan_drawing
    >>> plan = plan_drawing(place([[(0, 0), (1, 0)]], size=2))
    >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt") as arm:
    ...     job = DrawingJob(arm, plan, speed=200)
    ...     [m.kind for m in job.moves][:3], job.total
    ...     job.run().ink_coverage
    (['travel', 'travel', 'lower'], 8)
    1.0
    """

    def __init__(
        self,
        arm: Teachmover,
        plan: Plan,
        *,
        speed=None,
        controller=None,
        use_approach=False,
        viewer=None,
        progress=None,
        microphone=None,
        initial_speed=None,
    ):
        if not isinstance(arm, Teachmover):
            raise BadType(f"arm must be a tmlib.Teachmover, got {arm!r}")
        if not isinstance(plan, Plan):
            raise BadType(
                f"plan must be a tmlib.drawing.Plan (from plan_drawing), got {type(plan).__name__}"
            )
        self.arm, self.plan = arm, plan
        if isinstance(speed, SpeedController):  # the old form, speed=controller (deprecated)
            if controller is not None:
                raise BadValue(
                    "speed is a speed controller and so is controller: give the controller "
                    "as controller= only"
                )
            speed, controller = None, speed
        if controller is not None and not isinstance(controller, SpeedController):
            raise BadType(
                f"controller must be None or a speed controller of tmlib.speed, got {controller!r}"
            )
        self.controller = controller
        if controller is not None:
            if speed is not None:
                raise BadValue(
                    f"speed={speed!r} and a controller: the controller sets every stroke's "
                    "speed (the first is initial_speed=); give one or the other"
                )
            if microphone is None and not arm.microphone:
                raise BadValue(
                    "a speed controller listens to the arm, and this arm has no microphone "
                    "(a real arm): pass microphone=, a callable microphone(perform) -> samples"
                )
            if initial_speed is None:
                self._speed = controller.initial_speed
            else:
                self._speed = _checks.speed(initial_speed, "initial_speed")
        elif speed is not None:
            what = (
                f"None or a Teachmover speed (a whole number between 0 and {_arm.MAX_SPEED}); "
                "a speed controller of tmlib.speed goes to controller="
            )
            self._speed = _checks.integer(speed, "speed", 0, _arm.MAX_SPEED, what=what)
        else:
            self._speed = None
        if microphone is not None and not callable(microphone):
            raise BadType(f"microphone must be callable microphone(perform), got {microphone!r}")
        if viewer is not None and not (
            hasattr(viewer, "show_steps") and hasattr(viewer, "add_ink")
        ):
            raise BadType(f"viewer must be a tmlib.viz.ArmView or None, got {viewer!r}")
        if progress is not None and not callable(progress):
            raise BadType(f"progress must be callable progress(done, total), got {progress!r}")
        self.use_approach = bool(use_approach)
        self.viewer, self.progress, self.microphone = viewer, progress, microphone
        self.within = plan.tolerance + _arm.RESOLUTION
        self.next_move = 0
        self._halt = threading.Event()
        self._moves_sent, self._seconds, self._speeds = 0, 0.0, []
        self._ink_own = []  # the ink strokes the picture's moves began (not the start's)
        ink = arm.ink.strokes if arm.ink else []
        # ink the viewer has: (the last stroke, its points so far)
        self._shown = (len(ink) - 1, len(ink[-1])) if ink else (0, 0)
        self._from = None  # the registers the moves were made for
        self.moves = self._moves(arm.steps)

    # --- the moves ---------------------------------------------------------------------

    def _moves(self, here) -> tuple[JobMove, ...]:
        """The job's moves from registers ``here``: start moves, then the plan's."""
        plan = self.plan
        opening = round(plan.grip * _arm.GRIP_STEPS_PER_INCH)
        if here[5] - here[2] != opening:
            raise BadValue(
                f"the arm holds the hand {(here[5] - here[2]) / _arm.GRIP_STEPS_PER_INCH:.3f} in "
                f"open (J6 - J3 = {here[5] - here[2]}), but the plan holds the pen at "
                f"grip={plan.grip:g} in: the job would open or close the hand on the pen"
            )
        self._from = tuple(int(v) for v in here)
        planned = list(plan.moves)
        first = planned[0]
        out = []
        pose = cart_disp(here, plan.roll_frame)
        if pose[2] < plan.clearance / 2:  # the pen on or near the paper: straight up first
            pose[2] = plan.clearance
            up = tuple(int(v) for v in nearest_registers(pose, plan.roll_frame))
            self._check_path(here, up, "lifting the pen off the start pose")
            out.append(JobMove("travel", up, first.stroke, start=True))
            here = np.asarray(up)
        if not np.array_equal(here, plan.start):
            direct = first.registers if first.kind == "travel" else plan.start
            problem = self._path_problem(here, direct)
            # the planner checked the way on from its start, if the pen is up there
            high = cart_disp(plan.start)[2] >= plan.clearance / 2
            via = None if problem is None or not high else self._path_problem(here, plan.start)
            if problem is None:
                if not np.array_equal(here, direct):  # not there already
                    out.append(JobMove("travel", tuple(direct), first.stroke, start=True))
                if first.kind == "travel":
                    planned = planned[1:]
            elif high and via is None:
                out.append(JobMove("travel", plan.start, first.stroke, start=True))
            else:
                also = f"; and to the plan's start: {via}" if via else ""
                raise Unreachable(
                    f"the move from the arm's pose to the plan's first target: {problem}{also}; "
                    "move the arm to Cal Pt-- first"
                )
        if planned and planned[0] is first and first.kind == "travel":
            out.append(JobMove("travel", first.registers, first.stroke, start=True))
            planned = planned[1:]
        for k, m in enumerate(planned):
            if self.use_approach and m.kind == "lower":
                if k > 0 and planned[k - 1].kind == "lower":
                    continue  # one approach stands for all the moves down onto a stroke
                out += self._approach_moves(m.stroke)
            else:
                out.append(JobMove(m.kind, m.registers, m.stroke))
        return tuple(out)

    def _approach_moves(self, stroke):
        plan = self.plan
        x, y = plan.strokes[stroke][0]
        pose = pen_poses(np.array([[x, y, APPROACH_HEIGHT]]), plan.roll, plan.grip)[0]
        above = tuple(int(v) for v in nearest_registers(pose, plan.roll_frame))
        return [JobMove("lower", above, stroke), JobMove("approach", None, stroke)]

    def _path_problem(self, a, b, pressed=0.0):
        """Why a move not in the plan, from a to b, is unsafe (table, base, ranges), or None.

        ``pressed``: inches the pen is pressed below the paper at a (after ``approach``),
        which the move may keep."""
        try:
            check_steps(np.asarray(b, dtype=np.int64))
        except Unreachable as e:
            return str(e)
        return joint_move_problem(np.asarray(a), np.asarray(b), self.within + pressed)

    def _check_path(self, a, b, what, pressed=0.0):
        problem = self._path_problem(a, b, pressed)
        if problem:
            raise Unreachable(f"{what}: {problem}")

    @property
    def total(self) -> int:
        """How many moves the job has (start moves and approaches included)."""
        return len(self.moves)

    @property
    def done(self) -> int:
        """How many moves have been made (``next_move``, at most ``total``)."""
        return min(self.next_move, self.total)

    @property
    def finished(self) -> bool:
        """Has every move been made?"""
        return self.next_move >= self.total

    # --- running -----------------------------------------------------------------------

    def stop(self) -> None:
        """Stop the job (thread-safe): ``run``/``resume`` then returns with ``stopped=True``.

        On the simulator this presses the STOP key, which ends the move in
        progress at once; on a real arm the job stops after it. Asked before
        ``run``, it makes ``run`` return at once; ``resume`` forgets it.
        """
        self._halt.set()
        self.arm.press_stop()  # False on a real arm: the job stops after the move in progress

    def resume(self) -> JobReport:
        """Carry on after a STOP: to the interrupted move's target, then the rest."""
        self._halt.clear()
        return self.run()

    def run(self) -> JobReport:
        """Send the moves from ``next_move`` on; returns the ``JobReport`` (never raises
        for a STOP). Other errors (a timeout, a refused target) propagate, with
        ``next_move`` at the move that failed."""
        arm, clock = self.arm, self.arm.clock
        if self.next_move == 0 and tuple(int(v) for v in arm.steps) != self._from:
            self.moves = self._moves(arm.steps)  # the arm moved since the job was made
        elif not self.finished and self.next_move > 0:
            self._check_resume()
        t0 = clock.now()
        viewer, trail = self.viewer, getattr(self.viewer, "trail", None)
        if viewer is not None:
            if arm.ink:
                viewer.trail = False  # the arm's ink is shown instead
            viewer.show_steps(arm.steps)
        self._report_progress()
        stopped = False
        try:
            while not self.finished:
                self._stroke()
        except (Stopped, _Halt):
            stopped = True
            if viewer is not None and hasattr(viewer, "stop_animation"):
                viewer.stop_animation()  # the move STOP cut short: the view stops with it
                viewer.show_steps(arm.steps)
        finally:
            self._seconds += clock.now() - t0
            if viewer is not None and arm.ink:
                viewer.trail = trail
        return self.report(stopped=stopped and not self.finished)

    def _check_resume(self):
        """The first move after a STOP starts from wherever the arm is: check its path."""
        m, here = self.moves[self.next_move], self.arm.steps
        if m.registers is not None:
            pressed = max(0.0, -float(cart_disp(here)[2]))  # after approach the pen presses
            self._check_path(here, m.registers, f"resuming move {self.next_move}", pressed)

    def _speed_now(self):
        return self.arm.speed if self._speed is None else self._speed

    def _stroke(self):
        """Send the moves of one stroke (one group of moves with the same stroke index);
        with a controller, as one run of Chapter 7's loop (``run_listen_adjust``)."""
        group = self.moves[self.next_move].stroke
        speed = self._speed_now()
        self._speeds.append(speed)
        moves = self._stroke_moves(group, speed)
        if self.controller is None:
            for _ in moves:
                pass
            return
        last = all(m.stroke == group for m in self.moves[self.next_move :])
        controller = None if last else self.controller  # no stroke after the last to set
        run = run_listen_adjust(self.arm, moves, speed, controller, self.microphone)
        if controller is not None:
            self._speed = run.next_speed

    def _stroke_moves(self, group, speed):
        """Send the moves of stroke ``group`` at ``speed``, one per step."""
        while not self.finished and self.moves[self.next_move].stroke == group:
            self._send(self.moves[self.next_move], speed)
            yield

    def _send(self, move, speed):
        if self._halt.is_set():
            raise _Halt
        arm = self.arm
        before = len(arm.ink.strokes) if arm.ink and not move.start else None
        self._moves_sent += 1
        try:
            if move.kind == "approach":
                arm.approach(speed=speed)
            else:
                self._animate(move.registers, speed)
                arm.pabs(move.registers, speed=speed, fresh=False)  # as moved: no @READ between
        finally:  # a move STOP cut short drew too
            if before is not None:
                self._ink_own += range(before, len(arm.ink.strokes))
        self.next_move += 1
        self._show()
        self._report_progress()

    def _animate(self, target, speed):
        """Start the viewer's animation of the move to ``target`` as the move starts."""
        viewer = self.viewer
        if viewer is None or not hasattr(viewer, "animate_move"):
            return
        steps = np.asarray(target) - self.arm.steps
        seconds = move_time(self.arm.speed if speed is None else speed, steps)
        seconds *= self.arm.clock.timescale  # wall seconds: none at all at timescale=0
        if seconds > 0:
            viewer.animate_move(target, seconds, start=self.arm.steps)  # from where it is

    def _report_progress(self):
        if self.progress is not None:
            self.progress(self.done, self.total)

    def _show(self):
        viewer, paper = self.viewer, self.arm.ink
        if viewer is None:
            return
        viewer.show_steps(self.arm.steps)
        if not paper:
            return
        ink, (k0, n0) = paper.strokes, self._shown
        pieces = [s[max(n0 - 1, 0) :] if k == k0 else s for k, s in enumerate(ink) if k >= k0]
        pieces = [p for p in pieces if len(p) >= 2]
        if pieces:
            gap = np.full((1, 2), np.nan)
            viewer.add_ink(np.vstack([row for p in pieces for row in (p, gap)][:-1]))
        if len(ink) > k0:
            self._shown = (len(ink) - 1, len(ink[-1]))

    # --- the report --------------------------------------------------------------------

    def ink(self) -> list[np.ndarray]:
        """The arm's ink of the picture (``arm.ink``; a real arm: []): the strokes the
        job's own moves began after its start moves. A mark where the pen rested at the
        start, a FREE's dot where the hands set the pen down, a jog on the paper between
        STOP and ``resume``: none of these is the picture's."""
        if not self.arm.ink or not self._ink_own:
            return []
        strokes = self.arm.ink.strokes
        return [strokes[k] for k in sorted(set(self._ink_own)) if k < len(strokes)]

    def report(self, stopped=False) -> JobReport:
        """The report of the job so far (``run`` returns it too)."""
        arm = self.arm
        dev = cov = gap = lost = None
        if arm.ink:
            ink = _polylines(self.ink(), "ink stroke")
            strokes = self.plan.strokes
            dev = ink_deviation(ink, strokes)
            w, far = _picture_to_ink(ink, strokes)
            cov = round(float(w[far <= self.within].sum() / w.sum()), 12)
            gap = round(float(far.max()), 12)
        if arm.motors:
            lost = arm.motors.true_steps - arm.steps
        return JobReport(
            moves_sent=self._moves_sent,
            done=self.done,
            total=self.total,
            stopped=bool(stopped),
            seconds=float(self._seconds),
            ink_deviation=dev,
            ink_coverage=cov,
            ink_gap=gap,
            lost_steps=lost,
            within=self.within,
            speeds=tuple(self._speeds),
        )

    def __repr__(self):
        return (
            f"<DrawingJob: move {self.next_move} of {self.total} on {self.arm.port_name}"
            f"{', with approach' if self.use_approach else ''}>"
        )


def text_progress(stream=None, width=30):
    """A ``progress(done, total)`` that draws a text bar on ``stream`` (default stderr).

    >>> import io
    >>> out = io.StringIO()
    >>> bar = text_progress(out, width=10)
    >>> bar(0, 4); bar(2, 4); bar(4, 4)
    >>> out.getvalue().split("\\r")[-1]
    '[##########] 4/4 moves\\n'
    """
    import sys

    stream = sys.stderr if stream is None else stream

    def progress(done, total):
        filled = width * done // total if total else width
        end = "\n" if done >= total else ""
        stream.write(f"\r[{'#' * filled}{'-' * (width - filled)}] {done}/{total} moves{end}")
        stream.flush()

    return progress
