"""The design studies' figures: Fig. 11 again, the lever arm, the mounting
offset, the noise spectrum, the drift's Allan deviation and the sampled LQG's
trade-off. Each computes its data unless given it, and returns a matplotlib
``Figure`` (:func:`gree_drake.figures.new_figure`: pyplot's where the program
uses pyplot, no backend chosen, inline in Jupyter);
one-panel figures take ``ax=``. Save with :func:`gree_drake.figures.save`
(atomic) or ``fig.savefig``. A run's figure is ``SimulationResult.plot``, a
frequency response's ``FrequencyResponse.plot``, a sweep's ``SweepResults.plot``."""
from __future__ import annotations

import math

import numpy as np

from .analysis import pid_studies as studies
from .error_budget import terms, drift as dr, sensor_noise as sn
from .figures import panels, subplots as _subplots
from .geometry import REPORT_MOUNT_ANGLE, mount_position
from .simulation import scenarios
from .units import RAD_TO_MDEG


def _db(h):
    return 20 * np.log10(np.abs(h))


def fig11(data: dict | None = None, axes=None):
    """Fig. 11 again: ``theta1/eps`` magnitude and phase, 0.001 Hz to 5 kHz.

    The report's PID on the reduced model (its Fig. 11) and on the full
    model (unstable: its curve is the formal transfer function, not a
    steady state), and the lead PID on the full model.

    Parameters
    ----------
    data : dict, optional
        From :func:`gree_drake.analysis.pid_studies.fig11_data` (computed if not given).
    axes : sequence of two Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    d = studies.fig11_data() if data is None else data
    f = d["f_hz"]
    fig, (ax1, ax2) = panels(2, axes, sharex=True, figsize=(8, 7))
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
    return fig


def lever_arm(data: dict | None = None, ax=None):
    """Worst error over 0.01-100 Hz against the accelerometer's lever arm.

    Parameters
    ----------
    data : dict, optional
        From :func:`gree_drake.analysis.pid_studies.lever_arm_sweep`.
    ax : Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    d = studies.lever_arm_sweep(np.logspace(-6, -1, 21)) if data is None else data
    fig, ax = _subplots(ax=ax)
    L = d["lever_arm_m"]
    ax.semilogx(L, d["none"], "o-", label="physical sensor")
    ax.semilogx(L, d["lever_arm"], "s--", label="with lever-arm compensation")
    ax.axhline(-75, color="grey", lw=0.8, label="target -75 dB")
    ax.axvline(0.015, color="k", lw=0.8, ls=":", label="Table 1: l1 + k1 = 15 mm")
    return _finish(fig, ax, "accelerometer distance from the rotor axis L, m",
                   "worst |theta1/eps| over 0.01-100 Hz, dB",
                   "Lead PID, full model: the accelerometer's lever arm")


