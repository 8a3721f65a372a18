"""How much the pointing verdicts rest on what no source fixes: the
filters' own error with the lever arms reversed (:func:`lever_arm_sensitivity`),
with the gyro's figures scaled (:func:`gyro_sensitivity`), on tracks at other
elevations (:func:`elevation_study`), over seeds (:func:`seed_spread`), and the
filters designed on the assumed structure scored on a different truth
(:func:`model_error_study`, :data:`MODEL_ERRORS`, :data:`SENSOR_RATIO_ERRORS`). docs/disturbance.md
shows their figures.
"""
from __future__ import annotations

import math

import numpy as np

from .fusion import READOUTS, fused_readout
from .truth import plant
from .scoring import TABLE_MODE_SCALES, score
from .sensors import gree_loop
from .structure import AntennaDisturbance


def lever_arm_sensitivity(wind_mps: float = 10.0, mode_scales=TABLE_MODE_SCALES) -> list:
    """Rows ``{"mode_scale", "lever_arms", "readout", "predicted_rms_mdeg"}``:
    each filter's own steady-state error with the modes' lever arms as
    assumed and with their signs reversed (the mode's centre of rotation on
    the other side of the GREE), which nothing published here fixes.

    Parameters
    ----------
    wind_mps : float
        m/s.
    mode_scales : sequence of float
        The modes' amplitudes.
    """
    import dataclasses
    loop, rows = gree_loop(), []
    base = AntennaDisturbance(wind_mps=wind_mps)
    for s in mode_scales:
        for label, sign in (("as assumed", 1.0), ("reversed", -1.0)):
            # reversed: the GREE on the other side of each mode's centre
            modes = tuple(dataclasses.replace(
                m, mount_angle=m.mount_angle + (0.0 if sign > 0 else math.pi))
                for m in base.modes)
            p = plant(AntennaDisturbance(wind_mps=wind_mps, mode_scale=s, modes=modes), loop)
            for name, sensors in READOUTS.items():
                if len(sensors) > 1:
                    rows.append({"mode_scale": s, "lever_arms": label, "readout": name,
                                 "predicted_rms_mdeg":
                                     math.degrees(fused_readout(p, name).sigma) * 1e3})
    return rows


#: The gyro's angle random walk, as multiples of the datasheet class's
#: (:class:`~gree_drake.pointing.sensors.GyroParams`): 0.004, 0.012 and 0.04
#: deg/sqrt(h), the span from a navigation-grade to a tactical fibre-optic gyro.
GYRO_ARW_FACTORS = (1.0, 3.0, 10.0)


def gyro_sensitivity(wind_mps: float = 10.0, mode_scales=TABLE_MODE_SCALES,
                     arw_factors=GYRO_ARW_FACTORS, bias_factors=(1.0, 10.0)) -> list:
    """Rows ``{"mode_scale", "arw_factor", "bias_factor", "readout",
    "predicted_rms_mdeg"}``: each gyro readout's own steady-state rms error
    (its Kalman filter designed on that gyro) with the angle random walk and
    the bias instability scaled from the datasheet class's, which one
    unverified datasheet line gives.

    Parameters
    ----------
    wind_mps : float
        m/s.
    mode_scales : sequence of float
        The modes' amplitudes.
    arw_factors, bias_factors : sequence of float
        Multiples of the class's angle random walk and bias instability.
    """
    from .sensors import GyroParams
    loop, rows, base = gree_loop(), [], GyroParams()
    for s in mode_scales:
        d = AntennaDisturbance(wind_mps=wind_mps, mode_scale=s)
        for fa in arw_factors:
            for fb in bias_factors:
                gyro = GyroParams(arw=fa * base.arw, bias_instability=fb * base.bias_instability,
                                  bias_time_s=base.bias_time_s, angle_noise=base.angle_noise)
                p = plant(d, loop, gyro=gyro)
                for name, sensors in READOUTS.items():
                    if "gyro" in sensors and len(sensors) > 1:
                        rows.append({"mode_scale": s, "arw_factor": fa, "bias_factor": fb,
                                     "readout": name, "predicted_rms_mdeg":
                                         math.degrees(fused_readout(p, name).sigma) * 1e3})
    return rows


#: Elevations the elevation study tracks at, rad (10, 30, 50 and 80 deg).
STUDY_ELEVATIONS = tuple(math.radians(e) for e in (10.0, 30.0, 50.0, 80.0))


def elevation_study(wind_mps: float = 10.0, elevations=STUDY_ELEVATIONS,
                    duration: float = 300.0, settle: float = 60.0, seed: int = 0) -> list:
    """Rows ``{"elevation_deg", "readout", "rms_mdeg", "peak_mdeg", "within_ka",
    "within_ka_source", "scheduled_rms_mdeg"}``: each fused readout tracking
    at each of ``elevations``, where the structure's geometry (each mode's
    travel at the GREE, the sag's slope) is that elevation's. ``rms`` and
    ``peak`` are scored with the filter designed at the study's usual track
    start (:data:`~gree_drake.pointing.structure.TRACK_START`);
    ``scheduled_rms_mdeg`` is the own steady-state rms of a filter designed
    at the elevation itself (a filter scheduled on elevation).

    Parameters
    ----------
    wind_mps : float
        m/s.
    elevations : sequence of float
        rad.
    duration, settle : float
        s.
    seed : int
        The noise's seed.
    """
    import dataclasses
    loop, rows = gree_loop(), []
    nominal = AntennaDisturbance(wind_mps=wind_mps)
    fused = [k for k, v in READOUTS.items() if len(v) > 1]
    for e in elevations:
        truth = dataclasses.replace(nominal, elevation=e)
        own = plant(truth, loop)
        for r in score(truth, duration, settle, seed, loop, readouts=fused,
                       design=nominal).values():
            rows.append({"elevation_deg": math.degrees(e), "readout": r.readout,
                         "rms_mdeg": r.rms_mdeg, "peak_mdeg": r.peak_mdeg,
                         "within_ka": r.within_ka, "within_ka_source": r.within_ka_source,
                         "scheduled_rms_mdeg":
                             math.degrees(fused_readout(own, r.readout).sigma) * 1e3})
    return rows


