"""The diagram's fast path: Fig. 7 blocks compiled to Drake C++ primitives.

Each block stays a readable Python ``LeafSystem``, the source of truth;
:func:`compiled` derives a C++ equivalent from it, with the same named ports
and the same per-port direct feedthrough:

- a linear block (motor, accelerometer, PID, lead PID) becomes a
  ``LinearSystem`` from its own AutoDiffXd Jacobians (:func:`linear_model`);
  the motor's drive-voltage limit becomes a ``Saturation`` in front of it;
- a smooth nonlinear block (the rotor with continuous friction, the mount
  kinematics of Eq. 5, the compensator) becomes ``SymbolicVectorSystem`` blocks
  from its own conversion to ``symbolic.Expression`` (:func:`symbolic_form`);
- a block with discrete state stays Python: the hybrid friction's rotor is
  therefore built with its reversal memory as an input, which a small Python
  hybrid :class:`gree_drake.blocks.friction.BearingFriction` feeds
  (:func:`gree_drake.diagram.build.build_gree_diagram`), so only the memory's
  witness and resets run in Python.

Nothing is assumed: each compiled block is compared with its Python block
at random states and inputs (:func:`is_linear`, :func:`agrees`, 1e-9
relative) and the Python block is kept if they differ; :func:`compiled`
says so with a :class:`PythonFallbackWarning` (``strict=True`` raises). :func:`monolithic`
turns a whole continuous-state closed loop into one ``SymbolicVectorSystem``;
:func:`elevation_source` does the same for the elevation input.
``build_gree_diagram(..., fast=True)`` and
:func:`gree_drake.simulation.run.simulate` (``settings.fast_path``) use this;
``tests/test_fast.py`` shows fast and plain trajectories agree to 1e-9 rad.

The compiled path is for simulation. Linearize the plain blocks: with Dahl
friction at rest Drake's symbolic derivative of the compiled ``|beta'|`` is
NaN (``tests/test_options.py``), where the Python block's AutoDiff
``absolute`` has slope 0.
"""
from __future__ import annotations

import warnings

import numpy as np
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.symbolic import (Expression, MakeVectorVariable, Variable, Variables, cos,
                              max as smax, min as smin, sin)
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (AffineSystem, Demultiplexer, LinearSystem,
                                        MatrixGain, Multiplexer, PassThrough, Saturation,
                                        SymbolicVectorSystem, ZeroOrderHold)

from ..blocks.sources import ElevationSource
from ..ports import eval_outputs, fix_inputs, input_ports, input_size, output_ports


class PythonFallbackWarning(UserWarning):
    """A block :func:`compiled` could not compile runs as its Python self."""


def _ports(system, kind):
    return input_ports(system) if kind == "in" else output_ports(system)


def _expr(e):
    """An Expression from an Expression or a number."""
    return e if isinstance(e, Expression) else Expression(e)


#: Inputs that read as zero when left unconnected, as in the plain diagram
#: (``noise_input=True``'s sensor noise); every other input must be wired.
OPTIONAL_INPUTS = ("sensor_noise",)


def _input_feeds(b, ins):
    """Export an identity gain per input port of ``ins`` under its name;
    returns their outputs, to fan each input out inside the wrapper. (Not a
    ``PassThrough``, which reads an unconnected input as zero: an identity
    gain left unconnected raises on first use, naming ``in_<port>``.)"""
    feeds = []
    for p in ins:
        feed = (PassThrough(p.size()) if p.get_name() in OPTIONAL_INPUTS
                else MatrixGain(np.eye(p.size())))
        pt = b.AddNamedSystem(f"in_{p.get_name()}", feed)
        b.ExportInput(pt.get_input_port(), p.get_name())
        feeds.append(pt.get_output_port())
    return feeds


