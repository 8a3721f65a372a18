"""The full-model controller: each design target on the full linear model."""
import math

import numpy as np
import pytest
from pydrake.systems.primitives import Linearize

from blockcheck import (SymbolicBlock, assert_autodiff_matches_finite_differences,
                        assert_same_expression)
from gree_drake import GreeParams, build_gree_diagram
from gree_drake.analysis import (closed_loop_poles, damping_ratios, linearize,
                                 loop_transfer, margins)
from gree_drake.controllers.lead_pid import LeadPid, LeadPidDesign, LeadSection, design_lead_pid
from gree_drake.controllers.pid import PidGains
from gree_drake.analysis.pid_studies import worst_error


def _params():
    p = GreeParams()
    p.mass.l0 = 0.0
    return p


@pytest.fixture(scope="module")
def full():
    p = _params()
    des = design_lead_pid(p)
    closed = build_gree_diagram(p, controller=LeadPid(des), fidelity="full")
    broken = build_gree_diagram(p, controller=LeadPid(des), fidelity="full",
                                break_loop=True)
    return p, des, closed, broken


def test_target_stable(full):
    _, _, closed, _ = full
    poles = closed_loop_poles(closed)
    assert np.all(poles.real < 0)
    assert np.max(poles.real) == pytest.approx(-2 * math.pi * 0.01, rel=1e-6)
    assert np.min(damping_ratios(poles)) > 0.9


def test_target_margins(full):
    _, _, _, broken = full
    m = margins(loop_transfer(broken), f_max=1e7)
    assert m.phase_margin_deg >= 45.0
    assert m.gain_margin_db >= 10.0
    assert m.phase_margin_deg == pytest.approx(55.2, abs=0.1)
    assert m.gain_margin_db == pytest.approx(16.7, abs=0.1)
    assert m.gain_crossover_hz == pytest.approx(1008, abs=2)
    assert math.isinf(m.gain_reduction_margin_db)
    assert len(m.gain_crossovers_hz) == 1


def test_target_error_band(full):
    _, _, closed, _ = full
    lin = linearize(closed)
    worst, f_worst = worst_error(lin, closed_loop_poles(closed), band=(0.01, 100.0),
                                 n=2000)
    assert worst <= -75.0
    assert worst == pytest.approx(-79.55, abs=0.01)


def test_realization_is_the_designed_transfer_function():
    """Drake's linearization of the block (y -> v_cmd, with y' = s y) equals
    -H(s) prod (1 + s/z)/(1 + s/p)."""
    des = design_lead_pid(GreeParams())
    c = LeadPid(des)
    ctx = c.CreateDefaultContext()
    c.get_input_port(0).FixValue(ctx, [0.0])
    c.get_input_port(1).FixValue(ctx, [0.0])
    lins = [Linearize(c, ctx, c.get_input_port(i).get_index(),
                      c.get_output_port(0).get_index()) for i in (0, 1)]

    def G(lin, s):
        A, B, C, D = lin.A(), lin.B(), lin.C(), lin.D()
        return (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D)[0, 0]

    for f in (0.003, 1.0, 400.0, 3000.0, 40000.0):
        s = 2j * math.pi * f
        got = G(lins[0], s) + s * G(lins[1], s)      # y' = s y
        assert got == pytest.approx(-des.transfer([f])[0], rel=1e-9)


def test_lead_section_symbolic_equations():
    des = LeadPidDesign(PidGains(2.0, 3.0, 5.0), (LeadSection(10.0, 40.0),))
    b = SymbolicBlock(LeadPid(des))
    z, x = b.x
    y, yd = b.u["accelerometer_voltage"][0], b.u["accelerometer_voltage_rate"][0]
    u0 = 2.0 * yd + 3.0 * y + 5.0 * z
    xd = b.xdot()
    assert_same_expression(xd[0], y, b.variables())
    assert_same_expression(xd[1], -40.0 * x + u0, b.variables())
    assert_same_expression(b.output("voltage_command")[0],
                           -(40.0 / 10.0) * (u0 + (10.0 - 40.0) * x), b.variables())


def test_lead_pid_autodiff_jacobian():
    assert_autodiff_matches_finite_differences(
        LeadPid(design_lead_pid()), [0.1, 0.2, -0.3, 0.05],
        {"accelerometer_voltage": [0.01], "accelerometer_voltage_rate": [1.0]},
        rtol=1e-5)


def test_design_rejects_lagging_ratios():
    with pytest.raises(ValueError, match="must be >= 1"):
        design_lead_pid(GreeParams(), accel_lead_ratio=0.5)
    with pytest.raises(ValueError, match="^motor_lead_ratio: must be > 0"):
        design_lead_pid(GreeParams(), motor_lead_ratio=-1)
