"""The Teachmover in 3D with meshcat: the arm, the calibration sheet, ink, animations.

``ArmView`` draws the arm and poses it from joint angles or motor registers;
it sends meshcat commands to one or more windows at once:

* ``NotebookWindow``: the viewer in the output cell (an anywidget, no server);
* ``ServerWindow``: the viewer in a separate browser tab, served on 127.0.0.1;
* ``RecordingWindow``: keeps the commands (tests, headless runs) and writes a
  self-contained HTML file.

Every uuid is derived from its scene path, so the same scene gives the same
bytes on every run.

In a notebook::

    from tmlib.viz import ArmView, NotebookWindow
    view = ArmView(NotebookWindow())
    view                                        # the 3D view, in this cell
    view.show_cart([5, 0, 0, -90, 0, 0])        # Cal Pt: the pen on the sheet
    view.animate_steps(registers, fps=30)       # a drawing job, inking as it goes

>>> from tmlib.viz import ArmView, RecordingWindow
>>> view = ArmView(RecordingWindow())
>>> view.show_named("Cal Pt--")
>>> view.tool_point().round(2) + 0
array([2., 0., 3.])
"""

from .model import PART_NAMES, SIZES, arm_transforms, steps_transforms
from .scene import ArmView
from .windows import RecordingWindow, ServerWindow

__all__ = [
    "ArmView",
    "NotebookWindow",
    "ServerWindow",
    "RecordingWindow",
    "arm_transforms",
    "steps_transforms",
    "PART_NAMES",
    "SIZES",
]


def __getattr__(name):
    # anywidget (and ipywidgets with it) loads only when the widget is asked for.
    if name == "NotebookWindow":
        from .notebook import NotebookWindow

        return NotebookWindow
    raise AttributeError(f"module 'tmlib.viz' has no attribute {name!r}")
