"""axe-core, in Chromium, on the course's own pages and widgets: no violation of impact
serious or critical.

* the page ``tmlib draw --html`` writes (all of it is ours);
* the widgets inside JupyterLab (the sketch pad, the teach pendant, the 3D view with
  its text alternative), at rest and with the keyboard drawing on the sheet: the
  scan is scoped to the output areas of the cells that show them, since JupyterLab's
  own chrome is not the course's to fix;
* and, first, a page made to fail, so a silent engine cannot pass.

meshcat's own control panel (dat.gui, ``.dg``: the scene tree's visibility
checkboxes and an animation select, none labelled, none reachable with the
keyboard) is third-party code inside the 3D view. In the course's notebook views it
is hidden (``NotebookWindow(controls=False)``, the default: the widgets are how a
student drives the arm), so the widgets' scan takes in all of the output areas and
checks that the panel is there but not shown. The page ``tmlib draw --html`` writes
keeps it, as there it is the only way to replay the recording: that scan leaves it
out, and ``test_meshcats_own_panel_is_not_yet_labelled`` records what axe finds in it
(a strict expected failure: when the panel is labelled, it fails, and the exclusion
goes).

The kiosk page is scanned in ``test_kiosk.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT_DIR = Path(__file__).resolve().parents[2]
MESHCAT_PANEL = ".dg.main"  # meshcat's dat.gui control panel (third-party)


def test_axe_finds_what_it_should(page, axe):
    page.set_content('<html lang="en"><title>t</title><main><button></button></main></html>')
    found = {v["id"] for v in axe(page)}
    assert "button-name" in found


def test_the_draw_commands_page(page, axe, tools, tmp_path, shots):
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT_DIR), os.environ.get("PYTHONPATH", "")])
    )
    path = tmp_path / "house.html"
    run = subprocess.run(
        [sys.executable, "-m", "tmlib", "draw", "house", "--port", "sim", "--html", str(path)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr
    page.goto(path.as_uri())
    tools.wait_for_webgl(page, page.locator("#meshcat-pane"))
    shots(page, "house")
    problems = axe(page, exclude=[MESHCAT_PANEL])
    assert problems == [], problems
    # meshcat's panel: what the strict expected failure below stands for.
    assert {v["id"] for v in axe(page, include=[MESHCAT_PANEL])} == {"label", "select-name"}


@pytest.mark.xfail(
    strict=True,
    reason="meshcat's dat.gui panel (kept in the static page, to replay the recording) "
    "has unlabelled checkboxes and an unnamed select",
)
def test_meshcats_own_panel_is_not_yet_labelled(page, axe, tmp_path):
    from tmlib.viz import ArmView, RecordingWindow

    view = ArmView(RecordingWindow())
    view.show_named("Cal Pt")
    path = tmp_path / "arm.html"
    view.window.to_html(path)
    page.goto(path.as_uri())
    page.locator(MESHCAT_PANEL).first.wait_for(state="attached")
    assert axe(page, include=[MESHCAT_PANEL]) == []


WIDGETS = """\
from tmlib import Teachmover
from tmlib.widgets import SketchPad, TeachPendant
arm = Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--", pose="Cal Pt--")
pad = SketchPad(arm)
pad
"""
PENDANT = "pendant = TeachPendant(arm, pad.view)\npendant"


def test_the_widgets_in_jupyterlab(page, lab, axe, tools, shots):
    tools.write_notebook(lab.root / "widgets.ipynb", [WIDGETS, PENDANT])
    lab.open(page, "widgets.ipynb")
    assert lab.run_all(page) == []
    outputs = page.locator(".jp-Cell-outputArea")
    page.locator('[data-tm="sketch-canvas"]').wait_for()
    page.locator(".tm-jog-B-plus").wait_for()
    tools.wait_for_webgl(page, outputs.first)
    tools.wait_for_names(page)
    shots(page, "widgets")
    # meshcat's own panel is in each view, and hidden there.
    panels = outputs.locator(MESHCAT_PANEL)
    assert panels.count() == 2
    assert not any(panels.nth(k).is_visible() for k in range(panels.count()))
    # Our elements only: the output areas of the two cells, not JupyterLab around them.
    problems = axe(page, include=[".jp-Cell-outputArea"])
    assert problems == [], json.dumps(problems, indent=1)
    # And with the keyboard drawing on the sheet: its cross said, the pen down.
    page.locator(".tm-stop").first.focus()
    page.keyboard.press("Tab")
    page.keyboard.press("Space")
    page.keyboard.press("Shift+ArrowRight")
    page.locator('[data-tm="sketch-canvas"][data-pen="down"]').wait_for()
    shots(page, "keyboard")
    problems = axe(page, include=[".jp-Cell-outputArea"])
    assert problems == [], json.dumps(problems, indent=1)
