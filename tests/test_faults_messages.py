"""Failures a user meets name what they typed or the file that failed, with
what is left: the command line's options, a full disk (a real one, on a
tmpfs, where one can be mounted, and ``/dev/full``), a full standard
output, and a design the plant's conditioning defeats."""
from __future__ import annotations

import os
import subprocess
import sys
import uuid

import pytest

from gree_drake.files import atomic_write, published


def _command(*args, stdout=subprocess.PIPE, cwd=None):
    return subprocess.run([sys.executable, "-m", *args], stdout=stdout,
                          stderr=subprocess.PIPE, text=True, timeout=600, cwd=cwd)


@pytest.mark.parametrize("command", ["gree_drake.simulate", "gree_drake.budget"])
@pytest.mark.parametrize("value, rule", [("1e-300", "settings.log_period: must be <="),
                                         ("nan", "must be a number"),
                                         ("-1", "must be > 0")])
def test_duration_is_refused_as_the_option_typed(tmp_path, command, value, rule):
    """``--duration 1e-300`` was refused as ``settings.log_period``, which the
    user never typed: every refusal now starts with the option and value."""
    r = _command(command, "--duration", value, *(
        ["--out", str(tmp_path / "o")] if command.endswith("simulate") else []))
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: --duration {float(value):g}: "), r.stderr
    assert rule in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_full_standard_output_is_named_after_the_work_is_done(tmp_path):
    """A report printed into a full device was ``error: No space left on
    device`` and exit 2, after the run had finished: now a warning names
    standard output, the exit code is the run's, and its files are there."""
    with open("/dev/full", "w") as full:
        r = _command("gree_drake.simulate", "--duration", "0.02", "--out",
                     str(tmp_path / "o"), "--quiet", stdout=full)
    assert r.returncode == 0                   # the run's own code: it finished
    assert r.stderr.startswith("warning: standard output: No space left on device: the "
                               "command's report was not printed"), r.stderr
    assert r.stderr.strip().endswith("exit 0 is the command's own")
    assert len(r.stderr.strip().splitlines()) == 1
    assert sorted(os.listdir(tmp_path / "o")) == ["config.yaml", "response.png",
                                                  "summary.json", "timeseries.csv"]


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_full_disk_under_a_sweeps_rows_names_results_csv(tmp_path):
    """A row that cannot be written (the kernel's ENOSPC, from /dev/full)
    names ``results.csv`` and what is left of it, where it named nothing."""
    from gree_drake.sweeps.rows import RowWriter
    w = RowWriter(str(tmp_path), ["params.mass.I1"])
    w._f.close()
    w._f = open("/dev/full", "a", newline="", encoding="utf-8")
    import csv
    w._w = csv.DictWriter(w._f, fieldnames=w.columns)
    with pytest.raises(OSError) as e:
        w.write({"index": 0})
    assert e.value.filename == str(tmp_path / "results.csv")
    assert "No space left on device" in str(e.value) and "--resume" in str(e.value)


@pytest.fixture
def small_disk(tmp_path):
    """A 48 KiB tmpfs (root only, and where mounts are allowed), unmounted after."""
    where = tmp_path / f"small-{uuid.uuid4().hex[:6]}"
    where.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=48k", "tmpfs", str(where)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip()[:80]})")
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], capture_output=True)


def test_a_full_disk_while_publishing_names_the_output_and_publishes_nothing(small_disk):
    """A run whose outputs do not fit names the output (not the staging
    folder it was writing in), publishes none of them, keeps the earlier
    run's, and leaves no staging folder."""
    out = small_disk / "run"
    with published(str(out), "summary.json", ("summary.json", "big.bin")) as stage:
        with atomic_write(stage("summary.json")) as f:
            f.write("first")
    with pytest.raises(OSError) as e:
        with published(str(out), "summary.json", ("summary.json", "big.bin")) as stage:
            with atomic_write(stage("big.bin"), "wb") as f:
                f.write(b"x" * 200_000)
            with atomic_write(stage("summary.json")) as f:
                f.write("second")
    assert e.value.filename == str(out / "big.bin")
    assert "none of this run's outputs was published" in str(e.value)
    assert sorted(os.listdir(out)) == ["summary.json"]
    assert (out / "summary.json").read_text() == "first"


