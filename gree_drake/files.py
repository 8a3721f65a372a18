"""Files written whole or not at all: a temporary file in the same folder,
flushed and synced, then renamed over the target."""
from __future__ import annotations

import contextlib
import os
import tempfile


@contextlib.contextmanager
def atomic_write(path: str, mode: str = "w", **open_kw):
    """Open a temporary file beside ``path`` for writing; on a clean exit
    flush, fsync and rename it to ``path``, else remove it.

    A killed or failed write never leaves ``path`` truncated and never
    destroys its last complete version. ``mode`` is ``"w"`` or ``"wb"``;
    ``open_kw`` go to ``open`` (``encoding``, ``newline``).

    Yields
    ------
    file
        The temporary file, open in ``mode``.

    Parameters
    ----------
    path : str
        The file to write.
    mode : {'w', 'wb'}
        Text or bytes.
    **open_kw
        Passed to ``open`` (``encoding``, ``newline``).
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode: 'w' or 'wb' (got {mode!r})")
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp",
                               dir=folder)
    try:
        with os.fdopen(fd, mode, **open_kw) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
