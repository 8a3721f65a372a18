"""The diagram's fast path: linear blocks compiled to Drake's C++ ``LinearSystem``.

Each Fig. 7 block stays a readable Python ``LeafSystem``, the source of truth.
:func:`compiled` takes such a block, and if it is linear, returns a small
Diagram of Drake C++ primitives with the same named ports: a
``LinearSystem`` whose ``A, B, C, D`` are Drake's own linearization of the
Python block (exact for a linear block), between a ``Multiplexer`` and a
``Demultiplexer``. Linearity is checked, not assumed: the Python block and
the compiled one must agree on derivatives and outputs at random states and
inputs to 1e-9 (relative), else the Python block is kept. The motor's
drive-voltage limit is the one nonlinearity handled here, by a C++
``Saturation`` in front of the unlimited motor.

The rotor (trigonometric gravity, friction with reversal events), the mount
kinematics (Eq. 5) and the hybrid-friction compensator stay Python: their
nonlinearity is the physics. ``build_gree_diagram(..., fast=True)`` uses this;
``tests/test_fast.py`` shows the fast and plain diagrams give the same
trajectories to 1e-9 rad.
"""
from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (Demultiplexer, LinearSystem, Linearize,
                                        MatrixGain, Multiplexer, PassThrough,
                                        Saturation)


def _ports(system, kind):
    n = system.num_input_ports() if kind == "in" else system.num_output_ports()
    get = system.get_input_port if kind == "in" else system.get_output_port
    return [get(i) for i in range(n)]


def linear_model(system):
    """``(A, B, C, D)`` of ``system`` over all its input and output ports
    (stacked in port order): the Jacobians at zero state and input, taken
    with AutoDiffXd through the block's own scalar conversion. (Drake's
    ``Linearize`` on some port pairs of a Python leaf crashes drake 1.51.1.)"""
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff

    c0 = system.CreateDefaultContext()
    if c0.num_discrete_state_groups() or c0.num_abstract_states():
        raise ValueError("not continuous")
    ad = system.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    n = ctx.num_continuous_states()
    ins, outs = _ports(ad, "in"), _ports(ad, "out")
    m = sum(p.size() for p in ins)
    z = InitializeAutoDiff(np.zeros(n + m)).reshape(-1)
    if n:
        ctx.SetContinuousState(z[:n])
    col = n
    for p in ins:
        p.FixValue(ctx, z[col:col + p.size()])
        col += p.size()

    def jac(values):
        values = list(values)
        if not values:
            return np.zeros((0, n + m))
        J = ExtractGradient(np.array(values, dtype=object))
        return J if J.shape[1] == n + m else np.zeros((len(values), n + m))

    fx = jac(ad.EvalTimeDerivatives(ctx).CopyToVector()) if n else np.zeros((0, n + m))
    gy = jac(np.concatenate([p.Eval(ctx) for p in outs])) if outs else np.zeros((0, n + m))
    return fx[:, :n], fx[:, n:], gy[:, :n], gy[:, n:]


def is_linear(system, model, trials: int = 3, seed: int = 0, rtol: float = 1e-9) -> bool:
    """Whether ``system`` matches ``x' = A x + B u``, ``y = C x + D u`` at
    random states and inputs (scaled 1e-3 .. 1e1)."""
    A, B, C, D = model
    rng = np.random.default_rng(seed)
    ins, outs = _ports(system, "in"), _ports(system, "out")
    for k in range(trials):
        scale = 10.0 ** rng.uniform(-3, 1)
        ctx = system.CreateDefaultContext()
        x = scale * rng.standard_normal(ctx.num_continuous_states())
        u = scale * rng.standard_normal(B.shape[1])
        ctx.SetContinuousState(x)
        col = 0
        for p in ins:
            p.FixValue(ctx, u[col:col + p.size()])
            col += p.size()
        y = np.concatenate([p.Eval(ctx) for p in outs]) if outs else np.zeros(0)
        xdot = system.EvalTimeDerivatives(ctx).CopyToVector()
        ref_y, ref_x = C @ x + D @ u, A @ x + B @ u
        for got, ref in ((y, ref_y), (xdot, ref_x)):
            tol = rtol * (1.0 + np.max(np.abs(ref), initial=0.0))
            if not np.all(np.abs(got - ref) <= tol):
                return False
    return True


