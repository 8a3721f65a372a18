"""How a run is assembled: the GREE (on the fast path the fast realization a
user embeds too), its sources and one logger (:class:`GreeAssembly`), and the
result a finished or stopped run gives back."""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Multiplexer, VectorLogSink

from ..blocks.friction import count_reversals
from ..blocks.sources import ElevationSource
from ..diagram.build import build_gree_diagram, is_sampled
from ..diagram.elevation import connect_elevation
from ..diagram.compile import elevation_source
from ..diagram.flat import DAHL_FORM, continuous_form
from ..params import GreeParams, to_dict
from ..units import RAD_TO_MDEG
from .settings import LOGGED, SimulationResult
from .playback import vibration_source


class GreeAssembly:
    """The run's diagram: the GREE, its sources and one logger of every logged signal.

    On the fast path the GREE is the fast realization a user embeds too
    (``build_gree_diagram(..., execution="monolithic")``,
    :mod:`gree_drake.diagram.flat`): the continuous loop one C++ system, the
    hybrid friction as its continuous form (Dahl with ``i = 1``,
    :data:`DAHL_FORM`; between reversals the two are the same equation,
    docs/errata.md, and ``tests/test_hybrid_fast.py`` checks it against the
    hybrid model on every rotor and sensor option), a sampled controller in
    C++ and, with ``settings.sensor_substeps``, the accelerometer sampled
    exactly. Off it, the Python blocks.

    Parameters
    ----------
    p : GreeParams
        The run's parameters.
    opts : ModelOptions
        Its model options.
    elev : ElevationInput
        Its elevation input.
    st : SimulationSettings
        Its settings.
    ctrl : System
        The realized controller.
    vibration : VibrationRecord or None
        The base vibration.
    design : optional
        The controller's design (a sampled LQG's, to realize it compiled).
    """

    def __init__(self, p, opts, elev, st, ctrl, vibration, design=None):
        b = DiagramBuilder()
        fast = st.execution == "monolithic"
        self.sensor_substeps = (st.sensor_substeps if fast and is_sampled(ctrl) and (
            opts.bodies, opts.fidelity, opts.compensation) == ("one_body", "full", "none")
            else 0)
        own = fast and is_sampled(ctrl) and hasattr(design, "realize_compiled")
        gree_sys = build_gree_diagram(
            p, controller=design if own else ctrl, options=opts,
            execution="monolithic" if fast else "python",
            sensor_substeps=self.sensor_substeps, check_stability=False)
        # the fast realization has no reversal memory; its fallback (a user's
        # controller without symbolic form) keeps the blocks and their memory
        self.dahl_form = (fast and continuous_form(p, opts)[0]
                          and not gree_sys.HasOutputPort("friction_reversals"))
        self.realization = getattr(gree_sys, "realization", "plain")
        self.deadband = p.friction.reversal_rate_deadband
        self.gree = gree = b.AddNamedSystem("gree", gree_sys)
        eps = b.AddNamedSystem("elevation_source", elevation_source(elev) if fast
                               else ElevationSource(elev)).get_output_port()
        connect_elevation(b, eps, gree)
        self.vibration = vibration
        vib = (ConstantVectorSource(np.zeros(2)) if vibration is None
               else vibration_source(vibration))
        vib = b.AddNamedSystem("vibration", vib).get_output_port()
        b.Connect(vib, gree.GetInputPort("base_vibration"))
        sources = ([gree.GetOutputPort(port) for port, _ in LOGGED]
                   + [gree.GetOutputPort("relative_speed"), eps, vib])
        mux = b.AddNamedSystem("logged", Multiplexer([s.size() for s in sources]))
        for i, src in enumerate(sources):
            b.Connect(src, mux.get_input_port(i))
        self.log = b.AddNamedSystem("log", VectorLogSink(mux.get_output_port().size(),
                                                          st.log_period))
        b.Connect(mux.get_output_port(), self.log.get_input_port())
        self.diagram = b.Build()

    def logged_rows(self):
        """``(log sink, {signal: its row})`` of the bounded signals, for the
        monitor's scan of the log."""
        names = [port for port, _ in LOGGED]
        return self.log, {n: names.index(n) for n in ("elevation_error", "motor_current")}

    def result(self, sim, failure, wall, p, opts, elev, st, label) -> SimulationResult:
        """What the logger holds, and the run's summary."""
        ctx = sim.get_context()
        log = self.log.FindLog(ctx)
        data, times, n = log.data(), log.sample_times(), len(LOGGED)
        if (failure is not None and failure.status in ("diverged", "saturated")
                and (not len(times) or ctx.get_time() > times[-1])):
            # the stopped state's row: what the monitor stopped it for, which
            # the log (every log_period) may not hold yet (not after a wall
            # budget or Ctrl-C: a block that hung there would hang again)
            try:
                last = self.log.get_input_port().Eval(self.log.GetMyContextFromRoot(ctx))
            except Exception:      # noqa: BLE001 -- a block that fails again: no row
                last = None
            if last is not None:
                data = np.column_stack([data, last])
                times = np.append(times, ctx.get_time())
        signals = {port: data[i] for i, (port, _) in enumerate(LOGGED)}
        signals["vibration_ax"], signals["vibration_ay"] = data[n + 4], data[n + 5]
        gree_ctx = self.gree.GetMyContextFromRoot(ctx)
        if self.dahl_form:
            reversals = count_reversals(data[n], self.deadband)
        elif self.gree.HasOutputPort("friction_reversals"):
            reversals = int(self.gree.GetOutputPort("friction_reversals").Eval(gree_ctx)[0])
        else:
            reversals = None
        return _result(sim, failure, wall, p, opts, elev, st, label, times,
                       data[n + 1], signals, reversals, self.vibration, self.dahl_form,
                       self.realization, self.sensor_substeps)


