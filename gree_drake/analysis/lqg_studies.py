"""Studies of the sampled LQG: the trade-off over its weights, the sample rate, the
accelerometer's lever arm (with a weight search), and its robustness over the parts'
tolerances."""
from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from ..controllers.lqg import SampledLqg
from ..params import GreeParams, resolve_params
from ..validation import POSITIVE, check_value
from .lqg_design import LqgWeights, design_lqg, design_plants
from .sampled_loop import (evaluate_margins, figures_of_merit, sampled_loop,
                           vibration_readout_rms)


# ------------------------------------------------------------------ studies
#: The design weights swept for the trade-off (README): the estimator's torque
#: noise (N^2 m^2/s) and the regulator's cost of drive (rad^2/V^2).
TRADEOFF_TORQUE_NOISE = (1e-3, 1e-2, 0.1, 1.0)
TRADEOFF_RHO = (1e-7, 1e-5, 1e-4)


def tradeoff(params: GreeParams | None = None, torque_noise=TRADEOFF_TORQUE_NOISE,
             rho=TRADEOFF_RHO, base: LqgWeights | None = None) -> list:
    """:func:`~gree_drake.analysis.sampled_loop.figures_of_merit` over the grid of design weights: ``[(weights, figures)]``.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    torque_noise : sequence of float
        Values of ``LqgWeights.torque_noise``.
    rho : sequence of float
        Values of ``LqgWeights.rho``.
    base : LqgWeights, optional
        The weights not varied (default the design point).
    """
    stuck, sliding = design_plants(params)
    base = base or LqgWeights()
    rows = []
    for tn in torque_noise:
        for r in rho:
            w = dataclasses.replace(base, torque_noise=tn, rho=r)
            rows.append((w, figures_of_merit(design_lqg(params, w, plant=sliding), stuck, sliding)))
    return rows


def sample_rate_study(params: GreeParams | None = None,
                      rates_hz=(500.0, 1000.0, 2000.0, 5000.0),
                      base: LqgWeights | None = None) -> list:
    """:func:`~gree_drake.analysis.sampled_loop.figures_of_merit` of the design point at each sample rate.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    rates_hz : sequence of float
        Controller rates, Hz.
    base : LqgWeights, optional
        The weights not varied (default the design point).
    """
    stuck, sliding = design_plants(params)
    base = base or LqgWeights()
    return [(f, figures_of_merit(design_lqg(params, dataclasses.replace(base, sample_hz=f),
                                    plant=sliding), stuck, sliding)) for f in rates_hz]


#: Accelerometer distances from the rotor axis, ``l1 + k1`` (m), for
#: :func:`lever_arm_study`: the design point's 15 mm down to nearly on the axis.
LEVER_ARMS_M = (15e-3, 5e-3, 1e-3, 1e-4)


#: The weights :func:`best_margins` searches (90 designs): the estimator's
#: torque noise, the regulator's cost of drive and the vibration density.
WEIGHT_GRID = {"torque_noise": (1e-4, 1e-3, 1e-2, 0.1, 1.0),
               "rho": (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3),
               "vibration_density": (2e-4, 2e-3, 2e-2)}


def best_margins(params: GreeParams | None = None, grid=None,
                 base: LqgWeights | None = None, plants=None) -> dict:
    """The weights of ``grid`` (default :data:`WEIGHT_GRID`, each key a field
    of :class:`LqgWeights` and its values) whose design has the most margin,
    ``min(PM / 45 deg, GM / 10 dB)`` (the design targets) over both bearing
    regimes: ``{"weights", "pm_deg", "gm_db", "designs", "stable"}`` (the
    number tried and how many were stable), ``weights`` None if none was.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    grid : dict, optional
        ``{LqgWeights field: values}`` (default :data:`WEIGHT_GRID`).
    base : LqgWeights, optional
        The weights not varied (default the design point).
    plants : (PlantModel, PlantModel), optional
        The stuck and sliding plants (default from ``params``).
    """
    grid = WEIGHT_GRID if grid is None else grid
    stuck, sliding = plants or design_plants(params)
    base = base or LqgWeights()
    best = {"weights": None, "pm_deg": -math.inf, "gm_db": -math.inf, "designs": 0,
            "stable": 0}
    score = -math.inf
    for values in itertools.product(*grid.values()):
        w = dataclasses.replace(base, **dict(zip(grid, values)))
        e = evaluate_margins(design_lqg(params, w, plant=sliding), stuck, sliding)
        best["designs"] += 1
        if not e["stable"]:
            continue
        best["stable"] += 1
        s = min(e["pm_deg"] / 45.0, e["gm_db"] / 10.0)
        if s > score:
            score = s
            best.update(weights=w, pm_deg=e["pm_deg"], gm_db=e["gm_db"])
    return best


