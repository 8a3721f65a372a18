"""How accurate each scenario's integration settings are: ``python benchmarks/accuracy.py``.

For each scenario, the readout error and the elevation error (their rms and
peak, and their histories) of runs at several integrators and accuracies,
against a tight reference: the plain path (the Python blocks, hybrid
friction with witness events) under ``runge_kutta3`` at ``REFERENCE``'s
accuracy. A setting passes where every figure is within 1 % or 1e-3 mdeg of
the reference's (whichever is looser), and, for ``paper``, the elevation-error
history within 1e-3 mdeg. The defaults (:mod:`gree_drake.simulation.scenarios`;
for ``defaults``, ``SimulationSettings.for_model``) are the cheapest settings
that pass; a setting the package refuses before running (a fixed step
unstable for the model) is recorded with the refusal. Writes
``benchmarks/accuracy.json`` (``--scenario``: only those entries are replaced).
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from gree_drake.blocks.sources import ElevationInput
from gree_drake.controllers.factory import default_controller
from gree_drake.diagram.options import ModelOptions
from gree_drake.simulation.scenarios import (ControllerConfig, Scenario, TrackConfig,
                                             VibrationConfig, run_scenario, scenario)
from gree_drake.files import write_json
from gree_drake.units import RAD_TO_MDEG

HERE = os.path.dirname(os.path.abspath(__file__))

#: (scenario, simulated s, reference accuracy). ``defaults`` is what
#: ``simulate()`` runs given nothing: the full model, the lead PID, 45 deg
#: with 1e-4 rad of 20 Hz jitter, no vibration.
REFERENCE = {"paper": (2.0, 1e-10), "realistic": (0.5, 1e-7), "defaults": (1.0, 1e-10)}

#: Settings tried (``settings`` fields), the first of each the scenario's default.
CANDIDATES = {
    "paper": [dict(integrator="bogacki_shampine3", accuracy=1e-5, max_step=1e-3),
              dict(integrator="runge_kutta3", fixed_step=True, max_step=5e-4),
              dict(integrator="runge_kutta3", accuracy=1e-7, max_step=1e-3),
              dict(integrator="runge_kutta3", accuracy=1e-5, max_step=1e-3),
              dict(integrator="runge_kutta3", fixed_step=True, max_step=2.5e-4),
              dict(integrator="runge_kutta2", max_step=5e-4),
              dict(integrator="runge_kutta2", max_step=2.5e-4),
              dict(integrator="runge_kutta5", fixed_step=True, max_step=1e-3)],
    "realistic": [dict(integrator="runge_kutta2", max_step=5e-4, sensor_substeps=1),
                  dict(integrator="runge_kutta3", accuracy=1e-4, max_step=1e-3),
                  dict(integrator="runge_kutta2", max_step=1.25e-4),
                  dict(integrator="runge_kutta2", max_step=2.5e-4, sensor_substeps=2),
                  dict(integrator="runge_kutta3", fixed_step=True, max_step=5e-4,
                       sensor_substeps=1),
                  dict(integrator="explicit_euler", max_step=5e-4, sensor_substeps=1)],
    "defaults": [dict(integrator="radau3", accuracy=1e-4, max_step=1e-3),
                 dict(integrator="radau3", accuracy=1e-3, max_step=1e-3),
                 dict(integrator="implicit_euler", accuracy=1e-4, max_step=1e-3),
                 dict(integrator="runge_kutta3", accuracy=1e-7, max_step=1e-3),
                 dict(integrator="runge_kutta3", accuracy=1e-5, max_step=1e-3),
                 dict(integrator="bogacki_shampine3", accuracy=1e-5, max_step=1e-3),
                 dict(integrator="runge_kutta3", fixed_step=True, max_step=3e-5)],
}


def defaults_case() -> Scenario:
    """``simulate()``'s own defaults as a scenario."""
    return Scenario(name="defaults", model=ModelOptions(),
                    controller=ControllerConfig(default_controller("full")),
                    track=TrackConfig(jitter_amplitude=ElevationInput().jitter_amplitude),
                    vibration=VibrationConfig(kind="none"))


