"""A long run's memory and wall time: ``python benchmarks/long_run.py [--scenario NAME] [--duration S]``.

Runs a scenario (default ``realistic``; as built, fast path, its default
settings and log period) for ``S`` simulated seconds (default 600), writes its
outputs to a temporary folder and prints the peak resident memory of the
process (``ru_maxrss``) and the wall time (run, and run plus writing), into
``benchmarks/long_run.json`` under the scenario's name. Memory lives here,
never in a test.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from gree_drake.simulation.outputs import write_outputs  # noqa: E402
from gree_drake.simulation.scenarios import run_scenario, scenario  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="realistic")
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "long_run.json"))
    a = ap.parse_args(argv)
    sc = scenario(a.scenario)
    sc.settings.duration = a.duration
    sc.settings.max_wall_seconds = 36000.0
    t0 = time.perf_counter()
    r = run_scenario(sc)
    run_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        written = write_outputs(r, tmp, sc)
    total_s = time.perf_counter() - t0
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    row = {"scenario": a.scenario, "duration_s": a.duration,
           "integrator": sc.settings.integrator, "max_step_s": sc.settings.max_step,
           "log_period_s": sc.settings.log_period, "rows_logged": len(r.t),
           "run_wall_s": run_s, "run_and_write_wall_s": total_s,
           "real_time_factor": a.duration / run_s, "peak_rss_MB": peak_mb,
           "files": [os.path.basename(p) for p in written],
           "friction_reversals": r.summary["friction_reversals"],
           "readout_error_rms_mdeg": r.summary["readout_error_rms_mdeg"]}
    print(json.dumps(row, indent=2))
    data = {}
    if os.path.exists(a.out):
        with open(a.out, encoding="utf-8") as f:
            data = json.load(f)
        if "scenario" not in data and "duration_s" in data:   # the old one-row layout
            data = {}
    data[a.scenario] = row
    sys.path.insert(0, os.path.dirname(__file__))
    from gree_drake.files import write_json
    write_json(a.out, data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
