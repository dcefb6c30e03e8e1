"""The widgets from the keyboard, in JupyterLab in Chromium, as a student without a mouse
(or with a screen reader) uses them:

* a stroke drawn on the sketch pad with the keys only reaches the kernel as the mouse's
  would, and "draw it" (pressed with Enter) draws it on the simulated arm;
* Tab goes through the pad's buttons, its sheet and every key of the teach pendant in
  the order they are read, each with its accessible name and a visible focus ring;
* the 3D view's text alternative says the arm's pose, changes when the arm moves, and
  is written no more often than its throttle allows however fast the arm moves.

The cells' sources are hidden (as a course page shows only its widgets), so Tab goes
from one cell's widgets to the next, not into a code editor.
"""

from __future__ import annotations

import re

import numpy as np

from tmlib.viz.notebook import SPEAK_GAP_S

PAD = """\
from tmlib import Teachmover
from tmlib.widgets import SketchModel, SketchPad, TeachPendant, route_event
arm = Teachmover("teachmover://sim?timescale=0&pose=Cal+Pt--", pose="Cal Pt--")
pad = SketchPad(arm)
pad
"""
PENDANT = "pendant = TeachPendant(arm, pad.view)\npendant"
SAY_POSE = "__import__('tmlib.viz.describe').viz.describe.pose_text(pad.view.pose)"
JOINTS = {"B": "base", "S": "shoulder", "E": "elbow", "P": "pitch", "R": "roll", "G": "grip"}


def open_widgets(page, lab, tools, cells):
    tools.write_notebook(lab.root / "keys.ipynb", cells, hide_sources=True)
    lab.open(page, "keys.ipynb")
    assert lab.run_all(page) == []
    page.locator('[data-tm="sketch-canvas"]').wait_for()
    tools.wait_for_names(page)
    tools.wait_for_webgl(page, page.locator(".jp-Cell-outputArea").first)


def focused(page) -> dict:
    """What has the keyboard's focus: its tm- class (or data-tm), name and focus ring."""
    return page.evaluate(
        """() => {
          const el = document.activeElement;
          const cls = [...el.classList].find((c) => c.startsWith("tm-") && c !== "tm-a11y");
          const s = getComputedStyle(el);
          let bg = "rgba(0, 0, 0, 0)";
          for (let p = el.parentElement; p; p = p.parentElement) {
            const b = getComputedStyle(p).backgroundColor;
            if (b !== "rgba(0, 0, 0, 0)" && b !== "transparent") { bg = b; break; }
          }
          return {
            what: el.dataset.tm || cls || el.tagName.toLowerCase(),
            tag: el.tagName.toLowerCase(),
            label: el.getAttribute("aria-label"),
            visible: el.matches(":focus-visible"),
            outline: [s.outlineStyle, parseFloat(s.outlineWidth), s.outlineColor],
            background: bg,
          };
        }"""
    )


def page_errors(page) -> list[str]:
    """What went wrong in the page, but for the server's own failed requests: a kernel
    the last test shut down can make jupyter_server answer the page's poll of
    /api/kernels with a 500 (its last_activity is None for a moment), which is no
    widget's doing. Every uncaught error and every other console error counts."""
    return [e for e in page.console.errors if not e.startswith("console: Failed to load resource")]


def luminance(css: str) -> float:
    r, g, b = (int(v) / 255 for v in re.findall(r"\d+", css)[:3])
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in (r, g, b)]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def contrast(a: str, b: str) -> float:
    la, lb = sorted([luminance(a), luminance(b)], reverse=True)
    return (la + 0.05) / (lb + 0.05)


