"""What the compilers share: a block's ports, its Jacobians (:func:`linear_model`)
and its symbolic form (:func:`symbolic_form`) from its own scalar conversion, the
checks that a compiled form agrees with it at random points, and the small
builder helpers the wrappers wire with."""
from __future__ import annotations


import numpy as np
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.symbolic import (Expression, MakeVectorVariable, Variables)
from pydrake.systems.primitives import (MatrixGain, Multiplexer, PassThrough)

from ..ports import eval_outputs, fix_inputs, input_ports, input_size, output_ports


class PythonFallbackWarning(UserWarning):
    """A block :func:`compiled` could not compile runs as its Python self."""


#: The name of the subsystem holding a compiled block's state in its wrapper
#: (:func:`gree_drake.diagram.compile.compiled`): where :func:`agrees` sets it.
WRAP_DYNAMICS = "dynamics"


def ports_of(system, kind):
    """``system``'s input (``kind='in'``) or output ports, in port order.

    Parameters
    ----------
    system : System
    kind : {'in', 'out'}
        Its input or its output ports.
    """
    return input_ports(system) if kind == "in" else output_ports(system)


def as_expression(e):
    """An Expression from an Expression or a number.

    Parameters
    ----------
    e : Expression or float
    """
    return e if isinstance(e, Expression) else Expression(e)


#: Inputs that read as zero when left unconnected, as in the plain diagram
#: (``noise_input=True``'s sensor noise); every other input must be wired.
OPTIONAL_INPUTS = ("sensor_noise",)


def input_feeds(b, ins):
    """Export an identity gain per input port of ``ins`` under its name;
    returns their outputs, to fan each input out inside the wrapper. (Not a
    ``PassThrough``, which reads an unconnected input as zero: an identity
    gain left unconnected raises on first use, naming ``in_<port>``.)

    Parameters
    ----------
    b : DiagramBuilder
        The wrapper's builder.
    ins : list of InputPort
        The wrapped system's inputs.
    """
    feeds = []
    for p in ins:
        feed = (PassThrough(p.size()) if p.get_name() in OPTIONAL_INPUTS
                else MatrixGain(np.eye(p.size())))
        pt = b.AddNamedSystem(f"in_{p.get_name()}", feed)
        b.ExportInput(pt.get_input_port(), p.get_name())
        feeds.append(pt.get_output_port())
    return feeds


def mux_into(b, name, sources, sink):
    """Stack output ports ``sources`` into input port ``sink``.

    Parameters
    ----------
    b : DiagramBuilder
        The builder.
    name : str
        The multiplexer's name.
    sources : list of OutputPort
    sink : InputPort
    """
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
        for p in ports_of(sym, "in"):
            u = MakeVectorVariable(p.size(), p.get_name())
            p.FixValue(ctx, u)
            us.append(u)
        f = sym.EvalTimeDerivatives(ctx).CopyToVector() if n else np.zeros(0, dtype=object)
        gs = [np.asarray(p.Eval(ctx), dtype=object) for p in ports_of(sym, "out")]
    except (RuntimeError, TypeError) as e:
        raise ValueError(f"no symbolic form: {e}") from None
    return x, us, f, gs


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
        elif n and other.HasSubsystemNamed(WRAP_DYNAMICS):
            # a symbolic wrap: the block's state is its dynamics subsystem's
            dyn = other.GetSubsystemByName(WRAP_DYNAMICS)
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
        if not outputs_agree(system, ca, other, cb, pairs, rtol):
            return False
    return True


def outputs_agree(system, ca, other, cb, pairs, rtol: float) -> bool:
    """Whether ``other`` (in ``cb``) gives every output of ``system`` (in
    ``ca``) by name, and each ``(reference, got)`` of ``pairs`` as well, within
    ``rtol`` relative to the reference's largest magnitude (plus 1).

    Parameters
    ----------
    system, other : System
        The reference and the system checked, with the same output names.
    ca, cb : Context
        Their contexts, at the same state and inputs.
    pairs : list of (array_like, array_like)
        Further ``(reference, got)`` values (derivatives, next states).
    rtol : float
        Relative tolerance.
    """
    pairs = list(pairs) + [(p.Eval(ca), other.GetOutputPort(p.get_name()).Eval(cb))
                           for p in (system.get_output_port(j)
                                     for j in range(system.num_output_ports()))]
    for ref, got in pairs:
        got, ref = np.asarray(got, float), np.asarray(ref, float)
        tol = rtol * (1.0 + np.max(np.abs(ref), initial=0.0))
        if got.shape != ref.shape or not np.all(np.abs(got - ref) <= tol):
            return False
    return True


def affine_in(exprs, x):
    """``(D, y0)`` if ``exprs`` are affine in ``x`` and of nothing else, else None.

    Parameters
    ----------
    exprs : list of Expression
    x : list of Variable
        The variables.
    """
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
