"""Chapter 7's figures (matplotlib is imported only here, inside each function).

* ``plot_memberships``: Figures 7-2 to 7-4, the membership functions;
* ``plot_surfaces``: Figures 7-6 and 7-7, the Mamdani and Sugeno response surfaces;
* ``plot_rms_history``: Figure 7-8, the RMS of consecutive runs of a closed loop;
* ``plot_comparison`` and ``plot_drawings``: a ``tmlib.speed.loop.Comparison`` as bar
  charts of time and lost steps, and as what the simulated pen drew.

Each returns a matplotlib Figure (shown by Jupyter when it is a cell's value).
"""

from __future__ import annotations

import numpy as np

from .audio import ENVELOPE_WINDOW
from .controllers import BANG_BANG_THRESHOLD
from .fuzzy import (
    MAMDANI_OUTPUT_TERMS,
    MAMDANI_OUTPUT_UNIVERSE,
    RMS_TERMS,
    RMS_UNIVERSE,
    SPEED_TERMS,
    SPEED_UNIVERSE,
    SUGENO_OUTPUTS,
    MamdaniSpeedController,
    SugenoSpeedController,
    membership,
)

__all__ = [
    "plot_memberships",
    "plot_surfaces",
    "plot_rms_history",
    "plot_comparison",
    "plot_drawings",
]


def plot_surfaces(rms_grid=None, speed_grid=None):
    """Figures 7-6 and 7-7: the Mamdani and Sugeno response surfaces, side by side.

    Returns a matplotlib Figure (shown by Jupyter when it is a cell's value).

    >>> figure = plot_surfaces()
    >>> [axes.get_title() for axes in figure.axes]
    ['Mamdani (Figure 7-6)', 'Sugeno (Figure 7-7)']
    """
    from matplotlib.figure import Figure

    rms_grid = np.linspace(0.0, 0.012, 61) if rms_grid is None else np.asarray(rms_grid, float)
    speed_grid = np.linspace(230, 245, 61) if speed_grid is None else np.asarray(speed_grid, float)
    figure = Figure(figsize=(11, 4.5), layout="constrained")
    levels, speeds = np.meshgrid(rms_grid, speed_grid, indexing="ij")
    controllers = (MamdaniSpeedController(), SugenoSpeedController())
    for index, (controller, number) in enumerate(zip(controllers, ("7-6", "7-7"), strict=True)):
        axes = figure.add_subplot(1, 2, index + 1, projection="3d")
        surface = controller.surface(rms_grid, speed_grid)
        axes.plot_surface(levels, speeds, surface, cmap="viridis", linewidth=0)
        axes.set_xlabel("audio RMS")
        axes.set_ylabel("serial speed")
        axes.set_zlabel("new serial speed")
        axes.set_title(f"{controller.name} (Figure {number})")
        axes.view_init(elev=25, azim=-130)
    return figure


def plot_memberships():
    """Figures 7-2 to 7-4: the membership functions of the inputs and of both outputs.

    >>> len(plot_memberships().axes)
    3
    """
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11, 3.2), layout="constrained")
    panels = (
        ("audio RMS (Figure 7-2)", RMS_UNIVERSE, RMS_TERMS),
        ("serial speed (Figure 7-3), from 230", (230.0, SPEED_UNIVERSE[1]), SPEED_TERMS),
        ("new serial speed (Figure 7-4)", MAMDANI_OUTPUT_UNIVERSE, MAMDANI_OUTPUT_TERMS),
    )
    for index, (title, (low, high), terms) in enumerate(panels):
        axes = figure.add_subplot(1, 3, index + 1)
        x = np.linspace(low, high, 401)
        for name, corners in terms.items():
            axes.plot(x, membership(corners, x), label=name)
        if index == 2:
            for name, value in SUGENO_OUTPUTS.items():
                axes.axvline(value, linestyle="--", color="grey")
                axes.annotate(f"Sugeno {name}", (value, 0.5), rotation=90, ha="right")
        axes.set_title(title)
        axes.set_ylim(-0.05, 1.05)
        axes.legend(loc="center left")
    return figure


def _results(results, names):
    from .loop import LoopResult  # here: the loop needs the serial client; a plot does not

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


def plot_rms_history(results, names=None, threshold=BANG_BANG_THRESHOLD):
    """Figure 7-8: the RMS of consecutive runs, oscillating about the threshold.

    ``results`` is a ``LoopResult`` or a ``Comparison`` (``names`` picks which
    controllers, one panel each). Each panel shows the running RMS of the runs
    laid end to end (grey), each run's RMS (a step, coloured), the 0.007 threshold
    (dashed), and above every run the speed it ran at.

    >>> from tmlib.speed.loop import LoopResult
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
            axes.text((start + end) / 2, 0.94 * top, f"{speed}", ha="center", va="top")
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

    >>> from tmlib.speed.loop import Comparison, LoopResult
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
    figure = Figure(figsize=(8, 3.2), layout="constrained")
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
            )
    return figure


def plot_drawings(comparison, names=None):
    """What the simulated pen drew over all runs, one panel per controller.

    Lost steps show as smeared, doubled lines: the pen draws where the motors
    are, not where the registers say.

    >>> from tmlib.speed.loop import Comparison, LoopResult
    >>> r = LoopResult("FFT", (239,), (245,), (0.0044,), (0.001,), (10.0,), (0,), (0,) * 6, (),
    ...                ink=(np.array([[8.0, 0.0], [9.0, 1.0]]),))
    >>> plot_drawings(Comparison((r,))).axes[0].get_title()
    'FFT'
    """
    from matplotlib.figure import Figure

    results = _results(comparison, names)
    # at most 8 in wide: a notebook in JupyterLab shows it at its own size (its text legible)
    figure = Figure(figsize=(min(8.0, 2.4 * len(results)), 2.6), layout="constrained")
    axes_list = figure.subplots(1, len(results), squeeze=False, sharex=True, sharey=True)[0]
    for axes, r in zip(axes_list, results, strict=True):
        for stroke in r.ink:
            axes.plot(stroke[:, 1], stroke[:, 0], color="C0", lw=0.6, alpha=0.6)
        axes.set_title(r.controller)
        axes.set_aspect("equal")
        axes.set_xlabel("y (in)")
    axes_list[0].set_ylabel("x (in)")
    return figure