def _mux_into(b, name, sources, sink):
    """Stack output ports ``sources`` into input port ``sink``."""
    m = b.AddNamedSystem(name, Multiplexer([s.size() for s in sources]))
    for i, src in enumerate(sources):
        b.Connect(src, m.get_input_port(i))
    b.Connect(m.get_output_port(), sink)


def linear_model(system):
    """``(A, B, C, D)`` of ``system`` over all its input and output ports
    (stacked in port order): the Jacobians at zero state and input, taken
    with AutoDiffXd through the block's own scalar conversion. (Drake's
    ``Linearize`` on some port pairs of a Python leaf crashes drake 1.51.1.)

    Parameters
    ----------
    system : System
        A block with AutoDiffXd support.
    """
    c0 = system.CreateDefaultContext()
    if c0.num_discrete_state_groups() or c0.num_abstract_states():
        raise ValueError("not continuous")
    ad = system.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    n = ctx.num_continuous_states()
    m = input_size(ad)
    z = InitializeAutoDiff(np.zeros(n + m)).reshape(-1)
    if n:
        ctx.SetContinuousState(z[:n])
    fix_inputs(ad, ctx, z[n:])

    def jac(values):
        values = list(values)
        if not values:
            return np.zeros((0, n + m))
        J = ExtractGradient(np.array(values, dtype=object))
        return J if J.shape[1] == n + m else np.zeros((len(values), n + m))

    fx = jac(ad.EvalTimeDerivatives(ctx).CopyToVector()) if n else np.zeros((0, n + m))
    gy = jac(eval_outputs(ad, ctx)) if ad.num_output_ports() else np.zeros((0, n + m))
    return fx[:, :n], fx[:, n:], gy[:, :n], gy[:, n:]


def is_linear(system, model, trials: int = 3, seed: int = 0, rtol: float = 1e-9) -> bool:
    """Whether ``system`` matches ``x' = A x + B u``, ``y = C x + D u`` at
    random states and inputs (scaled 1e-3 .. 1e1).

    Parameters
    ----------
    system : System
        The block.
    model : LinearSystem
        The candidate ``(A, B, C, D)``.
    trials : int
        Random points tried.
    seed : int
        Their seed.
    rtol : float
        Relative tolerance.
    """
    A, B, C, D = model
    rng = np.random.default_rng(seed)
    for k in range(trials):
        scale = 10.0 ** rng.uniform(-3, 1)
        ctx = system.CreateDefaultContext()
        x = scale * rng.standard_normal(ctx.num_continuous_states())
        u = scale * rng.standard_normal(B.shape[1])
        ctx.SetContinuousState(x)
        fix_inputs(system, ctx, u)
        y = eval_outputs(system, ctx)
        xdot = system.EvalTimeDerivatives(ctx).CopyToVector()
        ref_y, ref_x = C @ x + D @ u, A @ x + B @ u
        for got, ref in ((y, ref_y), (xdot, ref_x)):
            tol = rtol * (1.0 + np.max(np.abs(ref), initial=0.0))
            if not np.all(np.abs(got - ref) <= tol):
                return False
    return True


def compiled(system, name: str | None = None, strict: bool = False):
    """``system`` as C++ primitives with the same port names: a
    ``LinearSystem`` if it is linear (the motor with its voltage limit
    behind a ``Saturation``), else ``SymbolicVectorSystem``s from its own
    symbolic form if it has one (continuous state, no branching on values).
    Either way checked against the Python block at random points
    (:func:`agrees`, :func:`is_linear`). A block that cannot be compiled is
    returned as it is, with a :class:`PythonFallbackWarning` saying why, or
    with ``strict=True`` a ``ValueError``. A Diagram is returned as it is
    (compile its leaves before building it).

    Parameters
    ----------
    system : System
        The block.
    name : str, optional
        The compiled system's name (default the block's).
    strict : bool
        Refuse (``ValueError``) rather than warn and return the block.
    """
    if not isinstance(system, LeafSystem):
        return system
    name = name or system.get_name()
    hook = getattr(system, "input_limit", None)
    limit = hook() if callable(hook) else None
    if limit is not None:
        out, reason = _limited(limit, name, strict), None
    else:
        out, reason = _compile_leaf(system, name)
    if out is system and reason is not None:
        message = f"{name or type(system).__name__}: runs as Python ({reason})"
        if strict:
            raise ValueError(message)
        warnings.warn(message, PythonFallbackWarning, stacklevel=2)
    return out


