"""The GREE block diagram: Fig. 7 (``"full"``) or Fig. 10 (``"reduced"``).

.. pydrake_system::

    name: GREE
    input_ports:
    - elevation
    - elevation_acceleration
    - base_vibration
    - sensor_noise (noise_input=True only)
    output_ports:
    - encoder_angle
    - readout
    - elevation_error
    - motor_voltage
    - motor_current
    - accelerometer_voltage
    - motor_torque
    - friction_torque
    - sensed_tilt
    - rotor_state
    - base_acceleration
    - relative_speed
    - friction_reversals (hybrid friction only)

Inputs (SI): ``elevation`` ``[eps, eps']`` (rad, rad/s), the reflector's
elevation and rate; ``elevation_acceleration`` ``eps''`` (rad/s^2), apart so
that no output but ``base_acceleration`` and ``sensed_tilt`` is direct
feedthrough from an acceleration (a servo whose plant computes ``eps''`` from
its torque can close its loop on ``readout``); :func:`connect_elevation` feeds
both from one ``[eps, eps', eps'']`` signal (the layout of
``TrajectorySource(traj, output_derivative_order=2)``); and
``base_vibration`` ``[x0v'', y0v'']``, the antenna's vibration acceleration at
the GREE in report axes (x down along gravity, y horizontal; m/s^2). The
mount kinematics (Eq. 5, :class:`gree_drake.blocks.mount.MountKinematics`) add
the elevation motion's acceleration at ``l0`` from the elevation axis.

Outputs (SI): ``encoder_angle`` beta = eps - theta1 (rad), ``readout`` the
elevation the GREE reports (rad: the encoder angle, as the report reads it;
a sampled controller's own estimate, :mod:`gree_drake.controllers.lqg`), ``elevation_error``
theta1 (rad), ``motor_voltage`` applied drive voltage (V), ``motor_current``
(A), ``accelerometer_voltage`` (V), ``motor_torque`` (N m), ``friction_torque``
(N m), ``sensed_tilt`` (rad), ``rotor_state`` (see
:class:`gree_drake.blocks.rotor.Rotor`), ``base_acceleration`` of the rotor
axis (m/s^2), ``relative_speed`` theta1' - eps' (rad/s: the bearing's rate,
negated), ``friction_reversals`` (count).

Internal wiring::

    elevation ─┬─────────────────────────────> Rotor ── sensed_tilt ──> Accelerometer
    eps'' ─────┴─> MountKinematics <─ base_vibration  ^ │                    │ voltage,
                         └── base_acceleration ───────┘ │ relative_speed     │ rate
                                                torque  │                    v
                                                     Motor <── voltage_command ── Pid

How each block is modelled is :class:`ModelOptions` (the one place the
options are documented).
"""
from __future__ import annotations

import warnings

from ..controllers.factory import default_controller, make_controller
from ..params import GreeParams, resolve_params
from .compile import PythonFallbackWarning, monolithic
from .symbolic import symbolic_form
from .flat import check_sensor_substeps, flat_gree
from .plain import build_blocks, with_reversal_memory
from .options import Execution, ModelOptions, resolve_options
from .rest import RestInfo
from .stability import warn_if_unstable
from .sampled import NO_CONTROLLER, close_sampled_loop, compiled_controller, is_sampled

