"""Files written whole or not at all (a temporary file in the same folder,
flushed and synced, then renamed over the target), and a user's input files
read within bounds (regular files only, of a bounded size)."""
from __future__ import annotations

import contextlib
import json
import math
import os
import stat
import tempfile

#: The largest text input read whole (a config, a sweep spec), bytes.
MAX_TEXT_BYTES = 4 * 2 ** 20
#: The largest vibration record read (a CSV file, or an NPZ's arrays unpacked), bytes.
MAX_RECORD_BYTES = 512 * 2 ** 20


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
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".",
                                   suffix=".tmp", dir=folder)
    except OSError as e:
        raise _named(e, path) from None
    try:
        with os.fdopen(fd, mode, **open_kw) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _mode_for(path))         # mkstemp's 0600 would hide it from others
        os.replace(tmp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(e, OSError) and e.filename is None:     # a full disk, a quota
            raise _named(e, path) from None
        raise


def _named(e: OSError, path: str) -> OSError:
    """``e`` naming the file that could not be written and what is left of it."""
    kept = "its previous version is kept" if os.path.exists(path) else "it was not written"
    return OSError(e.errno, f"{e.strerror or e} ({kept})", path)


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
    text = json.dumps(finite_json(data), allow_nan=False, **dump_kw)
    with atomic_write(path, encoding="utf-8") as f:
        f.write(text)
    return path


@contextlib.contextmanager
def folder_lock(folder: str, where: str, name: str = ".lock"):
    """Hold an exclusive lock on ``folder`` (the file ``folder/name``, by
    ``flock``) while the block runs; a second holder, in this process or
    another, is refused at once with a ``ValueError`` naming ``where``. The
    lock goes with the process that holds it, so a killed run leaves none.

    Parameters
    ----------
    folder : str
        The folder (made if missing).
    where : str
        What the error names (an option).
    name : str
        The lock file's name in the folder.
    """
    import fcntl

    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, name)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ValueError(f"{where}: {folder} is in use by another run (it holds the "
                             f"lock {path}); wait for it, or use another folder") from None
        yield path
    finally:
        os.close(fd)          # releases the lock


def finite_json(data):
    """``data`` with every non-finite float (NaN, inf) as None: JSON has none.

    Parameters
    ----------
    data : object
        Nested dicts, lists and plain values.
    """
    if isinstance(data, float) and not math.isfinite(data):
        return None
    if isinstance(data, dict):
        return {k: finite_json(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [finite_json(v) for v in data]
    return data


def check_input_file(path: str, where: str, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """``path`` as a regular file of at most ``max_bytes``, checked without
    opening it (a FIFO would block, a device never end); else a ``ValueError``
    naming ``where`` (an option, a field) and the rule.

    Parameters
    ----------
    path : str
        The file.
    where : str
        What the errors name.
    max_bytes : int
        The size limit.
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise ValueError(f"{where}: {path!r}: no such file") from None
    except OSError as e:
        raise ValueError(f"{where}: {path!r} cannot be read ({e.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ValueError(f"{where}: {path!r} is a folder, not a readable file")
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode) else "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "a socket"
                if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise ValueError(f"{where}: {path!r} is {kind}; only a regular file is read")
    if st.st_size > max_bytes:
        raise ValueError(f"{where}: {path!r} is {st.st_size / 2 ** 20:.1f} MiB, over the "
                         f"{max_bytes / 2 ** 20:g} MiB this reads")
    if not os.access(path, os.R_OK):
        raise ValueError(f"{where}: {path!r} is not readable (permissions)")
    return path


def read_text(path: str, where: str, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of the input file ``path`` (:func:`check_input_file`'s
    rules); bytes that are not UTF-8 refused naming ``where`` and the byte.

    Parameters
    ----------
    path : str
        The file.
    where : str
        What the errors name.
    max_bytes : int
        The size limit.
    """
    check_input_file(path, where, max_bytes)
    with open(path, "rb") as f:
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:            # grew since the check
        raise ValueError(f"{where}: {path!r} is over the {max_bytes / 2 ** 20:g} MiB "
                         "this reads")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ValueError(f"{where}: {path!r} is not UTF-8 text (byte {e.start})") from None