def _compile_leaf(system, name):
    """``(compiled, None)``, or ``(system, why not)``."""
    try:
        model = linear_model(system)
    except (ValueError, RuntimeError):
        model = None
    if model is not None and is_linear(system, model):
        return _wrap(system, model, name), None
    try:
        sym = _symbolic_wrap(system, name)
    except ValueError as e:
        return system, str(e)
    if not agrees(system, sym):
        return system, "its symbolic form disagrees with it at random points"
    return sym, None


def symbolic_form(system):
    """``(x, us, f, gs)``: the block's state variables, one variable vector
    per input port, its derivatives and one expression vector per output
    port, from its own conversion to ``symbolic.Expression``. Raises
    ``ValueError`` for a block with discrete or abstract state (or one whose
    code branches on its values: Python cannot branch on an Expression).

    Parameters
    ----------
    system : System
        The block.
    """
    c0 = system.CreateDefaultContext()
    if c0.num_discrete_state_groups() or c0.num_abstract_states():
        raise ValueError("it has discrete or abstract state")
    try:
        sym = system.ToSymbolic()
        ctx = sym.CreateDefaultContext()
        n = ctx.num_continuous_states()
        x = MakeVectorVariable(n, "x") if n else np.zeros(0, dtype=object)
        if n:
            ctx.SetContinuousState(x)
        us = []
        for p in _ports(sym, "in"):
            u = MakeVectorVariable(p.size(), p.get_name())
            p.FixValue(ctx, u)
            us.append(u)
        f = sym.EvalTimeDerivatives(ctx).CopyToVector() if n else np.zeros(0, dtype=object)
        gs = [np.asarray(p.Eval(ctx), dtype=object) for p in _ports(sym, "out")]
    except (RuntimeError, TypeError) as e:
        raise ValueError(f"no symbolic form: {e}") from None
    return x, us, f, gs


def _symbolic_wrap(system, name):
    """The block as ``SymbolicVectorSystem``s (C++): one holding the state,
    whose output carries every output port that reads the state alone (no
    feedthrough), and per output port that reads inputs, one system of the
    state and exactly the input ports it reads (so the feedthrough is the
    Python block's). Those carry one constant dummy state: a stateless
    ``SymbolicVectorSystem`` inside a Diagram aborts the process when
    derivatives are evaluated (drake 1.51.1)."""
    x, us, f, gs = symbolic_form(system)
    ins, outs = _ports(system, "in"), _ports(system, "out")
    n = len(x)
    b = DiagramBuilder()
    feeds = _input_feeds(b, ins)

    plan = []                         # (port, exprs, deps, uses_x)
    for j, p in enumerate(outs):
        g = [_expr(e) for e in gs[j]]
        used = Variables()
        for e in g:
            used.insert(e.GetVariables())
        deps = [i for i, u in enumerate(us) if any(used.include(v) for v in u)]
        uses_x = bool(n) and any(used.include(v) for v in x)
        plan.append((p, g, deps, uses_x))
    state_only = [k for k, (_, _, deps, _) in enumerate(plan) if not deps]
    if n == 0 and state_only:
        raise ValueError("its outputs are constant: nothing to compile")
    dyn_ports = {}
    if n:
        u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
        y = [_expr(v) for v in x] + [e for k in state_only for e in plan[k][1]]
        dyn = b.AddNamedSystem("dynamics", SymbolicVectorSystem(
            state=x, input=u_all, dynamics=f, output=y))
        if us:
            _mux_into(b, "inputs", feeds, dyn.get_input_port())
        demux = b.AddNamedSystem("dynamics_outputs", Demultiplexer(
            [n] + [len(plan[k][1]) for k in state_only]))
        b.Connect(dyn.get_output_port(), demux.get_input_port())
        x_port = demux.get_output_port(0)
        for m, k in enumerate(state_only):
            dyn_ports[k] = demux.get_output_port(m + 1)
    for k, (p, g, deps, uses_x) in enumerate(plan):
        if k in dyn_ports:
            b.ExportOutput(dyn_ports[k], p.get_name())
            continue
        parts, srcs = [], []
        if uses_x:
            parts.append(x)
            srcs.append(x_port)
        for i in deps:
            parts.append(us[i])
            srcs.append(feeds[i])
        dummy = Variable(f"{p.get_name()}_dummy")
        out = b.AddNamedSystem(f"out_{p.get_name()}", SymbolicVectorSystem(
            state=[dummy], dynamics=[Expression(0.0)], input=np.concatenate(parts),
            output=g))
        _mux_into(b, f"{p.get_name()}_inputs", srcs, out.get_input_port())
        b.ExportOutput(out.get_output_port(), p.get_name())
    d = b.Build()
    d.set_name(name)
    return d


