"""Closed-loop simulation and the command line."""
import json
import math

import numpy as np
import pytest

from gree_drake import GreeParams, ModelOptions, design_pid
from gree_drake.analysis import frequency_response
from gree_drake.diagram import build_gree_diagram
from gree_drake.simulate import (ElevationInput, SimulationDivergedError,
                                 SimulationSettings, main, simulate)


def test_reduced_jitter_response_matches_linear_analysis():
    """Steady 20 Hz jitter: the simulated error amplitude is |theta1/eps| A."""
    p = GreeParams()
    elev = ElevationInput(eps0=math.radians(45), jitter_amplitude=1e-4, jitter_hz=20.0)
    r = simulate(p, options=ModelOptions(fidelity="reduced"), elevation=elev,
                 settings=SimulationSettings(duration=1.5, accuracy=1e-8))
    p.friction.spring_rest_angle = elev.eps0
    d = build_gree_diagram(p, design_pid(p), fidelity="reduced")
    gain = abs(frequency_response(d, [20.0], elevation=elev.eps0).response[0])
    late = r.t > 1.0
    amp = np.max(np.abs(r.signals["elevation_error"][late]))
    # The transient of the slow integrator pole (0.01 Hz) is a small offset.
    assert amp == pytest.approx(gain * 1e-4, rel=0.02)
    assert r.summary["peak_error_mdeg"] == pytest.approx(
        np.max(np.abs(r.signals["elevation_error"])) * 180 / math.pi * 1e3)
    enc = r.signals["encoder_angle"]
    assert enc == pytest.approx(r.eps - r.signals["elevation_error"], abs=1e-12)


def test_report_pid_on_full_model_stops_with_a_clear_error():
    with pytest.raises(SimulationDivergedError, match="exceeds the bound"):
        simulate(options=ModelOptions(fidelity="full"),
                 settings=SimulationSettings(duration=1.0))


def test_wall_clock_budget_stops_the_run():
    with pytest.raises(SimulationDivergedError, match="wall-clock budget"):
        simulate(options=ModelOptions(fidelity="reduced"),
                 settings=SimulationSettings(duration=5.0, max_wall_seconds=1e-3))


@pytest.mark.parametrize("kw, field", [
    ({"settings": SimulationSettings(duration=-1.0)}, "settings.duration"),
    ({"settings": SimulationSettings(integrator="rk4")}, "settings.integrator"),
    ({"elevation": ElevationInput(jitter_hz=0.0)}, "elevation.jitter_hz"),
])
def test_bad_settings_name_the_field(kw, field):
    with pytest.raises(ValueError, match="^" + field.replace(".", r"\.")):
        simulate(**kw)


def test_cli_writes_summary_and_timeseries(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["--duration", "0.2", "--out", str(out)])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    for key in ("model", "integrator", "accuracy", "duration_s", "peak_error_mdeg",
                "rms_error_mdeg", "peak_motor_voltage_V", "peak_motor_current_A",
                "wall_time_s", "real_time_factor"):
        assert key in s
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert lines[0].startswith("time_s,eps_rad,encoder_rad,error_rad")
    assert len(lines) > 150
    assert "peak error" in capsys.readouterr().out


def test_cli_reports_bad_parameters(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("motor:\n  R: -3\n")
    assert main(["--params", str(bad), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "motor.R: must be > 0" in err


def test_cli_reports_divergence(tmp_path, capsys):
    assert main(["--fidelity", "full", "--duration", "0.5",
                 "--out", str(tmp_path / "y")]) == 2
    assert "exceeds the bound" in capsys.readouterr().err
