"""Files written whole or not at all: a temporary file in the same folder,
flushed and synced, then renamed over the target."""
from __future__ import annotations

import contextlib
import json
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
        os.chmod(tmp, _mode_for(path))         # mkstemp's 0600 would hide it from others
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _mode_for(path: str) -> int:
    """The permissions a rewritten ``path`` keeps, or a new file's (0666 less the umask)."""
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_json(path: str, data, **dump_kw) -> str:
    """``data`` as indented JSON at ``path``, atomically (:func:`atomic_write`).

    Parameters
    ----------
    path : str
        The file.
    data : object
        JSON-serializable data.
    **dump_kw
        Passed to ``json.dump`` (``default=str``, ``indent``; default indent 2).

    Returns
    -------
    str
        ``path``.
    """
    dump_kw.setdefault("indent", 2)
    with atomic_write(path, encoding="utf-8") as f:
        json.dump(data, f, **dump_kw)
    return path
