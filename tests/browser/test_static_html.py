"""The static HTML page of a scene (``RecordingWindow.to_html``, and what the
headless ``python -m tmlib draw ... --html`` writes) in Chromium: the viewer draws
the arm and its ink, with no server and no network."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tmlib import kinematics
from tmlib.viz import ArmView, RecordingWindow

# The page's viewer is its global `viewer`: hide or show one scene path, draw a frame.
SET_VISIBLE = """([path, visible]) => {
  viewer.set_property(path.split("/").filter(Boolean), "visible", visible);
  viewer.set_dirty();
}"""
# Stop the animation at a time (seconds; its end if none); return its duration.
# A drawing job's ink shows as the pen gets there.
SEEK = """(time) => {
  const a = viewer.animator;
  a.pause();
  a.seek(time === null ? a.duration : time);
  return a.duration;
}"""
INK_RGB = np.array([0x0D, 0x1B, 0x8C])  # tmlib.viz.scene's ink colour


def written_page(tmp_path, name, build):
    view = ArmView(RecordingWindow())
    build(view)
    path = tmp_path / f"{name}.html"
    view.window.to_html(path)
    return path


def square(view):
    """The arm at Cal Pt over an inked 3-inch square."""
    view.show_named("Cal Pt")
    view.add_ink([[4, -1.5], [4, 1.5], [7, 1.5], [7, -1.5], [4, -1.5]])


def stroke_job(view):
    """A recorded job, animated: the pen draws a zigzag across the sheet in 1 s."""
    corners = [[4, -4], [8, -2], [4, 0], [8, 2], [4, 4]]
    registers = kinematics.cart_cmd([[x, y, 0, -90, 0, 0] for x, y in corners])
    view.animate_steps(registers, fps=40, between=9)


def look(page, shots, tools, path, label):
    """Open ``path``; screenshots of the canvas as it is, without the arm, without ink."""
    page.goto(path.as_uri())
    canvas = tools.wait_for_webgl(page, page.locator("#meshcat-pane"))
    duration = page.evaluate(SEEK, None)
    page.wait_for_timeout(300)
    views = {"scene": shots(canvas, f"{label}-scene")}
    for part in ("arm", "ink"):
        page.evaluate(SET_VISIBLE, [f"/teachmover/{part}", False])
        page.wait_for_timeout(300)
        views[f"no-{part}"] = shots(canvas, f"{label}-without-{part}")
        page.evaluate(SET_VISIBLE, [f"/teachmover/{part}", True])
    return views, duration


def check_arm_and_ink(views, tools, page):
    scene = views["scene"]
    h, w, _ = scene.shape
    assert (h, w) == (900, 1280)  # the page fills the viewport
    drawn = tools.not_background(scene).mean()
    assert 0.1 < drawn < 0.9, f"{drawn:.1%} of the canvas is not background"
    arm = tools.changed(scene, views["no-arm"])
    assert arm.mean() > 0.01, f"hiding the arm changed {arm.mean():.2%} of the canvas"
    ink = tools.changed(scene, views["no-ink"])
    assert ink.sum() > 150, f"hiding the ink changed {ink.sum()} pixels"
    # Each of those pixels moved toward the ink's colour: a line a pixel wide blends
    # ink with the paper under it, so the change points from the paper to the ink.
    paper = views["no-ink"][ink].astype(float)
    moved, toward = scene[ink] - paper, INK_RGB - paper
    cos = (moved * toward).sum(axis=1) / (
        np.linalg.norm(moved, axis=1) * np.linalg.norm(toward, axis=1) + 1e-9
    )
    assert (cos > 0.9).mean() > 0.9, f"only {(cos > 0.9).mean():.0%} of it is ink-coloured"
    assert not ink[: h // 3].any(), "ink in the top third of the view, above the table"
    assert page.console.errors == []


def test_page_shows_the_arm_and_its_ink(page, shots, tools, tmp_path):
    views, _ = look(page, shots, tools, written_page(tmp_path, "square", square), "square")
    check_arm_and_ink(views, tools, page)


def ink_at(page, shots, tools, label, time):
    """The animation stopped at ``time`` (seconds): the pixels its ink covers then."""
    page.evaluate(SEEK, time)
    page.wait_for_timeout(300)
    canvas = page.locator("#meshcat-pane canvas")
    scene = shots(canvas, f"{label}-at-{time:g}s")
    page.evaluate(SET_VISIBLE, ["/teachmover/ink", False])
    page.wait_for_timeout(300)
    ink = tools.changed(scene, shots(canvas, f"{label}-at-{time:g}s-without-ink"))
    page.evaluate(SET_VISIBLE, ["/teachmover/ink", True])
    return scene, ink


def test_an_animated_job_ends_with_its_ink(page, shots, tools, tmp_path):
    path = written_page(tmp_path, "stroke", stroke_job)
    views, duration = look(page, shots, tools, path, "stroke")
    assert duration == pytest.approx(1.0, abs=0.05)
    check_arm_and_ink(views, tools, page)
    start, ink = ink_at(page, shots, tools, "stroke", 0)
    assert ink.sum() < 10, f"{ink.sum()} pixels of ink before the pen drew any"
    assert tools.changed(start, views["scene"]).mean() > 0.002, "the arm did not go back"


def test_the_draw_command_writes_a_page_with_the_arm_and_the_house(page, shots, tools, tmp_path):
    root = Path(__file__).resolve().parents[2]
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")])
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
    assert f"HTML written: {path}" in run.stdout
    views, duration = look(page, shots, tools, path, "house")
    assert duration > 2  # seconds of animation: 39 moves
    check_arm_and_ink(views, tools, page)
    # The house is 4 inches square on the sheet: its ink spans a good part of the view.
    ys, xs = np.nonzero(tools.changed(views["scene"], views["no-ink"]))
    width, height = np.ptp(xs), np.ptp(ys)
    assert width > 60 and height > 30, (width, height)
    # The ink appears as the pen gets there: none at the start, some half-way.
    end = tools.changed(views["scene"], views["no-ink"]).sum()
    assert ink_at(page, shots, tools, "house", 0)[1].sum() < 10
    half = ink_at(page, shots, tools, "house", round(duration / 2, 1))[1].sum()
    assert 0.2 * end < half < 0.9 * end, (half, end)
