"""Motor (Eq. 6): equations in float, AutoDiffXd and symbolic form."""
import math

import numpy as np
import pytest

from blockcheck import (SymbolicBlock, assert_autodiff_matches_finite_differences,
                        assert_same_expression)
from gree_drake import GreeParams
from gree_drake.blocks.motor import Motor


def test_inductive_motor_symbolic_equation_is_eq6():
    p = GreeParams()
    b = SymbolicBlock(Motor(p, dynamics="inductive"))
    (i,), v, w = b.x, b.u["voltage_command"][0], b.u["shaft_speed"][0]
    m = p.motor
    assert_same_expression(b.xdot()[0], (v - m.R * i - m.k_v * w) / m.L,
                           b.variables())
    assert_same_expression(b.output("torque")[0], m.k_tau * i, b.variables())
    assert_same_expression(b.output("current")[0], i, b.variables())


def test_static_motor_symbolic_equation_is_fig10():
    p = GreeParams()
    b = SymbolicBlock(Motor(p, dynamics="static"))
    v, w = b.u["voltage_command"][0], b.u["shaft_speed"][0]
    m = p.motor
    assert b.sym.CreateDefaultContext().num_continuous_states() == 0
    assert_same_expression(b.output("torque")[0], m.k_tau * (v - m.k_v * w) / m.R,
                           b.variables())


def test_inductive_motor_transfer_function_is_eq6():
    """tau/v = (k_tau/L)/(s + R/L) at a few frequencies, from Drake."""
    from pydrake.systems.primitives import Linearize
    p = GreeParams()
    motor = Motor(p)
    ctx = motor.CreateDefaultContext()
    motor.GetInputPort("voltage_command").FixValue(ctx, [0.0])
    motor.GetInputPort("shaft_speed").FixValue(ctx, [0.0])
    lin = Linearize(motor, ctx, motor.GetInputPort("voltage_command").get_index(),
                    motor.GetOutputPort("torque").get_index())
    for f in (1.0, 88.4, 1000.0):
        s = 2j * math.pi * f
        G = (lin.C() @ np.linalg.solve(s * np.eye(1) - lin.A(), lin.B()) + lin.D())[0, 0]
        expected = (p.motor.k_tau / p.motor.L) / (s + p.p3)
        assert abs(G - expected) < 1e-12 * abs(expected)


def test_voltage_limit_clips_float_autodiff_and_symbolic():
    p = GreeParams()
    p.motor.voltage_limit = 10.0
    motor = Motor(p)
    ctx = motor.CreateDefaultContext()
    motor.GetInputPort("voltage_command").FixValue(ctx, [25.0])
    motor.GetInputPort("shaft_speed").FixValue(ctx, [0.0])
    assert motor.GetOutputPort("voltage").Eval(ctx)[0] == 10.0
    assert motor.EvalTimeDerivatives(ctx).CopyToVector()[0] == pytest.approx(10.0 / p.motor.L)
    motor.GetInputPort("voltage_command").FixValue(ctx, [-25.0])
    assert motor.GetOutputPort("voltage").Eval(ctx)[0] == -10.0
    # Inside the limit the derivative wrt v is 1/L; outside it is 0.
    J_in = assert_autodiff_matches_finite_differences(
        motor, [0.1], {"voltage_command": [3.0], "shaft_speed": [2.0]})
    assert J_in[0, 1] == pytest.approx(1.0 / p.motor.L)
    J_out = assert_autodiff_matches_finite_differences(
        motor, [0.1], {"voltage_command": [30.0], "shaft_speed": [2.0]})
    assert J_out[0, 1] == 0.0
    b = SymbolicBlock(motor)
    assert "if" in str(b.output("voltage")[0])


def test_motor_autodiff_jacobian():
    assert_autodiff_matches_finite_differences(
        Motor(GreeParams()), [0.3], {"voltage_command": [1.5], "shaft_speed": [-4.0]})


def test_motor_rejects_unknown_dynamics():
    with pytest.raises(ValueError, match=r"^motor\.dynamics: unknown option"):
        Motor(GreeParams(), dynamics="quadratic")
