"""Figures of the design studies (matplotlib, headless Agg backend)."""
from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import studies  # noqa: E402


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
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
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
    fig, ax = plt.subplots(figsize=(8, 4.5))
    L = d["lever_arm_m"]
    ax.semilogx(L, d["none"], "o-", label="physical sensor")
    ax.semilogx(L, d["lever_arm"], "s--", label="with lever-arm compensation")
    ax.axhline(-75, color="grey", lw=0.8, label="target -75 dB")
    ax.axvline(0.015, color="k", lw=0.8, ls=":", label="Table 1: l1 + k1 = 15 mm")
    ax.set_xlabel("accelerometer distance from the rotor axis L, m")
    ax.set_ylabel("worst |theta1/eps| over 0.01-100 Hz, dB")
    ax.set_title("Lead PID, full model: the accelerometer's lever arm")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def mounting_offset(path: str, data: dict | None = None) -> str:
    """Error against frequency for a GREE ``l0`` from the elevation axis."""
    if data is None:
        data = studies.mounting_offset_floor([0.0, 0.01, 0.1, 1.0],
                                             studies.log_grid(0.01, 100.0, 300))
    d = data
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for k, l0 in enumerate(d["l0_m"]):
        line, = ax.semilogx(d["f_hz"], d["response_db"][k], label=f"l0 = {l0:g} m")
        if l0 > 0:
            ax.semilogx(d["f_hz"], d["floor_db"][k], ":", color=line.get_color())
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("|theta1/eps|, dB")
    ax.set_title("Mounting offset: apparent tilt l0 w^2/g (dotted) sets the floor")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def _save(fig, path: str) -> str:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
