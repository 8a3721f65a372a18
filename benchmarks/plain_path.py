"""The plain Python blocks' cost, this tree against an earlier commit, side by side.

``python benchmarks/plain_path.py [--baseline REV] [--repeats N] [--out FILE]``
checks ``REV`` (default ``HEAD``) out into a temporary git worktree and runs the
same cases on both trees in alternating child processes (the same machine, the
same minute), with ``settings.fast_path = False``: every block is its Python
``LeafSystem``. It reports each case's wall time and wall time per derivative
evaluation (the hot path's cost) and the ratio of baseline to this tree, and
writes them to ``FILE`` (default ``benchmarks/plain_path.json``). Timing lives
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
    ("physical with Dahl friction, 5 ms", "physical", "dahl", 0.005),
)

# The child runs in either tree: the scenario API moved in the layout change.
CHILD = r"""
import json, sys, time
try:
    from gree_drake.simulation.scenarios import run_scenario, scenario
except ImportError:
    from gree_drake.scenarios import scenario
    from gree_drake.simulate import run_scenario
name, friction, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
sc = scenario(name)
sc.model.friction = friction
sc.settings.duration = duration
sc.settings.fast_path = False
sc.settings.max_wall_seconds = 600.0
t0 = time.perf_counter()
try:
    s = run_scenario(sc).summary
except Exception as e:                      # a stopped run still counts its work
    s = getattr(getattr(e, "result", None), "summary", None)
    if s is None:
        raise
wall = time.perf_counter() - t0
print(json.dumps({"wall_s": wall, "simulated_s": s["simulated_s"],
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
    wall = statistics.median(r["wall_s"] for r in runs)
    evals = runs[0]["derivative_evaluations"]
    return {"wall_s": wall, "derivative_evaluations": evals,
            "simulated_s": runs[0]["simulated_s"],
            "us_per_evaluation": 1e6 * wall / max(evals, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="HEAD", help="git revision to compare with")
    ap.add_argument("--repeats", type=int, default=3)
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
            for case in CASES:
                runs = {"baseline": [], "this tree": []}
                for _ in range(a.repeats):            # alternate, side by side
                    runs["baseline"].append(_run(base, case))
                    runs["this tree"].append(_run(ROOT, case))
                b, n = _summary(runs["baseline"]), _summary(runs["this tree"])
                rows.append({"case": case[0], "baseline": b, "this_tree": n,
                             "speedup": b["wall_s"] / n["wall_s"]})
                print(f"{case[0]}: baseline {b['wall_s']:.2f} s "
                      f"({b['us_per_evaluation']:.0f} us/eval), this tree "
                      f"{n['wall_s']:.2f} s ({n['us_per_evaluation']:.0f} us/eval): "
                      f"{rows[-1]['speedup']:.2f}x")
        finally:
            subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", base],
                           capture_output=True)
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump({"baseline": rev, "repeats": a.repeats, "rows": rows}, f, indent=2)
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
