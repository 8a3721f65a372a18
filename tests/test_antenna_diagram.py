"""The antenna as a Drake diagram of blocks: its linearization against the
hand-built structure, each sensor block's noise against its stated
spectrum, the DSN-structured servo, the closed loop against the computed
pointing error, and the GREE as built hung as a free pendulum."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from gree_drake.pointing.antenna_diagram import (build_antenna, default_sensors, gree_sensor,
                                         start_at_rest)
from gree_drake.pointing.antenna_blocks import ModalStructure, WindTorqueParams
from gree_drake.pointing.drive import (DriveParams, DsnServoGains, design_dsn_servo,
                                       dsn_drive_model)
from gree_drake.pointing.expected_servo import expected_pointing
from gree_drake.pointing.linear_structure import linearized_structure
from gree_drake.pointing.truth import plant
from gree_drake.pointing.sensor_blocks import (EARTH_RATE, EncoderSensor, GyroSensor,
                                               earth_rate_on_axis)
from gree_drake.pointing.sensors import EncoderParams, GyroParams, gree_loop
from gree_drake.pointing.structure import (AntennaDisturbance, StructuralMode, G,
                                           structure_model)

CASES = [AntennaDisturbance(),
         AntennaDisturbance(wind_mps=15.0, mode_scale=10.0, spectrum="kaimal",
                            admittance_m=20.0, elevation=1.0),
         AntennaDisturbance(slowest_gust_hz=0.5),
         AntennaDisturbance(modes=tuple(dataclasses.replace(m, mount_angle=m.mount_angle + 3.0,
                                                            sensor_ratio=0.8)
                                        for m in AntennaDisturbance().modes))]


@pytest.fixture(scope="module")
def loop():
    return gree_loop()


@pytest.mark.parametrize("k", range(len(CASES)))
@pytest.mark.parametrize("gust_input", [False, True])
def test_linearized_structure_is_the_hand_built_model(k, gust_input):
    """Drake's Linearize of the gust filter and the modes' block equals the
    hand-built matrices the truth and the filters are built on."""
    d = CASES[k]
    lin, hand = linearized_structure(d, gust_input), structure_model(d, gust_input)
    assert lin.n_gust == hand.n_gust
    for name in ("A", "B", "C", "D", "y0"):
        a, b = getattr(lin, name), getattr(hand, name)
        assert a.shape == b.shape, name
        scale = max(float(np.abs(b).max()), 1e-300)
        assert np.abs(a - b).max() <= 1e-12 * scale, name


def test_the_structures_geometry_follows_the_elevation():
    """The block's GREE travel is each mode's at the axis's elevation: its
    static translation at 1 rad is the disturbance's evaluated there."""
    d = AntennaDisturbance()
    st = ModalStructure(d)
    ctx = st.CreateDefaultContext()
    st.GetInputPort("gust").FixValue(ctx, [0.0])
    for eps in (0.2, 1.0):
        st.GetInputPort("elevation").FixValue(ctx, [eps])
        moved = dataclasses.replace(d, elevation=eps)
        assert st.GetOutputPort("translation").Eval(ctx)[0] == pytest.approx(
            moved.mean_translation(), rel=1e-12)


