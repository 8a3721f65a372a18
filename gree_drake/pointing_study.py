"""``python -m gree_drake.pointing_study``: the GREE on a real antenna.

Scores every readout (encoder alone, GREE alone, GREE + encoder, GREE + gyro,
all three) against the true boresight under the physical disturbance model,
and closes the elevation servo on each over minutes of sidereal tracking
(:mod:`gree_drake.pointing`, docs/disturbance.md). Writes ``pointing.json``
(with ``--table`` ``readout_table.json``, with ``--robustness``
``robustness.json``) and ``pointing_spectra.png`` into
``--out``, each atomically. Exit codes as for ``gree_drake.simulate``.
"""
from __future__ import annotations

if __name__ == "__main__":          # Ctrl-C while the command starts: one line, exit 130
    from .startup import guard_startup
    guard_startup()

import argparse
import sys

from .cli import HELP_EXIT_CODES, check_seed, run_command, writable_dir
from .files import published, write_json
from .validation import NONNEGATIVE, POSITIVE, check_value, check_value_within


#: The longest scored run, s: a day of tracking.
MAX_DURATION_S = 86400.0
#: What the command writes into ``--out``: the study's, the table's and the
#: robustness study's, published together.
OUTPUTS = ("pointing.json", "pointing_spectra.png", "readout_table.json", "robustness.json")
#: The shortest scored track, s, after the study's start-up of SETTLE_S s.
MIN_DURATION_S, SETTLE_S = 1.0, 60.0
#: The largest amplitude of the modes over the nominal (10x is the stress case).
MAX_MODE_SCALE = 100.0


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m gree_drake.pointing_study",
        description="Readouts of the boresight elevation scored against the truth under "
                    "wind and structural modes, and the elevation servo closed on each. "
                    + HELP_EXIT_CODES)
    ap.add_argument("--wind", type=float, default=10.0, metavar="M/S",
                    help="mean wind speed of the pointing study, m/s (default 10)")
    ap.add_argument("--mode-scale", type=float, default=1.0, metavar="K",
                    help="the structural modes' amplitude (default 1)")
    ap.add_argument("--duration", type=float, default=600.0, metavar="S",
                    help="scored s of each run, after 60 s of start-up (default 600, "
                         "ten minutes)")
    ap.add_argument("--seed", type=int, default=0, help="the noise's seed (default 0)")
    ap.add_argument("--table", action="store_true",
                    help="also score every readout at winds 0/5/10/15 m/s, modes 1x and "
                         "10x, and find the wind at which each leaves Ka band")
    ap.add_argument("--robustness", action="store_true",
                    help="also give each filter's error with the lever arms' signs reversed, "
                         "with the gyro's figures scaled, on a truth whose modes or sensor "
                         "mounting differ from the filters' model, on tracks at other "
                         "elevations and over 10 seeds, and the GREE as built against its "
                         "linearization")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress lines on stderr (default: one a servo run)")
    ap.add_argument("--out", default="pointing_out", metavar="DIR",
                    help="output folder (default pointing_out)")
    return ap


