"""Exact discretizations of ``x' = A x + B u``: a zero-order hold (Drake's
``DiscreteTimeApproximation``) and a first-order hold; and the balancing of
a state matrix whose states span many orders (:func:`balance`)."""
from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem


def zoh(A, B, h: float):
    """``(Phi, Gamma)`` of ``x' = A x + B u`` with ``u`` held over ``h``
    (Drake's ``DiscreteTimeApproximation``): the package's one zero-order
    hold. Measured against the balanced matrix exponential, in balanced
    coordinates (``tests/test_holds.py``): within 2e-9 on the LQG's
    five-state plant at 1-5 kHz and 1e-12 on the antenna's structure;
    1.5e-4 off on the stiff default loop at 2 kHz (poles to 7e4 rad/s, its
    states over ten orders), which nothing discretizes.

    Parameters
    ----------
    A, B : ndarray
        The continuous system.
    h : float
        The sample period, s.
    """
    sys = DiscreteTimeApproximation(
        LinearSystem(A, B, np.zeros((0, A.shape[0])), np.zeros((0, B.shape[1]))), h)
    return np.array(sys.A()), np.array(sys.B())


def foh(A, B, h: float):
    """``(Phi, Gamma0, Gamma1)``: the exact map ``x(h) = Phi x(0) + Gamma0 u(0)
    + Gamma1 u(h)`` of ``x' = A x + B u`` with ``u`` linear over ``h`` (a
    first-order hold): :func:`zoh` of the system with ``u`` a state and its
    constant rate ``(u(h) - u(0)) / h`` the held input.

    Parameters
    ----------
    A, B : ndarray
        The continuous system.
    h : float
        The sample period, s.
    """
    n, m = A.shape[0], B.shape[1]
    Aw = np.block([[A, B], [np.zeros((m, n)), np.zeros((m, m))]])
    Bw = np.vstack([np.zeros((n, m)), np.eye(m)])
    Pw, Gw = zoh(Aw, Bw, h)
    Phi, Ga, Gb = Pw[:n, :n], Pw[:n, n:], Gw[:n] / h
    return Phi, Ga - Gb, Gb


def balance(A: np.ndarray, max_sweeps: int = 100):
    """Diagonal scaling ``d`` (powers of 2) with ``Ab = D^-1 A D`` balanced.

    Osborne's iteration as in LAPACK's ``gebal`` (Parlett and Reinsch,
    1969): each state is scaled until its row and column norms (off the
    diagonal) are within a factor of 2. Written here on numpy; returns
    ``(d, Ab)``.

    Parameters
    ----------
    A : ndarray
        Square state matrix.
    max_sweeps : int
        Iteration limit.
    """
    Ab = np.array(A, dtype=float)
    n = Ab.shape[0]
    d = np.ones(n)
    for _ in range(max_sweeps):
        done = True
        for i in range(n):
            c = np.linalg.norm(np.delete(Ab[:, i], i))
            r = np.linalg.norm(np.delete(Ab[i, :], i))
            if c == 0.0 or r == 0.0:
                continue
            f, total = 1.0, c + r
            while c < r / 2.0:
                c, r, f = c * 2.0, r / 2.0, f * 2.0
            while c >= r * 2.0:
                c, r, f = c / 2.0, r * 2.0, f / 2.0
            if c + r < 0.95 * total:
                done = False
                d[i] *= f
                Ab[:, i] *= f
                Ab[i, :] /= f
        if done:
            break
    return d, Ab
