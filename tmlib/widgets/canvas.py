"""``SketchCanvas``: a <canvas> for drawing with the mouse, pen or finger (an anywidget).

The browser side is small on purpose: it draws the sheet's inch grid, the
strokes the kernel holds (the synced ``strokes``) and the stroke in progress,
and sends every pointer event to the kernel as a message
(``{"type": "down" | "move" | "up", "x": .., "y": ..}``, pad pixels). The
kernel decides what a stroke is (``tmlib.widgets.sketch.route_event``) and
sends the strokes back, so what the canvas shows is what the kernel has.

The keyboard draws too (``KEYBOARD_HELP``, shown under the sheet): the canvas
takes the focus with Tab, the arrow keys move a cross over it (a tenth of an
inch a press, an inch with Shift), Space or Enter puts the pen down there or
adds a point, and Escape lifts the pen. Those keys send the same messages as
the mouse, so a stroke drawn from the keyboard reaches the kernel as one drawn
by hand. A line under the help, read out by a screen reader (``aria-live``),
says where the cross is, in inches in the arm's frame (``origin``), and whether
the pen is down.

Stable hooks for browser tests: the canvas element has ``data-tm="sketch-canvas"``,
its ``data-strokes`` attribute is the number of strokes it shows, ``data-cursor``
the keyboard cross (``"x,y"``, pad pixels) and ``data-pen`` ``"up"`` or ``"down"``;
the help is ``data-tm="sketch-help"`` and the cross's line ``data-tm="sketch-status"``.
"""

from __future__ import annotations

import anywidget
import traitlets

from ..viz.js import STYLE_ONCE

__all__ = ["SketchCanvas", "CANVAS_ESM", "KEYBOARD_HELP"]

#: What the line under the sheet says about the keys.
KEYBOARD_HELP = (
    "Keyboard: Tab to the sheet; the arrow keys move the cross (0.1 in, with Shift 1 in); "
    "Space or Enter puts the pen down, then adds a point; Escape lifts the pen."
)

