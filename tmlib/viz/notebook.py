"""``NotebookWindow``: meshcat's viewer inside a notebook's output cell.

An anywidget, so it runs wherever Jupyter widgets do (JupyterLab, JupyterHub,
Notebook 7, VS Code) with no server process and no extra port; commands go
as binary buffers of the widget's custom messages.

The widget itself is small, so that it starts in milliseconds however busy the
machine is (anywidget gives a widget's model 2 s to start, then drops it). The
viewer's script (meshcat's ``main.min.js``, about 850 kB) travels once per
kernel, as one binary buffer of a plain widget model that every window shares
(``viewer_bundle()``); a view fetches it from the page's widget manager when it
renders, says "loading the 3D view…" meanwhile, and evaluates it once per page.
A view that cannot start says why, in the cell.

The scene so far is part of the widget's state (``_scene``: the commands that
rebuild it, and the number of the last batch it holds), so every view of the
widget (a cell shown twice, a page reloaded, a view rendered while the kernel
is still busy with later cells) shows the arm as soon as the viewer is there,
with no request to the kernel. Later batches come as numbered custom messages;
a view skips those its scene already holds.

A view speaks too: beside its canvas is a text alternative (``data-tm="view-text"``,
a polite live region, visually hidden), the arm's joint angles, hand opening and
pen tip in inches (``tmlib.viz.describe``). ``ArmView`` sends it with every pose
and animation (``describe``), and the view steps through an animation's timeline
as it plays, writing the region no more often than every ``SPEAK_GAP_S``
seconds, so a screen reader is not flooded while the arm draws.

meshcat's own control panel (dat.gui: the scene tree's checkboxes, the
animation controls) is hidden in these views unless ``controls=True``: the
course's widgets are how a student drives the arm, and the panel is neither
labelled nor reachable with the keyboard.

A view has a real size however it is laid out: at least ``MIN_WIDTH_PX`` wide
(beside other widgets it takes ``PREFERRED_WIDTH``, or goes below them in a
narrow row), and it ignores the zero sizes of a hidden tab, re-fitting itself
when the tab is shown again.
"""

from __future__ import annotations

import hashlib
import threading
from functools import lru_cache

import anywidget
import ipywidgets
import traitlets

from .commands import SceneState
from .js import STYLE_ONCE
from .windows import viewer_js

__all__ = ["NotebookWindow", "ViewerBundle", "viewer_bundle", "SPEAK_GAP_S"]

#: How long a view waits for meshcat's viewer before it says it did not start (it
#: still starts if the viewer comes later).
LOAD_TIMEOUT_S = 60
#: The narrowest a view gets (CSS px), and the width it takes beside other widgets
#: when there is room (``PREFERRED_WIDTH``: a narrower row puts it below them).
MIN_WIDTH_PX = 280
PREFERRED_WIDTH = "280px"
#: The least time between two writes of a view's text alternative (seconds).
SPEAK_GAP_S = 1.5

