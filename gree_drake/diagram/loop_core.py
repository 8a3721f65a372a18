"""A continuous-state diagram as the few C++ systems a flat simulation wires
directly: one ``SymbolicVectorSystem`` for its derivatives and nonlinear
outputs, one dense gain for its affine outputs (:func:`loop_core`)."""
from __future__ import annotations


import numpy as np
from pydrake.systems.primitives import (AffineSystem, SymbolicVectorSystem)

from ..ports import fix_inputs
from .symbolic import affine_in, as_expression, ports_of, symbolic_form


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
    names = [p.get_name() for p in ports_of(diagram, "out")]
    u_all = np.concatenate(us) if us else np.zeros(0, dtype=object)
    xu = np.concatenate([x, u_all])
    lin_D, lin_y0, core_y, rows = [], [], [as_expression(v) for v in x], {}
    for name in outputs:
        g = [as_expression(e) for e in gs[names.index(name)]]
        a = affine_in(g, xu)
        if a is None:
            rows[name] = ("core", slice(len(core_y), len(core_y) + len(g)))
            core_y += g
        else:
            lo = sum(len(r) for r in lin_y0)
            rows[name] = ("affine", slice(lo, lo + len(g)))
            lin_D.append(a[0])
            lin_y0.append(a[1])
    core = SymbolicVectorSystem(state=x, input=u_all, dynamics=[as_expression(e) for e in f],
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