def agrees(system, other, trials: int = 3, seed: int = 1, rtol: float = 1e-9) -> bool:
    """Whether two systems with the same ports give the same outputs and
    derivatives at random states and inputs (relative ``rtol``).

    Parameters
    ----------
    system, other : System
        Two systems with the same ports.
    trials : int
        Random points tried.
    seed : int
        Their seed.
    rtol : float
        Relative tolerance.
    """
    names = [[p.get_name() for p in input_ports(s)] for s in (system, other)]
    if names[0] != names[1]:
        return False
    rng = np.random.default_rng(seed)
    for _ in range(trials):
        scale = 10.0 ** rng.uniform(-3, 0)
        ca, cb = system.CreateDefaultContext(), other.CreateDefaultContext()
        n = ca.num_continuous_states()
        x = scale * rng.standard_normal(n)
        ca.SetContinuousState(x)
        dyn = None
        if cb.num_continuous_states() == n:
            cb.SetContinuousState(x)
        elif n and other.HasSubsystemNamed("dynamics"):
            # a symbolic wrap: the block's state is its "dynamics" subsystem's
            dyn = other.GetSubsystemByName("dynamics")
            other.GetMutableSubsystemContext(dyn, cb).SetContinuousState(x)
        elif n:
            return False
        u = scale * rng.standard_normal(input_size(system))
        fix_inputs(system, ca, u)
        fix_inputs(other, cb, u)
        pairs = []
        if n:
            got = (dyn.EvalTimeDerivatives(other.GetSubsystemContext(dyn, cb))
                   if dyn is not None else other.EvalTimeDerivatives(cb)).CopyToVector()
            pairs.append((system.EvalTimeDerivatives(ca).CopyToVector(), got))
        for j in range(system.num_output_ports()):
            p = system.get_output_port(j)
            pairs.append((p.Eval(ca), other.GetOutputPort(p.get_name()).Eval(cb)))
        for got, ref in pairs:
            got, ref = np.asarray(got, float), np.asarray(ref, float)
            tol = rtol * (1.0 + np.max(np.abs(ref), initial=0.0))
            if got.shape != ref.shape or not np.all(np.abs(got - ref) <= tol):
                return False
    return True


def _limited(limit, name, strict):
    """A block's unclipped part compiled, behind a ``Saturation`` at its input
    limit (``limit``: its ``input_limit()``, ``(port, V, unclipped block)``)."""
    port, V, unclipped = limit
    lin = compiled(unclipped, strict=strict)
    b = DiagramBuilder()
    sat = b.AddNamedSystem(f"{port}_limit", Saturation([-V], [V]))
    core = b.AddNamedSystem(f"{name}_linear", lin)
    b.ExportInput(sat.get_input_port(), port)
    b.Connect(sat.get_output_port(), core.GetInputPort(port))
    for p_ in _ports(core, "in"):
        if p_.get_name() != port:
            b.ExportInput(p_, p_.get_name())
    for p_ in _ports(core, "out"):
        b.ExportOutput(p_, p_.get_name())
    d = b.Build()
    d.set_name(name)
    return d