_ESM = (
    STYLE_ONCE
    + r"""
const LOAD_TIMEOUT_MS = __LOAD_TIMEOUT_S__ * 1000;
const MIN_WIDTH_PX = __MIN_WIDTH_PX__;
const NOT_FOUND_MS = 5000;  // a page that is restoring its widgets registers them one by one
const SPEAK_GAP_MS = __SPEAK_GAP_S__ * 1000;
// meshcat's panel, hidden in a view made without controls; the text alternative, unseen.
const CSS = ".tm-no-controls .dg.main, .tm-no-controls .dg.ac { display: none !important; }\n" +
  ".tm-view-text { position: absolute; width: 1px; height: 1px; margin: -1px; padding: 0; " +
  "border: 0; overflow: hidden; clip: rect(0 0 0 0); clip-path: inset(50%); " +
  "white-space: nowrap; }";


// The text alternative: a polite live region that follows the arm, stepping through
// each animation's timeline ([seconds, text] pairs) on the page's clock, and written
// at most every SPEAK_GAP_MS (the last text always gets there).
function speaker(region, first) {
  let timeline = [[0, first]], start = performance.now(), shown = first, last = -Infinity;
  let timer = null;
  region.textContent = first;
  function now() {  // the timeline's text for this moment
    const t = (performance.now() - start) / 1000;
    let text = timeline[0][1];
    for (const [at, said] of timeline) if (at <= t) text = said;
    return text;
  }
  function tick() {
    timer = null;
    const wait = last + SPEAK_GAP_MS - performance.now();
    if (wait > 0) {
      timer = setTimeout(tick, wait);
      return;
    }
    const text = now();
    if (text !== shown) {
      region.textContent = shown = text;
      last = performance.now();
      region.dataset.said = String((Number(region.dataset.said) || 0) + 1);
    }
    const end = timeline[timeline.length - 1][0];
    const left = end * 1000 - (performance.now() - start);
    if (left > 0) timer = setTimeout(tick, Math.min(left, SPEAK_GAP_MS));  // still moving
  }
  return {
    hear(said) {  // null: the arm stopped where it is
      timeline = said && said.length ? said : [[0, now()]];
      start = performance.now();
      if (timer === null) tick();
    },
    stop() {
      if (timer !== null) clearTimeout(timer);
      timer = null;
    },
  };
}

// The view's steps as performance marks ("tm-view:..."), for DevTools' timeline.
function mark(name) {
  try { performance.mark("tm-view:" + name); } catch (error) { /* an old browser */ }
}

// A view without meshcat's panel needs no panel entries: meshcat makes a dat.gui folder
// and a checkbox for every scene node (most of the cost of a scene with a job's ink).
// Nodes under the root made after this get a stand-in folder that builds nothing (marked
// as one: each widget model may load this module anew, with stand-ins of its own).
const NO_CONTROL = { min: () => NO_CONTROL, step: () => NO_CONTROL,
  onChange: () => NO_CONTROL, updateDisplay: () => {} };
const NO_FOLDER = { addFolder: () => NO_FOLDER, removeFolder: () => {}, remove: () => {},
  add: () => NO_CONTROL, __folders: {}, tmNoFolder: true };
const noFolder = (folder) => Boolean(folder && folder.tmNoFolder);
function withoutPanelEntries(viewer) {
  const root = viewer.scene_tree, Node = root.constructor, proto = Node.prototype;
  if (!proto.__tmQuiet) {  // once per evaluated viewer script
    const controls = proto.create_controls;
    proto.create_controls = function () {
      if (!noFolder(this.folder)) return controls.call(this);
      this.vis_controller = NO_CONTROL;
    };
    proto.__tmQuiet = true;
  }
  root.add_child = function (object) {
    const node = new Node(object, NO_FOLDER, this.on_update);
    this.children[object.name] = node;
    return node;
  };
  const removeFolder = root.folder.removeFolder.bind(root.folder);
  root.folder.removeFolder = (folder) => (noFolder(folder) ? undefined : removeFolder(folder));
}

function asBytes(buffer) {
  if (buffer instanceof ArrayBuffer) return new Uint8Array(buffer);
  if (ArrayBuffer.isView(buffer)) {
    return new Uint8Array(buffer.buffer, buffer.byteOffset, buffer.byteLength);
  }
  throw new Error("meshcat's viewer came as " + typeof buffer + ", not bytes");
}

function later(ms) {
  return new Promise((resolve) => setTimeout(resolve, ms));
}

// Heavy work waits for a quiet moment, so other widgets on the page start first, but
// not long: a busy page (Run All) has none, and the student is waiting for the arm.
function idle() {
  return new Promise((resolve) =>
    globalThis.requestIdleCallback
      ? globalThis.requestIdleCallback(() => resolve(), { timeout: 100 })
      : setTimeout(resolve, 0));
}

function describe(error) {
  return (error && error.message) || String(error);
}

// The kernel's ViewerBundle widget: a plain model holding the script as bytes.
async function bundleModel(model) {
  const id = model.get("_viewer");
  const since = Date.now();
  for (;;) {
    let found;
    try {
      found = await model.widget_manager.get_model(id);
    } catch (error) {
      found = undefined;
    }
    if (found) return found;
    if (Date.now() - since >= NOT_FOUND_MS) {
      throw new Error("meshcat's viewer is not in this page (no widget model " + id + ")");
    }
    await later(250);
  }
}

// meshcat's viewer is a UMD bundle. Given a CommonJS-style `module` it puts the
// library there and touches no globals (and no AMD loader, as in Notebook 6).
function evaluate(source) {
  const module = { exports: {} };
  try {
    new Function("module", "exports", "define", source)(module, module.exports, undefined);
  } catch (error) {
    throw new Error("meshcat's viewer script failed: " + describe(error));
  }
  if (typeof module.exports.Viewer !== "function") {
    throw new Error("meshcat's viewer script has no Viewer");
  }
  return module.exports;
}

// MeshCat, once per page and per version of the script (its key); a failed load is
// forgotten, so the next view tries again.
function meshcat(model) {
  const cache = (globalThis.__tmlibMeshCatViewers ??= new Map());
  const key = model.get("_viewer_key");
  if (!cache.has(key)) {
    const loading = (async () => {
      const bundle = await bundleModel(model);
      const source = new TextDecoder().decode(asBytes(bundle.get("source")));
      await idle();
      mark("evaluate");
      const MeshCat = evaluate(source);
      mark("evaluated");
      return MeshCat;
    })();
    cache.set(key, loading);
    loading.catch(() => {
      if (cache.get(key) === loading) cache.delete(key);
    });
  }
  return cache.get(key);
}

// The scene is in the model's state ("_scene": every command that rebuilds it and
// the number of the last batch of commands it holds), so a view shows it as soon as
// meshcat's viewer is there, with no round trip to a kernel that may be busy
// running later cells. Batches sent after that come as custom messages, numbered.
function sceneOf(model) {
  const scene = model.get("_scene") || {};
  return { seq: scene.seq || 0, commands: scene.commands || [] };
}

function render({ model, el }) {
  mark("render");
  styleOnce("tm-view-style", CSS);
  el.classList.add("tm-view-widget");
  if (!model.get("controls")) el.classList.add("tm-no-controls");
  const pane = document.createElement("div");  // the viewer puts its menu in the pane
  pane.dataset.tm = "view";
  pane.style.position = "relative";
  pane.style.width = "100%";
  pane.style.minWidth = MIN_WIDTH_PX + "px";  // never the 0 px of a hidden tab's layout
  pane.style.height = model.get("height") + "px";
  pane.style.overflow = "hidden";
  const note = document.createElement("div");  // what the view is doing, until it shows
  note.dataset.tm = "view-status";
  note.dataset.state = "loading";
  note.setAttribute("role", "status");
  note.style.cssText =
    "position: absolute; inset: 0; display: flex; align-items: center; " +
    "justify-content: center; padding: 1em; box-sizing: border-box; text-align: center; " +
    "font: 14px sans-serif; color: #555; background: #f4f4f4; border: 1px dashed #bbb;";
  note.textContent = "loading the 3D view\u2026";
  pane.appendChild(note);
  const region = document.createElement("div");  // the view in words, for a screen reader
  region.dataset.tm = "view-text";
  region.className = "tm-view-text";
  region.setAttribute("aria-live", "polite");
  region.setAttribute("aria-label", "the 3D view in words");
  el.append(pane, region);
  const speech = speaker(region, model.get("_alt"));

  let viewer = null, observer = null, closed = false, have = 0;
  const waiting = [];  // batches that came before the viewer: [seq, buffers]
  const apply = (seq, buffers) => {
    if (seq <= have) return;  // already in the scene the view started from
    for (const buffer of buffers) viewer.handle_command_bytearray(asBytes(buffer));
    have = seq;
    pane.dataset.seq = String(have);
  };
  const onMessage = (msg, buffers) => {
    if (msg.type === "describe") speech.hear(msg.timeline);
    if (msg.type !== "commands") return;
    if (viewer) apply(msg.seq, buffers);
    else waiting.push([msg.seq, buffers]);
  };
  model.on("msg:custom", onMessage);  // from the start: nothing is missed while loading
  const onHeight = () => { pane.style.height = model.get("height") + "px"; };
  model.on("change:height", onHeight);

  function fail(reason) {
    if (closed || viewer) return;
    note.dataset.state = "failed";
    note.style.color = "#b00020";
    note.textContent = "The 3D view did not start: " + reason +
      ". Re-run the cell to try again (if it fails again, restart the kernel).";
  }

  function start(MeshCat) {
    if (closed || viewer) return;
    const canvas = document.createElement("div");
    canvas.style.width = "100%";
    canvas.style.height = "100%";
    pane.appendChild(canvas);
    let made;
    try {
      made = new MeshCat.Viewer(canvas);
    } catch (error) {
      canvas.remove();
      fail("meshcat's viewer failed: " + describe(error));
      return;
    }
    viewer = made;
    mark("viewer");
    if (!model.get("controls")) withoutPanelEntries(viewer);
    note.remove();
    // The viewer sizes itself to the browser window: size it to its pane instead,
    // and only to a real size (a hidden tab, or one being laid out, measures 0 px:
    // the view keeps its last size and re-fits when it is shown again).
    const fit = viewer.set_3d_pane_size.bind(viewer);
    viewer.set_3d_pane_size = () => {
      const w = canvas.clientWidth, h = canvas.clientHeight;
      if (w > 0 && h > 0) fit(w, h);
    };
    viewer.set_3d_pane_size();
    observer = new ResizeObserver(() => viewer.set_3d_pane_size());
    observer.observe(canvas);
    replay();
    mark("scene");
    for (const [seq, buffers] of waiting.splice(0)) apply(seq, buffers);
  }

  // The scene of the model's state, if it is newer than what the view holds: at the
  // start, and if the view started after a batch's message but before its state.
  function replay() {
    const scene = sceneOf(model);
    if (scene.seq <= have) return;
    for (const buffer of scene.commands) viewer.handle_command_bytearray(asBytes(buffer));
    have = scene.seq;
    pane.dataset.seq = String(have);
  }
  const onScene = () => { if (viewer) replay(); };
  model.on("change:_scene", onScene);

  const timer = setTimeout(() => fail(
    "meshcat's viewer did not arrive from the kernel within " + LOAD_TIMEOUT_MS / 1000 +
    " s (is the kernel busy, or stopped?)"), LOAD_TIMEOUT_MS);
  meshcat(model)
    .then(start)
    .catch((error) => fail(describe(error)))
    .finally(() => clearTimeout(timer));

  return () => {
    closed = true;
    clearTimeout(timer);
    speech.stop();
    model.off("change:height", onHeight);
    model.off("change:_scene", onScene);
    model.off("msg:custom", onMessage);
    if (viewer) {
      observer.disconnect();
      viewer.animate = () => {};  // ends its requestAnimationFrame loop
      viewer.renderer.dispose();
    }
  };
}

export default { render };
"""
)
_ESM = _ESM.replace("__LOAD_TIMEOUT_S__", str(LOAD_TIMEOUT_S))
_ESM = _ESM.replace("__MIN_WIDTH_PX__", str(MIN_WIDTH_PX))
_ESM = _ESM.replace("__SPEAK_GAP_S__", str(SPEAK_GAP_S))


