"""What a run writes and prints: summary.json, the time series, config.yaml, the table."""
from __future__ import annotations

import csv
import os

import numpy as np

from ..files import atomic_write, write_json
from .settings import LOGGED, SimulationResult

NPZ_ROWS = 200_000
"""Runs logging more rows than this write ``timeseries.npz`` instead of CSV."""


def write_outputs(result: SimulationResult, out_dir: str, scenario=None) -> list:
    """``summary.json``, ``timeseries.csv`` (``.npz`` past :data:`NPZ_ROWS`
    rows) and, with a scenario, ``config.yaml`` into ``out_dir``, each
    atomically (:func:`gree_drake.files.atomic_write`), the summary last;
    returns the paths. The response figure is ``result.plot()``.

    Parameters
    ----------
    result : SimulationResult
        The run.
    out_dir : str
        The folder (made if missing).
    scenario : Scenario, optional
        Its scenario, written as ``config.yaml``.
    """
    os.makedirs(out_dir, exist_ok=True)
    cols = {"time_s": result.t, "eps_rad": result.eps}
    cols.update({col: result.signals[port] for port, col in LOGGED})
    written = []
    if len(result.t) > NPZ_ROWS:
        written.append(os.path.join(out_dir, "timeseries.npz"))
        with atomic_write(written[-1], "wb") as f:
            np.savez_compressed(f, **cols)
    else:
        written.append(os.path.join(out_dir, "timeseries.csv"))
        with atomic_write(written[-1], newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(list(cols))
            for k in range(len(result.t)):
                w.writerow([repr(float(c[k])) for c in cols.values()])
    if scenario is not None:
        written.append(os.path.join(out_dir, "config.yaml"))
        with atomic_write(written[-1], encoding="utf-8") as f:
            f.write(scenario.to_yaml())
    # the summary last: it never claims a time series that was not written
    written.insert(0, os.path.join(out_dir, "summary.json"))
    write_json(written[0], result.summary)
    return written


#: Every file ``python -m gree_drake.simulate --out DIR`` writes into DIR.
OUTPUTS = ("summary.json", "timeseries.csv", "timeseries.npz", "config.yaml", "response.png")


def remove_stale(out_dir: str, written) -> list:
    """Remove the :data:`OUTPUTS` in ``out_dir`` that this run did not write
    (an earlier run's other time-series format, its config): the folder then
    holds one run's outputs. Other files are left alone. Returns the paths
    removed.

    Parameters
    ----------
    out_dir : str
        The folder.
    written : list of str
        The paths this run wrote.
    """
    mine = {os.path.basename(p) for p in written}
    removed = []
    for name in OUTPUTS:
        path = os.path.join(out_dir, name)
        if name not in mine and os.path.isfile(path):
            os.unlink(path)
            removed.append(path)
    return removed


def _drive_limit(summary: dict) -> str:
    """What bounds the drive: its limit, or that the model has none."""
    limit = summary.get("params", {}).get("motor", {}).get("voltage_limit")
    if limit is None or limit == float("inf"):
        return " (no drive limit: the report's model has none)"
    return f" (limit +/-{limit:g} V)"


def summary_table(summary: dict) -> str:
    """The run's summary as an aligned text table, with its assumptions.

    Parameters
    ----------
    summary : dict
        A run's summary (``SimulationResult.summary``).
    """
    rows = [("scenario", summary.get("scenario", "")),
            ("model", ", ".join(f"{k}={v}" for k, v in summary["model"].items())),
            ("controller", summary["controller"]),
            ("simulated", f"{summary['simulated_s']:.4g} of {summary['duration_s']:g} s"
                          f" ({summary['status']})"),
            ("peak error", f"{summary['peak_error_mdeg']:.4g} mdeg"),
            ("rms error", f"{summary['rms_error_mdeg']:.4g} mdeg"),
            ("readout error", f"peak {summary['readout_error_peak_mdeg']:.4g}, rms "
                              f"{summary['readout_error_rms_mdeg']:.4g} mdeg"),
            ("peak motor voltage", f"{summary['peak_motor_voltage_V']:.4g} V"
                                   + _drive_limit(summary)),
            ("peak motor current", f"{summary['peak_motor_current_A']:.4g} A"),
            ("friction reversals", str(summary["friction_reversals"])),
            ("integrator", f"{summary['integrator']}, accuracy {summary['accuracy']}, "
                           f"{summary['integrator_steps']} steps"),
            ("wall time", f"{summary['wall_time_s']:.3g} s"
                          + (f" ({summary['real_time_factor']:.3g}x real time)"
                             if summary["real_time_factor"] else ""))]
    w = max(len(k) for k, _ in rows)
    out = "\n".join(f"{k:<{w}}  {v}" for k, v in rows)
    if summary.get("assumptions"):
        out += "\nrests on:\n" + "\n".join(f"  - {a}" for a in summary["assumptions"])
    return out
