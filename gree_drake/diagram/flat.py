"""The GREE as :func:`gree_drake.simulation.run.simulate` runs it, as an ordinary
Drake ``Diagram`` with the public ports: the fast realization
(``build_gree_diagram(..., execution="monolithic")``, :func:`flat_gree`).

- The continuous plant (with a continuous controller, the whole loop) is one
  C++ ``SymbolicVectorSystem`` holding the state, from the plain blocks' own
  conversion to Expression; each output port that reads an input is a dense
  ``AffineSystem`` (or a small ``SymbolicVectorSystem``) of the state and
  exactly the input ports it reads (:func:`gree_drake.diagram.compile.symbolic_wrap`),
  so Drake sees the plain blocks' feedthrough: a servo closes its loop on
  ``readout`` with nothing in between.
- The hybrid bearing runs as its continuous form, Eq. 8 as Dahl's equation
  with ``i = 1`` (:data:`DAHL_FORM`): between reversals the two are the same
  equation (docs/errata.md), and no witness runs in Python. There is
  therefore no ``friction_reversals`` port; count reversals from
  ``relative_speed`` (:func:`gree_drake.blocks.friction.count_reversals`).
- A sampled controller is compiled to C++ beside the plant
  (:func:`gree_drake.diagram.sampled.compiled_controller`); with
  ``sensor_substeps`` the accelerometer is a discrete system exact for a
  tilt linear over each sub-period (:func:`sampled_sensor`), which takes its
  2 kHz double pole out of the integrated state.

Checked against the plain blocks at random states and inputs (1e-9 relative)
when built; a plant without a symbolic form (a user's controller) raises
``ValueError``.
"""
from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, Saturation

from ..holds import foh
from .compile import agrees, is_linear, linear_model
from .flatten import add_flat
from .symbolic import symbolic_form
from .options import ModelOptions
from .rest import add_rest_check
from .sampled import compiled_controller, is_sampled, wire_sampled_loop
from .plain import build_blocks, plant_without_sensor

#: What runs in place of the hybrid friction in the fast realization.
DAHL_FORM = ("dahl (i = 1): Eq. 8's continuous form, in place of the hybrid "
             "memory; reversals counted from the logged bearing rate")


def continuous_form(p, opts):
    """``(replaced, params, options)``: with hybrid friction, the model the fast
    realization runs in its place, Eq. 8's continuous form (Dahl, ``i = 1``;
    :data:`DAHL_FORM`); else the model as it is.

    Parameters
    ----------
    p : GreeParams
        The parameters.
    opts : ModelOptions
        The model options.

    Returns
    -------
    (bool, GreeParams, ModelOptions)
        Whether the bearing was replaced, and the parameters and options run.
    """
    if opts.continuous_twin() is opts:
        return False, p, opts
    q = p.with_changes(friction={"material_factor": 1.0})
    return True, q, opts.continuous_twin()


def check_sensor_substeps(substeps, sampled: bool, opts: ModelOptions,
                         noise_input: bool = False) -> int:
    """``substeps`` checked: an integer from 0 to 64, nonzero only with a
    sampled controller on the one-body rotor at full fidelity without
    compensation (elsewhere the sensor feeds back into the plant) and without
    ``noise_input``; a ``ValueError`` naming the field otherwise.

    Parameters
    ----------
    substeps : int
        Sub-periods of the controller's sample (0: the sensor integrated).
    sampled : bool
        Whether the controller is sampled.
    opts : ModelOptions
        The model options.
    noise_input : bool
        Whether the ``sensor_noise`` input is asked for.
    """
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or not (
            0 <= substeps <= 64):
        raise ValueError(f"sensor_substeps: must be an integer from 0 to 64 (got {substeps!r})")
    if substeps and not sampled:
        raise ValueError("sensor_substeps: needs a sampled controller (the sensor is "
                         "sampled at a fraction of its period)")
    if substeps and (opts.bodies, opts.fidelity, opts.compensation) != (
            "one_body", "full", "none"):
        raise ValueError("sensor_substeps: needs bodies='one_body', fidelity='full' and "
                         "compensation='none' (elsewhere the sensor feeds back into the plant)")
    if substeps and noise_input:
        raise ValueError("noise_input: not offered with sensor_substeps (the sampled "
                         "sensor reads the tilt alone)")
    return int(substeps)


