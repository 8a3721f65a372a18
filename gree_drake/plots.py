"""Every figure of the package (matplotlib ``Figure`` objects, no pyplot: no backend is
chosen, none is needed to save them): the design
studies, a run's response (Fig. 13 style), the noise spectrum and the drift."""
from __future__ import annotations

import math
import os

import numpy as np
from matplotlib.figure import Figure

from .analysis import studies
from .errors import budget, drift as dr, sensor_noise as sn
from .simulation import scenarios
from .units import RAD_TO_MDEG


def _subplots(*args, figsize, **kw):
    """``(Figure, axes)``: pyplot's ``subplots`` without pyplot (no backend, no global figure list)."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kw)


def _db(h):
    return 20 * np.log10(np.abs(h))


def fig11(path: str, data: dict | None = None) -> str:
    """Fig. 11 again: ``theta1/eps`` magnitude and phase, 0.001 Hz to 5 kHz.

    The report's PID on the reduced model (its Fig. 11) and on the full
    model (unstable: its curve is the formal transfer function, not a
    steady state), and the lead PID on the full model.
    """
    d = studies.fig11_data() if data is None else data
    f = d["f_hz"]
    fig, (ax1, ax2) = _subplots(2, 1, sharex=True, figsize=(8, 7))
    for key, label, style in (
            ("report_reduced", "report PID, reduced model (the report's Fig. 11)", "-"),
            ("report_full", "report PID, full model (unstable)", ":"),
            ("lead_full", "lead PID, full model", "--")):
        ax1.semilogx(f, _db(d[key]), style, label=label)
        ax2.semilogx(f, np.degrees(np.unwrap(np.angle(d[key]))), style, label=label)
    ax1.axhline(-75, color="grey", lw=0.8)
    ax1.set_ylabel("|theta1/eps|, dB")
    ax1.set_title("Error frequency response (Fig. 11), GREE on the elevation axis")
    ax1.legend(fontsize=8)
    ax1.grid(True, which="both", alpha=0.3)
    ax2.set_ylabel("phase, deg")
    ax2.set_xlabel("frequency, Hz")
    ax2.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def lever_arm(path: str, data: dict | None = None) -> str:
    """Worst error over 0.01-100 Hz against the accelerometer's lever arm."""
    d = studies.lever_arm_sweep(np.logspace(-6, -1, 21)) if data is None else data
    fig, ax = _subplots(figsize=(8, 4.5))
    L = d["lever_arm_m"]
    ax.semilogx(L, d["none"], "o-", label="physical sensor")
    ax.semilogx(L, d["lever_arm"], "s--", label="with lever-arm compensation")
    ax.axhline(-75, color="grey", lw=0.8, label="target -75 dB")
    ax.axvline(0.015, color="k", lw=0.8, ls=":", label="Table 1: l1 + k1 = 15 mm")
    return _finish(fig, ax, path, "accelerometer distance from the rotor axis L, m",
                   "worst |theta1/eps| over 0.01-100 Hz, dB",
                   "Lead PID, full model: the accelerometer's lever arm")


def mounting_offset(path: str, data: dict | None = None) -> str:
    """Error against frequency for a GREE ``l0`` from the elevation axis."""
    if data is None:
        data = studies.mounting_offset_floor([0.0, 0.01, 0.1, 1.0],
                                             studies.log_grid(0.01, 100.0, 300))
    d = data
    fig, ax = _subplots(figsize=(8, 4.5))
    for k, l0 in enumerate(d["l0_m"]):
        line, = ax.semilogx(d["f_hz"], d["response_db"][k], label=f"l0 = {l0:g} m")
        if l0 > 0:
            ax.semilogx(d["f_hz"], d["floor_db"][k], ":", color=line.get_color())
    ax.axhline(0, color="grey", lw=0.8)
    return _finish(fig, ax, path, "frequency, Hz", "|theta1/eps|, dB",
                   "Mounting offset: apparent tilt l0 w^2/g (dotted) sets the floor")