def test_a_full_disk_under_simulate_is_one_line_naming_the_output(small_disk):
    r = _command("gree_drake.simulate", "--duration", "0.3", "--out",
                 str(small_disk / "o"), "--quiet")
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: {small_disk / 'o'}/"), r.stderr
    assert "No space left on device: none of this run's outputs was published" in r.stderr
    assert not [n for n in os.listdir(small_disk / "o") if not n.startswith(".")]


def test_an_lqg_the_plants_conditioning_defeats_names_the_parameters(tmp_path):
    """The realistic scenario's sampled LQG on a near-massless rotor
    (I1 = 1e-7, l1 = 0, m1 = 1e-3) was an internal error (AssertionError);
    then a refusal blaming l0 alone. It names the inertia too, before any
    simulation."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text("params:\n  mass:\n    I1: 1.0e-7\n    l1: 0\n    m1: 1.0e-3\n")
    r = _command("gree_drake.simulate", "--scenario", "realistic", "--config", str(cfg),
                 "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "design: the Kalman filter's Riccati solution is too badly conditioned" in r.stderr
    assert "params.mass.I1" in r.stderr and "params.mass.l0" in r.stderr
    assert not (tmp_path / "o" / "summary.json").exists()


@pytest.mark.parametrize("opts", [{}, {"fidelity": "reduced"}, {"sensor": "physical"},
                                  {"friction": "linear"}])
def test_closed_loop_poles_are_the_same_for_every_execution(opts):
    """A compiled build carried a constant dummy state per stateless
    compiled output (Drake needs one), each an exact pole at 0 no signal
    has: 1-2 spurious zeros. They are left out, and the poles agree."""
    import numpy as np
    from gree_drake import GreeParams, build_gree_diagram
    from gree_drake.analysis.linear import closed_loop_poles
    p = GreeParams()
    ref = np.sort_complex(closed_loop_poles(build_gree_diagram(p, execution="python", **opts)))
    assert not np.any(np.abs(ref) < 1e-9)
    for ex in ("compiled", "monolithic"):
        got = np.sort_complex(closed_loop_poles(build_gree_diagram(p, execution=ex, **opts)))
        assert got.shape == ref.shape, ex
        # a near-double accelerometer pole at 2 pi 2 kHz splits by ~1e-5 of itself
        assert np.allclose(got, ref, rtol=1e-5), ex


def test_linearizing_a_compiled_dahl_bearing_at_rest_is_refused_saying_what_to_do():
    """Drake's symbolic derivative of |x| at 0 is 0/0: a compiled Dahl
    bearing at rest raised Drake's bare "NaN is detected"."""
    from gree_drake import GreeParams, build_gree_diagram
    from gree_drake.analysis.linear import closed_loop_poles
    d = build_gree_diagram(GreeParams(), execution="compiled", friction="dahl")
    with pytest.raises(ValueError, match=r"operating point: a compiled block .* "
                                         r"execution='python'"):
        closed_loop_poles(d)
    closed_loop_poles(build_gree_diagram(GreeParams(), execution="python", friction="dahl"))


def test_a_linearizations_context_is_checked_by_name():
    from gree_drake import GreeParams, build_gree_diagram
    from gree_drake.analysis.linear import closed_loop_poles
    d, other = build_gree_diagram(GreeParams()), build_gree_diagram(GreeParams())
    with pytest.raises(TypeError, match=r"context: must be a Context"):
        closed_loop_poles(d, context="x")
    with pytest.raises(ValueError, match=r"context: it is not this diagram's"):
        closed_loop_poles(d, context=other.CreateDefaultContext())
    with pytest.raises(ValueError, match=r"context: its input port\(s\) elevation, .* have "
                                         r"no value"):
        closed_loop_poles(d, context=d.CreateDefaultContext())
    with pytest.raises(ValueError, match=r"elevation: must be a number"):
        closed_loop_poles(d, elevation="x")


