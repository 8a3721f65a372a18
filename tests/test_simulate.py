"""Closed-loop simulation and the command line."""
import math

import numpy as np
import pytest

from gree_drake import GreeParams, ModelOptions, design_pid
from gree_drake.analysis import frequency_response
from gree_drake.blocks.sources import ElevationInput
from gree_drake.diagram import build_gree_diagram
from gree_drake.diagram.options import as_built
from gree_drake.simulate import main
from gree_drake.simulation.run import simulate
from gree_drake.simulation.settings import SimulationDivergedError, SimulationSettings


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
    """The report's PID, named, on the full model: unstable, and said so."""
    with pytest.raises(SimulationDivergedError, match="exceeds the bound"):
        simulate(controller="pid", options=ModelOptions(fidelity="full"),
                 settings=SimulationSettings(duration=1.0))


def test_simulate_with_its_defaults_runs_the_loop_build_gree_diagram_builds():
    """``simulate()`` with nothing given: the controller ``build_gree_diagram()``
    chooses (the lead PID on the full model), integrated as the accuracy
    study chose for it, and a run that holds the elevation."""
    from gree_drake.controllers.factory import describe
    built = build_gree_diagram().GetSubsystemByName("controller")
    r = simulate(settings=None)
    assert r.summary["status"] == "ok"
    assert r.summary["controller"] == describe(built)
    assert (r.summary["integrator"], r.summary["accuracy"]) == ("radau3", 1e-4)
    assert r.summary["peak_error_mdeg"] < 0.01


@pytest.mark.parametrize("options, controller, expected", [
    (ModelOptions(), "lead_pid", dict(integrator="radau3", accuracy=1e-4, fixed_step=False)),
    (ModelOptions(fidelity="reduced"), "pid",
     dict(integrator="bogacki_shampine3", accuracy=1e-5, fixed_step=False)),
    (ModelOptions(fidelity="reduced"), "lead_pid", dict(integrator="radau3", accuracy=1e-4)),
    (as_built(), "lqg", dict(integrator="runge_kutta2", max_step=5e-4, sensor_substeps=1)),
    (as_built(compensation="lever_arm"), "lqg", dict(integrator="radau3", sensor_substeps=0)),
])
def test_settings_for_a_model_are_the_accuracy_studys_choice(options, controller, expected):
    from gree_drake.analysis.lqg_design import design_lqg
    from gree_drake.controllers.factory import make_controller
    from gree_drake.design_summary import lqg_params
    p = lqg_params()
    design = design_lqg(p) if controller == "lqg" else controller
    st = SimulationSettings.for_model(options, make_controller(p, design))
    if controller == "lqg":     # the design itself gives the same
        assert SimulationSettings.for_model(options, design) == st
    assert {k: getattr(st, k) for k in expected} == expected
    st.validate()
    assert SimulationSettings.for_model(options, None, duration=7.0).duration == 7.0


def test_the_default_settings_are_the_cheapest_that_passed_the_accuracy_study():
    """``benchmarks/accuracy.json``: each case's first row (its default) passed,
    and it is what the package runs: the scenarios' settings, and
    ``for_model`` for ``simulate()``'s own defaults."""
    import json
    import os
    from gree_drake.controllers.factory import make_controller
    from gree_drake.simulation.scenarios import scenario
    path = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "accuracy.json")
    with open(path) as f:
        data = json.load(f)
    for name, case in data.items():
        rows = {k: v for k, v in case["rows"].items() if k != "reference"}
        default = next(k for k, v in rows.items() if v["default"])
        assert rows[default]["passes"], name
        st = (SimulationSettings.for_model(ModelOptions(), make_controller(None, "lead_pid"))
              if name == "defaults" else scenario(name).settings)
        words = default.split(",")[0].split()
        assert words[0] == st.integrator, name
        if words[1] == "fixed":
            assert not st.error_controlled and float(words[2]) == st.max_step, name
        else:
            assert st.error_controlled and float(words[1]) == st.accuracy, name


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