def noise_spectrum(path: str, tilt=None, fs: float = 1e4, scenario=None) -> str:
    """Fig. 4a's kind of plot: the Welch spectrum of a simulated noise-only
    run of the accelerometer (:func:`gree_drake.errors.sensor_noise.sensor_noise_run`),
    its rms over 250 Hz, and what the closed loop of ``scenario`` (default
    ``paper``) passes of it to the encoder reading (from the linearization)."""
    x = sn.sensor_noise_run() if tilt is None else tilt
    f, P = sn.welch_psd(x, fs, nperseg=2048)
    rms = sn.band_rms(f, P, 250.0)
    sc = scenarios.scenario("paper") if scenario is None else scenario
    H = budget.noise_path(sc).response(f[1:])
    D = sn.density_from_rms()
    k = RAD_TO_MDEG
    fig, ax = _subplots(figsize=(8, 4.5))
    ax.loglog(f[1:], np.sqrt(P[1:]) * k, lw=0.8,
              label=f"simulated sensor noise (Welch); {rms * k:.3f} mdeg rms over 0-250 Hz")
    ax.loglog(f[1:], D * np.abs(H) * k, "--",
              label=f"encoder reading, {sc.name} loop (linearized)")
    ax.axhline(D * k, color="grey", lw=0.8, label=f"density {D * k:.4f} mdeg/sqrt(Hz)")
    ax.axvline(250.0, color="k", ls=":", lw=0.8)
    return _finish(fig, ax, path, "frequency, Hz", "mdeg/sqrt(Hz)",
                   "Accelerometer noise spectrum (Fig. 4a's kind): 0.32 mdeg over 250 Hz")


def allan(path: str, seed: int = 0) -> str:
    """Allan deviation of the simulated bias drift (fitted to the 27-day
    figure), sampled every 60 s over 27 days, against ``q sqrt(tau/3)``."""
    d = dr.BiasDrift.fit_to_report()
    t, b = d.sample(dr.REPORT_RECORD_S, 60.0, seed=seed)
    taus = 60.0 * np.unique(np.logspace(0, math.log10(len(b) / 2.5), 30).astype(int))
    adev = dr.allan_deviation(dr.detrended(t, b), 60.0, taus)
    k = RAD_TO_MDEG
    fig, ax = _subplots(figsize=(8, 4.5))
    ax.loglog(taus / 3600, adev * k, "o-", ms=3, label=f"simulated drift (seed {seed}), detrended")
    ax.loglog(taus / 3600, d.q * np.sqrt(taus / 3) * k, "--",
              label="random walk q sqrt(tau/3)")
    return _finish(fig, ax, path, "averaging time tau, h", "Allan deviation, mdeg",
                   "Bias drift fitted to 0.8 mdeg 3-sigma over 27 days")


def response(result, path: str) -> str:
    """Fig. 13 style: the disturbance above, the elevation error (mdeg) below,
    of a :class:`gree_drake.simulation.settings.SimulationResult`."""
    t = result.t
    fig, (ax1, ax2) = _subplots(2, 1, sharex=True, figsize=(9, 6))
    if len(t):
        ax1.plot(t, (result.eps - result.eps[0]) * 1e3, lw=0.8,
                 label="elevation eps - eps(0), mrad")
        ax1b = ax1.twinx()
        ax1b.plot(t, result.signals["vibration_ax"], lw=0.6, color="C1", alpha=0.8,
                  label="vibration x (down), m/s^2")
        ax1b.plot(t, result.signals["vibration_ay"], lw=0.6, color="C2", alpha=0.8,
                  label="vibration y (horizontal), m/s^2")
        ax1b.set_ylabel("vibration, m/s^2")
        ax1b.legend(loc="upper right", fontsize=7)
        ax2.plot(t, result.signals["elevation_error"] * RAD_TO_MDEG, lw=0.8, color="k")
    s = result.summary
    ax1.set_ylabel("elevation, mrad")
    ax1.legend(loc="upper left", fontsize=7)
    ax1.set_title(f"scenario {s.get('scenario', '?')}: disturbance")
    ax2.set_ylabel("elevation error, mdeg")
    ax2.set_xlabel("time, s")
    peak = s.get("peak_error_mdeg")
    ax2.set_title("GREE elevation error" + (f" (peak {peak:.3g} mdeg)" if peak else "")
                  + ("" if s.get("status") == "ok" else f" - run {s.get('status')}"))
    ax2.grid(True, alpha=0.3)
    return _save(fig, path, dpi=100)


