"""The GREE's elevation inputs, ``elevation`` ``[eps, eps']`` and
``elevation_acceleration`` ``eps''``, fed from one ``[eps, eps', eps'']`` signal
(:func:`connect_elevation`) or taken as one (:func:`stacked_elevation`)."""
from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Demultiplexer


#: The elevation inputs of a GREE diagram, and their sizes: ``[eps, eps']``
#: and ``eps''``; :func:`connect_elevation` feeds both from one stacked
#: ``[eps, eps', eps'']`` signal.
ELEVATION_PORTS = (("elevation", 2), ("elevation_acceleration", 1))


def connect_elevation(builder, source, gree) -> None:
    """Feed a GREE's ``elevation`` and ``elevation_acceleration`` inputs from
    ``source``, an output port carrying ``[eps, eps', eps'']`` (rad, rad/s,
    rad/s^2; ``TrajectorySource(traj, output_derivative_order=2)``'s layout).

    Parameters
    ----------
    builder : DiagramBuilder
        The builder holding both systems.
    source : OutputPort or System
        The stacked elevation signal (3 elements), or a System in
        ``builder`` with one output port carrying it (an ``ElevationSource``).
    gree : System
        A GREE diagram in ``builder``.
    """
    if hasattr(source, "num_output_ports"):
        if source.num_output_ports() != 1:
            raise ValueError(f"source: a System must have one output port, [eps, eps', "
                             f"eps''] (it has {source.num_output_ports()}); pass the port")
        source = source.get_output_port()
    if not hasattr(source, "size"):
        raise ValueError(f"source: must be an output port or a System with one output "
                         f"(got {type(source).__name__})")
    if source.size() != 3:
        raise ValueError(f"source: must carry [eps, eps', eps''] (3 elements; "
                         f"got {source.size()})")
    split = builder.AddSystem(Demultiplexer([2, 1]))
    split.set_name(f"{gree.get_name()}_elevation_split")
    builder.Connect(source, split.get_input_port())
    for k, (name, _) in enumerate(ELEVATION_PORTS):
        builder.Connect(split.get_output_port(k), gree.GetInputPort(name))


def stacked_elevation(diagram):
    """``diagram`` with its two elevation inputs as one, ``elevation``
    ``[eps, eps', eps'']``: the same state (in its order), the same other
    ports. For a linearization from the elevation signal itself, whose
    transfer function is then ``G0 + s G1 + s^2 G2``; a diagram without an
    ``elevation_acceleration`` input is returned as it is.

    Parameters
    ----------
    diagram : Diagram
        A GREE diagram.
    """
    if not diagram.HasInputPort("elevation_acceleration"):
        return diagram
    b = DiagramBuilder()
    inner = b.AddNamedSystem("gree", diagram)
    split = b.AddNamedSystem("elevation_split", Demultiplexer([2, 1]))
    for k, (name, _) in enumerate(ELEVATION_PORTS):
        b.Connect(split.get_output_port(k), inner.GetInputPort(name))
    for i in range(diagram.num_input_ports()):
        port = inner.get_input_port(i)
        if port.get_name() == "elevation":
            b.ExportInput(split.get_input_port(), "elevation")
        elif port.get_name() != "elevation_acceleration":
            b.ExportInput(port, port.get_name())
    for i in range(diagram.num_output_ports()):
        b.ExportOutput(inner.get_output_port(i), inner.get_output_port(i).get_name())
    w = b.Build()
    w.set_name(diagram.get_name())
    return w
