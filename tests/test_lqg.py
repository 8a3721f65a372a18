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

from gree_drake.diagram.elevation import connect_elevation
from gree_drake import build_gree_diagram
from gree_drake.analysis.open_loop import plant_model
from gree_drake.analysis.sampled_loop import (LOOP_INPUTS, evaluate_margins, input_margins,
                                              observer_slope, peak_response, sampled_loop)
from gree_drake.analysis.lqg_studies import TOLERANCED, robustness
from gree_drake.analysis.lqg_design import LqgWeights, design_lqg, design_plants
from gree_drake.diagram.build import ModelOptions
from gree_drake.error_budget.sensor_noise import density_from_rms, tilt_noise_source
from gree_drake.analysis.lqg_design import DESIGN_MOUNT
from gree_drake.params import GreeParams
from gree_drake.simulation.acquisition import acquisition

STUCK = ModelOptions(fidelity="full", sensor="physical", friction="linear")
FREE = ModelOptions(fidelity="full", sensor="physical", friction="none")


@pytest.fixture(scope="module")
def params():
    p = GreeParams()
    for name, value in DESIGN_MOUNT.items():      # the design's geometry
        setattr(p.mass, name, value)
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
    cv = full.output_row("accelerometer_voltage")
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
                                                    execution=fast, noise_input=noise is not None))
    eps = [inputs.get(k, 0.0) for k in ("eps", "eps_dot", "eps_ddot")]
    vib = [inputs.get(k, 0.0) for k in ("vib_x", "vib_y")]
    connect_elevation(b, b.AddSystem(ConstantVectorSource(eps)).get_output_port(), g)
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
    sample, against the discrete closed loop of the analysis: ``theta1`` and
    the readout (held: the log at a sample shows the analysis' value of the
    sample before)."""
    small = dataclasses.replace(design, observer_deadband=0.0)
    loop = sampled_loop(small, plant=plants[0])
    u = np.zeros(len(LOOP_INPUTS))
    u[LOOP_INPUTS.index("vib_y")] = 1e-4
    for fast, duration in (("monolithic", 0.05), ("python", 0.005)):
        got = _closed_loop_run(params, small, STUCK, {"vib_y": 1e-4}, duration, fast=fast)
        th = got["elevation_error"]
        s = np.zeros(loop.A.shape[0])
        want, want_ro = [], []
        for _ in th:
            want.append((loop.theta1 @ s).item())
            want_ro.append((loop.readout @ s + loop.readout_feedthrough @ u).item())
            s = loop.A @ s + loop.B @ u
        want, want_ro = np.array(want), np.array(want_ro[:-1])
        assert np.max(np.abs(want)) > 1e-9 and np.max(np.abs(want_ro)) > 1e-9
        # the controller's Dahl observer is the analysis' spring to ~|beta|/tau_c
        assert np.max(np.abs(th - want)) < 1e-3 * np.max(np.abs(want)), fast
        ro = got["readout"][1:]
        assert np.max(np.abs(ro - want_ro)) < 1e-3 * np.max(np.abs(want_ro)), fast


def test_the_readout_is_unbiased_at_dc_with_the_bearing_stuck(design, plants):
    """A constant elevation: the readout reads it (the friction observer's
    torque is part of the filtered estimate, as in the realization)."""
    for plant, slope in ((plants[0], None), (plants[1], observer_slope(design, True))):
        loop = sampled_loop(design, plant=plant, observer_slope_Nm_per_rad=slope)
        assert abs(loop.elevation_response([1e-6], "readout")[0] - 1) < 1e-8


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
        B = plant.B.copy()
        B[:, plant.input_index("motor_voltage_command")] *= g
        scaled = dataclasses.replace(plant, B=B)
        loop = sampled_loop(design, plant=scaled, observer_slope_Nm_per_rad=slope)
        assert loop.stable() == stable, factor
        assert (np.max(loop.poles().real) < 0) == stable     # ln(z)/h, rad/s


def test_the_report_target_and_what_the_design_reaches(design, plants):
    """The error rejection |theta1/eps| and the readout error |readout/eps - 1|
    of the design point, stuck bearing (the numbers the README states): the
    report's -80 dB is not reached at 0.01 Hz; the worst over 0.1-20 Hz is
    near 7 Hz."""
    loop = sampled_loop(design, plant=plants[0])
    rej = 20 * np.log10(np.abs(loop.elevation_response([0.01, 1.0, 20.0])))
    ro = 20 * np.log10(np.abs(loop.elevation_response([0.01, 1.0, 20.0], "readout") - 1))
    assert loop.stable()
    assert -80 < rej[0] < -60 and rej[1] < -22 and rej[2] < -31, rej
    assert ro[0] < -90 and ro[1] < -51 and ro[2] < -12.5, ro
    peak, f_peak = peak_response(loop)
    assert 20 * math.log10(peak) < -14.5 and 6.0 < f_peak < 8.0, (peak, f_peak)
    peak, f_peak = peak_response(loop, "readout")
    assert 20 * math.log10(peak) < -12.5, (peak, f_peak)


def test_a_fast_disturbance_estimate_leaves_a_resonance_near_7_hz(params, plants):
    """Why the design point's torque noise is 0.1 (LqgWeights): at 1, the
    previous point (rho 1e-6, vibration density 1e-4), a lightly damped pair
    near 7 Hz lets the rotor follow ~80 % of the elevation there and the
    readout miss ~69 %, which the three figure frequencies do not show."""
    w = dataclasses.replace(LqgWeights(), torque_noise=1.0, rho=1e-6, vibration_density=1e-4)
    loop = sampled_loop(design_lqg(params, w, plant=plants[1]), plant=plants[0])
    rej = np.abs(loop.elevation_response([0.01, 1.0, 20.0]))
    assert np.all(rej < 0.2)                       # fine at the figure frequencies
    peak, f_peak = peak_response(loop)
    assert 0.75 < peak < 0.85 and 6.5 < f_peak < 7.5, (peak, f_peak)
    peak, f_peak = peak_response(loop, "readout")
    assert 0.64 < peak < 0.74 and 6.5 < f_peak < 7.5, (peak, f_peak)
    slow = loop.poles()[np.argmax(loop.poles().real)]
    assert abs(slow.imag) / (2 * math.pi) == pytest.approx(7.05, abs=0.1)
    assert -slow.real / abs(slow) < 0.05                  # damping ratio


def test_the_synthetic_spectrum_against_the_design_vibration_density():
    """LqgWeights: the synthetic vibration's density is ~5e-3 m/s^2/sqrt(Hz)
    at 1 Hz and ~1.4e-4 at 10 Hz, around the design's white 1e-3."""
    from gree_drake.simulation.vibration import SyntheticVibration
    d1, d10 = np.sqrt(SyntheticVibration().psd([1.0, 10.0]))
    assert d1 == pytest.approx(5e-3, rel=0.05) and d10 == pytest.approx(1.4e-4, rel=0.05)
    assert d10 < LqgWeights().vibration_density < d1