def _run_alone(system, inputs: dict, duration: float, period: float, noise_size: int,
               seed: int = 0):
    """``system`` with fixed ``inputs`` and unit Gaussian samples held
    ``period`` s (over sqrt(period) for its white entries) on ``noise``,
    integrated at a fixed step of ``period``; its reading every period."""
    from pydrake.common import RandomDistribution
    from pydrake.systems.primitives import MatrixGain, RandomSource
    b = DiagramBuilder()
    s = b.AddSystem(system)
    for k, v in inputs.items():
        src = b.AddSystem(ConstantVectorSource(np.asarray(v, float)))
        b.Connect(src.get_output_port(), s.GetInputPort(k))
    kinds = system.noise_kinds
    n = b.AddSystem(RandomSource(RandomDistribution.kGaussian, noise_size, period))
    g = b.AddSystem(MatrixGain(np.diag([1 / math.sqrt(period) if k == "white" else 1.0
                                        for k in kinds])))
    b.Connect(n.get_output_port(0), g.get_input_port())
    b.Connect(g.get_output_port(), s.GetInputPort("noise"))
    log = b.AddSystem(VectorLogSink(1, period))
    b.Connect(s.GetOutputPort("reading"), log.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    d.SetRandomContext(ctx, RandomGenerator(seed))
    ResetIntegratorFromFlags(sim, "runge_kutta2", period)
    sim.get_mutable_integrator().set_fixed_step_mode(True)
    sim.AdvanceTo(duration)
    return log.FindLog(ctx).data()[0]


def test_gyro_block_noise_is_its_stated_spectrum():
    """The gyro block's rate (its angle's increments) has the one-sided PSD
    ``2 ARW^2 + 4 sigma^2 tau / (1 + (2 pi f tau)^2)`` of its ARW and its
    Gauss-Markov bias (values that make both visible), within 10 % in each
    band (over 20 minutes; three seeds scatter by up to 6 %)."""
    from scipy.signal import welch
    gyro = GyroParams(arw=2e-4, bias_instability=1e-4, bias_time_s=0.2, angle_noise=1e-15)
    h = 0.01
    theta = _run_alone(GyroSensor(gyro), {"sensor_elevation": [0.0, 0.0]}, 1200.0, h, 3)
    rate = np.diff(theta) / h
    f, P = welch(rate, fs=1 / h, nperseg=4096)
    model = 2 * gyro.arw ** 2 + 4 * gyro.bias_instability ** 2 * gyro.bias_time_s / (
        1 + (2 * math.pi * f * gyro.bias_time_s) ** 2)
    for lo, hi in ((0.05, 0.5), (0.5, 2.0), (2.0, 8.0), (8.0, 40.0)):
        k = (f >= lo) & (f < hi)
        assert P[k].mean() == pytest.approx(model[k].mean(), rel=0.1), (lo, hi)


def test_gyro_block_reads_scale_factor_bias_and_earth_rate():
    """With no noise, the gyro integrates ``(1 + k) eps_s' + b_c + Omega``;
    the Earth rate about an elevation axis looking east at Goldstone's
    latitude is ``Omega cos(lat)``, about 12 deg/h."""
    rate, k, bc, om = 1e-3, 1e-4, 2e-6, 3e-6
    gyro = GyroParams(arw=1e-15, bias_instability=1e-15, angle_noise=1e-15)
    theta = _run_alone(GyroSensor(gyro, theta0=0.5, scale_factor=k, constant_bias=bc,
                                  earth_rate=om), {"sensor_elevation": [0.0, rate]},
                       10.0, 0.01, 3)
    assert theta[-1] == pytest.approx(0.5 + ((1 + k) * rate + bc + om) * 10.0, rel=1e-9)
    east = earth_rate_on_axis(math.radians(35.4), math.pi / 2)
    assert math.degrees(east) * 3600 == pytest.approx(12.2, abs=0.1)
    assert earth_rate_on_axis(0.3, 0.0) == 0.0 and EARTH_RATE == pytest.approx(7.292e-5, 1e-3)


def test_encoder_block_is_its_pointing_model_and_white_noise():
    """The encoder reads ``q + S0 cos(q) + residual`` and its noise is white
    with the stated variance (sample variance within 4 standard errors, no
    correlation from one sample to the next)."""
    e = EncoderParams(noise=1e-6)
    x = _run_alone(EncoderSensor(e, sag=1e-3, residual=2e-5), {"gimbal": [0.4, 0.0]},
                   20.0, 0.01, 1)[1:]
    assert x.mean() == pytest.approx(0.4 + 1e-3 * math.cos(0.4) + 2e-5, abs=4e-6 / 40)
    v = x.var()
    assert v == pytest.approx(e.noise ** 2, rel=4 * math.sqrt(2 / x.size))
    r = np.corrcoef(x[:-1], x[1:])[0, 1]
    assert abs(r) < 4 / math.sqrt(x.size)


def test_dsn_servo_design_closes_both_loops():
    """The DSN-structured loops on the flexible drive: the position loop
    closed on the encoder is stable, a constant wind torque leaves no
    steady error (two integrators), and a ramp command is followed with none
    (rate feedforward)."""
    drive = DriveParams()
    m = dsn_drive_model(5e-4, drive, design_dsn_servo(drive), wind_slope=1.0)
    A = m.A + np.outer(m.B[:, 2], m.C[0])            # measured = q
    assert np.abs(np.linalg.eigvals(A)).max() < 1.0
    B = m.B[:, [0, 1, 3]]
    dc = m.C @ np.linalg.solve(np.eye(A.shape[0]) - A, B[:, 2])
    assert abs(dc[0]) < 1e-12                        # wind torque: no static error
    # a ramp: commanded eps = r t, eps' = r; the error settles to zero
    x, r = np.zeros(A.shape[0]), 1e-4
    for k in range(40000):
        x = A @ x + B[:, 0] * r * k * 5e-4 + B[:, 1] * r
    assert abs(m.C[0] @ x - r * 40000 * 5e-4) < 1e-6 * r * 20
    with pytest.raises(ValueError, match="position_hz"):
        design_dsn_servo(drive, rate_hz=0.2, position_hz=0.3)
    with pytest.raises(ValueError, match="servo.kp"):
        DsnServoGains(kp=-1.0, ki=1.0, kr=1.0, kri=1.0, inertia=1.0)
    with pytest.raises(ValueError, match="drive.locked_rotor_hz"):
        DriveParams(locked_rotor_hz=0.0)
    with pytest.raises(ValueError, match="wind_torque.moment_coefficient"):
        WindTorqueParams(moment_coefficient=3.0)


def _simulate(diagram_fn, duration, settle, seed=0, step=1e-3, outputs=("pointing_error",),
              tilt=0.0):
    b = DiagramBuilder()
    ant, start = diagram_fn(b)
    tilt = b.AddSystem(ConstantVectorSource(np.array([tilt, 0.0, 0.0])))
    b.Connect(tilt.get_output_port(), ant.GetInputPort("alidade_tilt"))
    logs = {k: b.AddSystem(VectorLogSink(ant.GetOutputPort(k).size(), 0.01)) for k in outputs}
    for k, log in logs.items():
        b.Connect(ant.GetOutputPort(k), log.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    d.SetRandomContext(ctx, RandomGenerator(seed))
    start(ant, ctx)
    ResetIntegratorFromFlags(sim, "runge_kutta2", step)
    sim.get_mutable_integrator().set_fixed_step_mode(True)
    sim.AdvanceTo(duration)
    out = {}
    for k, log in logs.items():
        t, x = log.FindLog(ctx).sample_times(), log.FindLog(ctx).data()
        out[k] = x[:, t >= settle]
    return out


def test_the_diagram_points_as_the_computed_closed_loop(loop):
    """The servo on the encoder in the diagram of blocks (continuous, the
    noises drawn in it) against the same loop computed from the discrete
    truth (:func:`expected_pointing` with the DSN drive model): the pointing
    error's mean square over 4 seeds within 3 standard errors. The mean wind
    torque is held by the rate loop's integral from the start, so nothing
    settles but the noise."""
    d = AntennaDisturbance()
    wt = WindTorqueParams()
    drive = DriveParams()
    duration, settle = 25.0, 5.0

    def make(b):
        ant = b.AddNamedSystem("antenna", build_antenna(d, duration=duration))
        return ant, lambda a, c: start_at_rest(a, c, d)

    ms = [float(np.mean(_simulate(make, duration, settle, seed=s)["pointing_error"][0] ** 2))
          for s in range(4)]
    p = plant(d, loop)
    dm = dsn_drive_model(p.dt, drive, design_dsn_servo(drive), wt.slope(d.wind_mps))
    expect = math.radians(expected_pointing(p, p, "encoder", None, duration, settle,
                                            drive=dm, grid_s=0.5) / 1e3)
    se = np.std(ms, ddof=1) / math.sqrt(len(ms))
    assert abs(np.mean(ms) - expect ** 2) < 3 * se + 0.02 * expect ** 2


def test_the_gree_as_built_hung_as_a_free_pendulum_reads_no_swing():
    """The GREE as built (nonlinear, hybrid bearing, sampled LQG) in the
    antenna diagram, on one 0.5 Hz mode of calm air set swinging: hung at
    ``g / w^2`` below the mode's centre it reads under 5 % of the swing; at
    the centre it reads most of it."""
    w = 2 * math.pi * 0.5
    swing = {}
    for r in (G / w ** 2, 0.0):
        mode = StructuralMode(0.5, 0.02, 1.0, r)
        d = AntennaDisturbance(wind_mps=0.0, modes=(mode,))
        sensors = {**default_sensors(d, d.elevation), "gree": gree_sensor(d.elevation)}

        def make(b, d=d, sensors=sensors):
            ant = b.AddNamedSystem("antenna", build_antenna(d, sensors=sensors, duration=8.0))

            def start(a, c):
                start_at_rest(a, c, d)
                a.GetSubsystemByName("structure").GetMyMutableContextFromRoot(c) \
                    .SetContinuousState([1e-5, 0.0])
            return ant, start

        out = _simulate(make, 6.0, 2.0, step=5e-4,
                        outputs=("gree_reading", "boresight", "gimbal"))
        reading = out["gree_reading"][0] - out["gimbal"][0]
        truth = out["boresight"][0] - out["gimbal"][0]
        swing[r] = np.std(reading - reading.mean()) / np.std(truth - truth.mean())
    assert swing[G / w ** 2] < 0.05
    assert swing[0.0] > 0.5


def test_the_dsn_one_factor_table_is_the_codes():
    """The docs' table of the DSN servo's unsourced figures is what
    :func:`dsn_one_factor` computes, and its nominal row is every factor's."""
    import os
    from gree_drake.pointing.dsn_study import DSN_FACTORS, dsn_one_factor, dsn_one_factor_table
    rows = dsn_one_factor()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(root, "docs", "disturbance.md")) as f:
        assert dsn_one_factor_table(rows) in f.read()
    nominal = [r for r in rows if r["value"] == DSN_FACTORS[r["factor"]][0]]
    fused = [nominal[0][k] for k in ("gree_encoder", "gree_gyro", "all")]
    with open(os.path.join(root, "README.md")) as f:
        readme = " ".join(f.read().split())
    assert f"included, to {min(fused):.3g}-{max(fused):.3g} (the drive's" in readme
    assert len(nominal) == len(DSN_FACTORS)
    for r in nominal[1:]:
        assert r["all"] == pytest.approx(nominal[0]["all"], rel=1e-12)
    with pytest.raises(ValueError, match="factor"):
        from gree_drake.pointing.dsn_study import dsn_case
        dsn_case("wheels", 1.0)


def test_the_gree_reads_the_alidades_tilt_the_encoder_cannot():
    """The GREE's own advantage, in the diagram: the alidade tilted by 1 mdeg
    (the azimuth track's unevenness) in calm air, the servo on the encoder.
    The encoder's error is the tilt; the GREE as built, against gravity,
    reads the boresight to 1 % of it."""
    tilt = math.radians(1e-3)
    d = AntennaDisturbance(wind_mps=0.0)
    sensors = {**default_sensors(d, d.elevation), "gree": gree_sensor(d.elevation)}

    def make(b):
        ant = b.AddNamedSystem("antenna", build_antenna(d, sensors=sensors, duration=3.0))
        return ant, lambda a, c: start_at_rest(a, c, d, tilt=tilt)

    out = _simulate(make, 2.0, 1.0, step=5e-4, outputs=("encoder_error", "gree_error"),
                    tilt=tilt)
    assert out["encoder_error"][0].mean() == pytest.approx(-tilt, rel=1e-3)
    assert abs(out["gree_error"][0].mean()) < 0.01 * tilt
    with pytest.raises(ValueError, match="feedback_reads"):
        start_at_rest(build_antenna(d), None, d, feedback_reads="wheel")


def test_the_fused_designs_unit_modes_are_barely_detectable(loop):
    """Why the fused figures amplify rounding: at the eigenvalue 1 the
    Hautus matrix ``[A - I; C]`` of each fused readout's design model is
    nearly rank-deficient (smallest singular value below 1e-5)."""
    from gree_drake.pointing.fusion import READOUTS, filter_model
    p = plant(AntennaDisturbance(), loop)
    for name in ("gree_encoder", "gree_gyro", "all"):
        A, _, C, _, _, _ = filter_model(p, READOUTS[name])
        s = np.linalg.svd(np.vstack([A - np.eye(A.shape[0]), C]), compute_uv=False)
        assert 0 < s[-1] < 1e-5, name


def test_every_build_option_builds_or_is_refused():
    """Noises drawn or exported, the servo closed or the torque an input;
    with the noises exported and no GREE the whole diagram is continuous, and
    Drake linearizes it: closed on the encoder, on the gyro, every pole is
    stable but the command's own. Bad sensors and options are refused by name."""
    from pydrake.systems.primitives import Linearize
    d = AntennaDisturbance()
    for feedback in ("encoder", "gyro"):
        ant = build_antenna(d, feedback=feedback, noise="input", track_rate=0.0)
        names = [ant.get_input_port(i).get_name() for i in range(ant.num_input_ports())]
        assert names == ["gust_noise", "alidade_tilt", "encoder_noise", "gyro_noise"]
        ctx = ant.CreateDefaultContext()
        for i in range(ant.num_input_ports()):
            ant.get_input_port(i).FixValue(ctx, np.zeros(ant.get_input_port(i).size()))
        start_at_rest(ant, ctx, d, feedback_reads="gimbal" if feedback == "encoder"
                      else "sensor_elevation")
        lin = Linearize(ant, ctx, input_port_index=ant.GetInputPort("gust_noise").get_index(),
                        output_port_index=ant.GetOutputPort("pointing_error").get_index())
        poles = np.linalg.eigvals(lin.A())
        # the gyro's integrated angle and its bias are its own, unseen by the servo on the encoder
        assert np.sum(poles.real > -1e-9) <= (2 if feedback == "encoder" else 1), feedback
    open_loop = build_antenna(d, feedback=None, noise="random")
    assert open_loop.HasInputPort("motor_torque") and not open_loop.HasSubsystemNamed("servo")
    with pytest.raises(ValueError, match="feedback"):
        build_antenna(d, feedback="gree")
    with pytest.raises(ValueError, match="noise"):
        build_antenna(d, noise="pink")
    from pydrake.systems.primitives import PassThrough
    with pytest.raises(ValueError, match="'u' is none of the truth's signals"):
        build_antenna(d, sensors={"odd": PassThrough(1)}, feedback=None)
    enc = EncoderSensor()
    enc.noise_kinds = ("white", "white")
    with pytest.raises(ValueError, match="noise_kinds"):
        build_antenna(d, sensors={"encoder": enc})
