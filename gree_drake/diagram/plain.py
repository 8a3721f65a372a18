"""The plain GREE diagram wired from its blocks (:func:`build_blocks`), the plant
without its sensor (:func:`plant_without_sensor`) and the hybrid friction's
memory closed around a continuous core (:func:`with_reversal_memory`): what
:func:`gree_drake.diagram.build.build_gree_diagram` and the flat realization
(:mod:`gree_drake.diagram.flat`) build on."""
from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer, PassThrough

from ..blocks.accelerometer import Accelerometer
from ..blocks.bearing import BearingFriction
from ..blocks.motor import Motor
from ..blocks.mount import MountKinematics
from ..blocks.rotor import Rotor
from ..controllers.compensator import LeverArmCompensator
from ..params import GreeParams, resolve_params
from .compile import compiled
from .options import ModelOptions, resolve_options
from .rest import add_rest_check

def plant_without_sensor(params: GreeParams | None = None,
                         options: ModelOptions | None = None):
    """The plain GREE plant (no controller: input ``motor_voltage_command``)
    without its accelerometer, and that accelerometer block: the plant's
    ``sensed_tilt`` output is the accelerometer's ``tilt`` input, and the
    plant has no ``accelerometer_voltage`` output. For a simulation that
    realizes the sensor on its own (:mod:`gree_drake.simulation.run`); the
    one-body rotor at full fidelity without compensation only (elsewhere the
    sensor feeds back into the plant).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    options : ModelOptions, optional
        One-body rotor, full fidelity, no compensation.

    Returns
    -------
    (Diagram, Accelerometer)
        The plant and its sensor block.
    """
    p = resolve_params(params)
    opts = resolve_options(options)
    if (opts.bodies, opts.fidelity, opts.compensation) != ("one_body", "full", "none"):
        raise ValueError("options: the sensor stands apart only on the one-body rotor "
                         "at full fidelity without compensation")
    d = build_blocks(p, opts, None, None, True, False, False, sensor=False)
    return d, Accelerometer(p, **opts.block_arguments()["accelerometer"])


def build_blocks(p, opts, controller, estimator_params, break_loop, noise_input,
                 compile_blocks, friction_memory="state", export_memory=False, sensor=True,
                 rest=None, name="GREE"):
    """The GREE diagram wired from its blocks.

    Parameters
    ----------
    p : GreeParams
        The parameters.
    opts : ModelOptions
        The model options.
    controller : System or None
        The controller (None: the loop open at the drive).
    estimator_params : GreeParams or None
        What the lever-arm compensator believes.
    break_loop : bool
        Export ``motor_voltage_command`` (and ``controller_output``).
    noise_input : bool
        The ``sensor_noise`` input.
    compile_blocks : bool
        Each block compiled to C++ primitives.
    friction_memory : {'state', 'input'}
        Where the hybrid friction's memory lives: the rotor's own state, or an
        input fed by a hybrid ``BearingFriction`` beside the rotor.
    export_memory : bool
        With ``"input"``, its ports exported instead (input
        ``friction_memory``, output ``bearing_motion`` ``[beta, beta']``), for
        :func:`with_reversal_memory`.
    sensor : bool
        Include the accelerometer.
    rest : RestInfo, optional
        Add the start check (:func:`gree_drake.diagram.rest.add_rest_check`).
    name : str
        The GREE's name, for the start check's message.
    """
    b = DiagramBuilder()
    blocks = _add_blocks(b, p, opts, controller, estimator_params, compile_blocks,
                         friction_memory, export_memory, sensor)
    _wire_elevation(b, blocks)
    _wire_drive(b, blocks, opts, break_loop)
    if sensor:
        _wire_sensor(b, blocks, opts, noise_input)
    if friction_memory == "input":
        _wire_memory(b, blocks, external=export_memory)
    _export_outputs(b, blocks)
    if rest is not None:
        add_rest_check(b, rest, name)
    return b.Build()


def with_reversal_memory(core, p):
    """``core`` (a GREE with its memory exported) closed around its reversal
    memory (a hybrid BearingFriction): the same ports as the GREE diagram.

    Parameters
    ----------
    core : Diagram
        The GREE with input ``friction_memory`` and output ``bearing_motion``.
    p : GreeParams
        The parameters.
    """
    b = DiagramBuilder()
    gree = b.AddNamedSystem("gree_continuous", core)
    memory = b.AddNamedSystem("reversal_memory", BearingFriction(p, "hybrid"))
    b.Connect(gree.GetOutputPort("bearing_motion"), memory.GetInputPort("motion"))
    b.Connect(memory.GetOutputPort("memory"), gree.GetInputPort("friction_memory"))
    for i in range(gree.num_input_ports()):
        port = gree.get_input_port(i)
        if port.get_name() != "friction_memory":
            b.ExportInput(port, port.get_name())
    for i in range(gree.num_output_ports()):
        port = gree.get_output_port(i)
        if port.get_name() != "bearing_motion":
            b.ExportOutput(port, port.get_name())
    return b.Build()