def _wrap(system, model, name):
    """``x' = A x + B u`` as a ``LinearSystem`` with no feedthrough; each
    output port ``C_j x`` plus, only where its rows of ``D`` are nonzero,
    ``D_j`` times exactly the input ports it depends on (so the compiled
    block declares the same direct feedthrough as the Python one: no
    spurious algebraic loops)."""
    A, B, C, D = model
    ins, outs = _ports(system, "in"), _ports(system, "out")
    b = DiagramBuilder()
    feeds = _input_feeds(b, ins)
    in_off = np.cumsum([0] + [p.size() for p in ins])
    out_off = np.cumsum([0] + [p.size() for p in outs])
    lin = b.AddNamedSystem("linear", LinearSystem(A, B, C, np.zeros_like(D)))
    if ins:
        _mux_into(b, "inputs", feeds, lin.get_input_port())
    demux = b.AddNamedSystem("state_outputs", Demultiplexer([p.size() for p in outs]))
    b.Connect(lin.get_output_port(), demux.get_input_port())
    for j, p in enumerate(outs):
        rows = slice(out_off[j], out_off[j + 1])
        deps = [i for i in range(len(ins))
                if np.any(D[rows, in_off[i]:in_off[i + 1]] != 0.0)]
        if not deps:
            b.ExportOutput(demux.get_output_port(j), p.get_name())
            continue
        gain = np.hstack([np.eye(p.size())]
                         + [D[rows, in_off[i]:in_off[i + 1]] for i in deps])
        g = b.AddNamedSystem(f"{p.get_name()}_sum", MatrixGain(gain))
        _mux_into(b, f"{p.get_name()}_terms",
                  [demux.get_output_port(j)] + [feeds[i] for i in deps], g.get_input_port())
        b.ExportOutput(g.get_output_port(), p.get_name())
    d = b.Build()
    d.set_name(name)
    return d


def elevation_source(elevation, name: str = "elevation_source"):
    """:class:`gree_drake.blocks.sources.ElevationSource` as a C++
    ``SymbolicVectorSystem`` of time, from ``ElevationInput.terms``
    evaluated on an Expression of time. Checked against the Python source
    at sample times; returns the Python source if they disagree.

    Parameters
    ----------
    elevation : ElevationInput
        The trajectory.
    name : str
        The source's name.
    """
    el = elevation
    t = Variable("t")
    exprs = [e if isinstance(e, Expression) else Expression(e) for e in el.terms(
        Expression(t), sin=sin, cos=cos, clamp=lambda x: smin(smax(x, 0.0), 1.0))]
    dummy = Variable("elevation_dummy")    # see _symbolic_wrap: no stateless SVS
    fast = SymbolicVectorSystem(time=t, state=[dummy], dynamics=[Expression(0.0)],
                                output=exprs)
    fast.set_name(name)
    ctx = fast.CreateDefaultContext()
    span = max(1.0, 3 * (el.step_time + el.step_rise_time + el.fade_in_time))
    for tk in np.concatenate([np.linspace(0.0, span, 97), [el.step_time, el.fade_in_time]]):
        ctx.SetTime(float(tk))
        got = fast.get_output_port().Eval(ctx)
        ref = el.at(float(tk))
        if not np.allclose(got, ref, rtol=1e-12, atol=1e-12 * (1 + np.max(np.abs(ref)))):
            return ElevationSource(el)
    return fast


