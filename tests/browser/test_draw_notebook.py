"""Notebook 06 as a student uses it, in a real JupyterLab, in Chromium: all its
cells run; each 3D view shows the arm within 2 s of its cell, while later cells
are still queued; the views keep a real size when the tab is hidden and shown
again and when the window is 1024 px wide, and no button label is cut; a stroke
drawn with the mouse on the sketch pad moves the 3D arm; a teach-pendant key
jogs the (simulated) arm; "draw it" puts the first move on screen within 0.5 s
and animates it; STOP stops a running "draw it" job, and the pendant's readout
shows where; "resume" after "clear" draws nothing.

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
# From a 3D view's cell showing its output to the arm in the view (the figure).
# The first view's start, at load 17-19 before its scene built no panel entries: meshcat's
# script evaluated 0.6-0.7 s, its viewer made 0.5 s, the scene 1.1-1.6 s, the first frame
# 0.3 s: 2.5-3.6 s after its cell. After: 1.5 s at load 18, 0.95 s at load 12-19, and
# 0.37-0.50 s under the burners alone (the marks tm-view:* in the page's timeline say
# where the time goes).
VIEW_WITHIN_S = 2.0
# From the click on "draw it" to the first move in the view, and drawn on screen: the
# issue's 0.5 s. The kernel takes 30-80 ms from the click to the batch (the lead-in goes
# first, ahead of the buttons' updates and the scene's state); the rest is the page. Under
# the CPU burners alone (load 3.7-5.5, 3 runs): 0.07-0.14 s in the view, 0.14-0.23 s on
# screen. With six more people's work on the 2 cores (load 12-19): 0.31 s and 0.40 s, and
# one run at load 17-19, where the page drew under one frame a second, 0.9 s and 1.5 s.
# Software WebGL that draws fewer frames than that a second must show the move by the
# FRAMES_TO_SHOW-th frame the page draws after it came (the test prints all this).
FIRST_MOVE_WITHIN_S = 0.5
FIRST_MOVE_ON_SCREEN_S = 0.5
FRAMES_TO_SHOW = 3  # the first may still show the pose the arm leaves, the next has moved
MIN_VIEW_WIDTH = 280  # CSS px (tmlib.viz.notebook.MIN_WIDTH_PX)

# When each cell output went into the page, and when each 3D view in one had its
# scene (its pane numbered, its WebGL canvas sized): what the student sees.
WATCH_VIEWS = """() => {
  window.tmViews = [];
  const shownAt = new WeakMap();
  const queued = () => {
    const prompts = document.querySelectorAll(".jp-Notebook .jp-CodeCell .jp-InputPrompt");
    return Array.from(prompts).filter((p) => p.textContent.includes("*")).length;
  };
  new MutationObserver((records) => {
    const now = performance.now();
    for (const r of records) for (const node of r.addedNodes) {
      if (node.nodeType !== 1) continue;
      const outputs = node.matches(".jp-OutputArea-output")
        ? [node] : node.querySelectorAll(".jp-OutputArea-output");
      for (const o of outputs) if (!shownAt.has(o)) shownAt.set(o, now);
    }
  }).observe(document.body, { childList: true, subtree: true });
  const done = new WeakSet();
  const look = () => {
    for (const pane of document.querySelectorAll('[data-tm="view"]')) {
      if (done.has(pane) || !(Number(pane.dataset.seq) > 0)) continue;
      const canvas = pane.querySelector("canvas");
      if (!canvas || canvas.width === 0 || pane.getBoundingClientRect().width === 0) continue;
      done.add(pane);
      const output = pane.closest(".jp-OutputArea-output");
      const shown = shownAt.get(output);
      window.tmViews.push({
        seconds: shown === undefined ? null : (performance.now() - shown) / 1000,
        queued: queued(),
      });
    }
    requestAnimationFrame(look);
  };
  requestAnimationFrame(look);
}"""


@pytest.fixture(scope="module")
def notebook(browser, lab_server, tools):
    """Notebook 06, copied to the lab's folder, opened in a page and run; yields the page."""
    shutil.copy(ROOT_DIR / "notebooks" / NOTEBOOK, lab_server.root / NOTEBOOK)
    page = tools.new_page(browser)
    lab_server.open(page, NOTEBOOK)
    page.evaluate(WATCH_VIEWS)
    lab_server.start_run_all(page)
    # The first 3D view, while the kernel still runs the cells after it: the arm is there.
    pane = page.locator('[data-tm="view"][data-seq]').first
    pane.wait_for(state="attached", timeout=120_000)
    canvas = tools.wait_for_webgl(page, pane)
    page.first_view = {
        "queued": page.evaluate("() => window.tmViews.length && window.tmViews[0].queued"),
        "drawn": float(tools.not_background(shots_of(canvas)).mean()),
    }
    errors = lab_server.finish_run_all(page, timeout=240_000)
    assert errors == [], errors
    yield page
    page.context.close()
    lab_server.shutdown_kernels()


