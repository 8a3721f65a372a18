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
from pydrake.symbolic import Expression, Variable, Variables
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (AffineSystem, Demultiplexer, LinearSystem,
                                        Multiplexer, Saturation, SymbolicVectorSystem)

from ..holds import foh
from .compile import agrees, is_linear, linear_model
from .symbolic import (OPTIONAL_INPUTS, WRAP_DYNAMICS, affine_in, as_expression, mux_into,
                       ports_of, symbolic_form)
from .options import ModelOptions
from .sampled import compiled_controller, is_sampled
from .state import continuous_state_names
from .wiring import build_blocks, plant_without_sensor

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
    if opts.friction != "hybrid":
        return False, p, opts
    q = p.with_changes(friction={"material_factor": 1.0})
    return True, q, opts.with_changes(friction="dahl")


def sensor_substeps_for(substeps, sampled: bool, opts: ModelOptions) -> int:
    """``substeps`` checked: an integer from 0 to 64, nonzero only with a
    sampled controller on the one-body rotor at full fidelity without
    compensation (elsewhere the sensor feeds back into the plant); a
    ``ValueError`` naming ``sensor_substeps`` otherwise.

    Parameters
    ----------
    substeps : int
        Sub-periods of the controller's sample (0: the sensor integrated).
    sampled : bool
        Whether the controller is sampled.
    opts : ModelOptions
        The model options.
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
    return int(substeps)


def flat_plant(plain, name: str, unclipped=None, limit: float = math.inf):
    """The continuous diagram ``plain`` as C++ primitives with its ports and its
    feedthrough (:func:`add_flat`; ``unclipped``, the same blocks without
    the drive limit, behind a ``Saturation`` at ``limit`` V), checked against
    ``plain`` at random states and inputs; ``ValueError`` saying why where it
    has no symbolic form or the two disagree.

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
    """
    b = DiagramBuilder()
    outs = _add_limited(b, plain if unclipped is None else unclipped, limit, None)
    for port_name, port in outs.items():
        b.ExportOutput(port, port_name)
    flat = b.Build()
    flat.set_name(name)
    if not agrees(plain, flat):
        raise ValueError("its compiled form disagrees with its blocks at random points")
    return flat


def add_flat(b, plain, internal: dict) -> dict:
    """Add ``plain`` (continuous state only) to builder ``b`` as few C++ systems
    as it takes to keep its feedthrough: one ``SymbolicVectorSystem`` (named
    :data:`~gree_drake.diagram.symbolic.WRAP_DYNAMICS`) holding the state and
    every output that reads the state alone, and per set of input ports read,
    one ``AffineSystem`` of the affine outputs reading exactly those (and the
    state) and one ``SymbolicVectorSystem`` of the others (with a constant
    dummy state: a stateless one aborts drake 1.51.1). Each input port of
    ``plain`` named in ``internal`` (``{name: output port}``) is fed from that
    port; the others are exported under their names through an identity gain
    (unconnected, the first evaluation names the public port). Returns
    ``{output name: port}``. Every leaf is evaluated at every time advance
    (the simulator's cost grows with their number): this keeps them few.

    Parameters
    ----------
    b : DiagramBuilder
        The builder.
    plain : Diagram
        The plain blocks.
    internal : dict
        Inputs fed inside the builder.
    """
    x, us, f, gs = symbolic_form(plain)
    ins, outs = ports_of(plain, "in"), ports_of(plain, "out")
    if not len(x):
        raise ValueError("no continuous state")
    sources = [internal.get(p_.get_name(), _Exported(p_.get_name(), p_.size()))
               for p_ in ins]
    groups, state_only = {}, []
    for j, p_ in enumerate(outs):
        g = [as_expression(e) for e in gs[j]]
        used = Variables()
        for e in g:
            used.insert(e.GetVariables())
        deps = tuple(i for i, u in enumerate(us) if any(used.include(v) for v in u))
        if not deps:
            state_only.append((p_.get_name(), g))
            continue
        args = np.concatenate([x] + [us[i] for i in deps])
        kind = "affine" if affine_in(g, args) is not None else "nonlinear"
        groups.setdefault((deps, kind), []).append((p_.get_name(), g))
    u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
    core = b.AddNamedSystem(WRAP_DYNAMICS, SymbolicVectorSystem(
        state=x, input=u_all, dynamics=[as_expression(e) for e in f],
        output=[as_expression(v) for v in x] + [e for _, g in state_only for e in g]))
    if us:
        _mux_into(b, "inputs", sources, core.get_input_port())
    core.gree_state_names = continuous_state_names(plain)     # the blocks' names
    ports = _split(b, "dynamics_outputs", core.get_output_port(),
                   [("state", list(x))] + state_only)
    x_port = ports.pop("state")
    for k, ((deps, kind), members) in enumerate(groups.items()):
        exprs = [e for _, g in members for e in g]
        used = Variables()
        for e in exprs:
            used.insert(e.GetVariables())
        with_x = any(used.include(v) for v in x)
        args = np.concatenate(([x] if with_x else []) + [us[i] for i in deps])
        srcs = ([x_port] if with_x else []) + [sources[i] for i in deps]
        label = "_".join(n for n, _ in members)
        if kind == "affine":
            D, y0 = affine_in(exprs, args)
            if (len(srcs) == 1 and not isinstance(srcs[0], _Exported) and D.shape[0] == D.shape[1]
                    and np.array_equal(D, np.eye(len(D))) and not np.any(y0)):
                ports.update(_split(b, f"{label}_outputs", srcs[0], members))
                continue                # an input as it is (the drive limit's output)
            system = AffineSystem(D=D, y0=y0)
        else:
            system = SymbolicVectorSystem(state=[Variable(f"{label}_dummy")],
                                          dynamics=[Expression(0.0)], input=args,
                                          output=exprs)
        out = b.AddNamedSystem(f"out_{label}", system)
        _mux_into(b, f"{label}_inputs", srcs, out.get_input_port())
        ports.update(_split(b, f"{label}_outputs", out.get_output_port(), members))
    return {p_.get_name(): ports[p_.get_name()] for p_ in outs}


def _add_limited(b, plain, limit, command):
    """:func:`add_flat` of ``plain``, its ``motor_voltage_command`` fed from
    ``command`` (None: exported) through a ``Saturation`` at ``limit``."""
    if math.isinf(limit) or not plain.HasInputPort("motor_voltage_command"):
        return add_flat(b, plain, {} if command is None else
                        {"motor_voltage_command": command})
    sat = b.AddNamedSystem("drive_limit", Saturation([-limit], [limit]))
    if command is None:         # exported in its place among the inputs
        return add_flat(b, plain, {"motor_voltage_command": _Exported(
            "motor_voltage_command", 1, via=sat)})
    b.Connect(command, sat.get_input_port())
    return add_flat(b, plain, {"motor_voltage_command": sat.get_output_port()})


class _Exported:
    """An input of the flat plant exported under ``name`` (``size`` elements):
    the first sink it reaches is exported, the rest connected to it (or,
    ``via`` a system, that system's input exported and its output fed)."""

    def __init__(self, name, size, via=None):
        self.name, self.n, self.done, self.via = name, size, False, via

    def size(self):
        return self.n


def _mux_into(b, name, sources, sink):
    """Stack ``sources`` (output ports, or :class:`_Exported` inputs) into ``sink``."""
    # named with the public inputs it takes, so that one left unconnected is
    # named by Drake's error ("InputPort[0] (u0) of ...inputs[u0=elevation]")
    public = ",".join(f"u{i}={s_.name}" for i, s_ in enumerate(sources)
                      if isinstance(s_, _Exported))
    m = b.AddNamedSystem(f"{name}[{public}]" if public else name,
                         Multiplexer([s_.size() for s_ in sources]))
    for i, s_ in enumerate(sources):
        if isinstance(s_, _Exported) and s_.via is not None:    # through a system
            if not s_.done:
                b.ExportInput(s_.via.get_input_port(), s_.name)
                s_.done = True
            b.Connect(s_.via.get_output_port(), m.get_input_port(i))
        elif isinstance(s_, _Exported):
            if s_.done:
                b.ConnectInput(s_.name, m.get_input_port(i))
            else:
                b.ExportInput(m.get_input_port(i), s_.name)
                s_.done = True
        else:
            b.Connect(s_, m.get_input_port(i))
    b.Connect(m.get_output_port(), sink)


def _split(b, name, port, members) -> dict:
    """``{member name: port}``: ``port`` split into the members' rows (itself
    where there is one)."""
    if len(members) == 1:
        return {members[0][0]: port}
    demux = b.AddNamedSystem(name, Demultiplexer([len(g) for _, g in members]))
    b.Connect(port, demux.get_input_port())
    return {n: demux.get_output_port(k) for k, (n, _) in enumerate(members)}


def flat_gree(p, opts: ModelOptions, ctrl, *, design=None, sensor_substeps: int = 0,
              break_loop: bool = False, noise_input: bool = False,
              estimator_params=None, name: str = "GREE"):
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
        many sub-periods of its sample (0: integrated).
    break_loop : bool
        Open the loop at the controller output.
    noise_input : bool
        The ``sensor_noise`` input (the sensor integrated only).
    estimator_params : GreeParams, optional
        What the lever-arm compensator believes.
    name : str
        The diagram's name.
    """
    _, run_p, run_opts = continuous_form(p, opts)
    sampled = is_sampled(ctrl)
    substeps = sensor_substeps_for(sensor_substeps, sampled, run_opts)
    if substeps and noise_input:
        raise ValueError("noise_input: not offered with sensor_substeps (the sampled "
                         "sensor reads the tilt alone)")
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
    plant = flat_plant(plain, name, unclipped, limit)     # checked against the blocks
    if sampled:
        plant = _closed(unclipped, limit, ctrl, design, block, substeps, break_loop)
    plant.set_name(name)
    plant.realization = "monolithic"        # what a run's summary names
    return plant


def _closed(plain, limit, ctrl, design, sensor_block, substeps, break_loop):
    """The flat plant (``plain`` unclipped, behind a drive ``limit``), the
    sampled sensor and the compiled sampled controller in one builder (a
    nested diagram per part would cost at every time advance): the ports of
    :func:`gree_drake.diagram.sampled.close_sampled_loop`."""
    b = DiagramBuilder()
    # the plant first, so that its state comes first (the rotor's theta1 at 0)
    sat = None if break_loop else b.AddNamedSystem("drive_limit", Saturation(
        [-min(limit, 1e300)], [min(limit, 1e300)]))
    outs = (_add_limited(b, plain, limit, None) if break_loop else
            add_flat(b, plain, {"motor_voltage_command": sat.get_output_port()}))
    c = b.AddNamedSystem("controller", compiled_controller(ctrl, design))
    if sat is not None:
        b.Connect(c.GetOutputPort("voltage_command"), sat.get_input_port())
    if sensor_block is not None:
        period = ctrl.GetUniquePeriodicDiscreteUpdateAttribute().period_sec()
        sensor = b.AddNamedSystem("accelerometer", sampled_sensor(sensor_block,
                                                                  period / substeps))
        b.Connect(outs["sensed_tilt"], sensor.get_input_port())
        outs["accelerometer_voltage"] = sensor.get_output_port()
    for k in range(c.num_input_ports()):
        port = c.get_input_port(k)
        if port.get_name() not in outs:
            raise ValueError(f"controller: reads {port.get_name()!r}, which the GREE "
                             "does not measure")
        b.Connect(outs[port.get_name()], port)
    if break_loop:
        b.ExportOutput(c.GetOutputPort("voltage_command"), "controller_output")
    for port_name, port in outs.items():
        if not (port_name == "readout" and c.HasOutputPort("readout")):
            b.ExportOutput(port, port_name)
    if c.HasOutputPort("readout"):              # what the GREE reports: the estimate
        b.ExportOutput(c.GetOutputPort("readout"), "readout")
    if c.HasOutputPort("estimate"):
        b.ExportOutput(c.GetOutputPort("estimate"), "controller_estimate")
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
