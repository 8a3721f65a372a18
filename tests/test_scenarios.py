"""The simulate command, its scenarios, vibration inputs and bad-input handling (issue 5)."""
import csv
import json
import math
import subprocess
import sys

import numpy as np
import scipy.signal
import pytest

from gree_drake.simulation import scenarios, vibration
from gree_drake.cli import EXIT_CODES
from gree_drake.simulate import main

EXIT_BAD_INPUT, EXIT_DIVERGED = EXIT_CODES["bad_input"], EXIT_CODES["diverged"]
from gree_drake.simulation.scenarios import run_scenario
from gree_drake.units import RAD_TO_MDEG
from gree_drake.simulation.vibration import (SyntheticVibration, VibrationFileError, load_vibration,
                                  write_vibration_csv)


def _short(name, duration=0.3, **settings):
    s = scenarios.scenario(name)
    s.settings.duration = duration
    for k, v in settings.items():
        setattr(s.settings, k, v)
    return s


def test_command_runs_in_a_subprocess_and_writes_consistent_outputs(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "gree_drake.simulate", "--duration",
                           "0.5", "--out", str(out)], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    for name in ("summary.json", "timeseries.csv", "response.png", "config.yaml"):
        assert (out / name).stat().st_size > 0
    s = json.loads((out / "summary.json").read_text())
    # a fixed-step run (the paper scenario's default) has no accuracy: its step is set
    assert "accuracy" in s and (s["accuracy"] is None) == (not s["error_controlled"])
    for key in ("scenario", "model", "integrator", "max_step_s", "duration_s",
                "peak_error_mdeg", "rms_error_mdeg", "peak_motor_voltage_V",
                "peak_motor_current_A", "friction_reversals", "wall_time_s",
                "real_time_factor"):
        assert key in s and s[key] is not None, key
    assert s["scenario"] == "paper" and s["status"] == "ok"
    with open(out / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], float)
    assert header[:4] == ["time_s", "elevation_rad", "encoder_angle_rad", "elevation_error_rad"]
    from gree_drake.simulation.settings import LOGGED
    assert header[2:2 + len(LOGGED)] == [c for _, c in LOGGED]
    assert all(c.startswith(signal + "_") for signal, c in LOGGED)   # the signal's name, a unit
    err = data[:, header.index("elevation_error_rad")]
    assert np.all(np.isfinite(data))
    assert s["peak_error_mdeg"] == pytest.approx(np.max(np.abs(err)) * RAD_TO_MDEG,
                                                 rel=1e-12)
    assert s["rms_error_mdeg"] == pytest.approx(np.sqrt(np.mean(err ** 2)) * RAD_TO_MDEG,
                                                rel=1e-12)
    assert data[-1, 0] == pytest.approx(0.5)
    # The resolved config repeats the run exactly.
    again = tmp_path / "again"
    assert main(["--config", str(out / "config.yaml"), "--out", str(again),
                 "--quiet"]) == 0
    s2 = json.loads((again / "summary.json").read_text())
    assert s2["peak_error_mdeg"] == s["peak_error_mdeg"]
    assert "Traceback" not in proc.stderr


def test_paper_scenario_reproduces_the_1_mdeg_claim_resolved_to_1e_3_mdeg():
    """The report's modelling under its disturbance: peak error 0.26 mdeg, under
    1 mdeg; at 100x tighter accuracy the error history moves by < 1e-3 mdeg."""
    r = run_scenario(_short("paper", 0.3))
    assert r.summary["peak_error_mdeg"] < 1.0
    assert r.summary["peak_error_mdeg"] == pytest.approx(0.26, abs=0.01)
    assert r.summary["friction_reversals"] == 12      # 0.01 rad at 20 Hz, 0.3 s
    tight = run_scenario(_short("paper", 0.3, accuracy=1e-9))
    diff = np.max(np.abs(r.signals["elevation_error"] - tight.signals["elevation_error"]))
    assert diff * RAD_TO_MDEG < 1e-3


