"""Parameters of the GREE: Tables 1 and 2 of TDA Progress Report 42-113.

All values are SI (kg, m, s, rad, N m, V, A, ohm, H). The base values are the
report's; every derived quantity of the tables (k, k_r, omega0, omega_N, zeta,
k_x, p3) is *computed* here from the base values, never copied.

Rounding in the tables
----------------------
Table 1 prints ``k_r = 77.8`` but ``1 / (I1 + m1 l1^2)`` with the printed
``I1 = 1.28e-2`` is 77.97. The printed ``I1`` has three significant digits,
and ``I1 = 1/77.8 - m1 l1^2 = 1.2828e-2`` also prints as ``1.28e-2``, so the
table is consistent within its own rounding. The figures of the independent re-derivation
(``b1 = 35.36``, ``omega_N = 32.17``, ``-79.62 dB`` at 1 Hz; docs/errata.md says
where they and the code differ) are those of
``k_r = 77.8``; ``GreeParams.report_rotor_gain()`` gives that parameter set.
The default ``GreeParams()`` uses the printed base values as they stand
(``tests/test_params.py`` checks both).

YAML
----
``GreeParams.from_yaml(path)`` / ``from_yaml_string(text)`` and
``to_yaml()``. Unknown keys, non-numbers and values that break a rule raise
``ValueError`` naming the field, e.g. ``motor.R: must be > 0 (got -1.0)``.
"""
import dataclasses
import math
import os
from dataclasses import dataclass, field

from .config import from_mapping, load_yaml_mapping, to_plain, to_yaml
from .units import STANDARD_GRAVITY
from .validation import (check_instance, check_value_within,
                         AT_LEAST_ONE as _AT_LEAST_ONE, NONNEGATIVE as _NONNEGATIVE,
                         POSITIVE as _POSITIVE, POSITIVE_OR_INF as _POSITIVE_OR_INF,
                         REAL as _REAL, check_value)


def _rule(rule: str, doc: str, symbol: str | None = None, within=None):
    """A dataclass field metadata entry: the validation rule, the unit doc,
    the report's symbol (``None``: a parameter the tables do not give) and
    ``within``, the ``(lo, hi)`` the model is valid in (a GREE-sized
    instrument: a value outside is refused, not run)."""
    return {"rule": rule, "doc": doc, "symbol": symbol, "within": within}


def _attributes(table: str):
    """Class decorator: append a numpydoc ``Attributes`` section, built from
    each field's metadata (its symbol in ``table``, meaning, unit, rule and
    default), to the class docstring: the fields documented in one place."""
    def decorate(cls):
        lines = ["", "Attributes", "----------"]
        for f in dataclasses.fields(cls):
            if dataclasses.is_dataclass(f.default_factory if f.default_factory
                                        is not dataclasses.MISSING else None):
                sub = f.default_factory
                lines += [f"{f.name} : {sub.__name__}", f"    {sub.__doc__.splitlines()[0]}"]
                continue
            m = f.metadata
            where, _, symbol = (m.get("symbol") or "").rpartition(": ")
            sym = (f"{where or table} ``{symbol}``: " if symbol else "Not in the tables: ")
            within = (f" within {m['within'][0]:g}..{m['within'][1]:g};"
                      if m.get("within") else "")
            lines += [f"{f.name} : float",
                      f"    {sym}{m['doc']}. Rule: {m['rule']};{within} default "
                      f"{f.default!r}."]
        cls.__doc__ = (cls.__doc__ or "").rstrip() + "\n" + "\n".join(lines) + "\n"
        return cls
    return decorate


