"""Rotor (Eq. 4b one-body; Eq. 7 linearized) and the sensed tilt."""
import math

import numpy as np
import pytest
from pydrake.math import cos, sin
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Linearize

from blockcheck import (SymbolicBlock, assert_autodiff_matches_finite_differences,
                        assert_same_expression)
from gree_drake import GreeParams
from gree_drake.blocks.motor import Motor
from gree_drake.blocks.rotor import Rotor


def _lin_rotor(p, friction):
    rotor = Rotor(p, friction=friction)
    ctx = rotor.CreateDefaultContext()
    for name, n in (("motor_torque", 1), ("elevation", 2), ("base_acceleration", 2)):
        rotor.GetInputPort(name).FixValue(ctx, np.zeros(n))
    return Linearize(rotor, ctx, rotor.GetInputPort("motor_torque").get_index(),
                     rotor.GetOutputPort("elevation_error").get_index())


def test_linearized_rotor_is_eq7():
    """theta1/tau = k_r/(s^2 + omega0^2) with k_r, omega0 from Table 1."""
    p = GreeParams()
    lin = _lin_rotor(p, "none")
    A, B = lin.A(), lin.B()
    assert A[0, 0] == 0 and A[0, 1] == 1 and B[0, 0] == 0
    k_r_drake, w0sq_drake = B[1, 0], -A[1, 0]
    # Exactly the one-body rotor (accelerometer point mass at l1 + k1) ...
    m = p.mass
    J = m.I1 + m.m1 * m.l1 ** 2 + m.m2 * (m.l1 + m.k1) ** 2
    assert k_r_drake == pytest.approx(1 / J, rel=1e-12)
    assert w0sq_drake == pytest.approx(((m.m1 + m.m2) * m.l1 + m.m2 * m.k1) * p.g / J,
                                       rel=1e-12)
    # ... which is Eq. 7 (m2 dropped) to 2e-6 in k_r and 4e-4 in omega0^2.
    assert k_r_drake == pytest.approx(p.k_r, rel=3e-6)
    assert w0sq_drake == pytest.approx(p.omega0 ** 2, rel=4e-4)
    assert abs(w0sq_drake / p.omega0 ** 2 - 1) > 1e-4  # the m2 term is there
    # and Table 1's printed values to their rounding.
    assert math.sqrt(w0sq_drake) == pytest.approx(1.97, abs=0.006)
    assert k_r_drake == pytest.approx(77.97, abs=0.01)


def test_friction_spring_gives_fig10_natural_frequency_and_damping():
    """Rotor + Fig. 10 static motor (open loop): omega_N and zeta."""
    for p, wN in ((GreeParams(), 32.20), (GreeParams.report_rotor_gain(), 32.17)):
        b = DiagramBuilder()
        rotor = b.AddSystem(Rotor(p, friction="linear"))
        motor = b.AddSystem(Motor(p, dynamics="static"))
        b.Connect(motor.GetOutputPort("torque"), rotor.GetInputPort("motor_torque"))
        b.Connect(rotor.GetOutputPort("relative_speed"),
                  motor.GetInputPort("shaft_speed"))
        b.ExportInput(motor.GetInputPort("voltage_command"))
        b.ExportInput(rotor.GetInputPort("elevation"))
        b.ExportInput(rotor.GetInputPort("base_acceleration"))
        d = b.Build()
        ctx = d.CreateDefaultContext()
        for i in range(3):
            d.get_input_port(i).FixValue(ctx, np.zeros(d.get_input_port(i).size()))
        lin = Linearize(d, ctx, d.get_input_port(0).get_index())
        poles = np.linalg.eigvals(lin.A())
        wn = abs(poles[0])
        zeta = -poles[0].real / wn
        assert wn == pytest.approx(wN, abs=0.005)
        assert wn == pytest.approx(p.omega_N, rel=1e-5)
        assert zeta == pytest.approx(0.0018, abs=0.00005)
        assert zeta == pytest.approx(p.zeta, rel=1e-5)


