"""The widgets' accessibility, kernel side: every button named, the 3D view in words.

What the browser does with these (the names given, the keys, the live regions) is
checked in Chromium by ``tests/browser/test_keyboard.py`` and ``test_accessibility.py``.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest

from tmlib import Teachmover, joints, kinematics
from tmlib.viz import ArmView, NotebookWindow
from tmlib.viz.describe import motion_texts, pose_text
from tmlib.widgets import SketchPad, TeachPendant
from tmlib.widgets.a11y import _ESM as A11Y_ESM
from tmlib.widgets.a11y import ROOT_CLASS, AccessibleNames
from tmlib.widgets.canvas import CANVAS_ESM, KEYBOARD_HELP


def buttons(widget):
    """Every ipywidgets Button inside ``widget``."""
    import ipywidgets as w

    found, todo = [], [widget]
    while todo:
        x = todo.pop()
        if isinstance(x, w.Button):
            found.append(x)
        todo += list(getattr(x, "children", ()))
    return found


def names_of(widget) -> dict:
    (names,) = [c for c in widget.children if isinstance(c, AccessibleNames)]
    return names.names


@pytest.fixture
def arm():
    with Teachmover("teachmover://sim?timescale=0") as arm:
        yield arm


def test_every_button_of_the_pad_and_the_pendant_has_a_name(arm):
    for widget in (SketchPad(arm, ArmView()), TeachPendant(arm)):
        assert ROOT_CLASS in widget._dom_classes
        names = names_of(widget)
        for b in buttons(widget):
            (cls,) = [c for c in b._dom_classes if c.startswith("tm-")]
            assert names[cls], cls
            if b.description.isalpha() or " " in b.description:
                assert names[cls] == b.description  # the words on it
    pendant_names = names_of(TeachPendant(arm))
    assert pendant_names["tm-jog-S-minus"] == "S minus, shoulder"
    assert pendant_names["tm-jog-P-plus"] == "P plus, pitch"
    assert len({v for k, v in pendant_names.items() if k.startswith("tm-jog")}) == 12


def test_the_message_lines_are_live_regions(arm):
    for widget in (SketchPad(arm, ArmView()), TeachPendant(arm)):
        (names,) = [c for c in widget.children if isinstance(c, AccessibleNames)]
        assert names.live == ["tm-message"]
        assert names.layout.display == "none"  # it shows nothing itself


def test_one_widget_names_every_box(arm):
    """One model for the page to start, however many pads and pendants it shows."""
    boxes = [SketchPad(arm, ArmView()), TeachPendant(arm), SketchPad(view=ArmView())]
    assert len({id(box.names) for box in boxes}) == 1
    closed = boxes[0].names
    closed.close()  # a closed one is replaced
    assert TeachPendant(arm).names is not closed


def test_the_pads_canvas_knows_where_its_sheet_is():
    pad = SketchPad(view=ArmView())
    assert pad.canvas.origin == [2.0, 5.5]  # US letter: the near edge x, the left edge y
    assert pad.canvas.help == KEYBOARD_HELP
    # The cross's words use this origin: the calibration mark is Cal Pt (5, 0).
    (mx, my), ppi = pad.canvas.mark, pad.canvas.ppi
    near, left = pad.canvas.origin
    assert (near + (pad.canvas.height - my) / ppi, left - mx / ppi) == (5.0, 0.0)


def test_the_javascript_parses(tmp_path):
    node = shutil.which("node")
    if node is None:  # a declared dependency of the tests (.ci/run installs it)
        pytest.fail("this test needs Node.js to parse JavaScript: apt-get install nodejs")
    module = tmp_path / "a11y.mjs"
    module.write_text(A11Y_ESM, encoding="utf-8")
    done = subprocess.run([node, "--check", str(module)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_keys_the_canvas_answers_are_the_ones_its_help_names():
    for key in ("ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown", '" "', '"Enter"', '"Escape"'):
        assert key in CANVAS_ESM
    for words in ("arrow keys", "Shift", "Space", "Enter", "Escape", "Tab"):
        assert words in KEYBOARD_HELP
    # Only the mouse's messages: the kernel cannot tell the two apart.
    assert set(re.findall(r'model\.send\(\{ type: "(\w+)"', CANVAS_ESM)) == {"down", "move", "up"}


# --- the 3D view in words ----------------------------------------------------------------


def test_a_pose_in_words_has_every_joint_and_the_pen():
    q = joints.steps_to_angles(kinematics.named_pose_steps("Cal Pt"))
    text = pose_text(q)
    angles = [float(v) for v in re.findall(r"(-?[\d.]+)°", text)]
    assert angles == pytest.approx(np.degrees(q[:5]), abs=0.05)
    assert "on the paper" in text and "hand open 0.00 in" in text
    x, y, z = (float(v) for v in re.search(r"x (\S+), y (\S+), z (\S+) in", text).groups())
    assert (x, y, z) == pytest.approx(kinematics.forward(q)[:3], abs=0.005 + 0.003)
    assert "-0.0" not in text  # "minus zero" is not said
    lifted = q.copy()
    lifted[1] += 0.05
    assert "above the paper" in pose_text(lifted)


def test_an_animation_in_words_is_a_timeline_one_second_apart():
    q = np.linspace([0, 0.8, -0.6, -1.2, 0, 0], [1.0, 0.8, -0.6, -1.2, 0, 1.0], 151)  # 5 s
    timeline = motion_texts(q, 30)
    assert [t for t, _ in timeline] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    assert timeline[-1][1] == pose_text(q[-1])
    # Standing still: one text, however many frames.
    assert len(motion_texts(np.tile(q[0], (90, 1)), 30)) == 1
    for bad, what in [((q, 0), "fps"), ((q[:, :5], 30), "frames"), ((q, 30, -1), "every")]:
        with pytest.raises(ValueError, match=what):
            motion_texts(*bad)


def test_a_notebook_view_is_told_each_pose_and_move():
    window = NotebookWindow()
    view = ArmView(window)
    view.show_named("Cal Pt")
    assert window._alt == pose_text(view.pose)
    q = np.linspace(view.pose, view.pose + [0.5, 0, 0, 0, 0, 0], 61)
    view.animate(q, fps=30)
    assert window._alt == pose_text(q[-1])  # the state: where the move ends
    with pytest.raises(ValueError, match="controls is True or False"):
        NotebookWindow(controls="yes")
    assert NotebookWindow().controls is False and NotebookWindow(controls=True).controls