@lru_cache(maxsize=1)
def _viewer_bytes() -> bytes:
    return viewer_js().encode("utf-8")


@lru_cache(maxsize=1)
def viewer_key() -> str:
    """A short hash of meshcat's viewer script: a page keeps one evaluated viewer per key.

    >>> len(viewer_key())
    16
    """
    return hashlib.sha256(_viewer_bytes()).hexdigest()[:16]


class ViewerBundle(ipywidgets.Widget):
    """meshcat's viewer script as one binary buffer (``source``), in a plain widget
    model with nothing to show: the kernel sends it once, and every
    ``NotebookWindow`` refers to it. ``viewer_bundle()`` gives the kernel's one.
    """

    source = traitlets.Bytes(b"").tag(sync=True)

    def __repr__(self):
        return f"<ViewerBundle: {len(self.source)} bytes>"


_bundle_lock = threading.Lock()
_bundle = None


def viewer_bundle() -> ViewerBundle:
    """The kernel's ``ViewerBundle`` (a new one if there is none or it was closed).

    >>> viewer_bundle() is viewer_bundle()
    True
    """
    global _bundle
    with _bundle_lock:
        if _bundle is None or _bundle.comm is None:
            _bundle = ViewerBundle(source=_viewer_bytes())
        return _bundle


