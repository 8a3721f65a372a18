"""``python -m gree_drake.budget``: the error budget of a scenario against the DSN's requirements.

The budget itself is :mod:`gree_drake.errors.budget`.
"""
from __future__ import annotations

import argparse
import json
import os
import sys

from . import plots
from .errors.budget import error_budget
from .simulation.scenarios import SCENARIOS, from_yaml, scenario
from .simulation.settings import SimulationDivergedError
from .cli import exit_code, writable_dir
from .validation import POSITIVE, check_value


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m gree_drake.budget",
        description="Error budget of a GREE scenario: noise, drift, dynamic error and "
                    "calibration residual (1 sigma each, mdeg), their RSS, against the "
                    "DSN requirements (28/8/2 mdeg S/X/Ka).")
    ap.add_argument("--scenario", default=None,
                    help=f"one of {', '.join(SCENARIOS)} (default paper, or the config's name)")
    ap.add_argument("--config", help="a scenario YAML (as for gree_drake.simulate)")
    ap.add_argument("--duration", type=float, help="simulated s of the dynamic run")
    ap.add_argument("--horizon-days", type=float, default=27.0,
                    help="days since calibration for the drift (default 27)")
    ap.add_argument("--readout-hz", type=float, default=10.0,
                    help="encoder readout bandwidth, Hz (default 10; 0: raw)")
    ap.add_argument("--k-sigma", type=float, default=3.0)
    ap.add_argument("--json", help="write the budget as JSON here")
    ap.add_argument("--plots", help="write noise_spectrum.png and allan.png here")
    a = ap.parse_args(argv)
    try:
        if a.config:
            if not os.path.isfile(a.config):
                raise ValueError(f"--config: {a.config!r} is not a file")
            sc = from_yaml(a.config, base=a.scenario)
        else:
            sc = scenario(a.scenario or "paper")
        if a.json and not os.path.isdir(os.path.dirname(os.path.abspath(a.json))):
            raise ValueError(f"--json: the folder of {a.json!r} does not exist")
        if a.json and os.path.isdir(a.json):
            raise ValueError(f"--json: {a.json!r} is a folder, not a file name")
        if a.plots:
            writable_dir("--plots", a.plots)
        if a.duration is not None:
            sc.settings.duration = check_value("duration", a.duration, POSITIVE)
        sc.validate()
        b = error_budget(sc, a.horizon_days, a.readout_hz or None, k_sigma=a.k_sigma)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return exit_code("bad_input")
    except SimulationDivergedError as e:      # the dynamic run: no budget without it
        print(f"error: the budget's dynamic run stopped: {e}", file=sys.stderr)
        return exit_code(e.reason)
    print(b.table())
    if a.json:
        with open(a.json, "w", encoding="utf-8") as f:
            json.dump(b.to_dict(), f, indent=2)
    if a.plots:
        for p in (plots.noise_spectrum(os.path.join(a.plots, "noise_spectrum.png"),
                                       scenario=sc),
                  plots.allan(os.path.join(a.plots, "allan.png"))):
            print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