def test_rotor_symbolic_equation_is_eq4b_one_body():
    p = GreeParams()
    b = SymbolicBlock(Rotor(p, friction="linear", sensor="physical"))
    th, w = b.x
    tau = b.u["motor_torque"][0]
    eps, epsd = b.u["elevation"]
    xdd, ydd = b.u["base_acceleration"]
    m = p.mass
    J = m.I1 + m.m1 * m.l1 ** 2 + m.m2 * (m.l1 + m.k1) ** 2
    M = (m.m1 + m.m2) * m.l1 + m.m2 * m.k1
    k = p.friction.Tc / p.friction.tau_c
    beta = eps - th
    thdd = (-M * p.g * sin(th) + M * (sin(th) * xdd - cos(th) * ydd) + tau
            + k * beta) / J
    xd = b.xdot()
    V = b.variables()
    assert_same_expression(xd[0], w, [*V])
    assert_same_expression(xd[1], thdd, V)
    assert_same_expression(b.output("encoder_angle")[0], beta, V)
    assert_same_expression(b.output("elevation_error")[0], th, V)
    assert_same_expression(b.output("friction_torque")[0], k * beta, V)
    assert_same_expression(b.output("relative_speed")[0], w - epsd, V)
    Ls = m.l1 + m.k1
    tilt = (sin(th) * (1 - xdd / p.g) + cos(th) * ydd / p.g + Ls * thdd / p.g)
    assert_same_expression(b.output("sensed_tilt")[0], tilt, V)


def test_ideal_sensor_is_gravity_only_tilt():
    p = GreeParams()
    b = SymbolicBlock(Rotor(p, sensor="ideal"))
    th, w = b.x
    assert_same_expression(b.output("sensed_tilt")[0], sin(th), b.variables())
    assert_same_expression(b.output("sensed_tilt_rate")[0], cos(th) * w, b.variables())


def test_physical_sensor_equals_ideal_without_accelerations():
    """With theta1'' = 0 and no base acceleration the two sensors agree."""
    p = GreeParams()
    phys, ideal = Rotor(p, friction="none", sensor="physical"), Rotor(p, sensor="ideal")
    out = []
    for r in (phys, ideal):
        ctx = r.CreateDefaultContext()
        ctx.SetContinuousState([0.3, 0.0])
        # Motor torque that holds the rotor still against gravity.
        r.GetInputPort("motor_torque").FixValue(ctx, [p.k_x * p.g * math.sin(0.3)])
        r.GetInputPort("elevation").FixValue(ctx, [0.3, 0.0])
        r.GetInputPort("base_acceleration").FixValue(ctx, [0.0, 0.0])
        out.append(r.GetOutputPort("sensed_tilt").Eval(ctx)[0])
    assert out[0] == pytest.approx(out[1], abs=1e-15)
    assert out[1] == pytest.approx(math.sin(0.3))


def test_physical_sensed_tilt_has_imaginary_zeros_at_sqrt_g_over_L():
    """torque -> sensed tilt vanishes at s = j sqrt(g / (l1 + k1)) (ERRATA: 25.6 rad/s)."""
    p = GreeParams()
    rotor = Rotor(p, friction="linear", sensor="physical")
    ctx = rotor.CreateDefaultContext()
    for name, n in (("motor_torque", 1), ("elevation", 2), ("base_acceleration", 2)):
        rotor.GetInputPort(name).FixValue(ctx, np.zeros(n))
    lin = Linearize(rotor, ctx, rotor.GetInputPort("motor_torque").get_index(),
                    rotor.GetOutputPort("sensed_tilt").get_index())

    def G(s):
        return (lin.C() @ np.linalg.solve(s * np.eye(2) - lin.A(), lin.B()) + lin.D())[0, 0]

    wz = math.sqrt(p.g / (p.mass.l1 + p.mass.k1))
    assert wz == pytest.approx(25.57, abs=0.01)
    assert abs(G(1j * wz)) < 1e-12 * abs(G(1j * 1.0))
    assert abs(G(1j * 1.1 * wz)) > 1e-3 * abs(G(1j * 1.0))


