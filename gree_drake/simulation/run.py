"""The closed-loop simulation of the GREE under an elevation input and vibration.

:func:`simulate` builds the GREE diagram (compiled to C++ primitives unless
``settings.fast_path`` is off), feeds it the elevation trajectory and a
vibration record, logs its outputs, and runs Drake's simulator under a
:class:`Monitor`: every step it checks that the state is finite, and every
:data:`MONITOR_STRIDE` steps the elevation error and motor current against
their bounds and the wall clock against its budget. An unstable loop (for
example the report's PID on the full Fig. 7 model) therefore stops with
:class:`SimulationDivergedError` naming the time and the reason, and carrying
what was simulated, instead of hanging or returning NaN.
"""
from __future__ import annotations

import math
import re
import sys
import time
import warnings
from dataclasses import asdict

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import (ConstantVectorSource, Demultiplexer, LinearSystem,
                                        MatrixGain, Multiplexer, VectorLogSink)

from ..blocks.friction import count_reversals
from ..blocks.sources import ElevationInput, ElevationSource
from ..controllers.factory import describe, make_controller
from ..analysis.linear import closed_loop_poles
from ..analysis.sampled import foh
from ..diagram.build import (NO_CONTROLLER, ModelOptions, build_gree_diagram,
                             compiled_controller, connect_elevation, is_sampled,
                             plant_without_sensor)
from ..diagram.compile import (PythonFallbackWarning, elevation_source, is_linear,
                               linear_model, loop_core)
from ..params import GreeParams, resolve_params, to_dict
from ..units import RAD_TO_MDEG
from .settings import FIXED_STEP_SCHEMES, LOGGED, SimulationDivergedError, SimulationResult, SimulationSettings
from .vibration import vibration_source

#: The monitor checks output bounds and wall time every this many steps.
MONITOR_STRIDE = 8


def simulate(params: GreeParams | None = None, controller=None,
             options: ModelOptions | None = None,
             elevation: ElevationInput | None = None,
             settings: SimulationSettings | None = None,
             vibration=None, progress: bool = False) -> SimulationResult:
    """Simulate the closed loop from rest under the elevation input.

    ``controller``: anything :func:`gree_drake.controllers.factory.make_controller`
    takes; ``vibration``: a :class:`gree_drake.simulation.vibration.VibrationRecord`
    for the ``base_vibration`` input (None: no vibration); ``progress``: draw
    a progress bar on stderr once the run has taken 2 s. With
    ``friction="linear"`` the spring's rest angle is set to ``eps0``: the
    bearing is relaxed where the run starts (Eq. 9 is a linearization about
    the friction state, not a spring to the housing's zero).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    controller : optional
        Anything :func:`gree_drake.controllers.factory.make_controller` takes (default
        the report's PID).
    options : ModelOptions, optional
        How each block is modelled.
    elevation : ElevationInput, optional
        The elevation trajectory (default a constant 45 deg with the report's jitter).
    settings : SimulationSettings, optional
        Integration, logging and the monitor's bounds.
    vibration : VibrationRecord, optional
        The ``base_vibration`` input (None: no vibration).
    progress : bool
        A progress bar on stderr once the run has taken 2 s.

    Returns
    -------
    SimulationResult
        The logs (SI) and the summary; raises :class:`SimulationDivergedError` with the
        partial result if the monitor stops the run.
    """
    p = resolve_params(params)
    opts = ModelOptions() if options is None else options
    elev = ElevationInput() if elevation is None else elevation
    st = SimulationSettings() if settings is None else settings
    opts.validate(), elev.validate(), st.validate()
    if opts.friction == "linear":
        p.friction.spring_rest_angle = elev.eps0
    ctrl = make_controller(p, controller)
    label = describe(controller if hasattr(controller, "describe") else ctrl)
    check_fixed_step(p, opts, elev, st, ctrl, controller)
    run = _assembly(p, opts, elev, st, ctrl, vibration, controller)
    sim = _simulator(run.diagram, st)
    wall0 = time.monotonic()
    monitor = Monitor(run.diagram, run.gree, st, wall0,
                      _ProgressBar(st.duration, wall0) if progress else None,
                      voltage_limit=p.motor.voltage_limit)
    periodic = st.monitor == "periodic"
    if not periodic:
        sim.set_monitor(monitor)
    failure = None
    try:
        sim.Initialize()         # a per-step monitor runs here too
        if periodic:
            failure = _advance_checked(sim, monitor, st)
        else:
            sim.AdvanceTo(st.duration)
    except RuntimeError as e:
        m = re.search(r'failed with message: "(.*)"', str(e), re.S)
        failure = m.group(1) if m else str(e)
    except KeyboardInterrupt:        # Ctrl-C: keep what was simulated
        failure = f"{Monitor.INTERRUPTED} at t = {sim.get_context().get_time():.6g} s"
    finally:
        monitor.close()
    result = run.result(sim, failure, time.monotonic() - wall0, p, opts, elev, st, label)
    if failure is not None:
        cause = "" if result.summary["status"] != "diverged" else (
            " Likely cause: an unstable closed loop (check "
            "gree_drake.analysis.closed_loop_poles; the report's PID is unstable on "
            "the full model) or, with the physical sensor, an apparent tilt the "
            "loop follows (l0 eps'' / g).")
        raise SimulationDivergedError(
            f"simulation stopped: {failure}. Model {asdict(opts)} with "
            f"{label}.{cause}", result=result, reason=result.summary["status"])
    return result


