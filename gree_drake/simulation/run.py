"""The closed-loop simulation of the GREE under an elevation input and vibration.

:func:`simulate` builds the GREE diagram (compiled to C++ primitives unless
``settings.execution`` is ``"python"``), feeds it the elevation trajectory and a
vibration record, logs its outputs, and runs Drake's simulator under a
:class:`Monitor`: every step it checks that the state is finite, and every
:data:`MONITOR_STRIDE` steps the elevation error and motor current against
their bounds and the wall clock against its budget. An unstable loop (for
example the report's PID on the full Fig. 7 model) therefore stops with
:class:`SimulationDivergedError` naming the time and the reason, and carrying
what was simulated, instead of hanging or returning NaN.
"""
from __future__ import annotations

import time
from dataclasses import asdict

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

from ..blocks.sources import ElevationInput
from ..controllers.factory import default_controller, describe, make_controller
from ..analysis.linear import closed_loop_poles
from ..diagram.build import NO_CONTROLLER, ModelOptions, build_gree_diagram, is_sampled
from ..diagram.plain import plant_without_sensor
from ..diagram.options import resolve_options
from ..params import GreeParams, resolve_params
from .settings import (FIXED_STEP_SCHEMES, SimulationDivergedError, SimulationResult,
                       SimulationSettings)
from .assembly import GreeAssembly
from ..geometry import check_mount
from .monitor import Failure, Monitor, ProgressBar, Watchdog
from .vibration import VibrationRecord
from ..validation import check_instance


