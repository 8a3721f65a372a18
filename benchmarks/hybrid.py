"""The model as built (hybrid friction), side by side: ``python benchmarks/hybrid.py``.

Issue 12's figures, measured in this one process and written to
``benchmarks/hybrid.json``:

- ``paper`` as built, ``--duration`` (default 10) simulated seconds, the fast
  path (the compiled loop beside the Python reversal memory) at the default
  settings and at ``accuracy`` 1e-5, and the plain Python blocks;
- the hybrid case at matched accuracy (``--matched-duration``, default 2 s):
  ours against the same equations flat in numpy under ``solve_ivp`` with a
  terminal event at each reversal and a restart (:func:`bench.run_scipy_hybrid`),
  each at the fastest of its tolerances within 1e-3 mdeg of a tight reference;
- ``realistic`` 1 s under a 60 s wall budget, and ``physical`` (which stops
  on its saturated, chattering drive).

python-control has no events, so it has no hybrid row.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
_spec = importlib.util.spec_from_file_location("bench", os.path.join(HERE, "bench.py"))
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def _row(name, v):
    keep = {k: x for k, x in v.items() if k not in ("t", "error")}
    keep["real_time_factor"] = v["simulated_s"] / v["wall_s"] if v["wall_s"] else None
    print(f"{name:<46} wall {v['wall_s']:8.2f} s  simulated {v['simulated_s']:8.4f} s  "
          f"RTF {keep['real_time_factor']:7.3f}  {v['status']}"
          + (f"  [{v['setting']}]" if v.get("setting") else ""))
    return {"case": name, **keep}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--matched-duration", type=float, default=2.0)
    ap.add_argument("--out", default=os.path.join(HERE, "hybrid.json"))
    a = ap.parse_args(argv)
    rows = []
    for label, fast, acc in (("paper as built, fast path (default settings)", True, None),
                             ("paper as built, fast path, accuracy 1e-5", True, 1e-5),
                             ("paper as built, plain path (default settings)", False, None)):
        sc = bench.paper_hybrid(a.duration)
        if acc:
            sc.settings.accuracy = acc
        rows.append(_row(label, bench.run_ours(sc, fast)))
    T = a.matched_duration
    t_eval = np.arange(0.0, T + 1e-12, 1e-3)
    for name, v in bench.hybrid_rows(T, t_eval).items():
        rows.append(_row(name, v))
    for name, duration, wall in (("realistic", 1.0, 60.0), ("physical", 0.5, 60.0)):
        sc = bench.scenario(name)
        sc.settings.duration, sc.settings.max_wall_seconds = duration, wall
        rows.append(_row(f"{name} as built", bench.run_ours(sc, True)))
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump({"rows": rows}, f, indent=2)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