def lqg_tradeoff(path: str, rows=None, params=None) -> str:
    """The sampled LQG's trade-off over its design weights
    (:func:`gree_drake.analysis.sampled.tradeoff`): the readout's noise against
    its error at 1 Hz and its worst error over 0.1-20 Hz, one marker a design,
    its least phase margin (both bearing regimes) written beside it, the
    design point starred; unstable designs left out."""
    from .analysis import sampled
    rows = sampled.tradeoff(params) if rows is None else rows
    point = sampled.LqgWeights()
    fig, axes = _subplots(1, 2, figsize=(11, 4.5))
    panels = ((axes[0], lambda e: e["readout_error_db"][1], "at 1 Hz"),
              (axes[1], lambda e: e["peak_readout_error_db"], "worst over 0.1-20 Hz"))
    for ax, value, label in panels:
        for tn in sorted({w.torque_noise for w, _ in rows}):
            pts = [(e["readout_rad_rms"] * RAD_TO_MDEG, value(e),
                    min(e["stuck_pm_deg"], e["sliding_pm_deg"]),
                    (w.torque_noise, w.rho) == (point.torque_noise, point.rho))
                   for w, e in rows if w.torque_noise == tn
                   and e.get("stuck_stable") and e.get("sliding_stable")]
            if not pts:
                continue
            x, y, _, _ = zip(*pts)
            ax.semilogx(x, y, "o-", label=f"torque noise {tn:g}")
            for xi, yi, pmi, here in pts:
                if here:
                    ax.plot([xi], [yi], "k*", markersize=14, label="design point")
                ax.annotate(f"{pmi:.0f}", (xi, yi), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
        ax.set_xlabel("readout noise from the sensor, mdeg rms")
        ax.set_ylabel(f"readout error |readout/eps - 1| {label}, dB")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    rhos = sorted({w.rho for w, _ in rows})
    axes[0].set_title(f"Sampled LQG: each line rho {rhos[0]:g} .. {rhos[-1]:g}; least PM (deg)")
    return _save(fig, path)


def sweep_figure(path: str, rows, metric: str, threshold: float, sensitivity: dict) -> str:
    """A sweep's ``metric`` (mdeg) over its ``ok`` rows: histogram, CDF with
    the yield's threshold, and ``sensitivity`` (:func:`gree_drake.sweeps.results.sensitivity`:
    each varied field's rank correlation with the metric, its effect in mdeg
    beside the bar)."""
    ok = [r for r in rows if r["status"] == "ok" and r.get(metric) is not None]
    y = np.array([r[metric] for r in ok], float)
    fig, axes = _subplots(1, 3, figsize=(15, 4.2))
    if y.size:
        axes[0].hist(y, bins=max(5, min(40, y.size // 3)))
        axes[1].plot(np.sort(y), np.arange(1, y.size + 1) / y.size, drawstyle="steps-post")
    axes[1].axvline(threshold, color="k", ls="--", label=f"threshold {threshold:g} mdeg")
    axes[0].set_xlabel(f"{metric}")
    axes[0].set_ylabel("samples")
    axes[0].set_title(f"{len(ok)} ok of {len(rows)} finished")
    axes[1].set_xlabel(f"{metric}")
    axes[1].set_ylabel("fraction at or below")
    axes[1].legend(fontsize=8)
    names = [f + (" (entry)" if s["by"] == "entry" else "") + (" *" if s["within_grid"] else "")
             for f, s in sensitivity.items()]
    rho = [s["rank_correlation"] for s in sensitivity.values()]
    rho = [math.nan if r is None else r for r in rho]
    if names:
        axes[2].barh(names, np.nan_to_num(rho))
        for k, (r, s) in enumerate(zip(rho, sensitivity.values())):
            e = s["effect_mdeg"]
            text = "constant" if not np.isfinite(r) else f"{r:+.2f}, {e:+.2g} mdeg"
            axes[2].annotate(text, (0, k), xytext=(4 if not r < 0 else -4, 0),
                             textcoords="offset points", ha="left" if not r < 0 else "right",
                             va="center", fontsize=8)
    axes[2].set_xlim(-1, 1)
    axes[2].set_xlabel("rank correlation (* within each grid combination)")
    axes[2].set_title("sensitivity: correlation, and effect (upper half less lower)",
                      fontsize=10)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return _save(fig, path)


def _finish(fig, ax, path: str, xlabel: str, ylabel: str, title: str) -> str:
    """Label, legend, grid and save a one-axes figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def _save(fig, path: str, dpi: int = 110) -> str:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    return path
