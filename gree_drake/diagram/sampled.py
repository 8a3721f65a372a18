"""A sampled controller (discrete state) closed around the continuous GREE plant,
which can then be compiled whole while the controller keeps its own update events."""
from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder

from ..controllers.factory import NO_CONTROLLER  # noqa: F401 (re-exported)
from .compile import discrete_monolithic


def compiled_controller(ctrl, design=None):
    """A sampled controller in C++: a sampled LQG (``design`` a
    :class:`~gree_drake.controllers.lqg.SampledLqg`) realized with its friction
    observer compiled alone (its estimator is a dense ``LinearSystem``
    already: one expression for the whole update would cost more per sample),
    any other one compiled whole (:func:`~gree_drake.diagram.compile.discrete_monolithic`).

    Parameters
    ----------
    ctrl : System
        A sampled controller.
    design : SampledLqg, optional
        Its design, when it is a sampled LQG.
    """
    own = getattr(design, "realize_compiled", None)
    return own(discrete_monolithic) if own else discrete_monolithic(ctrl)


def is_sampled(controller) -> bool:
    """Whether ``controller`` has discrete state (a sampled controller): its
    loop is closed outside the continuous plant, which can then be compiled
    whole while the controller keeps its own update events.

    Parameters
    ----------
    controller : System or None
        A controller.
    """
    return (controller is not None and controller is not NO_CONTROLLER
            and hasattr(controller, "num_discrete_state_groups")
            and controller.num_discrete_state_groups() > 0)


def close_sampled_loop(plant, ctrl, break_loop):
    """``plant`` (the GREE without controller) and the sampled ``ctrl`` it
    feeds: the measurements the controller reads, its command to the drive
    (or, ``break_loop``, both exported), every plant port exported as it is
    and the controller's ``estimate`` as ``controller_estimate``.

    Parameters
    ----------
    plant : Diagram
        The GREE without controller (input ``motor_voltage_command``).
    ctrl : System
        The sampled controller.
    break_loop : bool
        Export the command and the drive instead of connecting them.
    """
    b = DiagramBuilder()
    g = b.AddNamedSystem("plant", plant)
    c = b.AddNamedSystem("controller", ctrl)
    for k in range(c.num_input_ports()):
        port = c.get_input_port(k)
        if not g.HasOutputPort(port.get_name()):
            raise ValueError(f"controller: reads {port.get_name()!r}, which the GREE "
                             "does not measure")
        b.Connect(g.GetOutputPort(port.get_name()), port)
    if break_loop:
        b.ExportOutput(c.GetOutputPort("voltage_command"), "controller_output")
        b.ExportInput(g.GetInputPort("motor_voltage_command"), "motor_voltage_command")
    else:
        b.Connect(c.GetOutputPort("voltage_command"), g.GetInputPort("motor_voltage_command"))
    for k in range(g.num_input_ports()):
        if g.get_input_port(k).get_name() != "motor_voltage_command":
            b.ExportInput(g.get_input_port(k), g.get_input_port(k).get_name())
    for k in range(g.num_output_ports()):
        port = g.get_output_port(k)
        if not (port.get_name() == "readout" and c.HasOutputPort("readout")):
            b.ExportOutput(port, port.get_name())
    if c.HasOutputPort("readout"):              # what the GREE reports: the estimate
        b.ExportOutput(c.GetOutputPort("readout"), "readout")
    if c.HasOutputPort("estimate"):
        b.ExportOutput(c.GetOutputPort("estimate"), "controller_estimate")
    return b.Build()