#: The stability function ``R(z)`` of each explicit scheme run at a fixed step:
#: a mode ``x' = lambda x`` is stepped as ``x <- R(lambda h) x``.
STABILITY = {
    "explicit_euler": lambda z: 1 + z,
    "semi_explicit_euler": lambda z: 1 + z,
    "runge_kutta2": lambda z: 1 + z + z ** 2 / 2,
    "runge_kutta3": lambda z: 1 + z + z ** 2 / 2 + z ** 3 / 6,
    "bogacki_shampine3": lambda z: 1 + z + z ** 2 / 2 + z ** 3 / 6,
    "runge_kutta5": lambda z: (1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24
                               + z ** 5 / 120 + z ** 6 / 600),
}


def check_fixed_step(p, opts, elev, st, ctrl, spec=None) -> np.ndarray | None:
    """Refuse a fixed step that is unstable for the model: one under which a
    stable pole of the linearized loop (the continuous plant alone beside a
    sampled controller; the accelerometer left out where it is sampled on
    its own) would grow, so that the run would diverge by arithmetic, not
    physics. Raises ``ValueError`` naming ``settings.max_step``, the pole and
    the largest stable step; returns the poles (None: error-controlled, an
    implicit scheme, a controller given as a System, or a loop that cannot be
    linearized). ``ctrl`` is the controller the run uses, ``spec`` what
    :func:`~gree_drake.controllers.factory.make_controller` made it from.

    Parameters
    ----------
    p : GreeParams
        The run's parameters.
    opts : ModelOptions
        The run's model options.
    elev : ElevationInput
        The elevation input (its operating point).
    st : SimulationSettings
        The settings whose fixed step is checked.
    ctrl : System
        The controller the run closes the loop with.
    spec : optional
        The controller's spec, to rebuild it for the linearization.
    """
    R = STABILITY.get(st.integrator)
    if st.error_controlled or R is None:
        return None
    q = p.copy()
    q.friction.spring_rest_angle = elev.eps0
    lin = opts.with_changes(friction="linear")
    try:
        if is_sampled(ctrl) and st.sensor_substeps and (
                lin.rotor, lin.fidelity, lin.compensation) == ("one_body", "full", "none"):
            d = plant_without_sensor(q, lin)[0]
        elif is_sampled(ctrl):
            d = build_gree_diagram(q, options=lin, controller=NO_CONTROLLER)
        elif hasattr(spec, "num_input_ports"):
            return None     # a System given: the run builds it in; nothing to copy
        else:           # a fresh controller from the spec: the run builds the one made
            d = build_gree_diagram(q, options=lin, controller=make_controller(q, spec),
                                       check_stability=False)   # its own check, below
        poles = closed_loop_poles(d, elevation=elev.eps0)
    except (RuntimeError, ValueError, TypeError):
        return None
    stable = poles[poles.real < 0]

    def grows(h):
        return bool(np.any(np.abs(R(stable * h)) > 1.0 + 1e-9))

    if grows(st.max_step):
        lo, hi = 0.0, st.max_step
        for _ in range(60):
            lo, hi = (lo, (lo + hi) / 2) if grows((lo + hi) / 2) else ((lo + hi) / 2, hi)
        worst = stable[np.argmax(np.abs(R(stable * st.max_step)))]
        raise ValueError(
            f"settings.max_step: {st.max_step:g} s with {st.integrator} at a fixed step "
            f"is unstable for this model's pole at {worst:.4g} rad/s: it would diverge "
            f"by arithmetic; use a step under {lo:.3g} s, or an error-controlled "
            "integrator (settings.fixed_step: false)")
    return poles


