"""Accelerometer: the critically damped second order of Fig. 7."""
import math

import numpy as np
import pytest
from pydrake.systems.primitives import Linearize

from blockcheck import (SymbolicBlock, assert_autodiff_matches_finite_differences,
                        assert_same_expression)
from gree_drake import GreeParams
from gree_drake.blocks.accelerometer import Accelerometer


def test_second_order_symbolic_equation():
    p = GreeParams()
    b = SymbolicBlock(Accelerometer(p))
    v, vd = b.x
    u = b.u["tilt"][0]
    w = 2 * math.pi * p.accelerometer.f_break_hz
    xd = b.xdot()
    assert_same_expression(xd[0], vd, b.variables())
    assert_same_expression(xd[1], w * w * (p.accelerometer.SF * u - v) - 2 * w * vd,
                           b.variables())
    assert_same_expression(b.output("voltage")[0], v, b.variables())
    assert_same_expression(b.output("voltage_rate")[0], vd, b.variables())


def test_double_pole_at_break_frequency_and_dc_gain_sf():
    p = GreeParams()
    acc = Accelerometer(p)
    ctx = acc.CreateDefaultContext()
    acc.GetInputPort("tilt").FixValue(ctx, [0.0])
    lin = Linearize(acc, ctx)
    poles = np.linalg.eigvals(lin.A())
    w = 2 * math.pi * 2000.0
    assert np.allclose(poles, [-w, -w], rtol=1e-6)   # critically damped
    dc = (-lin.C() @ np.linalg.solve(lin.A(), lin.B()) + lin.D())[0, 0]
    assert dc == pytest.approx(287.0, rel=1e-12)
    # -6 dB at the break frequency: |p^2/(jp + p)^2| = 1/2.
    s = 1j * w
    G = (lin.C() @ np.linalg.solve(s * np.eye(2) - lin.A(), lin.B()))[0, 0]
    assert abs(G) / 287.0 == pytest.approx(0.5, rel=1e-9)


def test_ideal_variant_is_static_gain():
    p = GreeParams()
    b = SymbolicBlock(Accelerometer(p, dynamics="ideal"))
    assert_same_expression(b.output("voltage")[0], 287.0 * b.u["tilt"][0],
                           b.variables())
    assert_same_expression(b.output("voltage_rate")[0], 287.0 * b.u["tilt_rate"][0],
                           b.variables())


def test_accelerometer_autodiff_jacobian():
    assert_autodiff_matches_finite_differences(
        Accelerometer(GreeParams()), [0.2, -30.0], {"tilt": [1e-3]}, rtol=1e-5)


def test_rejects_unknown_dynamics():
    with pytest.raises(ValueError, match=r"^accelerometer\.dynamics: unknown option"):
        Accelerometer(GreeParams(), dynamics="first_order")