def monolithic(diagram, name: str | None = None):
    """A whole continuous-state diagram as ONE ``SymbolicVectorSystem``:
    its derivatives and every exported output as Expressions of its state
    and inputs, from the diagram's own conversion to Expression. For a
    diagram whose inputs come from sources (the closed loop in
    :func:`gree_drake.simulation.run.simulate`): every output is then declared to
    depend on every input, so do not close a loop around it from an output
    to an input without a state in between. Returns ``diagram`` itself if
    any block has no symbolic form (discrete state: the hybrid friction's memory) or the two
    disagree at random points.

    Parameters
    ----------
    diagram : Diagram
        Continuous state only, every block with a symbolic form.
    name : str, optional
        The result's name.
    """
    try:
        x, us, f, gs = symbolic_form(diagram)
    except ValueError:
        return diagram
    if len(x) == 0:
        return diagram

    ins, outs = _ports(diagram, "in"), _ports(diagram, "out")
    b = DiagramBuilder()
    u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
    xu = np.concatenate([x, u_all])
    # An output affine in state and inputs is a gain on them (a dense product,
    # pulled alone); the rest are the core's, computed together.
    gs = [[_expr(e) for e in g] for g in gs]
    affine = [_affine_in(g, xu) for g in gs]
    nonlinear = [j for j, a in enumerate(affine) if a is None]
    y = [_expr(v) for v in x] + [e for j in nonlinear for e in gs[j]]
    core = b.AddNamedSystem("closed_loop", SymbolicVectorSystem(
        state=x, input=u_all, dynamics=[_expr(e) for e in f], output=y))
    feeds = _input_feeds(b, ins) if ins else []
    if ins:
        _mux_into(b, "inputs", feeds, core.get_input_port())
    demux = b.AddNamedSystem("outputs", Demultiplexer(
        [len(x)] + [outs[j].size() for j in nonlinear]))
    b.Connect(core.get_output_port(), demux.get_input_port())
    for j, p in enumerate(outs):
        if affine[j] is None:
            b.ExportOutput(demux.get_output_port(1 + nonlinear.index(j)), p.get_name())
            continue
        D, y0 = affine[j]
        cols = np.flatnonzero(np.any(D != 0.0, axis=0))
        srcs, parts = [], []
        for k, (src, lo, hi) in enumerate(_blocks_of(demux.get_output_port(0), feeds,
                                                     len(x), [u.size for u in us])):
            if np.any((cols >= lo) & (cols < hi)):
                srcs.append(src)
                parts.append(D[:, lo:hi])
        if not srcs:                                        # a constant
            srcs, parts = [demux.get_output_port(0)], [np.zeros((len(y0), len(x)))]
        g = b.AddNamedSystem(f"out_{p.get_name()}", AffineSystem(D=np.hstack(parts), y0=y0))
        _mux_into(b, f"{p.get_name()}_terms", srcs, g.get_input_port())
        b.ExportOutput(g.get_output_port(), p.get_name())
    d = b.Build()
    d.set_name(name or diagram.get_name())
    return d if agrees(diagram, d) else diagram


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
        for p in _ports(sym, "in"):
            u = MakeVectorVariable(p.size(), p.get_name())
            p.FixValue(ctx, u)
            us.append(u)
        nxt = sym.EvalUniquePeriodicDiscreteUpdate(ctx)
        f = [_expr(e) for i in range(nxt.num_groups())
             for e in nxt.get_vector(i).CopyToVector()]
        gs = [[_expr(e) for e in p.Eval(ctx)] for p in _ports(sym, "out")]
    except (RuntimeError, TypeError) as e:
        warnings.warn(f"{label}: no discrete monolithic form ({e})",
                      PythonFallbackWarning, stacklevel=2)
        return system
    n = len(xd)
    u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
    affine = [_affine_in(g, xd) for g in gs]
    # one system of state and inputs: the update, then every output that
    # reads more than the state (each such system is evaluated at every
    # derivative evaluation of the diagram, for its dummy state: keep one)
    rest = [e for g, a in zip(gs, affine) if a is None for e in g]
    b = DiagramBuilder()
    hold = b.AddNamedSystem("sampled", ZeroOrderHold(period, n))
    feeds = _input_feeds(b, _ports(system, "in"))
    update = b.AddNamedSystem("update", _stateless_svs(
        "update", np.concatenate([xd, u_all]), f + rest))
    _mux_into(b, "update_inputs", [hold.get_output_port()] + feeds, update.get_input_port())
    rows = np.eye(n + len(rest))
    latch = b.AddNamedSystem("next_state", MatrixGain(rows[:n]))
    b.Connect(update.get_output_port(), latch.get_input_port())
    b.Connect(latch.get_output_port(), hold.get_input_port())
    off = n
    for p, g, a in zip(_ports(system, "out"), gs, affine):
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