@pytest.mark.parametrize("mount, peak", [("rigid", 0.2625), ("eq5_printed", 0.2577)])
def test_the_fig13_claim_holds_under_both_mount_forms(mount, peak):
    """The report's Fig. 13 (peak under 1 mdeg) with the mount a point fixed
    to the reflector and with Eq. 5 as printed: the ideal tilt sensor feels
    the mount only through the imbalance torque, so the form moves the peak
    by 0.005 mdeg (shared/paper/ERRATA.md's independent flat model: 0.2625 / 0.2578)."""
    sc = _short("paper", 0.3)
    sc.model = sc.model.with_changes(mount=mount)
    r = run_scenario(sc)
    assert r.summary["peak_error_mdeg"] < 1.0
    assert r.summary["peak_error_mdeg"] == pytest.approx(peak, abs=5e-4)


def test_physical_scenario_is_reported_as_it_comes_out(tmp_path, capsys):
    """The physical GREE under the same disturbance: its 48 V drive sits at the
    limit and chatters, so the run stops after one saturation window (2 ms of
    simulated time; well inside a wall budget it would otherwise crawl to),
    says why, and writes what it reached (issue 12)."""
    out = tmp_path / "phys"
    cfg = tmp_path / "phys.yaml"
    cfg.write_text("name: physical\nsettings: {max_wall_seconds: 120}\n")
    code = main(["--config", str(cfg), "--out", str(out), "--quiet"])
    s = json.loads((out / "summary.json").read_text())
    assert (code, s["status"]) == (3, "saturated")
    assert "drive chatters at its voltage limit of +/-48 V" in capsys.readouterr().err
    # checked every half window (settings.check_period): one window after the first check
    assert 2e-3 <= s["simulated_s"] <= 3e-3 + 1e-12
    assert s["peak_motor_voltage_V"] == pytest.approx(48.0)
    assert s["scenario"] == "physical" and s["model"]["sensor"] == "physical"
    assert s["simulated_s"] > 0 and (out / "response.png").exists()
    assert s["peak_error_mdeg"] is not None and math.isfinite(s["peak_error_mdeg"])


def test_csv_round_trip_drives_the_same_simulation(tmp_path):
    sc = _short("paper", 0.15)
    sc.vibration.synthetic.seed = 3
    rec = sc.vibration_record()
    path = tmp_path / "vib.csv"
    write_vibration_csv(rec, path)
    loaded = load_vibration(path)
    assert np.array_equal(loaded.ax, rec.ax) and np.array_equal(loaded.t, rec.t)
    a = run_scenario(sc)
    sc.vibration.kind, sc.vibration.file = "file", str(path)
    b = run_scenario(sc)
    assert np.array_equal(a.signals["elevation_error"], b.signals["elevation_error"])
    # The same record in g, declared as g, is the same input.
    g_path = tmp_path / "vib_g.csv"
    write_vibration_csv(rec, g_path, unit="g")
    assert load_vibration(g_path, unit="g").ax == pytest.approx(rec.ax, rel=1e-15)


def test_seed_reproducibility():
    a, b = SyntheticVibration(seed=7).record(5.0), SyntheticVibration(seed=7).record(5.0)
    c = SyntheticVibration(seed=8).record(5.0)
    assert np.array_equal(a.ax, b.ax) and np.array_equal(a.ay, b.ay)
    assert not np.allclose(a.ax, c.ax)
    s1, s2 = _short("paper", 0.1), _short("paper", 0.1)
    r1, r2 = run_scenario(s1), run_scenario(s2)
    assert np.array_equal(r1.signals["elevation_error"], r2.signals["elevation_error"])
    s2.vibration.synthetic.seed = 99
    r3 = run_scenario(s2)
    assert not np.array_equal(r1.signals["vibration_ax"], r3.signals["vibration_ax"])


