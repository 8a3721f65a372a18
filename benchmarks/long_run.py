"""A long run's memory and wall time: ``python benchmarks/long_run.py [--duration S]``.

Runs the ``paper`` scenario (as built, fast path, the default log period) for
``S`` simulated seconds (default 600) with ``settings.accuracy`` 1e-5, writes
its outputs to a temporary folder and prints the peak resident memory of the
process (``ru_maxrss``) and the wall time. Memory lives here, never in a test.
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
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--accuracy", type=float, default=1e-5)
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "long_run.json"))
    a = ap.parse_args(argv)
    sc = scenario("paper")
    sc.settings.duration, sc.settings.accuracy = a.duration, a.accuracy
    sc.settings.max_wall_seconds = 36000.0
    t0 = time.perf_counter()
    r = run_scenario(sc)
    run_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        written = write_outputs(r, tmp, sc)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    row = {"duration_s": a.duration, "accuracy": a.accuracy,
           "log_period_s": sc.settings.log_period, "rows_logged": len(r.t),
           "run_wall_s": run_s, "real_time_factor": a.duration / run_s,
           "peak_rss_MB": peak_mb, "files": [os.path.basename(p) for p in written],
           "friction_reversals": r.summary["friction_reversals"],
           "peak_error_mdeg": r.summary["peak_error_mdeg"]}
    print(json.dumps(row, indent=2))
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump(row, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