def _blocks_of(x_port, feeds, n, sizes):
    """``(port, first column, past last)`` of the state and each input in ``[x; u]``."""
    out, lo = [(x_port, 0, n)], n
    for port, m in zip(feeds, sizes):
        out.append((port, lo, lo + m))
        lo += m
    return out


def _stateless_svs(name, inputs, outputs):
    """A ``SymbolicVectorSystem`` of ``inputs`` with ``outputs``, carrying one
    constant dummy state (see :func:`_symbolic_wrap`)."""
    dummy = Variable(f"{name}_dummy")
    return SymbolicVectorSystem(state=[dummy], dynamics=[Expression(0.0)],
                                input=inputs, output=outputs)


def _affine_in(exprs, x):
    """``(D, y0)`` if ``exprs`` are affine in ``x`` and of nothing else, else None."""
    xs = Variables(list(x))
    D = np.zeros((len(exprs), len(x)))
    y0 = np.zeros(len(exprs))
    zero = {v: 0.0 for v in x}
    for i, e in enumerate(exprs):
        if not e.GetVariables().IsSubsetOf(xs):
            return None
        for j, v in enumerate(x):
            dj = e.Differentiate(v)
            if not dj.GetVariables().empty():
                return None
            D[i, j] = dj.Evaluate()
        y0[i] = e.Evaluate(zero)
    return D, y0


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
        pairs = [(ref_next, got_next)]
        for j in range(system.num_output_ports()):
            p = system.get_output_port(j)
            pairs.append((p.Eval(ca), other.GetOutputPort(p.get_name()).Eval(cb)))
        for ref, got in pairs:
            got, ref = np.asarray(got, float), np.asarray(ref, float)
            tol = rtol * (1.0 + np.max(np.abs(ref), initial=0.0))
            if got.shape != ref.shape or not np.all(np.abs(got - ref) <= tol):
                return False
    return True


class LoopCore:
    """A continuous-state diagram as the few C++ systems a flat simulation
    diagram wires directly (:func:`loop_core`).

    ``core``: a ``SymbolicVectorSystem`` (the diagram's state; input: its
    input ports stacked in order, sizes ``input_sizes``; output: the state,
    then the ``nonlinear`` outputs stacked). ``affine``: an ``AffineSystem``
    of ``[x; u]`` (the core's state output and the inputs, stacked) giving
    the ``linear`` outputs stacked, or None. ``rows[name]`` is ``(which,
    slice)``: ``"core"`` or ``"affine"`` and the rows of that output.

    Parameters
    ----------
    core : SymbolicVectorSystem
        Derivatives and nonlinear outputs.
    affine : System
        The affine outputs' gain.
    input_sizes : list of int
        The diagram's input sizes, in order.
    rows : dict
        Each output's rows.
    n : int
        States.
    D : ndarray
        The affine outputs' feedthrough.
    y0 : ndarray
        Their offsets.
    """

    def __init__(self, core, affine, input_sizes, rows, n, D, y0):
        self.core, self.affine, self.input_sizes, self.rows, self.n = (
            core, affine, input_sizes, rows, n)
        self._D, self._y0 = D, y0

    def affine_rows(self, names):
        """An ``AffineSystem`` of ``[x; u]`` giving the affine outputs ``names`` stacked."""
        for n in names:
            if self.rows[n][0] != "affine":
                raise ValueError(f"{n}: not an affine output of the loop (it is the core's)")
        idx = np.concatenate([np.arange(self.rows[n][1].start, self.rows[n][1].stop)
                              for n in names])
        return AffineSystem(D=self._D[idx], y0=self._y0[idx])


