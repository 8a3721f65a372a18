"""The names of a GREE diagram's continuous states, in the context's order,
from its blocks (:func:`continuous_state_names`)."""
from __future__ import annotations


def continuous_state_names(system) -> list[str]:
    """``system``'s continuous states by name, in the order of its context's
    continuous state vector: ``subsystem.state`` from each block's own
    ``state_names()`` (a compiled or fast realization carries its blocks'
    names; a constant dummy state of a compiled output, which Drake needs
    for a stateless ``SymbolicVectorSystem``, is ``<system>.dummy``).

    Parameters
    ----------
    system : System
        A GREE diagram (any execution), or any Drake system.

    Returns
    -------
    list of str
    """
    names = getattr(system, "gree_state_names", None)
    if names is not None:
        return list(names)
    if hasattr(system, "GetSystems"):
        out = []
        for sub in system.GetSystems():
            out += [f"{sub.get_name()}.{n}" if not getattr(sub, "gree_state_names", None)
                    else n for n in continuous_state_names(sub)]
        return out
    n = system.CreateDefaultContext().num_continuous_states()
    own = getattr(system, "state_names", None)
    own = list(own() if callable(own) else own or ())
    if len(own) == n:
        return own
    return ["dummy"] if n == 1 and type(system).__name__ == "SymbolicVectorSystem" else [
        f"x{i}" for i in range(n)]
