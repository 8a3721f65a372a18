"""How a run is assembled: the flat diagram of C++ systems the fast path runs
(:class:`FlatAssembly`) or the GREE diagram itself (:class:`GreeAssembly`), and
the result a finished or stopped run gives back."""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (ConstantVectorSource, Demultiplexer, LinearSystem,
                                        MatrixGain, Multiplexer, VectorLogSink)

from ..blocks.friction import count_reversals
from ..blocks.sources import ElevationSource
from ..analysis.sampled import foh
from ..diagram.elevation import ELEVATION_PORTS
from ..diagram.build import (NO_CONTROLLER, build_gree_diagram, compiled_controller,
                             connect_elevation, is_sampled, plant_without_sensor)
from ..diagram.compile import (elevation_source, is_linear, linear_model,
                               loop_core)
from ..params import GreeParams, to_dict
from ..units import RAD_TO_MDEG
from .settings import LOGGED, SimulationResult
from .vibration import vibration_source


class FlatAssembly:
    """The fast path's run diagram, flat: the continuous loop's derivatives and
    its nonlinear outputs one C++ ``SymbolicVectorSystem``, its affine outputs
    one dense gain (:func:`gree_drake.diagram.compile.loop_core`, checked
    against the Python blocks), a sampled controller one C++ update
    (:func:`gree_drake.diagram.compile.discrete_monolithic`), the sources and
    one logger: about a dozen systems on the derivative path instead of the
    GREE diagram's nested dozens. Raises ``ValueError`` where a block has no
    symbolic form (a user's controller); :class:`GreeAssembly` then runs.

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
        self.dahl_form, run_p, run_opts = continuous_form(p, opts)
        self.deadband = p.friction.reversal_rate_deadband
        self.vibration = vibration
        sampled = is_sampled(ctrl)
        wanted = [n for n, _ in LOGGED if not (sampled and n == "readout")]
        self.sensor_substeps = (st.sensor_substeps if sampled and (
            run_opts.bodies, run_opts.fidelity, run_opts.compensation)
            == ("one_body", "full", "none") else 0)
        sensor_block = None
        if self.sensor_substeps:
            plain, sensor_block = plant_without_sensor(run_p, run_opts)
            wanted = [n for n in wanted if n != "accelerometer_voltage"] + ["sensed_tilt"]
        else:
            plain = build_gree_diagram(run_p, options=run_opts,
                                       controller=NO_CONTROLLER if sampled else ctrl)
        self.lc = lc = loop_core(plain, wanted + ["relative_speed"])
        b = self.b = DiagramBuilder()
        core = b.AddNamedSystem("closed_loop", lc.core)
        n_nonlinear = lc.core.get_output_port().size() - lc.n
        self.nonlinear_port = None
        x_port = core.get_output_port()
        if n_nonlinear:
            parts = b.AddNamedSystem("core_outputs", Demultiplexer([lc.n, n_nonlinear]))
            b.Connect(core.get_output_port(), parts.get_input_port())
            x_port, self.nonlinear_port = parts.get_output_port(0), parts.get_output_port(1)
        eps = b.AddNamedSystem("elevation_source", elevation_source(elev)).get_output_port()
        vib = b.AddNamedSystem("vibration", ConstantVectorSource(np.zeros(2))
                               if vibration is None else vibration_source(vibration))
        vib = vib.get_output_port()
        sources = {"base_vibration": vib}
        if sampled:
            ctrl = b.AddNamedSystem("controller", compiled_controller(ctrl, design))
            sources["motor_voltage_command"] = ctrl.GetOutputPort("voltage_command")
        slots = self._input_slots(plain, eps, sources)
        in_mux = b.AddNamedSystem("inputs", Multiplexer([s.size() for s in slots]))
        self.xu = b.AddNamedSystem("state_and_inputs",
                                   Multiplexer([lc.n] + [s.size() for s in slots]))
        b.Connect(x_port, self.xu.get_input_port(0))
        for i, src in enumerate(slots):
            b.Connect(src, in_mux.get_input_port(i))
            b.Connect(src, self.xu.get_input_port(i + 1))
        b.Connect(in_mux.get_output_port(), core.get_input_port())
        logged = self._plant_outputs(wanted + ["relative_speed"])
        if sampled:
            logged += self._wire_controller(ctrl, sensor_block)
        self._log(logged + [eps, vib], st.log_period)
        self.diagram = b.Build()

    def _input_slots(self, plain, eps, sources) -> list:
        """The source of each stretch of the core's stacked input, in order:
        the stacked ``[eps, eps', eps'']`` feeds ``elevation`` and
        ``elevation_acceleration`` at once where they are adjacent (no
        demultiplexer on the derivative path), else a split of it does."""
        names = [plain.get_input_port(i).get_name() for i in range(plain.num_input_ports())]
        slots, i = [], 0
        while i < len(names):
            if names[i:i + 2] == [n for n, _ in ELEVATION_PORTS]:
                slots.append(eps)
                i += 2
                continue
            if names[i] in dict(ELEVATION_PORTS) and "elevation_split" not in sources:
                split = self.b.AddNamedSystem("elevation_split", Demultiplexer(
                    [n for _, n in ELEVATION_PORTS]))
                self.b.Connect(eps, split.get_input_port())
                sources["elevation_split"] = split
                for k, (name, _) in enumerate(ELEVATION_PORTS):
                    sources[name] = split.get_output_port(k)
            slots.append(sources[names[i]])
            i += 1
        return slots

    def _plant_outputs(self, names) -> list:
        """The logged plant outputs: the affine ones from one gain, the rest
        from the core; records their rows."""
        b, lc, logged = self.b, self.lc, []
        self.rows, self.off = {}, 0
        affine = [n for n in names if lc.rows[n][0] == "affine"]
        if affine:
            gain = b.AddNamedSystem("affine_outputs", lc.affine_rows(affine))
            b.Connect(self.xu.get_output_port(), gain.get_input_port())
            logged.append(gain.get_output_port())
            for n in affine:
                self.rows[n], self.off = self.off, self.off + 1
        if any(lc.rows[n][0] == "core" for n in names):
            logged.append(self.nonlinear_port)
            for n in names:
                if lc.rows[n][0] == "core":
                    self.rows[n] = self.off + lc.rows[n][1].start - lc.n
            self.off += self.nonlinear_port.size()
        return logged

    def _signal(self, name, label):
        """A port carrying the plant output ``name`` alone (affine: a gain
        on state and inputs; else a row of the core's output)."""
        b, lc = self.b, self.lc
        which, rows = lc.rows[name]
        if which == "core":
            g = b.AddNamedSystem(label, MatrixGain(
                np.eye(self.nonlinear_port.size())[[rows.start - lc.n]]))
            b.Connect(self.nonlinear_port, g.get_input_port())
        else:
            g = b.AddNamedSystem(label, lc.affine_rows([name]))
            b.Connect(self.xu.get_output_port(), g.get_input_port())
        return g.get_output_port()

    def _wire_controller(self, ctrl, sensor_block) -> list:
        """The sampled controller's measurements (with ``sensor_block``, the
        accelerometer sampled on its own) and its logged ports."""
        b, logged = self.b, []
        accel = None
        if sensor_block is not None:
            sensor = b.AddNamedSystem("accelerometer", sampled_sensor(
                sensor_block, _period(ctrl) / self.sensor_substeps))
            b.Connect(self._signal("sensed_tilt", "tilt"), sensor.get_input_port())
            accel = sensor.get_output_port()
            logged.append(accel)
            self.rows["accelerometer_voltage"], self.off = self.off, self.off + 1
        b.Connect(accel if accel is not None else
                  self._signal("accelerometer_voltage", "measured_accelerometer"),
                  ctrl.GetInputPort("accelerometer_voltage"))
        b.Connect(self._signal("encoder_angle", "measured_encoder"),
                  ctrl.GetInputPort("encoder_angle"))
        logged.append(ctrl.GetOutputPort("readout"))
        self.rows["readout"], self.off = self.off, self.off + 1
        return logged

    def _log(self, logged, period):
        """One logger of ``logged`` stacked; the monitor's probes into it."""
        b = self.b
        off = self.off
        self.rows["eps"], self.rows["vibration_ax"], self.rows["vibration_ay"] = (
            off, off + 3, off + 4)
        mux = b.AddNamedSystem("logged", Multiplexer([s.size() for s in logged]))
        for i, src in enumerate(logged):
            b.Connect(src, mux.get_input_port(i))
        self.log = b.AddNamedSystem("log", VectorLogSink(mux.get_output_port().size(),
                                                          period))
        b.Connect(mux.get_output_port(), self.log.get_input_port())
        self.gree = _Probes({n: (mux, mux.get_output_port(), self.rows[n]) for n in
                             ("elevation_error", "motor_current", "motor_voltage")})

    def result(self, sim, failure, wall, p, opts, elev, st, label) -> SimulationResult:
        log = self.log.FindLog(sim.get_context())
        data, r = log.data(), self.rows
        signals = {port: data[r[port]] for port, _ in LOGGED}
        signals["vibration_ax"], signals["vibration_ay"] = (data[r["vibration_ax"]],
                                                            data[r["vibration_ay"]])
        reversals = (count_reversals(data[r["relative_speed"]], self.deadband)
                     if self.dahl_form else None)
        return _result(sim, failure, wall, p, opts, elev, st, label, log.sample_times(),
                       data[r["eps"]], signals, reversals, self.vibration,
                       self.dahl_form, "lean", self.sensor_substeps)


def _period(system) -> float:
    return system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec()


def sampled_sensor(block, h: float):
    """The linear sensor ``block`` (the second-order accelerometer: input
    ``tilt``, output ``voltage``) as a discrete ``LinearSystem`` of period
    ``h`` that is exact where the tilt is linear over each period (a
    first-order hold, :func:`gree_drake.analysis.sampled.foh`): its state is
    the sensor's at the last sample and the tilt there, and its output the
    sensor's voltage now, from them and the tilt now. Exact at the samples
    (where the sampled controller and the logger read it) after the first,
    and at the first when the tilt starts at zero; between samples it is
    the voltage one period after the last sample. Derived from the block's
    own Jacobians (:func:`gree_drake.diagram.compile.linear_model`), which
    must describe it exactly (:func:`~gree_drake.diagram.compile.is_linear`).

    Parameters
    ----------
    block : Accelerometer
        The second-order sensor block.
    h : float
        The period, s.
    """
    model = linear_model(block)
    if not is_linear(block, model):
        raise ValueError("the sensor is not linear: it cannot be sampled exactly")
    A, B, C, D = model
    Phi, G0, G1 = foh(A, B, h)
    n = A.shape[0]
    Cv, Dv = C[:1], D[:1]                                 # the voltage (first output)
    Ad = np.block([[Phi, G0], [np.zeros((1, n)), np.zeros((1, 1))]])
    Bd = np.vstack([G1, np.ones((1, 1))])
    return LinearSystem(Ad, Bd, np.hstack([Cv @ Phi, Cv @ G0]), Cv @ G1 + Dv,
                        time_period=h)


class _Probes:
    """What the monitor reads, where the run has no GREE subsystem."""

    def __init__(self, probes):
        self.probes = probes


def continuous_form(p, opts):
    """``(replaced, params, options)``: with hybrid friction, the model the fast
    path runs in its place, Eq. 8's continuous form (Dahl, ``i = 1``;
    :data:`DAHL_FORM`); else the model as it is.

    Parameters
    ----------
    p : GreeParams
        The run's parameters.
    opts : ModelOptions
        The run's model options.

    Returns
    -------
    (GreeParams, ModelOptions)
        The hybrid bearing as Dahl with material factor 1, else both as given.
    """
    if opts.friction != "hybrid":
        return False, p, opts
    q = p.with_changes(friction={"material_factor": 1.0})
    return True, q, opts.with_changes(friction="dahl")


#: What ran in place of the hybrid friction on the fast path.
DAHL_FORM = ("dahl (i = 1): Eq. 8's continuous form, in place of the hybrid "
             "memory; reversals counted from the logged bearing rate")


class GreeAssembly:
    """The run's diagram: the GREE, its sources and one logger of every logged signal.

    On the fast path the hybrid friction runs as its continuous form (Dahl
    with ``i = 1``, :data:`DAHL_FORM`): between reversals the two are the
    same equation (docs/errata.md), so the whole loop compiles to C++ with no
    witness in Python (``tests/test_hybrid_fast.py`` checks it against the
    hybrid model on every rotor and sensor option).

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
    """

    def __init__(self, p, opts, elev, st, ctrl, vibration):
        b = DiagramBuilder()
        self.dahl_form, run_p, run_opts = (continuous_form(p, opts) if st.fast_path
                                           else (False, p, opts))
        self.deadband = p.friction.reversal_rate_deadband
        # The fast path: the whole continuous loop one C++ SymbolicVectorSystem,
        # a sampled controller one discrete C++ system beside it.
        gree_sys = build_gree_diagram(run_p, controller=ctrl, options=run_opts,
                                      execution="monolithic" if st.fast_path else "python")
        self.gree = gree = b.AddNamedSystem("gree", gree_sys)
        eps = b.AddNamedSystem("elevation_source", elevation_source(elev) if st.fast_path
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

    def result(self, sim, failure, wall, p, opts, elev, st, label) -> SimulationResult:
        """What the logger holds, and the run's summary."""
        ctx = sim.get_context()
        log = self.log.FindLog(ctx)
        data, n = log.data(), len(LOGGED)
        signals = {port: data[i] for i, (port, _) in enumerate(LOGGED)}
        signals["vibration_ax"], signals["vibration_ay"] = data[n + 4], data[n + 5]
        gree_ctx = self.gree.GetMyContextFromRoot(ctx)
        if self.dahl_form:
            reversals = count_reversals(data[n], self.deadband)
        elif self.gree.HasOutputPort("friction_reversals"):
            reversals = int(self.gree.GetOutputPort("friction_reversals").Eval(gree_ctx)[0])
        else:
            reversals = None
        return _result(sim, failure, wall, p, opts, elev, st, label, log.sample_times(),
                       data[n + 1], signals, reversals, self.vibration, self.dahl_form,
                       "monolithic" if st.fast_path else "plain")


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