def mounting_offset(data: dict | None = None, ax=None):
    """Error against frequency for a GREE ``l0`` from the elevation axis.

    Parameters
    ----------
    data : dict, optional
        From :func:`gree_drake.analysis.pid_studies.mounting_offset_floor`.
    ax : Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if data is None:
        data = studies.mounting_offset_floor([0.0, 0.01, 0.1, 1.0],
                                             studies.log_grid(0.01, 100.0, 300))
    d = data
    fig, ax = _subplots(ax=ax)
    for k, l0 in enumerate(d["l0_m"]):
        line, = ax.semilogx(d["f_hz"], d["response_db"][k], label=f"l0 = {l0:g} m")
        if l0 > 0:
            ax.semilogx(d["f_hz"], d["floor_db"][k], ":", color=line.get_color())
    ax.axhline(0, color="grey", lw=0.8)
    return _finish(fig, ax, "frequency, Hz", "|theta1/eps|, dB",
                   "Mounting offset: apparent tilt l0 w^2/g (dotted) sets the floor")


#: The mounts the geometry figure draws: label, ``mount_angle`` (rad).
GEOMETRY_MOUNTS = (("-90 deg (the report's): below the axis at the horizon",
                    REPORT_MOUNT_ANGLE),
                   ("0 deg: in front of it", 0.0), ("+90 deg: above it", math.pi / 2),
                   ("180 deg: behind it", math.pi))


def mount_geometry(elevation_deg: float = 30.0, radius: float = 1.0, ax=None):
    """Where the GREE sits: the reflector at ``elevation_deg``, its boresight,
    the elevation axis and mount points at ``radius`` from it for the mount
    angles of :data:`GEOMETRY_MOUNTS`, from :func:`gree_drake.geometry.mount_position`.

    Drawn with gravity (report ``+x``) down the page and the report's ``+y``
    to the right, so the page is the plane the elevation turns in.

    Parameters
    ----------
    elevation_deg : float
        The dish's elevation, deg.
    radius : float
        ``l0``, m.
    ax : Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    eps = math.radians(elevation_deg)
    fig, ax = _subplots(ax=ax, figsize=(6.5, 6))

    def page(x, y):                       # report (x down, y) -> page (right, up)
        return np.asarray(y), -np.asarray(x)
    # the dish: a parabola about the boresight, its vertex 0.4 radius in front
    u = np.linspace(-1.6, 1.6, 60) * radius
    along = 0.4 * radius + u ** 2 / (4 * 1.2 * radius)
    bx, by = -math.sin(eps), math.cos(eps)          # boresight, report axes
    nx, ny = math.cos(eps), math.sin(eps)           # across it, below at the horizon
    ax.plot(*page(along * bx + u * nx, along * by + u * ny), color="0.4", lw=3,
            label="reflector")
    ax.annotate("", xy=page(2.2 * radius * bx, 2.2 * radius * by), xytext=(0, 0),
                arrowprops=dict(arrowstyle="->", color="k"))
    ax.text(*page(2.3 * radius * bx, 2.3 * radius * by), "boresight", fontsize=9)
    ax.plot(0, 0, "ko", ms=8, label="elevation axis")
    for label, angle in GEOMETRY_MOUNTS:
        x, y = mount_position(radius, angle, eps)
        line, = ax.plot(*page([0.0, x], [0.0, y]), "--", lw=1)
        ax.plot(*page(x, y), "s", ms=9, color=line.get_color(), label=f"GREE {label}")
    ax.annotate("", xy=(1.9 * radius, -1.6 * radius), xytext=(1.9 * radius, -0.9 * radius),
                arrowprops=dict(arrowstyle="->", color="tab:blue"))
    ax.text(1.95 * radius, -1.3 * radius, "g (+x)", color="tab:blue", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(-2.5 * radius, 2.6 * radius)
    ax.set_ylim(-2.0 * radius, 2.6 * radius)
    return _finish(fig, ax, "report y (horizontal), m", "-x (up), m",
                   f"Mount angle from the boresight; elevation {elevation_deg:g} deg, "
                   f"l0 = {radius:g} m")


def noise_spectrum(tilt=None, fs: float = 1e4, scenario=None, ax=None):
    """Fig. 4a's kind of plot: the Welch spectrum of a simulated noise-only
    run of the accelerometer (:func:`gree_drake.error_budget.sensor_noise.sensor_noise_run`),
    its rms over 250 Hz, and what the closed loop of ``scenario`` (default
    ``paper``) passes of it to the encoder reading (from the linearization).

    Parameters
    ----------
    tilt : ndarray, optional
        A noise-only sensed tilt, rad (default a simulated run).
    fs : float
        Its sample rate, Hz.
    scenario : Scenario, optional
        The loop whose noise path is drawn (default ``paper``).
    ax : Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    x = sn.sensor_noise_run() if tilt is None else tilt
    f, P = sn.welch_psd(x, fs, nperseg=2048)
    rms = sn.band_rms(f, P, 250.0)
    sc = scenarios.scenario("paper") if scenario is None else scenario
    H = terms.noise_path(sc).response(f[1:])
    D = sn.density_from_rms()
    k = RAD_TO_MDEG
    fig, ax = _subplots(ax=ax)
    ax.loglog(f[1:], np.sqrt(P[1:]) * k, lw=0.8,
              label=f"simulated sensor noise (Welch); {rms * k:.3f} mdeg rms over 0-250 Hz")
    ax.loglog(f[1:], D * np.abs(H) * k, "--",
              label=f"encoder reading, {sc.name} loop (linearized)")
    ax.axhline(D * k, color="grey", lw=0.8, label=f"density {D * k:.4f} mdeg/sqrt(Hz)")
    ax.axvline(250.0, color="k", ls=":", lw=0.8)
    return _finish(fig, ax, "frequency, Hz", "mdeg/sqrt(Hz)",
                   "Accelerometer noise spectrum (Fig. 4a's kind): 0.32 mdeg over 250 Hz")


def allan(seed: int = 0, ax=None):
    """Allan deviation of the simulated bias drift (fitted to the 27-day
    figure), sampled every 60 s over 27 days, against ``q sqrt(tau/3)``.

    Parameters
    ----------
    seed : int
        The drift's random seed.
    ax : Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.figure.Figure
    """
    d = dr.BiasDrift.fit_to_report()
    t, b = d.sample(dr.REPORT_RECORD_S, 60.0, seed=seed)
    taus = 60.0 * np.unique(np.logspace(0, math.log10(len(b) / 2.5), 30).astype(int))
    adev = dr.allan_deviation(dr.detrended(t, b), 60.0, taus)
    k = RAD_TO_MDEG
    fig, ax = _subplots(ax=ax)
    ax.loglog(taus / 3600, adev * k, "o-", ms=3, label=f"simulated drift (seed {seed}), detrended")
    ax.loglog(taus / 3600, d.q * np.sqrt(taus / 3) * k, "--",
              label="random walk q sqrt(tau/3)")
    return _finish(fig, ax, "averaging time tau, h", "Allan deviation, mdeg",
                   "Bias drift fitted to 0.8 mdeg 3-sigma over 27 days")


def lqg_tradeoff(rows=None, params=None, axes=None):
    """The sampled LQG's trade-off over its design weights
    (:func:`gree_drake.analysis.lqg_studies.tradeoff`): the readout's noise against
    its error at 1 Hz and its worst error over 0.1-20 Hz, one marker a design,
    its least phase margin (both bearing regimes) written beside it, the
    design point starred; unstable designs left out.

    Parameters
    ----------
    rows : list, optional
        From :func:`gree_drake.analysis.lqg_studies.tradeoff` (computed if not given).
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    axes : sequence of two Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .analysis.lqg_design import LqgWeights
    from .analysis.lqg_studies import tradeoff
    rows = tradeoff(params) if rows is None else rows
    point = LqgWeights()
    if axes is None:
        fig, axes = _subplots(1, 2, figsize=(11, 4.5))
    else:
        fig, axes = panels(2, axes, figsize=None)
    columns = ((axes[0], lambda e: e["readout_error_db"][1], "at 1 Hz"),
              (axes[1], lambda e: e["peak_readout_error_db"], "worst over 0.1-20 Hz"))
    for ax, value, label in columns:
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
    return fig


def _finish(fig, ax, xlabel: str, ylabel: str, title: str):
    """Label, legend and grid a one-axes figure; returns the figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return fig
