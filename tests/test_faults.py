"""Faults, bad inputs and abuse, a class at a time: kills during writes, a full
disk, a reused output folder, concurrent and foreign sweeps, files that are
not files, YAML bombs, a step that never ends, absurd values and wrong types.
Each test's input is one of its class; the class is what is mended."""
import errno
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from gree_drake import GreeParams, build_gree_diagram, files
from gree_drake.cli import EXIT_CODES
from gree_drake.simulate import main as simulate_main
from gree_drake.simulation import scenarios
from gree_drake.simulation.run import simulate
from gree_drake.simulation.settings import SimulationDivergedError, SimulationSettings
from gree_drake.simulation.vibration import VibrationFileError, load_vibration
from gree_drake.sweeps import results
from gree_drake.sweeps.rows import RowWriter
from gree_drake.sweeps.engine import connect, run_sweep
from gree_drake.sweeps.spec import spec_from_mapping

BAD = EXIT_CODES["bad_input"]
SPEC = {"scenario": "paper", "samples": 6, "seed": 3, "settings": {"duration": 0.02},
        "vary": {"params.friction.Tc": {"relative_uniform": 0.2},
                 "controller.f_hz": {"grid": [[0.01, 300, 300], [0.01, 500, 500]]}}}


def _spec(**changes):
    return spec_from_mapping({**json.loads(json.dumps(SPEC)), **changes})


# ----- writes: killed, failed, full disk -------------------------------------------------

def test_a_write_killed_between_temp_and_rename_keeps_the_last_good_file(tmp_path):
    """A subprocess killed (SIGKILL) at the rename: the target is the last
    complete version, never a truncated one."""
    target = tmp_path / "summary.json"
    files.write_json(str(target), {"run": "good"})
    code = ("import os, signal\n"
            "from gree_drake import files\n"
            "os.replace = lambda a, b: os.kill(os.getpid(), signal.SIGKILL)\n"
            f"files.write_json({str(target)!r}, {{'run': 'new', 'big': list(range(100000))}})\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert json.loads(target.read_text()) == {"run": "good"}


@pytest.mark.parametrize("where", ["write", "fsync", "replace"])
def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch, where):
    target = tmp_path / "timeseries.csv"
    target.write_text("old,complete\n")
    full = OSError(errno.ENOSPC, "No space left on device")

    def fail(*a, **k):
        raise full

    if where == "fsync":
        monkeypatch.setattr(files.os, "fsync", fail)
    elif where == "replace":
        monkeypatch.setattr(files.os, "replace", fail)
    with pytest.raises(OSError) as e:
        with files.atomic_write(str(target)) as f:
            f.write("new,partial\n")
            if where == "write":
                raise full
    assert e.value.filename == str(target) and e.value.errno == errno.ENOSPC
    assert "previous version is kept" in e.value.strerror
    assert target.read_text() == "old,complete\n"
    assert os.listdir(tmp_path) == ["timeseries.csv"]