def test_the_periodic_monitor_catches_a_spike_between_its_checks():
    """A 240 A current spike past the 100 A bound (motor R 1e-3 ohm, L 1e-7 H,
    the paper scenario) came and went between two periodic checks: status
    ok. The check scans every row logged since the last one, as the
    per-step monitor sees it."""
    from gree_drake.simulation.scenarios import from_yaml_string, run_scenario
    from gree_drake.simulation.settings import SimulationDivergedError
    for monitor in ("periodic", "step"):
        sc = from_yaml_string("params: {motor: {R: 1.0e-3, L: 1.0e-7}}\n"
                              f"settings: {{duration: 0.1, monitor: {monitor}}}\n")
        with pytest.raises(SimulationDivergedError) as e:
            run_scenario(sc)
        s = e.value.result.summary
        assert s["status"] == "diverged" and "motor current" in s["message"], monitor
        assert s["peak_motor_current_A"] > sc.settings.current_bound


def test_a_run_stopped_before_its_second_log_row_reports_the_state_it_stopped_in():
    """The report's PID on the full model with a 1e-3 ohm, 1e-7 H motor
    passes 100 A at 56 us, before the 1 ms log's second row: its summary
    said 0 A, 0 mdeg (the rest row alone). The stopped state is the log's
    last row, so the figures hold what stopped it."""
    import numpy as np
    from gree_drake.simulation.scenarios import from_yaml_string, run_scenario
    from gree_drake.simulation.settings import SimulationDivergedError
    sc = from_yaml_string("model: {fidelity: full}\ncontroller: {kind: pid}\n"
                          "params: {motor: {R: 1.0e-3, L: 1.0e-7}}\n"
                          "settings: {duration: 1.0, fixed_step: false, monitor: step}\n")
    with pytest.raises(SimulationDivergedError) as e:
        run_scenario(sc)
    r = e.value.result
    s = r.summary
    assert s["status"] == "diverged" and s["simulated_s"] < sc.settings.log_period
    assert s["peak_motor_current_A"] > sc.settings.current_bound
    assert f"{s['peak_motor_current_A']:.4g} A exceeds" in s["message"]
    assert r.t[-1] == s["simulated_s"] and np.all(np.diff(r.t) > 0)


def test_a_log_too_sparse_for_the_track_is_refused_naming_log_period():
    """The summary's peak and rms are the logged rows': logged once over the
    run (log_period == duration) the peak came out 12x low. At least 10 rows
    a run, and 20 a period of the track's jitter, or refused before the run."""
    from gree_drake.simulation.scenarios import from_yaml_string, run_scenario
    for text, match in [("settings: {duration: 1.0, log_period: 1.0}",
                         r"settings.log_period: must be <= settings.duration / 10"),
                        ("settings: {duration: 1.0, log_period: 0.01}",
                         r"settings.log_period: 0.01 s logs 5 rows a period of the track's "
                         r"20 Hz jitter")]:
        with pytest.raises(ValueError, match=match):
            run_scenario(from_yaml_string(text + "\n"))


