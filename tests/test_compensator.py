"""The physical sensor with the new design, and the lever-arm remedy (issue 4)."""
import math

import numpy as np
import pytest

from blockcheck import SymbolicBlock, assert_same_expression
from gree_drake import GreeParams, build_gree_diagram
from gree_drake.analysis import (closed_loop_poles, damping_ratios, frequency_response,
                                 linearize, loop_transfer, margins)
from gree_drake.controllers.compensator import LeverArmCompensator
from gree_drake.controllers.lead_pid import LeadPid, design_lead_pid
from gree_drake.analysis.pid_studies import worst_error


def _diagram(p, compensation, **kw):
    return build_gree_diagram(p, controller=LeadPid(design_lead_pid(p)),
                              fidelity="full", sensor="physical",
                              compensation=compensation, **kw)


def _params(I2=None):
    p = GreeParams()
    p.mass.l0 = 0.0
    if I2 is not None:
        p.mass.I2 = I2
    return p


def test_physical_sensor_defeats_the_new_design_at_the_lever_arm_frequency():
    """Uncompensated: a pair at +2.2e-6 +/- 25.57j rad/s (damping -8.6e-8: formally
    unstable, practically undamped); +8.6 dB of error at sqrt(g/L) = 4.07 Hz."""
    p = _params()
    d = _diagram(p, "none")
    poles = closed_loop_poles(d)
    pair = poles[np.argmin(np.abs(poles - 25.57j))]
    assert pair.imag == pytest.approx(25.5696, abs=1e-4)
    assert pair.real == pytest.approx(2.21e-6, rel=0.01)
    assert damping_ratios([pair])[0] == pytest.approx(-8.65e-8, rel=0.01)
    f_z = math.sqrt(p.g / p.sensor_lever_arm) / (2 * math.pi)
    assert frequency_response(d, [f_z]).magnitude_db[0] == pytest.approx(8.61, abs=0.01)


def test_lever_arm_compensation_restores_the_design():
    """Compensated: stable, least damping 0.96, -79.55 dB at 4.07 Hz, worst -79.50 dB
    over 0.01-100 Hz, margins 55.2 deg / 16.7 dB."""
    p = _params()
    d = _diagram(p, "lever_arm")
    poles = closed_loop_poles(d)
    assert np.all(poles.real < 0)
    assert np.min(damping_ratios(poles)) == pytest.approx(0.961, abs=0.001)
    assert not np.any(np.abs(poles - 25.57j) < 1.0)      # the blind pair is gone
    f_z = math.sqrt(p.g / p.sensor_lever_arm) / (2 * math.pi)
    assert frequency_response(d, [f_z]).magnitude_db[0] == pytest.approx(-79.55, abs=0.01)
    worst, _ = worst_error(linearize(d), poles, n=2000)
    assert worst == pytest.approx(-79.50, abs=0.01)
    assert worst <= -75.0
    m = margins(loop_transfer(_diagram(p, "lever_arm", break_loop=True)), f_max=1e7)
    assert m.phase_margin_deg == pytest.approx(55.2, abs=0.1)
    assert m.gain_margin_db == pytest.approx(16.7, abs=0.1)


def test_what_the_compensation_leaves_is_a_gain_error_of_L_M_over_J():
    """At low frequency the compensated sensor reads theta1 (1 - L M / J)."""
    p = _params()
    d = _diagram(p, "lever_arm")
    lin_e = linearize(d, "elevation", "elevation_error")
    lin_i = linearize(build_gree_diagram(p, controller=LeadPid(design_lead_pid(p)),
                                         fidelity="full"))
    f = 1.0
    ratio = abs(lin_e.frequency_response([f])[0]) / abs(lin_i.frequency_response([f])[0])
    L, M, J = p.sensor_lever_arm, p.k_x, p.rotor_inertia
    assert 1 - L * M / J == pytest.approx(0.994, abs=0.001)
    assert ratio == pytest.approx(1 / (1 - L * M / J), rel=1e-3)


