"""The reflector's motion at the GREE under wind: a few structural modes
driven by Davenport gusts, with rotation and translation from one modal
coordinate each, and the gravity sag.

Each mode ``i`` (frequency ``w_i``, damping ``zeta_i``) is a coordinate
``q_i``, the boresight rotation it contributes (rad), driven by the gust's
share of the wind load::

    q_i'' + 2 zeta_i w_i q_i' + w_i^2 q_i = w_i^2 s phi_i (2 V u(t) / V_ref^2)

``phi_i`` the mode's static rotation under the load of the reference wind
``V_ref``, ``u`` the gust (m/s, :mod:`.wind`), ``V`` the mean wind and ``s``
the modes' amplitude scale (``mode_scale``). The load is the dynamic pressure
``(V + u)^2``, linearized about ``V`` (the ``u^2`` term, 3 % of the mean
load at Davenport's turbulence, is left out); its mean part deflects the
structure statically by ``(V / V_ref)^2 sum phi_i``, a constant over a run.
The GREE sits at ``lever_arm_m`` from the mode's centre of rotation, its radius
at ``mount_angle`` from the boresight: the geometry of the GREE's own mount
(:mod:`gree_drake.geometry`, the convention of ``params.mass.mount_angle``), so
at the elevation ``eps`` (``AntennaDisturbance.elevation``) it moves horizontally
by ``y = sum r_i q_i`` with ``r_i`` the mount's
:func:`~gree_drake.geometry.horizontal_travel`, ``-lever_arm_m sin(eps +
mount_angle)``: positive below the centre, where the GREE reads a rotation at
``w`` as ``1 - r_i w^2 / g`` of it. Its acceleration ``y''`` is computed from
the same coordinates and their equations, so rotation and translation are
consistent by construction (the tests difference ``y`` twice).

The true boresight elevation is ``eps_b = q + S0 cos(q) + sum q_i`` for a
gimbal angle ``q``: the sag ``S0 cos(q)`` is the pointing model's symmetric
gravity term (largest at the horizon). Every default and its source is in
docs/disturbance.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry import REPORT_MOUNT_ANGLE, horizontal_travel
from ..statespace import StateSpace
from ..validation import check_value, check_value_within
from .wind import DAVENPORT_KAPPA, SPECTRA, GustModel, gust_model

#: Ka band (32 GHz) on a 34-m dish: the DSN's observed wind loss, 0.8 dB for
#: winds up to 50 km/h (T. Pham, "Assessment of Weather Effects on DSN Antenna
#: Tracking at Ka-band", SPACOMM 2012).
PHAM_KA_LOSS_DB = 0.8
PHAM_WIND_MPS = 50.0 / 3.6
KA_HZ = 32e9
DISH_M = 34.0
#: The half-power beamwidth ``70 deg lambda / D`` (J. D. Kraus, Antennas).
HPBW_DEG_PER_LAMBDA_OVER_D = 70.0
#: The Gaussian-beam loss ``12 (theta / HPBW)^2`` dB.
GAUSSIAN_BEAM_DB = 12.0
#: Symmetric gravity sag of the OVRO 40-m telescope's pointing model,
#: 0.00667 deg cos(el) (its control system's ``cal_flexure`` help page).
OVRO_SAG_RAD = math.radians(0.00667)
#: Standard gravity, m/s^2.
G = 9.80665


def ka_wind_deflection() -> float:
    """The boresight offset (rad) that loses :data:`PHAM_KA_LOSS_DB` at Ka band
    on a :data:`DISH_M` dish: ``HPBW sqrt(loss / 12)``, ``HPBW = 70 deg
    lambda / D``: 4.98 mdeg."""
    hpbw = math.radians(HPBW_DEG_PER_LAMBDA_OVER_D * (2.99792458e8 / KA_HZ) / DISH_M)
    return hpbw * math.sqrt(PHAM_KA_LOSS_DB / GAUSSIAN_BEAM_DB)


#: The elevation at which the study's tracks start and the structure's
#: geometry is evaluated by default, rad.
TRACK_START = 0.5


@dataclass(frozen=True)
class StructuralMode:
    """One structural mode seen from the GREE.

    Attributes
    ----------
    hz : float
        Frequency, Hz.
    zeta : float
        Damping ratio.
    share : float
        Its share of the static wind deflection of the boresight.
    lever_arm_m : float
        The GREE's distance from the mode's centre of rotation, m.
    mount_angle : float
        The angle of the GREE's radius from that centre, from the boresight
        toward the zenith side, rad (as ``params.mass.mount_angle``;
        :mod:`gree_drake.geometry`). Default: directly below the centre at
        :data:`TRACK_START`.
    sensor_ratio : float
        How much of the mode's boresight rotation the GREE's and the gyro's
        mounting turns by (1: exactly the beam's; 0: a mode the sensors do
        not see turn). No source fixes it; the robustness study varies it.
    """

    hz: float
    zeta: float
    share: float
    lever_arm_m: float
    mount_angle: float = REPORT_MOUNT_ANGLE - TRACK_START
    sensor_ratio: float = 1.0

    def validate(self, prefix: str) -> None:
        check_value(prefix + "hz", self.hz, "positive")
        check_value(prefix + "zeta", self.zeta, "positive")
        check_value(prefix + "share", self.share, "nonnegative")
        check_value(prefix + "lever_arm_m", self.lever_arm_m, "nonnegative")
        check_value_within(prefix + "mount_angle", self.mount_angle, "real",
                           -2 * math.pi, 2 * math.pi)
        check_value_within(prefix + "sensor_ratio", self.sensor_ratio, "real", -2.0, 2.0)

    def travel(self, elevation: float) -> float:
        """The GREE's horizontal travel per radian of this mode at
        ``elevation`` (rad), m: :func:`gree_drake.geometry.horizontal_travel`.

        Parameters
        ----------
        elevation : float
            rad.
        """
        return horizontal_travel(self.lever_arm_m, self.mount_angle, elevation)


#: Three modes at the frequencies of a large telescope's first modes (1.9, 2.1
#: and 3.0 Hz: A&A 2025, aa49786-24, Table 4), 2 % damping; shares, lever
#: arms and the GREE below each mode's centre at :data:`TRACK_START` are this
#: model's assumptions (docs/disturbance.md).
DEFAULT_MODES = (
    StructuralMode(1.9, 0.02, 0.5, 4.0, REPORT_MOUNT_ANGLE - TRACK_START),
    StructuralMode(2.1, 0.02, 0.35, 15.0, REPORT_MOUNT_ANGLE - TRACK_START),
    StructuralMode(3.0, 0.02, 0.15, 8.0, REPORT_MOUNT_ANGLE - TRACK_START),
)


@dataclass(frozen=True)
class AntennaDisturbance:
    """The antenna's structure and the wind on it (SI).

    Attributes
    ----------
    wind_mps : float
        Mean wind speed, m/s.
    mode_scale : float
        Scales the gust-driven response of every mode.
    modes : tuple of StructuralMode
        The structure.
    static_deflection : float
        The boresight's static deflection under the reference wind, rad
        (default :func:`ka_wind_deflection`).
    reference_wind_mps : float
        That wind, m/s.
    kappa : float
        Davenport's surface drag coefficient.
    sag : float
        ``S0``, rad (sag ``S0 cos(q)``).
    slowest_gust_hz : float
        Gust components slower than this, Hz, are left out (0: none; the
        tests use it to give the truth the filters' own model).
    elevation : float
        The elevation the structure's geometry is evaluated at (the track's
        start), rad: each mode's :meth:`StructuralMode.travel` there.
    spectrum : {'davenport', 'kaimal'}
        The gust spectrum (:data:`~gree_drake.pointing.wind.SPECTRA`).
    admittance_m : float
        The structure's effective size for the aerodynamic admittance, m
        (:func:`~gree_drake.pointing.wind.admittance`; 0, the default: a
        point gust, coherent over the dish, the most severe case).
    """

    wind_mps: float = 10.0
    mode_scale: float = 1.0
    modes: tuple = DEFAULT_MODES
    static_deflection: float = field(default_factory=ka_wind_deflection)
    reference_wind_mps: float = PHAM_WIND_MPS
    kappa: float = DAVENPORT_KAPPA
    sag: float = OVRO_SAG_RAD
    slowest_gust_hz: float = 0.0
    elevation: float = TRACK_START
    spectrum: str = "davenport"
    admittance_m: float = 0.0

    def __post_init__(self):
        check_value("disturbance.wind_mps", self.wind_mps, "nonnegative")
        if self.wind_mps > 40.0:
            raise ValueError(f"disturbance.wind_mps: must be at most 40 m/s, above which "
                             f"antennas stow (got {self.wind_mps:g})")
        check_value("disturbance.mode_scale", self.mode_scale, "nonnegative")
        check_value("disturbance.static_deflection", self.static_deflection, "nonnegative")
        check_value("disturbance.reference_wind_mps", self.reference_wind_mps, "positive")
        check_value("disturbance.kappa", self.kappa, "positive")
        check_value("disturbance.sag", self.sag, "real")
        check_value("disturbance.slowest_gust_hz", self.slowest_gust_hz, "nonnegative")
        check_value_within("disturbance.elevation", self.elevation, "real", 0.0, math.pi / 2,
                           "rad")
        if self.spectrum not in SPECTRA:
            raise ValueError(f"disturbance.spectrum: must be one of {', '.join(SPECTRA)} "
                             f"(got {self.spectrum!r})")
        check_value_within("disturbance.admittance_m", self.admittance_m, "nonnegative",
                           0.0, 200.0, "m")
        if not self.modes:
            raise ValueError("disturbance.modes: needs at least one mode")
        for k, m in enumerate(self.modes):
            if not isinstance(m, StructuralMode):
                raise ValueError(f"disturbance.modes[{k}]: must be a StructuralMode")
            m.validate(f"disturbance.modes[{k}].")

    @property
    def load_ratio(self) -> float:
        """The mean load over the reference wind's, ``(V / V_ref)^2``."""
        return (self.wind_mps / self.reference_wind_mps) ** 2

    def mean_flexure(self) -> float:
        """The mean wind's static boresight deflection, rad."""
        return self.load_ratio * self.static_deflection * sum(m.share for m in self.modes)

    def mean_sensor_rotation(self) -> float:
        """The mean wind's static rotation at the sensors' mounting, rad: each
        mode's share of :meth:`mean_flexure` times its ``sensor_ratio``."""
        return self.load_ratio * self.static_deflection * sum(
            m.share * m.sensor_ratio for m in self.modes)

    def mean_translation(self) -> float:
        """The GREE's static horizontal travel under the mean wind, m."""
        return self.load_ratio * self.static_deflection * sum(
            m.share * r for m, r in zip(self.modes, self.travels()))

    def travels(self) -> tuple:
        """Each mode's horizontal travel at the GREE per radian at
        :attr:`elevation`, m."""
        return tuple(m.travel(self.elevation) for m in self.modes)

    def pointing_model(self, eps0: float):
        """``(slope, offset)``: the pointing-model gimbal ``g = q + S0 cos(q)``
        linearized about ``q = eps0``, ``g = slope q + offset``.

        Parameters
        ----------
        eps0 : float
            rad.
        """
        slope = 1.0 - self.sag * math.sin(eps0)
        return slope, eps0 + self.sag * math.cos(eps0) - slope * eps0

    def gust(self) -> GustModel:
        return gust_model(self.wind_mps, self.kappa, slowest_hz=self.slowest_gust_hz,
                          spectrum=self.spectrum, admittance_m=self.admittance_m)


