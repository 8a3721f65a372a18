"""The plain Python blocks' cost, this tree against an earlier commit, side by side.

``python benchmarks/plain_path.py [--baseline REV] [--repeats N] [--out FILE]``
checks ``REV`` (default ``HEAD``) out into a temporary git worktree and runs the
same cases on both trees in alternating child processes (the same machine, the
same minute), with ``settings.execution = "python"``: every block is its Python
``LeafSystem``. It reports, for each case, one evaluation of the diagram's
derivatives at random states with its inputs fixed (the blocks' own cost), and
a whole run (the simulator's cost on top: events, monitor, loggers, the
time-varying sources), each in process CPU time, the fastest of the repeats
(the least disturbed by the rest of a shared machine); every run's wall time;
and the ratios of baseline to this tree. It writes them to ``FILE`` (default ``benchmarks/plain_path.json``). Timing lives
here, never in a test.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

#: (label, scenario, friction, duration s): each run on the plain path.
CASES = (
    ("paper as built (hybrid friction), 1 s", "paper", "hybrid", 1.0),
    ("paper with Dahl friction, 1 s", "paper", "dahl", 1.0),
    ("physical with Dahl friction, 1 ms", "physical", "dahl", 0.001),
)

# The child runs in either tree: the scenario API moved in the layout change.
CHILD = r"""
import json, sys, time
from dataclasses import asdict
import numpy as np
try:
    from gree_drake.simulation.scenarios import run_scenario, scenario
    from gree_drake.controllers.factory import make_controller
    from gree_drake.diagram.build import build_gree_diagram
    design = lambda sc, p: sc.controller.design(p)
except ImportError:
    from gree_drake.scenarios import scenario
    from gree_drake.simulate import make_controller, run_scenario, scenario_controller_design as design
    from gree_drake.diagram import build_gree_diagram
name, friction, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
sc = scenario(name)
sc.model = sc.model.with_changes(friction=friction)

# One evaluation of the plain diagram's derivatives at random states (inputs
# fixed): the blocks' own cost, without the simulator's.
p = sc.params.copy()
d = build_gree_diagram(p, controller=make_controller(p, design(sc, p)), **asdict(sc.model))
ctx = d.CreateDefaultContext()
d.GetInputPort("elevation").FixValue(ctx, [0.7, 0.0])
d.GetInputPort("elevation_acceleration").FixValue(ctx, [0.0])
d.GetInputPort("base_vibration").FixValue(ctx, [0.0, 0.0])
xs = 1e-4 * np.random.default_rng(0).standard_normal((300, ctx.num_continuous_states()))
c0 = time.process_time()
for x in xs:
    ctx.SetContinuousState(x)
    d.EvalTimeDerivatives(ctx)
eval_us = 1e6 * (time.process_time() - c0) / len(xs)

sc.settings.duration = duration
sc.settings.execution = "python"
sc.settings.max_wall_seconds = 600.0
t0, c0 = time.perf_counter(), time.process_time()
try:
    s = run_scenario(sc).summary
except Exception as e:                      # a stopped run still counts its work
    s = getattr(getattr(e, "result", None), "summary", None)
    if s is None:
        raise
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
print(json.dumps({"wall_s": wall, "cpu_s": cpu, "eval_us": eval_us,
                  "simulated_s": s["simulated_s"],
                  "derivative_evaluations": s["derivative_evaluations"],
                  "steps": s["integrator_steps"]}))
"""


def _run(tree: str, case) -> dict:
    _, name, friction, duration = case
    env = dict(os.environ, PYTHONPATH=tree)
    out = subprocess.run([sys.executable, "-c", CHILD, name, friction, str(duration)],
                         env=env, capture_output=True, text=True, check=True, cwd=tree)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _summary(runs) -> dict:
    """The fastest of the runs (the least disturbed by the rest of a shared
    machine) in process CPU time, and every run's wall time."""
    cpu = min(r["cpu_s"] for r in runs)
    evals = runs[0]["derivative_evaluations"]
    return {"cpu_s": cpu, "median_wall_s": statistics.median(r["wall_s"] for r in runs),
            "derivatives_us": min(r["eval_us"] for r in runs),
            "walls_s": [r["wall_s"] for r in runs], "derivative_evaluations": evals,
            "simulated_s": runs[0]["simulated_s"],
            "us_per_evaluation": 1e6 * cpu / max(evals, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="HEAD", help="git revision to compare with")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", default="", help="run the cases whose label has this text")
    ap.add_argument("--out", default=os.path.join(HERE, "plain_path.json"))
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        base = os.path.join(tmp, "baseline")
        subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", base,
                        a.baseline], check=True, capture_output=True)
        try:
            rev = subprocess.run(["git", "-C", base, "rev-parse", "--short", "HEAD"],
                                 check=True, capture_output=True, text=True).stdout.strip()
            rows = []
            for case in [c for c in CASES if a.only in c[0]]:
                runs = {"baseline": [], "this tree": []}
                for _ in range(a.repeats):            # alternate, side by side
                    runs["baseline"].append(_run(base, case))
                    runs["this tree"].append(_run(ROOT, case))
                b, n = _summary(runs["baseline"]), _summary(runs["this tree"])
                rows.append({"case": case[0], "baseline": b, "this_tree": n,
                             "speedup": b["cpu_s"] / n["cpu_s"],
                             "derivatives_speedup": b["derivatives_us"] / n["derivatives_us"]})
                print(f"{case[0]}: run baseline {b['cpu_s']:.2f} s, this tree "
                      f"{n['cpu_s']:.2f} s ({rows[-1]['speedup']:.2f}x); derivatives "
                      f"{b['derivatives_us']:.0f} us, {n['derivatives_us']:.0f} us "
                      f"({rows[-1]['derivatives_speedup']:.2f}x)")
        finally:
            subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", base],
                           capture_output=True)
    from gree_drake.files import write_json
    write_json(a.out, {"baseline": rev, "repeats": a.repeats, "rows": rows})
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