class _Validated:
    """Mixin: validate every numeric field against its metadata rule; a
    resolved snapshot (:func:`resolve_params`) is read only."""

    def __post_init__(self):
        self.validate()

    def __setattr__(self, name, value):
        if self.__dict__.get("_resolved", False):
            raise AttributeError(
                f"{name}: these parameters are a resolved snapshot shared by the blocks "
                "built from it (read only); change a copy: p.with_changes(...) or p.copy()")
        object.__setattr__(self, name, value)

    def _freeze(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if dataclasses.is_dataclass(value):
                value._freeze()
        object.__setattr__(self, "_resolved", True)

    def validate(self, prefix: str = "") -> None:
        for f in dataclasses.fields(self):
            path = f"{prefix}{f.name}"
            value = getattr(self, f.name)
            group = f.default_factory if f.default_factory is not dataclasses.MISSING else None
            if group is not None and not isinstance(value, group):
                raise ValueError(f"{path}: must be a {group.__name__} (got "
                                 f"{type(value).__name__} {value!r})")
            if dataclasses.is_dataclass(value):
                value.validate(prefix=path + ".")
            elif "rule" in f.metadata:
                # Store as float so that ints from YAML or user code behave.
                within = f.metadata.get("within")
                object.__setattr__(self, f.name, check_value(path, value, f.metadata["rule"])
                                   if within is None else
                                   check_value_within(path, value, f.metadata["rule"], *within))


@_attributes('Table 1')
@dataclass
class MassProperties(_Validated):
    """Table 1, mass properties (report's Fig. 6 notation)."""

    I1: float = field(default=1.28e-2, metadata=_rule(
        _POSITIVE, "rotor inertia about its COM, kg m^2", 'I1', within=(1e-7, 10.0)))
    I2: float = field(default=5.65e-4, metadata=_rule(
        _POSITIVE, "accelerometer pendulum inertia about its COM, kg m^2 "
        "(docs/errata.md: the printed value is implausible; 1e-9..1e-8 is plausible)", 'I2', within=(1e-13, 1e-2)))
    m1: float = field(default=1.02, metadata=_rule(_POSITIVE, "rotor mass, kg", 'm1', within=(1e-3, 100.0)))
    m2: float = field(default=1.20e-4, metadata=_rule(
        _POSITIVE, "accelerometer pendulous mass, kg", 'm2', within=(1e-7, 1.0)))
    l1: float = field(default=5.00e-3, metadata=_rule(
        _NONNEGATIVE, "rotor COM offset from the rotor axis (imbalance), m", 'l1', within=(0.0, 0.5)))
    l2: float = field(default=8.89e-3, metadata=_rule(
        _POSITIVE, "pendulum COM offset from the accelerometer axis, m", 'l2', within=(1e-5, 0.1)))
    k1: float = field(default=1.00e-2, metadata=_rule(
        _REAL, "accelerometer axis distance from the rotor COM along the "
        "rotor's radial line, m (signed: l1 + k1 is the accelerometer's "
        "distance from the rotor axis, negative past the axis)", 'k1', within=(-0.5, 0.5)))
    l0: float = field(default=1.00, metadata=_rule(
        _NONNEGATIVE, "GREE distance from the elevation axis, m", 'l0', within=(0.0, 100.0)))
    mount_angle: float = field(default=-math.pi / 2, metadata=_rule(
        _REAL, "angle of the GREE's radius from the elevation axis, measured from the "
        "boresight toward the zenith side, rad (-pi/2: below the axis with the dish at "
        "the horizon, the report's Eq. 5 geometry; 0 in front, along the boresight; "
        "+pi/2 above; gree_drake.geometry)", within=(-math.pi, math.pi)))


@_attributes('Table 2')
@dataclass
class MotorParams(_Validated):
    """Table 2, brushless DC motor."""

    k_tau: float = field(default=1.91e-1, metadata=_rule(
        _POSITIVE, "torque constant, N m/A", 'k_tau', within=(1e-4, 100.0)))
    L: float = field(default=4.32e-2, metadata=_rule(
        _POSITIVE, "coil inductance, H", 'L', within=(1e-7, 10.0)))
    R: float = field(default=2.40e1, metadata=_rule(
        _POSITIVE, "coil resistance, ohm", 'R', within=(1e-3, 1e4)))
    k_v: float = field(default=1.91e-1, metadata=_rule(
        _NONNEGATIVE, "back-EMF constant, V s/rad", 'k_v', within=(0.0, 100.0)))
    voltage_limit: float = field(default=math.inf, metadata=_rule(
        _POSITIVE_OR_INF, "drive-voltage limit abs(v) <= voltage_limit, V "
        "(.inf: no limit; the report gives none)", within=(1e-3, 1e4)))


@_attributes('Table 2')
@dataclass
class AccelerometerParams(_Validated):
    """Table 2, accelerometer (critically damped second order)."""

    SF: float = field(default=2.87e2, metadata=_rule(
        _POSITIVE, "scale factor, V/rad", 'SF', within=(1e-3, 1e7)))
    f_break_hz: float = field(default=2.00e3, metadata=_rule(
        _POSITIVE, "break frequency of the double pole p1 = p2, Hz", 'p1 = p2 (as a frequency)', within=(1.0, 1e6)))


@_attributes('Table 2')
@dataclass
class FrictionParams(_Validated):
    """Table 2, optical-encoder bearing friction (Eqs. 8, 9)."""

    Tc: float = field(default=5.30e-3, metadata=_rule(
        _POSITIVE, "Coulomb torque, N m", 'Tc', within=(1e-8, 10.0)))
    tau_c: float = field(default=4.00e-4, metadata=_rule(
        _POSITIVE, "spatial constant, rad", 'tau_c', within=(1e-8, 1.0)))
    spring_rest_angle: float = field(default=0.0, metadata=_rule(
        _REAL, "encoder angle beta at which the linear spring (Eq. 9) is "
        "relaxed, rad", within=(-10.0, 10.0)))
    material_factor: float = field(default=1.0, metadata=_rule(
        _AT_LEAST_ONE, "Dahl exponent i of Fig. 8 (i = 1 is Eq. 8), "
        "dimensionless (rad/rad)", 'Fig. 8: i', within=(1.0, 10.0)))
    initial_torque: float = field(default=0.0, metadata=_rule(
        _REAL, "starting torque T(0) of Eq. 8, abs(T(0, within=(-10.0, 10.0))) <= Tc, N m", 'Eq. 8: T(0)'))
    reversal_rate_deadband: float = field(default=1e-7, metadata=_rule(
        _NONNEGATIVE, "hybrid model: a reversal is declared once the "
        "relative rate has turned past this value, rad/s", within=(0.0, 1.0)))

    def validate(self, prefix: str = "") -> None:
        super().validate(prefix)
        if abs(self.initial_torque) > self.Tc:
            raise ValueError(
                f"{prefix}initial_torque: must satisfy |initial_torque| <= Tc "
                f"(got {self.initial_torque!r} with Tc = {self.Tc!r})")


#: Where the GREE as built sits: 1 cm above the elevation axis, the mount
#: turned up (:meth:`GreeParams.as_built`).
AS_BUILT_MOUNT = {"l0": 0.01, "mount_angle": math.pi / 2}
#: The drive limit of the GREE as built, V (an assumed common servo rail).
AS_BUILT_VOLTAGE_LIMIT = 48.0


@_attributes('Tables 1-2')
@dataclass
class GreeParams(_Validated):
    """All GREE parameters: Tables 1-2 plus gravity.

    Derived quantities are properties computed from the base values.

    Examples
    --------
    >>> from gree_drake import GreeParams
    >>> p = GreeParams()                 # Tables 1-2, SI
    >>> p.mass.I1, p.motor.R
    (0.0128, 24.0)
    >>> p.with_changes(motor={"R": 12.0}).motor.R
    12.0
    """

    mass: MassProperties = field(default_factory=MassProperties)
    motor: MotorParams = field(default_factory=MotorParams)
    accelerometer: AccelerometerParams = field(default_factory=AccelerometerParams)
    friction: FrictionParams = field(default_factory=FrictionParams)
    g: float = field(default=STANDARD_GRAVITY, metadata=_rule(
        _POSITIVE, "gravitational acceleration, m/s^2", 'Eq. 4: g', within=(0.1, 100.0)))

    # ----- derived quantities (Tables 1-2, Eqs. 7, 9, 11) -----
    @property
    def k(self) -> float:
        """Friction spring constant ``k = Tc / tau_c`` (Eq. 9), N m/rad."""
        return self.friction.Tc / self.friction.tau_c

    @property
    def k_r(self) -> float:
        """Rotor gain of Eq. (7), ``1 / (I1 + m1 l1^2)``, 1/(kg m^2)."""
        m = self.mass
        return 1.0 / (m.I1 + m.m1 * m.l1 ** 2)

    @property
    def omega0(self) -> float:
        """Rotor pendulum frequency of Eq. (7), ``sqrt(m1 l1 g k_r)``, rad/s."""
        m = self.mass
        return math.sqrt(m.m1 * m.l1 * self.g * self.k_r)

    @property
    def omega_N(self) -> float:
        """Fig. 10 natural frequency ``sqrt(omega0^2 + k k_r)``, rad/s."""
        return math.sqrt(self.omega0 ** 2 + self.k * self.k_r)

    @property
    def two_zeta_omega_N(self) -> float:
        """Fig. 10 damping from back EMF, ``k_tau k_v k_r / R``, 1/s."""
        mo = self.motor
        return mo.k_tau * mo.k_v * self.k_r / mo.R

    @property
    def zeta(self) -> float:
        """Fig. 10 damping ratio (dimensionless)."""
        return self.two_zeta_omega_N / (2.0 * self.omega_N)

    @property
    def k_x(self) -> float:
        """Vibration scale factor of Eq. (4b), ``(m1+m2) l1 + m2 k1``, kg m.

        The torque from base acceleration is ``k_x (s1 x0'' - c1 y0'')``.
        """
        m = self.mass
        return (m.m1 + m.m2) * m.l1 + m.m2 * m.k1

    @property
    def p3(self) -> float:
        """Motor half-power frequency ``R / L``, rad/s."""
        return self.motor.R / self.motor.L

    @property
    def p_accel(self) -> float:
        """Accelerometer break frequency, rad/s."""
        return 2.0 * math.pi * self.accelerometer.f_break_hz

    @property
    def loop_gain(self) -> float:
        """``K = k_tau SF k_r / R`` of Eqs. (11)-(12), 1/s^2 per (V/V) of PID gain."""
        return self.motor.k_tau * self.accelerometer.SF * self.k_r / self.motor.R

    @property
    def rotor_inertia(self) -> float:
        """One-body rotor inertia about the rotor axis, kg m^2.

        ``I1 + m1 l1^2 + m2 (l1 + k1)^2``: Eq. (4b)'s theta1'' coefficient with
        the accelerometer as a point mass at ``l1 + k1`` (its own ``I2`` and
        ``l2`` are left out, as in Eq. (7)'s ``I2 << I1``).
        """
        m = self.mass
        return m.I1 + m.m1 * m.l1 ** 2 + m.m2 * (m.l1 + m.k1) ** 2

    @property
    def sensor_lever_arm(self) -> float:
        """Distance of the accelerometer from the rotor axis, ``l1 + k1``, m."""
        return self.mass.l1 + self.mass.k1

    def with_sensor_lever_arm(self, arm: float) -> "GreeParams":
        """A copy with the accelerometer ``arm`` from the rotor axis: ``k1``
        moved, the rotor as it is (``l1 + k1 = arm``).

        Parameters
        ----------
        arm : float
            The accelerometer's distance from the rotor axis, m.
        """
        return self.with_changes(mass={"k1": float(arm) - self.mass.l1})

    @property
    def effective_lever_arm(self) -> float:
        """Two-body sensor lever arm ``L_eff = l1 + k1 + (I2 + m2 l2^2)/(m2 l2)``, m.

        The pendulum held at null senses ``L_eff theta1''/g`` (docs/errata.md).
        """
        m = self.mass
        return m.l1 + m.k1 + (m.I2 + m.m2 * m.l2 ** 2) / (m.m2 * m.l2)

    # ----- alternative parameter sets -----
    @classmethod
    def as_built(cls) -> "GreeParams":
        """Tables 1-2 as the GREE that could be built has them (docs/lqg.md): 1
        cm above the elevation axis (:data:`AS_BUILT_MOUNT`; at Table 1's 1 m
        the mount's tangential acceleration leaves the sampled design no
        margin) and a 48 V drive (:data:`AS_BUILT_VOLTAGE_LIMIT`). The
        model options of that GREE are
        :func:`gree_drake.diagram.options.as_built`.
        """
        p = cls()
        for name, value in AS_BUILT_MOUNT.items():
            setattr(p.mass, name, value)
        p.motor.voltage_limit = AS_BUILT_VOLTAGE_LIMIT
        p.validate()
        return p

    @classmethod
    def report_rotor_gain(cls) -> "GreeParams":
        """Tables 1-2 with ``I1`` chosen so ``k_r`` is the printed 77.8.

        ``I1 = 1/77.8 - m1 l1^2 = 1.2828e-2`` (prints as Table 1's 1.28e-2).
        This is the parameter set behind the independent re-derivation's design
        figures (b1 = 35.36, omega_N = 32.17 rad/s).
        """
        p = cls()
        p.mass.I1 = 1.0 / 77.8 - p.mass.m1 * p.mass.l1 ** 2
        p.validate()
        return p

    def copy(self) -> "GreeParams":
        """A deep copy (one that can be changed, also of a resolved snapshot)."""
        return from_dict(to_dict(self))

    def with_changes(self, **groups) -> "GreeParams":
        """A validated copy with fields changed, a group at a time:
        ``p.with_changes(mass={"l0": 0.0}, friction={"spring_rest_angle": 0.7})``.
        The copy of a resolved snapshot is one too. An unknown group or field is
        refused by name.

        Parameters
        ----------
        **groups
            ``group={field: value}``, or ``g=value`` for gravity.
        """
        data = to_dict(self)
        for group, change in groups.items():
            if group not in data:
                raise ValueError(f"{group}: not a parameter group (one of {', '.join(data)})")
            if not isinstance(data[group], dict):
                data[group] = change
                continue
            if not isinstance(change, dict):
                raise ValueError(f"{group}: give the changes as a mapping of its fields")
            for name, value in change.items():
                if name not in data[group]:
                    raise ValueError(f"{group}.{name}: not a parameter (one of "
                                     f"{', '.join(data[group])})")
                data[group][name] = value
        q = from_dict(data)
        if self.__dict__.get("_resolved", False):
            q._freeze()
        return q

    # ----- YAML -----
    @classmethod
    def from_yaml(cls, path) -> "GreeParams":
        """Load from a YAML file; missing keys keep their defaults. The file
        is read by the input rules of every command (a regular file of at
        most 1 MiB, UTF-8; :func:`gree_drake.files.read_text`), so a device or
        a FIFO is refused, never read.

        Parameters
        ----------
        path : str
            The file.
        """
        from .files import read_text
        return cls.from_yaml_string(read_text(os.fspath(path), "path"))

    @classmethod
    def from_yaml_string(cls, text: str) -> "GreeParams":
        return from_dict(load_yaml_mapping(text, "GREE parameters"))

    def to_yaml(self) -> str:
        """These parameters as YAML (what :meth:`from_yaml_string` reads)."""
        return to_yaml(self)

    def to_yaml_file(self, path) -> None:
        """Write :meth:`to_yaml` to ``path``, atomically.

        Parameters
        ----------
        path : str
            The file.
        """
        from .files import atomic_write

        with atomic_write(path, encoding="utf-8") as f:
            f.write(self.to_yaml())


def from_dict(data: dict) -> GreeParams:
    """Build ``GreeParams`` from nested dicts (as YAML gives), with validation.

    Parameters
    ----------
    data : dict
        Nested ``{group: {field: value}}`` (as ``to_dict`` gives).

    Returns
    -------
    GreeParams
        Validated; an unknown key is refused.
    """
    return from_mapping(GreeParams, data, "")


def to_dict(p: GreeParams) -> dict:
    """Nested dicts of the base values (no derived quantities).

    Parameters
    ----------
    p : GreeParams
        The parameters.

    Returns
    -------
    dict
        Nested plain data (``inf`` as ``None``).
    """
    return to_plain(p)


def resolve_params(params: GreeParams | None) -> GreeParams:
    """A validated, read-only snapshot of ``params`` (Tables 1-2 when None),
    made once at an entry point: a snapshot given is returned as it is, so
    the blocks of one build share one copy, and a later change to the
    caller's ``params`` reaches none of them.

    Parameters
    ----------
    params : GreeParams or None
        The parameters.
    """
    params = GreeParams() if params is None else check_instance("params", params, GreeParams)
    if params.__dict__.get("_resolved", False):
        return params
    params.validate()
    p = params.copy()
    p._freeze()
    return p


def field_docs(cls=GreeParams, prefix: str = "") -> dict:
    """``{"motor.R": "coil resistance, ohm", ...}``: every field's unit doc.

    Parameters
    ----------
    cls : type
        A parameter class (default :class:`GreeParams`).
    prefix : str
        Prepended to each dotted name.
    """
    out = {}
    for f in dataclasses.fields(cls):
        sub = f.default_factory if f.default_factory is not dataclasses.MISSING else None
        if sub is not None and isinstance(sub, type) and dataclasses.is_dataclass(sub):
            out.update(field_docs(sub, prefix + f.name + "."))
        else:
            out[prefix + f.name] = f.metadata.get("doc", "")
    return out