def build_gree_diagram(params: GreeParams | None = None, controller=None,
                       options: ModelOptions | None = None, *,
                       break_loop: bool = False,
                       estimator_params: GreeParams | None = None,
                       noise_input: bool = False, execution: Execution | str = "python",
                       sensor_substeps: int = 0, name: str = "GREE",
                       check_stability: bool = True, **model_options):
    """Wire the GREE blocks into a Drake ``Diagram`` (ports: the module docstring).

    With no controller named, a loop that is stable: the lead PID
    (:func:`gree_drake.controllers.lead_pid.design_lead_pid`, Eq. 12 at
    0.01/500/500 Hz with leads on the motor and sensor poles) at full
    fidelity, the report's PID at reduced fidelity (its own model). The
    report's PID on the full model is unstable; a closed loop whose poles at
    rest are in the right half plane is built but warns
    (:class:`UnstableLoopWarning`, its poles attached).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 (the default) or the parameters to build with (SI).
    controller : optional
        The one controller argument: anything
        :func:`gree_drake.controllers.factory.make_controller` takes: a kind
        (``"pid"``, ``"lead_pid"``), a design (``PidGains`` or a 3-tuple
        ``b1, b0, b_minus1``: the report's PID, Eq. 12; ``LeadPidDesign``;
        ``SampledLqg``) or a System with the PID's ports
        (inputs ``accelerometer_voltage``, ``accelerometer_voltage_rate``;
        output ``voltage_command``). A sampled controller (discrete state) is
        closed around the continuous plant and its ``readout`` is the GREE's.
    options : ModelOptions, optional
        How each block is modelled (default ``ModelOptions()``).
    break_loop : bool
        Open the loop at the controller output for loop analysis: input
        ``motor_voltage_command``, output ``controller_output``.
    estimator_params : GreeParams, optional
        The parameters the lever-arm compensator believes (default ``params``).
    noise_input : bool
        Add the input ``sensor_noise`` (rad), added to the sensed tilt: one
        element ``n`` at full fidelity, ``[n, n']`` at reduced; not offered
        for the two-body rotor, whose pendulum senses the tilt itself.
    execution : {'python', 'compiled', 'monolithic'} or Execution
        What runs: ``"python"`` the Python blocks (linearize these);
        ``"compiled"`` every block compiled to Drake C++ primitives from the
        Python block itself (:func:`gree_drake.diagram.compile.compiled`; the
        hybrid friction's reversal memory stays a small Python block run for
        its witness and at reversals); ``"monolithic"`` the fast realization
        :func:`gree_drake.simulation.run.simulate` runs
        (:func:`gree_drake.diagram.flat.flat_gree`): the continuous loop one
        C++ ``SymbolicVectorSystem``, the hybrid bearing as its continuous
        form (no ``friction_reversals`` port), no Python on the per-step
        path. Either of the last two compiles a sampled controller to C++.
        Every execution has the plain blocks' direct feedthrough.
    sensor_substeps : int
        With ``execution="monolithic"`` and a sampled controller (one-body
        rotor, full fidelity, no compensation): the accelerometer as a
        discrete system exact for a tilt linear over each of this many
        sub-periods of the controller's sample
        (:func:`gree_drake.diagram.flat.sampled_sensor`; its voltage then
        feeds through from the tilt); 0 (default): integrated.
    name : str
        The diagram's name.
    check_stability : bool
        Warn (:class:`UnstableLoopWarning`) when the closed loop's
        linearization at rest has a pole in the right half plane (one Drake
        ``Linearize`` of the plain blocks; a sampled controller's loop and a
        user's System in a compiled or hybrid build are not checked); ``False``
        for a study of unstable designs.
    **model_options
        Any :class:`ModelOptions` field by name (``fidelity="reduced"``),
        overriding ``options``.

    Returns
    -------
    pydrake.systems.framework.Diagram
        Subsystems named ``rotor``, ``motor``, ``accelerometer``,
        ``controller``, ``mount`` (and ``compensator``).

    Examples
    --------
    >>> from gree_drake import build_gree_diagram
    >>> d = build_gree_diagram()                 # Fig. 7 with the lead PID
    >>> d.GetInputPort("elevation").size(), d.num_output_ports()
    (2, 12)
    """
    if "fast" in model_options:
        raise TypeError("fast: not an argument; what runs is execution= "
                        "('python', 'compiled' or 'monolithic')")
    p = resolve_params(params)
    opts = resolve_options(options).with_changes(**model_options)
    if noise_input and opts.bodies == "two_body":
        raise ValueError("noise_input: not offered for bodies='two_body' (its "
                         "pendulum senses the tilt itself); use bodies='one_body'")
    run = Execution.of(execution)
    fast = run is not Execution.PYTHON
    hybrid = opts.friction == "hybrid"
    spec = controller
    if spec is None:            # a loop that works: see the docstring
        spec = default_controller(opts.fidelity)
    ctrl = make_controller(p, spec)
    if sensor_substeps != 0 and run is not Execution.MONOLITHIC:
        raise ValueError("sensor_substeps: needs execution='monolithic' (the sampled "
                         "sensor is part of the fast realization)")
    check_sensor_substeps(sensor_substeps, is_sampled(ctrl), opts, noise_input)
    closed = not break_loop and ctrl is not NO_CONTROLLER
    rest = RestInfo.of(p, opts, getattr(ctrl, "lqg_design", spec)) if closed else None
    if run is Execution.MONOLITHIC and _has_symbolic_form(ctrl, name):
        flat = flat_gree(p, opts, None if ctrl is NO_CONTROLLER else ctrl, design=spec,
                         sensor_substeps=sensor_substeps, break_loop=break_loop,
                         noise_input=noise_input, estimator_params=estimator_params,
                         name=name, rest=rest)
        if check_stability and not (break_loop or is_sampled(ctrl) or ctrl is NO_CONTROLLER):
            _warn_if_unstable(p, spec, ctrl, opts, estimator_params, noise_input, name)
        return flat
    if is_sampled(ctrl):        # the continuous plant as built, the controller beside it
        if fast:                # in C++, checked against the realization
            ctrl = compiled_controller(ctrl, spec)
        plant = build_gree_diagram(p, options=opts, controller=NO_CONTROLLER,
                                   estimator_params=estimator_params,
                                   noise_input=noise_input, execution=run, name=name + "_plant")
        diagram = close_sampled_loop(plant, ctrl, break_loop, rest, name)
        diagram.set_name(name)
        return diagram
    if ctrl is NO_CONTROLLER:
        ctrl, break_loop = None, True
    wiring = dict(opts=opts, controller=ctrl, estimator_params=estimator_params,
                  break_loop=break_loop, noise_input=noise_input)
    if run is Execution.MONOLITHIC:     # no fast realization: the blocks as they are
        inner = build_blocks(p, compile_blocks=False, friction_memory="input" if hybrid
                             else "state", export_memory=hybrid, **wiring)
        core = monolithic(inner, name)
        diagram = with_reversal_memory(core, p) if hybrid else core
    else:
        diagram = build_blocks(p, compile_blocks=fast,
                               friction_memory="input" if fast and hybrid else "state",
                               rest=rest, name=name, **wiring)
    diagram.set_name(name)
    if check_stability and not break_loop:    # the poles from its plain blocks
        twin = diagram if not (fast or hybrid) else _plain_twin(p, spec, ctrl, opts, wiring)
        _warn(twin, opts, ctrl, name)
    return diagram