def test_robustness_over_10_percent_in_every_parameter(params, design):
    """Issue 14's robustness target: stable with PM >= 30 deg and GM >= 6 dB
    over +/-10 % in every Table 1-2 parameter, as random draws (the README's
    table) and each parameter alone at its ends."""
    rows = robustness(design, params, draws=12, seed=3)
    assert all(r["stable"] and r["pm_deg"] >= 30 and r["gm_db"] >= 6 for r in rows), rows
    for group, name in TOLERANCED:
        for f in (0.9, 1.1):
            q = params.copy()
            setattr(getattr(q, group), name, getattr(getattr(q, group), name) * f)
            e = evaluate_margins(design, *design_plants(q))
            assert e["stable"] and e["pm_deg"] >= 30 and e["gm_db"] >= 6, (name, f, e)


def test_robustness_fails_where_it_should(params, design):
    """The check can fail: a 3x error in the sensor's scale factor is out of reach."""
    q = params.copy()
    q.accelerometer.SF *= 3.0
    e = evaluate_margins(design, *design_plants(q))
    assert not (e["stable"] and e["pm_deg"] >= 30 and e["gm_db"] >= 6), e


def test_a_1_deg_rotor_offset_from_a_zero_estimate_saturates_the_drive_and_settles(
        params, design):
    """The estimator started at zero: from 1 deg off level under the hybrid
    bearing, the drive saturates and the rotor is within 1 mdeg of level
    after 1 s; fed the command the drive applies (anti-windup), the overshoot
    is smaller than fed the unsaturated command (the naive realization). The
    overshoot itself is over 1 deg: the estimator first reads the offset as
    much as elevation as rotor tilt (the next test starts it from the reading)."""
    assert params.motor.voltage_limit == 48.0
    t, th, v = acquisition(params, design, anti_windup=True, duration=1.2, start="zero")
    assert np.max(np.abs(v)) == pytest.approx(48.0)           # it saturated
    assert np.max(np.abs(th[t >= 1.0])) < math.radians(1e-3)
    over = -np.min(th)
    assert math.radians(1.0) < over < math.radians(1.5), math.degrees(over)
    _, th_naive, _ = acquisition(params, design, anti_windup=False, duration=0.5,
                                 start="zero")
    assert -np.min(th_naive) > 1.2 * over


