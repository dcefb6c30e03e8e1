"""``tmlib draw`` (also ``python -m tmlib draw``): draw a picture with the Teachmover.

::

    tmlib draw house --port sim --html house.html     # the simulated arm; an animated 3D page
    tmlib draw palm.txt --size 100 --units mm          # a points file (tmlib.drawing format)
    tmlib draw heart --port /dev/ttyUSB0 --pose "Cal Pt"   # a real arm, reset at Cal Pt

``draw`` places the picture on the calibration sheet, plans it
(``tmlib.drawing.plan_drawing``), runs it as a ``DrawingJob`` and prints the
time taken and, on the simulator, the worst distance of the ink from the
picture. ``--port sim`` (the default) is the simulated arm at ``timescale=0``:
it runs as fast as the computer goes, and the time printed is the arm's
*modelled* time, what the real arm would take. Lost steps are on, as on the
real arm: they appear above SP 240 (try ``--speed 245``, then ``--speed fuzzy``).

``--html`` writes the job as one self-contained HTML page: the arm, the sheet
and the animation of every move, inking as it goes (``tmlib.viz``); the same
seed gives the same bytes.

Exit status: 0 when the picture was drawn, 1 with a one-line message when it
could not be (an unknown picture, an unreadable points file, a placement off
the sheet or out of reach, a port that cannot be opened, the arm's errors:
every ``tmlib.errors.TmlibError``), 2 for a usage error, 130 after Ctrl-C.

``main`` takes the arguments after ``draw``; ``tmlib`` itself (``tmlib.__main__``)
picks the subcommand.

>>> _parser().parse_args(["house"]).pose
'Cal Pt--'
"""

from __future__ import annotations

import argparse
import math
import sys
import urllib.parse
from pathlib import Path

from .. import arm as _arm
from ..errors import TmlibError

PROG = "tmlib draw"  #: the command's name in its messages
SIM_PORT = "sim"  #: the ``--port`` that means the simulated arm
HTML_FPS = 30  #: frames a second of the HTML animation
#: Frames between two moves' registers (joint moves drawn as curves), at least and at most;
#: within these the animation lasts about as long as the arm took.
HTML_BETWEEN = (2, 12)
_POSES = {"home": "Home", "calpt": "Cal Pt", "calpt--": "Cal Pt--"}
_SHEETS = ("letter", "a4", "none")


class UserError(TmlibError):
    """Something the user can fix: printed as one line, exit status 1 (as every
    ``TmlibError`` is)."""


def _pose(text):
    key = "".join(text.lower().replace("_", " ").split())  # "Cal Pt--" -> "calpt--"
    minus = "--" if key.endswith("--") else ""
    key = key.removesuffix(minus).replace("-", "") + minus  # "cal-pt" too
    try:
        return _POSES[key]
    except KeyError:
        raise argparse.ArgumentTypeError(
            f"unknown pose {text!r}: choose Home, 'Cal Pt' or 'Cal Pt--' (Figure 6-16)"
        ) from None


def _speed(text):
    if text.lower() in ("fuzzy", "mamdani"):
        return "fuzzy"
    try:
        sp = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"speed must be a whole SP 0..{_arm.MAX_SPEED} or 'fuzzy', got {text!r}"
        ) from None
    if not 0 <= sp <= _arm.MAX_SPEED:
        raise argparse.ArgumentTypeError(f"speed must be 0..{_arm.MAX_SPEED}, got {sp}")
    return sp


