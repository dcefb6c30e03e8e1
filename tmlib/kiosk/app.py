"""The kiosk page: big picture buttons, a sketch area, DRAW and STOP, the 3D arm drawing.

``Kiosk(arm)`` is one ipywidgets box made of the course's own widgets: the
sketch pad's canvas (``tmlib.widgets.SketchCanvas``, with its logic
``SketchModel`` and ``route_event``), the 3D view (``tmlib.viz.ArmView`` in a
``NotebookWindow``) and drawing jobs (``tmlib.widgets.JobRunner``), with
buttons and a status line of its own (``KioskButtons``, ``KioskStatus``) that
are real ``<button>`` elements named by their words. Every handler catches
what goes wrong: the visitor reads one short sentence (``turns.SENTENCES``),
the operator's terminal gets the details (the ``tmlib.kiosk`` logger).

Stable hooks for browser tests: each button has ``data-tm`` set to its name
(``circle`` ... ``palm tree``, ``DRAW``, ``STOP``, ``CLEAR``), the status line
``data-tm="kiosk-message"`` and the queue ``data-tm="kiosk-queue"``.

>>> from tmlib import Teachmover
>>> from tmlib.viz import ArmView
>>> with Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--", pose="Cal Pt--") as arm:
...     kiosk = Kiosk(arm, view=ArmView())
...     kiosk.press("house")
...     kiosk.press("DRAW")
...     kiosk.wait(timeout=60), kiosk.message
'The house! Now press DRAW.'
'Drawing the house…'
(True, 'All done! Pick another picture.')
"""

from __future__ import annotations

import logging
import threading

import anywidget
import ipywidgets as w
import traitlets

from ..drawing import LETTER, SHAPES, check_reachable, place
from ..errors import BadValue
from ..viz.js import STYLE_ONCE
from ..widgets import JobRunner, SketchCanvas, SketchModel, route_event, stop_arm
from ..widgets.ui import sheet_view
from .pictures import PICTURES, outline_svg
from .turns import SENTENCES, Choice, Turns, for_a_child

__all__ = ["Kiosk", "KioskButtons", "KioskStatus", "ACTIONS"]

log = logging.getLogger("tmlib.kiosk")

#: The action buttons, by name: what each says on the page.
ACTIONS = {"DRAW": "DRAW", "STOP": "STOP", "CLEAR": "CLEAR"}

# The page is the kiosk: the notebook's margins go, the widgets fill the screen.
KIOSK_CSS = r"""
html, body { margin: 0; background: #fffdf7; }
body, .jp-Notebook, .jp-Cell, .jp-OutputArea-output { padding: 0 !important; }
.jp-OutputPrompt, .jp-InputPrompt { display: none !important; }
.tm-kiosk { font-family: system-ui, sans-serif; color: #1a1a1a; padding: 12px 16px;
  box-sizing: border-box; min-height: 100vh; gap: 10px; }
.tm-kiosk-title { font-size: 30px; font-weight: 700; margin: 0; }
.tm-kiosk-status { font-size: 26px; min-height: 1.3em; margin: 0; }
.tm-kiosk-queue { font-size: 22px; color: #0b4f8a; min-height: 1.2em; margin: 0; }
/* meshcat's own controls are for the lecturer */
.tm-kiosk .dg.main, .tm-kiosk .dg.ac { display: none !important; }
.tm-kiosk-row { gap: 16px; align-items: flex-start; }
.tm-kiosk-buttons { display: flex; gap: 12px; flex-wrap: wrap; }
.tm-kiosk-column { flex-direction: column; }
.tm-kiosk-button { font: inherit; font-size: 24px; font-weight: 700; border-radius: 16px;
  border: 3px solid #1a1a1a; background: #ffffff; color: #1a1a1a; cursor: pointer;
  display: flex; flex-direction: column; align-items: center; justify-content: center;
  touch-action: manipulation; }
.tm-kiosk-button:focus-visible { outline: 5px solid #0b57d0; outline-offset: 3px; }
.tm-kiosk-picture { width: 150px; height: 140px; color: #0d1b8c; }
.tm-kiosk-picture[aria-pressed="true"] { background: #ffe9a8; border-width: 5px; }
.tm-kiosk-picture span { color: #1a1a1a; }
.tm-kiosk-action { width: 190px; height: 100px; font-size: 34px; }
.tm-kiosk-DRAW { background: #0a6b2e; color: #ffffff; border-color: #06461e; }
.tm-kiosk-STOP { background: #b3141b; color: #ffffff; border-color: #6e0c10; height: 130px;
  font-size: 40px; }
.tm-kiosk-progress { width: 420px; height: 18px; }
.tm-kiosk-CLEAR { height: 70px; font-size: 24px; }
"""

