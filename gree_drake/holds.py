"""Exact discretizations of ``x' = A x + B u``: a zero-order hold (Drake's
``DiscreteTimeApproximation``) and a first-order hold."""
from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem


def zoh(A, B, h: float):
    """``(Phi, Gamma)`` of ``x' = A x + B u`` with ``u`` held over ``h``
    (Drake's ``DiscreteTimeApproximation``).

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
