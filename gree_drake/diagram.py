"""The GREE block diagram: Fig. 7 (``"full"``) or Fig. 10 (``"reduced"``).

.. pydrake_system::

    name: GREE
    input_ports:
    - elevation
    - base_vibration
    - sensor_noise (noise_input=True only)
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
    - base_acceleration
    - friction_reversals (hybrid friction only)

Inputs (SI): ``elevation`` ``[eps, eps', eps'']`` (rad, rad/s, rad/s^2; the
layout of ``TrajectorySource(traj, output_derivative_order=2)``), and
``base_vibration`` ``[x0v'', y0v'']``, the antenna's vibration acceleration at
the GREE in report axes (x down along gravity, y horizontal; m/s^2). The
mount kinematics (Eq. 5, :class:`gree_drake.mount.MountKinematics`) add the
elevation motion's acceleration at ``l0`` from the elevation axis.

Outputs (SI): ``encoder_angle`` beta = eps - theta1 (rad), ``elevation_error``
theta1 (rad), ``motor_voltage`` applied drive voltage (V), ``motor_current``
(A), ``accelerometer_voltage`` (V), ``motor_torque`` (N m), ``friction_torque``
(N m), ``sensed_tilt`` (rad), ``rotor_state`` (see
:class:`gree_drake.rotor.Rotor`), ``base_acceleration`` of the rotor axis
(m/s^2), ``friction_reversals`` (count).

Internal wiring::

    elevation ─┬─> [eps, eps'] ──────────────> Rotor ── sensed_tilt ──> Accelerometer
               └─> MountKinematics <─ base_vibration  ^ │                    │ voltage,
                         └── base_acceleration ───────┘ │ relative_speed     │ rate
                                                torque  │                    v
                                                     Motor <── voltage_command ── Pid

The two-body rotor swaps ``sensed_tilt`` for ``pendulum_deflection`` and
takes the accelerometer's ``rebalance_torque`` back.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer, PassThrough

from ._common import check_option
from .accelerometer import Accelerometer
from .compensator import LeverArmCompensator
from .friction import FRICTION_MODELS
from .motor import Motor
from .mount import MountKinematics
from .params import GreeParams
from .pid import PidGains, Pid, design_pid
from .rotor import ROTOR_MODELS, SENSOR_MODELS, Rotor

FIDELITIES = ("reduced", "full")
BACK_EMF_MODELS = ("relative", "absolute")
COMPENSATIONS = ("none", "lever_arm")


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
    - ``friction``: bearing friction model, see :mod:`gree_drake.friction`:
      ``"linear"`` (Eq. 9), ``"dahl"`` (continuous, material factor i),
      ``"hybrid"`` (Eq. 8 with reversal memory; not linearizable), ``"none"``.
    - ``rotor``: ``"one_body"`` (Eq. 4b, pendulum locked) or ``"two_body"``
      (Eqs. 4a-4b with the accelerometer's rebalance servo; needs
      ``fidelity="full"`` and ``sensor="physical"``).
    - ``compensation``: ``"none"`` or ``"lever_arm"``: subtract the rotor's
      estimated angular acceleration from the sensed tilt
      (:class:`gree_drake.compensator.LeverArmCompensator`; needs
      ``sensor="physical"``); ``compensation_gain`` (kappa, default 1)
      scales the subtracted estimate: kappa < 1 under-subtracts on purpose,
      so that a model error cannot flip the sign of what remains.
    """

    fidelity: str = "full"
    sensor: str = "ideal"
    back_emf: str = "relative"
    friction: str = "linear"
    rotor: str = "one_body"
    compensation: str = "none"
    compensation_gain: float = 1.0

    def validate(self) -> None:
        for name, allowed in (("fidelity", FIDELITIES), ("sensor", SENSOR_MODELS),
                              ("back_emf", BACK_EMF_MODELS),
                              ("friction", FRICTION_MODELS),
                              ("rotor", ROTOR_MODELS),
                              ("compensation", COMPENSATIONS)):
            check_option(name, getattr(self, name), allowed)
        if self.fidelity == "reduced" and self.sensor == "physical":
            raise ValueError(
                "sensor: 'physical' needs fidelity='full' (with the reduced "
                "model's static motor and accelerometer, the sensed "
                "L theta1''/g term closes an algebraic loop)")
        if self.rotor == "two_body" and (self.fidelity != "full"
                                         or self.sensor != "physical"):
            raise ValueError(
                "rotor: 'two_body' models the accelerometer's own pendulum and "
                "servo, so it needs fidelity='full' and sensor='physical'")
        from .params import _check_value
        _check_value("compensation_gain", self.compensation_gain, "positive")
        if self.compensation != "none" and self.sensor != "physical":
            raise ValueError(
                "compensation: 'lever_arm' removes what the physical sensor "
                "senses of the rotor's acceleration; it needs sensor='physical'")


