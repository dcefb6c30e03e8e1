"""The course's figures in a real JupyterLab, in Chromium, in a window 1024 px wide. A figure
at ``setup()``'s size is shown at its own size (not scaled down, so its 11 pt text stays
11 pt on the screen) even with the file browser open beside the notebook; a picture as wide
as ``figures.WIDTH_PX`` (the widest a notebook may save, as tests/test_figures.py checks) is
shown at its own size once the left side bar is closed."""

from __future__ import annotations

import json

from tmlib.course import figures

NOTEBOOK = "figure_size.ipynb"
MEASURE = """() => Array.from(document.querySelectorAll(".jp-OutputArea-output img"), (img) => ({
  natural: img.naturalWidth,
  shown: img.getBoundingClientRect().width,
  area: img.closest(".jp-OutputArea-output").getBoundingClientRect().width,
}))"""
CELL = f"""\
import io
import matplotlib.pyplot as plt
from IPython.display import Image, display
from PIL import Image as Picture
from tmlib.course import figures, setup
setup()
fig, ax = plt.subplots()
ax.plot([0, 1], [0, 1], label="a line", **figures.look(0))
ax.set(xlabel="x (in)", ylabel="y (in)", title="a figure at the default size")
ax.legend()
figures.show(fig)
widest = io.BytesIO()
Picture.new("RGB", ({figures.WIDTH_PX}, 200), "white").save(widest, "png")
display(Image(data=widest.getvalue()))
"""


def test_at_1024_px_the_figures_are_shown_at_their_own_size(browser, lab, tools):
    kernel = {"name": "python3", "display_name": "Python 3", "language": "python"}
    blank = {"cells": [], "metadata": {"kernelspec": kernel}, "nbformat": 4, "nbformat_minor": 5}
    (lab.root / NOTEBOOK).write_text(json.dumps(blank))
    page = tools.new_page(browser)
    try:
        page.set_viewport_size({"width": 1024, "height": 800})
        lab.open(page, NOTEBOOK)
        outputs = lab.run_cell(page, CELL)
        outputs.locator("img").nth(1).wait_for(timeout=30_000)
        page.wait_for_function("() => Array.from(document.images).every((i) => i.complete)")
        default, widest = page.evaluate(MEASURE)
        print(f"at 1024 px, the file browser open: {default}, {widest}")
        assert page.evaluate("() => !window.jupyterapp.shell.leftCollapsed")
        assert widest["natural"] == figures.WIDTH_PX
        assert abs(default["shown"] - default["natural"]) < 0.5, default  # not scaled
        page.evaluate("() => window.jupyterapp.shell.collapseLeft()")
        wider = "(w) => document.querySelector('.jp-OutputArea-output').clientWidth > w"
        page.wait_for_function(wider, arg=widest["area"])
        page.wait_for_timeout(500)  # (the layout settles)
        shown = page.evaluate(MEASURE)
        print(f"at 1024 px, the side bar closed: {shown}")
        for picture in shown:
            assert abs(picture["shown"] - picture["natural"]) < 0.5, shown
    finally:
        page.context.close()
