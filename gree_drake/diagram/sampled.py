"""A sampled controller (discrete state) closed around the continuous GREE plant,
which can then be compiled whole while the controller keeps its own update events."""
from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder

from ..controllers.factory import NO_CONTROLLER
from .compile_discrete import discrete_monolithic
from .rest import add_rest_check


def compiled_controller(ctrl, design=None):
    """A sampled controller in C++: a sampled LQG (``design`` a
    :class:`~gree_drake.controllers.lqg.SampledLqg`) realized with its friction
    observer compiled alone (its estimator is a dense ``LinearSystem``
    already: one expression for the whole update would cost more per sample),
    any other one compiled whole (:func:`~gree_drake.diagram.compile_discrete.discrete_monolithic`).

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


def close_sampled_loop(plant, ctrl, break_loop, rest=None, name="GREE"):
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
    rest : RestInfo, optional
        Add the start check (:func:`gree_drake.diagram.rest.add_rest_check`).
    name : str
        The GREE's name, for the start check's message.
    """
    b = DiagramBuilder()
    g = b.AddNamedSystem("plant", plant)
    c = b.AddNamedSystem("controller", ctrl)
    outputs = {g.get_output_port(k).get_name(): g.get_output_port(k)
               for k in range(g.num_output_ports())}
    if break_loop:
        b.ExportInput(g.GetInputPort("motor_voltage_command"), "motor_voltage_command")
    else:
        b.Connect(c.GetOutputPort("voltage_command"), g.GetInputPort("motor_voltage_command"))
    for k in range(g.num_input_ports()):
        if g.get_input_port(k).get_name() != "motor_voltage_command":
            b.ExportInput(g.get_input_port(k), g.get_input_port(k).get_name())
    wire_sampled_loop(b, outputs, c, break_loop)
    if rest is not None:
        add_rest_check(b, rest, name)
    return b.Build()


def wire_sampled_loop(b, outputs: dict, c, break_loop: bool) -> None:
    """In builder ``b``: the sampled controller ``c`` fed the measurements it
    reads from the plant's ``outputs`` (``{name: port}``), and the loop's
    outputs exported: every plant output as it is (``readout`` replaced by
    the controller's), the controller's ``estimate`` as
    ``controller_estimate`` and, with ``break_loop``, its command as
    ``controller_output``. The command to the drive is the caller's.

    Parameters
    ----------
    b : DiagramBuilder
        The builder holding the plant's outputs and ``c``.
    outputs : dict
        The plant's output ports by name.
    c : System
        The sampled controller, in ``b``.
    break_loop : bool
        Export the controller's command.
    """
    for k in range(c.num_input_ports()):
        port = c.get_input_port(k)
        if port.get_name() not in outputs:
            raise ValueError(f"controller: reads {port.get_name()!r}, which the GREE "
                             "does not measure")
        b.Connect(outputs[port.get_name()], port)
    if break_loop:
        b.ExportOutput(c.GetOutputPort("voltage_command"), "controller_output")
    for name, port in outputs.items():
        if not (name == "readout" and c.HasOutputPort("readout")):
            b.ExportOutput(port, name)
    if c.HasOutputPort("readout"):              # what the GREE reports: the estimate
        b.ExportOutput(c.GetOutputPort("readout"), "readout")
    if c.HasOutputPort("estimate"):
        b.ExportOutput(c.GetOutputPort("estimate"), "controller_estimate")