def _run(a) -> int:
    check_value("--wind", a.wind, NONNEGATIVE)
    check_value("--mode-scale", a.mode_scale, NONNEGATIVE)
    check_value("--duration", a.duration, POSITIVE)
    if a.duration > MAX_DURATION_S:
        raise ValueError(f"--duration: must be at most {MAX_DURATION_S:g} s, a day of "
                         f"tracking (got {a.duration:g})")
    if a.duration < MIN_DURATION_S:
        raise ValueError(f"--duration: must be at least {MIN_DURATION_S:g} s of scored "
                         f"tracking, after the {SETTLE_S:g} s start-up (got {a.duration:g})")
    check_seed("--seed", a.seed)
    check_value_within("--mode-scale", a.mode_scale, NONNEGATIVE, 0.0, MAX_MODE_SCALE,
                       "(the modes' amplitude over the nominal)")
    from .pointing import AntennaDisturbance, pointing_study
    d = AntennaDisturbance(wind_mps=a.wind, mode_scale=a.mode_scale)
    out = writable_dir("--out", a.out, OUTPUTS)
    from .figures import save
    study = pointing_study(d, a.duration, seed=a.seed,
                           progress=None if a.quiet else
                           lambda n: print(f"servo on {n} ...", file=sys.stderr))
    print(f"pointing over {a.duration:g} s, wind {a.wind:g} m/s, modes x{a.mode_scale:g} "
          f"(mdeg):")
    print(study.table())
    bands = {n: r.band_rms() for n, r in study.runs.items()}
    print("pointing error by band, mdeg rms: " + "; ".join(
        f"{n}: " + ", ".join(f"{k} {v:.3g}" for k, v in b.items()) for n, b in bands.items()))
    with published(out, "pointing.json", OUTPUTS) as stage:     # one run's outputs
        save(study.plot(), stage("pointing_spectra.png"), close=True)
        if a.table:
            _table(a, stage)
        if a.robustness:
            _robustness(a, stage)
        write_json(stage("pointing.json"), {
            "wind_mps": a.wind, "mode_scale": a.mode_scale, "duration_s": a.duration,
            "seed": a.seed, "runs": {n: {**r.figures(), "bands_mdeg_rms": bands[n]}
                                     for n, r in study.runs.items()}})
    print(f"wrote {out}/pointing.json, pointing_spectra.png"
          + (", readout_table.json" if a.table else "")
          + (", robustness.json" if a.robustness else ""))
    return 0


def _robustness(a, stage) -> None:
    from .pointing import gyro_sensitivity, lever_arm_sensitivity, model_error_study
    sens = lever_arm_sensitivity(a.wind)
    gyro = gyro_sensitivity(a.wind)
    print(f"gyro readouts' own rms error at {a.wind:g} m/s, the gyro's ARW and bias "
          f"instability scaled (mdeg):")
    for r in gyro:
        print(f"  {r['readout']} modes x{r['mode_scale']:g}, ARW x{r['arw_factor']:g}, "
              f"bias x{r['bias_factor']:g}: {r['predicted_rms_mdeg']:.3g}")
    print(f"filters' own rms error at {a.wind:g} m/s, lever arms as assumed / reversed (mdeg):")
    for r in sens:
        print(f"  {r['readout']} modes x{r['mode_scale']:g}, {r['lever_arms']}: "
              f"{r['predicted_rms_mdeg']:.3g}")
    from .pointing.robustness import MODEL_ERRORS, SENSOR_RATIO_ERRORS
    rows = model_error_study(a.wind, duration=60.0 + min(a.duration, 240.0), seed=a.seed,
                             errors={**MODEL_ERRORS, **SENSOR_RATIO_ERRORS})
    print(f"filters on the assumed structure, truth's modes changed, {a.wind:g} m/s "
          f"(rms / peak mdeg):")
    for r in rows:
        print(f"  {r['model_error']}, {r['readout']}: {r['rms_mdeg']:.3g} / "
              f"{r['peak_mdeg']:.3g}{_ka_mark(r)}")
    print("the static deflection the sensors miss (beam's less their mounting's), mdeg: "
          + ", ".join(f"{k} {v:.3g}" for k, v in _static_gap(a.wind).items()))
    from .pointing import elevation_study
    elev = elevation_study(a.wind, duration=60.0 + min(a.duration, 240.0), seed=a.seed)
    print(f"tracking at other elevations, {a.wind:g} m/s, the filters designed at the usual "
          "start; rms / peak mdeg, and a filter scheduled there (its own rms):")
    for r in elev:
        print(f"  {r['elevation_deg']:.0f} deg, {r['readout']}: {r['rms_mdeg']:.3g} / "
              f"{r['peak_mdeg']:.3g}{_ka_mark(r)}; scheduled {r['scheduled_rms_mdeg']:.3g}")
    from .pointing import AntennaDisturbance, seed_spread
    spread = seed_spread(AntennaDisturbance(wind_mps=a.wind, mode_scale=a.mode_scale),
                         seeds=range(a.seed, a.seed + 10), duration=60.0 + min(a.duration, 240.0))
    print(f"over 10 seeds from {a.seed}, {a.wind:g} m/s, modes x{a.mode_scale:g}: median and "
          "worst rms, worst peak (mdeg), share within Ka [95 % interval]:")
    for name, x in spread.items():
        print(f"  {name}: {x['median_rms_mdeg']:.3g}, {x['worst_rms_mdeg']:.3g}, "
              f"{x['worst_peak_mdeg']:.3g}; strict {x['within_ka'][0]:.2f} "
              f"[{x['within_ka'][1]:.2f}, {x['within_ka'][2]:.2f}], the DSN's 2 mdeg rms "
              f"{x['within_ka_source'][0]:.2f} [{x['within_ka_source'][1]:.2f}, "
              f"{x['within_ka_source'][2]:.2f}]")
    from .pointing.nonlinear import linear_vs_nonlinear
    nl = linear_vs_nonlinear(AntennaDisturbance(wind_mps=a.wind, mode_scale=a.mode_scale),
                             seed=a.seed)
    print("the GREE as built against its linearization, 20 s of the acceleration record: "
          + ", ".join(f"{k} {v:.4g}" for k, v in nl.items()))
    write_json(stage("robustness.json"), {
        "wind_mps": a.wind, "seed": a.seed, "lever_arm_sensitivity": sens,
        "gyro_sensitivity": gyro, "elevations": elev, "seed_spread": spread,
        "model_errors": rows, "linear_vs_nonlinear": nl})


