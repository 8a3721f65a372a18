"""The design summary in Markdown: the report's design and the full-model design
side by side on every fidelity, the lever-arm and mounting-offset studies
(:func:`summary_markdown`, the block of docs/findings.md), and what the sampled
LQG's block (:mod:`gree_drake.lqg_summary`, docs/lqg.md) shares with it: its
parameters (:func:`lqg_params`), markers and progress lines."""
from __future__ import annotations

import math
import sys
import time

from .requirements import DSN_POINTING_MDEG




# Drake and matplotlib load when a function needs them (--help stays quick).

BEGIN = "<!-- design-summary:begin (python -m gree_drake.design_report) -->"
END = "<!-- design-summary:end -->"
LQG_BEGIN = "<!-- lqg-design:begin (python -m gree_drake.design_report --full) -->"
LQG_END = "<!-- lqg-design:end -->"

#: Draws of the robustness study in the README (``analysis.lqg_studies.robustness``).
ROBUSTNESS_DRAWS = 400
#: DSN pointing requirements, mdeg (3 sigma here)
#: (:data:`gree_drake.requirements.DSN_POINTING_MDEG`).
BANDS_MDEG = dict(DSN_POINTING_MDEG)

#: Lever arms of the PID design summary's study, m (the sampled LQG's own
#: study is :data:`gree_drake.analysis.lqg_studies.LEVER_ARMS_M`).
PID_LEVER_ARMS_M = (1e-3, 1e-4, 1e-5, 1e-6)
MOUNT_OFFSETS_M = (0.01, 0.1, 1.0)


def _num(x, fmt="{:.1f}"):
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    if math.isinf(x):
        return "none" if x > 0 else "-inf"
    s = fmt.format(x)
    return "0.0" if s in ("-0.0",) else s


def _pole(q: complex) -> str:
    return f"{q.real:.3g} {'+' if q.imag >= 0 else '-'} {abs(q.imag):.4g}j"


