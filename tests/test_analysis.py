"""Drake's linearization of the GREE diagram against the report's analytic design.

Issue 2's must-shows: Eq. 11 on the reduced loop, the full loop's
instability, the physical sensed tilt against a hand-built model, and a
property test over random Tables 1-2.
"""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from gree_drake import GreeParams, build_gree_diagram, design_pid
from gree_drake.analysis import (analytic_error_response, closed_loop_poles,
                                 damping_ratios, frequency_response, linearize,
                                 log_grid)

GRID = log_grid(1e-3, 5e3, 300)


def on_axis(p):
    """The GREE on the elevation axis (l0 = 0): Eq. 11 leaves Eq. 5 out."""
    p.mass.l0 = 0.0
    return p


PRINTED = lambda: on_axis(GreeParams())             # noqa: E731
REPORT_KR = lambda: on_axis(GreeParams.report_rotor_gain())  # noqa: E731
ERRATA_POINTS_DB = {0.001: -99.67, 0.01: -82.63, 0.1: -79.67, 1.0: -79.62,
                    10.0: -79.63, 100.0: -79.96, 500.0: -85.64, 1000.0: -93.60}


def _db(h):
    return 20 * np.log10(np.abs(h))


def _compare(h_drake, h_ref):
    """Max |dB difference| and max |phase difference| in degrees."""
    ratio = h_drake / h_ref
    return np.max(np.abs(_db(ratio))), np.max(np.abs(np.degrees(np.angle(ratio))))


@pytest.mark.parametrize("params", [PRINTED(), REPORT_KR()],
                         ids=["printed_I1", "report_k_r"])
def test_reduced_closed_loop_matches_eq11(params):
    gains = design_pid(params, (0.01, 500.0, 500.0))
    d = build_gree_diagram(params, gains, fidelity="reduced", back_emf="absolute")
    h = frequency_response(d, GRID).response
    ddb, dph = _compare(h, analytic_error_response(params, gains, GRID))
    assert ddb < 0.01 and dph < 0.1
    # The residual is the accelerometer mass that Eq. 7 drops: against the
    # one-body closed form the match is to rounding.
    ddb1, dph1 = _compare(h, analytic_error_response(params, gains, GRID,
                                                     inertia="block"))
    assert ddb1 < 1e-8 and dph1 < 1e-7


def test_errata_reference_points_with_report_rotor_gain():
    p = REPORT_KR()
    d = build_gree_diagram(p, design_pid(p), fidelity="reduced", back_emf="absolute")
    f = np.array(list(ERRATA_POINTS_DB))
    got = frequency_response(d, f).magnitude_db
    assert got == pytest.approx(np.array(list(ERRATA_POINTS_DB.values())), abs=0.01)


def test_printed_I1_shifts_the_error_floor_by_the_k_r_ratio():
    """With I1 = 1.28e-2 the floor is -79.60 dB, not ERRATA's -79.62 dB."""
    p = PRINTED()
    d = build_gree_diagram(p, design_pid(p), fidelity="reduced", back_emf="absolute")
    got = frequency_response(d, [1.0, 500.0]).magnitude_db
    shift = 20 * math.log10(p.k_r / 77.8)
    assert shift == pytest.approx(0.019, abs=0.001)
    assert got == pytest.approx([-79.62 + shift, -85.64 + shift], abs=0.01)
    assert abs(got[0] - (-79.62)) > 0.01


def test_eq11_flat_band_claim():
    """Fig. 11: flat from 0.01 to 500 Hz at about -80 dB (within 3 dB of the floor
    from 0.1 Hz; -3 dB at 0.01 Hz and -6 dB at 500 Hz, the break frequencies)."""
    p = REPORT_KR()
    d = build_gree_diagram(p, design_pid(p), fidelity="reduced", back_emf="absolute")
    f = log_grid(0.01, 500.0, 200)
    mag = frequency_response(d, f).magnitude_db
    assert mag.max() < -79.6 and mag.max() > -79.7
    assert mag.min() == pytest.approx(-85.64, abs=0.02)


