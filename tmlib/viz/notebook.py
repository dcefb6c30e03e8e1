"""``NotebookWindow``: meshcat's viewer inside a notebook's output cell.

An anywidget, so it runs wherever Jupyter widgets do (JupyterLab, JupyterHub,
Notebook 7, VS Code) with no server process and no extra port: the viewer's
script travels to the browser once, in the widget's state, and commands go
as binary buffers of the widget's custom messages.

Each view of the widget (a cell shown twice, a page reloaded) says "ready"
when it starts, and the kernel answers that view with the whole scene so far,
so a re-rendered cell shows the scene, not an empty room.
"""

from __future__ import annotations

import anywidget
import traitlets

from .commands import SceneState
from .windows import viewer_js

__all__ = ["NotebookWindow"]

_ESM = r"""
// meshcat's viewer is a UMD bundle. Given a CommonJS-style `module` it puts the
// library there and touches no globals (and no AMD loader, as in Notebook 6).
function loadMeshCat(source) {
  if (!globalThis.__tmlibMeshCat) {
    const module = { exports: {} };
    new Function("module", "exports", "define", source)(module, module.exports, undefined);
    globalThis.__tmlibMeshCat = module.exports;
  }
  return globalThis.__tmlibMeshCat;
}

function asBytes(buffer) {
  return buffer instanceof ArrayBuffer
    ? new Uint8Array(buffer)
    : new Uint8Array(buffer.buffer, buffer.byteOffset, buffer.byteLength);
}

function render({ model, el }) {
  const MeshCat = loadMeshCat(model.get("_viewer_js"));
  const pane = document.createElement("div");  // the viewer puts its menu in the pane
  pane.style.position = "relative";
  pane.style.width = "100%";
  pane.style.height = model.get("height") + "px";
  pane.style.overflow = "hidden";
  const canvas = document.createElement("div");
  canvas.style.width = "100%";
  canvas.style.height = "100%";
  pane.appendChild(canvas);
  el.appendChild(pane);

  const viewer = new MeshCat.Viewer(canvas);
  // The viewer sizes itself to the browser window: size it to its pane instead.
  const fit = viewer.set_3d_pane_size.bind(viewer);
  viewer.set_3d_pane_size = (w, h) =>
    fit(w === undefined ? canvas.clientWidth : w, h === undefined ? canvas.clientHeight : h);
  const observer = new ResizeObserver(() => viewer.set_3d_pane_size());
  observer.observe(canvas);

  const view = Math.random().toString(36).slice(2);
  const onMessage = (msg, buffers) => {
    if (msg.type === "commands" || (msg.type === "scene" && msg.view === view)) {
      for (const buffer of buffers) viewer.handle_command_bytearray(asBytes(buffer));
    }
  };
  const onHeight = () => { pane.style.height = model.get("height") + "px"; };
  model.on("msg:custom", onMessage);
  model.on("change:height", onHeight);
  model.send({ type: "ready", view });

  return () => {
    model.off("msg:custom", onMessage);
    model.off("change:height", onHeight);
    observer.disconnect();
    viewer.animate = () => {};  // ends its requestAnimationFrame loop
    viewer.renderer.dispose();
  };
}

export default { render };
"""


class NotebookWindow(anywidget.AnyWidget):
    """meshcat's viewer in the output cell (an anywidget), ``height`` pixels high.

    Show it by making it (or the ``ArmView`` using it) a cell's last value.

    >>> from tmlib.viz import ArmView
    >>> window = NotebookWindow(height=300)
    >>> view = ArmView(window)
    >>> len(window.scene.paths()) > 10
    True
    """

    _esm = _ESM
    _viewer_js = traitlets.Unicode("").tag(sync=True)
    height = traitlets.Int(400).tag(sync=True)

    def __init__(self, height: int = 400, **kwargs):
        if not isinstance(height, int) or height < 50:
            raise ValueError(f"height is a whole number of pixels >= 50, got {height!r}")
        super().__init__(height=height, _viewer_js=viewer_js(), **kwargs)
        self.scene = SceneState()
        self.on_msg(self._on_view_message)

    def send_commands(self, commands) -> None:
        """Send ``commands`` to every view of the widget (and keep the scene)."""
        commands = list(commands)
        for c in commands:
            self.scene.apply(c)
        if commands:
            self.send({"type": "commands"}, buffers=[c.data for c in commands])

    def _on_view_message(self, _widget, content, _buffers):
        if isinstance(content, dict) and content.get("type") == "ready":
            scene = self.scene.commands()
            view = str(content.get("view", ""))
            self.send({"type": "scene", "view": view}, buffers=[c.data for c in scene])

    def __repr__(self):
        return f"<NotebookWindow: {len(self.scene.paths())} objects, {self.height} px>"
