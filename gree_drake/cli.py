"""What the command modules share: their exit codes and their path checks."""
from __future__ import annotations

import os

#: Exit codes of the commands, by a run's status (README, "Exit codes").
EXIT_CODES = {"ok": 0, "bad_input": 2, "diverged": 3, "saturated": 3,
              "wall_budget": 4, "interrupted": 130}


def exit_code(status: str) -> int:
    """The exit code of a run that ended with ``status``."""
    return EXIT_CODES[status]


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
