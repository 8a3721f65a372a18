"""Loop analysis: margins and poles of the report's design, checked independently."""
import math

import numpy as np
import pytest

from gree_drake import GreeParams, build_gree_diagram, design_pid
from gree_drake.analysis import closed_loop_poles, loop_transfer, margins


def _params():
    p = GreeParams()
    p.mass.l0 = 0.0
    return p


def _plant_constants(p):
    m = p.motor
    J = p.rotor_inertia
    return dict(kr=1 / J, w0sq=p.k_x * p.g / J, k=p.k, c=m.k_tau * m.k_v / m.R,
                K=m.k_tau * p.accelerometer.SF / (m.R * J))


def test_report_design_on_the_reduced_model_pm_76_at_1_03_khz():
    """Independent: L(s) = K (b1 s^2 + b0 s + b_-1) / (s (s^2 + c k_r s + wN^2)); the
    gain crossover solves |N(jw)|^2 = |D(jw)|^2, a cubic in x = w^2."""
    p = _params()
    b1, b0, bm = design_pid(p)
    c = _plant_constants(p)
    K, a1, wn2 = c["K"], c["c"] * c["kr"], c["w0sq"] + c["k"] * c["kr"]
    # |N|^2 = K^2 ((bm - b1 x)^2 + b0^2 x);  |D|^2 = x ((wn2 - x)^2 + a1^2 x)
    N2 = K ** 2 * np.polyadd(np.polymul([-b1, bm], [-b1, bm]), [b0 ** 2, 0])
    D2 = np.polymul([1, 0], np.polyadd(np.polymul([-1, wn2], [-1, wn2]), [a1 ** 2, 0]))
    roots = np.roots(np.polysub(N2, D2))
    x = [r.real for r in roots if abs(r.imag) < 1e-6 * abs(r) and r.real > 0]
    assert len(x) == 1
    w = math.sqrt(x[0])
    s = 1j * w
    L = K * (b1 * s * s + b0 * s + bm) / (s * (s * s + a1 * s + wn2))
    pm_independent = 180 + math.degrees(np.angle(L))

    m = margins(loop_transfer(build_gree_diagram(p, design_pid(p), fidelity="reduced",
                                                 break_loop=True)))
    assert m.gain_crossover_hz == pytest.approx(w / (2 * math.pi), rel=1e-7)
    assert m.phase_margin_deg == pytest.approx(pm_independent, abs=1e-5)
    assert m.phase_margin_deg == pytest.approx(76.3, abs=0.05)       # ERRATA: 76
    assert m.gain_crossover_hz == pytest.approx(1029, abs=1)         # about 1.03 kHz
    assert math.isinf(m.gain_margin_db)       # the phase never reaches -180 up there
    # Closed-loop poles: the roots of Eq. 11's denominator (one-body constants).
    den = [1, a1 + K * b1, K * b0 + wn2, K * bm]
    drake = closed_loop_poles(build_gree_diagram(p, design_pid(p), fidelity="reduced"))
    assert np.sort_complex(drake) == pytest.approx(np.sort_complex(np.roots(den)),
                                                   rel=1e-6)


def _full_loop(p, gains, f_hz):
    """Fig. 7 in closed form: motor (L, R, back EMF on theta1'), rotor, spring,
    accelerometer SF p^2/(s + p)^2, PID."""
    m = p.motor
    c = _plant_constants(p)
    b1, b0, bm = gains
    s = 2j * math.pi * np.asarray(f_hz, float)
    pa = p.p_accel
    theta_per_v = m.k_tau * c["kr"] / ((m.L * s + m.R) * (s * s + c["w0sq"] + c["k"] * c["kr"])
                                       + m.k_tau * m.k_v * c["kr"] * s)
    return (b1 * s + b0 + bm / s) * p.accelerometer.SF * pa ** 2 / (s + pa) ** 2 * theta_per_v


def test_report_design_on_the_full_model_is_unstable_pm_minus_41():
    p = _params()
    g = design_pid(p)
    # Independent crossover: bisection on the closed-form |L| in the test.
    lo, hi = 100.0, 1000.0
    for _ in range(80):
        mid = math.sqrt(lo * hi)
        if abs(_full_loop(p, g, [mid])[0]) > 1:
            lo = mid
        else:
            hi = mid
    fc = math.sqrt(lo * hi)
    pm_independent = 180 + math.degrees(np.angle(_full_loop(p, g, [fc])[0]))
    pm_independent = (pm_independent + 180) % 360 - 180

    m = margins(loop_transfer(build_gree_diagram(p, g, fidelity="full",
                                                 back_emf="absolute", break_loop=True)))
    assert m.gain_crossover_hz == pytest.approx(fc, rel=1e-6)
    assert m.phase_margin_deg == pytest.approx(pm_independent, abs=1e-4)
    assert m.phase_margin_deg == pytest.approx(-40.8, abs=0.1)       # ERRATA: -41
    poles = closed_loop_poles(build_gree_diagram(p, g, fidelity="full"))
    assert np.max(poles.real) == pytest.approx(589.7, abs=0.5)


def test_loop_transfer_agrees_with_the_closed_form_everywhere():
    p = _params()
    g = design_pid(p)
    lt = loop_transfer(build_gree_diagram(p, g, fidelity="full", back_emf="absolute",
                                          break_loop=True))
    f = np.logspace(-2, 4, 50)
    assert lt.frequency_response(f) == pytest.approx(_full_loop(p, g, f), rel=1e-7)


def test_sensitivity_peak_is_the_max_of_one_over_one_plus_l():
    p = _params()
    m = margins(loop_transfer(build_gree_diagram(p, design_pid(p), fidelity="full",
                                                 back_emf="absolute", break_loop=True)))
    f = np.logspace(-4, 6, 20001)
    S = 1 / np.abs(1 + _full_loop(p, design_pid(p), f))
    assert m.sensitivity_peak_db == pytest.approx(20 * np.log10(S.max()), abs=0.02)
    assert m.sensitivity_peak_db == pytest.approx(3.6, abs=0.05)


def test_loop_transfer_needs_a_broken_loop():
    with pytest.raises(ValueError, match="break_loop=True"):
        loop_transfer(build_gree_diagram())
