"""Mount kinematics (Eq. 5)."""
import numpy as np
import pytest
from pydrake.math import cos, sin

from blockcheck import SymbolicBlock, assert_same_expression
from gree_drake import GreeParams
from gree_drake.blocks.mount import MountKinematics


def test_symbolic_equation_is_eq5():
    p = GreeParams()
    p.mass.l0 = 1.7
    b = SymbolicBlock(MountKinematics(p))
    e, ed = b.u["elevation"]
    edd, = b.u["elevation_acceleration"]
    vx, vy = b.u["vibration"]
    out = b.output("base_acceleration")
    assert_same_expression(out[0], vx - 1.7 * (sin(e) * edd + cos(e) * ed ** 2),
                           b.variables())
    assert_same_expression(out[1], vy - 1.7 * (cos(e) * edd - sin(e) * ed ** 2),
                           b.variables())


def test_eq5_is_the_second_derivative_of_the_mount_position():
    """x0 = l0 cos(eps), y0 = -l0 sin(eps): finite differences of a motion."""
    p = GreeParams()
    mk = MountKinematics(p)
    ctx = mk.CreateDefaultContext()
    t, h = 0.3, 1e-4
    eps = lambda t: 0.7 + 0.2 * np.sin(3 * t)                      # noqa: E731
    pos = lambda t: np.array([np.cos(eps(t)), -np.sin(eps(t))])    # noqa: E731
    fd = (pos(t + h) - 2 * pos(t) + pos(t - h)) / h ** 2
    e, ed, edd = eps(t), 0.6 * np.cos(3 * t), -1.8 * np.sin(3 * t)
    mk.GetInputPort("elevation").FixValue(ctx, [e, ed])
    mk.GetInputPort("elevation_acceleration").FixValue(ctx, [edd])
    mk.GetInputPort("vibration").FixValue(ctx, [0.0, 0.0])
    assert mk.get_output_port().Eval(ctx) == pytest.approx(fd, rel=1e-5)


def test_on_the_axis_only_vibration_remains():
    p = GreeParams()
    p.mass.l0 = 0.0
    mk = MountKinematics(p)
    ctx = mk.CreateDefaultContext()
    mk.GetInputPort("elevation").FixValue(ctx, [0.3, 1.0])
    mk.GetInputPort("elevation_acceleration").FixValue(ctx, [5.0])
    mk.GetInputPort("vibration").FixValue(ctx, [0.2, -0.1])
    assert list(mk.get_output_port().Eval(ctx)) == [0.2, -0.1]


def test_errata_tangential_acceleration_of_the_report_jitter():
    """0.01 rad at 20 Hz with l0 = 1 m: 16 g tangential, 0.16 g centripetal (peaks)."""
    p = GreeParams()
    mk = MountKinematics(p)
    ctx = mk.CreateDefaultContext()
    w = 2 * np.pi * 20.0
    g = p.g
    mk.GetInputPort("vibration").FixValue(ctx, [0.0, 0.0])
    # eps'' peak (eps' = 0) at eps = 0: tangential along y.
    mk.GetInputPort("elevation").FixValue(ctx, [0.0, 0.0])
    mk.GetInputPort("elevation_acceleration").FixValue(ctx, [0.01 * w ** 2])
    assert abs(mk.get_output_port().Eval(ctx)[1]) / g == pytest.approx(16.1, abs=0.05)
    # eps' peak (eps'' = 0) at eps = 0: centripetal along x.
    mk.GetInputPort("elevation").FixValue(ctx, [0.0, 0.01 * w])
    mk.GetInputPort("elevation_acceleration").FixValue(ctx, [0.0])
    assert abs(mk.get_output_port().Eval(ctx)[0]) / g == pytest.approx(0.161, abs=0.001)