#: The structure's outputs, in order: the boresight's flexure and its rates,
#: the GREE's horizontal translation and acceleration, the gust, and the
#: rotation the sensors' mounting turns by and its rates (``sensor_ratio`` of
#: each mode's flexure).
STRUCTURE_OUTPUTS = ("flexure", "flexure_rate", "flexure_acceleration",
                     "translation", "acceleration", "gust", "sensor_rotation",
                     "sensor_rotation_rate", "sensor_rotation_acceleration")


@dataclass(frozen=True, eq=False, repr=False)
class StructureModel(StateSpace):
    """``x' = A x + B v``, ``y = C x + D v + y0``: a
    :class:`~gree_drake.statespace.StateSpace`, its states the gust's then
    ``[q_i, q_i']`` per mode; ``v`` unit white noise (one per gust
    component) or, with ``gust_input``, the gust itself (m/s); its outputs
    :data:`STRUCTURE_OUTPUTS` (rad, rad/s, rad/s^2, m, m/s^2, m/s). ``D`` is
    zero but for a gust input, which the accelerations read at once.

    Attributes
    ----------
    A, B, C, D, dt, states, inputs, outputs
        The model, as :class:`~gree_drake.statespace.StateSpace`'s.
    y0 : ndarray
        Output offsets: the mean wind's static deflection.
    n_gust : int
        Gust states (first).
    """

    y0: np.ndarray = None
    n_gust: int = 0


