"""A discrete system (a sampled controller) compiled to C++: one
``ZeroOrderHold`` and one ``SymbolicVectorSystem`` from its own update
(:func:`discrete_monolithic`), checked sample by sample (:func:`agrees_discrete`)."""
from __future__ import annotations

import warnings

import numpy as np
from pydrake.symbolic import (Expression, MakeVectorVariable, Variable)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (AffineSystem, MatrixGain, Multiplexer,
                                        SymbolicVectorSystem, ZeroOrderHold)

from ..ports import fix_inputs, input_size
from .symbolic import PythonFallbackWarning, affine_in, as_expression, outputs_agree, ports_of


def discrete_monolithic(system, name: str | None = None):
    """A system whose only state is discrete, updated by one periodic event
    (a sampled controller: :func:`gree_drake.controllers.lqg.sampled_lqg_system`),
    as C++ primitives from its own conversion to Expression: its whole
    update ``x+ = F(x, u)`` one ``SymbolicVectorSystem`` whose output a
    ``ZeroOrderHold`` (the state, named ``sampled``) stores at each sample,
    and each output port an ``AffineSystem`` of the held state where it is
    affine in the state alone (a sampled controller's registers), else a
    ``SymbolicVectorSystem`` of state and inputs. (A discrete
    ``SymbolicVectorSystem`` cannot sit in a diagram with continuous state:
    drake 1.51.1 aborts when it is asked for derivatives.) The held state is
    the system's discrete state groups stacked in order
    (:func:`discrete_layout`). Checked against the system at random states
    and inputs (:func:`agrees_discrete`); returns ``system`` itself if it has
    continuous or abstract state, no unique periodic update, a default state
    other than zero (the held one starts at zero), or, with a
    :class:`PythonFallbackWarning`, no symbolic form or a disagreement.

    Parameters
    ----------
    system : System
        The block.
    name : str, optional
        The compiled system's name.
    """
    c0 = system.CreateDefaultContext()
    if (c0.num_continuous_states() or c0.num_abstract_states()
            or not c0.num_discrete_state_groups()):
        return system
    period = _unique_period(system)
    initial = np.concatenate([c0.get_discrete_state(i).CopyToVector()
                              for i in range(c0.num_discrete_state_groups())])
    if period is None or np.any(initial != 0.0):
        return system
    label = name or system.get_name()
    try:
        sym = system.ToSymbolic()
        ctx = sym.CreateDefaultContext()
        sizes = discrete_layout(sym)
        xd = MakeVectorVariable(sum(sizes), "xd")
        _set_discrete(ctx, xd, sizes)
        us = []
        for p in ports_of(sym, "in"):
            u = MakeVectorVariable(p.size(), p.get_name())
            p.FixValue(ctx, u)
            us.append(u)
        nxt = sym.EvalUniquePeriodicDiscreteUpdate(ctx)
        f = [as_expression(e) for i in range(nxt.num_groups())
             for e in nxt.get_vector(i).CopyToVector()]
        gs = [[as_expression(e) for e in p.Eval(ctx)] for p in ports_of(sym, "out")]
    except (RuntimeError, TypeError) as e:
        warnings.warn(f"{label}: no discrete monolithic form ({e})",
                      PythonFallbackWarning, stacklevel=2)
        return system
    n = len(xd)
    u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
    affine = [affine_in(g, xd) for g in gs]
    # one system of state and inputs: the update, then every output that
    # reads more than the state (each such system is evaluated at every
    # derivative evaluation of the diagram, for its dummy state: keep one)
    rest = [e for g, a in zip(gs, affine) if a is None for e in g]
    b = DiagramBuilder()
    hold = b.AddNamedSystem("sampled", ZeroOrderHold(period, n))
    update = b.AddNamedSystem("update", _stateless_svs(
        "update", np.concatenate([xd, u_all]), f + rest))
    # the inputs exported straight into the update's multiplexer (every leaf
    # costs at each time advance), which is named with them for Drake's
    # error when one is left unconnected
    ins = ports_of(system, "in")
    public = ",".join(f"u{i + 1}={p.get_name()}" for i, p in enumerate(ins))
    mux = b.AddNamedSystem(f"update_inputs[{public}]" if ins else "update_inputs",
                           Multiplexer([n] + [p.size() for p in ins]))
    b.Connect(hold.get_output_port(), mux.get_input_port(0))
    for i, p in enumerate(ins):
        b.ExportInput(mux.get_input_port(i + 1), p.get_name())
    b.Connect(mux.get_output_port(), update.get_input_port())
    rows = np.eye(n + len(rest))
    latch = b.AddNamedSystem("next_state", MatrixGain(rows[:n]))
    b.Connect(update.get_output_port(), latch.get_input_port())
    b.Connect(latch.get_output_port(), hold.get_input_port())
    off = n
    for p, g, a in zip(ports_of(system, "out"), gs, affine):
        if a is not None:
            out = b.AddNamedSystem(f"out_{p.get_name()}", AffineSystem(D=a[0], y0=a[1]))
            b.Connect(hold.get_output_port(), out.get_input_port())
        else:
            out = b.AddNamedSystem(f"out_{p.get_name()}", MatrixGain(rows[off:off + len(g)]))
            b.Connect(update.get_output_port(), out.get_input_port())
            off += len(g)
        b.ExportOutput(out.get_output_port(), p.get_name())
    d = b.Build()
    d.set_name(label)
    if not agrees_discrete(system, d):
        warnings.warn(f"{label}: its discrete monolithic form disagrees with it at "
                      "random points; it runs as it is", PythonFallbackWarning,
                      stacklevel=2)
        return system
    return d