def build_gree_diagram(params: GreeParams | None = None,
                       gains: PidGains | tuple | None = None,
                       fidelity: str = "full", sensor: str = "ideal",
                       back_emf: str = "relative", friction: str = "linear",
                       rotor: str = "one_body", compensation: str = "none",
                       compensation_gain: float = 1.0, controller=None, break_loop: bool = False,
                       estimator_params: GreeParams | None = None,
                       noise_input: bool = False, fast: bool = False,
                       name: str = "GREE"):
    """Wire the GREE blocks into a Drake ``Diagram``.

    ``params`` default to Tables 1-2, ``gains`` to ``design_pid(params)``
    (Eq. 12 with the report's 0.01/500/500 Hz). See :class:`ModelOptions` for
    ``fidelity``, ``sensor``, ``back_emf``, ``friction``, ``rotor`` and
    ``compensation``.

    ``controller``: optionally any System with input ports
    ``accelerometer_voltage`` and ``accelerometer_voltage_rate`` and output
    port ``voltage_command`` to use in place of the PID (``gains`` is then
    ignored).

    ``estimator_params``: the parameters the lever-arm compensator believes
    (default ``params``), to study what model error does to the remedy.

    ``break_loop=True`` opens the loop at the controller output for loop
    analysis: the motor's voltage command becomes the input
    ``motor_voltage_command`` and the controller's output the output
    ``controller_output`` (see :func:`gree_drake.analysis.loop_transfer`).

    ``noise_input=True`` adds the input ``sensor_noise`` (rad): an error
    added to the tilt the accelerometer senses (its white noise, its bias).
    Full fidelity: one element, ``n``, filtered by the accelerometer's
    dynamics. Reduced fidelity (static sensor): two, ``[n, n']``, since the
    PID's derivative reads the sensor's rate. Fix it to zero (or leave it to
    the analysis) for the noise-free diagram; connect
    :func:`gree_drake.sensor_noise.tilt_noise_source` to it for a noisy run.
    The two-body rotor's pendulum senses its own input: not offered there.

    ``fast=True``: every block that allows it compiled to Drake C++
    primitives from the Python block itself (:mod:`gree_drake.fast`): the
    linear ones (motor, accelerometer, controller) to ``LinearSystem``s,
    the smooth ones (the rotor with continuous friction, the mount, the
    compensator) to ``SymbolicVectorSystem``s from their symbolic form. The
    hybrid friction's rotor (discrete memory, witness events) stays Python.
    The same equations, cheaper to evaluate.

    Returns a Diagram whose ports are listed in this module's docstring;
    its subsystems are named ``rotor``, ``motor``, ``accelerometer``,
    ``controller``, ``mount``.
    """
    p = GreeParams() if params is None else params
    p.validate()
    opts = ModelOptions(fidelity=fidelity, sensor=sensor, back_emf=back_emf,
                        friction=friction, rotor=rotor, compensation=compensation,
                        compensation_gain=compensation_gain)
    opts.validate()
    full = opts.fidelity == "full"
    two_body = opts.rotor == "two_body"
    if noise_input and two_body:
        raise ValueError("noise_input: not offered for rotor='two_body' (its "
                         "pendulum senses the tilt itself); use rotor='one_body'")

    from .fast import compiled
    speed = compiled if fast else (lambda system: system)
    b = DiagramBuilder()
    rotor = b.AddNamedSystem("rotor", speed(Rotor(p, friction=opts.friction,
                                                  sensor=opts.sensor, bodies=opts.rotor)))
    motor = b.AddNamedSystem("motor", speed(Motor(p, dynamics="inductive" if full
                                                  else "static")))
    accel_dynamics = ("rebalance" if two_body else
                      "second_order" if full else "ideal")
    accel = b.AddNamedSystem("accelerometer", speed(Accelerometer(p, accel_dynamics)))
    mount = b.AddNamedSystem("mount", speed(MountKinematics(p)))
    if controller is None:
        controller = Pid(design_pid(p) if gains is None else gains)
    ctrl = b.AddNamedSystem("controller", speed(controller))
    elevation = b.AddNamedSystem("elevation", PassThrough(3))
    eps_select = b.AddNamedSystem(
        "elevation_to_rotor", MatrixGain(np.array([[1.0, 0.0, 0.0],
                                                   [0.0, 1.0, 0.0]])))

    b.Connect(elevation.get_output_port(), eps_select.get_input_port())
    b.Connect(eps_select.get_output_port(), rotor.GetInputPort("elevation"))
    b.Connect(elevation.get_output_port(), mount.GetInputPort("elevation"))
    b.Connect(mount.GetOutputPort("base_acceleration"),
              rotor.GetInputPort("base_acceleration"))
    if break_loop:
        b.ExportInput(motor.GetInputPort("voltage_command"), "motor_voltage_command")
        b.ExportOutput(ctrl.GetOutputPort("voltage_command"), "controller_output")
    else:
        b.Connect(ctrl.GetOutputPort("voltage_command"),
                  motor.GetInputPort("voltage_command"))
    b.Connect(motor.GetOutputPort("torque"), rotor.GetInputPort("motor_torque"))
    if opts.back_emf == "relative":
        b.Connect(rotor.GetOutputPort("relative_speed"),
                  motor.GetInputPort("shaft_speed"))
    else:
        nx = rotor.GetOutputPort("state").size()
        nq = 2 if two_body else 1
        sel = np.zeros((1, nx))
        sel[0, nq] = 1.0                       # theta1'

        speed = b.AddNamedSystem("rotor_absolute_speed", MatrixGain(sel))
        b.Connect(rotor.GetOutputPort("state"), speed.get_input_port())
        b.Connect(speed.get_output_port(), motor.GetInputPort("shaft_speed"))
    pe = p if estimator_params is None else estimator_params
    comp_form = "output" if two_body else "input"
    comp = None
    if opts.compensation == "lever_arm":
        comp = b.AddNamedSystem("compensator", speed(LeverArmCompensator(
            pe, friction=opts.friction,
            lever_arm=pe.effective_lever_arm if two_body else pe.sensor_lever_arm,
            gain=opts.compensation_gain, form=comp_form)))
        b.Connect(motor.GetOutputPort("current"), comp.GetInputPort("motor_current"))
        b.Connect(rotor.GetOutputPort("encoder_angle"),
                  comp.GetInputPort("encoder_angle"))
        b.Connect(rotor.GetOutputPort("relative_speed"),
                  comp.GetInputPort("relative_speed"))
    if two_body:
        b.Connect(rotor.GetOutputPort("pendulum_deflection"),
                  accel.GetInputPort("pendulum_deflection"))
        b.Connect(accel.GetOutputPort("rebalance_torque"),
                  rotor.GetInputPort("rebalance_torque"))
    else:
        tilt = rotor.GetOutputPort("sensed_tilt")
        if comp is not None:
            # Input form: the accelerometer senses the tilt less the estimate.
            tilt = _add(b, "compensated_tilt", tilt, comp.GetOutputPort("tilt_correction"),
                        0, sign=-1.0)
        tilt_rate = None if full else rotor.GetOutputPort("sensed_tilt_rate")
        if noise_input:
            noise = b.AddNamedSystem("sensor_noise", PassThrough(1 if full else 2))
            b.ExportInput(noise.get_input_port(), "sensor_noise")
            tilt = _add(b, "noisy_tilt", tilt, noise.get_output_port(), 0)
            if not full:
                tilt_rate = _add(b, "noisy_tilt_rate", tilt_rate,
                                 noise.get_output_port(), 1)
        b.Connect(tilt, accel.GetInputPort("tilt"))
        if tilt_rate is not None:
            b.Connect(tilt_rate, accel.GetInputPort("tilt_rate"))
    sensed = accel
    if comp is not None and comp_form == "output":
        b.Connect(accel.GetOutputPort("voltage"),
                  comp.GetInputPort("accelerometer_voltage"))
        b.Connect(accel.GetOutputPort("voltage_rate"),
                  comp.GetInputPort("accelerometer_voltage_rate"))
        sensed = comp
    b.Connect(sensed.GetOutputPort("voltage"),
              ctrl.GetInputPort("accelerometer_voltage"))
    b.Connect(sensed.GetOutputPort("voltage_rate"),
              ctrl.GetInputPort("accelerometer_voltage_rate"))

    b.ExportInput(elevation.get_input_port(), "elevation")
    b.ExportInput(mount.GetInputPort("vibration"), "base_vibration")
    b.ExportOutput(rotor.GetOutputPort("encoder_angle"), "encoder_angle")
    b.ExportOutput(rotor.GetOutputPort("elevation_error"), "elevation_error")
    b.ExportOutput(motor.GetOutputPort("voltage"), "motor_voltage")
    b.ExportOutput(motor.GetOutputPort("current"), "motor_current")
    b.ExportOutput(accel.GetOutputPort("voltage"), "accelerometer_voltage")
    b.ExportOutput(motor.GetOutputPort("torque"), "motor_torque")
    b.ExportOutput(rotor.GetOutputPort("friction_torque"), "friction_torque")
    b.ExportOutput(rotor.GetOutputPort("sensed_tilt"), "sensed_tilt")
    b.ExportOutput(rotor.GetOutputPort("state"), "rotor_state")
    b.ExportOutput(mount.GetOutputPort("base_acceleration"), "base_acceleration")
    if rotor.HasOutputPort("friction_reversals"):
        b.ExportOutput(rotor.GetOutputPort("friction_reversals"),
                       "friction_reversals")
    diagram = b.Build()
    diagram.set_name(name)
    return diagram


