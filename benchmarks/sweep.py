"""Sweep throughput on dask.distributed (issue 15): ``python benchmarks/sweep.py [--samples N]``.

Runs N samples (default 200) of the paper scenario for 3 s each (the
synthetic vibration's seed varied), on a LocalCluster of 2 workers and then of
1, side by side in one run, and writes ``benchmarks/sweep.json``:

- ``efficiency_2``: the 2-worker sweep's wall time over (the sum of the
  samples' own simulation wall times) / 2, the issue's target <= 1.3
  (``efficiency_1`` the same for 1 worker);
- ``scaling_1_to_2``: the 1-worker wall time over the 2-worker one (target
  >= 1.7), and ``scaling_at_equal_sample_speed``, ``2 efficiency_1 /
  efficiency_2``: the same with a change in the machine's speed between the
  two runs divided out;
- ``efficiency_2_against_1_worker_samples``: the 2-worker wall over the
  1-worker run's summed sample walls / 2, the samples timed one at a time on
  the machine (the issue's "single-run wall times" read literally);
- ``same_rows``: whether both sweeps wrote the same rows (wall times aside);
- ``check_draws_ms_per_sample``: the spec's check of every draw, done before
  any cluster is asked for, per sample.
"""
import argparse
import csv
import json
import os
import sys
import tempfile
import time

from gree_drake.files import write_json
from gree_drake.sweeps.engine import run_sweep
from gree_drake.sweeps.spec import spec_from_mapping

HERE = os.path.dirname(os.path.abspath(__file__))


def _rows(out):
    with open(os.path.join(out, "results.csv"), newline="") as f:
        rows = sorted(csv.DictReader(f), key=lambda r: int(r["index"]))
    walls = [float(r.pop("wall_time_s")) for r in rows]
    return rows, walls


def measures(samples, duration, wall, rows) -> dict:
    """The figures of the two runs: ``wall[n]`` s and ``rows[n] = (rows,
    sample walls)`` for ``n`` workers. Each run's efficiency is its wall over
    its own samples' summed wall / workers; the scaling at equal sample speed
    divides out a difference in how fast the machine ran the samples in the
    two runs (a shared machine's neighbours)."""
    eff = {n: wall[n] / (sum(rows[n][1]) / n) for n in (1, 2)}
    return {"samples": samples, "duration_s": duration, "cores": os.cpu_count(),
            "wall_2_workers_s": wall[2], "wall_1_worker_s": wall[1],
            "sum_of_sample_walls_2_s": sum(rows[2][1]),
            "sum_of_sample_walls_1_s": sum(rows[1][1]),
            "efficiency_2": eff[2], "efficiency_1": eff[1],
            "efficiency_2_against_1_worker_samples": wall[2] / (sum(rows[1][1]) / 2),
            "scaling_1_to_2": wall[1] / wall[2],
            "scaling_at_equal_sample_speed": 2 * eff[1] / eff[2],
            "same_rows": rows[1][0] == rows[2][0]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--out", default=os.path.join(HERE, "sweep.json"))
    a = ap.parse_args(argv)
    spec = spec_from_mapping({"scenario": "paper", "samples": a.samples, "seed": 11,
                              "settings": {"duration": a.duration},
                              "vary": {"vibration.synthetic.seed": {"integers": [0, 1000]}}})
    t0 = time.perf_counter()
    spec.check_draws()                  # what run_sweep does first, before any cluster
    check_s = time.perf_counter() - t0
    tmp = tempfile.mkdtemp()
    wall, rows = {}, {}
    for n in (2, 1):
        out = os.path.join(tmp, f"w{n}")
        t0 = time.perf_counter()
        run_sweep(spec, out, workers=n)
        wall[n] = time.perf_counter() - t0
        rows[n] = _rows(out)
    result = measures(a.samples, a.duration, wall, rows)
    result["check_draws_ms_per_sample"] = 1e3 * check_s / a.samples
    write_json(a.out, result)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
