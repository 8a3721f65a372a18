"""PID (Eq. 10) and its design rule (Eq. 12)."""
import math

import pytest

from blockcheck import (SymbolicBlock, assert_autodiff_matches_finite_differences,
                        assert_same_expression)
from gree_drake import GreeParams, design_pid
from gree_drake.controllers.pid import Pid, PidGains


def _eq12_by_hand(k_r, f=(0.01, 500.0, 500.0)):
    """Eq. 12 written out again with Tables 1-2 numbers and a given k_r."""
    w1, w2, w3 = (2 * math.pi * fi for fi in f)
    K = 0.191 * 287.0 * k_r / 24.0
    wn2 = 1.02 * 5e-3 * 9.80665 * k_r + (5.3e-3 / 4e-4) * k_r
    two_zeta_wn = 0.191 * 0.191 * k_r / 24.0
    return ((w1 + w2 + w3 - two_zeta_wn) / K,
            (w1 * w2 + w1 * w3 + w2 * w3 - wn2) / K,
            w1 * w2 * w3 / K)


def test_design_pid_with_the_report_rotor_gain_gives_errata_figures():
    """ERRATA: b1 = 35.36, b0 = 5.554e4, b_-1 = 3.490e3 (k_r = 77.8)."""
    g = design_pid(GreeParams.report_rotor_gain(), f_hz=(0.01, 500, 500))
    assert g.b1 == pytest.approx(35.36, rel=1e-3)
    assert g.b0 == pytest.approx(5.554e4, rel=1e-3)
    assert g.b_minus1 == pytest.approx(3.490e3, rel=1e-3)


def test_design_pid_with_printed_base_values():
    """With I1 = 1.28e-2 as printed, k_r = 77.97 and the gains are 0.22 % lower."""
    p = GreeParams()
    g = design_pid(p, f_hz=(0.01, 500.0, 500.0))
    assert g == pytest.approx(_eq12_by_hand(1 / (1.28e-2 + 1.02 * 25e-6)), rel=1e-12)
    assert g.b1 == pytest.approx(35.28, rel=1e-3)
    assert g.b0 == pytest.approx(5.542e4, rel=1e-3)
    assert g.b_minus1 == pytest.approx(3.482e3, rel=1e-3)
    # ...which is NOT within 0.1 % of ERRATA's figures:
    assert abs(g.b1 / 35.36 - 1) > 1e-3


def test_design_places_the_reduced_closed_loop_poles():
    """Eq. 11's denominator with Eq. 12's gains has roots at -2 pi f_i."""
    import numpy as np
    p = GreeParams()
    f = (0.05, 30.0, 200.0)
    b1, b0, bm1 = design_pid(p, f_hz=f)
    K = p.loop_gain
    den = [1.0, p.two_zeta_omega_N + K * b1, K * b0 + p.omega_N ** 2, K * bm1]
    roots = np.sort(np.roots(den).real)
    assert roots == pytest.approx(sorted(-2 * math.pi * np.array(f)), rel=1e-9)


def test_pid_symbolic_equation_is_eq10():
    gains = PidGains(35.0, 5.5e4, 3.5e3)
    b = SymbolicBlock(Pid(gains))
    (z,) = b.x
    y, yd = b.u["accelerometer_voltage"][0], b.u["accelerometer_voltage_rate"][0]
    assert_same_expression(b.output("voltage_command")[0],
                           -(35.0 * yd + 5.5e4 * y + 3.5e3 * z), b.variables())
    assert_same_expression(b.xdot()[0], y, b.variables())


def test_pid_autodiff_jacobian():
    assert_autodiff_matches_finite_differences(
        Pid(PidGains(1.0, 2.0, 3.0)), [0.5],
        {"accelerometer_voltage": [0.1], "accelerometer_voltage_rate": [2.0]})


@pytest.mark.parametrize("f, field", [((0.01, -500, 500), "f_hz[1]"),
                                      ((0.01, 500), "f_hz"),
                                      ((0.0, 500, 500), "f_hz[0]")])
def test_design_pid_rejects_bad_frequencies(f, field):
    with pytest.raises(ValueError, match=r"^" + re_escape(field)):
        design_pid(GreeParams(), f_hz=f)


def test_pid_rejects_non_numeric_gains():
    with pytest.raises(ValueError, match=r"gains\.b0"):
        Pid(PidGains(1.0, float("nan"), 1.0))


def re_escape(s):
    import re
    return re.escape(s)
