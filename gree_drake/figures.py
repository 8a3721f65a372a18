"""The package's figures: pyplot-managed where the user's program uses
pyplot (a script's ``plt.show()`` shows them, ``fig.show()`` works), plain
``matplotlib.figure.Figure`` objects otherwise (a command writing PNGs, a
Jupyter kernel, which shows them inline once). The package never imports
pyplot itself and never chooses a backend; ``save`` writes a figure."""
from __future__ import annotations

import io
import json
import sys

import numpy as np
from matplotlib.figure import Figure as _MplFigure

from .files import atomic_write


class Figure(_MplFigure):
    """A matplotlib ``Figure`` that Jupyter shows inline by itself
    (``_repr_png_``), with no pyplot, no backend and no ``%matplotlib``."""

    def _repr_png_(self) -> bytes:
        buf = io.BytesIO()
        self.savefig(buf, format="png", dpi=90, bbox_inches="tight")
        return buf.getvalue()


def new_figure(figsize=(8, 4.5)) -> Figure:
    """A new :class:`Figure`: pyplot's (``plt.figure``) if the program has
    imported pyplot and is not a Jupyter kernel, so ``plt.show()`` shows it;
    else one no pyplot list holds (Jupyter shows it inline by its
    ``_repr_png_``). Never imports pyplot, never chooses a backend.

    Parameters
    ----------
    figsize : (float, float)
        Inches.
    """
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None and "ipykernel" not in sys.modules:
        return plt.figure(figsize=figsize, FigureClass=Figure)
    return Figure(figsize=figsize)


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=(8, 4.5), ax=None, **kw):
    """``(Figure, axes)``, pyplot's ``subplots`` without pyplot (no backend,
    no global figure list); with ``ax`` (one panel only) its figure and ``ax``.

    Parameters
    ----------
    nrows, ncols : int
        The grid of panels.
    figsize : (float, float)
        Inches.
    ax : Axes, optional
        Draw here instead (one panel only).
    **kw
        Passed to ``Figure.subplots``.
    """
    if ax is not None:
        if nrows * ncols != 1:
            raise ValueError(f"ax: this figure has {nrows * ncols} panels; pass axes= "
                             "with one Axes each, or neither")
        return ax.figure, ax
    fig = new_figure(figsize)
    return fig, fig.subplots(nrows, ncols, **kw)


def panels(n: int, axes=None, *, figsize, **kw):
    """``(Figure, [Axes] * n)``: new panels stacked in one column, or the
    ``n`` Axes given (``axes``), which must share one figure.

    Parameters
    ----------
    n : int
        How many panels.
    axes : sequence of Axes, optional
        The panels to use.
    figsize : (float, float)
        Inches, for a new figure.
    **kw
        Passed to ``Figure.subplots``.
    """
    if axes is None:
        fig, ax = subplots(n, 1, figsize=figsize, **kw)
        return fig, list(ax) if n > 1 else [ax]
    if not hasattr(axes, "__iter__"):
        axes = [axes]
    axes = list(np.ravel(np.asarray(axes, dtype=object)))
    if len(axes) != n:
        raise ValueError(f"axes: this figure has {n} panels (got {len(axes)} Axes)")
    return axes[0].figure, axes


def axes_given(axes=None, ax=None):
    """The Axes a ``plot`` method was given, by either keyword (``axes=``
    or python-control's ``ax=``); both at once is refused.

    Parameters
    ----------
    axes, ax : Axes or sequence of Axes, optional
        The same thing by two names.
    """
    if axes is not None and ax is not None:
        raise ValueError("ax, axes: give the Axes once, by either name")
    return ax if axes is None else axes


#: The PNG text key under which :func:`save` stores a figure's fingerprint.
FINGERPRINT_KEY = "gree_drake:fingerprint"


def fingerprint(fig) -> list:
    """What a figure shows, in numbers: for each Axes its title and, for each
    line, its length and nine of its y values (evenly spaced by index), and
    its bars' heights' count and sum. Two figures drawn from the same data
    have the same fingerprint, whatever the renderer; see :func:`same_data`.

    Parameters
    ----------
    fig : Figure
        The figure.
    """
    out = []
    for ax in fig.axes:
        lines = []
        for line in ax.lines:
            y = np.asarray(line.get_ydata(), float).ravel()
            k = np.linspace(0, max(len(y) - 1, 0), 9).round().astype(int) if len(y) else []
            lines.append([len(y)] + [float(f"{v:.8g}") for v in y[k]])
        heights = [p.get_height() for p in ax.patches if hasattr(p, "get_height")]
        out.append({"title": ax.get_title(), "lines": lines,
                    "bars": [len(heights), float(f"{np.sum(heights):.8g}")]})
    return out


def same_data(a: list, b: list, rtol: float = 1e-5) -> bool:
    """Whether fingerprints ``a`` and ``b`` agree: the same titles and sizes,
    every value within ``rtol`` of its line's largest magnitude.

    Parameters
    ----------
    a, b : list
        Fingerprints.
    rtol : float
        Relative to each line's largest magnitude.
    """
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x["title"] != y["title"] or len(x["lines"]) != len(y["lines"]):
            return False
        for la, lb in zip(x["lines"] + [x["bars"]], y["lines"] + [y["bars"]]):
            if len(la) != len(lb) or la[0] != lb[0]:
                return False
            va, vb = np.array(la[1:], float), np.array(lb[1:], float)
            scale = max(np.max(np.abs(va), initial=0.0), 1e-300)
            if not np.allclose(va, vb, rtol=0.0, atol=rtol * scale, equal_nan=True):
                return False
    return True


def saved_fingerprint(path: str) -> list | None:
    """The fingerprint :func:`save` stored in the PNG at ``path`` (None if none).

    Parameters
    ----------
    path : str
        A PNG.
    """
    from PIL import Image
    with Image.open(path) as im:
        text = im.info.get(FINGERPRINT_KEY)
    return None if text is None else json.loads(text)


def save(fig: Figure, path: str, dpi: int = 110, close: bool = False) -> str:
    """Lay out ``fig`` and write it to ``path`` (the format from its suffix)
    atomically, a PNG with its :func:`fingerprint` in its text; returns ``path``.

    Parameters
    ----------
    fig : Figure
        The figure.
    path : str
        Where; the format from its suffix.
    dpi : int
        Dots per inch.
    close : bool
        Close it in pyplot afterwards, if pyplot holds it (a figure made
        only to be written, so that a loop of them does not pile up).
    """
    fig.tight_layout()
    fmt = path.rsplit(".", 1)[-1].lower() if "." in path else "png"
    meta = {FINGERPRINT_KEY: json.dumps(fingerprint(fig))} if fmt == "png" else None
    with atomic_write(path, "wb") as f:
        fig.savefig(f, dpi=dpi, format=fmt, metadata=meta)
    plt = sys.modules.get("matplotlib.pyplot")
    if close and plt is not None:
        plt.close(fig)
    return path
