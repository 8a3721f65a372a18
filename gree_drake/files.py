"""Files written whole or not at all (a temporary file in the same folder,
flushed and synced, then renamed over the target; never over a symlink, a
special file or a read-only file), a run's outputs published together
(:func:`published`: staged, then renamed in with the claim file last), and a
user's input files read within bounds (regular files only, of a bounded
size)."""
from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import stat
import tempfile

#: The largest text input read whole (a config, a sweep spec), bytes.
MAX_TEXT_BYTES = 2 ** 20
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
    check_output_target(path)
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


def check_output_target(path: str) -> str:
    """``path`` if an output may be written there: missing, or a regular
    file that is not a symlink and is writable; else an ``OSError`` naming it
    and why (an output never replaces a symlink, a device, a FIFO, a socket,
    a folder or a read-only file).

    Parameters
    ----------
    path : str
        The output file.
    """
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return path
    if stat.S_ISLNK(st.st_mode):
        why = "is a symlink; an output never replaces one (remove it, or name another file)"
    elif stat.S_ISDIR(st.st_mode):
        why = "is a folder, not a file"
    elif not stat.S_ISREG(st.st_mode):
        why = "is a special file (a device, FIFO or socket); an output never replaces one"
    elif not st.st_mode & 0o222:                # read-only for everyone (root too)
        why = "is read-only; an output never replaces it (make it writable, or name another)"
    else:
        return path
    raise OSError(errno.EEXIST, f"{path} {why}", path)


#: The prefix of a run's staging folder inside its output folder.
STAGING_PREFIX = ".staging-"


@contextlib.contextmanager
def published(out_dir: str, claim: str, owned=()):
    """Stage a run's outputs, then publish them together.

    Yields ``stage(name)``: the path to write ``name`` to, inside a staging
    folder in ``out_dir``. On a clean exit, with SIGINT and SIGTERM held
    until it is done: the old ``claim`` (the file that says a run finished,
    ``summary.json``) is removed first, then every ``owned`` name this run did
    not stage, then each staged file is renamed in, ``claim`` last. So a
    folder whose ``claim`` is present holds one run's outputs, complete; a run
    killed at any moment leaves either the last complete run or no claim.
    On an error nothing is published. Staging folders that killed runs left
    are removed on entry.

    Parameters
    ----------
    out_dir : str
        The output folder (made if missing).
    claim : str
        The file published last.
    owned : sequence of str
        Every name a run of this kind writes into ``out_dir``.
    """
    import shutil
    os.makedirs(out_dir, exist_ok=True)
    for name in os.listdir(out_dir):
        if name.startswith(STAGING_PREFIX) and not _alive(name[len(STAGING_PREFIX):]):
            shutil.rmtree(os.path.join(out_dir, name), ignore_errors=True)
    stage_dir = os.path.abspath(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}.",
                                                 dir=out_dir))
    staged = {}

    def stage(name: str) -> str:
        check_output_target(os.path.join(out_dir, name))
        staged[name] = os.path.join(stage_dir, name)
        return staged[name]

    try:
        yield stage
        with signals_held():
            _swap_in(out_dir, claim, owned, staged)
    except OSError as e:      # a full disk while staging: name the output, not the stage
        if e.filename is None or os.path.dirname(os.path.abspath(e.filename)) != stage_dir:
            raise
        raise OSError(e.errno, f"{os.strerror(e.errno) if e.errno else e.strerror}: none "
                               "of this run's outputs was published (the folder keeps what "
                               "it held)", os.path.join(out_dir, os.path.basename(e.filename))
                      ) from None
    finally:
        shutil.rmtree(stage_dir, ignore_errors=True)


