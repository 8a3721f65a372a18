"""A continuous-state system (a block, or a whole diagram of blocks) as the few
C++ primitives that keep its feedthrough (:func:`add_flat`): what the
compiled blocks (:func:`gree_drake.diagram.compile.compiled`) and the fast
realization (:mod:`gree_drake.diagram.flat`) are built from."""
from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, Variable, Variables
from pydrake.systems.primitives import (AffineSystem, Demultiplexer, Multiplexer,
                                        SymbolicVectorSystem)

from .state import continuous_state_names
from .symbolic import WRAP_DYNAMICS, affine_in, as_expression, ports_of, symbolic_form


#: The state's place among a system's stacked parts (no port's name).
_STATE = object()


def add_flat(b, system, internal: dict, form=None) -> dict:
    """Add ``system`` (continuous state only, with a symbolic form) to builder
    ``b`` as few C++ systems as keep its feedthrough, and return ``{output
    name: port}``:

    - one ``SymbolicVectorSystem`` named
      :data:`~gree_drake.diagram.symbolic.WRAP_DYNAMICS` holding the state
      (with the blocks' state names) and every output that reads the state
      alone (no feedthrough);
    - per set of input ports read, one ``AffineSystem`` of the outputs that
      are a function of the state plus constant gains on those inputs
      (``s(x) + D u``: the encoder, the currents, the bearing rate), ``s(x)``
      rows of the core's output; and one ``SymbolicVectorSystem`` of the
      others (the base acceleration, the physical sensor's tilt), whose one
      constant dummy state a stateless ``SymbolicVectorSystem`` needs (one
      without state aborts drake 1.51.1 when derivatives are evaluated) and
      costs at every derivative evaluation. An output that is an input as it
      is, is that input.

    Each input of ``system`` is exported under its name, in order, unless
    ``internal`` names it: ``{name: output port}`` feeds it from that port,
    ``{name: (input port, output port)}`` exports that input port in its
    place and feeds it from that output (a ``Saturation`` in front), and
    ``{name: []}`` leaves it to the caller, the list given the sinks to feed
    (from a system added after). Every
    leaf costs at every time advance of a simulation, so they are kept few.
    A multiplexer taking public inputs is named with them, so that Drake's
    error for one left unconnected names it (``inputs[u0=elevation,...]``).
    Not checked here (:func:`gree_drake.diagram.symbolic.agrees`).

    Parameters
    ----------
    b : DiagramBuilder
        The builder.
    system : System
        The block or diagram.
    internal : dict
        Inputs fed inside the builder.
    form : tuple, optional
        ``system``'s :func:`~gree_drake.diagram.symbolic.symbolic_form`, if
        already taken.
    """
    x, us, f, gs = symbolic_form(system) if form is None else form
    ins, outs = ports_of(system, "in"), ports_of(system, "out")
    wiring = _Inputs(b, ins, internal)
    groups, state_only = {}, []
    for j, p in enumerate(outs):
        g = [as_expression(e) for e in gs[j]]
        deps = _reads(g, us)
        if not deps:
            state_only.append((p.get_name(), g))
            continue
        u = np.concatenate([us[i] for i in deps])
        kind = ("input" if _reads_state(g, x) is False and affine_in(g, u) is not None
                else "separable" if _separable(g, u) is not None else "nonlinear")
        groups.setdefault((deps, kind), []).append((p.get_name(), g))
    # a separable group's state parts are rows of the core's output
    for (deps, kind), members in groups.items():
        if kind == "separable":
            u = np.concatenate([us[i] for i in deps])
            state_only.append((_StatePart(deps), [e for _, g in members
                                                  for e in _separable(g, u)[0]]))
    ports, x_port = {}, None
    if len(x):
        u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
        core = b.AddNamedSystem(WRAP_DYNAMICS, SymbolicVectorSystem(
            state=x, input=u_all, dynamics=[as_expression(e) for e in f],
            output=[as_expression(v) for v in x] + [e for _, g in state_only for e in g]))
        core.gree_state_names = continuous_state_names(system)     # the blocks' names
        if us:
            wiring.stack("inputs", list(range(len(us))), core.get_input_port())
        ports = _split(b, "dynamics_outputs", core.get_output_port(),
                       [(_STATE, list(x))] + state_only)
        x_port = ports.pop(_STATE)
    elif state_only:
        raise ValueError("its outputs are constant: nothing to compile")
    for (deps, kind), members in groups.items():
        if kind == "separable":
            ports.update(_separable_group(b, wiring, us, ports, deps, members))
        else:
            ports.update(_group(b, wiring, x, us, x_port, deps, kind, members))
    wiring.finish()
    return {p.get_name(): ports[p.get_name()] for p in outs}


class _StatePart(tuple):
    """The key of a separable group's state parts among the core's outputs
    (the group's input indices: no port's name)."""


def _separable(exprs, u):
    """``(s, D)`` where ``exprs`` are ``s(x) + D u`` with ``D`` constant (the
    inputs ``u`` enter through constant gains), else None."""
    D = np.zeros((len(exprs), len(u)))
    zero = {v: 0.0 for v in u}
    try:
        for i, e in enumerate(exprs):
            for j, v in enumerate(u):
                dj = e.Differentiate(v)
                if not dj.GetVariables().empty():
                    return None
                D[i, j] = dj.Evaluate()
        s = [e.Substitute(zero) for e in exprs]
    except RuntimeError:            # an expression Drake cannot differentiate
        return None
    return s, D


