"""What the command modules share: their exit codes, their path checks, and
the one place that turns what a command raises into its exit code."""
from __future__ import annotations

import os
import sys
import traceback

from .simulation.settings import SimulationDivergedError

#: Exit codes of the commands, by a run's status (README, "Exit codes"). 1 is
#: an internal error (a bug: please report it with ``GREE_DRAKE_TRACEBACK=1``).
EXIT_CODES = {"ok": 0, "internal_error": 1, "bad_input": 2, "diverged": 3,
              "saturated": 3, "wall_budget": 4, "interrupted": 130}

#: Set to 1 in the environment for the traceback of an internal error.
TRACEBACK_ENV = "GREE_DRAKE_TRACEBACK"


#: The exit codes of a command that runs one study (``--help`` says them).
HELP_EXIT_CODES = "Exit codes: 0 done, 2 bad input, 130 interrupted (Ctrl-C or SIGTERM)."
#: Those of a command that runs rows (a sweep, an uncertainty set).
HELP_EXIT_CODES_ROWS = ("Exit codes: 0 done (a failed sample is a row, not a failure), 2 bad "
                   "input, 130 interrupted (the finished rows kept and summarized).")


def exit_code(status: str) -> int:
    """The exit code of a run that ended with ``status``.

    Parameters
    ----------
    status : str
        A run's status (:data:`EXIT_CODES`).
    """
    return EXIT_CODES[status]


def exit_command(code: int) -> None:
    """End a command's process with ``code``. An interrupted command (130)
    ends at once, its streams flushed: everything it does on the way out
    (its outputs published, a sweep's cluster closed) has run by then, and
    the interpreter's own shutdown, after which a Ctrl-C can still show as
    the process killed by SIGINT (exit -2, seen once on a loaded machine
    where the command had printed its one line), is not given the chance.

    Parameters
    ----------
    code : int
        The command's exit code.
    """
    if code == EXIT_CODES["interrupted"]:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError, AttributeError):
                pass
        os._exit(code)
    sys.exit(code)


#: The largest seed a command takes (Drake's random generator's 32 bits).
MAX_SEED = 2 ** 32 - 1


def check_seed(option: str, seed: int) -> int:
    """``seed`` as a command's seed: an integer in ``0..MAX_SEED``; else a
    ``ValueError`` naming ``option``.

    Parameters
    ----------
    option : str
        The option named in the error.
    seed : int
        The seed given.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ValueError(f"{option}: must be an integer in 0..{MAX_SEED} (got {seed!r})")
    return seed


def set_duration(option: str, scenario, duration: float | None) -> None:
    """Set ``scenario``'s simulated seconds from the command line and check
    the settings with it, the error naming ``option`` and the value typed
    (``--duration 1e-300`` is refused as such, not as the log period it
    leaves a single row of).

    Parameters
    ----------
    option : str
        The option, as typed (``--duration``).
    scenario : Scenario
        The scenario whose ``settings.duration`` it sets.
    duration : float or None
        The value given (None: the scenario's own).
    """
    if duration is None:
        return
    scenario.settings.duration = duration
    try:
        scenario.settings.validate()
    except ValueError as e:
        raise ValueError(f"{option} {duration:g}: {e}") from None


def _interrupted(e: BaseException) -> bool:
    """Whether a ``KeyboardInterrupt`` is in ``e``'s chain (an import it
    broke raises ``ImportError`` from it)."""
    seen = set()
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False


def run_command(body, args, *, stopped="") -> int:
    """``body(args)``'s exit code: its return value (0 if ``None``), else what
    it raised, as one line on stderr and no traceback.

    ``ValueError`` / ``OSError`` (bad input: a value, a file, a path) -> 2;
    ``SimulationDivergedError`` -> its reason's code (3 diverged or saturated,
    4 wall budget, 130 interrupted); Ctrl-C -> 130; anything else is a bug ->
    1, with the traceback when ``GREE_DRAKE_TRACEBACK=1``. ``stopped`` prefixes
    the message of a stopped run (for a command whose run is only a part).
    Outputs of a stopped run are the body's to write before it re-raises.

    Parameters
    ----------
    body : callable
        ``body(args)``, the command.
    args : argparse.Namespace
        Its parsed arguments.
    stopped : str
        Prefix of a stopped run's message.
    """
    from .startup import end_startup
    end_startup()
    stdout = sys.stdout
    guard = sys.stdout = _GuardedStdout(stdout) if stdout is not None else None
    try:
        code = body(args)
        code = exit_code("ok") if code is None else code
        if guard is not None:
            guard.flush()                        # a full or closed stdout shows here
            if guard.failed is not None:         # the work is done: its code stands
                print(f"warning: standard output: {guard.failed.strerror or guard.failed}: "
                      "the command's report was not printed (its files are written); "
                      f"exit {code} is the command's own", file=sys.stderr)
        return code
    except SimulationDivergedError as e:
        print(f"error: {stopped}{e}", file=sys.stderr)
        return exit_code(e.reason)
    except (ValueError, OSError) as e:
        print(f"error: {_plain(e)}", file=sys.stderr)
        return exit_code("bad_input")
    except KeyboardInterrupt as e:
        print(f"interrupted ({'SIGTERM' if str(e) == 'SIGTERM' else 'Ctrl-C'})",
              file=sys.stderr)
        return exit_code("interrupted")
    except Exception as e:                       # noqa: BLE001 -- the last resort
        if _interrupted(e):                      # Ctrl-C inside an import: Drake's
            print("interrupted (Ctrl-C)", file=sys.stderr)   # "initialization failed"
            return exit_code("interrupted")
        if os.environ.get(TRACEBACK_ENV) == "1":
            traceback.print_exc()
        print(f"internal error: {type(e).__name__}: {e} (a bug in gree_drake: set "
              f"{TRACEBACK_ENV}=1 for the traceback and please report it)",
              file=sys.stderr)
        return exit_code("internal_error")
    finally:
        sys.stdout = stdout


class _GuardedStdout:
    """Standard output that a write error (full, closed, a broken pipe) does
    not stop the command on: the report is lost from then on, the work goes
    on, and :attr:`failed` keeps the error for one warning at the end."""

    def __init__(self, stream):
        self._stream, self.failed = stream, None

    def write(self, text):
        if self.failed is None:
            try:
                return self._stream.write(text)
            except OSError as e:
                self.failed = e
        return len(text)

    def flush(self):
        if self.failed is None:
            try:
                self._stream.flush()
            except OSError as e:
                self.failed = e

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _plain(e: Exception) -> str:
    """An error's message; an ``OSError`` as 'file: reason' rather than its repr."""
    if isinstance(e, OSError) and e.strerror:
        return f"{e.filename}: {e.strerror}" if e.filename else e.strerror
    return str(e)