def structure_names(n_gust: int, n_modes: int, gust_input: bool, n_inputs: int):
    """``(states, inputs)`` of a structure model: ``gust[k]``, then ``q{i}``
    and ``q{i}_rate`` per mode; the gust (m/s) or its unit noises.

    Parameters
    ----------
    n_gust : int
        Gust states.
    n_modes : int
        Modes.
    gust_input : bool
        The gust itself is the input.
    n_inputs : int
        Inputs (the gust's unit noises).
    """
    states = tuple(f"gust[{k}]" for k in range(n_gust)) + sum(
        ((f"q{i}", f"q{i}_rate") for i in range(n_modes)), ())
    inputs = ("gust",) if gust_input else tuple(f"gust_noise[{k}]" for k in range(n_inputs))
    return states, inputs


def structure_model(d: AntennaDisturbance, gust_input: bool = False) -> StructureModel:
    """The model of the module docstring for ``d``.

    Parameters
    ----------
    d : AntennaDisturbance
        Structure and wind.
    gust_input : bool
        The gust (m/s) is the input (a measured anemometer record), in place
        of the gust filter driven by white noise.
    """
    if gust_input:
        Ag, Gg, cg = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros(0)
    else:
        Ag, Gg, cg = d.gust().state_space()
    ng, nm = Ag.shape[0], 2 * len(d.modes)
    n = ng + nm
    A = np.zeros((n, n))
    B = np.zeros((n, 1 if gust_input else Gg.shape[1]))
    A[:ng, :ng], B[:ng] = Ag, Gg
    C = np.zeros((len(STRUCTURE_OUTPUTS), n))
    k_w = 2.0 * d.wind_mps / d.reference_wind_mps ** 2      # load per m/s of gust
    travels = d.travels()
    for i, m in enumerate(d.modes):
        j, w = ng + 2 * i, 2 * math.pi * m.hz
        force = w * w * d.mode_scale * m.share * d.static_deflection * k_w
        A[j, j + 1] = 1.0
        A[j + 1, j], A[j + 1, j + 1] = -w * w, -2 * m.zeta * w
        if gust_input:
            B[j + 1, 0] = force
        else:
            A[j + 1, :ng] = force * cg
        C[0, j], C[1, j + 1], C[3, j] = 1.0, 1.0, travels[i]
        C[2] += A[j + 1]                                   # q_i'' from its equation
        C[4] += travels[i] * A[j + 1]
        C[6, j], C[7, j + 1] = m.sensor_ratio, m.sensor_ratio
        C[8] += m.sensor_ratio * A[j + 1]
    D = np.zeros((len(STRUCTURE_OUTPUTS), B.shape[1]))
    if gust_input:
        D[2], D[4] = B[ng + 1::2, 0].sum(), sum(
            travels[i] * B[ng + 2 * i + 1, 0] for i in range(len(d.modes)))
        D[5] = 1.0
        D[8] = sum(m.sensor_ratio * B[ng + 2 * i + 1, 0] for i, m in enumerate(d.modes))
    else:
        C[5, :ng] = cg
    y0 = np.zeros(len(STRUCTURE_OUTPUTS))
    y0[0], y0[3], y0[6] = d.mean_flexure(), d.mean_translation(), d.mean_sensor_rotation()
    states, inputs = structure_names(ng, len(d.modes), gust_input, B.shape[1])
    return StructureModel(A=A, B=B, C=C, D=D, states=states, inputs=inputs,
                          outputs=STRUCTURE_OUTPUTS, y0=y0, n_gust=ng)

