"""Where the linearized GREE stands in for the GREE as built: both read the
same acceleration record of the disturbance model, and their readout errors
are compared.

The pointing study and the fused readouts use the GREE's sampled loop
linearized at its friction observer's post-reversal slope (:mod:`gree_drake.pointing.truth`).
:func:`linear_vs_nonlinear` plays the horizontal acceleration the structure
puts at the GREE (one seed, the elevation held on a sidereal track, no
jitter) into the ``realistic`` scenario's GREE as built (full model, physical
sensor, hybrid friction, sampled LQG, :func:`gree_drake.simulation.scenarios.run_scenario`)
and into the linear loop, and returns both readout errors' rms.
"""
from __future__ import annotations

import math
import os
import tempfile

import numpy as np

from ..analysis.sampled_loop import LOOP_INPUTS
from ..validation import check_value
from .fusion import fused_readout
from .truth import discrete_structure, plant, sqrt_psd
from .sensors import gree_loop
from .structure import AntennaDisturbance


def acceleration_record(d: AntennaDisturbance, duration: float, h: float, seed: int = 0):
    """``(t, a)``: the horizontal acceleration at the GREE (m/s^2) every ``h``
    s over ``duration`` s, the structure started in its stationary state.

    Parameters
    ----------
    d : AntennaDisturbance
        Structure and wind.
    duration, h : float
        s.
    seed : int
        The noise's seed.
    """
    Phi, L, m, P = discrete_structure(d, h)
    rng = np.random.default_rng(seed)
    x = sqrt_psd(P) @ rng.standard_normal(P.shape[0])
    n = int(round(duration / h)) + 1
    row, a = m.output_row("acceleration"), np.empty(n)
    for k in range(n):
        a[k] = row @ x
        x = Phi @ x + L @ rng.standard_normal(L.shape[1])
    return np.arange(n) * h, a


def linear_vs_nonlinear(d: AntennaDisturbance | None = None, duration: float = 20.0,
                        settle: float = 5.0, seed: int = 0, readouts=("gree_encoder", "all")
                        ) -> dict:
    """The readout error's rms (mdeg) after ``settle`` s of the GREE as built
    and of its linearized loop under one acceleration record of ``d``:
    ``{"nonlinear_rms_mdeg", "linear_rms_mdeg", "ratio", "difference_rms_mdeg",
    "acceleration_rms"}``: the difference is the two readouts' at the
    controller's samples, what the fused readouts would see of the GREE's
    nonlinearity.

    Parameters
    ----------
    d : AntennaDisturbance, optional
        Structure and wind (default 10 m/s, modes 1x).
    duration, settle : float
        s.
    seed : int
        The record's seed.
    readouts : sequence of str
        Fused readouts whose added error from the difference is reported
        (``added_<name>_rms_mdeg``: the filter's response to the difference on
        its GREE input, by linearity what the GREE's nonlinearity adds to its
        error).
    """
    from ..simulation.scenarios import run_scenario, scenario
    from ..simulation.vibration import VibrationRecord, write_vibration_csv
    check_value("duration", duration, "positive")
    d = d or AntennaDisturbance()
    loop = gree_loop()
    t, a = acceleration_record(d, duration + 0.01, loop.dt, seed)
    # the linear loop: the acceleration held over each sample, the elevation still
    F, e = loop.A, loop.B[:, LOOP_INPUTS.index("vib_y")]
    s, out = np.zeros(F.shape[0]), np.empty(len(t))
    for k in range(len(t)):
        out[k] = loop.readout[0] @ s
        s = F @ s + e * a[k]
    keep = t >= settle
    lin = math.degrees(math.sqrt(np.mean(out[keep] ** 2))) * 1e3
    sc = scenario("realistic")
    sc.track.jitter_amplitude = 0.0
    sc.settings.duration = duration
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "vibration.csv")
        write_vibration_csv(VibrationRecord(t, np.zeros_like(a), a, source="array"), path)
        sc.vibration.kind, sc.vibration.file = "file", path
        sc.vibration.fade_in_time = 0.0
        r = run_scenario(sc)
    err = r.signals["readout"] - r.eps
    keep = r.t >= settle
    nl = math.degrees(math.sqrt(np.mean(err[keep] ** 2))) * 1e3
    # the two at the controller's samples (the log's times that are samples)
    k = np.rint(r.t[keep] / loop.dt).astype(int)
    on = np.abs(r.t[keep] - k * loop.dt) < 1e-9
    diff = err[keep][on] - out[k[on]]
    res = {"nonlinear_rms_mdeg": nl, "linear_rms_mdeg": lin, "ratio": nl / lin,
           "difference_rms_mdeg": math.degrees(math.sqrt(np.mean(diff ** 2))) * 1e3,
           "acceleration_rms": float(np.sqrt(np.mean(a ** 2)))}
    p = plant(d, loop)
    for name in readouts:
        f = fused_readout(p, name)
        y = np.zeros((len(f.sensors), len(diff)))
        y[f.sensors.index("gree")] = diff
        x, added = np.zeros(f.A.shape[0]), np.empty(len(diff))
        for j in range(len(diff)):
            added[j] = (f.C @ x + f.D @ y[:, j])[0]
            x = f.A @ x + f.B @ y[:, j]
        tail = added[len(added) // 4:]              # past the filter's own start-up
        res[f"added_{name}_rms_mdeg"] = math.degrees(math.sqrt(np.mean(tail ** 2))) * 1e3
    return res
