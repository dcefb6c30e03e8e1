"""The widgets: ``SketchPad`` (draw, and the arm draws it) and ``TeachPendant`` (Figure 5-1).

Both are ipywidgets boxes around the plain logic of ``tmlib.widgets.sketch``
and ``tmlib.widgets.pendant``: every button and canvas event calls one of
their functions, and whatever goes wrong is shown in the widget's message line
(``last_message``), never left in a log the student does not see. So a
notebook can drive them from code as well as by hand::

    pad.handle_event({"type": "down", "x": 100, "y": 200})   # what the canvas sends
    pad.draw_stroke([(100, 200), (180, 240)])                # a whole stroke's events
    pad.load_shape("house"); pad.draw_it(wait=True)
    pendant.press("B+"); pendant.model.readout()

Stable hooks for browser tests: every button carries a class ``tm-<name>``
(``tm-undo``, ``tm-clear``, ``tm-draw``, ``tm-resume``, ``tm-stop``, ``tm-jog-B-plus``,
``tm-jog-B-minus``, ... ``tm-speed``, ``tm-grip``, ``tm-free``), the message
line ``tm-message``, the readout ``tm-readout``, and the canvas
``data-tm="sketch-canvas"``.

For a keyboard and a screen reader: every button is a real ``<button>`` with an
``aria-label`` (the words on it; the pendant's "−" and "+" keys say their joint,
"B minus, base"), named in the browser by the kernel's one ``AccessibleNames``;
the message line is a polite live region; focus shows as a blue ring; the
sheet draws from the keyboard too (``tmlib.widgets.canvas.KEYBOARD_HELP``).
"""

from __future__ import annotations

import html
import threading
import weakref

import ipywidgets as w
import numpy as np

from .. import arm as _arm
from ..drawing import LETTER, MENU, SHAPES, place
from ..drawing.registry import running_job
from ..errors import ArmBusy
from .a11y import ROOT_CLASS, accessible_names
from .canvas import SketchCanvas
from .jobs import JobRunner
from .pendant import JOG_KEYS, JOG_MEANING, PendantModel, stop_arm
from .sketch import FOLLOW_CLEARANCE, SketchModel, follow_stroke, route_event

__all__ = ["SketchPad", "TeachPendant", "readout_table", "sheet_view"]

_BLANK = "(pick a picture)"


def _button(label, name, tooltip="", style=""):
    b = w.Button(description=label, tooltip=tooltip or label, button_style=style)
    b.add_class(f"tm-{name}")
    b.layout.width = "auto"
    b.layout.flex = "0 0 auto"  # a narrow row wraps the buttons, it never cuts their labels
    return b


def _names() -> dict:
    """Every button's accessible name, by its class: the words on it, and for the
    pendant's "\u2212" and "+" keys (which alone say nothing to a screen reader) the
    joint they move. One table for the pad and the pendant: the page gets it once.

    >>> _names()["tm-draw"], _names()["tm-jog-B-minus"]
    ('draw it', 'B minus, base')
    """
    words = ["undo", "clear", "draw it", "resume", "STOP", "SPEED", "GRIP", "FREE"]
    names = {f"tm-{w.split()[0].lower()}": w for w in words}
    for key in JOG_KEYS:
        joint = JOG_MEANING[key].split(":")[0]
        names[f"tm-jog-{key}-minus"] = f"{key} minus, {joint}"
        names[f"tm-jog-{key}-plus"] = f"{key} plus, {joint}"
    return names


def _row(children):
    """A row of widgets that wraps onto more lines when the notebook is narrow."""
    return w.HBox(children, layout=w.Layout(flex_flow="row wrap", align_items="flex-start"))


def plural(n: int, word: str) -> str:
    """``n`` and ``word``, in the plural unless ``n`` is 1.

    >>> plural(1, "stroke"), plural(0, "stroke"), plural(3, "move")
    ('1 stroke', '0 strokes', '3 moves')
    """
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _message_html(text, error):
    color = "#b00020" if error else "#333"
    return f'<span style="color:{color}">{html.escape(text)}</span>'


