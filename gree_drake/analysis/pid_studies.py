"""Design studies: the report's PID and the full-model design, on every fidelity.

Every figure in the README's design summary comes from here (through
:mod:`gree_drake.design_report`). All on Drake's linearization of the
diagrams, GREE on the elevation axis (``l0 = 0``) unless a study varies it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..diagram.build import build_gree_diagram
from ..params import GreeParams, resolve_params
from ..geometry import REPORT_MOUNT_ANGLE, horizontal_travel
from .linear import (closed_loop_poles, damping_ratios, frequency_response, linearize,
                     log_grid)
from .loop import loop_transfer, margins

BAND_HZ = (0.01, 100.0)
"""The band over which the design target (error <= -75 dB) applies, Hz."""


def on_axis_params(params: GreeParams | None = None) -> GreeParams:
    """A copy of ``params`` (Tables 1-2) with the GREE on the elevation axis.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default.
    """
    return resolve_params(params).with_changes(mass={"l0": 0.0})


@dataclass
class Case:
    """One controller on one model: the options passed to build_gree_diagram.

    Attributes
    ----------
    label : str
        Its row label.
    controller : str
        A controller kind.
    fidelity, sensor, compensation, bodies : str
        Its ModelOptions.
    """

    label: str
    controller: str          # a kind of controllers.factory.CONTROLLER_KINDS
    fidelity: str = "full"
    sensor: str = "ideal"
    compensation: str = "none"
    bodies: str = "one_body"

    def options(self) -> dict:
        return dict(fidelity=self.fidelity, sensor=self.sensor,
                    compensation=self.compensation, bodies=self.bodies)


CASES = (
    Case("report PID, reduced model (Fig. 10)", "pid", fidelity="reduced"),
    Case("report PID, full model (Fig. 7)", "pid"),
    Case("report PID, full model, physical sensor", "pid", sensor="physical"),
    Case("lead PID, full model", "lead_pid"),
    Case("lead PID, full model, physical sensor", "lead_pid", sensor="physical"),
    Case("lead PID, physical sensor, lever-arm compensation", "lead_pid",
         sensor="physical", compensation="lever_arm"),
)


@dataclass
class CaseResult:
    """What the linearization says of one case (SI; margins in deg and dB).

    Attributes
    ----------
    case : Case
        The case.
    stable : bool
    max_real_pole : float
        rad/s.
    min_damping : float
        Least damping ratio.
    least_damped_pole : complex
        rad/s.
    phase_margin_deg, gain_crossover_hz, gain_margin_db, sensitivity_peak_db : float
        As :class:`~gree_drake.analysis.loop.Margins`.
    error_1hz_db : float
        ``|theta1/eps|`` at 1 Hz, dB.
    worst_error_band_db, worst_error_hz : float
        Its worst over :data:`BAND_HZ`, dB, and where, Hz.
    error_lever_arm_db : float
        At ``sqrt(g/L)``, dB.
    """

    case: Case
    stable: bool
    max_real_pole: float
    min_damping: float
    least_damped_pole: complex
    phase_margin_deg: float
    gain_crossover_hz: float
    gain_margin_db: float
    sensitivity_peak_db: float
    error_1hz_db: float
    worst_error_band_db: float
    worst_error_hz: float
    error_lever_arm_db: float


def worst_error(lin, poles, band=BAND_HZ, n=400):
    """The largest ``|theta1/eps|`` in ``band`` (dB) and where (Hz).

    A log grid, plus the frequency of every closed-loop pole in the band: a
    lightly damped pole's peak is narrower than any grid.

    Parameters
    ----------
    lin : LinearModel
        From ``elevation`` to ``elevation_error``.
    poles : ndarray
        Its closed-loop poles, rad/s.
    band : (float, float)
        Hz.
    n : int
        Log grid points.
    """
    f = list(log_grid(band[0], band[1], n))
    f += [abs(q.imag) / (2 * math.pi) for q in poles
          if band[0] <= abs(q.imag) / (2 * math.pi) <= band[1]]
    f = np.array(sorted(f))
    mag = 20 * np.log10(np.abs(lin.frequency_response(f)))
    k = int(np.argmax(mag))
    return float(mag[k]), float(f[k])


def evaluate_case(case: Case, params: GreeParams | None = None) -> CaseResult:
    """What the linearization says of ``case`` on ``params`` moved onto the elevation axis.

    Parameters
    ----------
    case : Case
        The case.
    params : GreeParams, optional
        Tables 1-2 by default (SI).

    Returns
    -------
    CaseResult
    """
    p = on_axis_params(params)
    d = build_gree_diagram(p, controller=case.controller,
                           check_stability=False,
                           **case.options())
    poles = closed_loop_poles(d)
    zeta = damping_ratios(poles)
    i = int(np.argmin(zeta))
    lin = linearize(d, "elevation", "elevation_error")
    m = margins(loop_transfer(build_gree_diagram(
        p, controller=case.controller, break_loop=True,
        **case.options())), f_max=1e7)
    worst, f_worst = worst_error(lin, poles)
    lever = p.effective_lever_arm if case.bodies == "two_body" else p.sensor_lever_arm
    f_lever = math.sqrt(p.g / lever) / (2 * math.pi)
    return CaseResult(
        case=case, stable=bool(np.all(poles.real < 0)),
        max_real_pole=float(poles.real.max()), min_damping=float(zeta[i]),
        least_damped_pole=complex(poles[i]),
        phase_margin_deg=m.phase_margin_deg, gain_crossover_hz=m.gain_crossover_hz,
        gain_margin_db=m.gain_margin_db, sensitivity_peak_db=m.sensitivity_peak_db,
        error_1hz_db=float(20 * np.log10(abs(lin.frequency_response([1.0])[0]))),
        worst_error_band_db=worst, worst_error_hz=f_worst,
        error_lever_arm_db=float(20 * np.log10(abs(lin.frequency_response([f_lever])[0]))))


def fig11_data(f_hz=None, params: GreeParams | None = None) -> dict:
    """``theta1/eps`` (complex) for Fig. 11: the report's PID on the reduced
    and the full model, and the lead PID on the full model; ``f_hz`` Hz.

    Parameters
    ----------
    f_hz : array_like, optional
        Frequencies, Hz (default 0.001-5000, 500 points).
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    """
    p = on_axis_params(params)
    f = log_grid(1e-3, 5e3, 500) if f_hz is None else np.asarray(f_hz, float)
    out = {"f_hz": f}
    for key, ctrl, fid in (("report_reduced", "pid", "reduced"),
                           ("report_full", "pid", "full"),
                           ("lead_full", "lead_pid", "full")):
        d = build_gree_diagram(p, controller=ctrl,
                               check_stability=False, fidelity=fid)
        out[key] = frequency_response(d, f).response
    return out


def lever_arm_sweep(lever_arms_m, params: GreeParams | None = None) -> dict:
    """Worst error over :data:`BAND_HZ` (dB) of the lead PID with the physical
    sensor, against the accelerometer's distance ``L = l1 + k1`` from the
    rotor axis (m), without and with lever-arm compensation.

    Parameters
    ----------
    lever_arms_m : sequence of float
        L, m.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    """
    out = {"lever_arm_m": np.asarray(lever_arms_m, float), "none": [], "lever_arm": []}
    for L in out["lever_arm_m"]:
        p = on_axis_params(params).with_sensor_lever_arm(L)
        for comp in ("none", "lever_arm"):
            d = build_gree_diagram(p, controller="lead_pid",
                                   check_stability=False,
                                   sensor="physical", compensation=comp)
            out[comp].append(worst_error(linearize(d), closed_loop_poles(d))[0])
    out["none"], out["lever_arm"] = np.array(out["none"]), np.array(out["lever_arm"])
    return out


def mounting_offset_floor(offsets_m, f_hz, params: GreeParams | None = None,
                          elevation: float = 0.0) -> dict:
    """``|theta1/eps|`` (dB) of the lead PID with the physical, compensated
    sensor, the GREE ``l0`` (m) from the elevation axis, at ``elevation``
    (rad), beside the apparent-tilt floor ``|r| w^2/g``, ``r`` the mount's
    horizontal travel per radian (:func:`gree_drake.geometry.horizontal_travel`,
    ``l0 cos(eps)`` at the report's geometry).

    Parameters
    ----------
    offsets_m : sequence of float
        l0, m.
    f_hz : array_like
        Hz.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    elevation : float
        rad.
    """
    f = np.asarray(f_hz, float)
    w = 2 * math.pi * f
    out = {"f_hz": f, "l0_m": np.asarray(offsets_m, float), "response_db": [],
           "floor_db": []}
    for l0 in out["l0_m"]:
        p = on_axis_params(params).with_changes(     # at rest, relaxed, there
            mass={"l0": float(l0)}, friction={"spring_rest_angle": elevation})
        d = build_gree_diagram(p, controller="lead_pid",
                               check_stability=False,
                               sensor="physical", compensation="lever_arm")
        out["response_db"].append(frequency_response(d, f, elevation=elevation)
                                  .magnitude_db)
        with np.errstate(divide="ignore"):
            travel = abs(horizontal_travel(l0, p.mass.mount_angle, elevation))
            out["floor_db"].append(20 * np.log10(travel * w ** 2 / p.g))
    out["response_db"] = np.array(out["response_db"])
    out["floor_db"] = np.array(out["floor_db"])
    return out


def largest_mounting_offset(error_rad: float, amplitude_rad: float, f_hz: float,
                            g: float = GreeParams().g, elevation: float = 0.0,
                            mount_angle: float = REPORT_MOUNT_ANGLE) -> float:
    """The largest ``l0`` (m) whose apparent tilt ``|r| w^2 A / g`` from
    elevation jitter of amplitude ``A`` at ``f_hz`` stays below ``error_rad``,
    ``r = l0 sin(eps + mount_angle)`` the mount's horizontal travel per radian
    (``l0 cos(eps)`` at the report's geometry).

    Parameters
    ----------
    error_rad : float
        The error allowed, rad.
    amplitude_rad : float
        The jitter's amplitude A, rad.
    f_hz : float
        Its frequency, Hz.
    g : float
        Gravity, m/s^2.
    elevation : float
        rad.
    mount_angle : float
        The GREE's radius from the boresight, rad (``params.mass.mount_angle``).
    """
    w = 2 * math.pi * f_hz
    return error_rad * g / (w * w * amplitude_rad
                            * abs(horizontal_travel(1.0, mount_angle, elevation)))


ROBUSTNESS_LEVER_ARMS_M = (15e-3, 1e-3, 1e-4)
ROBUSTNESS_ERRORS = (-1e-2, -1e-3, 0.0, 1e-3, 1e-2)
ROBUSTNESS_GAINS = (1.0, 0.99)


def compensation_robustness(lever_arms_m=ROBUSTNESS_LEVER_ARMS_M,
                            inertia_errors=ROBUSTNESS_ERRORS,
                            gains=ROBUSTNESS_GAINS, params: GreeParams | None = None):
    """Lever-arm compensation when its model is wrong.

    For each compensation gain kappa, accelerometer lever arm L (m) and
    relative error of the estimator's rotor inertia I1 (the estimate divides
    by it), the worst error over :data:`BAND_HZ` in dB, or ``None`` if the
    loop is unstable. Lead PID, full model, one-body rotor.

    Parameters
    ----------
    lever_arms_m : sequence of float
        Lever arms L, m.
    inertia_errors : sequence of float
        Relative errors of the estimator's I1.
    gains : sequence of float
        Compensation gains kappa.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    """
    out = {}
    for kappa in gains:
        for L in lever_arms_m:
            for delta in inertia_errors:
                p = on_axis_params(params).with_sensor_lever_arm(L)
                pe = p.copy()
                pe.mass.I1 *= 1.0 + delta
                d = build_gree_diagram(p, controller="lead_pid",
                                       check_stability=False,
                                       sensor="physical", compensation="lever_arm",
                                       compensation_gain=kappa, estimator_params=pe)
                poles = closed_loop_poles(d)
                out[(kappa, float(L), delta)] = (
                    None if np.max(poles.real) >= 0
                    else worst_error(linearize(d), poles)[0])
    return out
