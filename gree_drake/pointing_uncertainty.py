"""``python -m gree_drake.pointing_uncertainty --out DIR``: the boresight readouts scored over an uncertainty set, on dask.distributed.

Each member of the set is an antenna drawn from the ranges no source fixes
(mean wind, the modes' frequencies, damping, lever arms and their signs, what
the sensors' mounting turns by, the gust spectrum and the aerodynamic
admittance, the gyro's random walk, the elevation), half at the modes'
amplitude 1x and half at 10x; the filters are designed on the nominal
antenna, and again scheduled on the member's elevation and wind; each
readout's expected rms error over the track is computed exactly
(:mod:`gree_drake.pointing.uncertainty`, docs/disturbance.md). Outputs in
``--out``: ``results.csv`` (a row a member, as each finishes), ``spec.json``,
``summary.json`` (per readout the median, 95th percentile and worst, the
share within each Ka criterion's rms with its 95 % interval, the factors
ranked) and ``uncertainty.png``. ``--resume`` runs the members missing from
``results.csv``. Exit codes: 0 done, 2 bad input, 130 interrupted (the
finished rows kept).
"""
from __future__ import annotations

if __name__ == "__main__":          # Ctrl-C while the command starts: one line, exit 130
    from .startup import guard_startup
    guard_startup()

import argparse
import sys

from .cli import HELP_EXIT_CODES_ROWS, progress_line, run_command, writable_dir
from .pointing_study import MAX_DURATION_S
from .validation import POSITIVE, check_value


#: What the command does, from the module's first line.
_SUMMARY = __doc__.splitlines()[0].split(": ", 1)[1]


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m gree_drake.pointing_uncertainty",
                                 description=_SUMMARY[:1].upper() + _SUMMARY[1:]
                                 + " " + HELP_EXIT_CODES_ROWS)
    ap.add_argument("--samples", type=int, default=2000, metavar="N",
                    help="members of the set (default 2000)")
    ap.add_argument("--seed", type=int, default=0, help="the set's seed (default 0)")
    ap.add_argument("--wind", type=float, default=10.0, metavar="M/S",
                    help="the nominal mean wind, m/s; the set draws 0.7-1.3x it (default 10)")
    ap.add_argument("--duration", type=float, default=600.0, metavar="S",
                    help="scored s of each member's track, after 60 s of start-up "
                         "(default 600)")
    ap.add_argument("--mounts", default="assumed", metavar="LIST",
                    help="where the GREE is mounted, a share of the members each: comma-"
                         "separated of assumed (each mode's own lever arm), vertex, wheel, "
                         "axis (default assumed)")
    ap.add_argument("--servo", action="store_true",
                    help="also close the example's 0.3 Hz elevation servo on the encoder "
                         "and each fused readout, and score the pointing error (default: off)")
    ap.add_argument("--dsn-servo", action="store_true",
                    help="also close the DSN-structured servo (PI rate loop inside a PI "
                         "position loop) on the flexible drive, the wind's torque on the "
                         "axis included, and score the pointing error (default: off)")
    ap.add_argument("--inflate", type=float, default=0.0, metavar="K",
                    help="also score a robust design: the filters designed with the GREE's "
                         "white noise K times its own (K > 1; default: none)")
    ap.add_argument("--one-factor", action="store_true",
                    help="also print each unsourced factor alone past the set's range "
                         "(frequencies 0.5-2x, damping 0.25-4x, admittance 0-60 m), modes "
                         "1x, and write DIR/one_factor.md")
    ap.add_argument("--out", default="uncertainty_out", metavar="DIR",
                    help="output folder (default uncertainty_out)")
    ap.add_argument("--workers", type=int, metavar="N",
                    help="local worker processes (default: the machine's cores)")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="an existing dask scheduler, tcp://host:port (default: a local "
                         "cluster of --workers processes)")
    ap.add_argument("--resume", action="store_true",
                    help="run only the members missing from DIR/results.csv (default: off)")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress line (default: one on stderr when it is a terminal)")
    return ap


def _run(a) -> int:
    if a.workers is not None and a.workers < 1:
        raise ValueError(f"--workers: must be at least 1 (got {a.workers})")
    check_value("--duration", a.duration, POSITIVE)
    if a.duration > MAX_DURATION_S:
        raise ValueError(f"--duration: must be at most {MAX_DURATION_S:g} s, a day of "
                         f"tracking (got {a.duration:g})")
    check_value("--wind", a.wind, POSITIVE)
    from .pointing.uncertainty import UncertaintySpec
    spec = UncertaintySpec(samples=a.samples, seed=a.seed, wind_mps=a.wind,
                           duration=60.0 + a.duration, settle=60.0,
                           mounts=tuple(m.strip() for m in a.mounts.split(",")),
                           servo=a.servo, inflated=a.inflate, dsn_servo=a.dsn_servo)
    writable_dir("--out", a.out, ("results.csv", "spec.json", "summary.json", "uncertainty.png",
                                  "one_factor.md"))
    from .pointing.uncertainty_run import ranking_markdown, run_uncertainty, set_table_markdown
    show = None if a.quiet or not sys.stderr.isatty() else progress_line
    s = run_uncertainty(spec, a.out, workers=a.workers, scheduler=a.scheduler,
                        resume=a.resume, progress=show)
    if show:
        print(file=sys.stderr)
    print(f"{s['finished']} of {s['samples']} members ({s['errors']} failed), "
          f"{s['wall_time_s']:.0f} s of work; expected readout error rms, mdeg, share within "
          "the DSN's 2 mdeg rms:")
    print(set_table_markdown(s))
    print("what moves the verdict most (share within 2 mdeg in the factor's lower / upper "
          "half, rank correlation with the rms):")
    print(ranking_markdown(s))
    print("what moves the rms most (by rank correlation):")
    print(ranking_markdown(s, by="rms"))
    print(f"wrote {a.out}/results.csv, summary.json, uncertainty.png, spec.json")
    if a.one_factor:
        import os
        from .files import atomic_write
        from .pointing.uncertainty import one_factor_table
        table = one_factor_table(spec)
        print("each factor alone, the rest nominal, modes 1x (expected rms, mdeg):")
        print(table)
        path = os.path.join(a.out, "one_factor.md")
        with atomic_write(path, encoding="utf-8") as f:
            f.write(table + "\n")
        print(f"wrote {path}")
    return 0


def main(argv=None) -> int:
    return run_command(_run, _parser().parse_args(argv))


if __name__ == "__main__":
    from .cli import exit_command
    exit_command(main())
