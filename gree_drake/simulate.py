"""Closed-loop simulation of the GREE, and the ``python -m gree_drake.simulate`` command.

The elevation input is an :class:`gree_drake.sources.ElevationInput`
(constant elevation or a constant rate, a smooth step, sinusoidal jitter); the
base vibration is zero (antenna vibration records and the report's Section
IV scenarios are still to come).

A Drake simulator monitor checks every step: all states finite, the
elevation error within ``error_bound`` rad, and wall time within
``max_wall_seconds``. An unstable loop (for example the report's PID on the
full Fig. 7 model) therefore stops with :class:`SimulationDivergedError`
naming the time and the reason, instead of hanging or returning NaN.

Outputs of the command (``--out``, default ``./gree_out/``):

- ``summary.json``: model options, PID gains, integrator and accuracy,
  duration, peak and rms elevation error (mdeg), peak motor voltage and
  current, wall time and real-time factor;
- ``timeseries.csv``: SI columns with units in the header.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from .diagram import ModelOptions, build_gree_diagram
from .lead_pid import LeadPid, LeadPidDesign, design_lead_pid
from .sources import ElevationInput, ElevationSource
from .vibration import UNITS, vibration_source
from .friction import FRICTION_MODELS
from .rotor import ROTOR_MODELS
from .params import GreeParams, _check_value
from .pid import Pid, PidGains, design_pid

RAD_TO_MDEG = 180.0 / math.pi * 1e3

#: Logged diagram outputs and their CSV column names (SI units).
LOGGED = (("encoder_angle", "encoder_rad"),
          ("elevation_error", "error_rad"),
          ("motor_voltage", "motor_voltage_V"),
          ("motor_current", "motor_current_A"),
          ("accelerometer_voltage", "accelerometer_V"),
          ("friction_torque", "friction_torque_Nm"))


#: The simulator monitor checks output bounds and wall time every this many steps.
MONITOR_STRIDE = 8

#: Drake schemes without error control: they run at ``max_step``.
FIXED_STEP_SCHEMES = ("explicit_euler", "runge_kutta2", "semi_explicit_euler")


class SimulationDivergedError(RuntimeError):
    """The closed loop left its bounds, produced a non-finite state, or ran
    past its wall-clock budget. ``result`` holds what was simulated until then;
    ``reason`` is ``"diverged"`` or ``"wall_budget"``."""

    def __init__(self, message, result=None, reason="diverged"):
        super().__init__(message)
        self.result = result
        self.reason = reason


@dataclass
class SimulationSettings:
    """How to integrate.

    ``duration`` simulated s; ``integrator`` a Drake scheme name
    (``GetIntegrationSchemes()``); ``accuracy`` the target accuracy of an
    error-controlled scheme (the default 1e-7 resolves the paper scenario's
    error to better than 1e-3 mdeg, ``tests/test_scenarios.py``); ``event_accuracy`` the Context accuracy Drake
    isolates witness events (friction reversals) with: a window of
    ``0.01 x event_accuracy`` s (1 us by default; with it the hybrid and
    continuous friction models agree within 1e-6 Tc in the closed loop,
    ``tests/test_simulate.py``);
    ``max_step`` s (the step of a fixed-step scheme); ``log_period`` s; ``error_bound`` rad, the elevation error
    past which the run is stopped as diverged; ``current_bound`` A, the
    motor current likewise (a runaway loop shows there first);
    ``max_wall_seconds`` s; ``fast_path``: run the blocks compiled to Drake
    C++ primitives (:mod:`gree_drake.fast`; with continuous friction the
    whole loop is one C++ system) instead of the Python blocks; the same
    trajectories to 1e-9 rad (``tests/test_fast.py``).
    """

    duration: float = 3.0
    accuracy: float = 1e-7
    integrator: str = "runge_kutta3"
    event_accuracy: float = 1e-4
    max_step: float = 1e-3
    log_period: float = 1e-3
    error_bound: float = 0.1
    current_bound: float = 100.0
    max_wall_seconds: float = 600.0
    fast_path: bool = True

    def validate(self) -> None:
        from pydrake.systems.analysis import GetIntegrationSchemes
        if self.integrator not in GetIntegrationSchemes():
            raise ValueError(f"settings.integrator: unknown scheme {self.integrator!r} "
                             f"(one of {', '.join(GetIntegrationSchemes())})")
        for name, rule in (("duration", "positive"), ("accuracy", "positive"),
                           ("event_accuracy", "positive"),
                           ("max_step", "positive"), ("current_bound", "positive"),
                           ("log_period", "positive"), ("error_bound", "positive"),
                           ("max_wall_seconds", "positive")):
            _check_value(f"settings.{name}", getattr(self, name), rule)


@dataclass
class SimulationResult:
    """Logged signals (SI) and summary figures of one run."""

    t: np.ndarray
    eps: np.ndarray
    signals: dict
    summary: dict = field(default_factory=dict)


def make_controller(params: GreeParams, controller=None):
    """A controller System from a spec: ``None`` (the report's PID, Eq. 12),
    ``PidGains`` or a 3-tuple, a :class:`LeadPidDesign`, the names
    ``"pid"`` / ``"lead_pid"`` (their default designs), or a System."""
    if controller is None or controller == "pid":
        return Pid(design_pid(params))
    if controller == "lead_pid":
        return LeadPid(design_lead_pid(params))
    if isinstance(controller, LeadPidDesign):
        return LeadPid(controller)
    if isinstance(controller, (PidGains, tuple, list)):
        return Pid(PidGains(*controller))
    if isinstance(controller, str):
        raise ValueError(f"controller: unknown {controller!r} (one of pid, lead_pid)")
    return controller


def simulate(params: GreeParams | None = None, controller=None,
             options: ModelOptions | None = None,
             elevation: ElevationInput | None = None,
             settings: SimulationSettings | None = None,
             vibration=None, progress: bool = False) -> SimulationResult:
    """Simulate the closed loop from rest under the elevation input.

    ``controller``: see :func:`make_controller`; ``vibration``: a
    :class:`gree_drake.vibration.VibrationRecord` for the ``base_vibration``
    input (None: no vibration); ``progress``: draw a progress bar on stderr
    once the run has taken 2 s. With ``friction="linear"``
    the spring's rest angle is set to ``eps0``: the bearing is relaxed where
    the run starts (Eq. 9 is a linearization about the friction state, not a
    spring to the housing's zero).
    """
    p = (GreeParams() if params is None else params).copy()
    opts = ModelOptions() if options is None else options
    elev = ElevationInput() if elevation is None else elevation
    st = SimulationSettings() if settings is None else settings
    p.validate(), opts.validate(), elev.validate(), st.validate()
    if opts.friction == "linear":
        p.friction.spring_rest_angle = elev.eps0
    ctrl = make_controller(p, controller)

    b = DiagramBuilder()
    gree_sys = build_gree_diagram(p, controller=ctrl, fast=bool(st.fast_path),
                                  **asdict(opts))
    if st.fast_path:
        # With continuous friction the whole loop is one C++ SymbolicVectorSystem.
        from .fast import monolithic
        gree_sys = monolithic(gree_sys, "GREE")
    gree = b.AddNamedSystem("gree", gree_sys)
    if st.fast_path:
        from .fast import elevation_source
        eps_sys = elevation_source(elev)
    else:
        eps_sys = ElevationSource(elev)
    eps_port = b.AddNamedSystem("elevation_source", eps_sys).get_output_port()
    b.Connect(eps_port, gree.GetInputPort("elevation"))
    if vibration is None:
        vib = b.AddNamedSystem("no_vibration", ConstantVectorSource(np.zeros(2)))
    else:
        vib = b.AddNamedSystem("vibration", vibration_source(vibration))
    b.Connect(vib.get_output_port(), gree.GetInputPort("base_vibration"))
    vib_log = b.AddNamedSystem("log_vibration", VectorLogSink(2, st.log_period))
    b.Connect(vib.get_output_port(), vib_log.get_input_port())
    logs = {}
    for port, _ in LOGGED:
        sink = b.AddNamedSystem(f"log_{port}", VectorLogSink(1, st.log_period))
        b.Connect(gree.GetOutputPort(port), sink.get_input_port())
        logs[port] = sink
    eps_log = b.AddNamedSystem("log_elevation", VectorLogSink(3, st.log_period))
    b.Connect(eps_port, eps_log.get_input_port())
    diagram = b.Build()

    sim = Simulator(diagram)
    ResetIntegratorFromFlags(sim, st.integrator, st.max_step)
    integ = sim.get_mutable_integrator()
    error_controlled = st.integrator not in FIXED_STEP_SCHEMES
    if error_controlled:
        integ.set_target_accuracy(st.accuracy)
    ctx = sim.get_mutable_context()
    # The witness isolation of friction reversals needs the context's accuracy
    # under an error-controlled integrator; it sets the isolation window only.
    ctx.SetAccuracy(st.event_accuracy)
    # The default context is the start: at rest with theta1 = 0, the rotor
    # hanging level and the encoder reading eps0.

    wall0 = time.monotonic()
    err_port = gree.GetOutputPort("elevation_error")
    cur_port = gree.GetOutputPort("motor_current")
    bar = _ProgressBar(st.duration, wall0) if progress else None

    calls = [0]

    def monitor(root_context):
        x = root_context.get_continuous_state_vector().CopyToVector()
        t = root_context.get_time()
        if bar is not None:
            bar.update(t)
        if not np.all(np.isfinite(x)):
            return EventStatus.Failed(diagram, f"non-finite state at t = {t:.6g} s")
        # The state's finiteness every step; the output bounds and the wall
        # clock every MONITOR_STRIDE-th step (a port evaluation costs about as
        # much as a step of the compiled loop; a runaway grows over many steps).
        calls[0] += 1
        if (calls[0] - 1) % MONITOR_STRIDE:
            return EventStatus.Succeeded()
        e = err_port.Eval(gree.GetMyContextFromRoot(root_context))[0]
        if abs(e) > st.error_bound:
            return EventStatus.Failed(
                diagram, f"elevation error {e:.4g} rad exceeds the bound "
                f"{st.error_bound:g} rad at t = {t:.6g} s")
        i = cur_port.Eval(gree.GetMyContextFromRoot(root_context))[0]
        if abs(i) > st.current_bound:
            return EventStatus.Failed(
                diagram, f"motor current {i:.4g} A exceeds the bound "
                f"{st.current_bound:g} A at t = {t:.6g} s")
        if time.monotonic() - wall0 > st.max_wall_seconds:
            return EventStatus.Failed(
                diagram, f"wall-clock budget of {st.max_wall_seconds:g} s "
                f"exceeded at t = {t:.6g} s")
        return EventStatus.Succeeded()

    sim.set_monitor(monitor)
    failure = None
    try:
        sim.Initialize()         # the monitor runs here too
        sim.AdvanceTo(st.duration)
    except RuntimeError as e:
        msg = str(e)
        m = re.search(r'failed with message: "(.*)"', msg, re.S)
        failure = m.group(1) if m else msg
    finally:
        if bar is not None:
            bar.close()
    wall = time.monotonic() - wall0

    eps_data = eps_log.FindLog(ctx)
    t = eps_data.sample_times()
    signals = {port: logs[port].FindLog(ctx).data()[0] for port, _ in LOGGED}
    err = signals["elevation_error"]
    reversals = None
    if gree.HasOutputPort("friction_reversals"):
        reversals = int(gree.GetOutputPort("friction_reversals").Eval(
            gree.GetMyContextFromRoot(ctx))[0])
    summary = {
        "status": "ok" if failure is None else (
            "wall_budget" if "wall-clock" in failure else "diverged"),
        "message": failure,
        "simulated_s": float(ctx.get_time()),
        "model": asdict(opts),
        "params": _params_summary(p),
        "controller": _describe(ctrl),
        "elevation": asdict(elev),
        "integrator": st.integrator,
        "accuracy": st.accuracy if error_controlled else None,
        "event_accuracy": st.event_accuracy,
        "max_step_s": st.max_step,
        "duration_s": st.duration,
        "peak_error_mdeg": _peak(err) * RAD_TO_MDEG,
        "rms_error_mdeg": _rms(err) * RAD_TO_MDEG,
        "peak_motor_voltage_V": _peak(signals["motor_voltage"]),
        "peak_motor_current_A": _peak(signals["motor_current"]),
        "vibration": None if vibration is None else {
            "source": vibration.source, "rms_m_s2": list(vibration.rms())},
        "friction_reversals": reversals,
        "integrator_steps": int(integ.get_num_steps_taken()),
        "derivative_evaluations": int(integ.get_num_derivative_evaluations()),
        "wall_time_s": wall,
        "real_time_factor": (float(ctx.get_time()) / wall if wall > 0 else None),
    }
    signals["vibration_ax"], signals["vibration_ay"] = vib_log.FindLog(ctx).data()
    result = SimulationResult(t=t, eps=eps_data.data()[0], signals=signals,
                              summary=summary)
    if failure is not None:
        raise SimulationDivergedError(
            f"simulation stopped: {failure}. Model {asdict(opts)} with "
            f"{_describe(ctrl)}. Likely cause: an unstable closed loop (check "
            "gree_drake.analysis.closed_loop_poles; the report's PID is unstable on "
            "the full model) or, with the physical sensor, an apparent tilt the "
            "loop follows (l0 eps'' / g).", result=result,
            reason=summary["status"])
    return result


def _peak(x) -> float | None:
    return float(np.max(np.abs(x))) if len(x) else None


def _rms(x) -> float | None:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else None


class _ProgressBar:
    """A one-line progress bar on stderr, shown once a run takes 2 s."""

    def __init__(self, duration, wall0):
        self.duration, self.wall0, self.last, self.shown = duration, wall0, 0.0, False

    def update(self, t):
        now = time.monotonic()
        if now - self.wall0 < 2.0 or now - self.last < 0.2:
            return
        self.last, self.shown = now, True
        frac = min(max(float(t) / self.duration, 0.0), 1.0)
        n = int(30 * frac)
        sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%  "
                         f"t = {float(t):.3f} s  wall {now - self.wall0:.0f} s")
        sys.stderr.flush()

    def close(self):
        if self.shown:
            sys.stderr.write("\n")


def _describe(ctrl) -> str:
    if isinstance(ctrl, Pid):
        return "PID " + ", ".join(f"{k}={v:.6g}" for k, v in ctrl.gains._asdict().items())
    if isinstance(ctrl, LeadPid):
        g = ctrl.design.gains
        leads = "; ".join(f"({z:.6g}, {p:.6g})" for z, p in ctrl.design.leads)
        return (f"lead PID b1={g.b1:.6g}, b0={g.b0:.6g}, b_minus1={g.b_minus1:.6g}, "
                f"lead (zero, pole) rad/s {leads}")
    return type(ctrl).__name__


def _params_summary(p: GreeParams) -> dict:
    from .params import to_dict
    d = to_dict(p)
    d["motor"]["voltage_limit"] = (None if math.isinf(p.motor.voltage_limit)
                                   else p.motor.voltage_limit)
    return d


NPZ_ROWS = 200_000
"""Runs logging more rows than this write ``timeseries.npz`` instead of CSV."""

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_WALL_BUDGET = 0, 2, 3, 4


def scenario_controller_design(sc, params: GreeParams):
    """The controller design a scenario names: the report's PID (Eq. 12) or
    the lead PID, at the scenario's break frequencies."""
    if sc.controller.kind == "pid":
        return design_pid(params, sc.controller.f_hz)
    return design_lead_pid(params, sc.controller.f_hz)


def run_scenario(sc, progress: bool = False) -> SimulationResult:
    """Simulate a :class:`gree_drake.scenarios.Scenario` (already validated).

    Raises :class:`SimulationDivergedError` (with the partial result) if the
    monitor stops the run, ``ValueError`` for bad inputs.
    """
    p = sc.params.copy()
    ctrl = scenario_controller_design(sc, p)
    st = sc.settings
    vib = scenario_vibration(sc)
    result = simulate(p, ctrl, sc.model, sc.track.elevation_input(), st,
                      vibration=vib, progress=progress)
    result.summary = _with_scenario(result.summary, sc)
    return result


def scenario_vibration(sc):
    """The vibration record a scenario runs with (None for ``kind: none``): the
    synthetic one covers the run's duration plus two log periods."""
    from .vibration import load_vibration

    if sc.vibration.kind == "synthetic":
        rec = sc.vibration.synthetic.record(sc.settings.duration
                                            + 2 * sc.settings.log_period)
    elif sc.vibration.kind == "file":
        rec = load_vibration(sc.vibration.file, sc.vibration.unit)
    else:
        return None
    T = sc.vibration.fade_in_time
    if T > 0:
        from .sources import fade_window
        w = np.array([fade_window(t - rec.t[0], T)[0] for t in rec.t])
        rec = type(rec)(rec.t, rec.ax * w, rec.ay * w, source=rec.source
                        + f", faded in over {T:g} s")
    return rec


def _with_scenario(summary: dict, sc) -> dict:
    return {"scenario": sc.name, "description": sc.description,
            "assumptions": list(sc.assumptions), **summary}


def write_outputs(result: SimulationResult, out_dir: str, scenario=None) -> list:
    """summary.json, timeseries.csv (or .npz), response.png and config.yaml."""
    os.makedirs(out_dir, exist_ok=True)
    written = []
    path = os.path.join(out_dir, "summary.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(result.summary, f, indent=2)
    written.append(path)
    cols = {"time_s": result.t, "eps_rad": result.eps}
    cols.update({col: result.signals[port] for port, col in LOGGED})
    if len(result.t) > NPZ_ROWS:
        path = os.path.join(out_dir, "timeseries.npz")
        np.savez_compressed(path, **cols)
    else:
        path = os.path.join(out_dir, "timeseries.csv")
        with open(path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(list(cols))
            for k in range(len(result.t)):
                w.writerow([repr(float(c[k])) for c in cols.values()])
    written.append(path)
    written.append(_response_plot(result, os.path.join(out_dir, "response.png")))
    if scenario is not None:
        path = os.path.join(out_dir, "config.yaml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(scenario.to_yaml())
        written.append(path)
    return written


def _response_plot(result: SimulationResult, path: str) -> str:
    """Fig. 13 style: the disturbance above, the elevation error (mdeg) below."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = result.t
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    if len(t):
        ax1.plot(t, (result.eps - result.eps[0]) * 1e3, lw=0.8, label="elevation eps - eps(0), mrad")
        ax1b = ax1.twinx()
        ax1b.plot(t, result.signals["vibration_ax"], lw=0.6, color="C1", alpha=0.8,
                  label="vibration x (down), m/s^2")
        ax1b.plot(t, result.signals["vibration_ay"], lw=0.6, color="C2", alpha=0.8,
                  label="vibration y (horizontal), m/s^2")
        ax1b.set_ylabel("vibration, m/s^2")
        ax1b.legend(loc="upper right", fontsize=7)
        ax2.plot(t, result.signals["elevation_error"] * RAD_TO_MDEG, lw=0.8, color="k")
    s = result.summary
    ax1.set_ylabel("elevation, mrad")
    ax1.legend(loc="upper left", fontsize=7)
    ax1.set_title(f"scenario {s.get('scenario', '?')}: disturbance")
    ax2.set_ylabel("elevation error, mdeg")
    ax2.set_xlabel("time, s")
    peak = s.get("peak_error_mdeg")
    ax2.set_title("GREE elevation error" + (f" (peak {peak:.3g} mdeg)" if peak else "")
                  + ("" if s.get("status") == "ok" else f" - run {s.get('status')}"))
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _table(summary: dict) -> str:
    rows = [("scenario", summary.get("scenario", "")),
            ("model", ", ".join(f"{k}={v}" for k, v in summary["model"].items())),
            ("controller", summary["controller"]),
            ("simulated", f"{summary['simulated_s']:.4g} of {summary['duration_s']:g} s"
                          f" ({summary['status']})"),
            ("peak error", f"{summary['peak_error_mdeg']:.4g} mdeg"),
            ("rms error", f"{summary['rms_error_mdeg']:.4g} mdeg"),
            ("peak motor voltage", f"{summary['peak_motor_voltage_V']:.4g} V"),
            ("peak motor current", f"{summary['peak_motor_current_A']:.4g} A"),
            ("friction reversals", str(summary["friction_reversals"])),
            ("integrator", f"{summary['integrator']}, accuracy {summary['accuracy']}, "
                           f"{summary['integrator_steps']} steps"),
            ("wall time", f"{summary['wall_time_s']:.3g} s"
                          + (f" ({summary['real_time_factor']:.3g}x real time)"
                             if summary["real_time_factor"] else ""))]
    w = max(len(k) for k, _ in rows)
    out = "\n".join(f"{k:<{w}}  {v}" for k, v in rows)
    if summary.get("assumptions"):
        out += "\nrests on:\n" + "\n".join(f"  - {a}" for a in summary["assumptions"])
    return out


def main(argv=None) -> int:
    from . import scenarios as scn

    ap = argparse.ArgumentParser(
        prog="python -m gree_drake.simulate",
        description="Simulate the GREE on an antenna (the report's Section IV) and "
                    "report how well it reads elevation. Exit codes: 0 done, 2 bad "
                    "input, 3 diverged, 4 wall-clock budget exceeded (3 and 4 still "
                    "write what was simulated).")
    ap.add_argument("--scenario", choices=tuple(scn.SCENARIOS), default=None,
                    help="built-in scenario (default: paper, or the config's name)")
    ap.add_argument("--config", metavar="FILE.yaml",
                    help="scenario YAML: any subset of the keys of config.yaml, on "
                         "top of the scenario it names or --scenario")
    ap.add_argument("--duration", type=float, metavar="S", help="simulated seconds")
    ap.add_argument("--vibration", metavar="FILE",
                    help="vibration record (CSV or NPZ: time, ax, ay)")
    ap.add_argument("--vibration-unit", choices=tuple(UNITS), default=None,
                    help="unit of the record's ax, ay (default m/s^2)")
    ap.add_argument("--seed", type=int, metavar="N", help="synthetic vibration seed")
    ap.add_argument("--out", default="gree_out", metavar="DIR",
                    help="output folder (default ./gree_out)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    try:
        base = a.scenario or "paper"
        if a.config:
            with open(a.config, encoding="utf-8") as f:
                text = f.read()
            sc = scn.from_yaml_string(text, base=a.scenario)
        else:
            sc = scn.scenario(base)
        if a.duration is not None:
            sc.settings.duration = a.duration
        if a.seed is not None:
            sc.vibration.synthetic.seed = a.seed
        if a.vibration:
            sc.vibration.kind, sc.vibration.file = "file", a.vibration
        if a.vibration_unit:
            sc.vibration.unit = a.vibration_unit
        sc.validate()
        if sc.vibration.kind == "file":      # check the record before anything runs
            from .vibration import load_vibration
            load_vibration(sc.vibration.file, sc.vibration.unit)
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    code = EXIT_OK
    try:
        result = run_scenario(sc, progress=not a.quiet and sys.stderr.isatty())
    except SimulationDivergedError as e:
        result = e.result
        result.summary = _with_scenario(result.summary, sc)
        print(f"error: {e}", file=sys.stderr)
        code = EXIT_WALL_BUDGET if e.reason == "wall_budget" else EXIT_DIVERGED
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    written = write_outputs(result, a.out, sc)
    print(_table(result.summary))
    print("wrote " + ", ".join(written))
    return code


if __name__ == "__main__":
    sys.exit(main())
