"""What the command modules share: checks of their paths before anything runs."""
from __future__ import annotations

import os


def writable_dir(option: str, path: str) -> str:
    """``path`` as a folder that exists (made if need be) and can be written,
    else a ``ValueError`` naming ``option``: checked before anything runs."""
    if not path:
        raise ValueError(f"{option}: needs a folder name (got an empty one)")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"{option}: {path!r} is a file, not a folder")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise ValueError(f"{option}: cannot make the folder {path!r} ({e.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: the folder {path!r} is not writable")
    return path