def test_a_config_of_too_many_values_is_refused_while_it_is_parsed(tmp_path):
    """A legal 4 MiB config of small values took 70-200 s to parse: configs
    are now at most 1 MiB and 20,000 values, the count refused as the parser
    reaches it (a dense 1 MiB list is refused at its 20,001st value)."""
    from gree_drake import config, files
    from gree_drake.config import load_yaml_mapping
    text = "assumptions: [" + ",".join("0" for _ in range(config.MAX_YAML_NODES + 5)) + "]\n"
    assert len(text) < files.MAX_TEXT_BYTES
    with pytest.raises(ValueError, match=rf"x: line 1: more than {config.MAX_YAML_NODES} "
                                         r"values"):
        load_yaml_mapping(text, "x")
    ok = "assumptions: [" + ",".join("0" for _ in range(config.MAX_YAML_NODES - 10)) + "]\n"
    assert load_yaml_mapping(ok, "x")["assumptions"][-1] == 0
    big = tmp_path / "big.yaml"
    big.write_text("description: '" + "x" * files.MAX_TEXT_BYTES + "'\n")
    r = _command("gree_drake.simulate", "--config", str(big), "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "--config" in r.stderr and "MiB" in r.stderr, r.stderr


def test_a_large_sweep_says_it_is_checking_its_draws(tmp_path):
    """100,000 samples' draws took minutes to check with no output: a sweep
    of 10,000 or more says so first (the check is about 1 ms a sample)."""
    spec = tmp_path / "s.yaml"
    spec.write_text("scenario: paper\nsamples: 10000\nseed: 1\n"
                    "vary:\n  params.mass.I1: {normal: [0.0, 1.0]}\n")
    r = _command("gree_drake.sweep", str(spec), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert lines[0].startswith("checking the 10000 samples' draws before anything runs")
    assert lines[1].startswith("error: vary.params.mass.I1: sample ") and len(lines) == 2


@pytest.mark.parametrize("mend, match", [
    ("duplicate", r"line 4: sample 0 is given twice \(first at line 2\)"),
    ("nan", r"line 2: peak_error_mdeg is nan, which a sweep never writes"),
    ("inf", r"line 3: rms_error_mdeg is -inf, which a sweep never writes"),
])
def test_resume_refuses_rows_a_sweep_never_writes(tmp_path, mend, match):
    """Resume kept the last of two rows of one index, and read nan and inf
    figures as numbers: each is now refused naming the file and line. A
    figure that is missing is an empty cell, which the writer writes for a
    non-finite one too."""
    from gree_drake.sweeps.rows import RowWriter, read_rows
    w = RowWriter(str(tmp_path), ["params.mass.I1"])
    for i in (0, 1):
        w.write({"index": i, "status": "ok", "peak_error_mdeg": 0.25, "rms_error_mdeg": 0.19,
                 "vary.params.mass.I1": 0.013})
    w.write({"index": 2, "status": "diverged", "peak_error_mdeg": float("nan"),
             "vary.params.mass.I1": 0.013})
    w.close()
    rows = read_rows(str(tmp_path), ["params.mass.I1"])
    assert [r["index"] for r in rows] == [0, 1, 2] and rows[2]["peak_error_mdeg"] is None
    path = tmp_path / "results.csv"
    lines = path.read_text().splitlines()
    if mend == "duplicate":
        lines.insert(3, lines[1])
    else:
        k = lines[0].split(",").index("peak_error_mdeg" if mend == "nan" else "rms_error_mdeg")
        row = 1 if mend == "nan" else 2
        cells = lines[row].split(",")
        cells[k] = "nan" if mend == "nan" else "-inf"
        lines[row] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=match):
        read_rows(str(tmp_path), ["params.mass.I1"])


def test_resume_refuses_rows_another_version_computed(tmp_path):
    """Rows computed under another drake (as spec.json records it) would mix
    two models' figures in one sweep, and rows whose spec.json records no
    versions cannot be checked: both refused before anything runs."""
    import json
    from gree_drake.files import write_json
    from gree_drake.sweeps.engine import run_sweep
    from gree_drake.sweeps.folder import versions
    from gree_drake.sweeps.rows import RowWriter
    from gree_drake.sweeps.spec import spec_from_mapping
    spec = spec_from_mapping({"scenario": "paper", "samples": 2, "seed": 1,
                              "settings": {"duration": 0.02},
                              "vary": {"params.mass.I1": {"relative_normal": 0.05}}})
    out = tmp_path / "sweep"
    out.mkdir()
    w = RowWriter(str(out), list(spec.vary))
    w.write({"index": 0, "status": "ok", **{f"vary.{k}": v for k, v in spec.draw(0).items()}})
    w.close()
    for recorded, match in [({**versions(), "drake": "1.40.0"},
                             r"computed by another version \(drake 1.40.0 there, "),
                            (None, r"records no package versions")]:
        plain = spec.to_plain() if recorded is None else {**spec.to_plain(),
                                                          "versions": recorded}
        write_json(str(out / "spec.json"), plain)
        with pytest.raises(ValueError, match=match):
            run_sweep(spec, str(out), resume=True)
    assert json.loads((out / "spec.json").read_text()) == spec.to_plain()   # untouched


def test_a_grid_with_fewer_samples_than_combinations_is_refused():
    """A 3x3 grid with 4 samples ran 4 combinations and said nothing of the
    5 it never ran: refused, naming the grids and the count."""
    from gree_drake.sweeps.spec import spec_from_mapping
    vary = {"model.friction": {"grid": ["hybrid", "dahl", "linear"]},
            "params.accelerometer.SF": {"grid": [287.0, 290.0, 300.0]}}
    with pytest.raises(ValueError, match=r"samples: 4 is fewer than the 9 combinations of the "
                                         r"grids \(model.friction, params.accelerometer.SF\): "
                                         r"5 would never run"):
        spec_from_mapping({"scenario": "paper", "samples": 4, "vary": vary})
    assert spec_from_mapping({"scenario": "paper", "samples": 9, "vary": vary}).grid_size() == 9


@pytest.mark.parametrize("reader", ["read_text", "load_vibration"])
def test_a_fifo_swapped_in_after_the_check_is_refused_not_waited_on(tmp_path, reader):
    """A FIFO put in the file's place between the check (a stat) and the
    open hung the reader: the file is opened without blocking and checked
    again on what was opened."""
    code = (
        "import os, sys\n"
        "from gree_drake import files\n"
        "from gree_drake.simulation import vibration\n"
        f"path = {str(tmp_path / 'in.csv')!r}\n"
        "open(path, 'w').write('time,ax,ay\\n0,0,0\\n1,0,0\\n')\n"
        "real = files.check_input_file\n"
        "def swap(*a, **k):\n"
        "    out = real(*a, **k)\n"
        "    os.unlink(path); os.mkfifo(path)\n"
        "    return out\n"
        "files.check_input_file = swap\n"
        "try:\n"
        f"    files.read_text(path, 'x') if {reader!r} == 'read_text' else "
        "vibration.load_vibration(path)\n"
        "    print('read')\n"
        "except ValueError as e:\n"
        "    print(e)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert "was replaced by a FIFO (named pipe) while it was opened" in r.stdout, (
        r.stdout + r.stderr[-800:])


def test_the_results_table_says_what_ran():
    """The table said friction=hybrid where the Dahl form ran, and
    "accuracy None" for a fixed step; a figure the run did not log is
    "none", where the table raised."""
    from gree_drake.simulation.outputs import summary_table
    from gree_drake.simulation.scenarios import run_scenario, scenario
    sc = scenario("paper")
    sc.settings.duration = 0.02
    table = summary_table(run_scenario(sc).summary)
    assert "friction=hybrid (run as its continuous Dahl form, Eq. 8)" in table
    assert f"bogacki_shampine3, accuracy {sc.settings.accuracy:g}" in table
    sc.settings.integrator, sc.settings.fixed_step, sc.settings.max_step = (
        "runge_kutta3", True, 5e-4)
    s = dict(run_scenario(sc).summary)
    table = summary_table(s)
    assert f"fixed step {s['max_step_s']:g} s" in table and "accuracy None" not in table
    s.update(peak_error_mdeg=None, peak_motor_current_A=None)
    table = summary_table(s)
    assert "peak error          none" in table and "peak motor current  none" in table