def flat_plant(plain, name: str, unclipped=None, limit: float = math.inf,
               rtol: float = 1e-9, form=None, rest=None):
    """The continuous diagram ``plain`` as C++ primitives with its ports and its
    feedthrough (:func:`gree_drake.diagram.flatten.add_flat`; ``unclipped``,
    the same blocks without the drive limit, behind a ``Saturation`` at
    ``limit`` V), checked against ``plain`` at random states and inputs
    (``rtol`` relative); ``ValueError`` saying why where it has no symbolic
    form or the two disagree.

    Parameters
    ----------
    plain : Diagram
        Continuous state only (the GREE's plain blocks).
    name : str
        The result's name.
    unclipped : Diagram, optional
        ``plain`` with an unlimited drive (default ``plain``).
    limit : float
        The drive limit, V (inf: none).
    rtol : float
        The check's relative tolerance.
    form : tuple, optional
        The symbolic form of ``unclipped`` (or ``plain``), if already taken.
    rest : RestInfo, optional
        Add the start check (:func:`gree_drake.diagram.rest.add_rest_check`).
    """
    b = DiagramBuilder()
    outs = _add_limited(b, plain if unclipped is None else unclipped, limit, None, form)
    for port_name, port in outs.items():
        b.ExportOutput(port, port_name)
    if rest is not None:
        add_rest_check(b, rest, name)
    flat = b.Build()
    flat.set_name(name)
    if not agrees(plain, flat, rtol=rtol):
        raise ValueError("its compiled form disagrees with its blocks at random points")
    return flat


def _add_limited(b, plain, limit, command, form=None):
    """:func:`~gree_drake.diagram.flatten.add_flat` of ``plain``, its
    ``motor_voltage_command`` fed from ``command`` (None: exported) through a
    ``Saturation`` at ``limit`` (none where it is infinite)."""
    if math.isinf(limit) or not plain.HasInputPort("motor_voltage_command"):
        return add_flat(b, plain, {} if command is None else
                        {"motor_voltage_command": command}, form)
    sat = b.AddNamedSystem("drive_limit", Saturation([-limit], [limit]))
    if command is None:         # exported in its place among the inputs
        return add_flat(b, plain, {"motor_voltage_command": (sat.get_input_port(),
                                                             sat.get_output_port())}, form)
    b.Connect(command, sat.get_input_port())
    return add_flat(b, plain, {"motor_voltage_command": sat.get_output_port()}, form)


def flat_gree(p, opts: ModelOptions, ctrl, *, design=None, sensor_substeps: int = 0,
              break_loop: bool = False, noise_input: bool = False,
              estimator_params=None, name: str = "GREE", rest=None):
    """The fast realization of the GREE (the module docstring): a Diagram with
    the ports of the plain one (less ``friction_reversals``).

    Parameters
    ----------
    p : GreeParams
        The parameters.
    opts : ModelOptions
        The model options.
    ctrl : System or None
        The realized controller (None: none, input ``motor_voltage_command``).
    design : optional
        The controller's design (a sampled LQG's, to realize it compiled).
    sensor_substeps : int
        With a sampled controller, the accelerometer sampled exactly at this
        many sub-periods of its sample (0: integrated;
        :func:`check_sensor_substeps`).
    break_loop : bool
        Open the loop at the controller output.
    noise_input : bool
        The ``sensor_noise`` input (the sensor integrated only).
    estimator_params : GreeParams, optional
        What the lever-arm compensator believes.
    name : str
        The diagram's name.
    rest : RestInfo, optional
        A closed loop's rest (:mod:`gree_drake.diagram.rest`): its start check.
    """
    _, run_p, run_opts = continuous_form(p, opts)
    sampled = is_sampled(ctrl)
    substeps = check_sensor_substeps(sensor_substeps, sampled, run_opts, noise_input)
    outside = break_loop or sampled or ctrl is None     # the command is an input

    def plain_blocks(q):
        if substeps:
            return plant_without_sensor(q, run_opts)
        return build_blocks(q, run_opts, None if sampled else ctrl, estimator_params,
                            outside, noise_input, False), None
    # the drive limit, where the command comes in from outside, as a Saturation
    # in front of the flat plant (not a clip in its expressions, whose output
    # would need a system of its own at every step)
    limit = run_p.motor.voltage_limit if outside else math.inf
    plain, block = plain_blocks(run_p)
    unclipped = plain if math.isinf(limit) else plain_blocks(
        run_p.with_changes(motor={"voltage_limit": math.inf}))[0]
    form = symbolic_form(unclipped)
    plant = flat_plant(plain, name, unclipped, limit, form=form,      # checked
                       rest=None if sampled else rest)
    if sampled:         # the same expressions, closed in one builder
        if not break_loop and _sends_within(design, limit):
            limit = math.inf    # the command is limited already: the clip is the identity
        plant = _closed(unclipped, form, limit, ctrl, design, block, substeps, break_loop,
                        rest, name)
    plant.set_name(name)
    plant.realization = "monolithic"        # what a run's summary names
    return plant