def _result(sim, failure, wall, p, opts, elev, st, label, t, eps, signals, reversals,
            vibration, dahl_form, realization, sensor_substeps=0) -> SimulationResult:
    """The run's result: its logged signals and summary (the log up to its
    first non-finite row: a run that diverged between two checks of the
    monitor keeps what it computed before)."""
    ctx = sim.get_context()
    finite = np.all(np.isfinite(np.vstack([eps] + list(signals.values()))), axis=0)
    dropped = int(len(finite) - np.argmin(finite)) if not np.all(finite) else 0
    if dropped:
        keep = len(finite) - dropped
        t, eps = t[:keep], eps[:keep]
        signals = {k: v[:keep] for k, v in signals.items()}
    integ = sim.get_integrator()
    err = signals["elevation_error"]
    summary = {
        "status": "ok" if failure is None else failure.status,
        "message": None if failure is None else failure.message,
        "simulated_s": float(ctx.get_time()),
        "model": asdict(opts),
        "friction_form": (DAHL_FORM if dahl_form else opts.friction),
        "realization": realization,
        "monitor": st.monitor,
        "params": _params_summary(p),
        "controller": label,
        "elevation": asdict(elev),
        "integrator": st.integrator,
        "error_controlled": st.error_controlled,
        "accuracy": st.accuracy if st.error_controlled else None,
        "sensor_substeps": sensor_substeps or None,       # as applied
        "event_accuracy": st.event_accuracy,
        "max_step_s": st.max_step,
        "duration_s": st.duration,
        "peak_error_mdeg": _mdeg(_peak(err)),
        "rms_error_mdeg": _mdeg(_rms(err)),
        # what the GREE reports less the true elevation at the same instant
        "readout_error_peak_mdeg": _mdeg(_peak(signals["readout"] - eps)),
        "readout_error_rms_mdeg": _mdeg(_rms(signals["readout"] - eps)),
        "peak_motor_voltage_V": _peak(signals["motor_voltage"]),
        "peak_motor_current_A": _peak(signals["motor_current"]),
        "vibration": None if vibration is None else {
            "source": vibration.source,
            "rms_m_s2": [_rms(signals["vibration_ax"]), _rms(signals["vibration_ay"])],
            "rms_of": "the applied vibration, over the logged run"},
        "friction_reversals": reversals,
        "non_finite_log_rows_dropped": dropped,
        "integrator_steps": int(integ.get_num_steps_taken()),
        "derivative_evaluations": int(integ.get_num_derivative_evaluations()),
        "wall_time_s": wall,
        "real_time_factor": float(ctx.get_time()) / wall if wall > 0 else None,
    }
    return SimulationResult(t=t, eps=eps, signals=signals, summary=summary)


def _peak(x) -> float | None:
    return float(np.max(np.abs(x))) if len(x) else None


def _mdeg(rad: float | None) -> float | None:
    return None if rad is None else rad * RAD_TO_MDEG


def _rms(x) -> float | None:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else None


def _params_summary(p: GreeParams) -> dict:
    d = to_dict(p)
    d["motor"]["voltage_limit"] = (None if math.isinf(p.motor.voltage_limit)
                                   else p.motor.voltage_limit)
    return d