CANVAS_ESM = (
    STYLE_ONCE
    + r"""
const STEP_IN = 0.1, BIG_STEP_IN = 1;  // inches a press of an arrow key moves the cross
const MOVES = { ArrowLeft: [-1, 0], ArrowRight: [1, 0], ArrowUp: [0, -1], ArrowDown: [0, 1] };
let made = 0;  // views made on this page: each gets ids of its own
// The keyboard's focus shows (3 px of blue, 6.6:1 on white), a mouse click's does not;
// inside the canvas' edge, as a canvas as wide as its cell would have it clipped outside.
const FOCUS =
  ".tm-sketch-canvas:focus-visible { outline: 3px solid #0b57d0; outline-offset: -3px; }";


function render({ model, el }) {
  const id = "tm-sketch-" + ++made;
  styleOnce("tm-sketch-style", FOCUS);
  const canvas = document.createElement("canvas");
  canvas.dataset.tm = "sketch-canvas";
  canvas.className = "tm-sketch-canvas";
  canvas.style.touchAction = "none";  // a finger draws instead of scrolling the page
  canvas.style.border = "1px solid #888";
  canvas.style.background = "#fafaf5";
  canvas.style.cursor = "crosshair";
  canvas.style.display = "block";
  // The keyboard draws too: a focusable drawing surface, its keys described below it.
  canvas.tabIndex = 0;
  canvas.setAttribute("role", "application");
  canvas.setAttribute("aria-roledescription", "sketch pad");
  canvas.setAttribute("aria-label", "the sheet: draw with the mouse, or with the keys below");
  canvas.setAttribute("aria-describedby", id + "-help " + id + "-status");
  canvas.setAttribute("data-lm-suppress-shortcuts", "true");  // JupyterLab's keys stay out
  canvas.dataset.pen = "up";
  const help = document.createElement("div");
  help.id = id + "-help";
  help.dataset.tm = "sketch-help";
  help.textContent = model.get("help");
  const status = document.createElement("div");  // where the cross is, read out politely
  status.id = id + "-status";
  status.dataset.tm = "sketch-status";
  status.setAttribute("aria-live", "polite");
  for (const line of [help, status]) {
    line.style.cssText = "font: 12px/1.4 sans-serif; color: #333; margin-top: 4px;";
  }
  help.style.maxWidth = model.get("width") + "px";
  el.append(canvas, help, status);
  const ctx = canvas.getContext("2d");
  let current = null;  // the stroke being drawn here, in pad pixels
  let pending = null;  // the last stroke, shown until the kernel's strokes arrive
  let cursor = null;  // the keyboard's cross, pad pixels (null: not placed yet)
  let focused = false;
  let byKeys = false;  // the stroke being drawn was started from the keyboard

  function polyline(points, color, width) {
    if (!points || points.length === 0) return;
    ctx.strokeStyle = color;
    ctx.fillStyle = color;
    ctx.lineWidth = width;
    ctx.lineCap = "round";
    ctx.lineJoin = "round";
    if (points.length === 1) {  // a dot
      ctx.beginPath();
      ctx.arc(points[0][0], points[0][1], width, 0, 2 * Math.PI);
      ctx.fill();
      return;
    }
    ctx.beginPath();
    ctx.moveTo(points[0][0], points[0][1]);
    for (const [x, y] of points.slice(1)) ctx.lineTo(x, y);
    ctx.stroke();
  }

  function draw() {
    const ppi = model.get("ppi");
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    ctx.strokeStyle = "#cfe0f0";
    ctx.lineWidth = 1;
    ctx.beginPath();
    const [w, h] = [canvas.width, canvas.height];
    for (let x = ppi; x < w; x += ppi) { ctx.moveTo(x, 0); ctx.lineTo(x, h); }
    for (let y = h - ppi; y > 0; y -= ppi) { ctx.moveTo(0, y); ctx.lineTo(w, y); }
    ctx.stroke();
    const [cx, cy] = model.get("mark");  // the calibration point
    ctx.strokeStyle = "#d32f2f";
    ctx.beginPath();
    ctx.arc(cx, cy, 0.3 * ppi, 0, 2 * Math.PI);
    ctx.moveTo(cx - 0.5 * ppi, cy); ctx.lineTo(cx + 0.5 * ppi, cy);
    ctx.moveTo(cx, cy - 0.5 * ppi); ctx.lineTo(cx, cy + 0.5 * ppi);
    ctx.stroke();
    const strokes = model.get("strokes");
    for (const s of strokes) polyline(s, "#0d1b8c", 2);
    polyline(pending, "#0d1b8c", 2);
    polyline(current, "#1565c0", 2);
    if (cursor && (focused || current)) drawCursor(ppi);
    canvas.dataset.strokes = String(strokes.length);
  }

  function drawCursor(ppi) {  // a magenta cross in a ring, and the pen's next line dashed
    const [x, y] = cursor;
    ctx.strokeStyle = "#ad1457";
    ctx.lineWidth = 2;
    if (current && current.length) {
      const [lx, ly] = current[current.length - 1];
      ctx.setLineDash([4, 4]);
      ctx.beginPath(); ctx.moveTo(lx, ly); ctx.lineTo(x, y); ctx.stroke();
      ctx.setLineDash([]);
    }
    const r = Math.max(5, 0.15 * ppi);
    ctx.beginPath();
    ctx.arc(x, y, r, 0, 2 * Math.PI);
    ctx.moveTo(x - 2 * r, y); ctx.lineTo(x + 2 * r, y);
    ctx.moveTo(x, y - 2 * r); ctx.lineTo(x, y + 2 * r);
    ctx.stroke();
  }

  function resize() {
    canvas.width = model.get("width");
    canvas.height = model.get("height");
    help.style.maxWidth = canvas.width + "px";
    draw();
  }

  function at(event) {  // pad pixels, whatever size the page shows the canvas at
    const box = canvas.getBoundingClientRect();  // includes the border: clientLeft/Top skip it
    return [
      (event.clientX - box.left - canvas.clientLeft) * canvas.width / canvas.clientWidth,
      (event.clientY - box.top - canvas.clientTop) * canvas.height / canvas.clientHeight,
    ];
  }

  function down(event) {
    if (event.button !== 0) return;
    canvas.setPointerCapture(event.pointerId);  // keep the stroke when the pointer leaves
    const [x, y] = at(event);
    current = [[x, y]];
    canvas.dataset.pen = "down";
    byKeys = false;  // the pointer's stroke: leaving the focus does not end it
    model.send({ type: "down", x, y });
    draw();
  }

  function move(event) {
    if (current === null) return;
    const [x, y] = at(event);
    current.push([x, y]);
    model.send({ type: "move", x, y });
    draw();
  }

  function up(event) {
    if (current === null) return;
    const [x, y] = at(event);
    model.send({ type: "up", x, y });
    pending = current;
    current = null;
    canvas.dataset.pen = "up";
    if (cursor !== null) cursor = [x, y];  // the keys carry on from where the pointer lifted
    draw();
  }

  // --- the keyboard: the same messages as the mouse's --------------------------------

  function startCursor() {  // the calibration mark if it is on the sheet, else the middle
    const [mx, my] = model.get("mark");
    const on = mx >= 0 && my >= 0 && mx <= canvas.width && my <= canvas.height;
    return on ? [mx, my] : [canvas.width / 2, canvas.height / 2];
  }

  function inches([x, y]) {  // pad pixels -> inches in the arm's frame (x away, y left)
    const ppi = model.get("ppi"), [near, left] = model.get("origin");
    return [near + (canvas.height - y) / ppi, left - x / ppi];
  }

  function tell() {
    const [x, y] = inches(cursor);
    const pen = current === null ? "pen up" :
      "pen down, " + current.length + (current.length === 1 ? " point" : " points");
    status.textContent = "cross at x " + x.toFixed(1) + " in, y " + y.toFixed(1) + " in; " + pen;
    canvas.dataset.cursor = cursor[0].toFixed(2) + "," + cursor[1].toFixed(2);
    canvas.dataset.pen = current === null ? "up" : "down";
  }

  function lift() {  // the pen up: the stroke goes to the kernel, as pointerup sends it
    if (current === null) return;
    model.send({ type: "up" });
    pending = current;
    current = null;
  }

  function key(event) {
    if (event.altKey || event.ctrlKey || event.metaKey) return;
    if (cursor === null) cursor = startCursor();
    const ppi = model.get("ppi");
    if (event.key in MOVES) {
      const [dx, dy] = MOVES[event.key], step = (event.shiftKey ? BIG_STEP_IN : STEP_IN) * ppi;
      cursor = [
        Math.min(Math.max(cursor[0] + dx * step, 0), canvas.width),
        Math.min(Math.max(cursor[1] + dy * step, 0), canvas.height),
      ];
    } else if (event.key === " " || event.key === "Enter") {
      const [x, y] = cursor;
      if (current === null) {
        current = [[x, y]];
        byKeys = true;
        model.send({ type: "down", x, y });
      } else {
        current.push([x, y]);
        model.send({ type: "move", x, y });
      }
    } else if (event.key === "Escape") {
      if (current === null) return;  // nothing to finish: Escape means what it did
      lift();
    } else {
      return;  // Tab and every other key: the page's
    }
    event.preventDefault();  // no scrolling the page, no notebook shortcut
    event.stopPropagation();
    tell();
    draw();
  }

  function focus() {
    focused = true;
    if (cursor === null) cursor = startCursor();
    tell();
    draw();
  }

  function blur() {  // leaving the sheet lifts the pen: no stroke is left half made
    focused = false;
    if (current !== null && byKeys) lift();
    if (cursor !== null) tell();
    draw();
  }

  function strokesChanged() {
    pending = null;
    draw();
  }

  canvas.addEventListener("pointerdown", down);
  canvas.addEventListener("pointermove", move);
  canvas.addEventListener("pointerup", up);
  canvas.addEventListener("pointercancel", up);
  canvas.addEventListener("keydown", key);
  canvas.addEventListener("focus", focus);
  canvas.addEventListener("blur", blur);
  model.on("change:strokes", strokesChanged);
  model.on("change:width", resize);
  model.on("change:height", resize);
  resize();

  return () => {
    model.off("change:strokes", strokesChanged);
    model.off("change:width", resize);
    model.off("change:height", resize);
  };
}

export default { render };
"""
)