def _add(b, name, signal, other, index, sign=1.0):
    """``signal + sign * other[index]`` as a MatrixGain on their Multiplexer."""
    n = other.size()
    mux = b.AddNamedSystem(name + "_inputs", Multiplexer([1, n]))
    row = np.zeros((1, 1 + n))
    row[0, 0] = 1.0
    row[0, 1 + index] = sign
    add = b.AddNamedSystem(name, MatrixGain(row))
    b.Connect(signal, mux.get_input_port(0))
    b.Connect(other, mux.get_input_port(1))
    b.Connect(mux.get_output_port(), add.get_input_port())
    return add.get_output_port()


def render_png(diagram, path: str, max_depth: int = 1) -> str:
    """Draw ``diagram`` (Drake's Graphviz string) to a PNG with Graphviz's ``dot``.

    Raises ``RuntimeError`` saying so when ``dot`` is not installed (Debian:
    ``apt-get install graphviz``).
    """
    import shutil
    import subprocess

    dot = shutil.which("dot")
    if dot is None:
        raise RuntimeError("render_png: Graphviz's `dot` is not installed "
                           "(Debian: apt-get install graphviz); "
                           "diagram.GetGraphvizString() gives the source")
    png = subprocess.run([dot, "-Tpng"], input=diagram.GetGraphvizString(
        max_depth=max_depth).encode(), capture_output=True, check=True).stdout
    with open(path, "wb") as f:
        f.write(png)
    return path
