"""Tables 1-2: derived quantities, the printed values, YAML and validation."""
import math

import pytest
from pydrake.common.yaml import yaml_load_typed

from gree_drake import GreeParams
from gree_drake.params import field_docs, to_dict
from gree_drake.units import STANDARD_GRAVITY


def test_derived_quantities_from_base_values():
    p = GreeParams()
    # Independent arithmetic on the printed base values.
    I1, m1, m2, l1, k1 = 1.28e-2, 1.02, 1.2e-4, 5e-3, 1e-2
    k_tau, k_v, R, L = 0.191, 0.191, 24.0, 4.32e-2
    g = 9.80665
    k_r = 1 / (I1 + m1 * l1 ** 2)
    assert p.k == pytest.approx(5.3e-3 / 4e-4, rel=1e-12)
    assert p.k_r == pytest.approx(k_r, rel=1e-12)
    assert p.omega0 == pytest.approx(math.sqrt(m1 * l1 * g * k_r), rel=1e-12)
    assert p.omega_N == pytest.approx(math.sqrt(m1 * l1 * g * k_r + 13.25 * k_r),
                                      rel=1e-12)
    assert p.zeta == pytest.approx(k_tau * k_v * k_r / R / (2 * p.omega_N),
                                   rel=1e-12)
    assert p.k_x == pytest.approx((m1 + m2) * l1 + m2 * k1, rel=1e-12)
    assert p.p3 == pytest.approx(R / L, rel=1e-12)
    assert p.g == STANDARD_GRAVITY


def test_table_values_agree_to_rounding():
    """The tables' derived entries against ours: what agrees and what not."""
    p = GreeParams()
    assert p.omega0 == pytest.approx(1.97, abs=0.005)      # Table 1: 1.97
    # Table 2 truncates to three digits: k = 13.25 prints 13.2, p3 = 555.6
    # prints 555.
    assert p.k == pytest.approx(13.25, rel=1e-12)
    assert math.floor(p.k * 10) / 10 == 13.2
    assert math.floor(p.p3) == 555
    assert p.omega_N == pytest.approx(32.2, abs=0.05)       # Fig. 10: 32.2
    assert p.zeta == pytest.approx(0.0018, abs=0.00005)     # ERRATA: 0.0018
    assert round(p.zeta, 3) == 0.002                        # Fig. 10: 0.002
    # k_x: printed 5.09e-3, ours (m1+m2) l1 + m2 k1 = 5.102e-3 (0.24 % off).
    assert p.k_x == pytest.approx(5.09e-3, rel=3e-3)
    # k_r: printed 77.8 but 1/(I1 + m1 l1^2) = 77.97 with the printed I1.
    assert p.k_r == pytest.approx(77.97, abs=0.005)
    assert abs(p.k_r - 77.8) / 77.8 > 2e-3


def test_report_rotor_gain_set_is_table_1_within_rounding():
    p = GreeParams.report_rotor_gain()
    assert p.k_r == pytest.approx(77.8, rel=1e-12)
    assert float(f"{p.mass.I1:.2e}") == 1.28e-2     # still prints as 1.28e-2
    assert p.mass.I1 == pytest.approx(1.2828e-2, abs=1e-6)
    assert p.omega_N == pytest.approx(32.17, abs=0.005)  # ERRATA's figure


def test_yaml_round_trip(tmp_path):
    p = GreeParams()
    p.motor.R = 30.0
    p.friction.tau_c = 3e-4
    path = tmp_path / "p.yaml"
    p.to_yaml_file(path)
    q = GreeParams.from_yaml(path)
    assert to_dict(q) == to_dict(p)
    # Drake's own typed loader reads what we write.
    r = yaml_load_typed(schema=GreeParams, data=p.to_yaml())
    assert to_dict(r) == to_dict(p)


def test_yaml_partial_keeps_defaults():
    q = GreeParams.from_yaml_string("motor:\n  R: 12\n")
    assert q.motor.R == 12.0 and isinstance(q.motor.R, float)
    assert q.motor.L == GreeParams().motor.L
    assert GreeParams.from_yaml_string("").mass.I1 == 1.28e-2


def test_yaml_exponent_without_dot_is_a_number():
    assert GreeParams.from_yaml_string("mass: {I2: 1e-9}").mass.I2 == 1e-9


def test_voltage_limit_inf_round_trips():
    p = GreeParams()
    assert math.isinf(p.motor.voltage_limit)
    assert math.isinf(GreeParams.from_yaml_string(p.to_yaml()).motor.voltage_limit)
    q = GreeParams.from_yaml_string("motor: {voltage_limit: 24}")
    assert q.motor.voltage_limit == 24.0


