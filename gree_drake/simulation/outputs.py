"""What a run writes and prints: summary.json, the time series, config.yaml, the table."""
from __future__ import annotations

import csv
import os

import numpy as np

from ..requirements import DSN_POINTING_MDEG
from ..files import atomic_write, published, write_json
from .settings import LOGGED, SimulationResult

#: The applied vibration's signals and their time-series columns (m/s^2).
VIBRATION_COLUMNS = (("vibration_ax", "vibration_ax_m_s2"), ("vibration_ay", "vibration_ay_m_s2"))

NPZ_ROWS = 200_000
"""Runs logging more rows than this write ``timeseries.npz`` instead of CSV."""


def write_outputs(result: SimulationResult, out_dir: str, scenario=None,
                  figure: bool = False) -> list:
    """``summary.json``, ``timeseries.csv`` (``.npz`` past :data:`NPZ_ROWS`
    rows), with a scenario ``config.yaml``, and with ``figure``
    ``response.png`` (``result.plot()``) into ``out_dir``, published together
    (:func:`gree_drake.files.published`): each is staged, then the earlier
    run's :data:`OUTPUTS` are removed, the summary first, and the new ones
    renamed in, the summary last. Returns the paths written.

    Parameters
    ----------
    result : SimulationResult
        The run.
    out_dir : str
        The folder (made if missing).
    scenario : Scenario, optional
        Its scenario, written as ``config.yaml``.
    figure : bool
        Also draw and write ``response.png``.
    """
    from ..figures import save
    cols = {"time_s": result.t, "elevation_rad": result.eps}
    cols.update({col: result.signals[port] for port, col in LOGGED})
    cols.update({col: result.signals[name] for name, col in VIBRATION_COLUMNS
                 if name in result.signals})
    names = []
    with published(out_dir, "summary.json", OUTPUTS) as stage:
        if len(result.t) > NPZ_ROWS:
            names.append("timeseries.npz")
            with atomic_write(stage(names[-1]), "wb") as f:
                np.savez_compressed(f, **cols)
        else:
            names.append("timeseries.csv")
            with atomic_write(stage(names[-1]), newline="", encoding="utf-8") as f:
                w = csv.writer(f)
                w.writerow(list(cols))
                for k in range(len(result.t)):
                    w.writerow([repr(float(c[k])) for c in cols.values()])
        if scenario is not None:
            names.append("config.yaml")
            with atomic_write(stage(names[-1]), encoding="utf-8") as f:
                f.write(scenario.to_yaml())
        if figure:
            names.append("response.png")
            save(result.plot(), stage(names[-1]), dpi=100, close=True)
        names.insert(0, "summary.json")
        write_json(stage(names[0]), result.summary)
    return [os.path.join(out_dir, n) for n in names]


#: Every file ``python -m gree_drake.simulate --out DIR`` writes into DIR.
OUTPUTS = ("summary.json", "timeseries.csv", "timeseries.npz", "config.yaml", "response.png")


def present_outputs(out_dir: str) -> list:
    """The paths of the :data:`OUTPUTS` in ``out_dir`` now (what a run
    there replaces or removes).

    Parameters
    ----------
    out_dir : str
        The folder.
    """
    return [os.path.join(out_dir, n) for n in OUTPUTS
            if os.path.isfile(os.path.join(out_dir, n))]


def _drive_limit(summary: dict) -> str:
    """What bounds the drive: its limit, or that the model has none."""
    limit = summary.get("params", {}).get("motor", {}).get("voltage_limit")
    if limit is None or limit == float("inf"):
        return " (no drive limit: the report's model has none)"
    return f" (limit +/-{limit:g} V)"


def _figure(value, unit: str = "") -> str:
    """A figure of the table, ``none`` where the run logged none."""
    return "none" if value is None else f"{value:.4g}" + (f" {unit}" if unit else "")


def against_requirements(rms_mdeg) -> str:
    """The readout's 3-sigma error (three times its rms, mdeg) against the
    DSN's pointing requirements by band
    (:data:`gree_drake.requirements.DSN_POINTING_MDEG`, 3 sigma).

    Parameters
    ----------
    rms_mdeg : float or None
        The readout error's rms, mdeg.
    """
    if rms_mdeg is None:
        return "none"
    three = 3.0 * rms_mdeg

    within = [b for b, v in DSN_POINTING_MDEG.items() if three <= v]
    parts = [f"{word} " + ", ".join(f"{b} {DSN_POINTING_MDEG[b]:g}" for b in names)
             for word, names in (("within", within),
                                 ("over", [b for b in DSN_POINTING_MDEG if b not in within]))
             if names]
    return f"3 x readout rms = {three:.4g} mdeg: {'; '.join(parts)} mdeg (3 sigma)"


def summary_table(summary: dict) -> str:
    """The run's summary as an aligned text table, with its assumptions.

    Parameters
    ----------
    summary : dict
        A run's summary (``SimulationResult.summary``).
    """
    f = _figure
    dahl = str(summary.get("friction_form")).startswith("dahl")
    model = ", ".join(f"{k}={v}" + (" (run as its continuous Dahl form, Eq. 8)"
                                     if k == "friction" and v == "hybrid" and dahl else "")
                      for k, v in summary["model"].items())
    step = (f"accuracy {summary['accuracy']:g}" if summary.get("error_controlled")
            else f"fixed step {summary['max_step_s']:g} s")
    rows = [("scenario", summary.get("scenario", "")),
            ("model", model),
            ("controller", summary["controller"]),
            ("simulated", f"{summary['simulated_s']:.4g} of {summary['duration_s']:g} s"
                          f" ({summary['status']})"),
            ("peak error", f(summary["peak_error_mdeg"], "mdeg")),
            ("rms error", f(summary["rms_error_mdeg"], "mdeg")),
            ("readout error", f"peak {f(summary['readout_error_peak_mdeg'])}, rms "
                              + f(summary["readout_error_rms_mdeg"], "mdeg")),
            ("DSN pointing", against_requirements(summary["readout_error_rms_mdeg"])),
            ("peak motor voltage", f(summary["peak_motor_voltage_V"], "V")
                                   + _drive_limit(summary)),
            ("peak motor current", f(summary["peak_motor_current_A"], "A")),
            ("friction reversals", str(summary["friction_reversals"])),
            ("integrator", f"{summary['integrator']}, {step}, "
                           f"{summary['integrator_steps']} steps"),
            ("wall time", f"{summary['wall_time_s']:.3g} s"
                          + (f" ({summary['real_time_factor']:.3g}x real time)"
                             if summary["real_time_factor"] else ""))]
    w = max(len(k) for k, _ in rows)
    out = "\n".join(f"{k:<{w}}  {v}" for k, v in rows)
    if summary.get("assumptions"):
        out += "\nrests on:\n" + "\n".join(f"  - {a}" for a in summary["assumptions"])
    return out