def _static_gap(wind: float) -> dict:
    """``{case: mdeg}``: the mean wind's static deflection the sensors do not
    turn by, under each of the sensor-ratio cases."""
    import dataclasses
    import math
    from .pointing import AntennaDisturbance
    from .pointing.robustness import SENSOR_RATIO_ERRORS, scaled_modes
    d = AntennaDisturbance(wind_mps=wind)
    out = {}
    for label, change in SENSOR_RATIO_ERRORS.items():
        t = dataclasses.replace(d, modes=scaled_modes(d.modes, change))
        out[label] = math.degrees(t.mean_flexure() - t.mean_sensor_rotation()) * 1e3
    return out


def _ka_mark(r) -> str:
    """How a row stands against the two Ka criteria, in words."""
    if r["within_ka"]:
        return ""
    return (" (outside Ka band: this package's 0.5 rms / 2 peak)" if r["within_ka_source"]
            else " (outside Ka band: the DSN's 2 mdeg rms)")


def _table(a, stage) -> None:
    from .pointing import ka_limits, readout_table, table_markdown
    rows = readout_table(duration=60.0 + a.duration, seed=a.seed,
                         progress=lambda v, s: print(f"scoring wind {v:g} m/s, modes x{s:g}",
                                                     file=sys.stderr))
    limits = {c: {s: ka_limits(mode_scale=s, seed=a.seed, criterion=c) for s in (1.0, 10.0)}
              for c in ("strict", "source")}
    print("readout error, rms / peak mdeg (* outside Ka band by this package's 0.5 rms / "
          "2 peak; ** outside the DSN's 2 mdeg rms too):")
    print(table_markdown(rows))
    for c, by_scale in limits.items():
        for s, lim in by_scale.items():
            print(f"leaves Ka band ({c}; modes x{s:g}), m/s: "
                  + ", ".join(f"{n} {'beyond 20' if w is None else f'{w:g}'}"
                              for n, w in lim.items()))
    import math
    from .pointing import GreeNoise
    drift = math.degrees(GreeNoise.report().drift_q * math.sqrt(a.duration)) * 1e3
    print(f"the GREE's drift (Section II) over {a.duration:g} s: {drift:.3g} mdeg rms, "
          f"in the truth of every run")
    write_json(stage("readout_table.json"), {
        "duration_s": a.duration, "seed": a.seed, "rows": rows,
        "gree_drift_over_run_mdeg": drift,
        "leaves_ka_mps": {f"{s:g}x": lim for s, lim in limits["strict"].items()},
        "leaves_ka_source_mps": {f"{s:g}x": lim for s, lim in limits["source"].items()}})


def main(argv=None) -> int:
    return run_command(_run, _parser().parse_args(argv))


if __name__ == "__main__":
    from .cli import exit_command
    exit_command(main())
