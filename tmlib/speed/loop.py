"""Chapter 7's closed loop: run the moves, hand the audio to a microphone, ask for the next speed.

The thesis' demo (Figure 7-8, Table 7-1) draws the same picture again and again;
after every run the controller listens to what that run sounded like and picks
the ``@STEP`` speed of the next one. This module runs that loop on the simulated
Teachmover (or on any ``tmlib.Teachmover``) with any controller of ``tmlib.speed``,
and measures what the thesis compares in words: the time the job takes, the
steps the motors lose, and the RMS history.

* **One run** (``run_listen_adjust``) is the routine everything here, and
  ``tmlib.drawing.DrawingJob``'s stroke-by-stroke speed, goes through: the
  run's moves are sent while a microphone listens; on the simulator the run's
  *modelled* time (the simulator's clock, not the wall clock: the simulator
  runs with ``timescale=0``, as fast as the computer goes) and the half-steps
  each motor lost are measured; a controller, if one is given, hears the
  signal and names the next run's speed. It returns a ``Run``.
* A **job** is a fixed sequence of ``pabs`` targets (half-steps from Home, as
  ``cart_cmd`` gives them) that ends where it starts, so it can be repeated.
  ``hatch_job()``, the default, draws five lines back and forth across the
  calibration sheet (27 moves, each a straight line in joint space, as ``@STEP``
  makes them), then lifts the pen and goes back to the start. ``perform_run``
  is one pass through a job at one speed.
* The **loop** (``closed_loop``) starts at the controller's ``initial_speed``
  (``INITIAL_SPEED``, 239) and runs the job again and again, each run at the
  speed the controller chose after the last. ``compare`` runs the loop for
  several controllers on the same job with the same seed and returns a
  ``Comparison`` (a table; ``tmlib.speed.plots`` draws it).

Lost steps are counted two ways. ``lost`` is every half-step a motor failed to
make (the register counted it, the motor did not move): what the shaking costs.
``drift`` is where the motors end up, true position minus registers: what is
left of the error at the end, after losses in opposite directions cancelled.

The microphone: by default the simulator's (``SimulatorMicrophone``), which
hears each move of the run. Any callable ``microphone(perform) -> signal`` will
do: ``perform()`` drives the arm through the run once and returns the
simulator's recording of each move (an empty list on a real arm); the
microphone returns the 1-D signal it heard meanwhile, at ``fs`` samples per
second. A real one starts recording, calls ``perform()``, stops and returns
its samples (``tmlib.speed.record_microphone`` shows how to read a sound card).

>>> from tmlib.speed import BANG_BANG_THRESHOLD, MamdaniSpeedController
>>> result = closed_loop(MamdaniSpeedController(), runs=4, seed=1)
>>> result.speeds, result.next_speeds
((239, 245, 240, 245), (245, 240, 245, 240))
>>> [bool(level > BANG_BANG_THRESHOLD) for level in result.rms]
[False, True, False, True]
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..client import Teachmover
from ..errors import BadType
from ..kinematics import cart_cmd
from ..sim import URL as SIM_URL
from .audio import FS, SimulatorMicrophone, rms, running_rms
from .controllers import (
    BANG_BANG_FAST,
    BANG_BANG_SLOW,
    BangBangController,
    GraduatedController,
    SpeedController,
    UncontrolledController,
)
from .fuzzy import MamdaniSpeedController, SpectralSpeedController, SugenoSpeedController

__all__ = [
    "SETUP_SPEED",
    "START_POSE",
    "HATCH_X",
    "HATCH_Y",
    "HATCH_STEP",
    "PEN_UP",
    "hatch_job",
    "check_job",
    "Run",
    "run_listen_adjust",
    "perform_run",
    "LoopResult",
    "closed_loop",
    "default_controllers",
    "Comparison",
    "compare",
]

#: Speed of the move to the job's start before the first run (stable: no lost steps).
SETUP_SPEED = 230
#: Where the simulated arm stands at power-on: where a drawing starts and ends (Figure 6-16).
START_POSE = "Cal Pt--"


# --- the job ------------------------------------------------------------------------------


#: The default job's pen-down lines on the sheet: x (inches) of each line, y from -Y to +Y.
HATCH_X, HATCH_Y = (6.0, 7.0, 8.0, 9.0, 10.0), 3.0
#: Inches between the points a hatch line is drawn through (joint moves bow between them).
HATCH_STEP = 1.5
#: Height of the pen above the paper between runs (inches).
PEN_UP = 1.0


@functools.cache
def _hatch():
    y = np.arange(-HATCH_Y, HATCH_Y + HATCH_STEP / 2, HATCH_STEP)
    points = []
    for i, x in enumerate(HATCH_X):
        points += [(x, v) for v in (y if i % 2 == 0 else y[::-1])]
    (x0, y0), (x1, y1) = points[0], points[-1]
    poses = [(x, v, 0.0) for x, v in points]  # pen down from the first point to the last
    poses += [(x1, y1, PEN_UP), (x0, y0, PEN_UP)]  # lift, and back over the start
    targets = np.array([cart_cmd([x, v, z, -90.0, 0.0, 0.0]) for x, v, z in poses])
    targets.setflags(write=False)
    return targets


def hatch_job() -> np.ndarray:
    """The default job: five pen-down lines back and forth across the sheet, as
    ``pabs`` targets (half-steps from Home, one row per move).

    From 1 in above (6, -3), down to the paper, along x = 6, 7, 8, 9, 10 in (y from
    -3 to 3 and back, a point every 1.5 in), up, and back over the start: every
    run begins and ends at the same place. Pen straight down, hand closed.

    >>> job = hatch_job()
    >>> job.shape
    (27, 6)
    >>> bool((job[-1] == cart_cmd([6, -3, 1, -90, 0, 0])).all())
    True
    """
    return _hatch()


def check_job(job) -> np.ndarray:
    """The job as an ``(moves, 6)`` integer array of targets, or a clear error.

    A ``tmlib.drawing.Plan`` is taken at its ``registers``.

    >>> check_job([[0, -1191, 1176, 384, 384, 1176]]).shape
    (1, 6)
    >>> check_job([[1, 2, 3]])
    Traceback (most recent call last):
    ...
    ValueError: a job is a sequence of pabs targets, six half-steps each; got shape (1, 3)
    """
    job = getattr(job, "registers", job)
    try:
        targets = np.asarray(job, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(
            f"a job is a sequence of pabs targets (six numbers each), not {job!r}"
        ) from None
    if targets.ndim != 2 or targets.shape[1] != 6 or targets.shape[0] == 0:
        raise ValueError(
            f"a job is a sequence of pabs targets, six half-steps each; got shape {targets.shape}"
        )
    if not np.all(np.isfinite(targets)) or np.any(targets != np.round(targets)):
        raise ValueError("a job's targets must be whole half-steps")
    return targets.astype(np.int64)


# --- one run ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Run:
    """One run: its speed, what was heard, how long it took, what was lost, what comes next.

    ``seconds`` is the arm's time (``arm.clock``: modelled on the simulator, the
    wall clock on a real arm); ``lost`` the half-steps each motor failed to make
    (None on an arm without ``motors`` to tell, a real one);
    ``feature`` what the controller heard in ``signal`` (its ``feature``: the RMS,
    or the roughness) and ``next_speed`` the speed it chose for the next run
    (both None when the run had no controller).
    """

    speed: int
    signal: np.ndarray
    seconds: float | None
    lost: np.ndarray | None
    feature: float | None = None
    next_speed: int | None = None

    @property
    def rms(self) -> float:
        """The audio RMS of the run (``tmlib.speed.rms`` of its signal).

        >>> Run(239, np.array([0.003, -0.004]), 1.0, None).rms
        0.0035355339059327377
        """
        return rms(self.signal)


_DONE = object()  # what the iterator of a run's moves gives when the moves are over


def run_listen_adjust(
    arm: Teachmover,
    moves: Iterable,
    speed: int,
    controller: SpeedController | None = None,
    microphone: Callable | None = None,
    *,
    fs: float = FS,
) -> Run:
    """The one run of Chapter 7: send the moves while the microphone listens, then
    ask the controller for the next speed.

    ``moves`` sends the run's moves at ``speed``, one move per step of its
    iterator (a generator that calls ``arm.pabs`` and yields, say). The
    ``microphone`` (default ``SimulatorMicrophone()``) is called with
    ``perform``, which goes through the moves and returns ``arm.microphone``'s
    recording of each (an empty list on a real arm, which has none); it must
    call it exactly once and return a 1-D signal of at least 2 samples at
    ``fs``. The run's time is the advance of ``arm.clock`` (model time on the
    simulator), and where ``arm.motors`` tells the true positions, the lost
    half-steps are, for every move, the steps counted minus the steps made.
    With a ``controller``, the ``Run`` has the run's ``feature`` and the
    controller's ``next_speed``. ``closed_loop`` runs its job through this,
    and ``tmlib.drawing.DrawingJob`` each stroke of a picture.

    >>> from tmlib.speed import BangBangController
    >>> with Teachmover("teachmover://sim?timescale=0&seed=0") as arm:
    ...     target = cart_cmd([9, 0, 1, -90, 0, 0])
    ...     moves = (arm.pabs(target, speed=245) for _ in range(1))
    ...     run = run_listen_adjust(arm, moves, 245, BangBangController())
    >>> run.speed, bool(run.feature > 0.007), run.next_speed  # loud at 245: slow down
    (245, True, 239)
    """
    speed = _checks.speed(speed)
    microphone = SimulatorMicrophone() if microphone is None else microphone
    if not callable(microphone):
        raise BadType(f"microphone must be a callable microphone(perform), got {microphone!r}")
    if controller is not None and not isinstance(controller, SpeedController):
        raise BadType(f"controller must be one of tmlib.speed's controllers, got {controller!r}")
    motors, ears = arm.motors, arm.microphone  # a real arm has neither: Absent, false
    lost = np.zeros(6, dtype=np.int64) if motors else None
    recordings = []
    moved = []

    def perform():
        if moved:
            raise RuntimeError("a microphone must call perform() exactly once per run")
        moved.append(True)
        each = iter(moves)
        while True:
            if motors:
                counted, made = arm.steps, motors.true_steps
            if next(each, _DONE) is _DONE:
                break
            if motors:
                lost[:] += np.abs(arm.steps - counted) - np.abs(motors.true_steps - made)
            if ears:
                recordings.append(ears.last_recording())
        return list(recordings)

    t0 = arm.clock.now()
    signal = np.asarray(microphone(perform), dtype=float)
    if not moved:
        raise RuntimeError("the microphone never called perform(): the arm did not run the job")
    seconds = arm.clock.now() - t0
    if signal.ndim != 1 or signal.size < 2:
        raise ValueError(
            f"the microphone must return a 1-D signal of at least 2 samples, got {signal.shape}"
        )
    if controller is None:
        return Run(speed, signal, seconds, lost)
    feature = controller.feature(signal, fs)
    chosen = controller.next_speed(feature, speed)
    return Run(speed, signal, seconds, lost, float(feature), chosen)


def _pabs_each(arm, targets, speed):
    for target in targets:
        arm.pabs(target, speed=speed, fresh=False)  # no @READ between the timed moves
        yield


def perform_run(arm: Teachmover, job, speed: int, microphone=None) -> Run:
    """Drive ``arm`` through ``job`` once at ``speed``; return the ``Run``
    (``run_listen_adjust`` with no controller).

    >>> from tmlib.kinematics import cart_cmd
    >>> with Teachmover("teachmover://sim?timescale=0&seed=0") as arm:
    ...     run = perform_run(arm, [cart_cmd([9, 0, 1, -90, 0, 0])], 245)
    >>> run.speed, round(run.seconds, 2), run.signal.size, bool(run.lost.sum() > 0)
    (245, 1.53, 16493, True)
    """
    targets = check_job(job)
    speed = _checks.speed(speed)
    return run_listen_adjust(arm, _pabs_each(arm, targets, speed), speed, microphone=microphone)


# --- the loop -----------------------------------------------------------------------------


@dataclass(frozen=True)
class LoopResult:
    """What ``closed_loop`` measured, run by run (tuples, one entry per run).

    ``speeds[i]`` is run i's speed and ``next_speeds[i]`` the speed the
    controller chose after hearing it (so ``speeds[i + 1] == next_speeds[i]``);
    ``rms`` the runs' audio RMS and ``features`` what the controller looked at
    (the RMS, or the FFT controller's roughness); ``seconds`` the arm's time
    (``arm.clock``); ``lost`` half-steps lost; ``drift`` the true motor
    positions minus the registers at the end (six numbers); ``envelopes`` each
    run's ``running_rms``; ``ink`` the pen's strokes (``arm.ink``). ``lost`` and
    ``drift`` are None, and ``ink`` empty, on a real arm (no ``motors``, no
    ``ink`` to read).
    """

    controller: str
    speeds: tuple[int, ...]
    next_speeds: tuple[int, ...]
    rms: tuple[float, ...]
    features: tuple[float, ...]
    seconds: tuple[float, ...] | None
    lost: tuple[int, ...] | None
    drift: tuple[int, ...] | None
    envelopes: tuple[np.ndarray, ...]
    ink: tuple[np.ndarray, ...] = ()
    seed: int | None = None

    @property
    def runs(self) -> int:
        """How many runs."""
        return len(self.speeds)

    @property
    def total_seconds(self) -> float | None:
        """The arm's time of the whole job, all runs."""
        return None if self.seconds is None else float(sum(self.seconds))

    @property
    def total_lost(self) -> int | None:
        """Half-steps lost over all runs, all motors."""
        return None if self.lost is None else int(sum(self.lost))

    @property
    def total_drift(self) -> int | None:
        """Half-steps the motors are off at the end, summed over the motors (absolute)."""
        return None if self.drift is None else int(np.abs(self.drift).sum())

    def table(self) -> str:
        """Table 7-1's layout: run, its RMS, and the speed it results in.

        >>> r = LoopResult("Sugeno", (239, 245), (245, 240), (0.0044, 0.0078), (0.0044, 0.0078),
        ...                (10.0, 9.0), (0, 160), (0,) * 6, ())
        >>> print(r.table())
        Sugeno: run, RMS, resulting serial speed
        Init       –   239
           1  0.0044   245
           2  0.0078   240
        """
        lines = [f"{self.controller}: run, RMS, resulting serial speed"]
        lines.append(f"{'Init':4} {'–':>7} {self.speeds[0]:5d}")
        for i, (level, after) in enumerate(zip(self.rms, self.next_speeds, strict=True)):
            lines.append(f"{i + 1:4d} {level:7.4f} {after:5d}")
        return "\n".join(lines)


def closed_loop(
    controller: SpeedController,
    runs: int = 8,
    *,
    job=None,
    seed: int = 0,
    arm: Teachmover | None = None,
    microphone: Callable | None = None,
    initial_speed: int | None = None,
    fs: float = FS,
) -> LoopResult:
    """Run ``job`` ``runs`` times, each run's speed chosen from the previous run's sound.

    The first run goes at ``initial_speed`` (default the controller's own
    ``initial_speed``: ``INITIAL_SPEED``, or an ``UncontrolledController``'s one
    speed). Each run is a ``run_listen_adjust``. With no ``arm`` a simulated
    Teachmover is opened (``timescale=0``, lost steps on, seeded with ``seed``)
    at Cal Pt-- and closed afterwards; an ``arm`` you pass is used as it is.
    Before the first run the arm moves to the job's last target at
    ``SETUP_SPEED``, so that every run starts at the same place; that move is
    not counted.

    >>> from tmlib.kinematics import cart_cmd
    >>> job = [cart_cmd([9, -2, 0, -90, 0, 0]), cart_cmd([9, 2, 0, -90, 0, 0])]
    >>> result = closed_loop(UncontrolledController(245), runs=3, job=job)
    >>> result.speeds, result.total_lost > 0, round(result.total_seconds, 2)
    ((245, 245, 245), True, 6.07)
    """
    if not isinstance(controller, SpeedController):
        raise BadType(f"controller must be one of tmlib.speed's controllers, got {controller!r}")
    runs = _checks.integer(runs, "runs", 1, what="a whole number >= 1")
    targets = hatch_job() if job is None else check_job(job)
    if initial_speed is None:
        speed = controller.initial_speed
    else:
        speed = _checks.speed(initial_speed, "initial_speed")
    if arm is None:
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise TypeError(f"seed must be a whole number, got {seed!r}")
        port = f"{SIM_URL}?timescale=0&seed={int(seed)}&lost_steps=1&pose={START_POSE}"
        with Teachmover(port.replace(" ", "+")) as sim_arm:  # the URL says where it stands
            return _loop(controller, runs, targets, sim_arm, microphone, speed, fs, seed)
    return _loop(controller, runs, targets, arm, microphone, speed, fs, None)


def _loop(controller, runs, targets, arm, microphone, speed, fs, seed):
    if not np.array_equal(arm.steps, targets[-1]):
        arm.pabs(targets[-1], speed=SETUP_SPEED)
    paper, motors = arm.ink, arm.motors  # Absent (false) on a real arm
    strokes_before = len(paper.strokes) if paper else 0
    speeds, after, levels, features, seconds, lost, envelopes = [], [], [], [], [], [], []
    for _ in range(runs):
        moves = _pabs_each(arm, targets, speed)
        run = run_listen_adjust(arm, moves, speed, controller, microphone, fs=fs)
        chosen = run.next_speed
        speeds.append(speed)
        after.append(chosen)
        levels.append(run.rms)
        features.append(run.feature)
        seconds.append(run.seconds)
        lost.append(None if run.lost is None else int(run.lost.sum()))
        envelopes.append(running_rms(run.signal, fs=fs))
        speed = chosen
    drift = tuple(int(d) for d in motors.true_steps - arm.steps) if motors else None
    return LoopResult(
        controller=controller.name,
        speeds=tuple(speeds),
        next_speeds=tuple(after),
        rms=tuple(levels),
        features=tuple(features),
        seconds=tuple(seconds),
        lost=tuple(lost) if motors else None,
        drift=drift,
        envelopes=tuple(envelopes),
        ink=tuple(paper.strokes[strokes_before:]) if paper else (),
        seed=seed,
    )


# --- comparing controllers ----------------------------------------------------------------


def default_controllers() -> list[SpeedController]:
    """The seven of the comparison: uncontrolled slow and fast, bang-bang, graduated,
    Mamdani, Sugeno and FFT.

    "Slow" is 239, the bang-bang controller's stable speed; "fast" is 245, the top.

    >>> [c.name for c in default_controllers()]  # doctest: +NORMALIZE_WHITESPACE
    ['uncontrolled slow', 'uncontrolled fast', 'bang-bang', 'graduated', 'Mamdani', 'Sugeno',
     'FFT']
    """
    return [
        UncontrolledController(BANG_BANG_SLOW, name="uncontrolled slow"),
        UncontrolledController(BANG_BANG_FAST, name="uncontrolled fast"),
        BangBangController(),
        GraduatedController(),
        MamdaniSpeedController(),
        SugenoSpeedController(),
        SpectralSpeedController(),
    ]


@dataclass(frozen=True)
class Comparison:
    """Loop results of several controllers on the same job and seed; index by name.

    >>> r = LoopResult("bang-bang", (239, 245), (245, 239), (0.0044, 0.008), (0.0044, 0.008),
    ...                (10.5, 9.3), (0, 160), (1, 0, 0, 0, 0, -2), ())
    >>> Comparison((r,), seed=0)["bang-bang"].total_lost
    160
    """

    results: tuple[LoopResult, ...]
    seed: int | None = None

    def __iter__(self):
        return iter(self.results)

    def __len__(self):
        return len(self.results)

    def __getitem__(self, key):
        if isinstance(key, int):
            return self.results[key]
        for result in self.results:
            if result.controller == key:
                return result
        raise KeyError(f"no controller named {key!r}; there are {self.names}")

    @property
    def names(self) -> list[str]:
        """The controllers' names, in order."""
        return [r.controller for r in self.results]

    def table(self) -> str:
        """Time, lost steps, drift and speeds of each controller, as a text table.

        >>> r = LoopResult("bang-bang", (239, 245), (245, 239), (0.0044, 0.008), (0.0044, 0.008),
        ...                (10.5, 9.3), (0, 160), (1, 0, 0, 0, 0, -2), ())
        >>> print(Comparison((r,)).table())
        controller          time (s)  lost  drift  mean RMS  speeds
        bang-bang               19.8   160      3   0.00620  239 245
        """
        lines = [
            f"{'controller':18} {'time (s)':>9} {'lost':>5} {'drift':>6} {'mean RMS':>9}  speeds"
        ]
        for r in self.results:
            time = "—" if r.total_seconds is None else f"{r.total_seconds:.1f}"
            lost = "—" if r.total_lost is None else str(r.total_lost)
            drift = "—" if r.total_drift is None else str(r.total_drift)
            speeds = " ".join(str(s) for s in r.speeds)
            lines.append(
                f"{r.controller:18} {time:>9} {lost:>5} {drift:>6} {np.mean(r.rms):9.5f}  {speeds}"
            )
        return "\n".join(lines)


def compare(
    controllers: Sequence[SpeedController] | None = None,
    runs: int = 8,
    *,
    job=None,
    seed: int = 0,
    microphone: Callable | None = None,
) -> Comparison:
    """``closed_loop`` for each controller on the same job, each on a fresh simulated
    arm with the same ``seed`` (default controllers: ``default_controllers()``).

    >>> from tmlib.kinematics import cart_cmd
    >>> job = [cart_cmd([9, -2, 0, -90, 0, 0]), cart_cmd([9, 2, 0, -90, 0, 0])]
    >>> both = compare([BangBangController(), UncontrolledController(239)],
    ...                runs=3, job=job)
    >>> [r.speeds for r in both]
    [(239, 245, 239), (239, 239, 239)]
    """
    controllers = default_controllers() if controllers is None else list(controllers)
    if not controllers:
        raise ValueError("compare needs at least one controller")
    names = [c.name for c in controllers]
    if len(set(names)) != len(names):
        raise ValueError(
            f"the controllers' names must differ (a table is indexed by them): {names}"
        )
    targets = hatch_job() if job is None else check_job(job)
    results = tuple(
        closed_loop(c, runs, job=targets, seed=seed, microphone=microphone) for c in controllers
    )
    return Comparison(results, seed=seed)
