"""Signals at any moment: Ctrl-C while a command starts is one line and
exit 130 (no traceback, no Drake "initialization failed"), and SIGTERM
during a run keeps what was simulated, as Ctrl-C does."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from gree_drake.cli import _interrupted

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _command(out, *args):
    return subprocess.Popen([sys.executable, "-m", "gree_drake.simulate", "--out", str(out),
                             "--quiet", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT)


def _in_pythons_start_up(returncode, err):
    """A SIGINT that fell in the interpreter's own start-up, before any of
    the package runs (docs/faults.md): killed before Python handles signals,
    or Python's fatal error while it imports ``site``."""
    return returncode == -signal.SIGINT or "init_import_site" in err


@pytest.mark.parametrize("delay", [0.05, 0.15, 0.25, 0.35, 0.5, 0.8, 1.2])
def test_ctrl_c_while_a_command_starts_is_one_line(tmp_path, delay):
    """From the package's first line on, a Ctrl-C is one line and exit 130.
    On a loaded machine the interpreter's own start-up (Python's, not the
    package's) can outlast ``delay``: such a try must have written nothing,
    and is tried again half a second later, up to four times."""
    for attempt in range(4):
        out = tmp_path / f"out{attempt}"
        p = _command(out, "--duration", "0.2")
        time.sleep(delay + 0.5 * attempt)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
        if not _in_pythons_start_up(p.returncode, err):
            break
        assert not out.exists(), err[-1500:]
    else:
        pytest.fail(f"every Ctrl-C fell in Python's own start-up: {err[-1500:]}")
    lines = err.strip().splitlines()
    if p.returncode == 0:                    # it finished first
        return
    assert p.returncode == 130 and len(lines) == 1, err[-1500:]
    assert lines[0].startswith("interrupted (Ctrl-C)")


def test_sigterm_during_a_run_keeps_what_was_simulated(tmp_path):
    """SIGTERM used to kill the run and lose every simulated second; now it
    stops the run as Ctrl-C does: exit 130, one line, the outputs of the
    time simulated written and the summary saying so."""
    out = tmp_path / "out"
    p = _command(out, "--scenario", "realistic", "--duration", "60")
    time.sleep(6.0)                           # the run is stepping by then
    assert p.poll() is None
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err[-1500:]
    assert "SIGTERM" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted"


def test_an_import_broken_by_ctrl_c_is_an_interrupt():
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            raise ImportError("initialization failed") from e
    except ImportError as e:
        assert _interrupted(e)
    assert not _interrupted(ValueError("x"))


def test_a_second_ctrl_c_in_a_sweep_waits_for_its_summary(tmp_path):
    """Ctrl-C twice, 0.3 s apart, to the sweep's whole process group (as a
    terminal sends it, workers included): exit 130 in a few lines (not 61 of
    distributed's tracebacks), and the finished rows summarized, the figure
    written."""
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"scenario": "paper", "samples": 20, "seed": 3,
                                "settings": {"duration": 0.3},
                                "vary": {"vibration.synthetic.seed": {"integers": [0, 1000]}}}))
    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "gree_drake.sweep", str(spec), "--out", str(out),
                          "--workers", "2", "--quiet"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, cwd=ROOT, start_new_session=True)
    rows = out / "results.csv"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and p.poll() is None:
        if rows.exists() and len(rows.read_text().splitlines()) >= 3:
            break
        time.sleep(0.1)
    os.killpg(p.pid, signal.SIGINT)
    time.sleep(0.3)
    try:
        os.killpg(p.pid, signal.SIGINT)
    except ProcessLookupError:
        pass
    _, err = p.communicate(timeout=180)
    assert p.returncode == 130, err[-2000:]
    assert len(err.strip().splitlines()) <= 3 and "Traceback" not in err, err[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["finished"] >= 2 and (out / "sweep.png").stat().st_size > 0


@pytest.mark.parametrize("code", [0, 2, 130])
def test_a_command_ends_with_its_code_and_its_output_flushed(code):
    """An interrupted command ends at once (``os._exit``) after flushing
    what it printed; any other code is an ordinary exit."""
    p = subprocess.run([sys.executable, "-c",
                        "import sys\nfrom gree_drake.cli import exit_command\n"
                        "print('report', end='')\nprint('line', file=sys.stderr, end='')\n"
                        f"exit_command({code})"],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert (p.returncode, p.stdout, p.stderr) == (code, "report", "line")