class SketchCanvas(anywidget.AnyWidget):
    """The drawing surface: ``width`` x ``height`` pixels, an inch grid every ``ppi``
    pixels, the calibration mark at ``mark``, and ``strokes`` (lists of [x, y]).
    ``origin`` is where the pad's near left corner is in the arm's frame (inches:
    x of the near edge, y of the left edge), for the keyboard cross's line; ``help``
    the keys' help under the sheet.

    Messages from the browser go to ``handler(content)`` (set by the owner).

    >>> canvas = SketchCanvas(width=550, height=425, ppi=50.0, mark=[275.0, 275.0])
    >>> canvas.strokes
    []
    """

    _esm = CANVAS_ESM
    width = traitlets.Int(550).tag(sync=True)
    height = traitlets.Int(425).tag(sync=True)
    ppi = traitlets.Float(50.0).tag(sync=True)
    mark = traitlets.List([0.0, 0.0]).tag(sync=True)
    strokes = traitlets.List([]).tag(sync=True)
    origin = traitlets.List([2.0, 5.5]).tag(sync=True)  # US letter, landscape, as LETTER
    help = traitlets.Unicode(KEYBOARD_HELP).tag(sync=True)

    def __init__(self, handler=None, **kwargs):
        super().__init__(**kwargs)
        self.handler = handler
        self.on_msg(self._on_browser_message)

    def _on_browser_message(self, _widget, content, _buffers):
        if self.handler is not None:
            self.handler(content)