def label(setting: dict) -> str:
    """A setting in words: scheme, accuracy or fixed step, sensor sampling."""
    fixed = setting.get("fixed_step") or "accuracy" not in setting
    text = setting["integrator"] + (f" fixed {setting['max_step']:g} s" if fixed
                                    else f" {setting['accuracy']:g}")
    if setting.get("sensor_substeps"):
        text += f", sensor sampled x{setting['sensor_substeps']}"
    return text


FIGURES = ("readout_error_rms_mdeg", "readout_error_peak_mdeg", "rms_error_mdeg",
           "peak_error_mdeg")


def run(name, duration, fast=True, **setting):
    sc = defaults_case() if name == "defaults" else scenario(name)
    st = sc.settings
    st.duration, st.execution, st.max_wall_seconds = duration, "monolithic" if fast else "python", 3600.0
    st.fixed_step, st.sensor_substeps = False, 0
    for k, v in setting.items():
        setattr(st, k, v)
    sc.validate()
    t0 = time.perf_counter()
    r = run_scenario(sc)
    r.summary["bench_wall_s"] = time.perf_counter() - t0
    return r


def compare(r, ref) -> dict:
    out = {"wall_s": r.summary["bench_wall_s"], "steps": r.summary["integrator_steps"],
           "reversals": r.summary["friction_reversals"]}
    ok = True
    for k in FIGURES:
        a, b = r.summary[k], ref.summary[k]
        out[k] = a
        ok &= abs(a - b) <= max(0.01 * abs(b), 1e-3)
    for port, key in (("elevation_error", "error_history_gap_mdeg"),):
        out[key] = float(np.max(np.abs(r.signals[port] - ref.signals[port]))) * RAD_TO_MDEG
    out["readout_history_gap_mdeg"] = float(np.max(np.abs(
        (r.signals["readout"] - r.eps) - (ref.signals["readout"] - ref.eps)))) * RAD_TO_MDEG
    out["figures_within"] = bool(ok)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(HERE, "accuracy.json"))
    ap.add_argument("--scenario", choices=list(REFERENCE), action="append")
    a = ap.parse_args(argv)
    results = {}
    for name in a.scenario or list(REFERENCE):
        duration, tight = REFERENCE[name]
        ref = run(name, duration, fast=False, integrator="runge_kutta3", accuracy=tight,
                  max_step=1e-3)
        rows = {"reference": {"setting": f"plain path, runge_kutta3 {tight:g}",
                              "wall_s": ref.summary["bench_wall_s"],
                              **{k: ref.summary[k] for k in FIGURES},
                              "reversals": ref.summary["friction_reversals"]}}
        print(name, rows["reference"], flush=True)
        for k, setting in enumerate(CANDIDATES[name]):
            try:
                row = compare(run(name, duration, **setting), ref)
            except ValueError as e:                 # refused before it runs
                rows[label(setting)] = {"refused": str(e), "passes": False, "default": k == 0}
                print(f"  {label(setting):<44} refused: {e}", flush=True)
                continue
            row["passes"] = row["figures_within"] and (
                name != "paper" or row["error_history_gap_mdeg"] <= 1e-3)
            row["default"] = k == 0
            rows[label(setting)] = row
            print(f"  {label(setting):<44} wall {row['wall_s']:7.3f} s  steps "
                  f"{row['steps']:7d}  error gap {row['error_history_gap_mdeg']:.2e}  "
                  f"readout gap {row['readout_history_gap_mdeg']:.2e} mdeg  "
                  f"passes {row['passes']}", flush=True)
        results[name] = {"duration_s": duration, "rows": rows}
    if a.scenario and os.path.exists(a.out):        # the other scenarios' rows kept
        with open(a.out) as f:
            results = {**json.load(f), **results}
    write_json(a.out, results, indent=1)


if __name__ == "__main__":
    main()
