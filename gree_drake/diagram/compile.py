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
  hybrid :class:`gree_drake.blocks.bearing.BearingFriction` feeds
  (:func:`gree_drake.diagram.build.build_gree_diagram`), so only the memory's
  witness and resets run in Python.

Nothing is assumed: each compiled block is compared with its Python block
at random states and inputs (:func:`is_linear`, :func:`agrees`, 1e-9
relative) and the Python block is kept if they differ; :func:`compiled`
says so with a :class:`PythonFallbackWarning` (``strict=True`` raises). :func:`monolithic`
turns a whole continuous-state closed loop into one ``SymbolicVectorSystem``;
:func:`elevation_source` does the same for the elevation input.
``build_gree_diagram(..., execution="compiled")`` and
:func:`gree_drake.simulation.run.simulate` (``settings.execution``) use this;
``tests/test_fast.py`` shows fast and plain trajectories agree to 1e-9 rad over one
step sequence.

The compiled path is for simulation. Linearize the plain blocks: with Dahl
friction at rest Drake's symbolic derivative of the compiled ``|beta'|`` is
NaN (``tests/test_options.py``), where the Python block's AutoDiff
``absolute`` has slope 0.
"""
from __future__ import annotations

import warnings

import numpy as np
from pydrake.symbolic import (Expression, Variable, Variables, cos, max as smax,
                              min as smin, sin)
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (AffineSystem, Demultiplexer, LinearSystem,
                                        MatrixGain, Saturation, SymbolicVectorSystem)

from ..blocks.sources import ElevationSource
from .flatten import add_flat
from .state import continuous_state_names
from .symbolic import (PythonFallbackWarning, affine_in, agrees,
                       as_expression, input_feeds, is_linear, linear_model, mux_into,
                       ports_of, symbolic_form)



def compiled(system, name: str | None = None, strict: bool = False):
    """``system`` as C++ primitives with the same port names: a
    ``LinearSystem`` if it is linear (the motor with its voltage limit
    behind a ``Saturation``), else ``SymbolicVectorSystem`` blocks from its own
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
        sym = symbolic_wrap(system, name)
    except ValueError as e:
        return system, str(e)
    if not agrees(system, sym):
        return system, "its symbolic form disagrees with it at random points"
    return sym, None


def symbolic_wrap(system, name):
    """``system`` (a block, or a whole continuous-state diagram) as C++
    primitives with its ports and its feedthrough
    (:func:`gree_drake.diagram.flatten.add_flat`). Not checked here: see
    :func:`agrees`.

    Parameters
    ----------
    system : System
        Continuous state only, with a symbolic form.
    name : str
        The result's name.
    """
    b = DiagramBuilder()
    for port_name, port in add_flat(b, system, {}).items():
        b.ExportOutput(port, port_name)
    d = b.Build()
    d.set_name(name)
    return d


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
    for p_ in ports_of(core, "in"):
        if p_.get_name() != port:
            b.ExportInput(p_, p_.get_name())
    for p_ in ports_of(core, "out"):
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
    ins, outs = ports_of(system, "in"), ports_of(system, "out")
    b = DiagramBuilder()
    feeds = input_feeds(b, ins)
    in_off = np.cumsum([0] + [p.size() for p in ins])
    out_off = np.cumsum([0] + [p.size() for p in outs])
    lin = b.AddNamedSystem("linear", LinearSystem(A, B, C, np.zeros_like(D)))
    lin.gree_state_names = continuous_state_names(system)         # the block's names
    if ins:
        mux_into(b, "inputs", feeds, lin.get_input_port())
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
        mux_into(b, f"{p.get_name()}_terms",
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
    dummy = Variable("elevation_dummy")    # see symbolic_wrap: no stateless SVS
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

    ins, outs = ports_of(diagram, "in"), ports_of(diagram, "out")
    b = DiagramBuilder()
    u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
    xu = np.concatenate([x, u_all])
    # An output affine in state and inputs is a gain on them (a dense product,
    # pulled alone); the rest are the core's, computed together.
    gs = [[as_expression(e) for e in g] for g in gs]
    affine = [affine_in(g, xu) for g in gs]
    nonlinear = [j for j, a in enumerate(affine) if a is None]
    y = [as_expression(v) for v in x] + [e for j in nonlinear for e in gs[j]]
    core = b.AddNamedSystem("closed_loop", SymbolicVectorSystem(
        state=x, input=u_all, dynamics=[as_expression(e) for e in f], output=y))
    feeds = input_feeds(b, ins) if ins else []
    if ins:
        mux_into(b, "inputs", feeds, core.get_input_port())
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
        mux_into(b, f"{p.get_name()}_terms", srcs, g.get_input_port())
        b.ExportOutput(g.get_output_port(), p.get_name())
    d = b.Build()
    d.set_name(name or diagram.get_name())
    return d if agrees(diagram, d) else diagram


def _blocks_of(x_port, feeds, n, sizes):
    """``(port, first column, past last)`` of the state and each input in ``[x; u]``."""
    out, lo = [(x_port, 0, n)], n
    for port, m in zip(feeds, sizes):
        out.append((port, lo, lo + m))
        lo += m
    return out