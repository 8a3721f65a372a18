"""``python -m gree_drake.simulate``: run a scenario and report how well the GREE reads elevation.

Outputs (``--out``, default ``./gree_out/``): ``summary.json`` (model,
controller, integrator, peak and rms elevation error in mdeg, peak motor
voltage and current, wall time), ``timeseries.csv`` (SI columns; ``.npz``
for long runs), ``response.png`` (Fig. 13 style) and ``config.yaml`` (the
resolved scenario: ``--config`` it to repeat the run). Exit codes: 0 done,
2 bad input, 3 diverged or saturated (the drive chattering at its limit), 4
wall-clock budget exceeded, 130 interrupted (Ctrl-C); 3, 4 and 130 still write
what was simulated.

The simulation is :mod:`gree_drake.simulation`; this module only reads the
command line and writes what the run returns.
"""
from __future__ import annotations

if __name__ == "__main__":          # Ctrl-C while the command starts: one line, exit 130
    from .startup import guard_startup
    guard_startup()

import argparse
import os
import sys
import time

from .cli import exit_code, run_command, set_duration, writable_dir
from .simulation.names import EXTEND_MODES, SCENARIO_NAMES, UNITS
from .simulation.settings import SimulationDivergedError

# Drake and matplotlib load once the command line is read (--help stays quick).

def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m gree_drake.simulate",
        description="Simulate the GREE on an antenna (the report's Section IV) and "
                    "report how well it reads elevation. Exit codes: 0 done, 2 bad "
                    "input, 3 diverged or saturated (the drive chattering at its "
                    "limit), 4 wall-clock budget exceeded, 130 interrupted (3, 4 and "
                    "130 still write what was simulated).")
    ap.add_argument("--scenario", choices=SCENARIO_NAMES, default=None,
                    help="built-in scenario (default: paper, or the config's name)")
    ap.add_argument("--config", metavar="FILE.yaml",
                    help="scenario YAML: any subset of the keys of config.yaml, on "
                         "top of the scenario it names or --scenario (default: none)")
    ap.add_argument("--duration", type=float, metavar="S",
                    help="simulated seconds (default: the scenario's; paper 3 s)")
    ap.add_argument("--vibration", metavar="FILE",
                    help="vibration record (CSV or NPZ: time s, ax, ay; default: the "
                         "scenario's synthetic vibration)")
    ap.add_argument("--vibration-unit", choices=tuple(UNITS), default=None,
                    help="unit of the record's ax, ay (default m/s^2)")
    ap.add_argument("--vibration-extend", choices=EXTEND_MODES, default=None,
                    help="a record shorter than the run: 'refuse' (default), 'zero' "
                         "(no vibration past its end) or 'hold' (its last sample); "
                         "the summary reports the rms actually applied")
    ap.add_argument("--seed", type=int, metavar="N",
                    help="synthetic vibration seed (default: the scenario's)")
    ap.add_argument("--out", default="gree_out", metavar="DIR",
                    help="output folder (default ./gree_out)")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress bar (default: one on stderr when it is a terminal)")
    return ap


def scenario_from_args(a):
    """``(scenario, record)``: the scenario the command line names, validated
    (``ValueError`` otherwise), and its vibration record from a file, read
    and checked before anything runs (None otherwise: the run builds its
    synthetic one), so that the run does not read it again.

    Parameters
    ----------
    a : argparse.Namespace
        The parsed command line.
    """
    from .simulation.scenarios import from_yaml_string, scenario
    if a.config:
        from .files import read_text
        sc = from_yaml_string(read_text(a.config, "--config"), base=a.scenario,
                              where=a.config,                        # a record beside it
                              relative_to=os.path.dirname(os.path.abspath(a.config)))
    else:
        sc = scenario(a.scenario or "paper")
    set_duration("--duration", sc, a.duration)
    if a.seed is not None:
        sc.vibration.synthetic.seed = a.seed
    if a.vibration:
        sc.vibration.kind, sc.vibration.file = "file", a.vibration
    if a.vibration_unit or a.vibration_extend:
        if sc.vibration.kind != "file":
            flag = "--vibration-unit" if a.vibration_unit else "--vibration-extend"
            raise ValueError(f"{flag}: only with a vibration record (--vibration "
                             "FILE, or vibration.kind: file in the config)")
        sc.vibration.unit = a.vibration_unit or sc.vibration.unit
        sc.vibration.extend = a.vibration_extend or sc.vibration.extend
    sc.validate()
    if sc.vibration.kind == "file":
        record = sc.vibration_record()   # readable, and covering the run
    else:
        record = None
    from .simulation.outputs import OUTPUTS
    writable_dir("--out", a.out, OUTPUTS)
    return sc, record


def _run(a) -> int:
    """Check everything, run, write the outputs (a stopped run's too)."""
    from .simulation.scenarios import run_scenario
    sc, record = scenario_from_args(a)
    try:
        result = run_scenario(sc, progress=not a.quiet and sys.stderr.isatty(),
                              started=a.started, vibration=record)
    except SimulationDivergedError as e:
        _write(e.result, a.out, sc)
        raise
    _write(result, a.out, sc)
    return exit_code("ok")


def _write(result, out, sc):
    from .simulation.outputs import present_outputs, summary_table, write_outputs
    before = present_outputs(out)
    written = write_outputs(result, out, sc, figure=True)
    removed = [p for p in before if p not in written]
    print(summary_table(result.summary))
    print("wrote " + ", ".join(written)
          + ("; removed an earlier run's " + ", ".join(removed) if removed else ""))


def main(argv=None) -> int:
    started = time.monotonic()            # the run's wall budget counts from here
    a = _parser().parse_args(argv)
    a.started = started
    return run_command(_run, a)


if __name__ == "__main__":
    from .cli import exit_command
    exit_command(main())