def test_a_full_disk_names_the_file_and_writes_no_summary(tmp_path, monkeypatch, capsys):
    """The time series cannot be written: exit 2 naming it, and no summary.json
    that would claim a run whose data is missing."""
    real = files.os.fsync

    def fsync(fd):
        if os.readlink(f"/proc/self/fd/{fd}").count("timeseries"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd)

    monkeypatch.setattr(files.os, "fsync", fsync)
    out = tmp_path / "o"
    code = simulate_main(["--duration", "0.01", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert code == BAD
    assert f"{out}/timeseries.csv: No space left on device: none of this run's outputs was published" in err
    assert "Traceback" not in err
    assert not (out / "summary.json").exists()


def test_json_outputs_hold_no_nan_or_infinity(tmp_path):
    path = files.write_json(str(tmp_path / "s.json"),
                            {"a": math.inf, "b": [math.nan, 1.0], "c": {"d": -math.inf}})

    def refuse(name):
        raise AssertionError(f"{name} in JSON")

    assert json.loads(open(path).read(), parse_constant=refuse) == {
        "a": None, "b": [None, 1.0], "c": {"d": None}}


def test_a_reused_out_folder_holds_one_runs_outputs(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "timeseries.npz").write_bytes(b"an earlier run's long log")
    (out / "notes.txt").write_text("mine")
    assert simulate_main(["--duration", "0.01", "--out", str(out), "--quiet"]) == 0
    said = capsys.readouterr().out
    assert not (out / "timeseries.npz").exists()
    assert "removed an earlier run's" in said and "timeseries.npz" in said
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(os.listdir(out)) == ["config.yaml", "notes.txt", "response.png",
                                       "summary.json", "timeseries.csv"]


# ----- sweeps: concurrent, truncated, foreign ----------------------------------------------

def test_two_sweeps_into_one_folder_the_second_is_refused(tmp_path):
    out = tmp_path / "sweep"
    with files.folder_lock(str(out), "--out", ".sweep.lock"):
        with pytest.raises(ValueError, match=r"^--out: .* is in use by another run"):
            run_sweep(_spec(), str(out), scheduler="tcp://127.0.0.1:1")
    assert not (out / "results.csv").exists()


def test_a_lock_goes_with_its_process(tmp_path):
    """A sweep killed while holding the lock leaves none behind."""
    out = tmp_path / "sweep"
    code = ("import os, signal\nfrom gree_drake import files\n"
            f"with files.folder_lock({str(out)!r}, '--out'):\n"
            "    os.kill(os.getpid(), signal.SIGKILL)\n")
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == -9
    with files.folder_lock(str(out), "--out"):
        pass


def _rows_file(out, spec, indices, override=None):
    fields = list(spec.vary)
    w = RowWriter(str(out), fields)
    for i in indices:
        row = {"index": i, "status": "ok", "message": None, "peak_error_mdeg": 0.1 * i,
               **{f"vary.{k}": v for k, v in spec.draw(i).items()}}
        row.update((override or {}).get(i, {}))
        w.write(row)
    w.close()
    return out / "results.csv"


def test_a_resume_drops_a_row_cut_by_a_kill_and_runs_it_again(tmp_path):
    spec = _spec()
    path = _rows_file(tmp_path, spec, [0, 1, 2])
    whole = path.read_bytes()
    path.write_bytes(whole[:-7])                      # the last row cut mid-way
    rows = results.read_rows(str(tmp_path), list(spec.vary), spec)
    assert [r["index"] for r in rows] == [0, 1]
    _rows_file(tmp_path, spec, [2])                   # the writer mends the tail first
    assert path.read_bytes() == whole


@pytest.mark.parametrize("override, message", [
    ({1: {"index": 99}}, r"line 3: index 99 is outside this spec's samples 0\.\.5"),
    ({1: {"vary.params.friction.Tc": 0.004}}, r"line 3: sample 1's params\.friction\.Tc is "
                                              r"0\.004 where this spec draws"),
    ({1: {"status": "fine"}}, r"line 3: status 'fine' is not one of"),
])
def test_a_resume_refuses_a_foreign_row_naming_the_line(tmp_path, override, message):
    spec = _spec()
    _rows_file(tmp_path, spec, [0, 1, 2], override)
    with pytest.raises(ValueError, match=message):
        results.read_rows(str(tmp_path), list(spec.vary), spec)


def test_rows_of_another_seed_are_refused_on_resume(tmp_path):
    _rows_file(tmp_path, _spec(seed=4), [0, 1])
    with pytest.raises(ValueError, match=r"results\.csv, line 2: sample 0's "
                                         r"params\.friction\.Tc .* another spec or seed"):
        results.read_rows(str(tmp_path), list(_spec().vary), _spec())


def test_a_garbled_row_is_refused_naming_the_file_and_line(tmp_path):
    spec = _spec()
    path = _rows_file(tmp_path, spec, [0, 1, 2])
    lines = path.read_text().splitlines(keepends=True)
    lines[2] = "1,ok,,abc\n"
    path.write_text("".join(lines))
    with pytest.raises(ValueError, match=r"results\.csv, line 3: 4 cells where the header "
                                         r"has \d+ \(a garbled row"):
        results.read_rows(str(tmp_path), list(spec.vary), spec)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(min_value=0, max_value=10_000),
       junk=st.one_of(st.none(), st.binary(min_size=1, max_size=40)))
def test_any_resume_file_reads_as_this_specs_rows_or_is_refused_by_name(tmp_path, cut, junk):
    """Cut anywhere, with bytes inserted: either some of this spec's own rows
    (the file's complete lines, each checked) or a ValueError naming the
    file; never another exception, never a row the spec would not draw."""
    spec = _spec()
    out = tmp_path / f"r{cut}-{abs(hash(junk)) % 10 ** 8}"
    out.mkdir()
    path = _rows_file(out, spec, range(6))
    data = path.read_bytes()
    k = cut % (len(data) + 1)
    data = data[:k] + (junk or b"") + data[k:] if junk else data[:k]
    path.write_bytes(data)
    try:
        rows = results.read_rows(str(out), list(spec.vary), spec)
    except ValueError as e:
        assert str(path) in str(e)
        return
    for r in rows:
        assert 0 <= r["index"] < spec.samples
        assert r["vary.params.friction.Tc"] == spec.draw(r["index"])["params.friction.Tc"]


def test_sweeps_are_bounded(tmp_path):
    with pytest.raises(ValueError, match=r"^samples: 1000000000 is over the 100000"):
        _spec(samples=10 ** 9)
    with pytest.raises(ValueError, match=r"^--workers: 100000 is over the"):
        connect(workers=100_000)
    with pytest.raises(ValueError, match=r"^--scheduler: 'http://127\.0\.0\.1:8000' is not "
                                         r"a dask scheduler's address"):
        connect("http://127.0.0.1:8000")


def test_a_scheduler_that_never_speaks_dask_is_refused_within_its_timeout():
    """A server that accepts the connection and says nothing (an HTTP server
    waiting for a request) cannot hold the command."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)
    held = []
    stop = threading.Event()

    def accept():
        srv.settimeout(0.2)
        while not stop.is_set():
            try:
                held.append(srv.accept()[0])
            except OSError:
                pass

    threading.Thread(target=accept, daemon=True).start()
    t0 = time.monotonic()
    try:
        with pytest.raises(ValueError, match=r"^--scheduler: "):
            connect(f"tcp://127.0.0.1:{srv.getsockname()[1]}", timeout=1.0)
    finally:
        stop.set()
        srv.close()
    assert time.monotonic() - t0 < 30


# ----- inputs that are not files, or too big -----------------------------------------------

@pytest.mark.parametrize("flag", ["--config", "--vibration"])
def test_a_fifo_is_refused_without_opening_it(tmp_path, flag):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    proc = subprocess.run([sys.executable, "-m", "gree_drake.simulate", flag, str(fifo),
                           "--out", str(tmp_path / "o")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == BAD, proc.stderr
    assert "is a FIFO (named pipe); only a regular file is read" in proc.stderr


def test_a_device_is_not_a_vibration_record():
    with pytest.raises(VibrationFileError, match=r"'/dev/zero' is a device"):
        load_vibration("/dev/zero")


def test_inputs_are_bounded_in_size(tmp_path):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as f:
        f.truncate(5 * 2 ** 20)                     # sparse: nothing is written
    assert simulate_main(["--config", str(big), "--out", str(tmp_path / "o")]) == BAD
    record = tmp_path / "big.csv"
    with open(record, "wb") as f:
        f.truncate(files.MAX_RECORD_BYTES + 1)
    with pytest.raises(VibrationFileError, match=r"over the 512 MiB this reads"):
        load_vibration(str(record))


def test_nul_bytes_and_random_bytes_are_refused_by_name(tmp_path, capsys):
    nul = tmp_path / "nul.csv"
    nul.write_bytes(b"time,ax,ay\n" + b"\0" * 1000)
    with pytest.raises(VibrationFileError, match=r"nul\.csv: line 2: not a number") as e:
        load_vibration(str(nul))
    assert len(str(e.value)) < len(str(nul)) + 200          # the row quoted in part
    noise = tmp_path / "noise.yaml"
    noise.write_bytes(bytes(range(256)) * 4)
    assert simulate_main(["--config", str(noise), "--out", str(tmp_path / "o")]) == BAD
    assert "--config: " in capsys.readouterr().err


@pytest.mark.parametrize("arrays, message", [
    ({"ax": np.ones(3) * 1j}, "array 'ax' is complex128"),
    ({"ay": np.ones(3, bool)}, "array 'ay' is bool"),
])
def test_an_npz_of_non_real_arrays_is_refused(tmp_path, arrays, message):
    cols = {"time": np.arange(3.0), "ax": np.zeros(3), "ay": np.zeros(3), **arrays}
    path = tmp_path / "r.npz"
    np.savez(path, **cols)
    with pytest.raises(VibrationFileError, match=message):
        load_vibration(str(path))


def test_an_absurd_acceleration_is_refused_without_warnings(tmp_path):
    path = tmp_path / "g.csv"
    path.write_text("time,ax,ay\n0,0,0\n0.1,1e308,0\n0.2,0,0\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(VibrationFileError, match=r"column 'ax' has a non-finite value"):
            load_vibration(str(path), unit="g")
    path.write_text("time,ax,ay\n0,0,0\n0.1,200,0\n0.2,0,0\n")
    with pytest.raises(VibrationFileError, match=r"line 3 is 1961 m/s\^2, past the 1000"):
        load_vibration(str(path), unit="g")


# ----- YAML that is too much ------------------------------------------------------------------

BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [{', '.join(['*' + p] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi"))


@pytest.mark.parametrize("text, message", [
    ("assumptions:\n  " + BOMB.replace("\n", "\n  "), r"line \d+: a YAML alias"),
    ("model: " + "[" * 5000 + "]" * 5000 + "\n", r"nested deeper than 32 levels"),
    ("!!python/object:os.system {}\n", r"line 1: a YAML tag \(!!python/object:os.system\); "
                                       r"tags are not read here"),
    ("1: 2\n", r"line 1: the key 1 is not a name"),
])
def test_yaml_that_expands_nests_or_constructs_is_refused_at_once(tmp_path, capsys, text,
                                                                  message):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    t0 = time.monotonic()
    assert simulate_main(["--config", str(path), "--out", str(tmp_path / "o")]) == BAD
    err = capsys.readouterr().err
    assert time.monotonic() - t0 < 10
    assert len(err.strip().splitlines()) == 1, err
    import re
    assert re.search(message, err), err


# ----- runs that never end, absurd values ---------------------------------------------------

def _stuck_controller(swallow: list | None = None):
    """The PID's ports; once past t = 1 ms its output never returns. With
    ``swallow`` (a list) it swallows the first interrupt, noting it there."""
    from pydrake.systems.framework import BasicVector, LeafSystem

    class Stuck(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("accelerometer_voltage", 1)
            self.DeclareVectorInputPort("accelerometer_voltage_rate", 1)
            self.DeclareVectorOutputPort("voltage_command", 1, self._calc)

        def _calc(self, context, out: BasicVector):
            while context.get_time() > 1e-3:
                try:
                    time.sleep(0.01)
                except KeyboardInterrupt:
                    if swallow is None or swallow:
                        raise
                    swallow.append(time.monotonic())
            out.SetAtIndex(0, 0.0)

    return Stuck()


def test_a_step_that_never_ends_is_stopped_by_the_wall_budget():
    st_ = SimulationSettings(duration=1.0, max_wall_seconds=1.0, execution="python")
    t0 = time.monotonic()
    with pytest.raises(SimulationDivergedError) as e:
        simulate(controller=_stuck_controller(), settings=st_, options=None)
    assert e.value.reason == "wall_budget"
    assert "inside one step" in str(e.value)
    assert e.value.result.summary["status"] == "wall_budget"
    assert time.monotonic() - t0 < 60


def test_the_wall_budget_holds_where_sigint_is_ignored():
    """A process started in the background has SIGINT ignored (so Python installs
    no handler and an interrupt of the main thread would do nothing): the
    watchdog installs Python's while it is armed, and restores the disposition."""
    import signal
    before = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        st_ = SimulationSettings(duration=1.0, max_wall_seconds=1.0, execution="python")
        with pytest.raises(SimulationDivergedError) as e:
            simulate(controller=_stuck_controller(), settings=st_, options=None)
        assert e.value.reason == "wall_budget"
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def test_an_interrupt_the_step_swallows_is_repeated_until_it_gives_way():
    """A step whose Python code swallows the watchdog's first interrupt (as
    code under load can): the watchdog interrupts again a second later."""
    swallowed = []
    st_ = SimulationSettings(duration=1.0, max_wall_seconds=1.0, execution="python")
    t0 = time.monotonic()
    with pytest.raises(SimulationDivergedError) as e:
        simulate(controller=_stuck_controller(swallowed), settings=st_, options=None)
    assert e.value.reason == "wall_budget" and len(swallowed) == 1
    assert time.monotonic() - t0 < 60


@pytest.mark.parametrize("yaml_text, message", [
    ("params: {mass: {I1: 1.0e300}}", r"^params\.mass\.I1: must be within 1e-07\.\.10, the "
                                      r"range the model is valid in"),
    ("track: {elevation_deg: 1.0e300}", r"^track\.elevation_deg: must be within -360\.\.360"),
    ("vibration: {synthetic: {sample_rate_hz: 1.0e9}}",
     r"^vibration\.synthetic\.sample_rate_hz: must be within 1\.\.100000 Hz"),
    ("settings: {duration: 1.0e7}", r"^settings\.duration: must be within 0\.\.1e\+06 s"),
])
def test_absurd_values_are_refused_before_running(yaml_text, message):
    with pytest.raises(ValueError, match=message):
        scenarios.from_yaml_string(yaml_text)


# ----- the API with wrong types -------------------------------------------------------------

def _analysis():
    import gree_drake.analysis as analysis
    return analysis


def _lqg():
    from gree_drake import design_lqg
    return design_lqg


@pytest.mark.parametrize("call, message", [
    (lambda: build_gree_diagram("x"), r"^params: must be a GreeParams \(got str\)"),
    (lambda: build_gree_diagram(options=42), r"^options: must be a ModelOptions"),
    (lambda: build_gree_diagram(controller=3.5), r"^controller: must be a kind"),
    (lambda: build_gree_diagram(controller=(1.0, 2.0)), r"^controller: a tuple is"),
    (lambda: build_gree_diagram(fast=True), r"^fast: not an argument"),
    (lambda: simulate(vibration=np.zeros(3)), r"^vibration: must be a VibrationRecord"),
    (lambda: simulate(settings=3), r"^settings: must be a SimulationSettings"),
    (lambda: simulate(elevation="x"), r"^elevation: must be an ElevationInput"),
    (lambda: run_sweep(SPEC, "/tmp"), r"^spec: must be a SweepSpec"),
    (lambda: run_sweep(_spec(), "/etc/hostname"), r"^--out: '/etc/hostname' is not a folder"),
    (lambda: GreeParams(mass="x"), r"^mass: must be a MassProperties"),
    (lambda: _analysis().linearize(build_gree_diagram(), 5), r"^input_port: must be a port"),
    (lambda: _analysis().frequency_response(build_gree_diagram(), [1.0], output_port=None),
     r"^output_port: must be a port's name"),
    (lambda: _analysis().closed_loop_poles("x"), r"^diagram: must be a Drake System"),
    (lambda: scenarios.run_scenario("paper"), r"^sc: must be a Scenario"),
    (lambda: _lqg()("x"), r"^params: must be a GreeParams"),
])
def test_every_entry_names_the_argument_of_a_wrong_type(call, message):
    from gree_drake.controllers.pid import design_pid
    with pytest.raises((TypeError, ValueError), match=message):
        call()
    with pytest.raises(TypeError, match=r"^f_hz: must be three frequencies"):
        design_pid(f_hz=5)


def test_ctrl_c_in_a_sweep_says_one_line_and_keeps_its_rows(tmp_path):
    """SIGINT once a row is in: exit 130, one line on stderr (the workers'
    cancellations are not the command's to report), the rows kept and summed."""
    spec = tmp_path / "spec.yaml"
    spec.write_text("scenario: paper\nsamples: 20\nseed: 1\nsettings: {duration: 60}\n"
                    "vary:\n  params.friction.Tc: {relative_uniform: 0.2}\n")
    out = tmp_path / "sweep"
    # SIGINT's default in the child: a shell that starts the tests in the
    # background has it ignored, and a child inherits that
    p = subprocess.Popen([sys.executable, "-m", "gree_drake.sweep", str(spec), "--out",
                          str(out), "--workers", "2"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    rows = out / "results.csv"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120 and p.poll() is None and not (
            rows.exists() and rows.read_text().count("\n") >= 2):
        time.sleep(0.1)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == EXIT_CODES["interrupted"], err
    assert err.strip().splitlines() == ["interrupted (Ctrl-C)"], err
    kept = results.read_rows(str(out), ["params.friction.Tc"])
    assert 1 <= len(kept) < 20
    assert json.loads((out / "summary.json").read_text())["finished"] == len(kept)


def test_the_bounds_page_states_the_bounds_the_code_holds():
    """docs/faults.md's figures are the constants themselves."""
    from gree_drake import config
    from gree_drake.simulation import settings as st_mod, vibration
    from gree_drake.sweeps import engine, spec
    from gree_drake import budget, cli, pointing_study
    from gree_drake.pointing import uncertainty
    from gree_drake.simulation import run
    page = open(os.path.join(os.path.dirname(__file__), "..", "docs", "faults.md")).read()
    for figure in (f"{files.MAX_TEXT_BYTES // 2 ** 20} MiB (`files.MAX_TEXT_BYTES`)",
                   f"{files.MAX_RECORD_BYTES // 2 ** 20} MiB (`files.MAX_RECORD_BYTES`",
                   f"{vibration.MAX_ACCELERATION:g} m/s^2",
                   f"{config.MAX_YAML_DEPTH} levels",
                   f"{config.MAX_YAML_NODES} values (`config.MAX_YAML_NODES`)",
                   f"{st_mod.MIN_LOG_ROWS} rows a run (`simulation.settings.MIN_LOG_ROWS`)",
                   f"{st_mod.MAX_DURATION:g} s (`simulation.settings.MAX_DURATION`)",
                   f"{vibration.MAX_SAMPLE_RATE_HZ:g} Hz",
                   f"{vibration.MAX_SYNTHETIC_SAMPLES:g} samples",
                   f"{spec.MAX_SAMPLES} samples",
                   f"{engine.MAX_WORKERS_PER_CORE} local\n  workers a core",
                   f"{pointing_study.MAX_DURATION_S:g} s (`pointing_study.MAX_DURATION_S`)",
                   f"{uncertainty.MAX_MEMBERS} members (`pointing.uncertainty.MAX_MEMBERS`)",
                   f"1 to {uncertainty.MAX_INFLATE:g} (`MAX_INFLATE`)",
                   f"least {pointing_study.MIN_DURATION_S:g} s (`MIN_DURATION_S`)",
                   f"at most\n  {pointing_study.MAX_MODE_SCALE:g} (`--mode-scale`",
                   f"0..{cli.MAX_SEED} (`cli.MAX_SEED`",
                   f"{budget.MIN_READOUT_HZ:g}..{budget.MAX_READOUT_HZ:g} Hz",
                   f"0.1..{budget.MAX_K_SIGMA:g} (`MAX_K_SIGMA`)",
                   f"up to {budget.MAX_HORIZON_DAYS:g}\n  (`MAX_HORIZON_DAYS`)",
                   f"at least {run.STEPS_PER_JITTER_PERIOD}\n  steps a period"):
        assert figure in page, figure