def compiled(system, name: str | None = None):
    """``system`` as C++ primitives with the same port names if it is a
    linear continuous Python leaf (or the motor with its voltage limit);
    otherwise ``system`` itself."""
    if not isinstance(system, LeafSystem):
        return system
    if _is_limited_motor(system):
        return _limited_motor(system, name)
    try:
        model = linear_model(system)
    except (ValueError, RuntimeError):
        return system
    if not is_linear(system, model):
        return system
    return _wrap(system, model, name or system.get_name())


def _is_limited_motor(system) -> bool:
    from .motor import Motor
    return isinstance(system, Motor) and math.isfinite(system._vmax)


def _limited_motor(motor, name):
    from .motor import Motor
    p = motor._params.copy()
    V = p.motor.voltage_limit
    p.motor.voltage_limit = math.inf
    inner = Motor(p, dynamics=motor.dynamics)
    lin = compiled(inner)
    if lin is inner:
        return motor
    b = DiagramBuilder()
    sat = b.AddNamedSystem("voltage_limit", Saturation([-V], [V]))
    core = b.AddNamedSystem("motor_linear", lin)
    b.ExportInput(sat.get_input_port(), "voltage_command")
    b.Connect(sat.get_output_port(), core.GetInputPort("voltage_command"))
    for p_ in _ports(core, "in"):
        if p_.get_name() != "voltage_command":
            b.ExportInput(p_, p_.get_name())
    for p_ in _ports(core, "out"):
        b.ExportOutput(p_, p_.get_name())
    d = b.Build()
    d.set_name(name or motor.get_name())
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
    feeds = []
    for p in ins:
        pt = b.AddNamedSystem(f"in_{p.get_name()}", PassThrough(p.size()))
        b.ExportInput(pt.get_input_port(), p.get_name())
        feeds.append(pt.get_output_port())
    in_off = np.cumsum([0] + [p.size() for p in ins])
    out_off = np.cumsum([0] + [p.size() for p in outs])
    n = A.shape[0]
    lin = b.AddNamedSystem("linear", LinearSystem(A, B, C, np.zeros_like(D)))
    if ins:
        mux = b.AddNamedSystem("inputs", Multiplexer([p.size() for p in ins]))
        for i, f in enumerate(feeds):
            b.Connect(f, mux.get_input_port(i))
        b.Connect(mux.get_output_port(), lin.get_input_port())
    demux = b.AddNamedSystem("state_outputs", Demultiplexer([p.size() for p in outs]))
    b.Connect(lin.get_output_port(), demux.get_input_port())
    for j, p in enumerate(outs):
        rows = slice(out_off[j], out_off[j + 1])
        deps = [i for i in range(len(ins))
                if np.any(D[rows, in_off[i]:in_off[i + 1]] != 0.0)]
        if not deps:
            b.ExportOutput(demux.get_output_port(j), p.get_name())
            continue
        sizes = [p.size()] + [ins[i].size() for i in deps]
        m = b.AddNamedSystem(f"{p.get_name()}_terms", Multiplexer(sizes))
        b.Connect(demux.get_output_port(j), m.get_input_port(0))
        for k, i in enumerate(deps):
            b.Connect(feeds[i], m.get_input_port(k + 1))
        gain = np.hstack([np.eye(p.size())]
                         + [D[rows, in_off[i]:in_off[i + 1]] for i in deps])
        g = b.AddNamedSystem(f"{p.get_name()}_sum", MatrixGain(gain))
        b.Connect(m.get_output_port(), g.get_input_port())
        b.ExportOutput(g.get_output_port(), p.get_name())
    d = b.Build()
    d.set_name(name)
    return d