BUTTONS_ESM = (
    STYLE_ONCE
    + r"""

function render({ model, el }) {
  styleOnce("tm-kiosk-style", model.get("css"));
  const box = document.createElement("div");
  box.className = "tm-kiosk-buttons tm-kiosk-" + model.get("direction");
  el.appendChild(box);

  function mark() {
    const chosen = model.get("chosen");
    for (const b of box.querySelectorAll(".tm-kiosk-picture"))
      b.setAttribute("aria-pressed", String(b.dataset.tm === chosen));
  }

  function build() {
    box.replaceChildren();
    for (const item of model.get("buttons")) {
      const b = document.createElement("button");
      b.type = "button";
      b.className = `tm-kiosk-button tm-kiosk-${item.kind} tm-kiosk-${item.name}`;
      b.dataset.tm = item.name;
      if (item.svg) {
        const holder = document.createElement("span");
        holder.innerHTML = item.svg;
        b.appendChild(holder.firstElementChild);
      }
      const word = document.createElement("span");
      word.textContent = item.label;
      b.appendChild(word);
      b.addEventListener("click", () => model.send({ press: item.name }));
      box.appendChild(b);
    }
    mark();
  }

  model.on("change:buttons", build);
  model.on("change:chosen", mark);
  build();
  return () => {
    model.off("change:buttons", build);
    model.off("change:chosen", mark);
  };
}

export default { render };
"""
)

STATUS_ESM = r"""
function render({ model, el }) {
  const title = document.createElement("h1");
  title.className = "tm-kiosk-title";
  const message = document.createElement("p");
  message.className = "tm-kiosk-status";
  message.dataset.tm = "kiosk-message";
  message.setAttribute("role", "status");  // read out when it changes
  const queue = document.createElement("p");
  queue.className = "tm-kiosk-queue";
  queue.dataset.tm = "kiosk-queue";
  queue.setAttribute("aria-live", "polite");
  const bar = document.createElement("progress");
  bar.className = "tm-kiosk-progress";
  bar.setAttribute("aria-label", "how much is drawn");
  el.append(title, message, bar, queue);

  function show() {
    title.textContent = model.get("title");
    message.textContent = model.get("message");
    queue.textContent = model.get("queue");
    const [done, total] = [model.get("done"), model.get("total")];
    bar.max = Math.max(total, 1);
    bar.value = done;
    bar.hidden = total === 0;
    el.dataset.state = model.get("state");  // for tests: idle, drawing
    el.dataset.drawing = model.get("drawing");
    el.dataset.done = String(done);
    el.dataset.total = String(total);
  }
  model.on("change", show);
  show();
  return () => model.off("change", show);
}

export default { render };
"""


class KioskButtons(anywidget.AnyWidget):
    """A row (or column) of big buttons: ``buttons`` is a list of dicts ``name``,
    ``label`` (the word shown, which is the button's accessible name), ``kind``
    ("picture" or "action") and ``svg`` (a picture's outline, or ""); ``chosen``
    the picture shown as pressed. A click sends ``{"press": name}`` to ``handler``.

    >>> KioskButtons(buttons=[{"name": "DRAW", "label": "DRAW", "kind": "action", "svg": ""}])
    KioskButtons(...)
    """

    _esm = BUTTONS_ESM
    buttons = traitlets.List([]).tag(sync=True)
    chosen = traitlets.Unicode("").tag(sync=True)
    direction = traitlets.Unicode("row").tag(sync=True)
    css = traitlets.Unicode(KIOSK_CSS).tag(sync=True)

    def __init__(self, handler=None, **kwargs):
        super().__init__(**kwargs)
        self.handler = handler
        self.on_msg(self._on_browser_message)

    def _on_browser_message(self, _widget, content, _buffers):
        if self.handler is not None and isinstance(content, dict) and "press" in content:
            self.handler(str(content["press"]))

    def __repr__(self):
        return "KioskButtons(...)"