def test_base_acceleration_torque_uses_k_x():
    """A horizontal base acceleration gives the torque -k_x cos(theta1) y0''."""
    p = GreeParams()
    r = Rotor(p, friction="none")
    ctx = r.CreateDefaultContext()
    r.GetInputPort("motor_torque").FixValue(ctx, [0.0])
    r.GetInputPort("elevation").FixValue(ctx, [0.0, 0.0])
    r.GetInputPort("base_acceleration").FixValue(ctx, [0.0, 1.0])
    thdd = r.EvalTimeDerivatives(ctx).CopyToVector()[1]
    assert thdd * p.rotor_inertia == pytest.approx(-p.k_x * 1.0, rel=1e-12)
    # Free fall (x0'' = g): no gravity torque at any angle.
    ctx.SetContinuousState([0.7, 0.0])
    r.GetInputPort("base_acceleration").FixValue(ctx, [p.g, 0.0])
    assert r.EvalTimeDerivatives(ctx).CopyToVector()[1] == pytest.approx(0.0, abs=1e-12)


def test_rotor_autodiff_jacobian():
    for sensor in ("ideal", "physical"):
        assert_autodiff_matches_finite_differences(
            Rotor(GreeParams(), sensor=sensor), [0.02, -0.3],
            {"motor_torque": [0.01], "elevation": [0.5, 0.01],
             "base_acceleration": [0.2, -0.1]})


def test_rotor_rejects_unknown_options():
    with pytest.raises(ValueError, match="^sensor: unknown"):
        Rotor(GreeParams(), sensor="magic")
    with pytest.raises(ValueError, match="^friction: unknown"):
        Rotor(GreeParams(), friction="viscous")


# ---------------------------------------------------------------- two bodies
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (FixedOffsetFrame, RevoluteJoint, RotationalInertia,
                                    SpatialInertia, WeldJoint)

from gree_drake.blocks.accelerometer import Accelerometer
from gree_drake.blocks.rotor import one_body_terms
from gree_drake.blocks.rotor_equations import rotor_energy, two_body_terms


def _disk(Izz):
    """Rotational inertia with Izz about the joint axis (valid for any Izz > 0)."""
    return RotationalInertia(Izz / 2, Izz / 2, Izz)


def _plant(p, accel, two_body=True):
    """The GREE rotor as two links on revolute joints, gravity (g - x0'', -y0'')."""
    m = p.mass
    L = m.l1 + m.k1
    plant = MultibodyPlant(0.0)
    rotor = plant.AddRigidBody("rotor", SpatialInertia.MakeFromCentralInertia(
        m.m1, [m.l1, 0, 0], _disk(m.I1)))
    plant.AddJoint(RevoluteJoint("theta1", plant.world_frame(), rotor.body_frame(),
                                 [0, 0, 1]))
    pivot = plant.AddFrame(FixedOffsetFrame("pivot", rotor.body_frame(),
                                            RigidTransform([L, 0, 0])))
    if two_body:
        pend = plant.AddRigidBody("pendulum", SpatialInertia.MakeFromCentralInertia(
            m.m2, [m.l2, 0, 0], _disk(m.I2)))
        plant.AddJoint(RevoluteJoint("theta_I", pivot, pend.body_frame(), [0, 0, 1]))
    else:   # the accelerometer as a point mass welded at L
        mass = plant.AddRigidBody("accelerometer", SpatialInertia.MakeFromCentralInertia(
            m.m2, [0, 0, 0], RotationalInertia(0.0, 0.0, 0.0)))
        plant.AddJoint(WeldJoint("weld", pivot, mass.body_frame(), RigidTransform()))
    plant.mutable_gravity_field().set_gravity_vector([p.g - accel[0], -accel[1], 0])
    plant.Finalize()
    return plant