def test_relative_back_emf_departs_from_eq11_above_100_hz():
    """The stator is on the housing: its back EMF couples eps' into the rotor.

    Eq. 11 misses the term c s in the numerator (c = k_tau k_v / R); Drake's
    linearization of the physical wiring matches the corrected closed form,
    and departs from Eq. 11 by |1 + j c w / k|: 0.53 dB at 500 Hz.
    """
    p = PRINTED()
    gains = design_pid(p)
    d = build_gree_diagram(p, gains, fidelity="reduced", back_emf="relative")
    h = frequency_response(d, GRID).response
    ddb, dph = _compare(h, analytic_error_response(p, gains, GRID, back_emf="relative"))
    assert ddb < 0.01 and dph < 0.1
    c = p.motor.k_tau * p.motor.k_v / p.motor.R
    for f in (10.0, 500.0, 5000.0):
        dev = _db(frequency_response(d, [f]).response[0]
                  / analytic_error_response(p, gains, [f])[0])
        expected = 20 * math.log10(abs(1 + 1j * c * 2 * math.pi * f / p.k))
        assert dev == pytest.approx(expected, abs=0.01)
    dev500 = 20 * math.log10(abs(1 + 1j * c * 2 * math.pi * 500 / p.k))
    assert dev500 == pytest.approx(0.53, abs=0.01)


@pytest.mark.parametrize("params", [PRINTED(), REPORT_KR()],
                         ids=["printed_I1", "report_k_r"])
@pytest.mark.parametrize("back_emf", ["relative", "absolute"])
def test_full_closed_loop_with_report_pid_is_unstable(params, back_emf):
    """ERRATA: poles near +590 +/- 1920j rad/s once the motor and sensor poles are in."""
    d = build_gree_diagram(params, design_pid(params), fidelity="full", sensor="ideal",
                           back_emf=back_emf)
    poles = closed_loop_poles(d)
    assert len(poles) == 6
    unstable = poles[poles.real > 0]
    assert len(unstable) == 2
    top = unstable[unstable.imag > 0][0]
    assert top.real == pytest.approx(590.0, rel=0.01)
    assert top.imag == pytest.approx(1920.0, rel=0.01)
    # The reduced loop with the same gains is stable: the motor/sensor poles did it.
    red = closed_loop_poles(build_gree_diagram(params, design_pid(params),
                                               fidelity="reduced", back_emf=back_emf))
    assert np.all(red.real < 0)


def _hand_built_full_physical(p, gains):
    """Fig. 7 with the physical sensed tilt, written out here from the physics.

    States [theta, omega, i, v, vdot, z]; inputs [eps, eps']:
      J omega' = -(M g + k) theta + k eps + k_tau i
      L i'     = v_m - R i - k_v (omega - eps')
      u        = theta + (l1 + k1)/g * omega'
      v''      = p^2 (SF u - v) - 2 p v'
      z'       = v ;   v_m = -(b1 v' + b0 v + b_-1 z)
    """
    m, mo = p.mass, p.motor
    J = m.I1 + m.m1 * m.l1 ** 2 + m.m2 * (m.l1 + m.k1) ** 2
    M = (m.m1 + m.m2) * m.l1 + m.m2 * m.k1
    k = p.friction.Tc / p.friction.tau_c
    Ls = m.l1 + m.k1
    pa = 2 * math.pi * p.accelerometer.f_break_hz
    SF = p.accelerometer.SF
    b1, b0, bm = gains
    A = np.zeros((6, 6))
    B = np.zeros((6, 2))
    # omega' row
    A[0, 1] = 1.0
    A[1, 0] = -(M * p.g + k) / J
    A[1, 2] = mo.k_tau / J
    B[1, 0] = k / J
    # i' row: v_m depends on v, vdot, z
    A[2, 1] = -mo.k_v / mo.L
    A[2, 2] = -mo.R / mo.L
    A[2, 3] = -b0 / mo.L
    A[2, 4] = -b1 / mo.L
    A[2, 5] = -bm / mo.L
    B[2, 1] = mo.k_v / mo.L
    # u = theta + Ls/g * omega'
    U = np.zeros(6)
    U[0] = 1.0
    U += Ls / p.g * A[1]
    Bu = Ls / p.g * B[1]
    A[3, 4] = 1.0
    A[4] = pa ** 2 * SF * U
    A[4, 3] -= pa ** 2
    A[4, 4] -= 2 * pa
    B[4] = pa ** 2 * SF * Bu
    A[5, 3] = 1.0
    C = np.zeros((1, 6))
    C[0, 0] = 1.0
    return A, B, C


