"""Error budget of a GREE configuration (the command is ``python -m gree_drake.budget``).

Four terms, each a 1-sigma (rms) elevation error in rad, each carrying the
analysis or run it came from (:attr:`BudgetTerm.source`, :attr:`BudgetTerm.inputs`):

``noise``
    The accelerometer's white noise (density ``D`` rad/sqrt(Hz) one-sided,
    default the report's 0.32 mdeg over 250 Hz, :mod:`gree_drake.error_budget.sensor_noise`)
    through the closed loop to the encoder reading::

        sigma^2 = integral_0^inf D^2 |H(j 2 pi f)|^2 |R(j 2 pi f)|^2 df

    ``H`` the transfer from the ``sensor_noise`` input to ``elevation_error``
    of Drake's linearization of the *noise-free* diagram (the scenario's
    model with the hybrid friction's small-signal spring, Eq. 9, at the
    operating elevation); ``R`` an optional first-order readout filter
    (``readout_hz``; None reads the encoder raw). Computed exactly from the
    Lyapunov equation ``A P + P A' + B B' D^2/2 = 0``, ``sigma^2 = C P C'``
    (checked against the frequency integral in ``tests/test_budget.py``).
    A diagram holding a noise source never reaches ``Linearize``.
``drift``
    The bias random walk (:class:`gree_drake.error_budget.drift.BiasDrift`, fitted to
    the report's 27-day figure) ``horizon_s`` after a calibration: ``q
    sqrt(T)``, times the loop's DC gain from sensed tilt to reading (1:
    the loop nulls the bias into the reading).
``trend``
    The drift's linear trend over the horizon (0.2 mdeg per 27 days), a
    deterministic bias entered in the sum as if it were a 1-sigma term.
``dynamic``
    The rms elevation error of a simulation of the scenario (after its
    fade-in), or of a :class:`gree_drake.simulation.settings.SimulationResult` passed in.
``calibration``
    What the mounting calibration (:mod:`gree_drake.error_budget.calibration`) leaves at
    the operating elevation: a seeded campaign of readings at known
    elevations, each with the noise term's error, fitted by least squares;
    the term is the fit's standard error propagated to ``eps0``.

The total is their root-sum-square (1 sigma) and ``k_sigma`` times it
(3 sigma by default, the report's drift figure's level), compared with the
DSN pointing requirements (:data:`REQUIREMENTS_MDEG`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis.sampled_loop import sampled_loop
from ..diagram.options import as_built
from ..simulation.scenarios import run_scenario
from ..simulation.settings import SimulationDivergedError
from ..requirements import DSN_POINTING_MDEG
from ..units import DAY, RAD_TO_MDEG
from ..validation import check_value
from .calibration import calibrate, reading
from .drift import BiasDrift
from .sensor_noise import density_from_rms
from .noise_path import analysis_diagram, noise_path

#: DSN pointing requirements (mdeg) the total is compared with.
REQUIREMENTS_MDEG = {f"{band}-band": mdeg for band, mdeg in DSN_POINTING_MDEG.items()}



@dataclass
class BudgetTerm:
    """One term: ``value`` rad (1 sigma), how it was obtained, its inputs.

    Attributes
    ----------
    name : str
        What it is.
    value : float
        1 sigma, rad.
    source : str
        How it was obtained.
    inputs : dict
        What it was computed from.
    """

    name: str
    value: float
    source: str
    inputs: dict = field(default_factory=dict)

    @property
    def mdeg(self) -> float:
        return self.value * RAD_TO_MDEG


@dataclass
class ErrorBudget:
    """The terms, their root-sum-square and the comparison with requirements.

    Attributes
    ----------
    scenario : str
        Its name.
    terms : list of BudgetTerm
        The terms.
    k_sigma : float
        Coverage of the comparison.
    requirements_mdeg : dict
        ``{band: mdeg}`` (DSN S / X / Ka).
    """

    scenario: str
    terms: list
    k_sigma: float = 3.0
    requirements_mdeg: dict = field(default_factory=lambda: dict(REQUIREMENTS_MDEG))

    @property
    def rss(self) -> float:
        """Root-sum-square of the terms, rad (1 sigma)."""
        return math.sqrt(sum(t.value ** 2 for t in self.terms))

    @property
    def total(self) -> float:
        """``k_sigma`` times the RSS, rad."""
        return self.k_sigma * self.rss

    def term(self, name: str) -> BudgetTerm:
        for t in self.terms:
            if t.name == name:
                return t
        raise KeyError(name)

    def verdicts(self) -> dict:
        """``{band: (requirement mdeg, margin mdeg, met)}`` for the total."""
        tot = self.total * RAD_TO_MDEG
        return {k: (v, v - tot, tot <= v) for k, v in self.requirements_mdeg.items()}

    def to_dict(self) -> dict:
        """Plain data for JSON (infinite values as None)."""
        return _finite(self._dict())

    def _dict(self) -> dict:
        return {
            "scenario": self.scenario,
            "terms": [{"name": t.name, "mdeg_1sigma": t.mdeg, "source": t.source,
                       "inputs": t.inputs} for t in self.terms],
            "rss_mdeg_1sigma": self.rss * RAD_TO_MDEG,
            # the drive voltage the sensor noise alone demands (V rms)
            "drive_voltage_noise_rms_V": self.term("noise").inputs.get("drive_voltage_rms_V"),
            "k_sigma": self.k_sigma,
            "total_mdeg": self.total * RAD_TO_MDEG,
            "requirements": {k: {"requirement_mdeg": r, "margin_mdeg": m, "met": ok}
                             for k, (r, m, ok) in self.verdicts().items()},
        }

    def table(self) -> str:
        lines = [f"Error budget: scenario {self.scenario!r} (1-sigma terms, mdeg)",
                 f"  {'term':<12} {'mdeg':>10}  source"]
        for t in self.terms:
            lines.append(f"  {t.name:<12} {t.mdeg:10.4f}  {t.source}")
        for t in self.terms:
            if t.inputs.get("note"):
                lines.append(f"  note ({t.name}): {t.inputs['note']}")
        lines.append(f"  {'RSS':<12} {self.rss * RAD_TO_MDEG:10.4f}")
        lines.append(f"  {f'{self.k_sigma:g} x RSS':<12} {self.total * RAD_TO_MDEG:10.4f}")
        for k, (r, m, ok) in self.verdicts().items():
            lines.append(f"  {k:<8} requirement {r:5.1f} mdeg: "
                         f"{'met' if ok else 'NOT met'} (margin {m:+.3f} mdeg)")
        return "\n".join(lines)


def _finite(x):
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def noise_term(sc, density: float | None = None,
               readout_hz: float | None = None) -> BudgetTerm:
    """The sensor noise's share of the reading (1 sigma), from the linearized noise path.

    Parameters
    ----------
    sc : Scenario
        The scenario.
    density : float, optional
        Sensor noise, rad/sqrt(Hz) (default the report's 0.32 mdeg over 250 Hz).
    readout_hz : float, optional
        The readout bandwidth, Hz (None: raw).
    """
    D = density_from_rms() if density is None else density
    check_value("density", D, "nonnegative")
    if sc.controller.kind == "lqg":
        return _sampled_noise_term(sc, D, readout_hz)
    built = analysis_diagram(sc)
    raw = noise_path(sc, diagram=built)
    path = raw.with_readout(readout_hz)
    rms = path.white_noise_rms(D)
    volts = noise_path(sc, "motor_voltage", diagram=built)
    v_rms = volts.white_noise_rms(D) if abs(volts.D.item()) == 0 else math.inf
    limit = sc.params.motor.voltage_limit
    return BudgetTerm(
        "noise", rms,
        "white tilt noise through the linearized noise-free closed loop "
        "(sensor_noise -> elevation_error), Lyapunov variance"
        + (f", {readout_hz:g} Hz readout" if readout_hz else ", raw reading"),
        {"density_mdeg_per_sqrt_hz": D * RAD_TO_MDEG, "readout_hz": readout_hz,
         "dc_gain": raw.dc_gain(),
         "drive_voltage_rms_V": v_rms, "drive_voltage_limit_V": limit,
         "drive_saturates": bool(3 * v_rms > limit),
         "note": _drive_note(v_rms, limit)})


def _sampled_noise_term(sc, D: float, readout_hz: float | None) -> BudgetTerm:
    """The noise term of a scenario with the sampled controller: its readout
    (the controller's estimate) and drive from the sampled loop's discrete
    Lyapunov equation, on the plant with the bearing's small-motion spring."""
    p = sc.params.copy()
    design = sc.controller.design(p)
    loop = sampled_loop(design, p, as_built().linear_twin())
    rms = loop.noise_rms(D, readout_hz)
    limit = sc.params.motor.voltage_limit
    return BudgetTerm(
        "noise", rms["readout_rad"],
        "white tilt noise through the sampled loop (sensor_noise -> readout error), "
        "discrete Lyapunov variance"
        + (f", {readout_hz:g} Hz readout filter" if readout_hz else ", raw readout"),
        {"density_mdeg_per_sqrt_hz": D * RAD_TO_MDEG, "readout_hz": readout_hz,
         "dc_gain": loop.noise_dc_gain(), "sample_hz": design.sample_hz,
         "drive_voltage_rms_V": rms["drive_V"], "drive_voltage_limit_V": limit,
         "drive_saturates": bool(3 * rms["drive_V"] > limit),
         "note": _drive_note(rms["drive_V"], limit)})


def _drive_note(v_rms: float, limit: float) -> str:
    if math.isinf(v_rms):
        return ("the drive voltage's rms under white sensor noise is unbounded (the "
                "PID's derivative acts on the static sensor's noise): a real drive "
                "saturates, so this term is optimistic")
    if 3 * v_rms > limit:
        return ("the noise alone drives the motor voltage past its limit (3 sigma "
                f"{3 * v_rms:.3g} V > {limit:g} V): the loop is not linear and this "
                "term is optimistic")
    return ""


# ---------------------------------------------------------------- drift
def drift_terms(horizon_s: float, drift=None, dc_gain: float = 1.0):
    """``(drift, trend)`` terms ``horizon_s`` after a calibration.

    Parameters
    ----------
    horizon_s : float
        Time since calibration, s.
    drift : BiasDrift, optional
        Default fitted to the report's 27-day figure.
    dc_gain : float
        The loop's DC gain from the bias to the reading.
    """
    check_value("horizon_s", horizon_s, "positive")
    d = BiasDrift.fit_to_report() if drift is None else drift
    rw = dc_gain * d.q * math.sqrt(horizon_s)
    tr = dc_gain * abs(d.trend) * horizon_s / d.trend_period
    inputs = {"horizon_days": horizon_s / DAY,
              "q_mdeg_per_sqrt_day": d.q * math.sqrt(DAY) * RAD_TO_MDEG,
              "dc_gain": dc_gain}
    return (BudgetTerm("drift", rw, "bias random walk fitted to the 27-day 3-sigma "
                       "(q^2 T/15), q sqrt(horizon)", inputs),
            BudgetTerm("trend", tr, "the report's 0.2 mdeg/27 day trend over the horizon",
                       {**inputs, "trend_mdeg": d.trend * RAD_TO_MDEG,
                        "trend_period_days": d.trend_period / DAY}))


# ---------------------------------------------------------------- dynamic
def dynamic_term(result, settle_s: float = 0.0, scenario_name: str = "") -> BudgetTerm:
    """rms readout error of a simulation after ``settle_s`` s: what the GREE
    reports (``readout``) less the true elevation at the same instant (for
    the report's design the readout is the encoder, so this is the
    elevation error theta1 with its sign turned).

    Parameters
    ----------
    result : SimulationResult
        A run.
    settle_s : float
        Start-up left out, s.
    scenario_name : str
        For its source line.
    """
    t = np.asarray(result.t)
    e = np.asarray(result.signals["readout"]) - np.asarray(result.eps)
    sel = t >= settle_s
    if not np.any(sel):
        raise ValueError(f"settle_s: {settle_s!r} s is past the run's end ({t[-1]:g} s)")
    rms = float(np.sqrt(np.mean(e[sel] ** 2)))
    return BudgetTerm(
        "dynamic", rms,
        f"rms readout error of simulate({scenario_name or 'scenario'}) "
        f"from {settle_s:g} s to {t[-1]:g} s",
        {"simulated_s": float(t[-1]), "settle_s": settle_s,
         "peak_mdeg": float(np.max(np.abs(e[sel]))) * RAD_TO_MDEG,
         "status": result.summary.get("status", "ok")})


# ---------------------------------------------------------------- calibration
@dataclass
class CalibrationCampaign:
    """Readings at known elevations (deg), seeded; the truth it is run on:
    ``offset_mdeg`` and ``tilt_deg``.

    Attributes
    ----------
    elevations_deg : list of float
        Where readings are taken, deg.
    offset_mdeg : float
        The true offset, mdeg.
    tilt_deg : float
        The true tilt, deg.
    seed : int
        Random seed of the reading errors.
    """

    elevations_deg: list = field(default_factory=lambda: [10.0, 20.0, 30.0, 40.0, 50.0,
                                                          60.0, 70.0, 80.0])
    offset_mdeg: float = 5.0
    tilt_deg: float = 0.5
    seed: int = 0


def calibration_term(eps0: float, reading_sigma: float,
                     campaign: CalibrationCampaign | None = None) -> BudgetTerm:
    """The calibration fit's uncertainty at ``eps0`` (rad) for readings with
    ``reading_sigma`` rad of error each.

    Parameters
    ----------
    eps0 : float
        The elevation, rad.
    reading_sigma : float
        Each reading's error, rad.
    campaign : CalibrationCampaign, optional
        Default ``CalibrationCampaign()``.
    """
    c = CalibrationCampaign() if campaign is None else campaign
    eps = np.radians(np.asarray(c.elevations_deg, float))
    delta, phi = math.radians(c.offset_mdeg * 1e-3), math.radians(c.tilt_deg)
    rng = np.random.default_rng(c.seed)
    read = reading(eps, delta, phi) + rng.normal(scale=reading_sigma, size=eps.size)
    cal = calibrate(eps, read, reading_sigma=reading_sigma)
    sigma = float(cal.elevation_std(eps0)[0])
    realized = float(cal.correct(reading([eps0], delta, phi))[0] - eps0)
    return BudgetTerm(
        "calibration", sigma,
        f"least-squares offset/tilt fit of {eps.size} seeded readings, its "
        "covariance propagated to the operating elevation",
        {"readings": eps.size, "reading_sigma_mdeg": reading_sigma * RAD_TO_MDEG,
         "delta_std_mdeg": cal.delta_std * RAD_TO_MDEG,
         "tilt_std_deg": math.degrees(cal.phi_std),
         "realized_error_at_eps0_mdeg": realized * RAD_TO_MDEG,
         "seed": c.seed})


# ---------------------------------------------------------------- the budget
def error_budget(sc, horizon_days: float = 27.0, readout_hz: float | None = 10.0,
                 density: float | None = None, result=None, settle_s: float | None = None,
                 campaign: CalibrationCampaign | None = None,
                 k_sigma: float = 3.0) -> ErrorBudget:
    """The budget of scenario ``sc`` (:class:`gree_drake.simulation.scenarios.Scenario`).

    ``readout_hz``: bandwidth the encoder is read with (first order; the
    default 10 Hz, an assumption: an antenna servo's position loop reads far
    below the GREE's own bandwidth; None for the raw reading).
    ``result``: a finished :class:`gree_drake.simulation.settings.SimulationResult` of
    ``sc`` for the dynamic term (None: simulate ``sc`` now). ``settle_s``:
    start of the rms window (default: the scenario's fade-in time).

    Parameters
    ----------
    sc : Scenario
        The scenario.
    horizon_days : float
        Days since calibration.
    readout_hz : float or None
        The encoder's readout bandwidth, Hz (None: raw).
    density : float, optional
        Sensor noise, rad/sqrt(Hz).
    result : SimulationResult, optional
        The dynamic run (simulated if not given).
    settle_s : float, optional
        Start-up left out, s.
    campaign : CalibrationCampaign, optional
        The calibration.
    k_sigma : float
        Coverage.

    Returns
    -------
    ErrorBudget
    """
    check_value("horizon_days", horizon_days, "positive")
    check_value("k_sigma", k_sigma, "positive")
    noise = noise_term(sc, density, readout_hz)
    dc = noise.inputs["dc_gain"]
    drift, trend = drift_terms(horizon_days * DAY, dc_gain=dc)
    if result is None:
        try:
            result = run_scenario(sc)
        except SimulationDivergedError as e:
            if e.reason != "wall_budget" or e.result is None:
                raise
            result = e.result          # the budget reports what it reached
    settle = (max(sc.track.fade_in_time, sc.vibration.fade_in_time)
              if settle_s is None else settle_s)
    dyn = dynamic_term(result, settle, sc.name)
    eps0 = sc.track.elevation_input().eps0
    cal = calibration_term(eps0, noise.value, campaign)
    return ErrorBudget(sc.name, [noise, drift, trend, dyn, cal], k_sigma)