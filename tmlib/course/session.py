"""What every course notebook sets first: inline figures, legible and readable without colour,
and short numbers.

The first cell of each notebook is ``from tmlib.course import check, setup``
then ``setup()``, so the notebooks cannot drift apart in how they print and
plot, and a saved output reads the same in all of them.
"""

from __future__ import annotations

import numpy as np

from . import figures

__all__ = ["FIGSIZE", "setup"]

#: inches: at 100 dpi a picture under 600 px wide, which JupyterLab 1024 px wide shows at its
#: own size (its 11 pt text at 11 pt) even with the file browser open beside the notebook
FIGSIZE = (6.4, 4)


def setup(figsize=FIGSIZE) -> None:
    """Inline PNG figures in the course's style (``tmlib.course.figures``: 100 dpi, 11 pt
    text in titles, labels, ticks and legends alike, the Okabe–Ito colours with a line style
    each), ``figsize`` inches by default; numpy prints 4 digits.

    In a plain Python session (no IPython) only matplotlib's and numpy's
    settings are made.

    >>> import matplotlib.pyplot as plt
    >>> setup()
    >>> plt.rcParams["figure.dpi"], plt.rcParams["font.size"], plt.rcParams["figure.figsize"]
    (100.0, 11.0, [6.4, 4.0])
    >>> np.array([1 / 3, 1e-9])
    array([0.3333, 0.    ])
    >>> plt.rcdefaults(); np.set_printoptions()   # (the defaults back, for the other examples)
    """
    if (
        not isinstance(figsize, (tuple, list))
        or len(figsize) != 2
        or not all(isinstance(v, (int, float)) and v > 0 for v in figsize)
    ):
        raise ValueError(f"figsize is (width, height) in inches, two numbers > 0, got {figsize!r}")
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython comes with Jupyter
        shell = None
    else:
        shell = get_ipython()
    if shell is not None:
        shell.run_line_magic("matplotlib", "inline")
        shell.run_line_magic("config", "InlineBackend.figure_format = 'png'")
    import matplotlib.pyplot as plt

    # after the magic, which puts the inline backend's own defaults in place
    figures.use()
    plt.rcParams["figure.figsize"] = tuple(figsize)
    np.set_printoptions(precision=4, suppress=True)
