"""``python -m gree_drake.sweep SPEC.yaml --out DIR``: Monte-Carlo and parameter sweeps of a scenario on dask.distributed.

The spec (:mod:`gree_drake.sweeps.spec`): a base scenario and its overrides,
``samples``, ``seed``, ``vary`` (dotted fields to distributions or grids),
``design`` (``nominal``: the controller designed on the nominal parts, the
default; ``drawn``: on each sample's own), ``threshold_mdeg`` and ``metric``.
Outputs in ``--out``: ``results.csv`` (a row per sample, written as each
finishes), ``results.parquet``, ``summary.json`` (counts by status,
percentiles, the yield against ``threshold_mdeg`` with its 95 % interval, the
spec and versions), ``sweep.png`` and ``spec.json`` (the spec the rows belong to). ``--resume`` runs only the samples
missing from ``results.csv``; ``--only I`` prints sample I's scenario, runs
it here, without a cluster, and writes its outputs to ``DIR/sample_I/`` as
``python -m gree_drake.simulate`` does (summary, time series, response
figure, config.yaml: the sample as a scenario to ``--config``). Exit codes: 0 done (failed samples are rows), 2
bad input (the spec, the folder, a scheduler that does not answer), 130
interrupted (the finished rows kept).
"""
from __future__ import annotations

if __name__ == "__main__":          # Ctrl-C while the command starts: one line, exit 130
    from .startup import guard_startup
    guard_startup()

import argparse
import os
import sys

from .cli import HELP_EXIT_CODES_ROWS, exit_code, progress_line, readable_file, run_command, writable_dir

# Drake, dask and matplotlib load once the command line is read (--help stays quick).


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m gree_drake.sweep",
                                 description=__doc__.splitlines()[0].split(": ", 1)[1]
                                 + " " + HELP_EXIT_CODES_ROWS)
    ap.add_argument("spec", metavar="SPEC.yaml", help="the sweep's description")
    ap.add_argument("--out", default="sweep_out", metavar="DIR",
                    help="output folder (default ./sweep_out)")
    ap.add_argument("--workers", type=int, metavar="N",
                    help="local worker processes (default: the machine's cores)")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="an existing dask scheduler, tcp://host:port (default: a local "
                         "cluster of --workers processes)")
    ap.add_argument("--resume", action="store_true",
                    help="run only the samples missing from DIR/results.csv; the same "
                         "spec with more samples extends the sweep (default: off)")
    ap.add_argument("--only", type=int, metavar="I",
                    help="print sample I's scenario, run it here (no cluster) and write "
                         "its outputs to DIR/sample_I/ as the simulate command does "
                         "(default: run the whole sweep)")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress line (default: one on stderr when it is a terminal)")
    return ap


def _run(a) -> int:
    from .sweeps.engine import run_sweep
    from .sweeps.spec import load_spec
    readable_file("spec", a.spec)
    spec = load_spec(a.spec)
    if a.only is not None:
        return _only(a, spec)
    writable_dir("--out", a.out, ("results.csv", "spec.json", "summary.json", "results.parquet",
                                  "sweep.png"))
    if a.resume:
        from .sweeps.results import read_rows
        have = {r["index"] for r in read_rows(a.out, list(spec.vary))}
        missing = len(set(range(spec.samples)) - have)
        print(f"resume: {len(have)} of {spec.samples} samples finished in {a.out}; "
              + (f"running the {missing} missing" if missing else
                 "nothing to run, rebuilding the summary and figure"), file=sys.stderr)
    show = None if a.quiet or not sys.stderr.isatty() else progress_line
    if not a.quiet and spec.samples >= CHECK_NOTICE_SAMPLES:
        print(f"checking the {spec.samples} samples' draws before anything runs (about "
              "1 ms each)", file=sys.stderr)
    s = run_sweep(spec, a.out, workers=a.workers, scheduler=a.scheduler, resume=a.resume,
                  progress=show)
    if show:
        print(file=sys.stderr)
    y = s["yield"]
    ci = "" if y["ci95"] is None else f", 95 % interval {y['ci95'][0]:.3f}-{y['ci95'][1]:.3f}"
    print(f"{s['finished']} of {s['samples']} samples: "
          + ", ".join(f"{k} {v}" for k, v in s["count_by_status"].items() if v)
          + f"; yield ({y['metric']} <= {y['threshold_mdeg']:g} mdeg) "
          f"{y['passed']}/{y['of']}{ci}")
    print(f"wrote {a.out}/results.csv, results.parquet, summary.json, sweep.png, spec.json")
    return 0


#: From this many samples the sweep says it is checking their draws (about
#: 1 ms a sample on the 2-core VM the docs were measured on).
CHECK_NOTICE_SAMPLES = 10_000


def _only(a, spec) -> int:
    """``--only N``: sample N's scenario printed, simulated and written as the
    simulate command writes it, under the sweep folder's lock."""
    if not 0 <= a.only < spec.samples:
        raise ValueError(f"--only: must be in 0..{spec.samples - 1} (got {a.only})")
    spec.check_draws([a.only])
    from pydrake.common.yaml import yaml_dump
    print(yaml_dump(spec.scenario_data(a.only)))
    print(f"# the controller is designed on {'its own' if spec.design == 'drawn' else 'the nominal'}"
          f" parameters (design: {spec.design})")
    writable_dir("--out", a.out)
    from .files import folder_lock
    from .simulation.outputs import write_outputs
    from .sweeps.engine import simulate_sample
    with folder_lock(a.out, "--out", ".sweep.lock"):    # not into a running sweep's folder
        row, result = simulate_sample(spec, a.only)
        print("\n".join(f"{k}: {v}" for k, v in row.items()))
        if result is not None:             # what was simulated, as the simulate command writes it
            out = os.path.join(a.out, f"sample_{a.only}")
            written = write_outputs(result, out, spec.scenario_for(a.only), figure=True)
            print("wrote " + ", ".join(written))
        if spec.design == "nominal" and any(k.startswith("params.") and "grid" not in v
                                            for k, v in spec.vary.items()):
            print(f"note: {out}/config.yaml is the sample's scenario; run as a scenario, "
                  "its controller is designed on its drawn parts, where this sample's "
                  "was designed on the nominal ones (design: nominal)")
    return exit_code("interrupted") if row["status"] == "interrupted" else 0


def main(argv=None) -> int:
    return run_command(_run, _parser().parse_args(argv))


if __name__ == "__main__":
    from .cli import exit_command
    exit_command(main())