def test_a_stroke_drawn_with_the_keyboard_reaches_the_arm(page, lab, tools, shots):
    open_widgets(page, lab, tools, [PAD])
    canvas = page.locator('[data-tm="sketch-canvas"]')
    help_line = page.locator('[data-tm="sketch-help"]')
    assert "arrow keys" in help_line.inner_text() and "Escape" in help_line.inner_text()
    # From the pad's last button, one Tab reaches the sheet.
    page.locator(".tm-stop").focus()
    page.keyboard.press("Tab")
    assert focused(page)["what"] == "sketch-canvas"
    # Its ring is inside its edge (a canvas as wide as the cell would clip one outside).
    assert canvas.evaluate("(c) => getComputedStyle(c).outlineOffset") == "-3px"
    assert canvas.get_attribute("data-cursor") == "275.00,275.00"  # at the calibration mark
    page.keyboard.press("Space")  # the pen down at Cal Pt (5, 0)
    for _ in range(10):
        page.keyboard.press("ArrowRight")  # 10 x 0.1 in to the arm's right
    page.keyboard.press("Enter")  # a point at (5, -1)
    page.keyboard.press("Shift+ArrowUp")  # 1 in away from the base
    page.keyboard.press("Space")  # a point at (6, -1)
    status = page.locator('[data-tm="sketch-status"]')
    assert status.inner_text() == "cross at x 6.0 in, y -1.0 in; pen down, 3 points"
    shots(page.locator(".tm-a11y").first, "pen-down")
    page.keyboard.press("Escape")  # the pen up: the stroke is done
    assert focused(page)["what"] == "sketch-canvas"  # Escape did not leave the sheet
    assert lab.wait_for(page, "len(pad.model.strokes) == 1")
    page.wait_for_function("(c) => c.dataset.strokes === '1'", arg=canvas.element_handle())
    assert lab.value(page, "pad.model.strokes") == [[[275, 275], [325, 275], [325, 225]]]
    # The mouse's events through the same points make the same strokes: the kernel
    # cannot tell the keyboard's from the mouse's.
    same = lab.value(
        page,
        "(lambda m: [route_event(m, e) for e in [{'type': 'down', 'x': 275, 'y': 275},"
        " {'type': 'move', 'x': 325, 'y': 275}, {'type': 'move', 'x': 325, 'y': 225},"
        " {'type': 'up'}]] and m.strokes == pad.model.strokes)(SketchModel())",
    )
    assert same is True
    assert lab.value(page, "pad.model.sheet_strokes()[0].tolist()") == [
        [5.0, 0.0],
        [5.0, -1.0],
        [6.0, -1.0],
    ]
    assert lab.value(page, "pad.last_message") == "stroke 1: 3 points, 2.00 in long"
    # Back to "draw it" (Shift+Tab past STOP and resume), and Enter presses it.
    for _ in range(3):
        page.keyboard.press("Shift+Tab")
    assert focused(page)["what"] == "tm-draw"
    page.keyboard.press("Enter")
    assert lab.wait_for(page, "pad.runner is not None and pad.runner.state == 'done'", 120)
    report = lab.value(
        page,
        "[pad.runner.report.done, pad.runner.report.total, pad.runner.report.ink_coverage,"
        " pad.runner.report.ink_deviation, pad.runner.report.within]",
    )
    done, total, coverage, deviation, within = report
    assert done == total > 0
    assert coverage > 0.95, report  # the arm's pen drew the keyboard's stroke
    assert deviation <= within, report
    shots(page.locator(".tm-a11y").first, "drawn")
    assert page_errors(page) == []