def test_started_from_the_reading_a_1_deg_offset_is_taken_out_without_overshoot_to_speak_of(
        params, design):
    """Started from the reading at rest (as a GREE switched on would be): the
    estimate is right from the first sample, the drive stays far inside its
    limit, the overshoot is under 0.05 deg (5 %), against over 1 deg from
    zero, and after 1 s the rotor is within 0.03 mdeg of level."""
    t, th, v = acquisition(params, design, duration=1.2, start="reading")
    assert np.max(np.abs(v)) < 0.2 * params.motor.voltage_limit
    assert -np.min(th) < math.radians(0.05), math.degrees(-np.min(th))
    assert np.max(np.abs(th[t >= 1.0])) < math.radians(3e-5)
    # the naive realization the same: the drive never reaches its limit to wind up
    _, th_naive, v_naive = acquisition(params, design, anti_windup=False, duration=0.5,
                                       start="reading")
    assert np.max(np.abs(v_naive)) < 0.2 * params.motor.voltage_limit
    assert -np.min(th_naive) == pytest.approx(-np.min(th[t <= 0.5]), rel=1e-6)
    with pytest.raises(ValueError, match=r"^start: unknown 'cold' \(one of reading, zero\)"):
        acquisition(params, design, start="cold")


def test_the_static_state_reads_back_the_reading(design):
    """``static_state(y)``: at rest (rates, current, disturbance, command
    zero) with ``C q = y``; a non-finite reading is refused."""
    y = np.array([2.5, -0.01])
    q = design.static_state(y)
    assert design.C @ q == pytest.approx(y, rel=1e-12, abs=1e-15)
    nonzero = {design.state_names[j] for j in np.flatnonzero(q)}
    assert nonzero == {"rotor.theta1", "eps"}
    assert q[design.state_names.index("rotor.theta1")] == pytest.approx(
        2.5 / design.C[0, 0], rel=1e-12)
    with pytest.raises(ValueError, match=r"^y: the reading must be finite"):
        design.static_state([math.nan, 0.0])


def test_the_realistic_scenario_reports_its_readout(tmp_path):
    from gree_drake.simulation.scenarios import run_scenario, scenario
    sc = scenario("realistic")
    sc.settings.duration = 0.05
    s = run_scenario(sc).summary
    for key in ("readout_error_rms_mdeg", "readout_error_peak_mdeg", "peak_motor_voltage_V"):
        assert s[key] is not None and math.isfinite(s[key]), key
    assert s["peak_motor_voltage_V"] <= 48.0
    assert "sampled LQG at 2000 Hz" in s["controller"]


def test_the_realistic_run_gives_the_figures_docs_lqg_quotes():
    """docs/lqg.md's 1 s ``realistic`` run: readout error rms and peak, the peak drive,
    and the same run without vibration."""
    import os
    from gree_drake.simulation.scenarios import run_scenario, scenario
    with open(os.path.join(os.path.dirname(__file__), "..", "docs", "lqg.md")) as f:
        page = " ".join(f.read().split())
    s = run_scenario(scenario("realistic")).summary
    assert (f"readout error {s['readout_error_rms_mdeg']:.1f} mdeg rms, "
            f"{s['readout_error_peak_mdeg']:.1f} mdeg peak; peak drive "
            f"{s['peak_motor_voltage_V']:.2f} V") in page
    quiet = scenario("realistic")
    quiet.vibration.kind = "none"
    q = run_scenario(quiet).summary
    assert (f"reads {q['readout_error_rms_mdeg']:.3f} mdeg rms, "
            f"{q['readout_error_peak_mdeg']:.2f} mdeg peak") in page


def test_the_budget_names_the_drive_the_noise_demands(tmp_path):
    from gree_drake.error_budget.terms import noise_term
    from gree_drake.simulation.scenarios import scenario
    term = noise_term(scenario("realistic"), readout_hz=10.0)
    v = term.inputs["drive_voltage_rms_V"]
    assert 0 < v < 5.0 / 3 and term.inputs["sample_hz"] == 2000.0
    assert 0.9 < term.inputs["dc_gain"] < 1.1       # a sensor bias reads 1:1