@pytest.mark.parametrize("I2", [1e-9, 5.65e-4])
def test_compensation_fails_on_the_two_body_rotor(I2):
    """The estimate (one-body: k_tau i + T_f over J) leaves out the pendulum's
    coupling, 3e-6 of theta1'' with a plausible I2; times L_eff w^2/g (9e5 at
    3 kHz) that is enough: the compensated two-body loop is unstable."""
    p = _params(I2)
    d = _diagram(p, "lever_arm", bodies="two_body")
    assert np.max(closed_loop_poles(d).real) > 0


def test_compensation_is_exact_only_with_an_exact_model():
    """Estimator inertia 1e-4 low (over-subtraction): unstable; 1e-3 high: the
    worst error rises from -79.5 to -71.0 dB; at kappa = 0.99 with the
    accelerometer 0.1 mm off the axis, +/-1 % inertia error stays below -78.9 dB."""
    from gree_drake.analysis.pid_studies import compensation_robustness
    rob = compensation_robustness(lever_arms_m=(15e-3, 1e-4),
                                  inertia_errors=(-1e-2, -1e-4, 0.0, 1e-3, 1e-2),
                                  gains=(1.0, 0.99))
    assert rob[(1.0, 15e-3, 0.0)] == pytest.approx(-79.5, abs=0.05)
    assert rob[(1.0, 15e-3, -1e-4)] is None
    assert rob[(1.0, 15e-3, 1e-3)] == pytest.approx(-71.0, abs=0.1)
    assert rob[(1.0, 15e-3, 1e-2)] > -25.0
    for e in (-1e-2, -1e-4, 0.0, 1e-3, 1e-2):
        assert rob[(0.99, 1e-4, e)] is not None and rob[(0.99, 1e-4, e)] < -78.8
    assert rob[(0.99, 15e-3, 0.0)] > -25.0        # short by 1 % at 15 mm: blind


def test_compensator_symbolic_equations():
    p = GreeParams()
    b = SymbolicBlock(LeverArmCompensator(p, friction="linear"))
    a, ad = b.x
    u = {k: v[0] for k, v in b.u.items()}
    pa = 2 * math.pi * 2000.0
    est = (p.motor.k_tau * u["motor_current"] + p.k * u["encoder_angle"]) / p.rotor_inertia
    gain = 287.0 * p.sensor_lever_arm / p.g
    xd = b.xdot()
    assert_same_expression(xd[0], ad, b.variables())
    assert_same_expression(xd[1], pa ** 2 * (gain * est - a) - 2 * pa * ad, b.variables())
    assert_same_expression(b.output("voltage")[0], u["accelerometer_voltage"] - a,
                           b.variables())
    assert_same_expression(b.output("voltage_rate")[0],
                           u["accelerometer_voltage_rate"] - ad, b.variables())


def test_compensation_needs_the_physical_sensor():
    with pytest.raises(ValueError, match="^compensation: 'lever_arm'"):
        build_gree_diagram(compensation="lever_arm")


def test_the_physical_sensor_reads_vibration_as_tilt():
    """Horizontal base acceleration y0'' is indistinguishable from tilt: within
    the loop's band the compensated GREE nulls the sensed tilt, so
    |theta1 / y0''| = 1/g rad per m/s^2 (1 mg reads as 57 mdeg)."""
    p = _params()
    d = _diagram(p, "lever_arm")
    lin = linearize(d, "base_vibration", "elevation_error")
    for f in (0.5, 2.0, 10.0):
        h = abs(lin.frequency_response([f], input_index=1)[0])
        assert h == pytest.approx(1 / p.g, rel=0.01)
    mdeg_per_mg = 1e-3 * p.g * (1 / p.g) * 180 / math.pi * 1e3
    assert mdeg_per_mg == pytest.approx(57.3, abs=0.05)


def test_input_form_correction_is_the_estimate_times_L_over_g():
    """The diagram's one-body form: kappa L theta1''_est / g, subtracted from
    the sensed tilt before the accelerometer's filter."""
    p = GreeParams()
    b = SymbolicBlock(LeverArmCompensator(p, friction="linear", gain=0.9, form="input"))
    u = {k: v[0] for k, v in b.u.items()}
    est = (p.motor.k_tau * u["motor_current"] + p.k * u["encoder_angle"]) / p.rotor_inertia
    assert_same_expression(b.output("tilt_correction")[0],
                           0.9 * p.sensor_lever_arm / p.g * est, b.variables())
