"""Sweep throughput on dask.distributed (issue 15): ``python benchmarks/sweep.py [--samples N]``.

Runs N samples (default 200) of the paper scenario for 3 s each (the
synthetic vibration's seed varied), on a LocalCluster of 2 workers and then of
1, side by side in one run, and writes ``benchmarks/sweep.json``:

- ``efficiency_2``: the 2-worker sweep's wall time over (the sum of the
  samples' own simulation wall times) / 2, the issue's target <= 1.3;
- ``scaling_1_to_2``: the 1-worker wall time over the 2-worker one (target >= 1.7);
- ``same_rows``: whether both sweeps wrote the same rows (wall times aside).
"""
import argparse
import csv
import json
import os
import sys
import tempfile
import time

from gree_drake.sweeps.engine import run_sweep
from gree_drake.sweeps.spec import spec_from_mapping

HERE = os.path.dirname(os.path.abspath(__file__))


def _rows(out):
    with open(os.path.join(out, "results.csv"), newline="") as f:
        rows = sorted(csv.DictReader(f), key=lambda r: int(r["index"]))
    walls = [float(r.pop("wall_time_s")) for r in rows]
    return rows, walls


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--out", default=os.path.join(HERE, "sweep.json"))
    a = ap.parse_args(argv)
    spec = spec_from_mapping({"scenario": "paper", "samples": a.samples, "seed": 11,
                              "settings": {"duration": a.duration},
                              "vary": {"vibration.synthetic.seed": {"integers": [0, 1000]}}})
    tmp = tempfile.mkdtemp()
    wall, rows = {}, {}
    for n in (2, 1):
        out = os.path.join(tmp, f"w{n}")
        t0 = time.perf_counter()
        run_sweep(spec, out, workers=n)
        wall[n] = time.perf_counter() - t0
        rows[n] = _rows(out)
    sum_single = sum(rows[2][1])
    result = {"samples": a.samples, "duration_s": a.duration, "cores": os.cpu_count(),
              "wall_2_workers_s": wall[2], "wall_1_worker_s": wall[1],
              "sum_of_sample_walls_s": sum_single,
              "efficiency_2": wall[2] / (sum_single / 2),
              "scaling_1_to_2": wall[1] / wall[2],
              "same_rows": rows[1][0] == rows[2][0]}
    with open(a.out, "w") as f:
        json.dump(result, f, indent=2)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
