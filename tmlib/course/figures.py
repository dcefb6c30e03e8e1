"""The course's figure style: legible, and readable without colour.

Every series of a figure gets a colour of the Okabe–Ito palette (told apart with
each kind of colour-blindness) together with a marker and a line style of its
own, so that no figure depends on colour alone; figures are drawn at 100 dpi with
11 pt text. ``look(k)`` is series ``k``'s colour, marker and line style for
``plot``; ``style()`` the settings for one figure (a context manager), ``use()``
for the whole session (``tmlib.course.setup()`` calls it). ``show(fig)`` shows a
figure after ``problems(fig)`` found nothing against these rules: a notebook that
breaks them stops at the figure, with what to change.

>>> from tmlib.course import figures
>>> figures.look(0)
{'color': '#0072B2', 'marker': 'o', 'linestyle': '-'}
>>> figures.look(1, line=False)
{'color': '#D55E00', 'marker': 's', 'linestyle': 'none'}
>>> with figures.style():
...     import matplotlib.pyplot as plt
...     plt.rcParams["figure.dpi"], plt.rcParams["font.size"]
(100.0, 11.0)
"""

from __future__ import annotations

__all__ = [
    "PALETTE",
    "MARKERS",
    "LINESTYLES",
    "DPI",
    "FONT_SIZE",
    "WIDTH_PX",
    "COLORMAPS",
    "FigureStyleError",
    "look",
    "rc",
    "style",
    "use",
    "problems",
    "show",
]

#: Okabe & Ito's colour-blind-safe palette, in the order series take it: blue,
#: vermillion, bluish green, orange, reddish purple, sky blue, yellow, black.
PALETTE = (
    "#0072B2",
    "#D55E00",
    "#009E73",
    "#E69F00",
    "#CC79A7",
    "#56B4E9",
    "#F0E442",
    "#000000",
)
#: A marker for each colour: shapes that differ in outline, not only in size.
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
#: A line style for each colour (dash patterns repeat after four).
LINESTYLES = (
    "-",
    "--",
    ":",
    "-.",
    (0, (5, 1, 1, 1)),
    (0, (1, 1)),
    (0, (8, 2)),
    (0, (3, 1, 1, 1, 1, 1)),
)
DPI = 100  #: dots per inch of every figure
FONT_SIZE = 11  #: points, of every text in a figure
#: pixels: the widest a figure's picture may be; JupyterLab 1024 px wide shows it at its own
#: size beside the prompts (wider ones it scales down, and their text with them)
WIDTH_PX = 800
#: Colour maps a value reads the same on to every eye: matplotlib's perceptually uniform maps
#: and the greys (lightness changes steadily end to end), and for a signed value the
#: ColorBrewer diverging maps marked colour-blind-safe (light at zero, blue and red, or purple
#: and orange, at the two ends).
COLORMAPS = frozenset(
    {"viridis", "cividis", "plasma", "inferno", "magma", "Greys", "gray", "binary", "gist_yarg"}
    | {"RdBu", "PuOr", "BrBG", "PRGn"}
)


class FigureStyleError(ValueError):
    """A figure breaks the course's figure rules (``problems`` lists how)."""


def look(k: int, *, line: bool = True) -> dict:
    """Series ``k``'s colour, marker and line style, as ``plot`` keywords (``line=False``:
    markers only). The eight looks repeat after the eighth series."""
    if isinstance(k, bool) or not isinstance(k, int) or k < 0:
        raise ValueError(f"k is a series number, a whole number >= 0, got {k!r}")
    k %= len(PALETTE)
    return {
        "color": PALETTE[k],
        "marker": MARKERS[k],
        "linestyle": LINESTYLES[k] if line else "none",
    }


