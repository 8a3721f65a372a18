"""The sampled LQG (issue 14): its analysis checked against Drake's simulation
of the continuous plant with the discrete controller, its margins, its noise,
the drive limit and what it reports."""
import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from gree_drake import build_gree_diagram
from gree_drake.analysis.plant import plant_model
from gree_drake.analysis.sampled import (LOOP_INPUTS, LqgWeights, design_lqg, input_margins,
                                         observer_slope, sampled_loop)
from gree_drake.diagram.build import ModelOptions
from gree_drake.errors.sensor_noise import density_from_rms, tilt_noise_source
from gree_drake.params import GreeParams
from gree_drake.simulation.acquisition import acquisition

STUCK = ModelOptions(fidelity="full", sensor="physical", friction="linear")
FREE = ModelOptions(fidelity="full", sensor="physical", friction="none")


@pytest.fixture(scope="module")
def params():
    p = GreeParams()
    p.mass.l0 = 0.01            # the design's geometry (README)
    p.motor.voltage_limit = 48.0
    return p


@pytest.fixture(scope="module")
def plants(params):
    return plant_model(params, STUCK), plant_model(params, FREE)


@pytest.fixture(scope="module")
def design(params, plants):
    return design_lqg(params, LqgWeights(), plant=plants[1])


def test_the_residualized_plant_keeps_the_dc_gains(plants):
    """The design model drops the accelerometer's 2 kHz states; at DC nothing changes."""
    full = plants[0]
    r = full.residualized()
    Ainv = np.linalg.inv(full.A)
    Arinv = np.linalg.inv(r["A"])
    cv = full.C[full.output("accelerometer_voltage")]
    for key, B in (("u", full.B_u), ("torque", full.B_torque), ("noise", full.B_noise)):
        dc_full = -(cv @ Ainv @ B)
        dc_red = -(r["C_v"] @ Arinv @ r[f"B_{key}"]) + r[f"D_v_{key}"]
        assert np.allclose(dc_full, dc_red, rtol=1e-9, atol=1e-12), key


def _closed_loop_run(params, design, options, inputs, duration, noise=None, fast="monolithic",
                     accuracy=1e-9):
    """Simulate the GREE with ``design`` under constant ``inputs`` (a dict of
    LOOP_INPUTS names), logging at the sample instants."""
    b = DiagramBuilder()
    g = b.AddNamedSystem("gree", build_gree_diagram(params, options=options, controller=design,
                                                    fast=fast, noise_input=noise is not None))
    eps = [inputs.get(k, 0.0) for k in ("eps", "eps_dot", "eps_ddot")]
    vib = [inputs.get(k, 0.0) for k in ("vib_x", "vib_y")]
    b.Connect(b.AddSystem(ConstantVectorSource(eps)).get_output_port(),
              g.GetInputPort("elevation"))
    b.Connect(b.AddSystem(ConstantVectorSource(vib)).get_output_port(),
              g.GetInputPort("base_vibration"))
    if noise is not None:
        b.Connect(tilt_noise_source(b, noise, design.period), g.GetInputPort("sensor_noise"))
    logs = {}
    for port in ("elevation_error", "motor_voltage", "readout"):
        logs[port] = b.AddSystem(VectorLogSink(1, design.period))
        b.Connect(g.GetOutputPort(port), logs[port].get_input_port())
    d = b.Build()
    sim = Simulator(d)
    integ = sim.get_mutable_integrator()
    if accuracy is None:                 # fixed steps, 1/16 of the sample
        integ.set_fixed_step_mode(True)
        integ.set_maximum_step_size(design.period / 16)
        integ.request_initial_step_size_target(design.period / 16)
    else:
        integ.set_target_accuracy(accuracy)
    sim.get_mutable_context().SetAccuracy(1e-4)
    if noise is not None:
        from pydrake.common import RandomGenerator
        d.SetRandomContext(sim.get_mutable_context(), RandomGenerator(7))
    sim.AdvanceTo(duration)
    ctx = sim.get_context()
    return {k: v.FindLog(ctx).data()[0] for k, v in logs.items()}


def test_the_continuous_plant_with_the_discrete_controller_agrees_with_the_analysis(
        params, plants, design):
    """A small constant base acceleration (1e-4 m/s^2): Drake's simulation of
    the Fig. 7 blocks (bearing spring) with the controller as realized, sample by
    sample, against the discrete closed loop of the analysis."""
    small = dataclasses.replace(design, observer_deadband=0.0)
    loop = sampled_loop(small, plant=plants[0])
    u = np.zeros(len(LOOP_INPUTS))
    u[LOOP_INPUTS.index("vib_y")] = 1e-4
    for fast, duration in (("monolithic", 0.05), (False, 0.005)):
        got = _closed_loop_run(params, small, STUCK, {"vib_y": 1e-4}, duration, fast=fast)
        th = got["elevation_error"]
        s = np.zeros(loop.F.shape[0])
        want = []
        for _ in th:
            want.append((loop.theta1 @ s).item())
            s = loop.F @ s + loop.E @ u
        want = np.array(want)
        assert np.max(np.abs(want)) > 1e-9
        # the controller's Dahl observer is the analysis' spring to ~|beta|/tau_c
        assert np.max(np.abs(th - want)) < 1e-3 * np.max(np.abs(want)), fast