def test_synthetic_spectrum_has_the_documented_rms():
    """A long record's rms matches the PSD's integral (wind plus modes)."""
    sv = SyntheticVibration(seed=1)
    rec = sv.record(2000.0)
    expected = math.sqrt(sv.wind_rms ** 2 + sum(m.rms ** 2 for m in sv.modes))
    assert rec.rms()[0] == pytest.approx(expected, rel=0.05)


def test_a_synthetic_record_starts_the_same_however_long_it_is():
    """A run plays the start of one record: a 1 s run sees the first second of a 3 s one."""
    sv = SyntheticVibration(seed=0)
    longest = sv.record(300.0)                      # past four block joints
    for duration in (1.0, 3.0, 64.5, 200.0):
        rec = sv.record(duration)
        n = len(rec.t)
        assert np.array_equal(rec.t, longest.t[:n])
        assert np.array_equal(rec.ax, longest.ax[:n]) and np.array_equal(rec.ay, longest.ay[:n])


def test_a_synthetic_record_has_the_same_variance_across_its_block_joints():
    """Over 300 seeds the mean square near t = 0, mid-block and at the joints is the PSD's
    integral: the blocks' windows overlap-add to a constant, with no swell or dip."""
    h = vibration.SYNTHETIC_BLOCK_S / 2
    recs = [SyntheticVibration(seed=s, sample_rate_hz=20.0).record(2.5 * h)
            for s in range(300)]
    mean_square = np.mean([r.ax ** 2 for r in recs], axis=0)
    sv = SyntheticVibration()
    expected = sv.wind_rms ** 2 + sum(m.rms ** 2 for m in sv.modes)
    t = recs[0].t
    for centre in (2.0, h / 2, h, 1.5 * h, 2 * h):
        near = np.abs(t - centre) < 4.0
        assert mean_square[near].mean() == pytest.approx(expected, rel=0.1), centre


def test_a_long_synthetic_record_has_the_psd():
    """Welch's estimate of an 8000 s record within 15 % of the PSD, wind to modes."""
    sv = SyntheticVibration(seed=3)
    rec = sv.record(8000.0)
    f, p = scipy.signal.welch(rec.ax, fs=sv.sample_rate_hz,
                              nperseg=int(2 * vibration.SYNTHETIC_BLOCK_S * sv.sample_rate_hz))
    for f_hz in (0.02, 0.1, 0.5, 1.2, 2.0, 2.9, 10.0):
        band = np.abs(f - f_hz) < 0.03
        assert p[band].mean() == pytest.approx(sv.psd(f[band]).mean(), rel=0.15), f_hz