@pytest.mark.parametrize("yaml_text, field, rule", [
    ("mass: {m1: -1.0}", "mass.m1", "> 0"),
    ("mass: {m2: 0}", "mass.m2", "> 0"),
    ("mass: {I1: 0.0}", "mass.I1", "> 0"),
    ("mass: {I2: -1e-9}", "mass.I2", "> 0"),   # YAML 1.1 string '-1e-9'
    ("mass: {I2: '1e-9x'}", "mass.I2", "must be a number"),
    ("mass: {l1: -0.001}", "mass.l1", ">= 0"),
    ("motor: {R: -24}", "motor.R", "> 0"),
    ("motor: {L: 0}", "motor.L", "> 0"),
    ("motor: {k_tau: 0}", "motor.k_tau", "> 0"),
    ("motor: {voltage_limit: 0}", "motor.voltage_limit", "> 0"),
    ("accelerometer: {SF: 0}", "accelerometer.SF", "> 0"),
    ("accelerometer: {f_break_hz: -2000}", "accelerometer.f_break_hz", "> 0"),
    ("friction: {tau_c: 0}", "friction.tau_c", "> 0"),
    ("friction: {Tc: -1}", "friction.Tc", "> 0"),
    ("friction: {material_factor: 0.5}", "friction.material_factor", ">= 1"),
    ("friction: {initial_torque: 0.01}", "friction.initial_torque", "<= Tc"),
    ("friction: {reversal_rate_deadband: -1}", "friction.reversal_rate_deadband",
     ">= 0"),
    ("g: 0", "g", "> 0"),
    ("mass: {m1: abc}", "mass.m1", "must be a number"),
    ("mass: {m1: [1, 2]}", "mass.m1", "must be a number"),
    ("mass: {m1: true}", "mass.m1", "must be a number"),
    ("mass: {m1: .nan}", "mass.m1", "must be a number"),
    ("mass: {m1: .inf}", "mass.m1", "finite"),
    ("motor: {Rr: 1}", "motor.Rr", "unknown key"),
    ("motors: {R: 1}", "motors", "unknown key"),
    ("motor: 3", "motor", "mapping"),
])
def test_bad_yaml_names_field_and_rule(yaml_text, field, rule):
    with pytest.raises(ValueError) as e:
        GreeParams.from_yaml_string(yaml_text)
    msg = str(e.value)
    assert msg.startswith(field + ":"), msg
    assert rule in msg, msg


def test_direct_construction_is_validated():
    from gree_drake.params import MassProperties, MotorParams
    with pytest.raises(ValueError, match=r"^m1: must be > 0"):
        MassProperties(m1=-1.0)
    with pytest.raises(ValueError, match=r"^R: must be a number"):
        MotorParams(R="24")
    # A mutation after construction is caught when the params are used.
    p = GreeParams()
    p.motor.L = -1.0
    with pytest.raises(ValueError, match=r"^motor\.L: must be > 0"):
        p.validate()
    from gree_drake import build_gree_diagram
    with pytest.raises(ValueError, match=r"motor\.L"):
        build_gree_diagram(p)


def test_every_field_documents_a_unit():
    docs = field_docs()
    assert len(docs) == 23
    units = ("kg", "m", "ohm", "H", "V", "A", "rad", "Hz", "N m", "s^2")
    for name, doc in docs.items():
        assert doc and any(u in doc for u in units), (name, doc)


def test_a_resolved_snapshot_is_shared_read_only_and_changed_by_copy():
    """resolve_params copies once: a snapshot passes through as it is, cannot be
    changed in place, and with_changes gives a validated copy (a snapshot too);
    the caller's own parameters stay changeable and reach no snapshot."""
    from gree_drake.params import resolve_params
    mine = GreeParams()
    snap = resolve_params(mine)
    assert snap is not mine and resolve_params(snap) is snap
    with pytest.raises(AttributeError, match=r"^l0: these parameters are a resolved snapshot"):
        snap.mass.l0 = 0.0
    mine.mass.l0 = 0.5                                  # the caller's copy is its own
    assert snap.mass.l0 == 1.0
    moved = snap.with_changes(mass={"l0": 0.0}, friction={"spring_rest_angle": 0.7}, g=9.8)
    assert (moved.mass.l0, moved.friction.spring_rest_angle, moved.g) == (0.0, 0.7, 9.8)
    assert resolve_params(moved) is moved and snap.mass.l0 == 1.0
    plain = mine.with_changes(mass={"l1": 0.004})
    plain.mass.l1 = 0.003                               # a plain object's copy is plain
    with pytest.raises(ValueError, match=r"^mass\.I9: not a parameter"):
        snap.with_changes(mass={"I9": 1.0})
    with pytest.raises(ValueError, match=r"^masses: not a parameter group"):
        snap.with_changes(masses={"I1": 1.0})
    with pytest.raises(ValueError, match=r"^mass\.I1: must be within"):
        snap.with_changes(mass={"I1": 1e300})
    assert snap.copy().mass.l0 == 1.0 and not snap.copy().__dict__.get("_resolved")


def test_the_sidereal_rate_is_two_pi_over_the_sidereal_day():
    import math
    from gree_drake.units import DAY, SIDEREAL_RATE
    assert SIDEREAL_RATE == pytest.approx(2 * math.pi / 86164.0905, rel=1e-8)
    assert DAY == 24 * 3600