def rc() -> dict:
    """matplotlib's settings of the course's style.

    >>> rc()["savefig.dpi"], len(rc()["axes.prop_cycle"])
    (100, 8)
    """
    from cycler import cycler

    return {
        "figure.dpi": DPI,
        "savefig.dpi": DPI,
        "font.size": FONT_SIZE,
        "axes.titlesize": FONT_SIZE,
        "axes.labelsize": FONT_SIZE,
        "legend.fontsize": FONT_SIZE,
        "xtick.labelsize": FONT_SIZE,
        "ytick.labelsize": FONT_SIZE,
        "lines.markersize": 5,
        # Lines cycle through colour and dash pattern together; markers are asked for
        # (look(k)), since a marker on every point of a dense curve would hide it.
        "axes.prop_cycle": cycler(color=PALETTE) + cycler(linestyle=LINESTYLES),
    }


def style():
    """The course's style for the figures made inside a ``with`` block."""
    import matplotlib as mpl

    return mpl.rc_context(rc())


def use() -> None:
    """The course's style for every figure from now on."""
    import matplotlib as mpl

    mpl.rcParams.update(rc())


def _hex(colour) -> str:
    from matplotlib.colors import to_hex

    return to_hex(colour, keep_alpha=False).lower()


def _allowed(colour) -> bool:
    # a colour of the palette, or a grey (black and white included): greys carry no hue
    # to be mistaken, and are told apart by lightness
    code = _hex(colour)
    return code in {c.lower() for c in PALETTE} or code[1:3] == code[3:5] == code[5:7]


def _colours(artist):
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.text import Text

    if isinstance(artist, Line2D):
        marker = artist.get_marker() not in (None, "", " ", "none", "None")
        yield artist.get_color()
        if marker:
            for face in (artist.get_markerfacecolor(), artist.get_markeredgecolor()):
                if not (isinstance(face, str) and face.lower() == "none"):
                    yield face
    elif isinstance(artist, Text):
        yield artist.get_color()
    elif isinstance(artist, Patch):
        if artist.get_fill():
            yield artist.get_facecolor()
        if artist.get_linewidth() > 0:
            yield artist.get_edgecolor()
    elif isinstance(artist, Collection) and artist.get_array() is None:
        yield from artist.get_facecolor()
        if max(artist.get_linewidths(), default=0) > 0:
            yield from artist.get_edgecolor()


def _key(handle):
    # what tells a legend entry's series apart when the colour is not seen
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if isinstance(handle, Line2D):
        marker = handle.get_marker()
        marker = "" if marker in (None, "", " ", "none", "None") else str(marker)
        hollow = marker != "" and str(handle.get_markerfacecolor()).lower() == "none"
        line = handle.get_linestyle() if handle.get_linewidth() > 0 else "None"
        if line in ("", " ", "none"):
            line = "None"
        return ("line", marker, hollow, line, round(handle.get_linewidth(), 1))
    if isinstance(handle, Patch):
        return ("patch", handle.get_hatch(), round(float(handle.get_alpha() or 1), 2))
    if isinstance(handle, Collection):
        paths = handle.get_paths()
        shape = tuple(map(tuple, paths[0].vertices.round(2))) if paths else ()
        return ("collection", shape, handle.get_hatch())
    return (type(handle).__name__,)