def _write(path, text):
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("content, message", [
    ("time,ax\n0,1\n1,2\n", "missing column(s) ay"),
    ("time,ax,ay\n0,0,0\n0.1,nan,0\n0.2,0,0\n", "non-finite value"),
    ("time,ax,ay\n0,0,0\n0.2,0,0\n0.1,0,0\n", "time must increase strictly"),
    ("time,ax,ay\n0,0,0\n", "at least two samples"),
    ("time,ax,ay\n0,0,0\n0.1,abc,0\n", "not a number"),
])
def test_bad_vibration_files_fail_before_running(tmp_path, capsys, content, message):
    f = _write(tmp_path / "v.csv", content)
    assert main(["--vibration", f, "--out", str(tmp_path / "o")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert message in err and f in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()             # nothing ran, nothing written


def test_bad_inputs_in_a_subprocess_exit_nonzero_without_traceback(tmp_path):
    bad_unit = _write(tmp_path / "u.yaml", "vibration: {unit: furlongs}\n")
    unknown = _write(tmp_path / "k.yaml", "model: {fidelty: full}\n")
    missing = str(tmp_path / "nope.csv")
    for args, message in (([("--config"), bad_unit], "vibration.unit: unknown unit"),
                          (["--config", unknown], "model.fidelty: unknown key"),
                          (["--vibration", missing], "no such file"),
                          (["--vibration-unit", "furlongs"], "invalid choice")):
        proc = subprocess.run([sys.executable, "-m", "gree_drake.simulate", *args,
                               "--out", str(tmp_path / "o")], capture_output=True,
                              text=True, timeout=120)
        assert proc.returncode == EXIT_BAD_INPUT, (args, proc.stderr)
        assert message in proc.stderr and "Traceback" not in proc.stderr


def test_npz_vibration_and_its_errors(tmp_path):
    rec = SyntheticVibration(seed=2).record(1.0)
    p = tmp_path / "v.npz"
    np.savez(p, time=rec.t, ax=rec.ax, ay=rec.ay)
    assert np.array_equal(load_vibration(p).ay, rec.ay)
    q = tmp_path / "w.npz"
    np.savez(q, time=rec.t, ax=rec.ax)
    with pytest.raises(VibrationFileError, match="missing array"):
        load_vibration(q)
    with pytest.raises(VibrationFileError, match="unknown unit"):
        load_vibration(p, unit="ft/s^2")


def test_diverging_configuration_stops_quickly_with_the_message(tmp_path, capsys):
    """The report's PID on the full model: stopped by the monitor (its error bound
    or, past it between two checks, the non-finite state; not the wall budget)
    within the first tenth of the run, outputs kept and finite."""
    cfg = _write(tmp_path / "d.yaml", "name: paper\nmodel: {fidelity: full}\n"
                 "settings: {fixed_step: false, max_step: 1.0e-3}\n")
    code = main(["--config", cfg, "--duration", "2", "--out", str(tmp_path / "o"),
                 "--quiet"])
    assert code == EXIT_DIVERGED
    err = capsys.readouterr().err
    assert ("exceeds the bound" in err or "non-finite state" in err) and "unstable" in err
    s = json.loads((tmp_path / "o" / "summary.json").read_text(),
                   parse_constant=lambda c: pytest.fail(f"{c} in summary.json"))
    assert s["status"] == "diverged" and s["simulated_s"] < 0.2


def test_yaml_config_reaches_every_model_option():
    s = scenarios.from_yaml_string(
        "name: paper\nmodel: {fidelity: full, sensor: physical, bodies: two_body, "
        "friction: dahl, compensation: lever_arm, compensation_gain: 0.99, "
        "back_emf: absolute}\ncontroller: {kind: lead_pid}\n"
        "params: {mass: {l0: 0.0, I2: 1e-9}}\ntrack: {kind: sidereal}\n")
    assert s.model.bodies == "two_body" and s.model.compensation_gain == 0.99
    assert s.params.mass.I2 == 1e-9 and s.track.elevation_input().rate > 0
    with pytest.raises(ValueError, match="^model.bodies: unknown option"):
        scenarios.from_yaml_string("model: {bodies: three_body}\n")
    with pytest.raises(ValueError, match="^vibration.synthetic.modes\\[0\\].zeta"):
        scenarios.from_yaml_string("vibration: {synthetic: {modes: [{zeta: -1}]}}\n")


def test_a_fixed_step_unstable_for_the_model_is_refused_before_it_runs(tmp_path, capsys):
    """A fixed 0.5 ms step on the paper scenario's full model: the accelerometer's
    -1.26e4 rad/s poles would grow under it (arithmetic, not physics), so the
    run is refused as bad input, naming the field, the pole and a step that works."""
    cfg = _write(tmp_path / "f.yaml", "name: paper\nmodel: {fidelity: full}\nsettings: "
                 "{integrator: runge_kutta3, fixed_step: true, max_step: 5.0e-4}\n")
    code = main(["--config", cfg, "--out", str(tmp_path / "o"), "--quiet"])
    assert code == 2
    err = capsys.readouterr().err
    assert "settings.max_step: 0.0005 s with runge_kutta3 at a fixed step is unstable" in err
    assert "pole at -1.2" in err and "settings.fixed_step: false" in err
    step = float(err.split("use a step under ")[1].split(" s")[0])
    assert 1.8e-4 < step < 2.1e-4              # about 2.51 / 1.3e4: RK3's real-axis bound
