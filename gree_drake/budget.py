"""``python -m gree_drake.budget``: the error budget of a scenario against the DSN's requirements.

The budget itself is :mod:`gree_drake.error_budget.terms`.
"""
from __future__ import annotations

if __name__ == "__main__":          # Ctrl-C while the command starts: one line, exit 130
    from .startup import guard_startup
    guard_startup()

import argparse
import os

from .cli import readable_file, run_command, set_duration, writable_dir, writable_file
from .files import write_json
from .simulation.names import SCENARIO_NAMES
from .validation import NONNEGATIVE, POSITIVE, check_value, check_value_within


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m gree_drake.budget",
        description="Error budget of a GREE scenario: noise, drift, dynamic error and "
                    "calibration residual (1 sigma each, mdeg), their RSS, against the "
                    "DSN requirements (28/8/2 mdeg S/X/Ka). Exit codes as for "
                    "gree_drake.simulate.")
    ap.add_argument("--scenario", choices=SCENARIO_NAMES, default=None,
                    help="built-in scenario (default paper, or the config's name)")
    ap.add_argument("--config", metavar="FILE.yaml",
                    help="a scenario YAML, as for gree_drake.simulate (default: none)")
    ap.add_argument("--duration", type=float, metavar="S",
                    help="simulated s of the dynamic run (default: the scenario's)")
    ap.add_argument("--horizon-days", type=float, default=27.0, metavar="DAYS",
                    help="days since calibration for the drift (default 27)")
    ap.add_argument("--readout-hz", type=float, default=10.0, metavar="HZ",
                    help="encoder readout bandwidth, Hz (default 10; 0: raw)")
    ap.add_argument("--k-sigma", type=float, default=3.0, metavar="K",
                    help="the budget's coverage: K sigma of each term and of their "
                         "RSS (default 3)")
    ap.add_argument("--json", metavar="FILE.json",
                    help="also write the budget as JSON to FILE.json (default: none)")
    ap.add_argument("--plots", metavar="DIR",
                    help="also write noise_spectrum.png and allan.png into DIR "
                         "(default: none)")
    return ap


#: The readout bandwidths the budget is computed for, Hz (0: the raw readout).
MIN_READOUT_HZ, MAX_READOUT_HZ = 1e-3, 1e4
#: The longest time since calibration, days (ten years).
MAX_HORIZON_DAYS = 3650.0
#: The widest coverage, sigma.
MAX_K_SIGMA = 10.0


def _checked(a):
    """The scenario, every argument and path checked before anything runs."""
    from .simulation.scenarios import from_yaml, scenario
    if a.config:
        sc = from_yaml(readable_file("--config", a.config), base=a.scenario)
    else:
        sc = scenario(a.scenario or "paper")
    if a.json:
        writable_file("--json", a.json)
    if a.plots:
        writable_dir("--plots", a.plots)
    set_duration("--duration", sc, a.duration)
    check_value("--readout-hz", a.readout_hz, NONNEGATIVE)   # 0: raw
    if a.readout_hz:
        check_value_within("--readout-hz", a.readout_hz, POSITIVE, MIN_READOUT_HZ,
                           MAX_READOUT_HZ, "Hz (or 0: the raw readout)")
    check_value_within("--horizon-days", a.horizon_days, POSITIVE, 1e-3, MAX_HORIZON_DAYS,
                       "days")
    check_value_within("--k-sigma", a.k_sigma, POSITIVE, 0.1, MAX_K_SIGMA, "sigma")
    sc.validate()
    return sc


def _run(a) -> int:
    from . import plots
    from .error_budget.terms import error_budget
    from .figures import save
    sc = _checked(a)
    b = error_budget(sc, a.horizon_days, a.readout_hz or None, k_sigma=a.k_sigma)
    print(b.table())
    if a.json:
        write_json(a.json, b.to_dict())
    if a.plots:
        for p in (save(plots.noise_spectrum(scenario=sc),
                       os.path.join(a.plots, "noise_spectrum.png"), close=True),
                  save(plots.allan(), os.path.join(a.plots, "allan.png"), close=True)):
            print(f"wrote {p}")
    return 0


def main(argv=None) -> int:
    # the dynamic run stopping leaves no budget: nothing is written then
    return run_command(_run, _parser().parse_args(argv),
                       stopped="the budget's dynamic run stopped: ")


if __name__ == "__main__":
    from .cli import exit_command
    exit_command(main())