class SignalHold:
    """SIGINT and SIGTERM deferred from :meth:`start` to :meth:`stop`: their
    Python handlers replaced by one that notes them, then restored, and the
    first noted signal raised again (so a Ctrl-C is acted on, once, after).
    A signal reaches Python's handler whichever thread the system gives it
    to, so this holds in a process with threads (a dask client's), where a
    thread's signal mask would not. Main thread only (elsewhere it does
    nothing); holds nest."""

    SIGNALS = ("SIGINT", "SIGTERM")

    def __init__(self):
        self._before, self._pending = None, []

    def start(self) -> "SignalHold":
        import signal
        import threading
        if threading.current_thread() is threading.main_thread() and self._before is None:
            self._before = {getattr(signal, n): signal.signal(getattr(signal, n), self._note)
                            for n in self.SIGNALS}
        return self

    def _note(self, signum, frame):     # noqa: ARG002 -- a signal handler's signature
        self._pending.append(signum)

    def stop(self) -> None:
        import signal
        if self._before is None:
            return
        for s, handler in self._before.items():
            signal.signal(s, handler)
        self._before = None
        if self._pending:
            signal.raise_signal(self._pending[0])
            self._pending.clear()


@contextlib.contextmanager
def signals_held():
    """A :class:`SignalHold` over the block."""
    hold = SignalHold().start()
    try:
        yield
    finally:
        hold.stop()


def _swap_in(out_dir: str, claim: str, owned, staged: dict) -> None:
    """The claim out, the stale outputs out, the staged files in, the claim last."""
    for name in [claim] + [n for n in owned if n not in staged and n != claim]:
        path = os.path.join(out_dir, name)
        if os.path.isfile(path) and not os.path.islink(path):
            os.unlink(path)
    for name, src in staged.items():
        if name != claim and os.path.exists(src):
            os.replace(src, os.path.join(out_dir, name))
    if claim in staged and os.path.exists(staged[claim]):
        os.replace(staged[claim], os.path.join(out_dir, claim))


def _alive(tag: str) -> bool:
    """Whether the process a staging folder's tag names (``PID.random``) runs."""
    try:
        pid = int(tag.split(".")[0])
    except ValueError:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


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
        except OSError as e:                 # a filesystem without locks (some NFS mounts)
            raise ValueError(f"{where}: cannot lock {path} ({e.strerror}): its filesystem "
                             "offers no locks; use a folder on a local disk") from None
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
        raise ValueError(f"{where}: {path!r} is {_kind(st.st_mode)}; only a regular file "
                         "is read")
    if st.st_size > max_bytes:
        raise ValueError(f"{where}: {path!r} is {st.st_size / 2 ** 20:.1f} MiB, over the "
                         f"{max_bytes / 2 ** 20:g} MiB this reads")
    if not os.access(path, os.R_OK):
        raise ValueError(f"{where}: {path!r} is not readable (permissions)")
    return path


def open_input(path: str, where: str, max_bytes: int = MAX_TEXT_BYTES):
    """The input file ``path`` opened for reading bytes, after
    :func:`check_input_file`'s rules, and again on what was opened: it is
    opened without blocking and checked by ``fstat``, so a FIFO or device
    swapped in between the check and the open is refused, not waited on.

    Parameters
    ----------
    path : str
        The file.
    where : str
        What the errors name.
    max_bytes : int
        The size limit.

    Returns
    -------
    file
        Open in ``"rb"``; the caller closes it (``with``).
    """
    check_input_file(path, where, max_bytes)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as e:
        raise ValueError(f"{where}: {path!r} cannot be read ({e.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise ValueError(f"{where}: {path!r} was replaced by {_kind(mode)} while it was "
                             "opened; only a regular file is read")
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def _kind(mode: int) -> str:
    """What a file that is not a regular one is, for the errors."""
    return ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a device"
            if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket"
            if stat.S_ISSOCK(mode) else "a folder" if stat.S_ISDIR(mode)
            else "not a regular file")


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
    with open_input(path, where, max_bytes) as f:
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:            # grew since the check
        raise ValueError(f"{where}: {path!r} is over the {max_bytes / 2 ** 20:g} MiB "
                         "this reads")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ValueError(f"{where}: {path!r} is not UTF-8 text (byte {e.start})") from None