def _wire_memory(b, blk, external):
    """The rotor's bearing motion ``[beta, beta'] = [encoder_angle,
    -relative_speed]`` to the reversal memory, and its memory to the rotor."""
    rotor = blk["rotor"]
    both = b.AddNamedSystem("bearing_motion_inputs", Multiplexer([1, 1]))
    motion = b.AddNamedSystem("bearing_motion", MatrixGain(np.diag([1.0, -1.0])))
    b.Connect(rotor.GetOutputPort("encoder_angle"), both.get_input_port(0))
    b.Connect(rotor.GetOutputPort("relative_speed"), both.get_input_port(1))
    b.Connect(both.get_output_port(), motion.get_input_port())
    if external:
        b.ExportInput(rotor.GetInputPort("friction_memory"), "friction_memory")
        b.ExportOutput(motion.get_output_port(), "bearing_motion")
        return
    b.Connect(motion.get_output_port(), blk["reversal_memory"].GetInputPort("motion"))
    b.Connect(blk["reversal_memory"].GetOutputPort("memory"),
              rotor.GetInputPort("friction_memory"))


def _add_blocks(b, p, opts, controller, estimator_params, fast, friction_memory,
                export_memory, sensor=True) -> dict:
    """The blocks of Fig. 7 under their names, compiled when ``fast``
    (without the accelerometer, ``sensor=False``)."""
    args = opts.block_arguments()
    blocks = {
        "rotor": Rotor(p, **args["rotor"], friction_memory=friction_memory),
        "motor": Motor(p, **args["motor"]),
        "accelerometer": Accelerometer(p, **args["accelerometer"]),
        "mount": MountKinematics(p, **args["mount"]),
    }
    if not sensor:
        del blocks["accelerometer"]
    if controller is not None:
        blocks["controller"] = controller
    if opts.compensation == "lever_arm":
        pe = p if estimator_params is None else estimator_params
        two_body = opts.bodies == "two_body"
        blocks["compensator"] = LeverArmCompensator(
            pe, friction=opts.friction,
            lever_arm=pe.effective_lever_arm if two_body else pe.sensor_lever_arm,
            gain=opts.compensation_gain, form="output" if two_body else "input")
    added = {}
    for key, system in blocks.items():
        # the hybrid friction's memory (discrete, witness events) stays Python
        python_only = (key == "rotor" and opts.friction == "hybrid"
                       and friction_memory == "state")
        if fast and not python_only:
            system = compiled(system)
        added[key] = b.AddNamedSystem(key, system)
    if friction_memory == "input" and not export_memory:
        added["reversal_memory"] = b.AddNamedSystem("reversal_memory",
                                                    BearingFriction(p, "hybrid"))
    return added


def _wire_elevation(b, blk):
    """``elevation`` ``[eps, eps']`` to the rotor and the mount,
    ``elevation_acceleration`` ``eps''`` to the mount only: nothing but the
    base acceleration and what senses it depends at once on ``eps''``."""
    # identity gains, not PassThroughs (which read an unconnected input as
    # zero): left unconnected, the first evaluation names the public port
    ports = {}
    for name, n in (("elevation", 2), ("elevation_acceleration", 1),
                    ("base_vibration", 2)):
        gain = b.AddNamedSystem(name, MatrixGain(np.eye(n)))
        b.ExportInput(gain.get_input_port(), name)
        ports[name] = gain.get_output_port()
    b.Connect(ports["elevation"], blk["rotor"].GetInputPort("elevation"))
    b.Connect(ports["elevation"], blk["mount"].GetInputPort("elevation"))
    b.Connect(ports["elevation_acceleration"],
              blk["mount"].GetInputPort("elevation_acceleration"))
    b.Connect(ports["base_vibration"], blk["mount"].GetInputPort("vibration"))
    b.Connect(blk["mount"].GetOutputPort("base_acceleration"),
              blk["rotor"].GetInputPort("base_acceleration"))


def _wire_drive(b, blk, opts, break_loop):
    """Controller to motor (or the broken loop's ports), motor to rotor, back EMF."""
    motor, rotor, ctrl = blk["motor"], blk["rotor"], blk.get("controller")
    if break_loop or ctrl is None:
        b.ExportInput(motor.GetInputPort("voltage_command"), "motor_voltage_command")
        if ctrl is not None:
            b.ExportOutput(ctrl.GetOutputPort("voltage_command"), "controller_output")
    else:
        b.Connect(ctrl.GetOutputPort("voltage_command"),
                  motor.GetInputPort("voltage_command"))
    b.Connect(motor.GetOutputPort("torque"), rotor.GetInputPort("motor_torque"))
    if opts.back_emf == "relative":
        b.Connect(rotor.GetOutputPort("relative_speed"), motor.GetInputPort("shaft_speed"))
    else:
        select = np.zeros((1, rotor.GetOutputPort("state").size()))
        select[0, 2 if opts.bodies == "two_body" else 1] = 1.0      # theta1'
        absolute = b.AddNamedSystem("rotor_absolute_speed", MatrixGain(select))
        b.Connect(rotor.GetOutputPort("state"), absolute.get_input_port())
        b.Connect(absolute.get_output_port(), motor.GetInputPort("shaft_speed"))
    comp = blk.get("compensator")
    if comp is not None:
        b.Connect(motor.GetOutputPort("current"), comp.GetInputPort("motor_current"))
        b.Connect(rotor.GetOutputPort("encoder_angle"), comp.GetInputPort("encoder_angle"))
        b.Connect(rotor.GetOutputPort("relative_speed"),
                  comp.GetInputPort("relative_speed"))