def _sends_within(design, limit) -> bool:
    """Whether the compiled controller of ``design`` only ever commands within
    ``+/-limit`` V: a sampled LQG's realization sends the command after its own
    drive limit (:func:`gree_drake.controllers.lqg.sampled_lqg_system`)."""
    return (hasattr(design, "realize_compiled")
            and getattr(design, "voltage_limit", math.inf) <= limit)


def _closed(plain, form, limit, ctrl, design, sensor_block, substeps, break_loop,
            rest=None, name="GREE"):
    """The flat plant (``plain`` unclipped, behind a drive ``limit``), the
    sampled sensor and the compiled sampled controller in one builder (a
    nested diagram per part would cost at every time advance), wired as
    :func:`gree_drake.diagram.sampled.close_sampled_loop` wires them."""
    b = DiagramBuilder()
    # the plant first, so that its state comes first (the rotor's theta1 at 0);
    # the command from the controller added after it, through a pass-through
    # point: the drive limit, or the command register's own output
    sat = None if break_loop or math.isinf(limit) else b.AddNamedSystem(
        "drive_limit", Saturation([-limit], [limit]))
    later = [] if sat is None and not break_loop else None     # sinks, fed below
    command = None if break_loop else (sat.get_output_port() if sat is not None else later)
    outs = (_add_limited(b, plain, limit, None, form) if break_loop else
            add_flat(b, plain, {"motor_voltage_command": command}, form))
    c = b.AddNamedSystem("controller", compiled_controller(ctrl, design))
    if sat is not None:
        b.Connect(c.GetOutputPort("voltage_command"), sat.get_input_port())
    for sink in later or ():
        b.Connect(c.GetOutputPort("voltage_command"), sink)
    if sensor_block is not None:
        period = ctrl.GetUniquePeriodicDiscreteUpdateAttribute().period_sec()
        sensor = b.AddNamedSystem("accelerometer", sampled_sensor(sensor_block,
                                                                  period / substeps))
        b.Connect(outs["sensed_tilt"], sensor.get_input_port())
        outs["accelerometer_voltage"] = sensor.get_output_port()
    wire_sampled_loop(b, outs, c, break_loop)
    if rest is not None:
        add_rest_check(b, rest, name)
    return b.Build()


def sampled_sensor(block, h: float):
    """The linear sensor ``block`` (the second-order accelerometer: input
    ``tilt``, output ``voltage``) as a discrete ``LinearSystem`` of period
    ``h`` that is exact where the tilt is linear over each period (a
    first-order hold, :func:`gree_drake.holds.foh`): its state is
    the sensor's at the last sample and the tilt there, and its output the
    sensor's voltage now, from them and the tilt now. Exact at the samples
    (where the sampled controller and the logger read it) after the first,
    and at the first when the tilt starts at zero; between samples it is
    the voltage one period after the last sample. Its output therefore
    feeds through from the tilt. Derived from the block's own Jacobians
    (:func:`gree_drake.diagram.compile.linear_model`), which must describe
    it exactly (:func:`~gree_drake.diagram.compile.is_linear`).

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