def _positive(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _parser(prog: str = PROG) -> argparse.ArgumentParser:
    from ..client import DEFAULT_SPEED
    from . import DEFAULT_TOLERANCE, MENU

    d = argparse.ArgumentParser(
        prog=prog,
        description="Place a picture on the calibration sheet, plan it and draw it with the "
        "Microbot Teachmover, simulated or real; print the time taken and (on the simulator) "
        "the worst ink deviation.",
    )
    d.add_argument(
        "picture",
        metavar="SHAPE_OR_FILE",
        help=f"one of {', '.join(MENU)}, or a "
        "points file (one 'x, y' a line; a blank line lifts the pen)",
    )
    d.add_argument(
        "--port",
        default=SIM_PORT,
        help="'sim' (the default: the simulated arm), "
        "a serial device such as /dev/ttyUSB0 or COM3, or a pyserial URL",
    )
    d.add_argument("--html", metavar="PATH", help="write the animated 3D view to this HTML file")
    d.add_argument("--size", type=_positive, help="the picture's larger side (default 4 in)")
    d.add_argument(
        "--center",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        help="where its centre goes, in the arm's frame (default 7.5 0 in)",
    )
    d.add_argument(
        "--units",
        choices=("in", "mm"),
        default="in",
        help="units of --size, --center and --tolerance (default in)",
    )
    d.add_argument(
        "--rotation",
        type=float,
        default=0.0,
        help="degrees counterclockwise, seen from above (default 0)",
    )
    d.add_argument(
        "--tolerance",
        type=_positive,
        help=f"how far the pen may stray from the lines (default {DEFAULT_TOLERANCE} in)",
    )
    d.add_argument(
        "--sheet",
        choices=_SHEETS,
        default="letter",
        help="the sheet the picture must land on (default letter; none: anywhere)",
    )
    d.add_argument(
        "--speed",
        type=_speed,
        default=DEFAULT_SPEED,
        help=f"SP 0..{_arm.MAX_SPEED} (default {DEFAULT_SPEED}), or 'fuzzy': the "
        "Mamdani controller of Chapter 7 sets it stroke by stroke (simulator only)",
    )
    d.add_argument(
        "--pose",
        type=_pose,
        default="Cal Pt--",
        help="where the arm was when it was reset: Home, 'Cal Pt' or 'Cal Pt--' "
        "(default; Figure 6-16)",
    )
    d.add_argument(
        "--approach",
        action="store_true",
        help="find the paper with the touch-sensor pen before each stroke",
    )
    d.add_argument("--seed", type=int, default=0, help="the simulator's random seed (default 0)")
    return d


def _shape_name(text):
    return " ".join(text.lower().replace("-", " ").replace("_", " ").split())


def _looks_like_a_path(text):
    return any(c in text for c in "/\\") or Path(text).suffix != ""


def _picture(text):
    """(name, strokes) of a shape name or a points file.

    >>> _picture("Palm-Tree")[0]
    'palm tree'
    >>> try:
    ...     _picture("hous")
    ... except UserError as e:
    ...     print(str(e).split("(")[0])
    unknown picture 'hous': did you mean 'house'?
    """
    import difflib

    from . import MENU, SHAPES, read_points

    name = _shape_name(text)
    if name in SHAPES:
        return name, SHAPES[name]
    path = Path(text)
    if not path.exists():
        if _looks_like_a_path(text):
            raise UserError(f"no such file: {text} (a points file: one 'x, y' a line)")
        close = difflib.get_close_matches(name, list(SHAPES), n=1, cutoff=0.6)
        guess = f"did you mean {close[0]!r}? " if close else ""
        raise UserError(
            f"unknown picture {text!r}: {guess}(the shapes: {', '.join(MENU)}; or a points file)"
        )
    try:
        return path.stem, read_points(path)
    except (OSError, UnicodeDecodeError) as e:
        raise UserError(f"cannot read the points file {text}: {e}") from None
    except TmlibError as e:
        raise UserError(f"the points file {text}: {e}") from None


def _open_arm(port, pose, seed):
    from ..client import SIM_URL, Teachmover

    if port == SIM_PORT:
        port = f"{SIM_URL}?{urllib.parse.urlencode({'timescale': 0, 'seed': seed, 'pose': pose})}"
    elif port.startswith(SIM_URL):  # a simulator URL of the user's: it stands at --pose too
        query = urllib.parse.parse_qs(urllib.parse.urlsplit(port).query)
        if "pose" not in query:
            port += ("&" if "?" in port else "?") + urllib.parse.urlencode({"pose": pose})
    elif "://" not in port and not Path(port).exists() and not port.upper().startswith("COM"):
        raise UserError(f"cannot open {port}: no such port ({_ports_found()})")
    return Teachmover(port, pose=pose)


def _ports_found():
    """The serial ports this computer has, and the simulated arm, in a few words."""
    from serial.tools import list_ports

    found = sorted(p.device for p in list_ports.comports())
    here = f"the serial ports here: {', '.join(found)}" if found else "no serial ports here"
    return f"{here}; --port {SIM_PORT} draws on the simulated arm"


def _draw(args) -> int:
    from . import (
        A4,
        LETTER,
        DrawingJob,
        bounding_box,
        place,
        plan_drawing,
        text_progress,
        to_inches,
    )

    name, strokes = _picture(args.picture)
    sheet = {"letter": LETTER, "a4": A4, "none": None}[args.sheet]
    try:
        placed = place(
            strokes,
            center=args.center,
            size=args.size,
            units=args.units,
            rotation=args.rotation,
            sheet=sheet,
        )
        options = {"start": args.pose}
        if args.tolerance is not None:
            options["tolerance"] = float(to_inches(args.tolerance, args.units))
        plan = plan_drawing(placed, **options)
    except TmlibError as e:  # off the sheet, out of reach
        raise UserError(f"cannot draw {name} there: {e}") from None
    counts = ", ".join(f"{n} {k}" for k, n in plan.counts().items())
    per_inch = 1 / float(to_inches(1, args.units))
    x0, y0, x1, y1 = (v * per_inch for v in bounding_box(plan.strokes))
    n, u = len(plan.strokes), args.units
    print(
        f"picture: {name}, {n} stroke{'s' * (n != 1)}, {x1 - x0:.3g} x {y1 - y0:.3g} {u} "
        f"(x by y) centred at ({(x0 + x1) / 2:.3g}, {(y0 + y1) / 2:.3g}) {u}"
    )
    print(f"plan: {len(plan)} moves ({counts}), within {plan.deviation:.4f} in of the lines")
    if args.html:  # before the job, so a bad path fails before the arm moves
        try:
            Path(args.html).parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UserError(f"cannot write {args.html}: {e}") from None
    arm = _open_arm(args.port, args.pose, args.seed)  # a TmlibError if it cannot be opened
    with arm:
        speed, controller = args.speed, None
        if speed == "fuzzy":
            from ..speed import MamdaniSpeedController

            speed, controller = None, MamdaniSpeedController()
        where = arm.port_name
        from ..client import SIM_URL

        if args.port == SIM_PORT or args.port.startswith(SIM_URL):  # the port we were given
            where = f"the simulated arm ({f'seed {args.seed}' if args.port == SIM_PORT else where})"
        how_fast = "set stroke by stroke by the fuzzy controller" if controller else args.speed
        print(f"arm: {where}, reset at {args.pose}, speed {how_fast}")
        path = []  # the registers after every move, for the animation
        bar = text_progress(sys.stderr) if sys.stderr.isatty() else None

        def progress(done, total):
            path.append(arm.steps)
            if bar is not None:
                bar(done, total)

        job = DrawingJob(
            arm,
            plan,
            speed=speed,
            controller=controller,
            use_approach=args.approach,
            progress=progress,
        )
        try:
            report = job.run()
        except KeyboardInterrupt:
            print(f"\ninterrupted after {job.done} of {job.total} moves", file=sys.stderr)
            return 130
    _print_report(report, arm.clock, args.units)
    if args.html:
        _write_html(args.html, path, name, report.seconds)
        print(f"HTML written: {args.html}")
    if report.stopped:  # the Teach Control's STOP key
        raise UserError(f"the STOP key stopped the job after {report.done} of {report.total} moves")
    return 0


def _print_report(report, clock, units):
    from . import MM_PER_INCH

    def length(inches):
        return f"{inches * MM_PER_INCH:.3f} mm" if units == "mm" else f"{inches:.4f} in"

    how = clock.name  # "modelled arm time" on the simulator, "wall clock" on a real arm
    if clock.timescale == 0:
        how += ": the simulator ran as fast as it could"
    state = "stopped after" if report.stopped else "drew"
    print(
        f"{state} {report.done} of {report.total} moves; time taken: {report.seconds:.1f} s ({how})"
    )
    if report.ink_deviation is None:  # the arm keeps no record of its ink
        print("worst ink deviation: not measured (a real arm; look at the paper)")
    elif math.isnan(report.ink_deviation):
        print("worst ink deviation: no ink on the paper (lost steps? try a lower --speed)")
    else:
        verdict = "within" if report.ink_deviation <= report.within else "over"
        print(
            f"worst ink deviation: {length(report.ink_deviation)}, {verdict} the bound "
            f"{length(report.within)} (tolerance + resolution); "
            f"{report.ink_coverage:.0%} of the picture drawn"
        )
    if len(set(report.speeds)) > 1:
        print(f"speed of each stroke: {', '.join(map(str, report.speeds))}")
    if report.lost_steps is not None and report.lost_steps.any():
        print(f"lost steps (true - registers): {report.lost_steps.tolist()}")


def _write_html(target, path, name, seconds):
    import numpy as np

    from ..viz import ArmView, RecordingWindow

    view = ArmView(RecordingWindow())
    steps = np.array(path, dtype=float)
    view.show_steps(steps[0])
    low, high = HTML_BETWEEN
    between = round(seconds * HTML_FPS / max(1, len(steps) - 1)) - 1
    view.animate_steps(steps, fps=HTML_FPS, between=min(max(between, low), high))
    try:
        view.window.to_html(target, title=f"Teachmover: {name}")
    except OSError as e:
        raise UserError(f"cannot write {target}: {e}") from None


def main(argv=None, prog: str = PROG) -> int:
    """Run ``tmlib draw`` on ``argv``, the arguments after ``draw`` (default
    ``sys.argv[1:]``); returns the exit status (see the module docstring).

    Every error of the library (a ``TmlibError``) is caught here, once, and
    printed as one line.

    >>> main(["house", "--speed", "300"])
    Traceback (most recent call last):
    ...
    SystemExit: 2
    """
    parser = _parser(prog)
    args, extra = parser.parse_known_args(argv)
    if extra:
        from . import SHAPES

        words = [args.picture, *[e for e in extra if not e.startswith("-")]]
        whole = _shape_name(" ".join(words))
        if whole in SHAPES:  # a name of several words, not quoted
            parser.error(
                f"unrecognized arguments: {' '.join(extra)}; a name of several words "
                f'goes in quotes: {prog} "{whole}"'
            )
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return _draw(args)
    except TmlibError as e:
        message = " ".join(str(e).split())  # one line, whatever the library wrapped
        print(f"{prog}: error: {message}", file=sys.stderr)
        return 1