def loop_core(diagram, outputs, rtol: float = 1e-9) -> LoopCore:
    """``diagram`` (continuous state only, every block with a symbolic form)
    as a :class:`LoopCore` carrying the output ports ``outputs``: the outputs
    affine in state and inputs as one dense gain, pulled only when read; the
    rest, and the derivatives, as one ``SymbolicVectorSystem`` whose
    expressions are the diagram's own (its conversion to Expression). Checked
    against ``diagram`` at random states and inputs (``rtol`` relative);
    raises ``ValueError`` saying why if it has no symbolic form or the two
    disagree.

    Parameters
    ----------
    diagram : Diagram
        Continuous state only.
    outputs : list of str
        The output ports carried.
    rtol : float
        Relative tolerance of the check.
    """
    x, us, f, gs = symbolic_form(diagram)
    if not len(x):
        raise ValueError("no continuous state")
    names = [p.get_name() for p in _ports(diagram, "out")]
    u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
    xu = np.concatenate([x, u_all])
    lin_D, lin_y0, core_y, rows = [], [], [_expr(v) for v in x], {}
    for name in outputs:
        g = [_expr(e) for e in gs[names.index(name)]]
        a = _affine_in(g, xu)
        if a is None:
            rows[name] = ("core", slice(len(core_y), len(core_y) + len(g)))
            core_y += g
        else:
            lo = sum(len(r) for r in lin_y0)
            rows[name] = ("affine", slice(lo, lo + len(g)))
            lin_D.append(a[0])
            lin_y0.append(a[1])
    core = SymbolicVectorSystem(state=x, input=u_all, dynamics=[_expr(e) for e in f],
                                output=core_y)
    D = np.vstack(lin_D) if lin_D else np.zeros((0, len(xu)))
    y0 = np.concatenate(lin_y0) if lin_y0 else np.zeros(0)
    affine = AffineSystem(D=D, y0=y0) if len(y0) else None
    lc = LoopCore(core, affine, [len(u) for u in us], rows, len(x), D, y0)
    _check_core(diagram, lc, outputs, rtol)
    return lc


def _check_core(diagram, lc, outputs, rtol, trials=3, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(trials):
        scale = 10.0 ** rng.uniform(-3, 0)
        x = scale * rng.standard_normal(lc.n)
        u = scale * rng.standard_normal(sum(lc.input_sizes))
        ca, cc = diagram.CreateDefaultContext(), lc.core.CreateDefaultContext()
        ca.SetContinuousState(x)
        cc.SetContinuousState(x)
        fix_inputs(diagram, ca, u)
        if len(u):
            lc.core.get_input_port().FixValue(cc, u)
        pairs = [(diagram.EvalTimeDerivatives(ca).CopyToVector(),
                  lc.core.EvalTimeDerivatives(cc).CopyToVector())]
        yc = lc.core.get_output_port().Eval(cc)
        ya = lc._D @ np.concatenate([x, u]) + lc._y0
        for name in outputs:
            which, rows = lc.rows[name]
            pairs.append((diagram.GetOutputPort(name).Eval(ca),
                          (yc if which == "core" else ya)[rows]))
        for ref, got in pairs:
            ref, got = np.asarray(ref, float), np.asarray(got, float)
            tol = rtol * (1.0 + np.max(np.abs(ref), initial=0.0))
            if got.shape != ref.shape or not np.all(np.abs(got - ref) <= tol):
                raise ValueError("its compiled core disagrees with it at random points")
