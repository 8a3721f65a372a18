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


#: Drake schemes without error control: they run at ``max_step``.
FIXED_STEP_SCHEMES = ("explicit_euler", "runge_kutta2", "semi_explicit_euler")


class SimulationDivergedError(RuntimeError):
    """The closed loop left its bounds, produced a non-finite state, or ran
    past its wall-clock budget."""


@dataclass
class SimulationSettings:
    """How to integrate.

    ``duration`` simulated s; ``integrator`` a Drake scheme name
    (``GetIntegrationSchemes()``); ``accuracy`` the target accuracy of an
    error-controlled scheme; ``event_accuracy`` the Context accuracy Drake
    isolates witness events (friction reversals) with: a window of
    ``0.01 x event_accuracy`` s (1 us by default; a reversal isolated that
    closely moves the torque by ~1e-8 Tc at the report's jitter);
    ``max_step`` s (the step of a fixed-step scheme); ``log_period`` s; ``error_bound`` rad, the elevation error
    past which the run is stopped as diverged; ``max_wall_seconds`` s.
    """

    duration: float = 2.0
    accuracy: float = 1e-6
    integrator: str = "runge_kutta3"
    event_accuracy: float = 1e-4
    max_step: float = 1e-3
    log_period: float = 1e-3
    error_bound: float = 0.1
    max_wall_seconds: float = 600.0

    def validate(self) -> None:
        from pydrake.systems.analysis import GetIntegrationSchemes
        if self.integrator not in GetIntegrationSchemes():
            raise ValueError(f"settings.integrator: unknown scheme {self.integrator!r} "
                             f"(one of {', '.join(GetIntegrationSchemes())})")
        for name, rule in (("duration", "positive"), ("accuracy", "positive"),
                           ("event_accuracy", "positive"),
                           ("max_step", "positive"),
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
             settings: SimulationSettings | None = None) -> SimulationResult:
    """Simulate the closed loop from rest under the elevation input.

    ``controller``: see :func:`make_controller`. With ``friction="linear"``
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
    gree = b.AddNamedSystem("gree", build_gree_diagram(p, controller=ctrl,
                                                       **asdict(opts)))
    eps_port = b.AddNamedSystem("elevation_source",
                                ElevationSource(elev)).get_output_port()
    b.Connect(eps_port, gree.GetInputPort("elevation"))
    vib = b.AddNamedSystem("no_vibration", ConstantVectorSource(np.zeros(2)))
    b.Connect(vib.get_output_port(), gree.GetInputPort("base_vibration"))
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

    def monitor(root_context):
        x = root_context.get_continuous_state_vector().CopyToVector()
        t = root_context.get_time()
        if not np.all(np.isfinite(x)):
            return EventStatus.Failed(diagram, f"non-finite state at t = {t:.6g} s")
        e = err_port.Eval(gree.GetMyContextFromRoot(root_context))[0]
        if abs(e) > st.error_bound:
            return EventStatus.Failed(
                diagram, f"elevation error {e:.4g} rad exceeds the bound "
                f"{st.error_bound:g} rad at t = {t:.6g} s")
        if time.monotonic() - wall0 > st.max_wall_seconds:
            return EventStatus.Failed(
                diagram, f"wall-clock budget of {st.max_wall_seconds:g} s "
                f"exceeded at t = {t:.6g} s")
        return EventStatus.Succeeded()

    sim.set_monitor(monitor)
    try:
        sim.Initialize()         # the monitor runs here too
        sim.AdvanceTo(st.duration)
    except RuntimeError as e:
        msg = str(e)
        m = re.search(r'failed with message: "(.*)"', msg, re.S)
        reason = m.group(1) if m else msg
        raise SimulationDivergedError(
            f"simulation stopped: {reason}. Model {asdict(opts)} with "
            f"{_describe(ctrl)}; check the closed-loop poles with "
            "gree_drake.analysis.closed_loop_poles (the report's PID is "
            "unstable on the full model).") from None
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
        "model": asdict(opts),
        "params": _params_summary(p),
        "controller": _describe(ctrl),
        "elevation": asdict(elev),
        "integrator": st.integrator,
        "accuracy": st.accuracy if error_controlled else None,
        "event_accuracy": st.event_accuracy,
        "max_step_s": st.max_step,
        "duration_s": st.duration,
        "peak_error_mdeg": float(np.max(np.abs(err)) * RAD_TO_MDEG),
        "rms_error_mdeg": float(np.sqrt(np.mean(err ** 2)) * RAD_TO_MDEG),
        "peak_motor_voltage_V": float(np.max(np.abs(signals["motor_voltage"]))),
        "peak_motor_current_A": float(np.max(np.abs(signals["motor_current"]))),
        "friction_reversals": reversals,
        "integrator_steps": int(integ.get_num_steps_taken()),
        "derivative_evaluations": int(integ.get_num_derivative_evaluations()),
        "wall_time_s": wall,
        "real_time_factor": st.duration / wall if wall > 0 else math.inf,
    }
    return SimulationResult(t=t, eps=eps_data.data()[0], signals=signals,
                            summary=summary)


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


def write_outputs(result: SimulationResult, out_dir: str) -> None:
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(result.summary, f, indent=2)
    with open(os.path.join(out_dir, "timeseries.csv"), "w", newline="",
              encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["time_s", "eps_rad"] + [col for _, col in LOGGED])
        cols = [result.signals[port] for port, _ in LOGGED]
        for k in range(len(result.t)):
            w.writerow([f"{result.t[k]:.9g}", f"{result.eps[k]:.12g}"]
                       + [f"{c[k]:.9g}" for c in cols])


def _table(summary: dict) -> str:
    rows = [("model", ", ".join(f"{k}={v}" for k, v in summary["model"].items())),
            ("controller", summary["controller"]),
            ("elevation", "eps0 = {:.4g} deg, jitter {:.3g} rad at {:.3g} Hz".format(
                math.degrees(summary["elevation"]["eps0"]),
                summary["elevation"]["jitter_amplitude"],
                summary["elevation"]["jitter_hz"])),
            ("duration", f"{summary['duration_s']:g} s"),
            ("peak error", f"{summary['peak_error_mdeg']:.4g} mdeg"),
            ("rms error", f"{summary['rms_error_mdeg']:.4g} mdeg"),
            ("peak motor voltage", f"{summary['peak_motor_voltage_V']:.4g} V"),
            ("peak motor current", f"{summary['peak_motor_current_A']:.4g} A"),
            ("friction reversals", str(summary["friction_reversals"])),
            ("integrator", f"{summary['integrator']}, accuracy {summary['accuracy']}, "
                           f"{summary['integrator_steps']} steps"),
            ("wall time", f"{summary['wall_time_s']:.3g} s "
                          f"({summary['real_time_factor']:.3g}x real time)")]
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m gree_drake.simulate",
        description="Simulate the GREE closed loop under elevation jitter and "
                    "report the elevation error.")
    ap.add_argument("--params", metavar="FILE.yaml",
                    help="GREE parameters (Tables 1-2 by default)")
    ap.add_argument("--fidelity", choices=("reduced", "full"), default="reduced")
    ap.add_argument("--sensor", choices=("ideal", "physical"), default="ideal")
    ap.add_argument("--back-emf", choices=("relative", "absolute"),
                    default="relative")
    ap.add_argument("--friction", choices=FRICTION_MODELS, default="linear")
    ap.add_argument("--rotor", choices=ROTOR_MODELS, default="one_body")
    ap.add_argument("--compensation", choices=("none", "lever_arm"), default="none")
    ap.add_argument("--controller", choices=("pid", "lead_pid"), default="pid",
                    help="the report's PID or the full-model lead PID")
    ap.add_argument("--pid-hz", type=float, nargs=3, metavar=("F1", "F2", "F3"),
                    default=(0.01, 500.0, 500.0),
                    help="Eq. 12 closed-loop break frequencies, Hz")
    ap.add_argument("--elevation-deg", type=float, default=45.0)
    ap.add_argument("--jitter-rad", type=float, default=1e-4,
                    help="elevation jitter amplitude, rad")
    ap.add_argument("--jitter-hz", type=float, default=20.0)
    ap.add_argument("--duration", type=float, default=2.0, help="simulated s")
    ap.add_argument("--accuracy", type=float, default=1e-6)
    ap.add_argument("--out", default="gree_out", help="output folder")
    a = ap.parse_args(argv)
    try:
        p = GreeParams.from_yaml(a.params) if a.params else GreeParams()
        ctrl = (design_pid(p, a.pid_hz) if a.controller == "pid"
                else design_lead_pid(p, a.pid_hz))
        result = simulate(
            p, ctrl, ModelOptions(fidelity=a.fidelity, sensor=a.sensor,
                                  back_emf=a.back_emf, friction=a.friction,
                                  rotor=a.rotor, compensation=a.compensation),
            ElevationInput(eps0=math.radians(a.elevation_deg),
                           jitter_amplitude=a.jitter_rad, jitter_hz=a.jitter_hz),
            SimulationSettings(duration=a.duration, accuracy=a.accuracy))
    except (ValueError, SimulationDivergedError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    write_outputs(result, a.out)
    print(_table(result.summary))
    print(f"wrote {os.path.join(a.out, 'summary.json')} and "
          f"{os.path.join(a.out, 'timeseries.csv')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
