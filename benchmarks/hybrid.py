"""The model as built (hybrid friction), side by side: ``python benchmarks/hybrid.py``.

Issue 12's figures, measured in this one process and written to
``benchmarks/hybrid.json``:

- ``paper`` as built, ``--duration`` (default 10) simulated seconds, the fast
  path (the loop in C++, the hybrid friction as its continuous form) at the
  default settings and at ``runge_kutta3`` 1e-5, and the plain Python blocks;
- the hybrid case at matched accuracy (``--matched-duration``, default 2 s):
  ours against the same equations flat in numpy under ``solve_ivp`` with a
  terminal event at each reversal and a restart (:func:`bench.run_scipy_hybrid`),
  each at the fastest of its tolerances within 1e-3 mdeg of a tight reference;
- ``realistic`` 1 s under a 60 s wall budget, and ``physical`` (which stops
  on its saturated, chattering drive).

python-control has no events, so it has no hybrid row.

``--paper-only`` re-measures the three ``paper`` rows and the limit and keeps
the rest. The physical limit (``--limit-only`` measures just this and adds it to the
JSON): one evaluation of the compiled loop's right-hand side (the fast path's
core ``SymbolicVectorSystem``'s derivatives at random states), times the
derivative evaluations the paper run needed, against that run's wall time.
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

from gree_drake.files import write_json  # noqa: E402


def _row(name, v):
    keep = {k: x for k, x in v.items() if k not in ("t", "error")}
    keep["real_time_factor"] = v["simulated_s"] / v["wall_s"] if v["wall_s"] else None
    print(f"{name:<46} wall {v['wall_s']:8.2f} s  simulated {v['simulated_s']:8.4f} s  "
          f"RTF {keep['real_time_factor']:7.3f}  {v['status']}"
          + (f"  [{v['setting']}]" if v.get("setting") else ""))
    return {"case": name, **keep}


def rhs_limit(run_row: dict, n: int = 3000) -> dict:
    """The compiled right-hand side's cost and what the run's evaluations
    would take at that cost alone: the fast path's core
    (the state-holding system of :func:`gree_drake.diagram.flat.flat_plant` of the paper scenario's loop
    in its continuous form) evaluated at random states, inputs fixed."""
    import time
    from gree_drake.diagram.build import build_gree_diagram
    from gree_drake.diagram.flat import flat_plant
    sc = bench.paper_hybrid(1.0)
    p = sc.params.copy()
    p.friction.material_factor = 1.0
    d = build_gree_diagram(p, sc.controller.design(p), sc.model.with_changes(friction="dahl"))
    core = flat_plant(d, "paper").GetSubsystemByName("dynamics")
    ctx = core.CreateDefaultContext()
    core.get_input_port().FixValue(ctx, np.full(core.get_input_port().size(), 0.1))
    xs = 1e-3 * np.random.default_rng(0).standard_normal((n, ctx.num_continuous_states()))
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for x in xs:
            ctx.SetContinuousState(x)
            core.EvalTimeDerivatives(ctx)
        best = min(best, (time.perf_counter() - t0) / n)
    evals = run_row["derivative_evaluations"]
    return {"rhs_us": 1e6 * best, "run": run_row["case"], "derivative_evaluations": evals,
            "rhs_only_wall_s": best * evals, "run_wall_s": run_row["wall_s"],
            "ours_over_limit": run_row["wall_s"] / (best * evals)}


def _paper_rows(duration) -> list:
    """``paper`` as built: the fast path at its default settings and at
    ``runge_kutta3`` 1e-5, and the plain path at its default settings."""
    rows = []
    for label, fast, acc in (("paper as built, fast path (default settings)", True, None),
                             ("paper as built, fast path, runge_kutta3 1e-5", True, 1e-5),
                             ("paper as built, plain path (default settings)", False, None)):
        sc = bench.paper_hybrid(duration, default_settings=acc is None)
        if acc:
            sc.settings.integrator, sc.settings.fixed_step = "runge_kutta3", False
            sc.settings.accuracy, sc.settings.max_step = acc, 1e-3
        rows.append(_row(label, bench.run_ours(sc, fast)))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--matched-duration", type=float, default=2.0)
    ap.add_argument("--out", default=os.path.join(HERE, "hybrid.json"))
    ap.add_argument("--limit-only", action="store_true")
    ap.add_argument("--paper-only", action="store_true",
                    help="re-measure only the three paper rows and the limit, keeping the rest")
    a = ap.parse_args(argv)
    if a.limit_only:
        with open(a.out, encoding="utf-8") as f:
            data = json.load(f)
        data["limit"] = [rhs_limit(r) for r in data["rows"][:2]]
        write_json(a.out, data)
        print(json.dumps(data["limit"], indent=2))
        return 0
    rows = _paper_rows(a.duration)
    if a.paper_only:
        with open(a.out, encoding="utf-8") as f:
            data = json.load(f)
        data["rows"][:3] = rows
        data["limit"] = [rhs_limit(r) for r in rows[:2]]
        write_json(a.out, data)
        print(f"wrote {a.out}")
        return 0
    for T in (a.matched_duration, a.duration):     # the hybrid case over 2 s and 10 s
        t_eval = np.arange(0.0, T + 1e-12, 1e-3)
        for name, v in bench.hybrid_rows(T, t_eval).items():
            rows.append(_row(f"{name}, {T:g} s", v))
    for name, duration, wall in (("realistic", 1.0, 60.0), ("physical", 0.5, 60.0)):
        sc = bench.scenario(name)
        sc.settings.duration, sc.settings.max_wall_seconds = duration, wall
        rows.append(_row(f"{name} as built", bench.run_ours(sc, True)))
    write_json(a.out, {"rows": rows, "limit": [rhs_limit(r) for r in rows[:2]]})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

