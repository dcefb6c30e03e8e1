"""tmlib.viz.NotebookWindow in a real JupyterLab, in Chromium: the widget's view
draws the arm, and a pose set from the kernel redraws it."""

from __future__ import annotations

import nbformat

NOTEBOOK = "arm_view.ipynb"
CELLS = [
    "from tmlib.viz import ArmView, NotebookWindow\n"
    "view = ArmView(NotebookWindow(height=420))\n"
    "view",
    "print(view.window)",
]


def write_notebook(folder):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(source) for source in CELLS]
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nbformat.write(nb, folder / NOTEBOOK)


def test_the_widget_draws_the_arm_and_follows_the_kernel(lab, page, shots, tools):
    write_notebook(lab.root)
    lab.open(page, NOTEBOOK)
    assert lab.run_all(page) == []
    output = page.locator(".jp-OutputArea-output").first
    canvas = tools.wait_for_webgl(page, output)
    box = canvas.bounding_box()
    assert box["height"] == 420 and box["width"] > 400, box
    home = shots(canvas, "home")
    drawn = tools.not_background(home).mean()
    assert 0.1 < drawn < 0.9, f"{drawn:.1%} of the canvas is not background"

    lab.execute(page, 'view.show_named("Cal Pt")')
    page.wait_for_timeout(500)
    cal_pt = shots(canvas, "cal-pt")
    moved = tools.changed(home, cal_pt).mean()
    assert moved > 0.005, f"posing the arm changed {moved:.2%} of the canvas"

    lab.execute(page, "view.add_ink([[4, -2], [4, 2], [7, 2], [7, -2], [4, -2]])")
    page.wait_for_timeout(500)
    inked = tools.changed(cal_pt, shots(canvas, "ink")).sum()
    assert inked > 100, f"the ink changed {inked} pixels"
    assert "objects" in lab.execute(page, "print(view.window)")

    # A second view of the same widget (a cell shown twice, a page reloaded) gets
    # the whole scene so far from the kernel: the same picture, not an empty room.
    again = tools.wait_for_webgl(page, lab.run_cell(page, "view.window"))
    page.wait_for_timeout(500)
    second = shots(again, "second-view")
    first = shots(canvas, "first-view")
    inside = (slice(1, -1), slice(1, -1))  # a canvas at a fraction of a pixel: its edges blend
    differ = tools.changed(first[inside], second[inside]).mean()
    assert differ < 0.0005, f"the two views differ in {differ:.2%} of their pixels"
    shots(page, "lab")
    assert page.console.errors == []
