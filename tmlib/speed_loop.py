"""Chapter 7's closed loop: a job on the arm, each run's speed set from the last run's sound.

The thesis' demo (Figure 7-8, Table 7-1) draws the same picture again and again;
after every run the controller listens to what that run sounded like and picks
the ``@STEP`` speed of the next one. This module runs that loop on the simulated
Teachmover (or on any ``tmlib.Teachmover``) with any controller of ``tmlib.fuzzy``,
and measures what the thesis compares in words: the time the job takes, the
steps the motors lose, and the RMS history.

* A **job** is a fixed sequence of ``pabs`` targets (half-steps from Home, as
  ``cart_cmd`` gives them) that ends where it starts, so it can be repeated.
  ``hatch_job()``, the default, draws five lines back and forth across the
  calibration sheet (27 moves, each a straight line in joint space, as ``@STEP``
  makes them), then lifts the pen and goes back to the start.
* A **run** (``perform_run``) is one pass through the job at one speed. It
  returns the run's microphone signal, its *modelled* time (the simulator's
  clock, not the wall clock: the simulator runs with ``timescale=0``, as fast as
  the computer goes) and the half-steps each motor lost.
* The **loop** (``closed_loop``) starts at ``fuzzy.INITIAL_SPEED`` (239) and, after
  each run, asks ``controller.next_speed_from_signal(signal, speed)`` for the
  next speed. ``compare`` runs the loop for several controllers on the same job
  with the same seed and returns a ``Comparison`` (a table, and plots).

Lost steps are counted two ways. ``lost`` is every half-step a motor failed to
make (the register counted it, the motor did not move): what the shaking costs.
``drift`` is where the motors end up, true position minus registers: what is
left of the error at the end, after losses in opposite directions cancelled.

The microphone: by default the simulator's (``SimulatorMicrophone``), which
hears each move of the run. Any callable ``microphone(perform) -> signal`` will
do: ``perform()`` drives the arm through the job once and returns the
simulator's recording of each move (an empty list on a real arm); the
microphone returns the 1-D signal it heard meanwhile, at ``fs`` samples per
second. A real one starts recording, calls ``perform()``, stops and returns
its samples (``tmlib.fuzzy.record_microphone`` shows how to read a sound card).

>>> from tmlib import fuzzy
>>> result = closed_loop(fuzzy.MamdaniSpeedController(), runs=4, seed=1)
>>> result.speeds, result.next_speeds
((239, 245, 240, 245), (245, 240, 245, 240))
>>> [bool(level > fuzzy.BANG_BANG_THRESHOLD) for level in result.rms]
[False, True, False, True]
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from . import fuzzy
from .arm import MAX_SPEED
from .client import Teachmover
from .fuzzy import FS, INITIAL_SPEED, SpeedController, UncontrolledController
from .kinematics import cart_cmd
from .sim import URL as SIM_URL

__all__ = [
    "SETUP_SPEED",
    "ENVELOPE_WINDOW",
    "START_POSE",
    "HATCH_X",
    "HATCH_Y",
    "HATCH_STEP",
    "PEN_UP",
    "hatch_job",
    "check_job",
    "SimulatorMicrophone",
    "running_rms",
    "Run",
    "perform_run",
    "LoopResult",
    "closed_loop",
    "default_controllers",
    "Comparison",
    "compare",
    "plot_rms_history",
    "plot_comparison",
    "plot_drawings",
]

#: Speed of the move to the job's start before the first run (stable: no lost steps).
SETUP_SPEED = 230
#: Seconds per point of a run's RMS envelope (``running_rms``; Figure 7-8's trace).
ENVELOPE_WINDOW = 0.1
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


# --- the microphone -----------------------------------------------------------------------


class SimulatorMicrophone:
    """The simulated arm's microphone: each move's recording, end to end, times ``gain``.

    ``gain`` is the mixer's knob (Figure 7-1): 1 hears what the simulator models;
    0.5 is a microphone twice as far away. The RMS controllers were tuned at 1;
    the FFT controller's roughness does not depend on it.

    >>> SimulatorMicrophone(0.5)(lambda: [np.ones(3), np.ones(2)])
    array([0.5, 0.5, 0.5, 0.5, 0.5])
    """

    def __init__(self, gain=1.0):
        if isinstance(gain, bool) or not isinstance(gain, int | float) or not gain > 0:
            raise ValueError(f"the microphone's gain must be a number > 0, got {gain!r}")
        if not math.isfinite(gain):
            raise ValueError(f"the microphone's gain must be finite, got {gain!r}")
        self.gain = float(gain)

    def __call__(self, perform):
        recordings = perform()
        if not recordings:
            raise ValueError(
                "the simulator's microphone heard nothing: this arm has no simulator "
                "(pass a microphone that records the real arm), or the job did not move it"
            )
        return self.gain * np.concatenate(recordings)

    def __repr__(self):
        return f"SimulatorMicrophone(gain={self.gain:g})"


def running_rms(signal, window=ENVELOPE_WINDOW, fs=FS) -> np.ndarray:
    """The RMS of consecutive windows of ``window`` seconds (the last partial one dropped).

    >>> running_rms(np.r_[np.full(4, 0.003), np.full(4, -0.008), [1.0]], window=4, fs=1)
    array([0.003, 0.008])
    """
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"a microphone signal is a 1-D array, got shape {x.shape}")
    if not (window > 0 and fs > 0):
        raise ValueError(f"window and fs must be positive, got {window!r} and {fs!r}")
    n = max(1, int(round(window * fs)))
    whole = x.size // n
    return np.sqrt(np.mean(x[: whole * n].reshape(whole, n) ** 2, axis=1))


# --- one run ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Run:
    """One pass through the job: its speed, what was heard, how long it took, what was lost.

    ``seconds`` is modelled arm time (None on a real arm: then use a stopwatch);
    ``lost`` the half-steps each motor failed to make (None on a real arm).
    """

    speed: int
    signal: np.ndarray
    seconds: float | None
    lost: np.ndarray | None

    @property
    def rms(self) -> float:
        """The audio RMS of the run (``fuzzy.rms`` of its signal).

        >>> Run(239, np.array([0.003, -0.004]), 1.0, None).rms
        0.0035355339059327377
        """
        return fuzzy.rms(self.signal)


def _check_speed(speed, what="speed"):
    if isinstance(speed, bool) or not isinstance(speed, int | np.integer):
        raise TypeError(f"{what} must be a whole Teachmover speed 0..{MAX_SPEED}, got {speed!r}")
    if not 0 <= speed <= MAX_SPEED:
        raise ValueError(f"{what} must be a Teachmover speed 0..{MAX_SPEED}, got {speed}")
    return int(speed)


def perform_run(arm: Teachmover, job, speed: int, microphone=None) -> Run:
    """Drive ``arm`` through ``job`` once at ``speed``; return the ``Run``.

    On the simulator the run's time is the model clock's advance and the lost
    half-steps are, for every move, the steps counted minus the steps made.

    >>> from tmlib.kinematics import cart_cmd
    >>> with Teachmover("teachmover://sim?timescale=0&seed=0") as arm:
    ...     run = perform_run(arm, [cart_cmd([9, 0, 1, -90, 0, 0])], 245)
    >>> run.speed, round(run.seconds, 2), run.signal.size, bool(run.lost.sum() > 0)
    (245, 1.53, 16493, True)
    """
    targets = check_job(job)
    speed = _check_speed(speed)
    microphone = SimulatorMicrophone() if microphone is None else microphone
    if not callable(microphone):
        raise TypeError(f"microphone must be a callable microphone(perform), got {microphone!r}")
    sim = arm.simulator
    lost = np.zeros(6, dtype=np.int64) if sim is not None else None
    recordings = []
    moved = []

    def perform():
        if moved:
            raise RuntimeError("a microphone must call perform() exactly once per run")
        moved.append(True)
        for target in targets:
            if sim is None:
                arm.pabs(target, speed=speed)
                continue
            counted, made = arm.steps, sim.true_steps
            arm.pabs(target, speed=speed)
            lost[:] += np.abs(arm.steps - counted) - np.abs(sim.true_steps - made)
            recordings.append(sim.last_audio)
        return list(recordings)

    t0 = sim.model_time if sim is not None else None
    signal = np.asarray(microphone(perform), dtype=float)
    if not moved:
        raise RuntimeError("the microphone never called perform(): the arm did not run the job")
    seconds = None if sim is None else sim.model_time - t0
    if signal.ndim != 1 or signal.size < 2:
        raise ValueError(
            f"the microphone must return a 1-D signal of at least 2 samples, got {signal.shape}"
        )
    return Run(speed, signal, seconds, lost)


# --- the loop -----------------------------------------------------------------------------


@dataclass(frozen=True)
class LoopResult:
    """What ``closed_loop`` measured, run by run (tuples, one entry per run).

    ``speeds[i]`` is run i's speed and ``next_speeds[i]`` the speed the
    controller chose after hearing it (so ``speeds[i + 1] == next_speeds[i]``);
    ``rms`` the runs' audio RMS and ``features`` what the controller looked at
    (the RMS, or the FFT controller's roughness); ``seconds`` modelled time;
    ``lost`` half-steps lost; ``drift`` the true motor positions minus the
    registers at the end (six numbers); ``envelopes`` each run's ``running_rms``;
    ``ink`` the simulated pen's strokes. The timing and step fields are None on
    a real arm.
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
        """Modelled time of the whole job, all runs."""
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


def _initial_speed(controller, initial_speed):
    if initial_speed is not None:
        return _check_speed(initial_speed, "initial_speed")
    if isinstance(controller, UncontrolledController):
        return controller.speed  # no controller: every run at its one speed, the first too
    return INITIAL_SPEED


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

    The first run goes at ``initial_speed`` (default ``fuzzy.INITIAL_SPEED``, or
    an ``UncontrolledController``'s own speed). With no ``arm`` a simulated
    Teachmover is opened (``timescale=0``, lost steps on, seeded with ``seed``)
    at Cal Pt-- and closed afterwards; an ``arm`` you pass is used as it is.
    Before the first run the arm moves to the job's last target at
    ``SETUP_SPEED``, so that every run starts at the same place; that move is
    not counted.

    >>> from tmlib.kinematics import cart_cmd
    >>> job = [cart_cmd([9, -2, 0, -90, 0, 0]), cart_cmd([9, 2, 0, -90, 0, 0])]
    >>> result = closed_loop(fuzzy.UncontrolledController(245), runs=3, job=job)
    >>> result.speeds, result.total_lost > 0, round(result.total_seconds, 2)
    ((245, 245, 245), True, 6.07)
    """
    if not isinstance(controller, SpeedController):
        raise TypeError(f"controller must be one of tmlib.fuzzy's controllers, got {controller!r}")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs must be a whole number >= 1, got {runs!r}")
    targets = hatch_job() if job is None else check_job(job)
    speed = _initial_speed(controller, initial_speed)
    if arm is None:
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
            raise TypeError(f"seed must be a whole number, got {seed!r}")
        port = f"{SIM_URL}?timescale=0&seed={int(seed)}&lost_steps=1&pose={START_POSE}"
        with Teachmover(port.replace(" ", "+"), pose=START_POSE) as sim_arm:
            return _loop(controller, runs, targets, sim_arm, microphone, speed, fs, seed)
    return _loop(controller, runs, targets, arm, microphone, speed, fs, None)


def _loop(controller, runs, targets, arm, microphone, speed, fs, seed):
    if not np.array_equal(arm.steps, targets[-1]):
        arm.pabs(targets[-1], speed=SETUP_SPEED)
    sim = arm.simulator
    strokes_before = len(sim.ink) if sim is not None else 0
    speeds, after, levels, features, seconds, lost, envelopes = [], [], [], [], [], [], []
    for _ in range(runs):
        run = perform_run(arm, targets, speed, microphone)
        feature = controller.feature(run.signal, fs)
        chosen = controller.next_speed(feature, speed)
        speeds.append(speed)
        after.append(chosen)
        levels.append(run.rms)
        features.append(float(feature))
        seconds.append(run.seconds)
        lost.append(None if run.lost is None else int(run.lost.sum()))
        envelopes.append(running_rms(run.signal, fs=fs))
        speed = chosen
    on_sim = sim is not None
    drift = tuple(int(d) for d in sim.true_steps - arm.steps) if on_sim else None
    return LoopResult(
        controller=controller.name,
        speeds=tuple(speeds),
        next_speeds=tuple(after),
        rms=tuple(levels),
        features=tuple(features),
        seconds=tuple(seconds) if on_sim else None,
        lost=tuple(lost) if on_sim else None,
        drift=drift,
        envelopes=tuple(envelopes),
        ink=tuple(sim.ink[strokes_before:]) if on_sim else (),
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
        UncontrolledController(fuzzy.BANG_BANG_SLOW, name="uncontrolled slow"),
        UncontrolledController(fuzzy.BANG_BANG_FAST, name="uncontrolled fast"),
        fuzzy.BangBangController(),
        fuzzy.GraduatedController(),
        fuzzy.MamdaniSpeedController(),
        fuzzy.SugenoSpeedController(),
        fuzzy.SpectralSpeedController(),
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
    >>> both = compare([fuzzy.BangBangController(), fuzzy.UncontrolledController(239)],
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


# --- plots (matplotlib is imported only here) ---------------------------------------------


def _results(results, names):
    if isinstance(results, LoopResult):
        results = [results]
    results = list(results)
    if names is not None:
        by_name = {r.controller: r for r in results}
        missing = [n for n in names if n not in by_name]
        if missing:
            raise KeyError(f"no results for {missing}; there are {list(by_name)}")
        results = [by_name[n] for n in names]
    if not results:
        raise ValueError("nothing to plot: no loop results")
    return results


def plot_rms_history(results, names=None, threshold=fuzzy.BANG_BANG_THRESHOLD):
    """Figure 7-8: the RMS of consecutive runs, oscillating about the threshold.

    ``results`` is a ``LoopResult`` or a ``Comparison`` (``names`` picks which
    controllers, one panel each). Each panel shows the running RMS of the runs
    laid end to end (grey), each run's RMS (a step, coloured), the 0.007 threshold
    (dashed), and above every run the speed it ran at.

    >>> r = LoopResult("Sugeno", (239, 245), (245, 240), (0.0044, 0.0078), (0.0044, 0.0078),
    ...                (1.0, 1.0), (0, 160), (0,) * 6, (np.full(10, 0.0044), np.full(10, 0.0078)))
    >>> figure = plot_rms_history(r)
    >>> figure.axes[0].get_title()
    'Sugeno: consecutive runs about the RMS threshold (cf. Figure 7-8)'
    """
    from matplotlib.figure import Figure

    results = _results(results, names)
    figure = Figure(figsize=(8, 1.0 + 1.7 * len(results)), layout="constrained")
    axes_list = figure.subplots(len(results), 1, sharex=True, squeeze=False)[:, 0]
    peak = max(float(np.max(e, initial=0.0)) for r in results for e in r.envelopes)
    top = max(0.012, 1.15 * peak)
    for axes, r in zip(axes_list, results, strict=True):
        start = 0.0
        for i, (envelope, level, speed) in enumerate(
            zip(r.envelopes, r.rms, r.speeds, strict=True)
        ):
            t = start + ENVELOPE_WINDOW * (np.arange(envelope.size) + 0.5)
            end = start + ENVELOPE_WINDOW * envelope.size
            axes.plot(t, envelope, color="0.7", lw=0.8)
            colour = "C3" if level > threshold else "C0"
            axes.hlines(level, start, end, color=colour, lw=2.5)
            axes.text((start + end) / 2, 0.94 * top, f"{speed}", ha="center", va="top", fontsize=8)
            if i:
                axes.axvline(start, color="0.85", lw=0.8)
            start = end
        axes.axhline(threshold, color="k", ls="--", lw=1)
        axes.set_ylim(0, top)
        axes.set_xlim(0, start)
        axes.set_ylabel("audio RMS")
        axes.set_title(f"{r.controller}: consecutive runs about the RMS threshold (cf. Figure 7-8)")
    axes_list[-1].set_xlabel("modelled time (s), runs end to end; above each run, its speed")
    return figure


def plot_comparison(comparison):
    """Bar charts of a ``Comparison``: total modelled time and lost half-steps per controller.

    >>> r = LoopResult("bang-bang", (239, 245), (245, 239), (0.0044, 0.008), (0.0044, 0.008),
    ...                (10.5, 9.3), (0, 160), (0,) * 6, ())
    >>> [a.get_title() for a in plot_comparison(Comparison((r,))).axes]
    ['time for the job (modelled s)', 'half-steps lost']
    """
    from matplotlib.figure import Figure

    results = _results(comparison, None)
    if any(r.total_seconds is None for r in results):
        raise ValueError("plot_comparison needs results from the simulator (times and lost steps)")
    names = [r.controller for r in results]
    figure = Figure(figsize=(9, 3.2), layout="constrained")
    time_axes, lost_axes = figure.subplots(1, 2, sharey=True)
    y = np.arange(len(results))
    colours = [f"C{i}" for i in range(len(results))]
    time_axes.barh(y, [r.total_seconds for r in results], color=colours)
    lost_axes.barh(y, [r.total_lost for r in results], color=colours)
    time_axes.set_yticks(y, names)
    time_axes.invert_yaxis()
    low = min(r.total_seconds for r in results)
    time_axes.set_xlim(0.95 * low, 1.01 * max(r.total_seconds for r in results))
    time_axes.set_title("time for the job (modelled s)")
    lost_axes.set_title("half-steps lost")
    for axes, values, fmt in (
        (time_axes, [r.total_seconds for r in results], "{:.1f}"),
        (lost_axes, [r.total_lost for r in results], "{:d}"),
    ):
        for yi, value in zip(y, values, strict=True):
            axes.annotate(
                fmt.format(value),
                (value, yi),
                xytext=(3, 0),
                textcoords="offset points",
                va="center",
                fontsize=8,
            )
    return figure


def plot_drawings(comparison, names=None):
    """What the simulated pen drew over all runs, one panel per controller.

    Lost steps show as smeared, doubled lines: the pen draws where the motors
    are, not where the registers say.

    >>> r = LoopResult("FFT", (239,), (245,), (0.0044,), (0.001,), (10.0,), (0,), (0,) * 6, (),
    ...                ink=(np.array([[8.0, 0.0], [9.0, 1.0]]),))
    >>> plot_drawings(Comparison((r,))).axes[0].get_title()
    'FFT'
    """
    from matplotlib.figure import Figure

    results = _results(comparison, names)
    figure = Figure(figsize=(2.4 * len(results), 2.6), layout="constrained")
    axes_list = figure.subplots(1, len(results), squeeze=False, sharex=True, sharey=True)[0]
    for axes, r in zip(axes_list, results, strict=True):
        for stroke in r.ink:
            axes.plot(stroke[:, 1], stroke[:, 0], color="C0", lw=0.6, alpha=0.6)
        axes.set_title(r.controller)
        axes.set_aspect("equal")
        axes.set_xlabel("y (in)")
    axes_list[0].set_ylabel("x (in)")
    return figure
