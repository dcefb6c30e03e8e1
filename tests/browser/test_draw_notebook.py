"""Notebook 06 as a student uses it, in a real JupyterLab, in Chromium: all its
cells run; its 3D views show the arm; a stroke drawn with the mouse on the sketch
pad moves the 3D arm; a teach-pendant key jogs the (simulated) arm; STOP stops a
running "draw it" job.

The notebook runs once for the module (Run > Run All Cells); the tests share it
and each checks what changed from where the last one left off.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

ROOT_DIR = Path(__file__).resolve().parents[2]
NOTEBOOK = "06_draw.ipynb"
PAD = (550, 425)  # the sketch canvas' own pixels: US letter at 50 px an inch


@pytest.fixture(scope="module")
def notebook(browser, lab_server, tools):
    """Notebook 06, copied to the lab's folder, opened in a page and run; yields the page."""
    shutil.copy(ROOT_DIR / "notebooks" / NOTEBOOK, lab_server.root / NOTEBOOK)
    page = tools.new_page(browser)
    lab_server.open(page, NOTEBOOK)
    errors = lab_server.run_all(page, timeout=240_000)
    assert errors == [], errors
    yield page
    page.context.close()
    lab_server.shutdown_kernels()


def output_of(page, locator):
    """The output (of a cell) that holds ``locator``."""
    return page.locator(".jp-OutputArea-output").filter(has=locator).first


def view_canvas(page, tools, widget):
    """The 3D view's WebGL canvas in the output holding ``widget``."""
    return tools.wait_for_webgl(page, output_of(page, widget))


def test_every_3d_view_shows_the_scene(notebook, shots, tools):
    page = notebook
    outputs = page.locator(".jp-OutputArea-output").filter(
        has=page.locator("canvas:not([data-tm])")
    )
    assert outputs.count() >= 3  # section 3's view, the pad's, the pendant's
    for k in range(outputs.count()):
        canvas = tools.wait_for_webgl(page, outputs.nth(k))
        drawn = tools.not_background(shots(canvas, f"view-{k}")).mean()
        assert 0.1 < drawn < 0.9, f"{drawn:.1%} of 3D view {k} is not background"


def test_a_mouse_stroke_moves_the_arm(notebook, lab_server, shots, tools):
    page, lab = notebook, lab_server
    sketch = page.locator('[data-tm="sketch-canvas"]').first
    sketch.scroll_into_view_if_needed()
    assert sketch.bounding_box()["width"] >= PAD[0]
    view = view_canvas(page, tools, sketch)
    before = shots(view, "view-before")
    drawn = tools.not_background(before).mean()
    assert 0.1 < drawn < 0.9, f"{drawn:.1%} of the pad's 3D view is not background"
    shots(page, "lab")
    pose_before = np.array(lab.value(page, "pad.view.pose.tolist()"))

    # From Cal Pt (pad 275, 275) one inch away from the base and one to the arm's right.
    tools.drag(page, sketch, [(275 + t, 275 - t) for t in np.linspace(0, 50, 11)], PAD)
    assert lab.wait_for(page, "len(pad.model.strokes) == 1")
    page.wait_for_function("(c) => c.dataset.strokes === '1'", arg=sketch.element_handle())
    shots(sketch, "sketch")
    stroke = np.array(lab.value(page, "pad.model.sheet_strokes()[0].tolist()"))
    assert stroke[0] == pytest.approx([5, 0], abs=0.02)
    assert stroke[-1] == pytest.approx([6, -1], abs=0.02)
    # The view follows the stroke (an animation) and ends with the pen lifted above its end.
    page.wait_for_timeout(2000)
    after = shots(view, "view-after")
    pose_after = np.array(lab.value(page, "pad.view.pose.tolist()"))
    assert np.abs(pose_after - pose_before).max() > 0.3, (pose_before, pose_after)
    tip = lab.value(page, "pad.view.tool_point().tolist()")
    assert tip == pytest.approx([6, -1, 0.5], abs=0.03)
    moved = tools.changed(before, after).mean()
    assert moved > 0.01, f"the stroke changed {moved:.2%} of the 3D view"
    assert "stroke 1" in lab.value(page, "pad.last_message")


def test_a_pendant_key_jogs_the_arm(notebook, lab_server, shots, tools):
    page, lab = notebook, lab_server
    key = page.locator(".tm-jog-B-plus").first
    key.scroll_into_view_if_needed()
    view = view_canvas(page, tools, key)
    # The view may still show a stroke the pad followed: pose it where the arm is.
    lab.execute(page, "pad.view.show_steps(arm.steps)")
    page.wait_for_timeout(300)
    before = shots(view, "view-before")
    steps = np.array(lab.value(page, "arm.steps.tolist()"))
    base = lab.value(page, "pad.view.pose[0]")
    key.click()
    lab.wait_for(page, "pendant.last_message.startswith('B+')")
    page.wait_for_timeout(500)
    after = shots(view, "view-after")
    shots(output_of(page, key), "pendant")
    moved = np.array(lab.value(page, "arm.steps.tolist()")) - steps
    assert moved.tolist() == [98, 0, 0, 0, 0, 0]  # B+: 5 degrees of the base
    assert lab.value(page, "pendant.last_message") == "B+: moved [98, 0, 0, 0, 0, 0] half-steps"
    # The readout under the keys shows where the tip went: to the arm's left (+y).
    y = lab.value(page, "pendant.model.readout()['y']")
    assert 1.5 < y < 1.6
    assert f"{y:.3f}" in output_of(page, key).locator(".tm-readout").inner_text()
    # The pendant posed the 3D view too: the base turned by the jog.
    turned = lab.value(page, "pad.view.pose[0]") - base
    assert turned == pytest.approx(np.radians(5), abs=0.003)
    changed = tools.changed(before, after).mean()
    assert changed > 0.005, f"the jog changed {changed:.2%} of the 3D view"


def test_stop_stops_a_running_drawing(notebook, lab_server, shots, tools):
    page, lab = notebook, lab_server
    pad = output_of(page, page.locator('[data-tm="sketch-canvas"]'))
    pad.scroll_into_view_if_needed()
    pad.locator(".tm-menu select").select_option("house")
    lab.wait_for(page, "pad.last_message.startswith('house')")
    pad.locator(".tm-draw").click()
    total = lab.wait_for(page, "pad.progress.value >= 1 and pad.progress.max", timeout=60)
    assert lab.value(page, "pad.runner.state") == "drawing"
    # The pendant will not jog an arm that is drawing.
    page.locator(".tm-jog-B-plus").first.click()
    lab.wait_for(page, "pendant.last_message.startswith('B+: refused')")
    shots(pad, "drawing")

    pad.locator(".tm-stop").click()
    lab.wait_for(page, "pad.runner.state != 'drawing'", timeout=15)
    assert lab.value(page, "pad.runner.state") == "stopped"
    done = lab.value(page, "pad.runner.report.done")
    assert 1 <= done < total
    assert lab.value(page, "pad.last_message").startswith(f"stopped by STOP after {done} of")
    view = tools.wait_for_webgl(page, pad)
    steps = lab.value(page, "arm.steps.tolist()")
    first = shots(view, "stopped")
    page.wait_for_timeout(1500)
    assert lab.value(page, "arm.steps.tolist()") == steps, "the arm still moves after STOP"
    still = tools.changed(first, shots(view, "stopped-later")).mean()
    assert still < 0.0005, f"the 3D view changed {still:.2%} after STOP"
    assert pad.locator(".tm-message").inner_text().startswith("stopped by STOP")
    shots(pad, "pad-stopped")