def test_the_lyapunov_drive_noise_equals_the_simulated_one_within_5_percent(
        params, plants, design):
    D = density_from_rms()
    want = sampled_loop(design, plant=plants[0]).noise_rms(D)["drive_V"]
    got = _closed_loop_run(params, design, STUCK, {}, 4.0, noise=D,
                           accuracy=None)["motor_voltage"]
    rms = float(np.sqrt(np.mean(got[200:] ** 2)))          # past the first 0.1 s
    assert abs(rms / want - 1) < 0.05, (rms, want)
    assert 3 * want < 5.0                 # the design point's drive budget, 3 sigma


@pytest.mark.parametrize("sliding", [False, True])
def test_the_design_point_margins_at_the_plant_input(design, plants, sliding):
    """PM >= 45 deg and GM >= 10 dB in both regimes of the bearing (stuck: its
    spring; sliding: none), and the gain margin checked by closing the loop
    with the plant's input scaled just inside and just outside it."""
    plant = plants[1] if sliding else plants[0]
    slope = observer_slope(design, sliding=sliding)
    m = input_margins(design, plant, n=3000, observer_slope_Nm_per_rad=slope)
    assert m.phase_margin_deg >= 45.0 and m.classical.gain_margin_db >= 10.0
    assert m.disk_phase_deg >= 45.0 and m.disk_gain_db >= 8.0
    assert m.disk_phase_deg <= m.phase_margin_deg + 1e-6       # the disk bounds the PM
    for factor, stable in ((0.97, True), (1.03, False)):
        g = 10 ** (factor * m.classical.gain_margin_db / 20)
        scaled = dataclasses.replace(plant, B_u=plant.B_u * g)
        loop = sampled_loop(design, plant=scaled, observer_slope_Nm_per_rad=slope)
        assert loop.stable() == stable, factor
        assert (np.max(loop.poles().real) < 0) == stable     # ln(z)/h, rad/s


def test_the_report_target_and_what_the_design_reaches(design, plants):
    """The error rejection |theta1/eps| and the readout error |readout/eps - 1|
    of the design point, stuck bearing (the numbers the README states)."""
    loop = sampled_loop(design, plant=plants[0])
    rej = 20 * np.log10(np.abs(loop.elevation_response([0.01, 1.0, 20.0])))
    ro = 20 * np.log10(np.abs(loop.elevation_response([0.01, 1.0, 20.0], "readout") - 1))
    assert loop.stable()
    assert rej[0] < -70 and rej[1] < -30 and rej[2] < -14, rej
    assert ro[0] < -72 and ro[1] < -50 and ro[2] < -20, ro


def test_a_1_deg_rotor_offset_saturates_the_drive_without_windup(params, design):
    """The criterion met: with the estimator fed the command the drive applies,
    the rotor stays within 2 deg while the drive is saturated; fed the
    unsaturated command (the naive realization) it runs away past 10 deg. Not
    met (README): it does not settle; it cycles at about +/-1.3 deg with the
    drive at its limit most of the time (a large-signal acquisition mode is
    the remedy)."""
    assert params.motor.voltage_limit == 48.0
    _, th, v = acquisition(params, design, anti_windup=True)
    assert np.max(np.abs(v)) == pytest.approx(48.0)           # it saturated
    assert np.max(np.abs(th)) < math.radians(2.0)
    _, th_naive, _ = acquisition(params, design, anti_windup=False)
    assert np.max(np.abs(th_naive)) > math.radians(10.0)


def test_the_realistic_scenario_reports_its_readout(tmp_path):
    from gree_drake.simulation.scenarios import run_scenario, scenario
    sc = scenario("realistic")
    sc.settings.duration = 0.05
    s = run_scenario(sc).summary
    for key in ("readout_error_rms_mdeg", "readout_error_peak_mdeg", "peak_motor_voltage_V"):
        assert s[key] is not None and math.isfinite(s[key]), key
    assert s["peak_motor_voltage_V"] <= 48.0
    assert "sampled LQG at 2000 Hz" in s["controller"]


def test_the_budget_names_the_drive_the_noise_demands(tmp_path):
    from gree_drake.errors.budget import noise_term
    from gree_drake.simulation.scenarios import scenario
    term = noise_term(scenario("realistic"), readout_hz=10.0)
    v = term.inputs["drive_voltage_rms_V"]
    assert 0 < v < 5.0 / 3 and term.inputs["sample_hz"] == 2000.0
    assert 0.9 < term.inputs["dc_gain"] < 1.1       # a sensor bias reads 1:1