class _Messages:
    """The message line every widget here has."""

    def _setup_message(self):
        self.message = w.HTML()
        self.message.add_class("tm-message")
        self.last_message = ""

    def say(self, text: str, error: bool = False) -> str:
        """Show ``text`` in the widget's message line (red for an error); returns it."""
        self.last_message = text
        self.message.value = _message_html(text, error)
        return text

    def _safely(self, action, *args):
        """Run a handler: an unexpected error is shown, not lost in the kernel's log."""
        try:
            return action(*args)
        except Exception as e:  # the widget's edge: show it to the student
            self.say(f"{type(e).__name__}: {e}", error=True)
            return None


def _window_widgets(view):
    """The view's notebook windows, laid out to sit beside the widget's controls."""
    windows = [win for win in getattr(view, "windows", []) if isinstance(win, w.Widget)]
    for win in windows:
        if hasattr(win, "beside"):
            win.beside()
    return windows


# The pendants showing each arm, so that whatever moves an arm (a pad's drawing job,
# its STOP) updates their readouts too, not only their own keys.
_PENDANTS = weakref.WeakSet()


def _arm_moved(arm) -> None:
    for pendant in list(_PENDANTS):
        if pendant.model.arm is arm:
            pendant._safely(pendant._update)


_BUSY = "the arm is busy with a drawing job: wait, or press STOP"


# The pad's 3D view is narrow (beside a sheet-sized canvas): look at the middle of
# the arm's reach from farther back than meshcat's default, so the arm fits at Home.
_PAD_CAMERA = {"target": (8.0, 0.0, 3.0), "camera": (24.0, -22.0, 16.0)}


def sheet_view(sheet, *, height: int, target, camera):
    """A 3D view of the arm over ``sheet`` (a ``tmlib.drawing`` sheet), looking from
    ``camera`` at ``target`` (inches): the view the sketch pad and the kiosk draw in."""
    from ..viz import ArmView, NotebookWindow

    view = ArmView(NotebookWindow(height=height), sheet=False)
    view.show_sheet(
        center=(sheet.x_near + sheet.depth / 2, sheet.y_center), size=(sheet.depth, sheet.width)
    )
    view.look_at(target=target, camera=camera)
    return view