@pytest.mark.parametrize("seed", range(5))
def test_two_body_equations_match_multibody_plant(seed):
    """Eqs. 4a/4b against Drake's MultibodyPlant: M, bias and gravity (with the
    base acceleration as a change of the gravity vector), at random states.

    The plant's joint coordinates are q = [theta1, theta2 - theta1]; the
    report's are theta = S q, S = [[1, 0], [1, 1]], so M_theta = S^-T M_q S^-1
    and forces map by S^-T.
    """
    rng = np.random.default_rng(seed)
    p = GreeParams()
    if seed % 2:                       # the plausible pendulum inertia too
        p.mass.I2 = 1e-9
    accel = rng.normal(scale=3.0, size=2)
    theta = rng.uniform(-np.pi, np.pi, 2)
    omega = rng.normal(scale=5.0, size=2)
    plant = _plant(p, accel)
    ctx = plant.CreateDefaultContext()
    S_inv = np.linalg.inv(np.array([[1.0, 0.0], [1.0, 1.0]]))
    plant.SetPositions(ctx, S_inv @ theta)
    plant.SetVelocities(ctx, S_inv @ omega)
    M_mbp = S_inv.T @ plant.CalcMassMatrix(ctx) @ S_inv
    b_mbp = S_inv.T @ plant.CalcBiasTerm(ctx)
    G_mbp = S_inv.T @ plant.CalcGravityGeneralizedForces(ctx)
    M, b, G = (np.asarray(x, float) for x in two_body_terms(p, theta, omega, accel))
    assert np.max(np.abs(M - M_mbp)) <= 1e-9 * np.max(np.abs(M_mbp))
    assert np.max(np.abs(b - b_mbp)) <= 1e-9 * np.max(np.abs(b_mbp))
    assert np.max(np.abs(G - G_mbp)) <= 1e-9 * np.max(np.abs(G_mbp))


def test_one_body_equations_match_multibody_plant():
    rng = np.random.default_rng(7)
    p = GreeParams()
    for _ in range(5):
        accel = rng.normal(scale=3.0, size=2)
        th = rng.uniform(-np.pi, np.pi)
        plant = _plant(p, accel, two_body=False)
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, [th])
        J, G = one_body_terms(p, th, accel)
        assert J == pytest.approx(plant.CalcMassMatrix(ctx)[0, 0], rel=1e-9)
        assert G == pytest.approx(plant.CalcGravityGeneralizedForces(ctx)[0], rel=1e-9)


def test_two_body_rotor_integrates_its_equations():
    """The block's accelerations are M^-1 (G - b + tau) of two_body_terms."""
    p = GreeParams()
    r = Rotor(p, friction="linear", sensor="physical", bodies="two_body")
    ctx = r.CreateDefaultContext()
    x = np.array([0.1, -0.2, 0.3, 0.7])
    ctx.SetContinuousState(x)
    tau, tau2, eps, acc = 0.02, -0.001, [0.4, 0.05], [0.3, -0.2]
    r.GetInputPort("motor_torque").FixValue(ctx, [tau])
    r.GetInputPort("rebalance_torque").FixValue(ctx, [tau2])
    r.GetInputPort("elevation").FixValue(ctx, eps)
    r.GetInputPort("base_acceleration").FixValue(ctx, acc)
    # State [theta1, thetaI, theta1', thetaI'], thetaI = theta2 - theta1.
    theta = np.array([x[0], x[0] + x[1]])
    omega = np.array([x[2], x[2] + x[3]])
    M, b, G = (np.asarray(v, float) for v in two_body_terms(p, theta, omega, acc))
    T_f = p.k * (eps[0] - x[0])
    theta_dd = np.linalg.solve(M, G - b + np.array([tau + T_f - tau2, tau2]))
    xd = r.EvalTimeDerivatives(ctx).CopyToVector()
    expected_qdd = [theta_dd[0], theta_dd[1] - theta_dd[0]]
    assert xd == pytest.approx(np.concatenate([x[2:], expected_qdd]), rel=1e-12)
    assert r.GetOutputPort("pendulum_deflection").Eval(ctx) == pytest.approx(
        [x[1], x[3]])


