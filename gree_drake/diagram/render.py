"""Drawing a diagram: Drake's Graphviz source through Graphviz's ``dot``."""
from __future__ import annotations

import shutil
import subprocess


def render_png(diagram, path: str, max_depth: int = 1) -> str:
    """Draw ``diagram`` (Drake's Graphviz string) to a PNG with Graphviz's ``dot``.

    Raises ``RuntimeError`` saying so when ``dot`` is not installed (Debian:
    ``apt-get install graphviz``).

    Parameters
    ----------
    diagram : Diagram
        What to draw.
    path : str
        The PNG.
    max_depth : int
        Nesting drawn.
    """
    dot = shutil.which("dot")
    if dot is None:
        raise RuntimeError("render_png: Graphviz's `dot` is not installed "
                           "(Debian: apt-get install graphviz); "
                           "diagram.GetGraphvizString() gives the source")
    png = subprocess.run([dot, "-Tpng"], input=diagram.GetGraphvizString(
        max_depth=max_depth).encode(), capture_output=True, check=True).stdout
    with open(path, "wb") as f:
        f.write(png)
    return path