def test_full_closed_loop_with_physical_sensed_tilt():
    """What Drake's linearization says of the report's PID on the physical sensor.

    Checked against the hand-built model above. Stated figures (Tables 1-2,
    printed I1): poles about -1.21e4 +/- 9.18e5j, -1570, -0.063 and a pair
    at -2.2e-5 +/- 25.5696j (damping ratio 9e-7). Error -79.06 dB at 1 Hz.
    At sqrt(g/L) = 25.5691 rad/s (4.07 Hz) the sensor is blind to the rotor,
    so the PID does nothing and theta1/eps is the uncontrolled rotor's
    response, +8.6 dB (the friction resonance omega_N = 32.2 rad/s is near);
    0.5 mrad/s higher, at the undamped pole, the error peaks at +35.7 dB.
    ERRATA.md's "-0.1 dB at 4.07 Hz" is not reproduced: it is the value a
    frequency grid happens to land on (the peak is ~1e-5 rad/s wide).
    The GREE on the elevation axis (l0 = 0), as ERRATA's figures assume.
    """
    p = PRINTED()
    gains = design_pid(p)
    d = build_gree_diagram(p, gains, fidelity="full", sensor="physical")
    lin = linearize(d, "elevation", "elevation_error")
    A, B, C = _hand_built_full_physical(p, gains)
    drake_poles = lin.poles()
    hand_poles = np.sort_complex(np.linalg.eigvals(A))
    assert drake_poles == pytest.approx(hand_poles, rel=1e-7)

    w_z = math.sqrt(p.g / (p.mass.l1 + p.mass.k1))
    f_z = w_z / (2 * math.pi)
    assert f_z == pytest.approx(4.07, abs=0.005)

    def hand_response(f):
        s = 2j * math.pi * f
        X = np.linalg.solve(s * np.eye(6) - A, B)
        return (C @ X @ np.array([1.0, s]))[0]

    for f in (1.0, f_z):
        assert lin.frequency_response([f])[0] == pytest.approx(hand_response(f),
                                                               rel=1e-7)
    h = lin.frequency_response([1.0, f_z])
    assert _db(h[0]) == pytest.approx(-79.06, abs=0.01)

    # Blind loop at sqrt(g/L): the uncontrolled rotor, motor coil shorted
    # through the amplifier (v = 0): theta/eps = k_r (k + c' s)/(s^2 + c' k_r s
    # + omega_N^2) with c' = k_tau k_v / (R + L s).
    s = 1j * w_z
    mo = p.motor
    J = p.rotor_inertia
    c = mo.k_tau * mo.k_v / (mo.R + mo.L * s)
    blind = (p.k + c * s) / J / (s * s + c * s / J + (p.k_x * p.g + p.k) / J)
    assert h[1] == pytest.approx(blind, rel=1e-6)
    assert _db(h[1]) == pytest.approx(8.61, abs=0.01)

    # The stated poles.
    pair = drake_poles[np.argmin(np.abs(drake_poles - 1j * w_z))]
    assert pair.imag == pytest.approx(25.5696, abs=1e-4)
    assert pair.imag - w_z == pytest.approx(5e-4, abs=1e-4)
    assert pair.real == pytest.approx(-2.19e-5, rel=0.01)
    assert damping_ratios([pair])[0] < 1e-6
    peak = lin.frequency_response([pair.imag / (2 * math.pi)])[0]
    assert _db(peak) == pytest.approx(35.7, abs=0.1)
    real_poles = np.sort(drake_poles[np.abs(drake_poles.imag) < 1e-9].real)
    assert real_poles == pytest.approx([-1570.0, -0.0628], rel=2e-3)
    fast = drake_poles[np.abs(drake_poles.imag) > 1e5]
    assert fast.real == pytest.approx([-1.206e4, -1.206e4], rel=2e-3)
    assert np.abs(fast.imag) == pytest.approx([9.182e5, 9.182e5], rel=2e-3)


# Random valid Tables 1-2: each base value scaled by a factor in [1/2, 2].
_SCALE = st.floats(min_value=0.5, max_value=2.0, allow_nan=False)
_FIELDS = [("mass", "I1"), ("mass", "m1"), ("mass", "m2"), ("mass", "l1"),
           ("mass", "k1"), ("motor", "k_tau"), ("motor", "k_v"), ("motor", "R"),
           ("motor", "L"), ("accelerometer", "SF"), ("friction", "Tc"),
           ("friction", "tau_c")]