@pytest.mark.parametrize("bodies", ["one_body", "two_body"])
def test_energy_is_conserved_without_motor_friction_or_base_motion(bodies):
    """60 s free swing: energy drift stays at the integrator's accuracy."""
    from pydrake.systems.analysis import Simulator
    p = GreeParams()
    sensor = "physical" if bodies == "two_body" else "ideal"
    r = Rotor(p, friction="none", sensor=sensor, bodies=bodies)
    ctx = r.CreateDefaultContext()
    x0 = [0.5, 0.0] if bodies == "one_body" else [0.5, -0.3, 0.0, 0.2]
    ctx.SetContinuousState(x0)
    for name in ("motor_torque", "rebalance_torque", "elevation", "base_acceleration"):
        if r.HasInputPort(name):
            port = r.GetInputPort(name)
            port.FixValue(ctx, np.zeros(port.size()))
    sim = Simulator(r, ctx)
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    nq = len(x0) // 2

    def energy():
        x = ctx.get_continuous_state_vector().CopyToVector()
        if nq == 1:
            return rotor_energy(p, x[:1], x[1:])
        return rotor_energy(p, [x[0], x[0] + x[1]], [x[2], x[2] + x[3]])

    E0 = energy()
    assert E0 > 0
    drift = 0.0
    for t in np.linspace(1.0, 60.0, 60):
        sim.AdvanceTo(t)
        drift = max(drift, abs(energy() - E0))
    assert drift < 1e-7 * E0
    assert drift > 0     # it did integrate something


def _sensor_chain(p, bodies):
    """Rotor + accelerometer, open loop: motor torque in; theta1 and v out."""
    from pydrake.systems.framework import DiagramBuilder
    from gree_drake.analysis import linearize
    b = DiagramBuilder()
    two = bodies == "two_body"
    rotor = b.AddSystem(Rotor(p, friction="linear", sensor="physical", bodies=bodies))
    acc = b.AddSystem(Accelerometer(p, "rebalance" if two else "second_order"))
    if two:
        b.Connect(rotor.GetOutputPort("pendulum_deflection"),
                  acc.GetInputPort("pendulum_deflection"))
        b.Connect(acc.GetOutputPort("rebalance_torque"),
                  rotor.GetInputPort("rebalance_torque"))
    else:
        b.Connect(rotor.GetOutputPort("sensed_tilt"), acc.GetInputPort("tilt"))
    b.ExportInput(rotor.GetInputPort("motor_torque"), "motor_torque")
    b.ExportInput(rotor.GetInputPort("elevation"), "elevation_2")
    b.ExportInput(rotor.GetInputPort("base_acceleration"), "base_acceleration")
    b.ExportOutput(rotor.GetOutputPort("elevation_error"), "elevation_error")
    b.ExportOutput(acc.GetOutputPort("voltage"), "voltage")
    d = b.Build()
    return (linearize(d, "motor_torque", "elevation_error"),
            linearize(d, "motor_torque", "voltage"))


