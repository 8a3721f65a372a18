"""A run's figure (the report's Fig. 13 style): what ``SimulationResult.plot`` draws."""
from __future__ import annotations

from ..figures import panels
from ..units import RAD_TO_MDEG


def response_figure(result, axes=None):
    """The disturbance above (the elevation's motion, mrad, and the base
    vibration, m/s^2), the elevation error theta1 (mdeg) below.

    Parameters
    ----------
    result : SimulationResult
        The run.
    axes : sequence of two Axes, optional
        Where to draw; by default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax1, ax2) = panels(2, axes, figsize=(9, 6), sharex=True)
    t = result.t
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
                  + ("" if s.get("status", "ok") == "ok" else f" - run {s.get('status')}"))
    ax2.grid(True, alpha=0.3)
    return fig
