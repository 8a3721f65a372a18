"""Figures without pyplot: ``matplotlib.figure.Figure`` objects, so the
package never chooses a backend; Jupyter shows them inline, ``save`` writes
them."""
from __future__ import annotations

import io

from matplotlib.figure import Figure as _MplFigure

from .files import atomic_write


class Figure(_MplFigure):
    """A matplotlib ``Figure`` that Jupyter shows inline by itself
    (``_repr_png_``), with no pyplot, no backend and no ``%matplotlib``."""

    def _repr_png_(self) -> bytes:
        buf = io.BytesIO()
        self.savefig(buf, format="png", dpi=90, bbox_inches="tight")
        return buf.getvalue()


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=(8, 4.5), ax=None, **kw):
    """``(Figure, axes)``, pyplot's ``subplots`` without pyplot (no backend,
    no global figure list); with ``ax`` (one panel only) its figure and ``ax``."""
    if ax is not None:
        if nrows * ncols != 1:
            raise ValueError(f"ax: this figure has {nrows * ncols} panels; pass axes= "
                             "with one Axes each, or neither")
        return ax.figure, ax
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kw)


def panels(n: int, axes=None, *, figsize, **kw):
    """``(Figure, [Axes] * n)``: new panels stacked in one column, or the
    ``n`` Axes given (``axes``), which must share one figure."""
    if axes is None:
        fig, ax = subplots(n, 1, figsize=figsize, **kw)
        return fig, list(ax) if n > 1 else [ax]
    axes = list(axes)
    if len(axes) != n:
        raise ValueError(f"axes: this figure has {n} panels (got {len(axes)} Axes)")
    return axes[0].figure, axes


def save(fig: Figure, path: str, dpi: int = 110) -> str:
    """Lay out ``fig`` and write it to ``path`` (the format from its suffix)
    atomically; returns ``path``."""
    fig.tight_layout()
    fmt = path.rsplit(".", 1)[-1] if "." in path else "png"
    with atomic_write(path, "wb") as f:
        fig.savefig(f, dpi=dpi, format=fmt)
    return path