def _assembly(p, opts, elev, st, ctrl, vibration, design=None):
    """The run's diagram: flat on the fast path (:class:`_LeanAssembly`), or,
    where a block has no symbolic form (a user's controller), the GREE
    diagram compiled as far as it goes (:class:`_Assembly`)."""
    if st.fast_path:
        try:
            return _LeanAssembly(p, opts, elev, st, ctrl, vibration, design)
        except ValueError as e:
            warnings.warn(f"the flat fast path is not available ({e}); running the "
                          "GREE diagram compiled block by block", PythonFallbackWarning,
                          stacklevel=3)
    return _Assembly(p, opts, elev, st, ctrl, vibration)


def _advance_checked(sim, monitor, st) -> str | None:
    """Advance to ``st.duration`` in pieces of :meth:`SimulationSettings.check_period`,
    the monitor's checks between pieces: no Python on the per-step path.
    Returns the monitor's failure message, or None."""
    ctx = sim.get_context()
    integ = sim.get_integrator()
    period = st.check_period(monitor.limit)
    k = 0
    while ctx.get_time() < st.duration:
        k += 1
        sim.AdvanceTo(min(st.duration, k * period))
        message = monitor.check(ctx, integ.get_num_steps_taken())
        if message is not None:
            return message
    return None


class _LeanAssembly:
    """The fast path's run diagram, flat: the continuous loop's derivatives and
    its nonlinear outputs one C++ ``SymbolicVectorSystem``, its affine outputs
    one dense gain (:func:`gree_drake.diagram.compile.loop_core`, checked
    against the Python blocks), a sampled controller one C++ update
    (:func:`gree_drake.diagram.compile.discrete_monolithic`), the sources and
    one logger: about a dozen systems on the derivative path instead of the
    GREE diagram's nested dozens. Raises ``ValueError`` where a block has no
    symbolic form (a user's controller); :class:`_Assembly` then runs."""

    def __init__(self, p, opts, elev, st, ctrl, vibration, design=None):
        self.dahl_form, run_p, run_opts = continuous_form(p, opts)
        self.deadband = p.friction.reversal_rate_deadband
        self.vibration = vibration
        sampled = is_sampled(ctrl)
        wanted = [n for n, _ in LOGGED if not (sampled and n == "readout")]
        self.sensor_substeps = (st.sensor_substeps if sampled and (
            run_opts.rotor, run_opts.fidelity, run_opts.compensation)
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
        split = b.AddNamedSystem("elevation_split", Demultiplexer([2, 1]))
        b.Connect(eps, split.get_input_port())
        vib = b.AddNamedSystem("vibration", ConstantVectorSource(np.zeros(2))
                               if vibration is None else vibration_source(vibration))
        vib = vib.get_output_port()
        sources = {"elevation": split.get_output_port(0),
                   "elevation_acceleration": split.get_output_port(1), "base_vibration": vib}
        if sampled:
            ctrl = b.AddNamedSystem("controller", compiled_controller(ctrl, design))
            sources["motor_voltage_command"] = ctrl.GetOutputPort("voltage_command")
        in_mux = b.AddNamedSystem("inputs", Multiplexer(lc.input_sizes))
        self.xu = b.AddNamedSystem("state_and_inputs", Multiplexer([lc.n] + lc.input_sizes))
        b.Connect(x_port, self.xu.get_input_port(0))
        for i in range(plain.num_input_ports()):
            src = sources[plain.get_input_port(i).get_name()]
            b.Connect(src, in_mux.get_input_port(i))
            b.Connect(src, self.xu.get_input_port(i + 1))
        b.Connect(in_mux.get_output_port(), core.get_input_port())
        logged = self._plant_outputs(wanted + ["relative_speed"])
        if sampled:
            logged += self._wire_controller(ctrl, sensor_block)
        self._log(logged + [eps, vib], st.log_period)
        self.diagram = b.Build()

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
    q = p.copy()
    q.friction.material_factor = 1.0
    return True, q, opts.with_changes(friction="dahl")


#: What ran in place of the hybrid friction on the fast path.
DAHL_FORM = ("dahl (i = 1): Eq. 8's continuous form, in place of the hybrid "
             "memory; reversals counted from the logged bearing rate")


class _Assembly:
    """The run's diagram: the GREE, its sources and one logger of every logged signal.

    On the fast path the hybrid friction runs as its continuous form (Dahl
    with ``i = 1``, :data:`DAHL_FORM`): between reversals the two are the
    same equation (docs/errata.md), so the whole loop compiles to C++ with no
    witness in Python (``tests/test_hybrid_fast.py`` checks it against the
    hybrid model on every rotor and sensor option).
    """

    def __init__(self, p, opts, elev, st, ctrl, vibration):
        b = DiagramBuilder()
        self.dahl_form, run_p, run_opts = (continuous_form(p, opts) if st.fast_path
                                           else (False, p, opts))
        self.deadband = p.friction.reversal_rate_deadband
        # The fast path: the whole continuous loop one C++ SymbolicVectorSystem,
        # a sampled controller one discrete C++ system beside it.
        gree_sys = build_gree_diagram(run_p, controller=ctrl, options=run_opts,
                                      fast="monolithic" if st.fast_path else False)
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
        "status": _status(failure),
        "message": failure,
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


def _status(failure) -> str:
    if failure is None:
        return "ok"
    if "wall-clock" in failure:
        return "wall_budget"
    if Monitor.INTERRUPTED in failure:
        return "interrupted"
    return "saturated" if Monitor.SATURATED in failure else "diverged"


def _simulator(diagram, st: SimulationSettings) -> Simulator:
    """Drake's simulator with the settings' integrator and accuracies."""
    sim = Simulator(diagram)
    ResetIntegratorFromFlags(sim, st.integrator, st.max_step)
    if st.error_controlled:
        sim.get_mutable_integrator().set_target_accuracy(st.accuracy)
    elif st.fixed_step and st.integrator not in FIXED_STEP_SCHEMES:
        sim.get_mutable_integrator().set_fixed_step_mode(True)     # at max_step
    # The witness isolation of friction reversals needs the context's accuracy
    # under an error-controlled integrator; it sets the isolation window only.
    # The default context is the start: at rest with theta1 = 0, the rotor
    # hanging level and the encoder reading eps0.
    sim.get_mutable_context().SetAccuracy(st.event_accuracy)
    return sim


class Monitor:
    """A Drake simulator monitor for a GREE subsystem ``gree`` of ``diagram``.

    Called at every step (``settings.monitor: step``, and
    :func:`attach_monitor`) or between pieces of the run
    (``settings.monitor: periodic``, :meth:`check`: no Python on the per-step
    path). Every call: the state finite. Every :data:`MONITOR_STRIDE`-th
    per-step call (a port evaluation costs about as much as a step of the
    compiled loop; a runaway grows over many steps), and at every periodic
    check: ``elevation_error`` within
    ``settings.error_bound``, ``motor_current`` within
    ``settings.current_bound`` and the wall clock since ``wall0`` within
    ``settings.max_wall_seconds``; and, with a finite ``voltage_limit`` (V),
    whether the drive sat at the limit for over 90 % of the last
    ``settings.saturation_window`` s while the steps (one call a step) came
    faster than ``settings.saturation_step_rate`` per simulated second: a
    loop chattering at its limit (checked at every check in the window). A
    failure returns ``EventStatus.Failed`` with the reason, which stops the
    simulator (per step), or the reason (periodic).

    Parameters
    ----------
    diagram : Diagram
        The simulated diagram.
    gree : System
        Its GREE subsystem.
    settings : SimulationSettings
        Bounds, wall budget, saturation window.
    wall0 : float
        ``time.perf_counter()`` at the start of the run, s.
    progress : callable, optional
        Called with the simulated time at each check.
    voltage_limit : float
        The drive's limit, V (inf: no chatter check).
    """

    SATURATED = "drive chatters at its voltage limit"
    INTERRUPTED = "interrupted (SIGINT)"

    def __init__(self, diagram, gree, settings: SimulationSettings, wall0: float,
                 progress=None, voltage_limit: float = math.inf):
        self.diagram, self.gree, self.st, self.wall0 = diagram, gree, settings, wall0
        # name -> (subsystem, its output port, element): what the checks read
        self.probes = getattr(gree, "probes", None) or {
            name: (gree, gree.GetOutputPort(name), 0)
            for name in ("elevation_error", "motor_current", "motor_voltage")}
        self.limit = voltage_limit
        self.progress, self.calls = progress, 0
        self.window = None                    # (t0, calls0, samples, saturated)

    def __call__(self, root_context):
        """The per-step monitor (``Simulator.set_monitor``)."""
        message = self._finite(root_context)
        self.calls += 1
        if message is None and not (self.calls - 1) % MONITOR_STRIDE:
            message = self._bounds(root_context)
        return (EventStatus.Succeeded() if message is None
                else EventStatus.Failed(self.diagram, message))

    def check(self, root_context, steps: int) -> str | None:
        """The periodic monitor: every check at once, ``steps`` the
        integrator's steps so far (for the chatter's step rate). Returns the
        failure, or None."""
        self.calls = steps
        if time.monotonic() - self.wall0 > self.st.max_wall_seconds:
            return (f"wall-clock budget of {self.st.max_wall_seconds:g} s exceeded at "
                    f"t = {root_context.get_time():.6g} s")
        return self._finite(root_context) or self._bounds(root_context)

    def _finite(self, root_context):
        t = root_context.get_time()
        if self.progress is not None:
            self.progress.update(t)
        x = root_context.get_continuous_state_vector().CopyToVector()
        peak = float(np.max(np.abs(x), initial=0.0))   # (no BLAS call: its threads spin)
        if not peak < 1e154:                   # NaN, inf, or past 1e154: diverged
            return f"non-finite state at t = {t:.6g} s"
        return None

    def _bounds(self, root_context):
        t = root_context.get_time()
        st = self.st
        e, i = self._read("elevation_error", root_context), self._read("motor_current", root_context)
        if not (abs(e) <= st.error_bound):
            return (f"elevation error {e:.4g} rad exceeds the bound "
                    f"{st.error_bound:g} rad at t = {t:.6g} s")
        if not (abs(i) <= st.current_bound):
            return (f"motor current {i:.4g} A exceeds the bound "
                    f"{st.current_bound:g} A at t = {t:.6g} s")
        if time.monotonic() - self.wall0 > st.max_wall_seconds:
            return (f"wall-clock budget of {st.max_wall_seconds:g} s "
                    f"exceeded at t = {t:.6g} s")
        if math.isfinite(self.limit):
            return self._check_saturation(t, abs(self._read("motor_voltage", root_context)))
        return None

    def _read(self, name, root_context) -> float:
        system, port, k = self.probes[name]
        return port.Eval(system.GetMyContextFromRoot(root_context))[k]

    def _check_saturation(self, t, v):
        if self.window is None:
            self.window = (t, self.calls, 0, 0)
        t0, calls0, samples, saturated = self.window
        samples, saturated = samples + 1, saturated + (v >= self.limit * (1 - 1e-9))
        self.window = (t0, calls0, samples, saturated)
        span = t - t0
        if span < self.st.saturation_window:
            return None
        self.window = None
        rate = (self.calls - calls0) / span
        if saturated > 0.9 * samples and rate > self.st.saturation_step_rate:
            return (
                f"the {self.SATURATED} of +/-{self.limit:g} V: at the limit in "
                f"{100 * saturated / samples:.1f} % of the {span * 1e3:.3g} ms to "
                f"t = {t:.6g} s, with {rate:.3g} integrator steps per simulated "
                "second there (the loop demands more than the drive gives, and the "
                "integrator crawls through the chattering corner); what was "
                "simulated up to here is kept")
        return None

    def close(self):
        if self.progress is not None:
            self.progress.close()


def attach_monitor(simulator, gree, settings: SimulationSettings | None = None,
                   voltage_limit: float = float("inf")) -> "Monitor":
    """Put :class:`Monitor` on a user's ``simulator``, watching the GREE
    subsystem ``gree`` of its diagram with ``settings``' bounds and wall
    budget (the wall clock starts now). A run it stops raises ``RuntimeError``
    from ``AdvanceTo`` with the reason; the logs up to there stay in the
    context. Returns the monitor.

    Parameters
    ----------
    simulator : Simulator
        The user's simulator.
    gree : System
        The GREE subsystem of its diagram.
    settings : SimulationSettings, optional
        The bounds and the wall budget.
    voltage_limit : float
        The drive's limit, V (inf: no chatter check).

    Returns
    -------
    Monitor
        The monitor set on ``simulator``.
    """
    st = SimulationSettings() if settings is None else settings
    st.validate()
    monitor = Monitor(simulator.get_system(), gree, st, time.monotonic(),
                      voltage_limit=voltage_limit)
    simulator.set_monitor(monitor)
    return monitor


def _peak(x) -> float | None:
    return float(np.max(np.abs(x))) if len(x) else None


def _mdeg(rad: float | None) -> float | None:
    return None if rad is None else rad * RAD_TO_MDEG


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


def _params_summary(p: GreeParams) -> dict:
    d = to_dict(p)
    d["motor"]["voltage_limit"] = (None if math.isinf(p.motor.voltage_limit)
                                   else p.motor.voltage_limit)
    return d
