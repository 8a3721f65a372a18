"""Drake port helpers: a system's ports in order, and all its inputs fixed at once."""
from __future__ import annotations

import numpy as np


def input_ports(system) -> list:
    """The input ports of ``system``, in port order.

    Parameters
    ----------
    system : System
        The system.
    """
    return [system.get_input_port(i) for i in range(system.num_input_ports())]


def output_ports(system) -> list:
    """The output ports of ``system``, in port order.

    Parameters
    ----------
    system : System
        The system.
    """
    return [system.get_output_port(i) for i in range(system.num_output_ports())]


def input_size(system) -> int:
    """The total size of ``system``'s input ports.

    Parameters
    ----------
    system : System
        The system.
    """
    return sum(p.size() for p in input_ports(system))


def fix_inputs(system, context, u) -> None:
    """Fix every input port of ``system`` in ``context`` from the stacked
    vector ``u`` (the ports' elements in port order).

    Parameters
    ----------
    system : System
        The system.
    context : Context
        Its context.
    u : array_like
        Every input's elements, stacked in port order.
    """
    col = 0
    for p in input_ports(system):
        p.FixValue(context, u[col:col + p.size()])
        col += p.size()
    if col != len(u):
        raise ValueError(f"u: {len(u)} elements for {col} input elements")


def eval_outputs(system, context) -> np.ndarray:
    """Every output port of ``system`` evaluated, stacked in port order.

    Parameters
    ----------
    system : System
        The system.
    context : Context
        Its context.
    """
    outs = output_ports(system)
    return np.concatenate([p.Eval(context) for p in outs]) if outs else np.zeros(0)