def writable_dir(option: str, path: str, outputs=()) -> str:
    """``path`` as a folder that exists (made if need be) and can be written,
    and each of ``outputs`` in it a name an output may take (not a folder, a
    symlink, a special or read-only file: :func:`gree_drake.files.
    check_output_target`), else a ``ValueError`` naming ``option``: checked
    before anything runs.

    Parameters
    ----------
    option : str
        The command-line option named in the error.
    path : str
        The path.
    outputs : sequence of str
        The files the command will write into it.
    """
    if not path:
        raise ValueError(f"{option}: needs a folder name (got an empty one)")
    if os.path.islink(path) and not os.path.exists(path):
        raise ValueError(f"{option}: {path!r} is a symlink to nothing (dangling, or a loop)")
    if os.path.exists(path) and not os.path.isdir(path):
        raise ValueError(f"{option}: {path!r} is a file, not a folder")
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise ValueError(f"{option}: cannot make the folder {path!r} ({e.strerror})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: the folder {path!r} is not writable")
    from .files import check_output_target
    for name in outputs:
        try:
            check_output_target(os.path.join(path, name))
        except OSError as e:
            raise ValueError(f"{option}: {e.strerror}") from None
    return path


def writable_file(option: str, path: str) -> str:
    """``path`` as a file name whose folder exists and which is not a folder
    nor anything an output never replaces (a symlink, a special or read-only
    file: :func:`gree_drake.files.check_output_target`), checked before the
    command runs; else a ``ValueError`` naming ``option``.

    Parameters
    ----------
    option : str
        The command-line option named in the error.
    path : str
        The path.
    """
    if not path:
        raise ValueError(f"{option}: needs a file name (got an empty one)")
    if os.path.isdir(path):
        raise ValueError(f"{option}: {path!r} is a folder, not a file name")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ValueError(f"{option}: the folder of {path!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"{option}: the folder of {path!r} is not writable")
    from .files import check_output_target
    try:
        check_output_target(path)           # a symlink, a device, a read-only file
    except OSError as e:
        raise ValueError(f"{option}: {e.strerror}") from None
    return path


def readable_file(option: str, path: str) -> str:
    """``path`` as a regular file within the size a text input may have
    (:func:`gree_drake.files.check_input_file`), else a ``ValueError`` naming
    ``option``.

    Parameters
    ----------
    option : str
        The command-line option named in the error.
    path : str
        The path.
    """
    from .files import check_input_file

    return check_input_file(path, option)


def progress_line(done, failed, running, queued, eta):
    """The set and sweep commands' progress line, rewritten in place on
    stderr.

    Parameters
    ----------
    done, failed, running, queued : int
        Samples by state.
    eta : float
        Estimated seconds left.
    """
    print(f"\rdone {done}, failed {failed}, running {running}, queued {queued}, "
          f"ETA {eta:6.0f} s ", end="", file=sys.stderr, flush=True)
