"""``AccessibleNames``: accessible names and a visible focus for the controls of a widget.

ipywidgets draws real ``<button>`` elements, reachable with Tab, but gives them
no ``aria-label``: a screen reader reads the pendant's "−" key as "minus",
whatever joint it moves. This small anywidget sits (unseen) inside a box marked
with the class ``tm-a11y``; in the browser it finds the box's controls by their
``tm-<name>`` classes and gives each its name, makes the message lines polite
live regions (``role="status"``: a screen reader says what the widget says), and
puts a focus ring on every control of the box (``FOCUS_CSS``: 3 px of blue with a
white halo, at least 3:1 against the button and against the page). Controls that
render later (ipywidgets builds a box's children one by one) are named as they
come.

One of them serves every box of a kernel (``accessible_names()``: the same widget
is a child of each box, with a view in each), so a page has one more widget model
to start, not one per pad and pendant: a busy page gives each model 2 s to start,
and a cell of its own would be one more to miss it.

Stable hook for browser tests: the element the widget renders has
``data-tm="a11y"`` and ``data-named``, the number of controls it has named.

>>> names = AccessibleNames(names={"tm-undo": "undo"}, live=["tm-message"])
>>> names.names, names.live, names.layout.display
({'tm-undo': 'undo'}, ['tm-message'], 'none')
"""

from __future__ import annotations

import json
import threading

import anywidget
import ipywidgets
import traitlets

from ..viz.js import STYLE_ONCE

__all__ = ["AccessibleNames", "accessible_names", "FOCUS_CSS", "ROOT_CLASS"]

#: The class of the box whose controls an ``AccessibleNames`` inside it names.
ROOT_CLASS = "tm-a11y"
#: The focus ring: keyboard focus only (``:focus-visible``), not a mouse click's.
#: #0b57d0 is 6.6:1 against white; the white halo keeps it clear of a coloured button.
#: A canvas as large as its cell gets its ring inside its edge, where nothing clips it.
FOCUS_CSS = f"""
.{ROOT_CLASS} button:focus-visible, .{ROOT_CLASS} select:focus-visible,
.{ROOT_CLASS} input:focus-visible, .{ROOT_CLASS} [tabindex]:focus-visible {{
  outline: 3px solid #0b57d0 !important;
  outline-offset: 2px !important;
  box-shadow: 0 0 0 2px #ffffff !important;
}}
.{ROOT_CLASS} canvas[tabindex]:focus-visible {{
  outline-offset: -3px !important;
  box-shadow: none !important;
}}
"""

_ESM = (
    STYLE_ONCE
    + r"""
const CSS = __CSS__;
const ROOT = __ROOT__;


function render({ model, el }) {
  el.dataset.tm = "a11y";
  el.dataset.named = "0";
  styleOnce("tm-a11y-style", CSS);
  let observer = null, closed = false;

  function name(root) {
    let named = 0;
    for (const [cls, label] of Object.entries(model.get("names"))) {
      for (const node of root.getElementsByClassName(cls)) {
        if (node.getAttribute("aria-label") !== label) node.setAttribute("aria-label", label);
        named += 1;
      }
    }
    for (const cls of model.get("live")) {
      for (const node of root.getElementsByClassName(cls)) {
        if (node.getAttribute("role") !== "status") node.setAttribute("role", "status");
      }
    }
    el.dataset.named = String(named);
  }

  // The view is put in its box after it renders: wait until it is in the page.
  function attach() {
    if (closed) return;
    const root = el.isConnected ? el.closest("." + ROOT) : null;
    if (!root) {
      setTimeout(attach, 50);
      return;
    }
    name(root);
    observer = new MutationObserver(() => name(root));
    observer.observe(root, { childList: true, subtree: true });
  }
  attach();

  return () => {
    closed = true;
    if (observer) observer.disconnect();
  };
}

export default { render };
"""
)
_ESM = _ESM.replace("__CSS__", json.dumps(FOCUS_CSS)).replace("__ROOT__", json.dumps(ROOT_CLASS))


class AccessibleNames(anywidget.AnyWidget):
    """Names the controls of the ``tm-a11y`` box it is put in: ``names`` maps a control's
    class (``tm-undo``...) to its ``aria-label``; the elements of the classes in ``live``
    become polite live regions. It shows nothing itself.

    >>> AccessibleNames(names={"tm-stop": "STOP"}).live
    []
    """

    _esm = _ESM
    names = traitlets.Dict({}).tag(sync=True)
    live = traitlets.List([]).tag(sync=True)

    def __init__(self, **kwargs):
        kwargs.setdefault("layout", ipywidgets.Layout(display="none"))
        super().__init__(**kwargs)


_shared_lock = threading.Lock()
_shared = None


def accessible_names(names: dict, live=("tm-message",)) -> AccessibleNames:
    """The kernel's one ``AccessibleNames`` (a new one if there is none or it was closed),
    knowing ``names`` and ``live`` as well as what it knew.

    >>> a = accessible_names({"tm-undo": "undo"})
    >>> b = accessible_names({"tm-stop": "STOP"})
    >>> a is b, {"tm-stop", "tm-undo"} <= set(b.names), b.live
    (True, True, ['tm-message'])
    """
    global _shared
    with _shared_lock:
        if _shared is None or _shared.comm is None:
            _shared = AccessibleNames(names=dict(names), live=list(live))
        if not (names.items() <= _shared.names.items() and set(live) <= set(_shared.live)):
            _shared.names = {**_shared.names, **names}
            _shared.live = sorted({*_shared.live, *live})
        return _shared