class SketchPad(w.VBox, _Messages):
    """Draw on the calibration sheet with the mouse; the 3D arm follows each stroke,
    and "draw it" sends the sketch to ``arm`` as a drawing job.

    ``arm`` is a Teachmover client (None: no "draw it"); ``view`` an ``ArmView``
    (None: a new one in the widget, a ``NotebookWindow``); ``width`` the pad's
    size in pixels (the sheet's 11 in across). ``follow`` animates the arm
    along every new stroke at ``fps``. ``speed`` (one SP), ``controller`` (a
    speed controller of ``tmlib.speed``, stroke by stroke), ``use_approach``
    and ``plan_options`` go to the drawing job and ``plan_drawing``.

    Kernel-side state a notebook can read: ``model.strokes`` (pad pixels),
    ``model.sheet_strokes()`` (inches), ``view.pose`` (the joint angles the
    view shows), ``last_frames`` (the registers of the last stroke followed),
    ``runner`` (the last job), ``last_message``.

    >>> from tmlib.viz import ArmView
    >>> pad = SketchPad(view=ArmView())
    >>> for e in [{"type": "down", "x": 275, "y": 275}, {"type": "move", "x": 325, "y": 275},
    ...           {"type": "up"}]:
    ...     pad.handle_event(e)
    >>> pad.model.strokes, pad.last_message
    ([[(275.0, 275.0), (325.0, 275.0)]], 'stroke 1: 2 points, 1.00 in long')
    >>> pad.view.tool_point().round(2) + 0     # the pen lifted above the stroke's end
    array([ 5. , -1. ,  0.5])
    """

    def __init__(
        self,
        arm=None,
        view=None,
        *,
        width: int = 550,
        sheet=LETTER,
        follow: bool = True,
        fps: float = 30.0,
        speed=None,
        controller=None,
        use_approach: bool = False,
        plan_options=None,
    ):
        self.model = SketchModel(width, sheet=sheet)
        if view is None:
            view = sheet_view(sheet, height=self.model.height, **_PAD_CAMERA)
        self.view = view
        self.arm = arm
        self.follow, self.fps = bool(follow), fps
        self._job_options = dict(
            speed=speed, controller=controller, use_approach=use_approach, plan_options=plan_options
        )
        self.runner = None
        self._busy_lock = threading.RLock()  # draw_it and its job's thread
        self.last_frames = None
        mark = self.model.to_pixels([_arm.CAL_PT[:2]])[0].tolist()
        self.canvas = SketchCanvas(
            handler=self.handle_event,
            width=self.model.width,
            height=self.model.height,
            ppi=self.model.ppi,
            mark=mark,
            origin=[sheet.x_near, sheet.y_center + sheet.width / 2],
        )
        self.menu = w.Dropdown(options=[_BLANK, *MENU], value=_BLANK, description="picture")
        self.menu.add_class("tm-menu")
        self.menu.observe(self._menu_changed, names="value")
        self.undo_button = _button("undo", "undo", "take back the last stroke")
        self.clear_button = _button("clear", "clear", "a blank sheet")
        self.draw_button = _button("draw it", "draw", "send the sketch to the arm", "success")
        self.resume_button = _button("resume", "resume", "carry on after a STOP")
        self.stop_button = _button("STOP", "stop", "stop the arm", "danger")
        self.undo_button.on_click(lambda _b: self._safely(self.undo))
        self.clear_button.on_click(lambda _b: self._safely(self.clear))
        self.draw_button.on_click(lambda _b: self._safely(self.draw_it))
        self.resume_button.on_click(lambda _b: self._safely(self.resume))
        self.stop_button.on_click(lambda _b: self._safely(self.stop))
        self.progress = w.IntProgress(value=0, min=0, max=1, description="moves")
        self.progress.add_class("tm-progress")
        self._setup_message()
        tools = _row(
            [
                self.menu,
                self.undo_button,
                self.clear_button,
                self.draw_button,
                self.resume_button,
                self.stop_button,
            ]
        )
        self.names = accessible_names(_names())
        super().__init__(
            [
                tools,
                _row([self.canvas, *_window_widgets(view)]),
                self.progress,
                self.message,
                self.names,
            ]
        )
        self.add_class(ROOT_CLASS)
        self.say("draw on the sheet: the base is below its bottom edge")

    # --- strokes ---------------------------------------------------------------------

    def handle_event(self, event: dict) -> None:
        """Route one canvas event (see ``route_event``); a finished stroke is shown
        and followed by the arm. Errors go to the message line."""
        try:
            stroke = route_event(self.model, event)
        except ValueError as e:
            self.say(str(e), error=True)
            return
        if event.get("type") in ("undo", "clear"):
            self._forget_stopped_job()
            self._strokes_changed()
        elif stroke is not None:
            self._safely(self._new_stroke, stroke)

    def draw_stroke(self, points) -> None:
        """Draw a stroke through ``points`` (pad pixels) as the mouse would: the same
        pointer events the canvas sends, so a notebook can stand in for the mouse.

        >>> from tmlib.viz import ArmView
        >>> pad = SketchPad(view=ArmView())
        >>> pad.draw_stroke([(100, 100), (101, 100), (150, 100)])   # 1 px: thinned out
        >>> pad.model.strokes
        [[(100.0, 100.0), (150.0, 100.0)]]
        """
        points = [tuple(p) for p in points]
        if not points:
            raise ValueError("a stroke needs at least one point")
        (x, y), rest = points[0], points[1:]
        self.handle_event({"type": "down", "x": x, "y": y})
        for x, y in rest:
            self.handle_event({"type": "move", "x": x, "y": y})
        self.handle_event({"type": "up"})

    def _new_stroke(self, stroke):
        self._sync()
        inches = self.model.to_sheet(stroke)
        length = float(np.linalg.norm(np.diff(inches, axis=0), axis=1).sum())
        n = len(self.model.strokes)
        text = f"stroke {n}: {len(stroke)} points, {length:.2f} in long"
        if len(stroke) == 1:
            text = f"stroke {n}: a dot"
        if not self.follow:
            self.say(text)
            return
        if self._drawing():
            self.say(f"{text} (the arm is drawing: the view follows the job)")
            return
        from ..kinematics import Unreachable

        try:
            self.last_frames = follow_stroke(self.view, inches, fps=self.fps)
        except Unreachable as e:
            self.say(f"{text}, but the arm cannot draw it: {e}", error=True)
            return
        self.say(text)

    def _sync(self):
        self.canvas.strokes = [[list(p) for p in s] for s in self.model.strokes]

    def _forget_stopped_job(self):
        """The sketch changed: a job the last STOP ended is no longer this sketch's, so
        "resume" must not draw it."""
        if self.runner is not None and not self.runner.running:
            self.runner = None
            self.resume_button.disabled = False

    def _drawing(self) -> bool:
        """Is a job of this pad drawing? Its thread then owns the view."""
        return self.runner is not None and self.runner.running

    def _strokes_changed(self):
        """The strokes changed other than by a new one: the canvas and the view's ink."""
        self._sync()
        if self._drawing():
            return
        self.view.clear_ink()
        rows = []
        for s in self.model.strokes:
            if len(s) > 1:
                rows += [*self.model.to_sheet(s), (np.nan, np.nan)]
        if rows:
            self.view.add_ink(np.array(rows[:-1]))

    def undo(self) -> None:
        """Take back the last stroke.

        >>> from tmlib.viz import ArmView
        >>> pad = SketchPad(view=ArmView(), follow=False)
        >>> pad.draw_stroke([(10, 10), (50, 10)]); pad.undo(); pad.last_message
        'undone: 0 strokes left'
        """
        if not self.model.strokes and self.model.current is None:
            self.say("nothing to undo")
            return
        self.handle_event({"type": "undo"})
        self.say(f"undone: {plural(len(self.model.strokes), 'stroke')} left")

    def clear(self) -> None:
        """A blank sheet (the pad and the view's ink).

        >>> from tmlib.viz import ArmView
        >>> pad = SketchPad(view=ArmView())
        >>> pad.load_shape("fish"); pad.clear(); pad.model.strokes
        []
        """
        self.handle_event({"type": "clear"})
        self.menu.value = _BLANK  # so picking the same picture again loads it
        self.say("cleared")

    def load_strokes(self, strokes, units: str = "px") -> None:
        """Put ``strokes`` on the pad (pad pixels, or sheet inches with ``units="in"``),
        as a saved sketch; the view shows their ink and the pen above their start."""
        self.model.load_strokes(strokes, units=units)
        self._strokes_changed()
        if not self._drawing():
            first = self.model.to_sheet(self.model.strokes[0][:1])[0]
            self.view.show_cart([*first, FOLLOW_CLEARANCE, -90, 0, 0])
        self._forget_stopped_job()
        self.say(f"{plural(len(self.model.strokes), 'stroke')} loaded")

    def load_shape(self, name: str, size=None, center=None) -> None:
        """Load a picture of the menu (``tmlib.drawing.MENU``) onto the pad, placed by
        ``place`` (default size and centre), and show it on the 3D view.

        >>> from tmlib.viz import ArmView
        >>> pad = SketchPad(view=ArmView())
        >>> pad.load_shape("house"); pad.last_message, len(pad.model.strokes)
        ('house: 3 strokes', 3)
        """
        if name not in SHAPES:
            raise ValueError(f"no picture {name!r}: the menu is {', '.join(MENU)}")
        self.load_strokes(place(SHAPES[name], center, size, sheet=self.model.sheet), units="in")
        self.say(f"{name}: {plural(len(self.model.strokes), 'stroke')}")

    def _menu_changed(self, change):
        if change["new"] != _BLANK:
            self._safely(self.load_shape, change["new"])

    # --- the arm ---------------------------------------------------------------------

    def draw_it(self, wait: bool = False):
        """Plan the sketch and draw it on the arm in a background thread; returns the
        ``JobRunner`` (or None if there is nothing to do). ``wait`` blocks until done.

        >>> from tmlib import Teachmover
        >>> from tmlib.viz import ArmView
        >>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--", pose="Cal Pt--") as arm:
        ...     pad = SketchPad(arm, ArmView())
        ...     pad.load_shape("square", size=2)
        ...     runner = pad.draw_it(wait=True)
        ...     runner.summary().split(",")[0], pad.progress.value
        ('done: 16 moves', 16)
        """
        if self.arm is None:
            self.say("no arm to draw on: make the pad with SketchPad(arm=Teachmover(...))", True)
            return None
        if running_job(self.arm) is not None:
            self.say(_BUSY, True)
            return None
        try:
            strokes = self.model.sheet_strokes()
        except ValueError as e:
            self.say(str(e), error=True)
            return None
        runner = JobRunner(
            self.arm,
            strokes,
            viewer=self.view,
            progress=self._progress,
            on_done=self._job_done,
            **self._job_options,
        )
        # The job first (its first move goes to the view at once), then the widgets'
        # updates: on a busy machine each message on the way delays the ones after it.
        with self._busy_lock:
            try:
                runner.start()
            except ArmBusy:  # another job claimed the arm since the check above
                self.say(_BUSY, True)
                return None
            self.runner = runner
            if runner.running:  # else it has ended already, and said so
                self._busy(True)
                self.progress.value, self.progress.max = 0, 1
                self.say("planning...")
        if wait:
            self.runner.wait()
        return self.runner

    def _busy(self, busy: bool) -> None:
        """While a job runs, "draw it" and "resume" are off, their tooltips saying why."""
        for button, tip in (
            (self.draw_button, "send the sketch to the arm"),
            (self.resume_button, "carry on after a STOP"),
        ):
            button.disabled = busy
            button.tooltip = _BUSY if busy else tip

    def _progress(self, done, total):
        with self._busy_lock:  # after draw_it has set the bar to 0
            self.progress.max = max(int(total), 1)
            self.progress.value = int(done)
            self.say(f"drawing: {done} of {plural(total, 'move')}")
        _arm_moved(self.arm)

    def _job_done(self, runner):
        with self._busy_lock:  # never before draw_it has shown the job as started
            self._busy(False)
            self.say(runner.summary(), error=runner.state == "failed")
        _arm_moved(self.arm)

    def resume(self, wait: bool = False):
        """Carry on with the job the last STOP ended; returns its ``JobRunner`` (or None)."""
        runner = self.runner
        if runner is None or runner.state != "stopped" or runner.report is None:
            self.say("nothing to resume: press draw it", error=True)
            return None
        if running_job(self.arm) is not None:
            self.say(_BUSY, True)
            return None
        self.say("resuming...")
        self._busy(True)
        try:
            runner.resume()
        except Exception:
            self._busy(False)
            raise
        if wait:
            runner.wait()
        return runner

    def stop(self) -> str:
        """STOP: end the drawing job and the move in progress."""
        if self.arm is None:
            return self.say("STOP: no arm")
        text = stop_arm(self.arm)
        if self.runner is not None and not self.runner.running:
            text = self.runner.summary()  # how our job ended says more
        _arm_moved(self.arm)
        return self.say(text)