class KioskStatus(anywidget.AnyWidget):
    """The kiosk's heading, its one-sentence message (a ``role="status"`` region, read
    out by a screen reader when it changes) and the queue line."""

    _esm = STATUS_ESM
    title = traitlets.Unicode("Draw with the robot arm!").tag(sync=True)
    message = traitlets.Unicode("").tag(sync=True)
    queue = traitlets.Unicode("").tag(sync=True)
    state = traitlets.Unicode("idle").tag(sync=True)  #: "idle" or "drawing"
    drawing = traitlets.Unicode("").tag(sync=True)  #: the name of what is drawing, or ""
    done = traitlets.Int(0).tag(sync=True)  #: moves of the running drawing made
    total = traitlets.Int(0).tag(sync=True)  #: and how many it has


# The view beside the sheet: the arm's reach seen from the front right, above.
_CAMERA = {"target": (7.0, 0.0, 2.0), "camera": (19.0, -15.0, 13.0)}
_MINE = "your drawing"


class Kiosk(w.VBox):
    """The open-day kiosk on the Teachmover ``arm``: pick a picture (or draw one on the
    sheet), press DRAW, and the arm draws it; STOP always stops it.

    ``view`` is an ``ArmView`` (None: a new one in a ``NotebookWindow`` beside the
    sheet); ``width`` the sketch area's width in pixels; ``size`` the pictures'
    size on the paper (inches); ``limit`` how many choices may wait their turn.
    ``press(name)`` presses a button from code, as a tap does. Kernel-side state:
    ``message`` (what the visitor reads), ``turns`` (the running drawing and the
    queue), ``runner`` (the running ``JobRunner``), ``choice``.
    """

    def __init__(self, arm, view=None, *, width: int = 550, size: float = 3.0, limit: int = 3):
        self.arm = arm
        self.size = float(size)
        self.sketch = SketchModel(width, sheet=LETTER)
        if view is None:
            view = sheet_view(LETTER, height=self.sketch.height, **_CAMERA)
        self.view = view
        if arm is not None:
            view.show_steps(arm.steps)
        self.turns = Turns(limit)
        self.runner = None
        self.choice = None  # the picture's name, "your drawing", or None: a blank sheet
        self._lock = threading.RLock()  # the job thread's on_done and the buttons
        self._idle = threading.Event()
        self._idle.set()

        self.status = KioskStatus()
        self.canvas = SketchCanvas(
            handler=self._on_canvas,
            width=self.sketch.width,
            height=self.sketch.height,
            ppi=self.sketch.ppi,
            mark=[-100.0, -100.0],  # no calibration mark: it is a drawing sheet here
        )
        pictures = [
            {"name": n, "label": n, "kind": "picture", "svg": outline_svg(n)} for n in PICTURES
        ]
        actions = [{"name": n, "label": t, "kind": "action", "svg": ""} for n, t in ACTIONS.items()]
        self.pictures = KioskButtons(handler=self.press, buttons=pictures)
        self.actions = KioskButtons(handler=self.press, buttons=actions, direction="column")
        windows = [win for win in getattr(view, "windows", []) if isinstance(win, w.Widget)]
        for win in windows:
            win.layout = w.Layout(flex="1 1 auto", min_width="320px")
        row = w.HBox([self.canvas, *windows, self.actions])
        row.add_class("tm-kiosk-row")
        super().__init__([self.status, self.pictures, row])
        self.add_class("tm-kiosk")
        self.say(SENTENCES["welcome"])

    # --- what the visitor sees ---------------------------------------------------------

    @property
    def message(self) -> str:
        """The sentence the visitor reads now."""
        return self.status.message

    def say(self, text: str) -> str:
        self.status.message = text
        return text

    def _show_queue(self):
        self.status.queue = self.turns.waiting_line()

    # --- the buttons -------------------------------------------------------------------

    def press(self, name: str) -> str:
        """Press the button ``name`` (a picture, DRAW, STOP or CLEAR) as a tap does;
        returns the message shown. Nothing raises: a failure is one sentence."""
        try:
            if name == "STOP":  # outside the lock: it waits for the job's thread to end
                return self.stop()
            with self._lock:
                if name == "DRAW":
                    return self.draw()
                if name == "CLEAR":
                    return self.clear()
                if name in SHAPES:
                    return self.pick(name)
                log.warning("no kiosk button %r", name)
                return self.message
        except Exception as e:  # the page's edge: the visitor gets a sentence, the log the rest
            log.exception("the kiosk's %s button failed", name)
            return self.say(for_a_child(e))

    def pick(self, name: str) -> str:
        """Show picture ``name`` on the sheet (it is drawn when DRAW is pressed)."""
        try:
            strokes = place(SHAPES[name], size=self.size, sheet=LETTER)
        except BadValue:  # larger than the sheet
            return self.say(SENTENCES["off paper"])
        self.sketch.load_strokes(strokes, units="in")
        self.canvas.strokes = [[list(p) for p in s] for s in self.sketch.strokes]
        self.choice = name
        self.pictures.chosen = name
        return self.say(f"The {name}! Now press DRAW.")

    def clear(self) -> str:
        """A blank sheet (the drawing running goes on)."""
        self.sketch.clear()
        self.canvas.strokes = []
        self.choice = None
        self.pictures.chosen = ""
        return self.say(SENTENCES["welcome"])

    def _on_canvas(self, event):
        try:
            with self._lock:
                if event.get("type") == "down" and self.choice != _MINE:
                    self.sketch.clear()  # a finger on a picture starts a drawing of one's own
                    self.choice, self.pictures.chosen = _MINE, ""
                stroke = route_event(self.sketch, event)
                if stroke is not None:
                    self.canvas.strokes = [[list(p) for p in s] for s in self.sketch.strokes]
                    self.say("Lovely! Press DRAW when you are ready.")
        except Exception as e:
            log.exception("the kiosk's sheet failed on %r", event)
            self.say(for_a_child(e))

    def draw(self) -> str:
        """DRAW: the sheet's picture is drawn now, or waits its turn."""
        if self.choice is None or not self.sketch.strokes:
            return self.say(SENTENCES["nothing"])
        strokes = self.sketch.sheet_strokes()
        check_reachable(strokes)  # Unreachable: "goes off the paper"
        choice = Choice(self.choice, strokes)
        taken = self.turns.add(choice)
        if taken == "full":
            return self.say(SENTENCES["too many"])
        if taken == "waiting":
            self._show_queue()
            return self.say(SENTENCES["waiting"])
        return self._start(choice)

    def _start(self, choice: Choice) -> str:
        self._idle.clear()
        self._show_queue()
        self.view.clear_ink()  # a fresh sheet for each drawing
        self.status.done = self.status.total = 0
        self.status.state, self.status.drawing = "drawing", choice.name
        self.runner = JobRunner(
            self.arm, choice.strokes, viewer=self.view, progress=self._progress, on_done=self._ended
        )
        self.runner.start()
        return self.say(f"Drawing {choice.said()}\u2026")

    def _progress(self, done, total):
        self.status.total, self.status.done = int(total), int(done)

    def _idle_now(self):
        self.status.state, self.status.drawing = "idle", ""
        self._idle.set()

    def _ended(self, runner):
        """A job's end, in its thread: the next choice's turn, or a sentence."""
        try:
            with self._lock:
                if runner is not self.runner:
                    return
                if runner.state == "done":
                    following = self.turns.finish()
                    if following is not None:
                        self._start(following)
                        return
                    self.say(SENTENCES["done"])
                elif runner.state == "failed":
                    log.error("the drawing failed: %s", runner.error)
                    self.turns.stop()
                    self.say(for_a_child(runner.error))
                else:  # stopped: STOP said so already
                    self.turns.stop()
                self.runner = None
                self._show_queue()
                self._idle_now()
        except Exception:
            log.exception("the kiosk could not start the next drawing")
            self.turns.stop()
            self.runner = None
            self._show_queue()
            self.say(SENTENCES["stuck"])
            self._idle_now()

    def stop(self) -> str:
        """STOP: the running drawing ends, nobody waits any more, the arm holds still."""
        with self._lock:
            runner, self.runner = self.runner, None  # its end is not a turn's end now
            self.turns.stop()
            self._show_queue()
        if runner is not None:
            runner.stop()
        if self.arm is not None:
            stop_arm(self.arm, wait=0)  # also a job of anyone else's on this arm
        if runner is not None:
            runner.wait(timeout=30)  # the simulator stops at once, a real arm after its move
        self._idle_now()
        return self.say(SENTENCES["stopped"])

    def wait(self, timeout: float | None = None) -> bool:
        """Wait until nothing is drawing or waiting (at most ``timeout`` s); True if so."""
        return self._idle.wait(timeout)
