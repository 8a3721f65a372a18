"""How accurate each scenario's integration settings are: ``python benchmarks/accuracy.py``.

For each scenario, the readout error and the elevation error (their rms and
peak, and their histories) of runs at several integrators and accuracies,
against a tight reference: the plain path (the Python blocks, hybrid
friction with witness events) under ``runge_kutta3`` at ``REFERENCE``'s
accuracy. A setting passes where every figure is within 1 % or 1e-3 mdeg of
the reference's (whichever is looser), and, for ``paper``, the elevation-error
history within 1e-3 mdeg. The defaults (:mod:`gree_drake.simulation.scenarios`)
are the cheapest settings that pass. Writes ``benchmarks/accuracy.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from gree_drake.simulation.scenarios import run_scenario, scenario
from gree_drake.units import RAD_TO_MDEG

HERE = os.path.dirname(os.path.abspath(__file__))

#: (scenario, simulated s, reference accuracy).
REFERENCE = {"paper": (2.0, 1e-10), "realistic": (0.5, 1e-7)}

#: Settings tried: (integrator, accuracy or None, max_step s).
CANDIDATES = {
    "paper": [("runge_kutta3", 1e-7, 1e-3), ("runge_kutta3", 1e-6, 1e-3),
              ("runge_kutta3", 1e-5, 1e-3), ("bogacki_shampine3", 1e-5, 1e-3),
              ("runge_kutta2", None, 5e-4), ("runge_kutta2", None, 2.5e-4),
              ("runge_kutta2", None, 1.25e-4)],
    "realistic": [("runge_kutta3", 1e-4, 1e-3), ("runge_kutta3", 1e-3, 1e-3),
                  ("runge_kutta2", None, 1.25e-4), ("runge_kutta2", None, 1e-4),
                  ("explicit_euler", None, 1.25e-4), ("explicit_euler", None, 1e-4)],
}

FIGURES = ("readout_error_rms_mdeg", "readout_error_peak_mdeg", "rms_error_mdeg",
           "peak_error_mdeg")


def run(name, duration, integrator, accuracy, max_step, fast=True):
    sc = scenario(name)
    st = sc.settings
    st.duration, st.integrator, st.max_step, st.fast_path = duration, integrator, max_step, fast
    if accuracy is not None:
        st.accuracy = accuracy
    st.max_wall_seconds = 3600.0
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
        ref = run(name, duration, "runge_kutta3", tight, 1e-3, fast=False)
        rows = {"reference": {"setting": f"plain path, runge_kutta3 {tight:g}",
                              "wall_s": ref.summary["bench_wall_s"],
                              **{k: ref.summary[k] for k in FIGURES},
                              "reversals": ref.summary["friction_reversals"]}}
        print(name, rows["reference"], flush=True)
        for integ, acc, h in CANDIDATES[name]:
            label = f"{integ} " + (f"{acc:g}" if acc is not None else f"fixed {h:g} s")
            row = compare(run(name, duration, integ, acc, h), ref)
            row["passes"] = row["figures_within"] and (
                name != "paper" or row["error_history_gap_mdeg"] <= 1e-3)
            rows[label] = row
            print(f"  {label:<32} wall {row['wall_s']:7.3f} s  steps {row['steps']:7d}  "
                  f"error gap {row['error_history_gap_mdeg']:.2e}  readout gap "
                  f"{row['readout_history_gap_mdeg']:.2e} mdeg  passes {row['passes']}",
                  flush=True)
        results[name] = {"duration_s": duration, "rows": rows}
    write_json(a.out, results)


def write_json(path, data):
    """``data`` as JSON at ``path``, atomically (a temporary file beside it, then a rename)."""
    import tempfile
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(data, f, indent=1)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


if __name__ == "__main__":
    main()