def simulate(params: GreeParams | None = None, controller=None,
             options: ModelOptions | None = None,
             elevation: ElevationInput | None = None,
             settings: SimulationSettings | None = None,
             vibration=None, progress: bool = False,
             started: float | None = None) -> SimulationResult:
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
        Anything :func:`gree_drake.controllers.factory.make_controller` takes
        (default :func:`~gree_drake.controllers.factory.default_controller`:
        the lead PID on the full model, the report's PID on the reduced one,
        as :func:`~gree_drake.diagram.build.build_gree_diagram` chooses;
        ``"pid"`` the report's PID on any).
    options : ModelOptions, optional
        How each block is modelled.
    elevation : ElevationInput, optional
        The elevation trajectory (default a constant 45 deg with the report's jitter).
    settings : SimulationSettings, optional
        Integration, logging and the monitor's bounds (default
        :meth:`SimulationSettings.for_model`: the accuracy study's choice
        for this model and controller).
    vibration : VibrationRecord, optional
        The ``base_vibration`` input (None: no vibration).
    progress : bool
        A progress bar on stderr once the run has taken 2 s.
    started : float, optional
        ``time.monotonic()`` when the wall budget
        (``settings.max_wall_seconds``) starts (default now: the model's
        building counts, and a run whose start-up used the budget stops at
        its first step).

    Returns
    -------
    SimulationResult
        The logs (SI) and the summary; raises :class:`SimulationDivergedError` with the
        partial result if the monitor stops the run.

    Examples
    --------
    >>> from gree_drake.simulation.run import simulate
    >>> from gree_drake.simulation.settings import SimulationSettings
    >>> r = simulate(settings=SimulationSettings(duration=0.02))
    >>> r.summary["status"], len(r.t)
    ('ok', 21)
    """
    wall0 = time.monotonic() if started is None else float(started)   # start-up counts
    p = resolve_params(params)
    opts = resolve_options(options)
    elev = ElevationInput() if elevation is None else check_instance(
        "elevation", elevation, ElevationInput)
    if vibration is not None:
        check_instance("vibration", vibration, VibrationRecord,
                       " (load_vibration, or VibrationRecord(t, ax, ay)) or None")
    elev.validate()
    if settings is not None:
        check_instance("settings", settings, SimulationSettings).validate()
    check_mount(opts.mount, p.mass.mount_angle)     # a model option against the geometry
    if opts.friction == "linear":       # the spring relaxed where the run starts
        p = p.with_changes(friction={"spring_rest_angle": elev.eps0})
    if controller is None:
        controller = default_controller(opts.fidelity)
    ctrl = make_controller(p, controller)
    st = SimulationSettings.for_model(opts, ctrl) if settings is None else settings
    label = describe(controller if hasattr(controller, "describe") else ctrl)
    check_fixed_step(p, opts, elev, st, ctrl, controller, vibration=vibration)
    check_log_rate(elev, st)
    run = GreeAssembly(p, opts, elev, st, ctrl, vibration, controller)
    sim = _simulator(run.diagram, st)
    monitor = Monitor(run.diagram, run.gree, st, wall0,
                      ProgressBar(st.duration, wall0) if progress else None,
                      voltage_limit=p.motor.voltage_limit, log=run.logged_rows())
    periodic = st.monitor == "periodic"
    if not periodic:
        sim.set_monitor(monitor)
    failure = None
    watchdog = Watchdog(st.max_wall_seconds)
    try:
        with watchdog:
            sim.Initialize()         # a per-step monitor runs here too
            if periodic:
                failure = _advance_checked(sim, monitor, st)
            else:
                sim.AdvanceTo(st.duration)
    except RuntimeError as e:        # the per-step monitor's stop, or Drake's own error
        failure = monitor.failure or Failure("diverged", str(e))
        if watchdog.fired:
            failure = watchdog.failure(sim.get_context().get_time())
    except KeyboardInterrupt:        # Ctrl-C, or the watchdog: keep what was simulated
        failure = (watchdog.failure(sim.get_context().get_time()) if watchdog.fired else
                   Failure("interrupted", f"{Monitor.INTERRUPTED} at "
                                          f"t = {sim.get_context().get_time():.6g} s"))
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


def check_fixed_step(p, opts, elev, st, ctrl, spec=None,
                     vibration: VibrationRecord | None = None) -> np.ndarray | None:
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
    vibration : VibrationRecord, optional
        The record the run plays: a fixed step must sample it at least as
        finely as it was sampled (:func:`check_record_rate`).
    """
    if not st.error_controlled:
        _check_input_bandwidth(elev, st)
        check_record_rate(vibration, st)
    R = STABILITY.get(st.integrator)
    if st.error_controlled or R is None:
        return None
    q = resolve_params(p).with_changes(friction={"spring_rest_angle": elev.eps0})
    lin = opts.linear_twin()
    try:
        if is_sampled(ctrl) and st.sensor_substeps and (
                lin.bodies, lin.fidelity, lin.compensation) == ("one_body", "full", "none"):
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


#: The fewest fixed steps a period of the track's jitter is sampled with:
#: fewer alias it (at 1 a period a 2000 Hz jitter plays as a constant); and
#: the fewest logged rows a period, whose peak is then within 1.3 %.
STEPS_PER_JITTER_PERIOD = 20


def check_log_rate(elev: ElevationInput, st: SimulationSettings) -> None:
    """Refuse a log too sparse for the track's jitter: the summary's peaks
    and rms are the logged rows', and fewer than
    :data:`STEPS_PER_JITTER_PERIOD` rows a period under-report its peak.

    Parameters
    ----------
    elev : ElevationInput
        The track, with its jitter.
    st : SimulationSettings
        The settings whose ``log_period`` is checked.
    """
    _jitter_sampled(elev, st.log_period, "settings.log_period", "logs", "rows",
                    "the summary's peak and rms are of the logged rows, which need", "")


def _check_input_bandwidth(elev, st) -> None:
    """Refuse a fixed step that samples the track's jitter with fewer than
    :data:`STEPS_PER_JITTER_PERIOD` steps a period: the run would alias it
    into a wrong answer reported as ok."""
    _jitter_sampled(elev, st.max_step, "settings.max_step", "takes", "steps",
                    "a fixed step aliases fewer, and needs",
                    ", or use an error-controlled integrator (settings.fixed_step: false)")


def _jitter_sampled(elev, period: float, field: str, verb: str, what: str, why: str,
                    remedy: str) -> None:
    """Refuse ``period`` (``field``) if it samples the track's jitter fewer
    than :data:`STEPS_PER_JITTER_PERIOD` times a period, saying ``why``."""
    if elev.jitter_amplitude > 0 and period * elev.jitter_hz * STEPS_PER_JITTER_PERIOD > 1:
        raise ValueError(
            f"{field}: {period:g} s {verb} {1 / (period * elev.jitter_hz):.3g} {what} a "
            f"period of the track's {elev.jitter_hz:g} Hz jitter; {why} "
            f"{STEPS_PER_JITTER_PERIOD} a period (under "
            f"{1 / (STEPS_PER_JITTER_PERIOD * elev.jitter_hz):.3g} s){remedy}")


def check_record_rate(vibration: VibrationRecord | None, st: SimulationSettings) -> None:
    """Refuse a fixed step longer than the vibration record's sample
    interval (its median): the record's content above the step's Nyquist
    frequency would alias into a wrong answer reported as ok. An
    error-controlled run, or no record, passes.

    Parameters
    ----------
    vibration : VibrationRecord or None
        The record the run plays.
    st : SimulationSettings
        The settings whose fixed step is checked.
    """
    if vibration is None or st.error_controlled or len(vibration.t) < 2:
        return
    dt = float(np.median(np.diff(np.asarray(vibration.t, float))))
    if st.max_step > dt * (1 + 1e-9):
        raise ValueError(
            f"settings.max_step: a fixed step of {st.max_step:g} s is longer than the "
            f"vibration record's {dt:.3g} s sample interval ({1 / dt:.4g} Hz): its "
            f"content between {0.5 / st.max_step:.4g} and {0.5 / dt:.4g} Hz would alias; "
            f"use a step of at most {dt:.3g} s, resample the record to at most "
            f"{1 / st.max_step:.4g} Hz, or an error-controlled integrator "
            "(settings.fixed_step: false)")


def _advance_checked(sim, monitor, st) -> Failure | None:
    """Advance to ``st.duration`` in pieces of :meth:`SimulationSettings.check_period`,
    the monitor's checks between pieces: no Python on the per-step path.
    Returns the monitor's :class:`~gree_drake.simulation.monitor.Failure`, or None."""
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