"""The readout filter, defined once: a first-order low-pass ``w / (s + w)``,
``w = 2 pi readout_hz``, on what the GREE reports; appended to a continuous
loop (:func:`append_continuous`) or to a sampled one (:func:`append_sampled`,
its zero-order-hold form: the same filter with its input held over a sample).
"""
from __future__ import annotations

import math

import numpy as np

from ..statespace import StateSpace
from ..validation import POSITIVE, check_value


def readout_pole(readout_hz: float) -> float:
    """The filter's corner ``w = 2 pi readout_hz``, rad/s (``readout_hz`` > 0).

    Parameters
    ----------
    readout_hz : float
        The readout bandwidth, Hz.
    """
    return 2 * math.pi * check_value("readout_hz", readout_hz, POSITIVE)


def readout_filter(readout_hz: float, signal: str = "readout") -> StateSpace:
    """The filter ``w / (s + w)`` as a model from ``signal`` to itself
    filtered (one state, ``readout_filter``).

    Parameters
    ----------
    readout_hz : float
        The readout bandwidth, Hz.
    signal : str
        The name of what it filters (its input and output).
    """
    w = readout_pole(readout_hz)
    return StateSpace([[-w]], [[w]], [[1.0]], [[0.0]], states=("readout_filter",),
                      inputs=(signal,), outputs=(signal,))


def append_continuous(A, B, C, D, readout_hz: float):
    """``(A, B, C, D)`` of a one-output path followed by the filter
    (:meth:`~gree_drake.statespace.StateSpace.series` with
    :func:`readout_filter`); its output the filtered one (state last).

    Parameters
    ----------
    A, B, C, D : ndarray
        The path (one output).
    readout_hz : float
        The readout bandwidth, Hz.
    """
    path = StateSpace(A, B, C, D)
    both = path.series(readout_filter(readout_hz, path.outputs[0]))
    return both.A, both.B, both.C, both.D


def append_sampled(F, E, readout, readout_hz: float, period: float):
    """``(F, E, C)`` of a sampled loop ``x+ = F x + E u`` whose readout row is
    ``readout``, followed by the filter in its zero-order-hold form
    ``z+ = a z + (1 - a) readout x``, ``a = exp(-w period)``; ``C`` reads the
    filtered readout (state last).

    Parameters
    ----------
    F, E : ndarray
        The sampled loop.
    readout : ndarray
        Its readout row (1 x n).
    readout_hz : float
        The readout bandwidth, Hz.
    period : float
        The sample period, s.
    """
    a = math.exp(-readout_pole(readout_hz) * period)
    n = F.shape[0]
    Ff = np.zeros((n + 1, n + 1))
    Ff[:n, :n] = F
    Ff[n, :n] = (1 - a) * np.asarray(readout).reshape(-1)
    Ff[n, n] = a
    C = np.zeros((1, n + 1))
    C[0, n] = 1.0
    return Ff, np.vstack([E, np.zeros((1, E.shape[1]))]), C
