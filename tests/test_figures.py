"""The course's figure style (``tmlib.course.figures``): legible, and not colour alone."""

import base64
import io
import json
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
from PIL import Image  # noqa: E402

from tmlib.course import figures  # noqa: E402


def test_every_series_differs_in_more_than_colour():
    looks = [figures.look(k) for k in range(8)]
    for key in ("color", "marker", "linestyle"):
        assert len({str(look[key]) for look in looks}) == 8, key
    assert figures.look(8) == figures.look(0)
    with pytest.raises(ValueError, match="series number"):
        figures.look(-1)


def test_a_figure_in_the_style_is_100_dpi_with_11_pt_text():
    with figures.style():
        fig, ax = plt.subplots(figsize=(4, 3))
        line = ax.plot([0, 1], [0, 1], label="a")[0]
        second = ax.plot([0, 1], [1, 0], label="b")[0]
        legend = ax.legend()
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png")
    assert (line.get_color(), line.get_linestyle()) == (figures.PALETTE[0], "-")
    assert (second.get_color(), second.get_linestyle()) == (figures.PALETTE[1], "--")
    sizes = [t.get_fontsize() for t in [*ax.get_xticklabels(), *legend.get_texts()]]
    assert min(sizes) >= 11
    image = Image.open(io.BytesIO(buffer.getvalue()))
    assert image.size == (400, 300)
    assert round(image.info["dpi"][0]) == 100
    plt.close(fig)
    assert plt.rcParams["font.size"] != 11  # the style holds inside the block only


# --- the style's audit: what figures.show() refuses ------------------------------------


def _figure(**kwargs):
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def test_the_audit_refuses_colour_alone_small_text_low_dpi_and_off_palette_colours():
    with figures.style():
        fig = _figure(figsize=(4, 3), dpi=72)
        ax = fig.subplots()
        ax.plot([0, 1], "C0-", label="quiet")
        ax.plot([1, 0], "C1-", label="loud")
        ax.plot([0, 0.5], color="tab:red", ls=":", label="odd colour")
        ax.pcolormesh([[0, 1], [1, 0]], cmap="jet")
        ax.legend(fontsize=8)
        found = figures.problems(fig)
    assert len(found) == 5, found
    assert "72 dpi" in found[0]
    assert "under 11 pt" in found[1] and "'quiet' (8 pt)" in found[1]
    assert any("'jet'" in p for p in found)
    assert any("#d62728" in p and "'odd colour'" in p for p in found)
    assert any("'quiet' and 'loud' differ in colour alone" in p for p in found)
    with figures.style(), pytest.raises(figures.FigureStyleError, match="colour alone"):
        figures.show(fig)


def test_the_audit_passes_series_that_differ_in_marker_line_or_hatch():
    with figures.style():
        fig = _figure(figsize=(8, 3))
        left, right = fig.subplots(1, 2)
        for k in range(3):
            left.plot([0, k], label=f"series {k}", **figures.look(k))
        left.plot([0, 1], [1, 1], "o", color=figures.PALETTE[0], mfc="none", label="hollow")
        left.plot([0, 1], [2, 2], "o", color=figures.PALETTE[1], label="filled")
        left.axhline(0.5, color="0.5", ls="--", label="a grey")
        right.bar([0], [1], hatch="//", label="hatched")
        right.bar([1], [1], color="C1", label="plain")
        right.imshow([[0, 1]], cmap="viridis_r")
        left.legend()
        right.legend()
        assert figures.problems(fig) == []


def test_the_audit_refuses_a_figure_wider_than_jupyterlab_shows_at_its_own_size():
    with figures.style():
        fig = _figure(figsize=(figures.WIDTH_PX / figures.DPI + 0.5, 3))
        fig.subplots().plot([0, 1], **figures.look(0))
        assert [p for p in figures.problems(fig) if "in wide" in p]


def test_setup_puts_the_style_on_for_the_whole_session():
    from tmlib.course import session, setup

    try:
        setup()
        for key, value in figures.rc().items():
            assert plt.rcParams[key] == value, key
        assert tuple(plt.rcParams["figure.figsize"]) == session.FIGSIZE
        assert session.FIGSIZE[0] * figures.DPI <= figures.WIDTH_PX
        with pytest.raises(ValueError, match="figsize"):
            setup(figsize=(6, -1))
    finally:
        plt.rcdefaults()


# --- every figure the notebooks save ---------------------------------------------------

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("0*.ipynb"))
CAPTION = re.compile(r"^\*The figures?:\* \S")


def _figure_cells():
    for path in NOTEBOOKS:
        cells = json.loads(path.read_text())["cells"]
        for k, cell in enumerate(cells):
            pictures = [
                base64.b64decode(o["data"]["image/png"])
                for o in cell.get("outputs", [])
                if "image/png" in o.get("data", {})
            ]
            if pictures:
                after = cells[k + 1] if k + 1 < len(cells) else None
                yield f"{path.name} cell {k}", cell, pictures, after


def test_the_notebooks_are_eight_and_all_have_figures():
    assert [p.name[:2] for p in NOTEBOOKS] == ["01", "02", "03", "04", "05", "06", "07", "08"]
    assert {where.split()[0] for where, *_ in _figure_cells()} == {p.name for p in NOTEBOOKS}


def test_every_notebook_starts_with_setup_and_shows_its_figures_through_the_style():
    for path in NOTEBOOKS:
        cells = [c for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code"]
        first = "".join(cells[0]["source"])
        assert re.search(r"^setup\(.*\)$", first, re.M), f"{path.name}: first cell, no setup()"
        assert re.search(r"from tmlib\.course import .*\bfigures\b", first), path.name
    for where, cell, pictures, _ in _figure_cells():
        source = "".join(cell["source"])
        # figures.show() audits each figure as it is shown (colours, markers, sizes, dpi)
        assert source.count("figures.show(") >= len(pictures), f"{where}: not figures.show()"
        assert "plt.show()" not in source, f"{where}: plt.show() skips the figure audit"


def test_every_saved_figure_is_at_least_100_dpi_and_fits_jupyterlab_at_1024_px():
    for where, _, pictures, _ in _figure_cells():
        for picture in pictures:
            image = Image.open(io.BytesIO(picture))
            dpi = image.info.get("dpi")  # the PNG's pHYs chunk, which matplotlib writes
            assert dpi is not None and min(dpi) >= figures.DPI - 0.01, f"{where}: {dpi} dpi"
            assert image.width <= figures.WIDTH_PX, f"{where}: {image.width} px wide"


def test_every_figure_has_a_sentence_saying_what_it_shows():
    for where, _, pictures, after in _figure_cells():
        assert after is not None and after["cell_type"] == "markdown", f"{where}: no caption cell"
        text = "".join(after["source"]).strip()
        assert CAPTION.match(text), f"{where}: its next cell does not start '*The figure:*'"
        if len(pictures) > 1:
            assert text.startswith("*The figures:*"), f"{where}: {len(pictures)} figures"
        body = text.split(":*", 1)[1]
        assert len(body.split()) >= 12, f"{where}: the caption says too little: {text!r}"
        # one sentence: a full stop at its end and none before (decimals are fine)
        assert body.endswith("."), f"{where}: {text!r}"
        assert not re.search(r"[.!?]\s+[A-Z]", body[:-1]), f"{where}: more than one sentence"
