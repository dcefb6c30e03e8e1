"""``SketchCanvas``: a <canvas> for drawing with the mouse, pen or finger (an anywidget).

The browser side is small on purpose: it draws the sheet's inch grid, the
strokes the kernel holds (the synced ``strokes``) and the stroke in progress,
and sends every pointer event to the kernel as a message
(``{"type": "down" | "move" | "up", "x": .., "y": ..}``, pad pixels). The
kernel decides what a stroke is (``tmlib.widgets.sketch.route_event``) and
sends the strokes back, so what the canvas shows is what the kernel has.

Stable hooks for browser tests: the canvas element has ``data-tm="sketch-canvas"``
and its ``data-strokes`` attribute is the number of strokes it shows.
"""

from __future__ import annotations

import anywidget
import traitlets

__all__ = ["SketchCanvas", "CANVAS_ESM"]

CANVAS_ESM = r"""
function render({ model, el }) {
  const canvas = document.createElement("canvas");
  canvas.dataset.tm = "sketch-canvas";
  canvas.className = "tm-sketch-canvas";
  canvas.style.touchAction = "none";  // a finger draws instead of scrolling the page
  canvas.style.border = "1px solid #888";
  canvas.style.background = "#fafaf5";
  canvas.style.cursor = "crosshair";
  el.appendChild(canvas);
  const ctx = canvas.getContext("2d");
  let current = null;  // the stroke being drawn here, in pad pixels
  let pending = null;  // the last stroke, shown until the kernel's strokes arrive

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
    canvas.dataset.strokes = String(strokes.length);
  }

  function resize() {
    canvas.width = model.get("width");
    canvas.height = model.get("height");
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


class SketchCanvas(anywidget.AnyWidget):
    """The drawing surface: ``width`` x ``height`` pixels, an inch grid every ``ppi``
    pixels, the calibration mark at ``mark``, and ``strokes`` (lists of [x, y]).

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

    def __init__(self, handler=None, **kwargs):
        super().__init__(**kwargs)
        self.handler = handler
        self.on_msg(self._on_browser_message)

    def _on_browser_message(self, _widget, content, _buffers):
        if self.handler is not None:
            self.handler(content)