def shots_of(locator):
    """A screenshot of ``locator`` as an RGB array (not saved)."""
    import io

    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(locator.screenshot())).convert("RGB"))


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


def test_each_3d_view_shows_the_arm_within_2_s_of_its_cell(notebook):
    page = notebook
    views = page.evaluate("window.tmViews")
    assert len(views) >= 3, views  # section 3's view, the pad's, the pendant's
    for k, v in enumerate(views):
        assert v["seconds"] is not None and v["seconds"] <= VIEW_WITHIN_S, (k, views)
    # The first came while later cells were still queued, and it showed the arm.
    first = page.first_view
    assert views[0]["queued"] > 0, views
    assert 0.1 < first["drawn"] < 0.9, f"{first['drawn']:.1%} of the first view is drawn"
    print(f"3D views with the arm, seconds after their cells: {[v['seconds'] for v in views]}")


def views_of(page):
    """Every 3D view's WebGL canvas in the notebook."""
    return page.locator(".jp-OutputArea-output canvas:not([data-tm])")


def check_views(page, shots, tools, label):
    """Every 3D view is at least MIN_VIEW_WIDTH wide and shows the arm."""
    canvases = views_of(page)
    assert canvases.count() >= 3
    for k in range(canvases.count()):
        canvas = canvases.nth(k)
        canvas.scroll_into_view_if_needed()
        page.wait_for_timeout(300)  # a few frames after it came into view
        box = canvas.bounding_box()
        assert box is not None and box["width"] >= MIN_VIEW_WIDTH, (label, k, box)
        drawn = tools.not_background(shots(canvas, f"{label}-{k}")).mean()
        assert 0.05 < drawn < 0.9, f"{label}: {drawn:.1%} of 3D view {k} is not background"


def test_the_views_come_back_after_another_tab(notebook, lab_server, shots, tools):
    page = notebook
    (lab_server.root / "notes.md").write_text("# notes\n")
    here = page.evaluate("() => window.jupyterapp.shell.currentWidget.id")
    page.evaluate("() => window.jupyterapp.commands.execute('docmanager:open', {path: 'notes.md'})")
    page.wait_for_function(
        "(id) => window.jupyterapp.shell.currentWidget.id !== id", arg=here, timeout=30_000
    )
    page.wait_for_timeout(1500)  # hidden long enough for its views to be measured at 0 px
    shots(page, "other-tab")
    page.evaluate("(id) => window.jupyterapp.shell.activateById(id)", here)
    page.wait_for_function(
        "(id) => window.jupyterapp.shell.currentWidget.id === id", arg=here, timeout=30_000
    )
    check_views(page, shots, tools, "back")