def _wire_sensor(b, blk, opts, noise_input):
    """Rotor to accelerometer (through the compensation and the noise input)
    and the accelerometer's voltage and rate to the controller."""
    rotor, accel, comp = blk["rotor"], blk["accelerometer"], blk.get("compensator")
    sensed = accel
    if opts.bodies == "two_body":
        b.Connect(rotor.GetOutputPort("pendulum_deflection"),
                  accel.GetInputPort("pendulum_deflection"))
        b.Connect(accel.GetOutputPort("rebalance_torque"),
                  rotor.GetInputPort("rebalance_torque"))
        if comp is not None:            # output form: on the accelerometer's voltage
            for port in ("voltage", "voltage_rate"):
                b.Connect(accel.GetOutputPort(port),
                          comp.GetInputPort(f"accelerometer_{port}"))
            sensed = comp
    else:
        _wire_tilt(b, rotor, accel, comp, opts.fidelity == "full", noise_input)
    ctrl = blk.get("controller")
    if ctrl is None:
        return
    for port in ("voltage", "voltage_rate"):        # what the controller reads
        if ctrl.HasInputPort(f"accelerometer_{port}"):
            b.Connect(sensed.GetOutputPort(port), ctrl.GetInputPort(f"accelerometer_{port}"))
    if ctrl.HasInputPort("encoder_angle"):
        b.Connect(rotor.GetOutputPort("encoder_angle"), ctrl.GetInputPort("encoder_angle"))


def _wire_tilt(b, rotor, accel, comp, full, noise_input):
    """The one-body rotor's sensed tilt (less the compensator's estimate,
    plus the noise input) into the accelerometer; its rate when static."""
    tilt = rotor.GetOutputPort("sensed_tilt")
    if comp is not None:                # input form: before the sensor's filter
        tilt = _add(b, "compensated_tilt", tilt, comp.GetOutputPort("tilt_correction"),
                    0, sign=-1.0)
    tilt_rate = None if full else rotor.GetOutputPort("sensed_tilt_rate")
    if noise_input:
        noise = b.AddNamedSystem("sensor_noise", PassThrough(1 if full else 2))
        b.ExportInput(noise.get_input_port(), "sensor_noise")
        tilt = _add(b, "noisy_tilt", tilt, noise.get_output_port(), 0)
        if not full:
            tilt_rate = _add(b, "noisy_tilt_rate", tilt_rate, noise.get_output_port(), 1)
    b.Connect(tilt, accel.GetInputPort("tilt"))
    if tilt_rate is not None:
        b.Connect(tilt_rate, accel.GetInputPort("tilt_rate"))


def _export_outputs(b, blk):
    rotor, motor = blk["rotor"], blk["motor"]
    for system, port, name in (
            (rotor, "encoder_angle", "encoder_angle"),
            (rotor, "encoder_angle", "readout"),
            (rotor, "elevation_error", "elevation_error"),
            (motor, "voltage", "motor_voltage"), (motor, "current", "motor_current"),
            (blk.get("accelerometer"), "voltage", "accelerometer_voltage"),
            (motor, "torque", "motor_torque"),
            (rotor, "friction_torque", "friction_torque"),
            (rotor, "sensed_tilt", "sensed_tilt"), (rotor, "state", "rotor_state"),
            (blk["mount"], "base_acceleration", "base_acceleration"),
            (rotor, "relative_speed", "relative_speed")):
        if system is not None:
            b.ExportOutput(system.GetOutputPort(port), name)
    if rotor.HasOutputPort("friction_reversals"):
        b.ExportOutput(rotor.GetOutputPort("friction_reversals"), "friction_reversals")


def _add(b, name, signal, other, index, sign=1.0):
    """``signal + sign * other[index]`` as a MatrixGain on their Multiplexer."""
    n = other.size()
    mux = b.AddNamedSystem(name + "_inputs", Multiplexer([1, n]))
    row = np.zeros((1, 1 + n))
    row[0, 0], row[0, 1 + index] = 1.0, sign
    add = b.AddNamedSystem(name, MatrixGain(row))
    b.Connect(signal, mux.get_input_port(0))
    b.Connect(other, mux.get_input_port(1))
    b.Connect(mux.get_output_port(), add.get_input_port())
    return add.get_output_port()