def test_tab_reaches_every_control_with_a_visible_focus(page, lab, tools, shots):
    open_widgets(page, lab, tools, [PAD, PENDANT])
    page.locator(".tm-menu select").focus()
    order, rings = [focused(page)], []
    for _ in range(30):
        page.keyboard.press("Tab")
        now = focused(page)
        order.append(now)
        if now["what"] == "tm-stop" and len(order) > 8:  # the pendant's STOP: the last key
            break
    whats = [f["what"] for f in order]
    keys = [f"tm-jog-{k}-{s}" for k in JOINTS for s in ("minus", "plus")]
    pendant = [*keys, "tm-speed", "tm-grip", "tm-free", "tm-stop"]
    pad = ["select", "tm-undo", "tm-clear", "tm-draw", "tm-resume", "tm-stop", "sketch-canvas"]
    assert whats == pad + pendant, whats
    # Every control a real button (or the sheet's canvas, the menu's select), named.
    for f in order[1:]:
        assert f["tag"] == ("canvas" if f["what"] == "sketch-canvas" else "button"), f
        assert f["label"], f
    labels = {f["what"] + ("" if k < 7 else " (pendant)"): f["label"] for k, f in enumerate(order)}
    assert labels["tm-draw"] == "draw it" and labels["tm-stop (pendant)"] == "STOP"
    assert labels["tm-jog-B-minus (pendant)"] == "B minus, base"
    assert labels["tm-jog-G-plus (pendant)"] == "G plus, grip"
    # The ring: keyboard focus only, 3 px solid, at least 3:1 against what is around it.
    for f in order[1:]:  # each reached with Tab
        style, width, color = f["outline"]
        assert f["visible"] and style == "solid" and width >= 3, f
        rings.append(round(contrast(color, f["background"]), 2))
        assert contrast(color, f["background"]) >= 3, f
    page.locator(".tm-jog-E-plus").focus()
    page.keyboard.press("Tab")  # E+ to P-: a ring on a key of the pendant
    shots(page.locator(".tm-a11y").nth(1), "focus-on-P-minus")
    print(f"focus ring contrast against the background: min {min(rings)}")
    assert page_errors(page) == []


def test_the_text_alternative_follows_the_arm(page, lab, tools):
    open_widgets(page, lab, tools, [PAD, PENDANT])
    text = page.locator('[data-tm="view-text"]').first
    assert text.get_attribute("aria-live") == "polite"
    start = lab.value(page, SAY_POSE)
    assert start.startswith("base 0.0°") and "on the paper" not in start
    page.wait_for_function("([t, s]) => t.textContent === s", arg=[text.element_handle(), start])
    # B+ pressed with the keyboard: the arm turns, the words follow.
    page.locator(".tm-jog-B-plus").focus()
    page.keyboard.press("Enter")
    lab.wait_for(page, "pendant.last_message.startswith('B+')")
    after = lab.value(page, SAY_POSE)
    assert after != start and after.startswith("base 5.0°"), after
    page.wait_for_function("([t, s]) => t.textContent === s", arg=[text.element_handle(), after])
    # Moves faster than anyone can listen: every write at least SPEAK_GAP_S apart, and the
    # last pose's words in the end.
    page.evaluate(
        """(t) => {
          window.tmSaid = [];
          new MutationObserver(() => window.tmSaid.push([performance.now(), t.textContent]))
            .observe(t, { childList: true, characterData: true, subtree: true });
        }""",
        text.element_handle(),
    )
    lab.execute(
        page,
        "import numpy as np\n"
        "for b in np.radians(np.arange(0, 40, 0.5)):\n"
        "    pad.view.show_pose([b, 0.8, -0.6, -1.2, 0.0, 0.0])\n"
        "q = np.linspace([0.7, 0.8, -0.6, -1.2, 0, 0], [-0.7, 0.8, -0.6, -1.2, 0, 1.0], 181)\n"
        "pad.view.animate(q, fps=30)\n",  # 6 s of animation
    )
    final = lab.value(page, SAY_POSE)
    assert final.startswith("base -40.1°") and "hand open 1.00 in" in final, final
    page.wait_for_function(
        "([t, s]) => t.textContent === s", arg=[text.element_handle(), final], timeout=30_000
    )
    said = page.evaluate("() => window.tmSaid")
    times = np.array([t for t, _ in said])
    gaps = np.diff(times)
    print(f"{len(said)} writes, the least gap {gaps.min():.0f} ms" if len(gaps) else said)
    assert len(said) >= 3, said  # the animation's middle is said, not only its end
    assert (gaps >= SPEAK_GAP_S * 1000 - 20).all(), gaps  # the throttle, never faster
    opening = [float(re.search(r"hand open ([\d.]+) in", s)[1]) for _, s in said]
    assert any(0 < h < 1 for h in opening), said  # a pose on the way: the hand half open
    assert page_errors(page) == []