def test_moving_the_accelerometer_onto_the_rotor_axis_costs_the_margins_not_the_vibration(
        params):
    """``lever_arm_study``: with the design point's weights, the accelerometer
    at 0.1 mm from the rotor axis leaves a gain margin under 6 dB where 15 mm
    has over 20 dB, and reads the synthetic vibration within 20 % of what it
    reads at 15 mm (a gravity reference reads horizontal acceleration as
    tilt wherever it sits). The arm is moved through ``k1`` alone."""
    from gree_drake.analysis.lqg_studies import lever_arm_study
    from gree_drake.simulation.vibration import SyntheticVibration
    (a0, far), (a1, near) = lever_arm_study(params, arms_m=(15e-3, 1e-4),
                                            psd=SyntheticVibration().psd)
    gm = {k: min(e["stuck_gm_db"], e["sliding_gm_db"]) for k, e in (("far", far), ("near", near))}
    assert gm["far"] > 20 and gm["near"] < 6, gm
    ratio = near["vibration_readout_rad_rms"] / far["vibration_readout_rad_rms"]
    assert 0.8 < ratio < 1.2, ratio
    assert params.sensor_lever_arm == pytest.approx(15e-3)       # the caller's left alone


def test_no_weights_of_the_grid_give_the_margins_with_the_accelerometer_1_mm_from_the_axis(
        params):
    """``best_margins`` over ``WEIGHT_GRID`` (90 designs) at l1 + k1 = 1 mm:
    the best least GM stays under the 10 dB target. The search can find the
    target where it exists: at the design point's 15 mm, with two of the grid's
    weight sets."""
    from gree_drake.analysis.lqg_studies import WEIGHT_GRID, best_margins
    p = params.copy()
    p.mass.k1 = 1e-3 - p.mass.l1
    near = best_margins(p)
    assert near["designs"] == 90 and near["stable"] > 0
    assert near["gm_db"] < 10.0, near
    far = best_margins(params, {"torque_noise": (0.1,), "rho": (1e-5, 1e-3)})
    assert far["designs"] == 2 and far["gm_db"] >= 10.0 and far["pm_deg"] >= 45.0, far
    assert set(WEIGHT_GRID) <= {f.name for f in dataclasses.fields(LqgWeights)}


def test_the_least_damped_mode_sits_where_the_sensor_is_blind_to_elevation(params):
    """The mount's horizontal travel r adds to the accelerometer's lever arm L:
    the sensor reads an elevation swing as ``1 - (L + r) w^2 / g`` of it and
    is blind at ``sqrt(g / (L + r))``. The LQG redesigned with the GREE above,
    in front of and below the axis keeps a lightly damped mode there, slower
    the lower it falls."""
    from gree_drake.analysis.lqg_studies import mount_side_study
    rows = {r["side"]: r for r in mount_side_study(params)}
    L, l0 = params.sensor_lever_arm, params.mass.l0
    for side, r in (("above", -l0), ("in front", 0.0), ("below", l0)):
        row = rows[side]
        assert row["blind_hz"] == pytest.approx(math.sqrt(params.g / (L + r)) / (2 * math.pi),
                                                rel=1e-12)
        assert row["slowest_hz"] == pytest.approx(row["blind_hz"], rel=0.12)
    assert (rows["above"]["slowest_tau_s"] < rows["in front"]["slowest_tau_s"]
            < rows["below"]["slowest_tau_s"])


def test_no_lqg_is_designed_at_table_1s_mount_and_it_says_so():
    """At Table 1's 1 m below the axis the estimator's Riccati solution is too
    badly conditioned to trust: refused in one line naming the parameter."""
    p = GreeParams().with_changes(motor={"voltage_limit": 48.0})
    with pytest.raises(ValueError, match=r"params\.mass\.l0"):
        design_lqg(p)


def test_far_from_the_axis_the_side_decides_the_margin():
    """docs/lqg.md: at 0.1 m above the axis ``L + r < 0`` (a right-half-plane
    zero) and the phase margin is 5.1 deg; below it 55.5 deg; 1 m above, unstable."""
    from gree_drake.analysis.lqg_design import design_plants
    from gree_drake.analysis.sampled_loop import evaluate_margins
    from gree_drake.design_report import lqg_params

    def margins(l0, angle):
        p = lqg_params().with_changes(mass={"l0": l0, "mount_angle": angle})
        stuck, sliding = design_plants(p)
        return evaluate_margins(design_lqg(p, plant=sliding), stuck, sliding)
    assert margins(0.1, math.pi / 2)["pm_deg"] == pytest.approx(5.1, abs=0.1)
    assert margins(0.1, -math.pi / 2)["pm_deg"] == pytest.approx(55.5, abs=0.1)
    assert not margins(1.0, math.pi / 2)["stable"]