def _separable_group(b, wiring, us, ports, deps, members) -> dict:
    """The outputs ``members``, each ``s(x) + D u``, as one ``AffineSystem`` of
    their state parts (rows of the core's output) and the inputs ``deps``."""
    u = np.concatenate([us[i] for i in deps])
    gains = np.vstack([_separable(g, u)[1] for _, g in members])
    m = gains.shape[0]
    label = "_".join(n for n, _ in members)
    out = b.AddNamedSystem(f"out_{label}", AffineSystem(D=np.hstack([np.eye(m), gains]),
                                                         y0=np.zeros(m)))
    wiring.stack(f"{label}_inputs", [ports.pop(_StatePart(deps))] + list(deps),
                 out.get_input_port())
    return _split(b, f"{label}_outputs", out.get_output_port(), members)


def _reads_state(exprs, x) -> bool:
    """Whether ``exprs`` read any of the state variables ``x``."""
    used = Variables()
    for e in exprs:
        used.insert(e.GetVariables())
    return any(used.include(v) for v in x)


def _reads(exprs, us) -> tuple:
    """The indices of the input vectors ``us`` that ``exprs`` read."""
    used = Variables()
    for e in exprs:
        used.insert(e.GetVariables())
    return tuple(i for i, u in enumerate(us) if any(used.include(v) for v in u))


def _group(b, wiring, x, us, x_port, deps, kind, members) -> dict:
    """The outputs ``members`` (each ``(name, exprs)``) reading the inputs
    ``deps`` (and the state where they do), as one system: a gain where they
    are affine in the inputs alone, else a small ``SymbolicVectorSystem``."""
    exprs = [e for _, g in members for e in g]
    used = Variables()
    for e in exprs:
        used.insert(e.GetVariables())
    with_x = any(used.include(v) for v in x)
    args = np.concatenate(([x] if with_x else []) + [us[i] for i in deps])
    label = "_".join(n for n, _ in members)
    if kind == "input":                 # affine in the inputs alone
        D, y0 = affine_in(exprs, args)
        source = wiring.source(deps[0]) if len(deps) == 1 and not with_x else None
        if (source is not None and D.shape[0] == D.shape[1]
                and np.array_equal(D, np.eye(len(D))) and not np.any(y0)):
            return _split(b, f"{label}_outputs", source, members)   # an input as it is
        system = AffineSystem(D=D, y0=y0)
    else:
        system = SymbolicVectorSystem(state=[Variable(f"{label}_dummy")],
                                      dynamics=[Expression(0.0)], input=args, output=exprs)
    out = b.AddNamedSystem(f"out_{label}", system)
    wiring.stack(f"{label}_inputs", ([_STATE] if with_x else []) + list(deps),
                 out.get_input_port(), x_port)
    return _split(b, f"{label}_outputs", out.get_output_port(), members)


class _Inputs:
    """Where each input of the flattened system comes from (``internal``) and
    the sinks it feeds; :meth:`finish` exports the public ones in order."""

    def __init__(self, b, ins, internal):
        self.b, self.ins, self.sinks = b, ins, [[] for _ in ins]
        self.specs = [internal.get(p.get_name()) for p in ins]

    def source(self, i):
        """The output port feeding input ``i`` inside the builder, or None
        (public, or fed by the caller)."""
        spec = self.specs[i]
        return spec[1] if isinstance(spec, tuple) else None if isinstance(spec, list) else spec

    def stack(self, name, parts, sink, x_port=None):
        """Feed ``sink`` with ``parts`` stacked: :data:`_STATE`, input indices or
        output ports."""
        sizes = [x_port.size() if k is _STATE else self.ins[k].size() if isinstance(k, int)
                 else k.size() for k in parts]
        if len(parts) > 1:
            public = ",".join(f"u{j}={self.ins[k].get_name()}" for j, k in enumerate(parts)
                              if isinstance(k, int) and self.specs[k] is None)
            mux = self.b.AddNamedSystem(f"{name}[{public}]" if public else name,
                                        Multiplexer(sizes))
            self.b.Connect(mux.get_output_port(), sink)
            sinks = [mux.get_input_port(j) for j in range(len(parts))]
        else:
            sinks = [sink]
        for k, s in zip(parts, sinks):
            if k is _STATE:
                self.b.Connect(x_port, s)
            elif isinstance(k, int):
                self.sinks[k].append(s)
            else:                               # an output port of the builder's
                self.b.Connect(k, s)

    def finish(self):
        """Connect the internal inputs; export the public ones, in order."""
        for i, (p, spec, sinks) in enumerate(zip(self.ins, self.specs, self.sinks)):
            name = p.get_name()
            if spec is None and not sinks:
                raise ValueError(f"its input {name!r} is read by nothing")
            if spec is None:
                self.b.ExportInput(sinks[0], name)
                for s in sinks[1:]:
                    self.b.ConnectInput(name, s)
                continue
            if isinstance(spec, list):          # the caller feeds these
                spec.extend(sinks)
                continue
            if isinstance(spec, tuple):
                self.b.ExportInput(spec[0], name)
            for s in sinks:
                self.b.Connect(self.source(i), s)


def _split(b, name, port, members) -> dict:
    """``{member name: port}``: ``port`` split into the members' rows (itself
    where there is one)."""
    if len(members) == 1:
        return {members[0][0]: port}
    demux = b.AddNamedSystem(name, Demultiplexer([len(g) for _, g in members]))
    b.Connect(port, demux.get_input_port())
    return {n: demux.get_output_port(k) for k, (n, _) in enumerate(members)}