def test_rebalance_accelerometer_is_the_report_second_order_with_L_eff():
    """Linearized, the two-body sensor gives v/theta1 = SF p^2 (1 + L_eff s^2/g)/(s+p)^2,
    L_eff = (l1 + k1) + (I2 + m2 l2^2)/(m2 l2); the one-body model's is the
    same with L = l1 + k1. So the two differ in where the sensor goes blind:
    25.57 rad/s (one body), 19.87 rad/s (two bodies with a plausible
    I2 = 1e-9), 0.136 rad/s (the tabled I2 = 5.65e-4)."""
    blind = {}
    for I2 in (5.65e-4, 1e-9):
        p = GreeParams()
        p.mass.I2 = I2
        m = p.mass
        L_eff = m.l1 + m.k1 + (I2 + m.m2 * m.l2 ** 2) / (m.m2 * m.l2)
        pa = 2 * math.pi * 2000.0
        for bodies, L in (("two_body", L_eff), ("one_body", m.l1 + m.k1)):
            th, v = _sensor_chain(p, bodies)
            for f in (0.01, 1.0, 30.0, 700.0):
                s = 2j * math.pi * f
                ratio = v.frequency_response([f])[0] / th.frequency_response([f])[0]
                expected = 287.0 * pa ** 2 * (1 + L * s ** 2 / p.g) / (s + pa) ** 2
                assert ratio == pytest.approx(expected, rel=1e-6)
            blind[(bodies, I2)] = math.sqrt(p.g / L)
    assert blind[("one_body", 1e-9)] == pytest.approx(25.57, abs=0.01)
    assert blind[("two_body", 1e-9)] == pytest.approx(19.87, abs=0.01)
    assert blind[("two_body", 5.65e-4)] == pytest.approx(0.136, abs=0.001)


def test_two_body_and_one_body_closed_loops_agree_away_from_the_blind_frequency():
    """Report PID, plausible I2, GREE on the axis: at 0.01 Hz the error
    responses agree to 0.01 dB; at 1 Hz they differ by the sensors' gain
    ratio (1 - L w^2/g)/(1 - L_eff w^2/g), 0.37 dB; near the two-body's blind
    frequency 19.87 rad/s they differ by tens of dB."""
    from gree_drake import build_gree_diagram, design_pid
    from gree_drake.analysis import frequency_response
    p = GreeParams()
    p.mass.I2 = 1e-9
    p.mass.l0 = 0.0
    m = p.mass
    L, L_eff = m.l1 + m.k1, m.l1 + m.k1 + (m.I2 + m.m2 * m.l2 ** 2) / (m.m2 * m.l2)
    h = {}
    for bodies in ("one_body", "two_body"):
        d = build_gree_diagram(p, design_pid(p), fidelity="full", sensor="physical",
                               bodies=bodies)
        h[bodies] = frequency_response(d, [0.01, 1.0, 19.87 / (2 * math.pi)]).magnitude_db
    w = 2 * math.pi
    gain_ratio_db = 20 * math.log10((1 - L * w * w / p.g) / (1 - L_eff * w * w / p.g))
    assert gain_ratio_db == pytest.approx(0.37, abs=0.005)
    assert h["one_body"][0] == pytest.approx(h["two_body"][0], abs=0.01)
    assert h["two_body"][1] - h["one_body"][1] == pytest.approx(gain_ratio_db, abs=0.01)
    assert abs(h["one_body"][2] - h["two_body"][2]) > 20.0


def test_rebalance_accelerometer_symbolic_equations():
    p = GreeParams()
    b = SymbolicBlock(Accelerometer(p, dynamics="rebalance"))
    d, dd = b.u["pendulum_deflection"]
    m = p.mass
    J2 = m.I2 + m.m2 * m.l2 ** 2
    pa = 2 * math.pi * 2000.0
    assert_same_expression(b.output("rebalance_torque")[0],
                           -(J2 * pa ** 2 - m.m2 * m.l2 * p.g) * d - 2 * J2 * pa * dd,
                           b.variables())
    assert_same_expression(b.output("voltage")[0],
                           -287.0 * J2 * pa ** 2 * d / (m.m2 * m.l2 * p.g), b.variables())


def test_two_body_rotor_autodiff_jacobian():
    assert_autodiff_matches_finite_differences(
        Rotor(GreeParams(), sensor="physical", bodies="two_body"), [0.02, 0.01, -0.3, 0.1],
        {"motor_torque": [0.01], "elevation": [0.5, 0.01],
         "base_acceleration": [0.2, -0.1], "rebalance_torque": [1e-4]})


def test_two_body_needs_the_physical_sensor():
    with pytest.raises(ValueError, match="^sensor: the two-body rotor"):
        Rotor(GreeParams(), sensor="ideal", bodies="two_body")