def _stateless_svs(name, inputs, outputs):
    """A ``SymbolicVectorSystem`` of ``inputs`` with ``outputs``, carrying one
    constant dummy state (see :func:`symbolic_wrap`)."""
    dummy = Variable(f"{name}_dummy")
    return SymbolicVectorSystem(state=[dummy], dynamics=[Expression(0.0)],
                                input=inputs, output=outputs)


def discrete_layout(system) -> list[int]:
    """The sizes of ``system``'s discrete state groups, in order: the layout of
    :func:`discrete_monolithic`'s state.

    Parameters
    ----------
    system : System
        A system with discrete state.
    """
    ctx = system.CreateDefaultContext()
    return [ctx.get_discrete_state(i).size() for i in range(ctx.num_discrete_state_groups())]


def _set_discrete(ctx, values, sizes):
    off = 0
    for i, n in enumerate(sizes):
        ctx.get_mutable_discrete_state(i).SetFromVector(values[off:off + n])
        off += n


def _unique_period(system):
    """The period of ``system``'s one periodic discrete update (offset 0), else None."""
    try:
        attrs = system.GetUniquePeriodicDiscreteUpdateAttribute()
    except RuntimeError:
        return None
    if attrs is None or attrs.offset_sec() != 0.0:
        return None
    return attrs.period_sec()


def agrees_discrete(system, other, trials: int = 3, seed: int = 2, rtol: float = 1e-9) -> bool:
    """Whether two discrete systems with the same ports (``other`` from
    :func:`discrete_monolithic`) give the same next state and outputs at
    random states and inputs (relative ``rtol``); each random state has half
    its elements rounded to small integers, so that flags and counters
    (0, +/-1) take their branches too.

    Parameters
    ----------
    system : System
        The block.
    other : System
        Its compiled form.
    trials : int
        Random points tried.
    seed : int
        Their seed.
    rtol : float
        Relative tolerance.
    """
    rng = np.random.default_rng(seed)
    sizes = discrete_layout(system)
    inner = other.GetSubsystemByName("sampled")
    for k in range(trials):
        scale = 10.0 ** rng.uniform(-6, 0)
        x = scale * rng.standard_normal(sum(sizes))
        if k:
            flags = rng.random(len(x)) < 0.5
            x[flags] = rng.integers(-1, 2, flags.sum())
        ca, cb = system.CreateDefaultContext(), other.CreateDefaultContext()
        _set_discrete(ca, x, sizes)
        other.GetMutableSubsystemContext(inner, cb).SetDiscreteState(0, x)
        u = scale * rng.standard_normal(input_size(system))
        fix_inputs(system, ca, u)
        fix_inputs(other, cb, u)
        na = system.EvalUniquePeriodicDiscreteUpdate(ca)
        ref_next = np.concatenate([na.get_vector(i).CopyToVector() for i in range(na.num_groups())])
        got_next = other.GetSubsystemByName("next_state").get_output_port().Eval(
            other.GetSubsystemContext(other.GetSubsystemByName("next_state"), cb))
        if not outputs_agree(system, ca, other, cb, [(ref_next, got_next)], rtol):
            return False
    return True