def problems(fig) -> list[str]:
    """What in figure ``fig`` breaks the course's figure rules: drawn below ``DPI``, wider
    than ``WIDTH_PX`` at ``DPI``, a text smaller than ``FONT_SIZE``, a colour outside
    ``PALETTE`` (greys are fine), a colour map not in ``COLORMAPS``, or two legend entries
    told apart by colour alone.

    >>> import matplotlib.figure
    >>> with style():
    ...     fig = matplotlib.figure.Figure(dpi=72)
    ...     ax = fig.subplots()
    ...     _ = ax.plot([0, 1], color="red", label="a"), ax.plot([1, 0], "C0-", label="b")
    ...     _ = ax.legend(fontsize=8)
    ...     for problem in problems(fig):
    ...         print(problem)
    the figure is drawn at 72 dpi: the course's figures are at least 100 (setup() sets it)
    2 texts under 11 pt: 'a' (8 pt), 'b' (8 pt)
    colour #ff0000 (of a line 'a') is not in figures.PALETTE: use figures.look(k) or a grey
    legend entries 'a' and 'b' differ in colour alone: give each a marker or line style of its own
    >>> with style():
    ...     fig = matplotlib.figure.Figure()
    ...     ax = fig.subplots()
    ...     for k in range(2):
    ...         _ = ax.plot([0, k], label=f"series {k}", **look(k))
    ...     _ = ax.legend()
    ...     problems(fig)
    []
    """
    from matplotlib.cm import ScalarMappable
    from matplotlib.lines import Line2D
    from matplotlib.text import Text

    found = []
    if fig.dpi < DPI:
        found.append(
            f"the figure is drawn at {fig.dpi:g} dpi: the course's figures are at least {DPI}"
            " (setup() sets it)"
        )
    width = fig.get_size_inches()[0]
    if width * DPI > WIDTH_PX:
        found.append(
            f"the figure is {width:g} in wide: at most {WIDTH_PX / DPI:g} in, or JupyterLab"
            " 1024 px wide shows it smaller than 11 pt"
        )
    fig.draw_without_rendering()  # lays out the ticks and their labels
    # (tick labels take their size when the figure is drawn: show() draws it at once)
    small = {}
    for text in fig.findobj(lambda a: isinstance(a, Text) and a.get_visible() and a.get_text()):
        if text.get_fontsize() < FONT_SIZE - 0.05:
            small.setdefault(text.get_text(), text.get_fontsize())
    if small:
        some = ", ".join(f"{t!r} ({size:g} pt)" for t, size in list(small.items())[:4])
        more = ", ..." if len(small) > 4 else ""
        found.append(f"{len(small)} texts under {FONT_SIZE} pt: {some}{more}")
    seen = set()
    for artist in fig.findobj(lambda a: a.get_visible()):
        if isinstance(artist, ScalarMappable) and artist.get_array() is not None:
            name = artist.get_cmap().name.removesuffix("_r")
            if name not in COLORMAPS and name not in seen:
                seen.add(name)
                found.append(
                    f"colour map {name!r} is not colour-blind-safe: use one of {sorted(COLORMAPS)}"
                )
            continue
        if getattr(artist, "get_alpha", lambda: None)() == 0:
            continue
        for colour in _colours(artist):
            if len(colour) == 4 and colour[3] == 0:
                continue
            if not _allowed(colour) and _hex(colour) not in seen:
                seen.add(_hex(colour))
                what = type(artist).__name__.lower().replace("line2d", "line")
                label = artist.get_label() if isinstance(artist, Line2D) else ""
                named = f" {label!r}" if label and not label.startswith("_") else ""
                found.append(
                    f"colour {_hex(colour)} (of a {what}{named}) is not in figures.PALETTE:"
                    " use figures.look(k) or a grey"
                )
    legends = [ax.get_legend() for ax in fig.axes] + list(fig.legends)
    for legend in filter(None, legends):
        labels = [t.get_text() for t in legend.get_texts()]
        first = {}
        for handle, label in zip(legend.legend_handles, labels, strict=False):
            key = _key(handle)
            if key in first:
                found.append(
                    f"legend entries {first[key]!r} and {label!r} differ in colour alone:"
                    " give each a marker or line style of its own"
                )
            else:
                first[key] = label
    return found


def show(fig=None) -> None:
    """Show figure ``fig`` (pyplot's current one by default) in the notebook, and close it;
    first ``problems(fig)``: if it found any, raise ``FigureStyleError`` listing them.

    >>> import matplotlib.figure
    >>> with style():
    ...     fig = matplotlib.figure.Figure(figsize=(4, 3))
    ...     _ = fig.subplots().plot([0, 1], label="only", **look(0))
    ...     show(fig)   # (outside a notebook: what display() prints)
    Figure(400x300)
    >>> with style():
    ...     fig.dpi = 72
    ...     show(fig)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tmlib.course.figures.FigureStyleError: the figure breaks the course's figure rules: ...
    """
    import matplotlib.pyplot as plt
    from IPython.display import display

    if fig is None:
        fig = plt.gcf()
    found = problems(fig)
    if found:
        raise FigureStyleError("the figure breaks the course's figure rules: " + "; ".join(found))
    display(fig)
    plt.close(fig)