#: The model errors the filters are tried against: the truth's modes changed,
#: the filters designed on the assumed ones.
MODEL_ERRORS = {
    "lever arms x1.2": {"lever_arm_m": 1.2},
    "frequencies x1.03": {"hz": 1.03},
    "damping x1.5": {"zeta": 1.5},
}


#: What the sensors' mounting turns by against the beam (``sensor_ratio``; no
#: source fixes it): all modes 0.8 or 1.2 of the beam's rotation, and the
#: second mode (2.1 Hz, the largest lever arm) one the sensors do not see turn.
#: A factor per mode where a tuple is given.
SENSOR_RATIO_ERRORS = {
    "sensor ratio x0.8": {"sensor_ratio": 0.8},
    "sensor ratio x1.2": {"sensor_ratio": 1.2},
    "mode 2 unseen": {"sensor_ratio": (1.0, 0.0, 1.0)},
}


def scaled_modes(modes, change: dict) -> tuple:
    """``modes`` with each field of ``change`` scaled by its factor (one for
    every mode, or a tuple of one per mode).

    Parameters
    ----------
    modes : tuple of StructuralMode
        The structure.
    change : dict
        ``{StructuralMode field: factor or tuple of factors}``.
    """
    import dataclasses
    out = []
    for i, m in enumerate(modes):
        scaled = {}
        for k, f in change.items():
            if isinstance(f, tuple) and len(f) != len(modes):
                raise ValueError(f"errors: {k} has {len(f)} factors for {len(modes)} modes")
            scaled[k] = (f[i] if isinstance(f, tuple) else f) * getattr(m, k)
        out.append(dataclasses.replace(m, **scaled))
    return tuple(out)


def model_error_study(wind_mps: float = 10.0, duration: float = 300.0, settle: float = 60.0,
                      seed: int = 0, errors=None) -> list:
    """Rows ``{"model_error", "readout", "rms_mdeg", "peak_mdeg", "within_ka",
    "within_ka_source"}``:
    the filters designed on the assumed structure, scored on a truth whose
    modes differ by each of ``errors`` (default :data:`MODEL_ERRORS`).

    Parameters
    ----------
    wind_mps : float
        m/s.
    duration, settle : float
        s.
    seed : int
        The noise's seed.
    errors : dict, optional
        ``{label: {StructuralMode field: factor}}``, a factor a number or a
        tuple of one per mode (default :data:`MODEL_ERRORS`;
        :data:`SENSOR_RATIO_ERRORS` the sensors' mounting).
    """
    import dataclasses
    loop, rows = gree_loop(), []
    nominal = AntennaDisturbance(wind_mps=wind_mps)
    for label, change in (errors or MODEL_ERRORS).items():
        truth = dataclasses.replace(nominal, modes=scaled_modes(nominal.modes, change))
        for r in score(truth, duration, settle, seed, loop, design=nominal,
                       readouts=[k for k, v in READOUTS.items() if len(v) > 1]).values():
            rows.append({"model_error": label, "readout": r.readout, "rms_mdeg": r.rms_mdeg,
                         "peak_mdeg": r.peak_mdeg, "within_ka": r.within_ka,
                         "within_ka_source": r.within_ka_source})
    return rows


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple:
    """The Wilson score interval ``(lo, hi)`` of a share ``successes / n``
    (95 % at the default ``z``).

    Parameters
    ----------
    successes, n : int
        The count and the trials (``n > 0``).
    z : float
        The normal quantile.
    """
    if n <= 0:
        raise ValueError(f"n: must be > 0 (got {n})")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def seed_spread(d: AntennaDisturbance | None = None, seeds=range(10), duration: float = 300.0,
                settle: float = 60.0, readouts=None) -> dict:
    """``{readout: {"rms_mdeg": [...], "median_rms_mdeg", "worst_rms_mdeg",
    "worst_peak_mdeg", "within_ka": (share, lo, hi), "within_ka_source":
    (share, lo, hi)}}``: each readout scored over ``seeds`` (one wind and
    structure draw each), the share of seeds within each Ka criterion with
    its 95 % Wilson interval.

    Parameters
    ----------
    d : AntennaDisturbance, optional
        Structure and wind (default 10 m/s, modes 1x).
    seeds : iterable of int
        The draws.
    duration, settle : float
        Each run's, s.
    readouts : list of str, optional
        Default all.
    """
    d = d or AntennaDisturbance()
    loop, runs = gree_loop(), {}
    seeds = list(seeds)
    if not seeds:
        raise ValueError("seeds: needs at least one")
    for seed in seeds:
        for name, r in score(d, duration, settle, seed, loop, readouts=readouts).items():
            runs.setdefault(name, []).append(r)
    out = {}
    for name, rs in runs.items():
        n = len(rs)
        strict = sum(r.within_ka for r in rs)
        source = sum(r.within_ka_source for r in rs)
        rms = [r.rms_mdeg for r in rs]
        out[name] = {"rms_mdeg": rms, "median_rms_mdeg": float(np.median(rms)),
                     "worst_rms_mdeg": max(rms), "worst_peak_mdeg": max(r.peak_mdeg for r in rs),
                     "within_ka": (strict / n, *wilson_interval(strict, n)),
                     "within_ka_source": (source / n, *wilson_interval(source, n))}
    return out