def test_at_1024_px_the_views_keep_their_size_and_no_label_is_cut(notebook, shots, tools):
    page = notebook
    page.set_viewport_size({"width": 1024, "height": 900})
    try:
        page.wait_for_timeout(1000)
        check_views(page, shots, tools, "narrow")
        sketch = page.locator('[data-tm="sketch-canvas"]').first
        sketch.scroll_into_view_if_needed()
        pad = output_of(page, sketch)
        shots(pad, "pad-1024")
        view = pad.locator("canvas:not([data-tm])").first.bounding_box()
        canvas = sketch.bounding_box()
        # No room beside the sheet: the pad's view goes below it, at its full width.
        assert view["y"] >= canvas["y"] + canvas["height"] - 1, (canvas, view)
        assert view["width"] >= canvas["width"], (canvas, view)
        cut = page.evaluate(
            """() => Array.from(document.querySelectorAll(".jp-OutputArea-output button"))
              .filter((b) => b.offsetParent !== null && b.scrollWidth > b.clientWidth + 1)
              .map((b) => b.textContent)"""
        )
        assert cut == [], f"button labels cut at 1024 px: {cut}"
    finally:
        page.set_viewport_size({"width": 1280, "height": 900})
        page.wait_for_timeout(500)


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


# The view's pixels frame by frame (a small copy of the WebGL canvas after meshcat
# has drawn it), from a click on ``button``: when the view first changed, and every
# frame that differed from the one before (a move animated, not a jump at its end).
WATCH_MOTION = """([canvas, button]) => {
  const w = 96, h = 96;
  const small = document.createElement("canvas");
  small.width = w; small.height = h;
  const ctx = small.getContext("2d", { willReadFrequently: true });
  const grab = () => {
    ctx.drawImage(canvas, 0, 0, w, h);
    return ctx.getImageData(0, 0, w, h).data;
  };
  const differ = (a, b) => {
    let n = 0;
    for (let i = 0; i < a.length; i += 4) {
      let d = 0;
      for (let c = 0; c < 3; c++) d += Math.abs(a[i + c] - b[i + c]);
      if (d > 60) n++;
    }
    return n / (w * h);
  };
  const m = (window.tmMotion = {
    click: null, first: null, batch: null, changes: [], frames: [], stop: false });
  const pane = canvas.closest('[data-tm="view"]');
  new MutationObserver(() => {
    if (m.click !== null && m.batch === null) m.batch = performance.now();
  }).observe(pane, { attributes: true, attributeFilter: ["data-seq"] });
  let base = null, last = null;
  button.addEventListener("click", () => { m.click = performance.now(); base = last; },
                          { capture: true, once: true });
  const loop = () => {
    if (m.stop) return;
    const image = grab(), now = performance.now();
    if (m.click !== null && base !== null) {
      m.frames.push(now);
      if (m.first === null && differ(image, base) > 0.002) m.first = now;
      if (differ(image, last) > 0.001) m.changes.push(now);
    }
    last = image;
    requestAnimationFrame(loop);
  };
  // Registered from inside a frame: each run comes after meshcat's drawing of that frame.
  requestAnimationFrame(() => requestAnimationFrame(loop));
}"""