def lever_arm_study(params: GreeParams | None = None, arms_m=LEVER_ARMS_M,
                    base: LqgWeights | None = None, psd=None, search=None) -> list:
    """:func:`~gree_drake.analysis.sampled_loop.figures_of_merit` with the accelerometer at each distance ``l1 + k1``
    from the rotor axis (``k1`` moved, the rotor as it is), the LQG
    redesigned for each with the design point's weights; with ``psd`` (a
    base vibration's one-sided PSD, :func:`vibration_readout_rms`) also the
    readout's rms under it, ``vibration_readout_rad_rms``; with ``search`` (a
    weight grid, :func:`best_margins`) also the best margins any of its
    weights reach there, ``best``. ``[(arm_m, figures)]``.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    arms_m : sequence of float
        Accelerometer distances ``l1 + k1`` from the rotor axis, m.
    base : LqgWeights, optional
        The weights not varied (default the design point).
    psd : callable, optional
        A base vibration's one-sided PSD, (m/s^2)^2/Hz.
    search : dict, optional
        A weight grid searched for each distance (:func:`best_margins`).
    """
    p0 = resolve_params(params)
    out = []
    for arm in arms_m:
        p = p0.with_sensor_lever_arm(arm)
        stuck, sliding = design_plants(p)
        design = design_lqg(p, base, plant=sliding)
        e = figures_of_merit(design, stuck, sliding)
        if psd is not None and e.get("stuck_stable"):
            e["vibration_readout_rad_rms"] = vibration_readout_rms(
                sampled_loop(design, plant=stuck), psd)
        if search is not None:
            e["best"] = best_margins(p, search, base, plants=(stuck, sliding))
        out.append((arm, e))
    return out


#: Table 1-2 parameters varied by :func:`robustness`: ``(group, name)``.
TOLERANCED = (("mass", "I1"), ("mass", "I2"), ("mass", "m1"), ("mass", "m2"),
              ("mass", "l1"), ("mass", "l2"), ("mass", "k1"), ("mass", "l0"),
              ("motor", "k_tau"), ("motor", "L"), ("motor", "R"), ("motor", "k_v"),
              ("accelerometer", "SF"), ("accelerometer", "f_break_hz"),
              ("friction", "Tc"), ("friction", "tau_c"))


def robustness(design: SampledLqg, params: GreeParams | None = None, draws: int = 40,
               spread: float = 0.10, seed: int = 0) -> list:
    """``design`` (its beliefs unchanged) on ``draws`` plants whose every
    :data:`TOLERANCED` parameter is drawn uniformly within ``+/- spread``
    of ``params``; in both bearing regimes. Returns one dict a draw: the
    factors drawn, ``stable``, and the least PM / GM / disk margin.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    draws : int
        How many plants.
    spread : float
        Relative half-width of the uniform draws.
    seed : int
        Random seed.
    """
    check_value("draws", draws, POSITIVE)
    p0 = resolve_params(params)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(int(draws)):
        factors = 1.0 + spread * rng.uniform(-1.0, 1.0, len(TOLERANCED))
        p = p0.copy()
        for (group, name), f in zip(TOLERANCED, factors):
            setattr(getattr(p, group), name, getattr(getattr(p, group), name) * f)
        row = {"factors": dict(zip([n for _, n in TOLERANCED], factors))}
        e = evaluate_margins(design, *design_plants(p))
        row.update(e)
        out.append(row)
    return out


#: The mount angles (rad) of :func:`mount_side_study`: above, in front of and
#: below the elevation axis with the dish at the horizon.
MOUNT_SIDES = ((math.pi / 2, "above"), (0.0, "in front"), (-math.pi / 2, "below"))


def mount_side_study(params: GreeParams | None = None, sides=MOUNT_SIDES,
                     weights: LqgWeights | None = None, psd=None) -> list:
    """The LQG redesigned with the GREE on each side of the elevation axis
    (``params.mass.l0`` from it, ``mass.mount_angle`` as ``sides``): rows
    ``{"mount_angle", "side", "blind_hz", "slowest_hz", "slowest_tau_s",
    "pm_deg", "gm_db", "vibration_readout_rad_rms"}``. ``blind_hz`` is
    ``sqrt(g / (L + r)) / 2 pi``, where the sensor reads nothing of the
    elevation (``L`` its lever arm, ``r`` the mount's horizontal travel at the
    design's elevation 0); ``slowest`` the least damped closed-loop mode's
    frequency and time constant (stuck bearing); the vibration's readout rms
    under ``psd`` (default None: not computed).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    sides : sequence of (float, str)
        Mount angles (rad) and their names.
    weights : LqgWeights, optional
        The design point's by default.
    psd : callable, optional
        The vibration's one-sided PSD, (m/s^2)^2/Hz.
    """
    from ..geometry import horizontal_travel
    p0 = resolve_params(params)
    rows = []
    for angle, side in sides:
        p = p0.with_changes(mass={"mount_angle": float(angle)})
        stuck, sliding = design_plants(p)
        design = design_lqg(p, weights, plant=sliding)
        loop = sampled_loop(design, plant=stuck)
        z = np.linalg.eigvals(loop.A)
        k = int(np.argmax(np.abs(z)))
        arm = p.sensor_lever_arm + horizontal_travel(p.mass.l0, angle, 0.0)
        m = evaluate_margins(design, stuck, sliding)
        rows.append({"mount_angle": float(angle), "side": side,
                     "blind_hz": math.sqrt(p.g / arm) / (2 * math.pi) if arm > 0 else math.inf,
                     "slowest_hz": abs(float(np.angle(z[k]))) / (2 * math.pi * loop.dt),
                     "slowest_tau_s": -loop.dt / math.log(abs(z[k])),
                     "pm_deg": m["pm_deg"], "gm_db": m["gm_db"],
                     "vibration_readout_rad_rms": (None if psd is None else
                                                   vibration_readout_rms(loop, psd))})
    return rows
