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
from gree_drake.motor import Motor
from gree_drake.rotor import Rotor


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