def test_cli_reports_bad_parameters(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("params:\n  motor:\n    R: -3\n")
    assert main(["--config", str(bad), "--out", str(tmp_path / "x")]) == 2
    assert "params.motor.R: must be > 0" in capsys.readouterr().err


def _jitter_run(friction, amplitude=1e-3, f=20.0, duration=0.5, accuracy=1e-9,
                integrator="runge_kutta3", max_wall=300.0):
    p = GreeParams()
    p.mass.l0 = 0.0
    return simulate(p, options=ModelOptions(fidelity="reduced", friction=friction),
                    elevation=ElevationInput(eps0=0.3, jitter_amplitude=amplitude,
                                             jitter_hz=f),
                    settings=SimulationSettings(duration=duration, accuracy=accuracy,
                                                integrator=integrator,
                                                max_wall_seconds=max_wall,
                                                log_period=min(1e-3, 1 / (25 * f))))


@pytest.mark.parametrize("integrator", ["runge_kutta3", "radau3"])
def test_hybrid_closed_loop_with_error_controlled_integrator(integrator):
    """Eq. 8 in the closed loop: the simulator isolates each reversal (the
    context's accuracy is set), the counts match the rate's sign changes,
    and the error history equals the continuous Dahl (i = 1) model's."""
    h = _jitter_run("hybrid", integrator=integrator)
    d = _jitter_run("dahl", integrator=integrator)
    # beta' = eps' - theta1' ~ A w cos(w t): reversals at (k + 1/2)/40 s.
    assert h.summary["friction_reversals"] == 20
    e_h, e_d = h.signals["elevation_error"], d.signals["elevation_error"]
    assert len(e_h) == len(e_d)
    # The Dahl torque is integrated to the integrator's accuracy, the hybrid
    # one is exact between reversals: measured 3e-6 (RK3) and 8e-6 (Radau3)
    # of the peak error.
    assert np.max(np.abs(e_h - e_d)) < 1e-4 * np.max(np.abs(e_d))
    T_h, T_d = h.signals["friction_torque"], d.signals["friction_torque"]
    assert np.max(np.abs(T_h - T_d)) < 1e-6 * GreeParams().friction.Tc
    # 1e-3 rad is 2.5 tau_c: the friction saturates, far from the spring.
    assert np.max(np.abs(T_h)) > 0.8 * GreeParams().friction.Tc


def test_hybrid_closed_loop_chatter_finishes():
    """Elevation dither of 1e-9 rad at 300 Hz: the relative rate (2e-6 rad/s)
    dithers around zero; 60 reversals in 0.1 s, finished within the budget."""
    r = _jitter_run("hybrid", amplitude=1e-9, f=300.0, duration=0.1, max_wall=120.0)
    assert r.summary["friction_reversals"] == 60
    # The work the reversals add over the same loop without events (Dahl) is
    # bounded per reversal.
    base = _jitter_run("dahl", amplitude=1e-9, f=300.0, duration=0.1)
    extra = r.summary["integrator_steps"] - base.summary["integrator_steps"]
    assert extra < 40 * 60


def _step_and_jitter():
    return ElevationInput(eps0=0.5, step_amplitude=1e-3, step_time=0.05,
                          step_rise_time=0.01, jitter_amplitude=1e-4, jitter_hz=20.0)


def test_lead_pid_holds_a_step_and_jitter_on_the_nonlinear_full_model():
    """Issue 4: the new design around the nonlinear Fig. 7 model with Dahl
    friction, a smooth 1 mrad elevation step and 1e-4 rad of 20 Hz jitter.

    The error stays at the -80 dB level of the linear design (1e-3 rad x
    1e-4 = 1e-7 rad), settles after the step, and the report's PID on the same
    model diverges."""
    p = GreeParams()
    p.mass.l0 = 0.0
    opts = ModelOptions(fidelity="full", friction="dahl")
    r = simulate(p, "lead_pid", opts, _step_and_jitter(),
                 SimulationSettings(duration=0.3, integrator="radau3", accuracy=1e-6))
    e = r.signals["elevation_error"]
    assert np.all(np.isfinite(e))
    assert np.max(np.abs(e)) < 1e-7
    late = r.t > 0.2
    # After the step only the jitter's response remains: ~ |theta1/eps(20 Hz)| A.
    from gree_drake.controllers.lead_pid import LeadPid, design_lead_pid
    d = build_gree_diagram(p, controller=LeadPid(design_lead_pid(p)), friction="dahl")
    jitter_gain = abs(frequency_response(d, [20.0], elevation=0.5).response[0])
    assert np.max(np.abs(e[late])) == pytest.approx(jitter_gain * 1e-4, rel=0.2)
    with pytest.raises(SimulationDivergedError):
        simulate(p, "pid", opts, _step_and_jitter(),
                 SimulationSettings(duration=0.3, integrator="radau3"))


def test_lead_pid_with_compensated_physical_sensor_on_the_nonlinear_model():
    """The delivered remedy in the nonlinear loop (Dahl friction), 0.05 s: it
    holds the step's start and the jitter at the same 1e-7 rad level."""
    p = GreeParams()
    p.mass.l0 = 0.0
    elev = _step_and_jitter()
    elev.step_time = 0.02
    r = simulate(p, "lead_pid", ModelOptions(fidelity="full", friction="dahl",
                                             sensor="physical",
                                             compensation="lever_arm"),
                 elev, SimulationSettings(duration=0.05, integrator="radau3",
                                          accuracy=1e-6, max_wall_seconds=300))
    e = r.signals["elevation_error"]
    assert np.all(np.isfinite(e)) and np.max(np.abs(e)) < 1e-7


def test_the_results_table_holds_the_readout_against_the_dsn_requirements():
    """The readout's 3 sigma (3 x rms) beside the DSN's 28 / 8 / 2 mdeg:
    the realistic scenario's 109 mdeg rms is over every band; the paper's
    0.18 within every one."""
    from gree_drake.requirements import DSN_POINTING_MDEG
    from gree_drake.simulation.outputs import against_requirements
    assert against_requirements(109.1) == "3 x readout rms = 327.3 mdeg: over S 28, X 8, Ka 2 mdeg (3 sigma)"
    assert against_requirements(0.18).endswith("within S 28, X 8, Ka 2 mdeg (3 sigma)")
    ka = DSN_POINTING_MDEG["Ka"] / 3
    assert "within S 28, X 8; over Ka 2" in against_requirements(ka * 1.001)
    assert "over" not in against_requirements(ka)
    assert against_requirements(None) == "none"