def _warn(twin, opts, ctrl, name):
    hint = ("the report's PID destabilizes the full model; the default "
            "controller (the lead PID) does not" if opts.fidelity == "full"
            and opts.compensation == "none" and getattr(ctrl, "kind", "") == "pid"
            else "")
    warn_if_unstable(twin, name, "with the bearing stuck (its linear spring)"
                     if opts.friction == "hybrid" else "", hint)


def _warn_if_unstable(p, spec, ctrl, opts, estimator_params, noise_input, name):
    """The fast realization's stability warning, from its plain blocks."""
    wiring = dict(opts=opts, controller=ctrl, estimator_params=estimator_params,
                  break_loop=False, noise_input=noise_input)
    _warn(_plain_twin(p, spec, ctrl, opts, wiring), opts, ctrl, name)


def _has_symbolic_form(ctrl, name) -> bool:
    """Whether the fast realization can take ``ctrl`` (a sampled controller or
    none always; a continuous one with a symbolic form), warned where not:
    checked before it is added to a diagram it could not leave."""
    if ctrl is NO_CONTROLLER or is_sampled(ctrl):
        return True
    try:
        symbolic_form(ctrl)
    except ValueError as e:
        warnings.warn(f"{name}: no monolithic form ({e}); its blocks run as they are",
                      PythonFallbackWarning, stacklevel=3)
        return False
    return True


def _plain_twin(p, spec, ctrl, opts, wiring):
    """The loop of a compiled or hybrid build on its plain blocks, the bearing
    as its linear spring: what can be linearized of it. ``None`` when the
    controller is a System of the user's (it cannot sit in two diagrams)."""
    again = make_controller(p, spec)
    if again is ctrl:
        return None
    return build_blocks(p, **dict(wiring, opts=opts.linear_twin(), controller=again),
                        compile_blocks=False)