@settings(max_examples=30, deadline=None)
@given(scales=st.lists(_SCALE, min_size=len(_FIELDS), max_size=len(_FIELDS)),
       f1=st.floats(1e-3, 1.0), f2=st.floats(5.0, 1000.0), f3=st.floats(5.0, 1000.0),
       f_eval=st.lists(st.floats(1e-3, 5e3), min_size=3, max_size=3))
def test_property_reduced_linearization_matches_eq11(scales, f1, f2, f3, f_eval):
    p = PRINTED()
    for (group, name), s in zip(_FIELDS, scales):
        sub = getattr(p, group)
        setattr(sub, name, getattr(sub, name) * s)
    p.validate()
    gains = design_pid(p, (f1, f2, f3))
    d = build_gree_diagram(p, gains, fidelity="reduced", back_emf="absolute")
    h = frequency_response(d, f_eval).response
    ddb, dph = _compare(h, analytic_error_response(p, gains, f_eval, inertia="block"))
    assert ddb < 1e-6 and dph < 1e-5
    ddb7, dph7 = _compare(h, analytic_error_response(p, gains, f_eval))
    assert ddb7 < 0.01 and dph7 < 0.1


@pytest.mark.parametrize("eps0_deg", [0.0, 45.0])
@pytest.mark.parametrize("form, angle", [("rigid", -math.pi / 2), ("rigid", math.pi / 2),
                                         ("eq5_printed", -math.pi / 2)],
                         ids=["rigid below", "rigid above", "eq5 printed"])
def test_mount_offset_adds_the_tangential_acceleration_term(eps0_deg, form, angle):
    """Table 1's l0 = 1 m: the mount's tangential acceleration drives the rotor's imbalance.

    Drake's linearization of the diagram (mount block included) matches the
    closed form with ``-k_x r s^2`` added to the spring k (``r`` the mount's
    horizontal travel per radian), and departs from Eq. 11 by ``|k + k_x r
    w^2| / k``. Below the axis (``r = l0 cos(eps0)``, the rigid mount at the
    report's geometry) the two torques add: +17.0 dB at 20 Hz at eps0 = 0
    (14.5 dB at 45 deg). Above it, and for Eq. 5 as printed (``r = -l0
    cos(eps0)``), they cancel at ``sqrt(k / (k_x l0 cos eps0))`` = 8.1 Hz at
    eps0 = 0 and the deviation is +14.1 dB (10.4 dB at 45 deg).
    """
    p = GreeParams().with_changes(mass={"mount_angle": angle})
    assert p.mass.l0 == 1.0
    eps0 = math.radians(eps0_deg)
    p = p.with_changes(friction={"spring_rest_angle": eps0})   # at rest, relaxed, at eps0
    gains = design_pid(p)
    d = build_gree_diagram(p, gains, fidelity="reduced", back_emf="absolute", mount=form)
    h = frequency_response(d, GRID, elevation=eps0).response
    ref = analytic_error_response(p, gains, GRID, inertia="block", mount=form,
                                  elevation=eps0)
    ddb, dph = _compare(h, ref)
    assert ddb < 1e-6 and dph < 1e-5
    h20 = frequency_response(d, [20.0], elevation=eps0).response[0]
    dev = _db(h20 / analytic_error_response(p, gains, [20.0])[0])
    w = 2 * math.pi * 20.0
    r = (1.0 if (form, angle) == ("rigid", -math.pi / 2) else -1.0) * math.cos(eps0)
    expected = 20 * math.log10(abs(p.k + p.k_x * r * w ** 2) / p.k)
    assert dev == pytest.approx(expected, abs=0.01)
    table = ({0.0: 17.0, 45.0: 14.5} if r > 0 else {0.0: 14.1, 45.0: 10.37})
    assert dev == pytest.approx(table[eps0_deg], abs=0.05)
    if r < 0:
        f_notch = math.sqrt(p.k / (p.k_x * math.cos(eps0))) / (2 * math.pi)
        assert abs(frequency_response(d, [f_notch], elevation=eps0).response[0]) < \
            1e-6 * abs(h20)


