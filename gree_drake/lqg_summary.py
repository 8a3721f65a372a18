"""The sampled LQG's design and studies in Markdown (:func:`lqg_markdown`, the
block of docs/lqg.md), from :mod:`gree_drake.analysis.lqg_design`,
:mod:`~gree_drake.analysis.sampled_loop` and :mod:`~gree_drake.analysis.lqg_studies`."""
from __future__ import annotations

import math

from .design_summary import (BANDS_MDEG, LONG_STUDIES, LQG_BEGIN, LQG_END,
                             ROBUSTNESS_DRAWS, lqg_params, report_progress)

# Drake loads when a function needs it (--help stays quick).


def _mdeg(rad):
    return rad * 180.0 / math.pi * 1e3


def _fig(e, key):
    return " / ".join(f"{v:.1f}" for v in e[key])


def tradeoff_table(rows) -> str:
    """The LQG's weight trade-off as a Markdown table.

    Parameters
    ----------
    rows : list
        From :func:`gree_drake.analysis.lqg_studies.tradeoff`.
    """
    out = ["| torque noise (N^2 m^2/s) | rho (rad^2/V^2) | drive from noise (V rms) | "
           "theta1 noise (mdeg rms) | readout noise (mdeg rms) | rejection 0.01 / 1 / 20 Hz "
           "(dB) | readout error 0.01 / 1 / 20 Hz (dB) | worst rejection, readout error "
           "0.1-20 Hz (dB at Hz) | PM / GM stuck (deg, dB) | PM / GM sliding |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for w, e in rows:
        if not (e.get("stuck_stable") and e.get("sliding_stable")):
            out.append(f"| {w.torque_noise:g} | {w.rho:g} | unstable | | | | | | | |")
            continue
        out.append(
            f"| {w.torque_noise:g} | {w.rho:g} | {e['drive_V_rms']:.3g} | "
            f"{_mdeg(e['theta1_rad_rms']):.3f} | {_mdeg(e['readout_rad_rms']):.3f} | "
            f"{_fig(e, 'rejection_db')} | {_fig(e, 'readout_error_db')} | "
            f"{_peaks(e)} | {_margins(e, '.0f')} |")
    return "\n".join(out)


def _margins(e, pm_fmt: str = ".1f") -> str:
    """``PM / GM stuck | PM / GM sliding`` cells of one design's figures."""
    return " | ".join(f"{e[f'{r}_pm_deg']:{pm_fmt}} / {e[f'{r}_gm_db']:.1f}"
                      for r in ("stuck", "sliding"))


def _peaks(e) -> str:
    return (f"{e['peak_rejection_db']:.1f} at {e['peak_rejection_hz']:.1f}, "
            f"{e['peak_readout_error_db']:.1f} at {e['peak_readout_error_hz']:.1f}")


def rate_table(rates) -> str:
    """The sample-rate study as a Markdown table.

    Parameters
    ----------
    rates : list
        From :func:`gree_drake.analysis.lqg_studies.sample_rate_study`.
    """
    rows = ["| sample rate (Hz) | drive from noise (V rms) | readout noise (mdeg rms) "
            "| readout error 0.01 / 1 / 20 Hz (dB) | PM / GM stuck | PM / GM sliding |",
            "| --- | --- | --- | --- | --- | --- |"]
    for f, e in rates:
        rows.append(
            f"| {f:g} | {e['drive_V_rms']:.3g} | {_mdeg(e['readout_rad_rms']):.3f} | "
            f"{_fig(e, 'readout_error_db')} | {_margins(e, '.0f')} |")
    return "\n".join(rows)


def lever_arm_table(rows) -> str:
    """The LQG's lever-arm study as a Markdown table.

    Parameters
    ----------
    rows : list
        From :func:`gree_drake.analysis.lqg_studies.lever_arm_study`.
    """
    out = ["| l1 + k1 (mm) | drive from noise (V rms) | readout noise (mdeg rms) | worst "
           "rejection, readout error 0.1-20 Hz (dB at Hz) | PM / GM stuck (deg, dB) | "
           "PM / GM sliding | readout under the synthetic vibration (mdeg rms) | best least "
           "PM / GM over the weight grid (deg, dB) |",
           "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for arm, e in rows:
        b = e["best"]
        best = ("none stable" if b["weights"] is None else
                f"{b['pm_deg']:.1f} / {b['gm_db']:.1f} (torque noise {b['weights'].torque_noise:g},"
                f" rho {b['weights'].rho:g}, vibration {b['weights'].vibration_density:g})")
        if not (e.get("stuck_stable") and e.get("sliding_stable")):
            out.append(f"| {arm * 1e3:g} | unstable | | | | | | {best} |")
            continue
        out.append(
            f"| {arm * 1e3:g} | {e['drive_V_rms']:.3g} | {_mdeg(e['readout_rad_rms']):.3f} | "
            f"{_peaks(e)} | {_margins(e)} | "
            f"{_mdeg(e['vibration_readout_rad_rms']):.1f} | {best} |")
    return "\n".join(out)


def lever_arm_text(rows) -> str:
    """What :func:`lever_arm_table`'s rows say, in figures from them (the
    verdicts, too, come from the figures).

    Parameters
    ----------
    rows : list
        As :func:`lever_arm_table`.
    """
    (a0, e0), (a1, e1) = rows[0], rows[-1]
    gm0 = min(e0["stuck_gm_db"], e0["sliding_gm_db"])
    gm = [min(e["stuck_gm_db"], e["sliding_gm_db"]) for _, e in rows[1:]
          if e.get("stuck_stable") and e.get("sliding_stable")]
    low = (f"the least GM is {min(gm):.1f}-{max(gm):.1f} dB from {rows[1][0] * 1e3:g} mm "
           "down" if gm else "the loop is unstable closer in")
    holds = bool(gm) and len(gm) == len(rows) - 1 and min(gm) >= gm0 - 1.5
    text = (f"With these weights the margins {'hold' if holds else 'fall'} as the "
            f"accelerometer nears the axis: {low}, against {gm0:.1f} dB at {a0 * 1e3:g} mm.")
    if not holds:
        text += (" A likely reason: off the axis the sensor also reads the rotor's own "
                 "acceleration (L theta1''/g), a measurement the design uses.")
    return (text + " The vibration's share of the readout is "
            f"{_mdeg(e0['vibration_readout_rad_rms']):.1f} mdeg rms at {a0 * 1e3:g} mm and "
            f"{_mdeg(e1['vibration_readout_rad_rms']):.1f} at {a1 * 1e3:g} mm: a gravity "
            "reference reads the base's horizontal acceleration as tilt wherever it sits. "
            + _search_text(rows))


def _search_text(rows) -> str:
    near = [(a, e["best"]) for a, e in rows[1:]]
    gm = [b["gm_db"] for _, b in near if b["weights"] is not None]
    if not gm:
        return "No weight set of the grid gives a stable loop closer in."
    head = (f"The best of the grid's weights has a least GM of {min(gm):.1f}-{max(gm):.1f} "
            f"dB from {near[0][0] * 1e3:g} mm down, ")
    if min(gm) >= 10.0 and len(gm) == len(near):
        return head + "within the 10 dB target at every distance."
    if max(gm) < 10.0:
        return head + ("short of the 10 dB target: within this grid, this controller "
                       "structure needs the arm.")
    return head + "within the 10 dB target at some distances only."


def lqg_robustness_table(design, p) -> str:
    """The random draws' and the one-at-a-time robustness of ``design``:
    a sentence and the table of the worst cases.

    Parameters
    ----------
    design : SampledLqg
        The design point.
    p : GreeParams
        Its parameters.
    """
    from .analysis.lqg_studies import TOLERANCED, robustness
    from .analysis.lqg_design import design_plants
    from .analysis.sampled_loop import evaluate_margins
    rob = robustness(design, p, draws=ROBUSTNESS_DRAWS)
    held = [r for r in rob if r["stable"]]
    met = [r for r in held if r["pm_deg"] >= 30.0 and r["gm_db"] >= 6.0]
    single = []
    for group, name in TOLERANCED:
        for f in (0.9, 1.1):
            q = p.copy()
            setattr(getattr(q, group), name, getattr(getattr(q, group), name) * f)
            e = evaluate_margins(design, *design_plants(q))
            single.append((f"{name} x {f:g}", e))
    single_met = [k for k, e in single if e["stable"] and e["pm_deg"] >= 30.0
                  and e["gm_db"] >= 6.0]
    lines = [
        f"Robustness: {ROBUSTNESS_DRAWS} draws of every Table 1-2 parameter uniform within "
        f"+/-10 % ({len(TOLERANCED)} parameters), and each parameter alone at "
        f"x 0.9 and x 1.1: {len(held)} of the draws stable and {len(met)} with PM >= 30 deg "
        f"and GM >= 6 dB (the target: "
        + ("met" if len(met) == len(rob) and len(single_met) == len(single) else "**not met**")
        + f"); {len(single_met)} of the {len(single)} one-at-a-time cases meet it. "
        "The worst cases (least margin over both bearing regimes):",
        "",
        "| case | PM (deg) | GM (dB) | disk (deg) | largest deviations |",
        "| --- | --- | --- | --- | --- |"]
    cases = [(f"draw {k}", r, _largest(r["factors"])) for k, r in enumerate(rob)]
    cases += [(k, e, "") for k, e in single]
    cases.sort(key=lambda c: (c[1]["pm_deg"], c[1]["gm_db"]))
    worst = cases[:4] + [c for c in sorted(cases, key=lambda c: c[1]["gm_db"])[:2]
                         if c not in cases[:4]]
    for label, e, dev in worst:
        lines.append(f"| {label} | {e['pm_deg']:.1f} | {e['gm_db']:.1f} | "
                     f"{e['disk_deg']:.1f} | {dev} |")
    return "\n".join(lines)


def _largest(factors, n: int = 3) -> str:
    top = sorted(factors.items(), key=lambda kv: -abs(kv[1] - 1.0))[:n]
    return ", ".join(f"{k} x {v:.3f}" for k, v in top)


#: What the default report leaves to ``--full``: the two long studies.


def _side(p) -> str:
    """Where ``p`` puts the GREE with the dish at the horizon, in words."""
    from .geometry import mount_position
    x, y = mount_position(p.mass.l0, p.mass.mount_angle, 0.0)
    if abs(x) >= abs(y):
        return "above" if x < 0 else "below"
    return "in front of" if y > 0 else "behind"


def mount_side_table(rows) -> str:
    """:func:`gree_drake.analysis.lqg_studies.mount_side_study`'s rows as a table.

    Parameters
    ----------
    rows : list
        The study's rows.
    """
    out = ["| the GREE | mount_angle (rad) | blind at sqrt(g / (L + r)) (Hz) | least damped "
           "mode (Hz, time constant s) | least PM / GM (deg, dB) | readout under the "
           "synthetic vibration (mdeg rms) |", "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        out.append(f"| {r['side']} | {r['mount_angle']:+.4g} | {r['blind_hz']:.2f} | "
                   f"{r['slowest_hz']:.2f}, {r['slowest_tau_s']:.2f} | {r['pm_deg']:.1f} / "
                   f"{r['gm_db']:.1f} | {_mdeg(r['vibration_readout_rad_rms']):.1f} |")
    return "\n".join(out)


def lqg_markdown(full: bool = True, progress: bool = False) -> str:
    """The sampled LQG's design block of docs/lqg.md (generated). ``full``:
    with the robustness study and the lever-arm weight search
    (:data:`LONG_STUDIES`); ``progress``: each step on stderr.

    Parameters
    ----------
    full : bool
        With the two long studies.
    progress : bool
        Each step on stderr.
    """
    from .analysis.lqg_design import LqgWeights, REPORT_NOISE_DENSITY, design_lqg, design_plants
    from .analysis.sampled_loop import figures_of_merit, sampled_loop, vibration_readout_rms
    from .analysis.lqg_studies import mount_side_study, sample_rate_study, tradeoff
    from .error_budget.terms import noise_term
    from .simulation.vibration import SyntheticVibration
    p = lqg_params()
    w = LqgWeights()
    design = design_lqg(p, w)
    stuck, sliding = design_plants(p)
    point = figures_of_merit(design, stuck, sliding)
    report_progress(progress, "the LQG's trade-off over its weights")
    rows = tradeoff(p)
    rates = sample_rate_study(p)
    loop = sampled_loop(design, plant=stuck)
    vib = vibration_readout_rms(loop, SyntheticVibration().psd)
    scale = {b: (v / 3.0) / _mdeg(vib) for b, v in BANDS_MDEG.items()}
    from .simulation.scenarios import scenario
    lead_drive = noise_term(scenario("physical")).inputs["drive_voltage_rms_V"]
    long = _long_studies(design, p, progress) if full else [LONG_STUDIES]
    lines = [
        LQG_BEGIN,
        f"Design point (`analysis.lqg_design.LqgWeights()`): {w.sample_hz:g} Hz, torque noise "
        f"{w.torque_noise:g} N^2 m^2/s, rho {w.rho:g} rad^2/V^2, the GREE {p.mass.l0 * 100:g} "
        f"cm {_side(p)} the elevation axis (mount_angle {p.mass.mount_angle:+.4g} rad, the "
        f"design linearized at elevation 0), the accelerometer at l1 + k1 = "
        f"{p.sensor_lever_arm * 1e3:g} mm, the 48 V drive. Sensor noise "
        f"{_mdeg(REPORT_NOISE_DENSITY):.4f} mdeg/sqrt(Hz) (0.32 mdeg over 250 Hz) "
        f"demands {point['drive_V_rms']:.3g} V rms of drive (3 sigma "
        f"{3 * point['drive_V_rms']:.3g} V against 48 V); the encoder reads "
        f"{_mdeg(point['theta1_rad_rms']):.3f} mdeg rms of it and the readout "
        f"{_mdeg(point['readout_rad_rms']):.3f} mdeg rms (at 2 kHz, unfiltered). Margins "
        f"at the plant input: stuck bearing PM {point['stuck_pm_deg']:.1f} deg, GM "
        f"{point['stuck_gm_db']:.1f} dB, disk {point['stuck_disk_deg']:.1f} deg; sliding "
        f"PM {point['sliding_pm_deg']:.1f} deg, GM {point['sliding_gm_db']:.1f} dB, disk "
        f"{point['sliding_disk_deg']:.1f} deg. Rejection |theta1/eps| "
        f"{_fig(point, 'rejection_db')} dB and readout error |readout/eps - 1| "
        f"{_fig(point, 'readout_error_db')} dB at 0.01 / 1 / 20 Hz; the worst over "
        f"0.1-20 Hz, rejection {point['peak_rejection_db']:.1f} dB at "
        f"{point['peak_rejection_hz']:.1f} Hz and readout error "
        f"{point['peak_readout_error_db']:.1f} dB at {point['peak_readout_error_hz']:.1f} Hz.",
        "",
        "The trade-off over the design weights (stuck bearing for the noise and "
        "responses; margins in both regimes):",
        "",
        tradeoff_table(rows),
        "",
        f"Off this chart: the lead PID on the same plant (physical sensor, lever-arm "
        f"compensation) turns the sensor noise into {lead_drive:.3g} V rms of drive, and "
        "the report's PID differentiates the white noise without bound.",
        "",
        "The sample rate, the design point's weights otherwise:",
        "",
        rate_table(rates),
        "",
        *long,
        "",
        f"Vibration: the synthetic spectrum puts {_mdeg(vib):.1f} mdeg rms on the readout "
        "(the loop's response integrated over its PSD, both axes). Its 3 sigma meets "
        + ", ".join(f"{b} band ({v:g} mdeg) up to {scale[b]:.3g} x the spectrum's amplitude"
                    for b, v in BANDS_MDEG.items()) + ".",
        "",
        f"Which side of the elevation axis (`analysis.lqg_studies.mount_side_study`: the GREE "
        f"{p.mass.l0 * 100:g} cm from it, the LQG redesigned for each; `r` the mount's "
        "horizontal travel per radian, `L` the accelerometer's lever arm, both seen by the "
        "sensor as tilt at `w^2/g`):",
        "",
        mount_side_table(mount_side_study(p, psd=SyntheticVibration().psd)),
        LQG_END,
    ]
    return "\n".join(lines)


def _long_studies(design, p, progress) -> list:
    """The robustness table and the lever-arm study, as lines of the block."""
    from .analysis.lqg_studies import WEIGHT_GRID, lever_arm_study
    from .simulation.vibration import SyntheticVibration
    report_progress(progress, f"robustness: {ROBUSTNESS_DRAWS} draws")
    robust = lqg_robustness_table(design, p)
    report_progress(progress, "the lever-arm study and its weight search")
    arms = lever_arm_study(p, psd=SyntheticVibration().psd, search=WEIGHT_GRID)
    return [
        robust,
        "",
        "The accelerometer toward the rotor axis (`analysis.lqg_studies.lever_arm_study`: "
        "`k1` moved, the design point's weights, the LQG redesigned for each distance; "
        "the last column the design of the most margin, min(PM / 45 deg, GM / 10 dB), "
        f"over the {math.prod(len(v) for v in WEIGHT_GRID.values())} weight sets "
        "of `analysis.lqg_studies.WEIGHT_GRID`):",
        "",
        lever_arm_table(arms),
        "",
        lever_arm_text(arms)]