def case_table(results) -> str:
    """The design cases as a Markdown table.

    Parameters
    ----------
    results : list of CaseResult
        From :func:`gree_drake.analysis.pid_studies.evaluate_case`.
    """
    rows = ["| design, model | stable | least damped pole (rad/s), zeta | PM (deg) "
            "at crossover (Hz) | GM (dB) | Ms (dB) | error at 1 Hz (dB) | worst "
            "error 0.01-100 Hz (dB) at (Hz) | error at sqrt(g/L) (dB) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in results:
        rows.append(
            f"| {r.case.label} | {'yes' if r.stable else '**no**'} | "
            f"{_pole(r.least_damped_pole)}, {r.min_damping:.2g} | "
            f"{_num(r.phase_margin_deg)} at {_num(r.gain_crossover_hz, '{:.4g}')} | "
            f"{_num(r.gain_margin_db)} | {_num(r.sensitivity_peak_db)} | "
            f"{_num(r.error_1hz_db, '{:.2f}')} | "
            f"{_num(r.worst_error_band_db, '{:.2f}')} at "
            f"{_num(r.worst_error_hz, '{:.3g}')} | "
            f"{_num(r.error_lever_arm_db, '{:.2f}')} |")
    return "\n".join(rows)


def robustness_table(rob: dict) -> str:
    """The lever-arm compensation's robustness as a Markdown table.

    Parameters
    ----------
    rob : dict
        From :func:`gree_drake.analysis.pid_studies.compensation_robustness`.
    """
    gains = sorted({k[0] for k in rob}, reverse=True)
    arms = sorted({k[1] for k in rob}, reverse=True)
    errs = sorted({k[2] for k in rob})
    rows = ["| kappa | L | " + " | ".join(f"{e:+.0e}" if e else "exact"
                                        for e in errs) + " |",
            "| --- | --- | " + " | ".join("---" for _ in errs) + " |"]
    for kappa in gains:
        for L in arms:
            cells = []
            for e in errs:
                v = rob[(kappa, L, e)]
                cells.append("unstable" if v is None else f"{v:.1f}")
            rows.append(f"| {kappa:g} | {L * 1e3:g} mm | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def summary_markdown(params=None) -> str:
    """The design summary block of docs/findings.md (generated): the designs on
    every fidelity, the lever-arm and mounting-offset studies; ``params`` a
    ``GreeParams`` (default Tables 1-2), moved onto the elevation axis.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default.
    """
    from .analysis import pid_studies as studies
    from .controllers.lead_pid import design_lead_pid
    p = studies.on_axis_params(params)
    results = [studies.evaluate_case(c, p) for c in studies.CASES]
    des = design_lead_pid(p)
    g = des.gains
    (zm, pm), (za, pa), _ = des.leads
    L = p.sensor_lever_arm
    f_lever = math.sqrt(p.g / L) / (2 * math.pi)
    sweep = studies.lever_arm_sweep(PID_LEVER_ARMS_M, p)
    mount = studies.mounting_offset_floor(MOUNT_OFFSETS_M, [1.0, 20.0], p)
    l0_max = studies.largest_mounting_offset(math.radians(1e-3), 0.01, 20.0, p.g)
    w20 = 2 * math.pi * 20.0
    tilt_1m = 1.0 * w20 ** 2 / p.g * 0.01
    lines = [
        BEGIN,
        "Tables 1-2, GREE on the elevation axis (`l0 = 0`), Drake's linearization at "
        "rest; margins of the loop broken at the controller output "
        "(`analysis.margins`). GM is the gain rise to instability ('none': no "
        "phase crossover with |L| < 1).",
        "",
        case_table(results),
        "",
        f"The lead PID (`controllers.lead_pid.design_lead_pid`): Eq. 12's PID at 0.01/500/500 Hz "
        f"(b1 = {g.b1:.4g}, b0 = {g.b0:.4g}, b_-1 = {g.b_minus1:.4g}) followed by a "
        f"lead with its zero on the motor pole ({zm:.4g} rad/s) and its pole at "
        f"{pm:.4g} rad/s, and two with their zeros on the accelerometer's double pole "
        f"({za:.4g} rad/s) and their poles at {pa:.4g} rad/s.",
        "",
        f"Lever arm. With the accelerometer {L * 1e3:.0f} mm off the rotor axis the "
        f"sensed tilt includes L theta1''/g and the loop is blind at sqrt(g/L) = "
        f"{f_lever:.3g} Hz. Moving the accelerometer onto the axis helps only at the "
        "micrometre scale; worst error over 0.01-100 Hz of the lead PID with the "
        "physical sensor, by L: " + ", ".join(
            f"{Lv * 1e3:g} mm: {v:.1f} dB" for Lv, v in zip(sweep["lever_arm_m"],
                                                         sweep["none"]))
        + ". Lever-arm compensation (`compensation=\"lever_arm\"`: the rotor's "
        "acceleration estimated from motor current and encoder angle through the "
        "friction model, passed through the sensor's second order and subtracted) "
        "gives " + ", ".join(f"{v:.1f} dB" for v in sweep["lever_arm"])
        + " at the same L.",
        "",
        "The compensation cancels a term L w^2/g times the tilt (600 at the 1 kHz "
        "crossover for L = 15 mm), so it needs the rotor's acceleration almost "
        "exactly. Worst error over 0.01-100 Hz (dB; 'unstable' where a pole is in "
        "the right half plane) when the estimator's rotor inertia is off by the "
        "relative error in the column head, for compensation gain kappa (1: full, "
        "0.99: deliberately 1 % short, so an error cannot flip the sign of the "
        "remainder) and lever arm L:",
        "",
        robustness_table(studies.compensation_robustness(params=p)),
        "",
        "So at the report's 15 mm the remedy works only with an exact model (the "
        "two-body rotor, whose pendulum the one-body estimate leaves out by 3e-6, "
        "is unstable with it). What holds up: the accelerometer's effective lever "
        "arm within 0.1 mm of the rotor axis and the compensation at kappa = 0.99.",
        "",
        "Mounting offset. At l0 from the elevation axis the accelerometer senses the "
        "tangential acceleration l0 eps'' as tilt, about l0 w^2/g of the motion; no "
        "controller removes it. Lead PID, physical sensor, compensated, |theta1/eps| "
        "at 1 Hz and 20 Hz: " + "; ".join(
            f"l0 = {l0:g} m: {r[0]:.1f} dB, {r[1]:.1f} dB (floor l0 w^2/g: "
            f"{fl[0]:.1f}, {fl[1]:.1f} dB)"
            for l0, r, fl in zip(mount["l0_m"], mount["response_db"],
                                 mount["floor_db"]))
        + f". The report's jitter, 0.01 rad at 20 Hz, at l0 = 1 m is an apparent "
        f"tilt of {tilt_1m:.1f} rad in this linear model ({tilt_1m:.1f} g "
        f"tangential; a real accelerometer saturates): the GREE cannot read "
        f"elevation there. Keeping its "
        f"error under 1 mdeg needs l0 < {l0_max * 1e6:.2f} um.",
        END,
    ]
    return "\n".join(lines)


def lqg_params():
    """Tables 1-2 as the sampled LQG assumes them: the GREE as built
    (:meth:`gree_drake.params.GreeParams.as_built`)."""
    from .params import GreeParams
    return GreeParams.as_built()


LONG_STUDIES = (
    f"The robustness study ({ROBUSTNESS_DRAWS} random draws of the parameters) and the "
    "lever-arm study's weight search run with `--full`; "
    "docs/lqg.md holds their output.")


def report_progress(progress, text):
    """Print ``text`` with the seconds since the report began to stderr, if ``progress``.

    Parameters
    ----------
    progress : bool
        Whether to print.
    text : str
        The step.
    """
    if progress:
        print(f"design_report: {text} ({time.perf_counter() - _T0:.1f} s)", file=sys.stderr,
              flush=True)


_T0 = time.perf_counter()
