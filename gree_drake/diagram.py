"""The GREE block diagram: Fig. 7 (``"full"``) or Fig. 10 (``"reduced"``).

.. pydrake_system::

    name: GREE
    input_ports:
    - elevation
    - base_acceleration
    output_ports:
    - encoder_angle
    - elevation_error
    - motor_voltage
    - motor_current
    - accelerometer_voltage
    - motor_torque
    - friction_torque
    - sensed_tilt
    - rotor_state

Inputs (SI): ``elevation`` ``[eps, eps', eps'']`` (rad, rad/s, rad/s^2; the
layout of ``TrajectorySource(traj, output_derivative_order=2)``), and
``base_acceleration`` ``[x0'', y0'']`` of the rotor axis in report axes
(x down along gravity, y horizontal; m/s^2).

Outputs (SI): ``encoder_angle`` beta = eps - theta1 (rad), ``elevation_error``
theta1 (rad), ``motor_voltage`` applied drive voltage (V), ``motor_current``
(A), ``accelerometer_voltage`` (V), ``motor_torque`` (N m), ``friction_torque``
(N m), ``sensed_tilt`` (rad), ``rotor_state`` ``[theta1, theta1', ...]``.

Internal wiring (both fidelities)::

    elevation ──> [eps, eps'] ──> Rotor ── sensed_tilt ──> Accelerometer
                                   ^  │                         │ voltage, rate
                          torque   │  │ relative_speed          v
                                 Motor <── voltage_command ── Pid
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, PassThrough

from ._common import check_option
from .accelerometer import Accelerometer
from .friction import FRICTION_MODELS
from .motor import Motor
from .params import GreeParams
from .pid import PidGains, Pid, design_pid
from .rotor import SENSOR_MODELS, Rotor

FIDELITIES = ("reduced", "full")
BACK_EMF_MODELS = ("relative", "absolute")


@dataclass
class ModelOptions:
    """How the GREE is modelled.

    - ``fidelity``: ``"full"`` is Fig. 7 (motor L/R pole and back EMF,
      accelerometer double pole at the break frequency); ``"reduced"`` is
      Fig. 10 (motor as the static gain ``k_tau/R`` with its back EMF as
      damping, accelerometer as the static gain SF).
    - ``sensor``: ``"ideal"`` (the report's gravity-only tilt) or
      ``"physical"`` (specific force at the accelerometer's location;
      needs ``fidelity="full"``: with a static motor and sensor the
      ``theta1''`` term makes an algebraic loop).
    - ``back_emf``: ``"relative"`` (physical: the stator is on the housing,
      EMF from ``theta1' - eps'``) or ``"absolute"`` (the report's Eq. 6 and
      Fig. 7, EMF from ``theta1'``; Eq. 11 holds exactly only with this).
    - ``friction``: bearing friction model, see :mod:`gree_drake.friction`.
    """

    fidelity: str = "full"
    sensor: str = "ideal"
    back_emf: str = "relative"
    friction: str = "linear"

    def validate(self) -> None:
        for name, allowed in (("fidelity", FIDELITIES), ("sensor", SENSOR_MODELS),
                              ("back_emf", BACK_EMF_MODELS),
                              ("friction", FRICTION_MODELS)):
            check_option(name, getattr(self, name), allowed)
        if self.fidelity == "reduced" and self.sensor == "physical":
            raise ValueError(
                "sensor: 'physical' needs fidelity='full' (with the reduced "
                "model's static motor and accelerometer, the sensed "
                "L theta1''/g term closes an algebraic loop)")


def build_gree_diagram(params: GreeParams | None = None,
                       gains: PidGains | tuple | None = None,
                       fidelity: str = "full", sensor: str = "ideal",
                       back_emf: str = "relative", friction: str = "linear",
                       controller=None, name: str = "GREE"):
    """Wire the GREE blocks into a Drake ``Diagram``.

    ``params`` default to Tables 1-2, ``gains`` to ``design_pid(params)``
    (Eq. 12 with the report's 0.01/500/500 Hz). See :class:`ModelOptions` for
    ``fidelity``, ``sensor``, ``back_emf`` and ``friction``.

    ``controller``: optionally any System with input ports
    ``accelerometer_voltage`` and ``accelerometer_voltage_rate`` and output
    port ``voltage_command`` to use in place of the PID (``gains`` is then
    ignored).

    Returns a Diagram whose ports are listed in this module's docstring;
    its subsystems are named ``rotor``, ``motor``, ``accelerometer``,
    ``controller``.
    """
    p = GreeParams() if params is None else params
    p.validate()
    opts = ModelOptions(fidelity=fidelity, sensor=sensor, back_emf=back_emf,
                        friction=friction)
    opts.validate()
    full = opts.fidelity == "full"

    b = DiagramBuilder()
    rotor = b.AddNamedSystem("rotor", Rotor(p, friction=opts.friction,
                                            sensor=opts.sensor))
    motor = b.AddNamedSystem("motor", Motor(p, dynamics="inductive" if full
                                            else "static"))
    accel = b.AddNamedSystem("accelerometer", Accelerometer(
        p, dynamics="second_order" if full else "ideal"))
    if controller is None:
        controller = Pid(design_pid(p) if gains is None else gains)
    ctrl = b.AddNamedSystem("controller", controller)
    elevation = b.AddNamedSystem("elevation", PassThrough(3))
    eps_select = b.AddNamedSystem(
        "elevation_to_rotor", MatrixGain(np.array([[1.0, 0.0, 0.0],
                                                   [0.0, 1.0, 0.0]])))

    b.Connect(elevation.get_output_port(), eps_select.get_input_port())
    b.Connect(eps_select.get_output_port(), rotor.GetInputPort("elevation"))
    b.Connect(ctrl.GetOutputPort("voltage_command"),
              motor.GetInputPort("voltage_command"))
    b.Connect(motor.GetOutputPort("torque"), rotor.GetInputPort("motor_torque"))
    if opts.back_emf == "relative":
        b.Connect(rotor.GetOutputPort("relative_speed"),
                  motor.GetInputPort("shaft_speed"))
    else:
        nx = rotor.GetOutputPort("state").size()
        sel = np.zeros((1, nx))
        sel[0, 1] = 1.0
        speed = b.AddNamedSystem("rotor_absolute_speed", MatrixGain(sel))
        b.Connect(rotor.GetOutputPort("state"), speed.get_input_port())
        b.Connect(speed.get_output_port(), motor.GetInputPort("shaft_speed"))
    b.Connect(rotor.GetOutputPort("sensed_tilt"), accel.GetInputPort("tilt"))
    if not full:
        b.Connect(rotor.GetOutputPort("sensed_tilt_rate"),
                  accel.GetInputPort("tilt_rate"))
    b.Connect(accel.GetOutputPort("voltage"),
              ctrl.GetInputPort("accelerometer_voltage"))
    b.Connect(accel.GetOutputPort("voltage_rate"),
              ctrl.GetInputPort("accelerometer_voltage_rate"))

    b.ExportInput(elevation.get_input_port(), "elevation")
    b.ExportInput(rotor.GetInputPort("base_acceleration"), "base_acceleration")
    b.ExportOutput(rotor.GetOutputPort("encoder_angle"), "encoder_angle")
    b.ExportOutput(rotor.GetOutputPort("elevation_error"), "elevation_error")
    b.ExportOutput(motor.GetOutputPort("voltage"), "motor_voltage")
    b.ExportOutput(motor.GetOutputPort("current"), "motor_current")
    b.ExportOutput(accel.GetOutputPort("voltage"), "accelerometer_voltage")
    b.ExportOutput(motor.GetOutputPort("torque"), "motor_torque")
    b.ExportOutput(rotor.GetOutputPort("friction_torque"), "friction_torque")
    b.ExportOutput(rotor.GetOutputPort("sensed_tilt"), "sensed_tilt")
    b.ExportOutput(rotor.GetOutputPort("state"), "rotor_state")
    diagram = b.Build()
    diagram.set_name(name)
    return diagram