def test_operating_point_that_is_not_an_equilibrium_is_explained():
    p = GreeParams()                 # spring relaxed at beta = 0
    d = build_gree_diagram(p, fidelity="reduced")
    with pytest.raises(ValueError, match="spring_rest_angle"):
        linearize(d, elevation=0.5)


def test_linearize_refuses_discrete_state_instead_of_aborting():
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ZeroOrderHold
    b = DiagramBuilder()
    gree = b.AddSystem(build_gree_diagram())
    zoh = b.AddSystem(ZeroOrderHold(1e-3, 2))
    b.Connect(zoh.get_output_port(), gree.GetInputPort("base_vibration"))
    b.ExportInput(zoh.get_input_port(), "vibration")
    b.ExportInput(gree.GetInputPort("elevation"), "elevation")
    b.ExportInput(gree.GetInputPort("elevation_acceleration"), "elevation_acceleration")
    b.ExportOutput(gree.GetOutputPort("elevation_error"), "elevation_error")
    d = b.Build()
    with pytest.raises(ValueError, match="discrete or abstract state"):
        linearize(d, "elevation", "elevation_error")
    with pytest.raises(ValueError, match="discrete or abstract state"):
        closed_loop_poles(d)


def test_analytic_response_rejects_unknown_options():
    with pytest.raises(ValueError, match="^back_emf: unknown option"):
        analytic_error_response(back_emf="none")
    with pytest.raises(ValueError, match="^inertia: unknown option"):
        analytic_error_response(inertia="two_body")


def test_linearize_names_unknown_ports():
    d = build_gree_diagram()
    with pytest.raises(ValueError, match="input_port: 'elev'.*elevation"):
        linearize(d, "elev", "elevation_error")
    with pytest.raises(ValueError, match="output_port: 'theta'"):
        linearize(d, "elevation", "theta")


def test_multi_element_input_needs_an_index():
    d = build_gree_diagram(fidelity="reduced")
    lin = linearize(d, "base_vibration", "elevation_error")
    with pytest.raises(ValueError, match="input_index"):
        lin.frequency_response([1.0])
    # Horizontal base acceleration -> error: torque -k_x y0'' through the loop.
    h = lin.frequency_response([1.0], input_index=1)
    assert np.isfinite(h).all() and abs(h[0]) > 0


def test_the_elevations_one_input_model_has_the_combined_response():
    """A python-control user who takes column 0 of the three-input
    linearization ([eps, eps', eps'']) reads -79.9 dB at 100 Hz where the
    elevation's response is -36.2 dB: ``siso()`` is the one-input model with
    the combined response, and ``to_control()`` names its signals."""
    import control as ct
    from gree_drake import build_gree_diagram
    from gree_drake.analysis.linear import linearize
    lin = linearize(build_gree_diagram(), "elevation", "elevation_error")
    f = np.logspace(-2, 4, 40)
    one = lin.siso()
    assert one.B.shape == (lin.A.shape[0], 1) and one.siso() is one
    np.testing.assert_allclose(one.frequency_response(f), lin.frequency_response(f),
                               rtol=1e-9)
    s100 = 2j * np.pi * 100.0
    column0 = 20 * np.log10(abs(lin.frequency_response([100.0], input_index=0)[0]))
    sys = one.to_control()
    assert sys.input_labels == ["elevation"] and sys.output_labels == ["elevation_error"]
    assert sys.state_labels == list(lin.states) and "rotor.theta1" in lin.states
    combined = 20 * np.log10(abs(ct.evalfr(sys, s100)))
    assert column0 == pytest.approx(-79.9, abs=0.05)
    assert combined == pytest.approx(-36.24, abs=0.05)
    assert lin.to_control().input_labels == ["elevation[0]", "elevation[1]", "elevation[2]"]


def test_a_one_input_model_that_rounding_would_spoil_is_refused():
    """With the physical sensor, B0 + A B1 + A^2 B2 reaches 6e24 where the
    response at 0.01 Hz is 5e-4: the one-input form would lose it (75x off),
    so it is refused, naming the stacked model's frequency_response."""
    from gree_drake import build_gree_diagram
    from gree_drake.analysis.linear import linearize
    lin = linearize(build_gree_diagram(sensor="physical"), "elevation", "elevation_error")
    with pytest.raises(ValueError, match=r"loses the response to rounding .* use the stacked "
                                         r"model's frequency_response"):
        lin.siso()