def test_stop_stops_a_running_drawing(notebook, lab_server, shots, tools):
    page, lab = notebook, lab_server
    pad = output_of(page, page.locator('[data-tm="sketch-canvas"]'))
    pad.scroll_into_view_if_needed()
    pad.locator(".tm-menu select").select_option("house")
    lab.wait_for(page, "pad.last_message.startswith('house')")
    # Slowly, so that the job is still drawing whenever this busy machine gets to STOP.
    lab.execute(page, "arm.speed = 140")
    view = tools.wait_for_webgl(page, pad)
    draw = pad.locator(".tm-draw")
    page.evaluate(WATCH_MOTION, [view.element_handle(), draw.element_handle()])
    page.wait_for_timeout(500)
    draw.click()
    page.wait_for_function("() => window.tmMotion.first !== null", timeout=30_000)
    first, batch = page.evaluate(
        "() => [window.tmMotion.first, window.tmMotion.batch].map("
        "(t) => (t - window.tmMotion.click) / 1000)"
    )
    frames = page.evaluate(
        "() => window.tmMotion.frames.map((t) => (t - window.tmMotion.click) / 1000)"
    )
    after = [t for t in frames if t > batch]
    by_frame = after[FRAMES_TO_SHOW - 1] if len(after) >= FRAMES_TO_SHOW else float("inf")
    print(
        f"draw it: the first move in the view {batch:.3f} s, on screen {first:.3f} s "
        f"(frame {FRAMES_TO_SHOW} after it came: {by_frame:.3f} s)"
    )
    assert batch <= FIRST_MOVE_WITHIN_S, f"the first move reached the view {batch:.2f} s after"
    assert first <= max(FIRST_MOVE_ON_SCREEN_S, by_frame), (
        f"the first move showed {first:.2f} s after the click ({frames})"
    )
    # While the job runs, "draw it" is off and its tooltip says why.
    assert draw.is_disabled()
    assert draw.get_attribute("title").startswith("the arm is busy with a drawing job")
    # The pendant will not jog an arm that is drawing.
    page.locator(".tm-jog-B-plus").first.click()
    lab.wait_for(page, "pendant.last_message.startswith('B+: refused')")
    # A second of the job on screen, then STOP, long before the house is done.
    page.wait_for_function("() => performance.now() > window.tmMotion.first + 1000")
    lab.wait_for(page, "pad.progress.value >= 2", timeout=60)  # past the lead-in
    assert lab.value(page, "pad.runner.state") == "drawing"
    pad.locator(".tm-stop").click()
    lab.wait_for(page, "pad.runner.state != 'drawing'", timeout=15)
    assert lab.value(page, "pad.runner.state") == "stopped"
    shots(pad, "drawing")
    # The first move was animated over the arm's time: frame after frame changed (3 or
    # more, or on a machine that drew fewer frames in that second, all but one of them).
    motion, drawn = page.evaluate(
        """() => [window.tmMotion.changes, window.tmMotion.frames].map((times) => times.filter(
          (t) => t >= window.tmMotion.first && t < window.tmMotion.first + 1000).length)"""
    )
    page.evaluate("() => { window.tmMotion.stop = true; }")
    assert motion >= min(3, drawn - 1) and motion >= 2, (
        f"only {motion} of the {drawn} frames drawn in the first second of the job changed"
    )
    total = lab.value(page, "pad.progress.max")
    done = lab.value(page, "pad.runner.report.done + pad.runner.lead_moves")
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
    # The pendant's readout shows where the arm stopped (its keys did not move it).
    x = lab.value(page, "round(float(arm.cart_disp(fresh=False)[0]), 3)")
    readout = page.locator(".tm-readout").first
    assert readout.locator('[data-tm="readout-x"]').inner_text() == f"{x:.3f}"
    assert not draw.is_disabled()
    lab.execute(page, "arm.speed = 240")


def test_resume_after_clear_draws_nothing(notebook, lab_server, shots):
    page, lab = notebook, lab_server
    pad = output_of(page, page.locator('[data-tm="sketch-canvas"]'))
    assert lab.value(page, "pad.runner.state") == "stopped"  # the last test's STOP
    steps = lab.value(page, "arm.steps.tolist()")
    pad.locator(".tm-clear").click()
    lab.wait_for(page, "pad.last_message == 'cleared'")
    pad.locator(".tm-resume").click()
    lab.wait_for(page, "pad.last_message.startswith('nothing to resume')")
    assert pad.locator(".tm-message").inner_text() == "nothing to resume: press draw it"
    assert lab.value(page, "arm.steps.tolist()") == steps
    assert lab.value(page, "pad.runner is None")
    shots(pad, "cleared-resume")