class NotebookWindow(anywidget.AnyWidget):
    """meshcat's viewer in the output cell (an anywidget), ``height`` pixels high;
    ``controls`` shows meshcat's own control panel (hidden by default).

    Show it by making it (or the ``ArmView`` using it) a cell's last value.

    >>> from tmlib.viz import ArmView
    >>> window = NotebookWindow(height=300)
    >>> view = ArmView(window)
    >>> len(window.scene.paths()) > 10
    True
    """

    _esm = _ESM
    _viewer = traitlets.Unicode("").tag(sync=True)  # the ViewerBundle's model id
    _viewer_key = traitlets.Unicode("").tag(sync=True)
    _scene = traitlets.Dict({"seq": 0, "commands": []}).tag(sync=True)
    height = traitlets.Int(400).tag(sync=True)
    controls = traitlets.Bool(False).tag(sync=True)
    _alt = traitlets.Unicode("").tag(sync=True)  # the text alternative at the last pose

    def __init__(self, height: int = 400, *, controls: bool = False, **kwargs):
        if not isinstance(height, int) or height < 50:
            raise ValueError(f"height is a whole number of pixels >= 50, got {height!r}")
        if not isinstance(controls, bool):
            raise ValueError(f"controls is True or False, got {controls!r}")
        kwargs["controls"] = controls
        # The bundle's model is opened first, so the page has it before any view renders.
        kwargs.setdefault("_viewer", viewer_bundle().model_id)
        kwargs.setdefault("_viewer_key", viewer_key())
        kwargs.setdefault("layout", ipywidgets.Layout(width="100%", min_width=f"{MIN_WIDTH_PX}px"))
        super().__init__(height=height, **kwargs)
        self.scene = SceneState()
        self._seq = 0
        self._lock = threading.Lock()  # a drawing job's thread sends too

    def send_commands(self, commands) -> None:
        """Send ``commands`` to every view of the widget (and keep the scene).

        The batch goes to the views already showing first (it is what the
        student waits for; the whole scene is larger, and on a busy machine every
        message ahead of it delays it); then the scene goes into the widget's
        state, so a view that renders later starts from it (and one that started
        between the two catches up from it).
        """
        commands = list(commands)
        if not commands:
            return
        with self._lock:
            for c in commands:
                self.scene.apply(c)
            self._seq += 1
            self.send({"type": "commands", "seq": self._seq}, buffers=[c.data for c in commands])
            self._scene = {"seq": self._seq, "commands": [c.data for c in self.scene.commands()]}

    def describe(self, timeline) -> None:
        """Tell the view's text alternative what the arm does: ``timeline`` is
        ``[seconds, text]`` pairs from now (``tmlib.viz.describe.motion_texts``), or
        None when the arm stopped where it is. ``ArmView`` calls it.

        >>> window = NotebookWindow()
        >>> window.describe([[0.0, "base 0.0°"], [1.0, "base 5.0°"]])
        >>> window._alt
        'base 5.0°'
        >>> window.describe([[0.0]])
        Traceback (most recent call last):
        ...
        ValueError: a timeline is [seconds, text] pairs, got [[0.0]]
        """
        if timeline is not None:
            ok = isinstance(timeline, list | tuple) and all(
                isinstance(p, list | tuple)
                and len(p) == 2
                and isinstance(p[0], int | float)
                and isinstance(p[1], str)
                for p in timeline
            )
            if not ok or not timeline:
                raise ValueError(f"a timeline is [seconds, text] pairs, got {timeline!r}")
            timeline = [[float(t), text] for t, text in timeline]
        with self._lock:  # after the commands of the same move, never before them
            if timeline is not None:
                self._alt = timeline[-1][1]
            self.send({"type": "describe", "timeline": timeline})

    def beside(self) -> NotebookWindow:
        """Lay the window out beside other widgets in a row: ``PREFERRED_WIDTH`` wide
        when there is room, never under ``MIN_WIDTH_PX`` (the row should wrap, so
        that it goes below them instead). Returns the window.

        >>> NotebookWindow().beside().layout.flex
        '1 1 280px'
        """
        self.layout.flex = f"1 1 {PREFERRED_WIDTH}"
        self.layout.width = "auto"
        self.layout.min_width = f"{MIN_WIDTH_PX}px"
        return self

    def __repr__(self):
        return f"<NotebookWindow: {len(self.scene.paths())} objects, {self.height} px>"
