"""Real-time factors of the built-in scenarios on the fast path: ``python benchmarks/speed.py``.

Each row: a scenario run through :func:`gree_drake.simulation.scenarios.run_scenario`
for ``--duration`` simulated seconds (default 10), start-up included, the best
of ``--repeats`` runs (a shared machine's runs vary by tens of per cent), at
its default settings and at others for comparison; writes
``benchmarks/speed.json``. Wall times are of this machine and this run; the
ratios carry over.
"""
from __future__ import annotations

import argparse
import os
import platform
import time

from gree_drake.simulation.scenarios import run_scenario, scenario

HERE = os.path.dirname(os.path.abspath(__file__))

#: (scenario, label, settings changes).
ROWS = [
    ("paper", "default (bogacki_shampine3 1e-5)", {}),
    ("paper", "runge_kutta3 fixed 5e-4 s",
     dict(integrator="runge_kutta3", fixed_step=True, max_step=5e-4)),
    ("paper", "runge_kutta3 1e-7 (error-controlled)",
     dict(integrator="runge_kutta3", fixed_step=False, accuracy=1e-7, max_step=1e-3)),
    ("realistic", "default (runge_kutta2 fixed 5e-4 s, sensor sampled)", {}),
    ("realistic", "runge_kutta2 fixed 1.25e-4 s, sensor integrated",
     dict(integrator="runge_kutta2", max_step=1.25e-4, sensor_substeps=0)),
    ("realistic", "runge_kutta3 1e-4 (error-controlled, sensor integrated)",
     dict(integrator="runge_kutta3", accuracy=1e-4, max_step=1e-3, sensor_substeps=0)),
]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(HERE, "speed.json"))
    a = ap.parse_args(argv)
    rows = []
    for name, label, changes in ROWS:
        wall = float("inf")
        for _ in range(a.repeats if "1e-4" not in label else 1):   # the best of the repeats
            sc = scenario(name)
            sc.settings.duration = a.duration
            sc.settings.max_wall_seconds = 3600.0
            for k, v in changes.items():
                setattr(sc.settings, k, v)
            sc.validate()
            t0 = time.perf_counter()
            r = run_scenario(sc)
            wall = min(wall, time.perf_counter() - t0)
        s = r.summary
        row = {"scenario": name, "setting": label, "simulated_s": s["simulated_s"],
               "wall_s": wall, "real_time_factor": s["simulated_s"] / wall,
               "steps": s["integrator_steps"], "derivative_evaluations":
               s["derivative_evaluations"], "reversals": s["friction_reversals"],
               "readout_error_rms_mdeg": s["readout_error_rms_mdeg"],
               "friction_form": s["friction_form"]}
        rows.append(row)
        print(f"{name:<10} {label:<30} wall {wall:7.2f} s  RTF {row['real_time_factor']:6.2f}  "
              f"steps {row['steps']}", flush=True)
    from gree_drake.files import write_json
    write_json(a.out, {"machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
                       f"{os.cpu_count()} cores", "rows": rows})


if __name__ == "__main__":
    import sys
    sys.path.insert(0, HERE)
    main()