class TeachPendant(w.VBox, _Messages):
    """The hand-held Teach Control of Figure 5-1 as buttons, on the Teachmover ``arm``.

    Six joint keys with "-" and "+" (B S E P R G, see ``tmlib.widgets.pendant``
    for what each moves), SPEED, GRIP, FREE and STOP, and a live readout of
    ``arm.cart_disp()`` under them. ``view`` (an ``ArmView``) is posed after
    every action and shown beside the keys if it is in a notebook window.
    ``press(label)`` presses a key from code; ``buttons`` maps labels to buttons.

    >>> from tmlib.client import Teachmover
    >>> with Teachmover("teachmover://sim?timescale=0") as arm:
    ...     pendant = TeachPendant(arm)
    ...     pendant.press("B+")
    ...     '<td data-tm="readout-y">1.559</td>' in pendant.readout.value
    'B+: moved [98, 0, 0, 0, 0, 0] half-steps'
    True
    """

    def __init__(self, arm, view=None, *, degrees=5.0, inches=0.25, free_at="Cal Pt"):
        self.model = PendantModel(arm, degrees=degrees, inches=inches, view=view)
        self.free_at = free_at
        self.buttons = {}
        rows = []
        for key in JOG_KEYS:
            minus = _button("\u2212", f"jog-{key}-minus", f"{key}-: {JOG_MEANING[key]}")
            plus = _button("+", f"jog-{key}-plus", f"{key}+: {JOG_MEANING[key]}")
            for b in (minus, plus):
                b.layout.width = "2.8em"
            self.buttons[f"{key}-"], self.buttons[f"{key}+"] = minus, plus
            name = JOG_MEANING[key].split(":")[0]
            label = w.HTML(
                f'<div style="text-align:center;line-height:1.1"><b>{key}</b><br>'
                f'<small style="color:#666">{name}</small></div>',
                layout=w.Layout(width="4.5em"),
            )
            rows.append(w.HBox([minus, label, plus], layout=w.Layout(flex="0 0 auto")))
        functions = [
            ("SPEED", "speed", "the next speed: slow, medium, fast", ""),
            ("GRIP", "grip", "close on the block or pen and squeeze it", "info"),
            (
                "FREE",
                "free",
                f"motors off (the arm falls!), then set by hand at {free_at}",
                "warning",
            ),
            ("STOP", "stop", "stop the arm", "danger"),
        ]
        column = []
        for label, name, tip, style in functions:
            self.buttons[label] = b = _button(label, name, tip, style)
            b.layout.width = "6.5em"
            column.append(b)
        self.buttons["STOP"].layout.height = "4.5em"
        for label, b in self.buttons.items():
            b.on_click(lambda _b, label=label: self.press(label))
        title = w.HTML("<b>Teach Control</b> <small>(thesis Figure 5-1)</small>")
        self.readout = w.HTML()
        self.readout.add_class("tm-readout")
        self._setup_message()
        keys = w.VBox(
            [title, w.HBox([w.VBox(rows), w.VBox(column)]), self.readout],
            layout=w.Layout(flex="0 0 auto"),
        )
        self.names = accessible_names(_names())
        super().__init__([_row([keys, *_window_widgets(view)]), self.message, self.names])
        self.add_class(ROOT_CLASS)
        _PENDANTS.add(self)
        self._update()
        self.say("ready: each press moves one joint")

    def press(self, label: str) -> str:
        """Press a key by its label: "B+", "B-", ... "G-", "SPEED", "GRIP", "FREE", "STOP".

        Returns the message shown; the readout is updated after every key.

        >>> from tmlib.client import Teachmover
        >>> with Teachmover("teachmover://sim?timescale=0") as arm:
        ...     pendant = TeachPendant(arm)
        ...     pendant.press("G+"), arm.registers
        ...     print(pendant.press("Q+"))
        ('G+: moved [0, 0, 0, 0, 0, 93] half-steps', (0, 0, 0, 0, 0, 93))
        no key 'Q+': the keys are B-, B+, S-, S+, E-, E+, P-, P+, R-, R+, G-, G+, SPEED,
        GRIP, FREE, STOP
        """
        model = self.model
        actions = {"SPEED": model.speed_key, "GRIP": model.grip, "STOP": model.stop}
        actions["FREE"] = lambda: model.free(self.free_at)
        if label in actions:
            action = actions[label]
        elif len(label) == 2 and label[0] in JOG_KEYS and label[1] in "+-":
            key, sign = label[0], 1 if label[1] == "+" else -1

            def action():
                return model.jog(key, sign)
        else:
            names = ", ".join(self.buttons)
            return self.say(f"no key {label!r}: the keys are {names}", error=True)
        text = self._safely(action)
        if text is not None:
            self.say(text, error=model.failed)
        self._safely(self._update)
        return self.last_message

    def _update(self):
        """The readout after a key: ``arm.cart_disp()`` in the table."""
        self.readout.value = readout_table(self.model.readout(), self.model.speed)


_READOUT_UNITS = {"x": "in", "y": "in", "z": "in", "pitch": "deg", "roll": "deg", "grip": "in"}


def readout_table(values: dict, speed: int) -> str:
    """The pendant's readout: ``cart_disp`` by name as an HTML table, each value in a
    cell ``data-tm="readout-<name>"`` (for browser tests).

    >>> cells = readout_table({"x": 5, "y": 0, "z": 0, "pitch": -90, "roll": 0, "grip": 0}, 240)
    >>> '<td data-tm="readout-pitch">-90.0</td>' in cells
    True
    """
    head = "".join(f"<th>{n} ({u})</th>" for n, u in _READOUT_UNITS.items()) + "<th>SP</th>"
    cells = "".join(
        f'<td data-tm="readout-{n}">{values[n]:.{1 if u == "deg" else 3}f}</td>'
        for n, u in _READOUT_UNITS.items()
    )
    cells += f'<td data-tm="readout-sp">{speed}</td>'
    style = "font-family:monospace;text-align:right;border-spacing:0.8em 0"
    return f'<table style="{style}"><tr>{head}</tr><tr>{cells}</tr></table>'
