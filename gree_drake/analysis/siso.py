"""One input where a linearization has a derivative-stacked one.

A linearization from the GREE's ``elevation`` input has three inputs,
``u = [eps, eps', eps'']``: the diagram takes the elevation's derivatives
as signals. Its response to the elevation is ``sum_k s^k G_k(s)``
(:meth:`~gree_drake.analysis.linear.LinearModel.frequency_response`); a
state-space model of one input ``eps`` has the same response when, with
``s (sI - A)^-1 = I + A (sI - A)^-1``,

    B = B0 + A B1 + A^2 B2,   D = D0 + C B1 + C A B2,

provided the terms that would grow with frequency vanish:
``C B2 + D1 = 0`` and ``D2 = 0`` (no output feels the acceleration
directly). :func:`siso` forms it; its ``to_control()``
(:meth:`gree_drake.statespace.StateSpace.to_control`) makes a python-control
``StateSpace`` with the signals named.
"""
from __future__ import annotations

import numpy as np


def siso(model, order: int = 3):
    """The one-input model of ``model``, whose ``order`` inputs are one
    signal and its derivatives ``[u, u', u'', ...]`` (the elevation's three).

    Parameters
    ----------
    model : LinearModel
        A linearization from a derivative-stacked input.
    order : int
        How many of its inputs are the signal and its derivatives.

    Returns
    -------
    LinearModel
        ``A`` and ``C`` as they are, one input; the same response to the
        signal at every frequency.
    """
    A, B, C, D = (np.asarray(m, float) for m in (model.A, model.B, model.C, model.D))
    if B.shape[1] != order:
        raise ValueError(f"model: has {B.shape[1]} inputs, not the {order} of a signal and "
                         "its derivatives")
    powers = [np.eye(A.shape[0])]
    for _ in range(order - 1):
        powers.append(A @ powers[-1])
    # s^k (sI-A)^-1 B_k = sum_j s^(k-1-j) A^j B_k + A^k (sI-A)^-1 B_k
    b = sum(powers[k] @ B[:, k] for k in range(order))
    d = D[:, 0] + sum(C @ powers[k - 1] @ B[:, k] for k in range(1, order))
    for q in range(1, order):              # the coefficient of s^q must vanish
        terms = [D[:, q]] + [C @ powers[k - 1 - q] @ B[:, k] for k in range(q + 1, order)]
        coef, size = sum(terms), sum(np.abs(t) for t in terms)
        if np.any(np.abs(coef) > 1e-9 * size + 1e-300 * (size == 0)):
            raise ValueError(
                f"model: an output feels the signal's derivative of order {q} directly "
                "(its one-input response would grow with frequency), so it has no "
                "proper state-space form")
    out = type(model)(A=A, B=b[:, None], C=C, D=d[:, None],       # a LinearModel
                      states=model.states, outputs=model.outputs,
                      input_port=model.input_port, output_port=model.output_port)
    _check_response(model, out, order)
    return out


#: Where :func:`siso` checks its model against the stacked one, Hz, and how
#: closely they must agree (relative).
CHECK_HZ, CHECK_RTOL = np.logspace(-2, 4, 25), 1e-6


def _check_response(stacked, one, order: int) -> None:
    """Refuse a one-input model whose response is not the stacked one's:
    ``B0 + A B1 + A^2 B2`` can be many orders larger than the response it
    carries (the physical sensor's pendulum under the acceleration), and
    the cancellation then loses it to rounding."""
    s = 2j * np.pi * CHECK_HZ
    for o in range(stacked.C.shape[0]):
        want = np.array([sum(stacked.transfer(si)[o, k] * si ** k for k in range(order))
                         for si in s])
        got = np.array([one.transfer(si)[o, 0] for si in s])
        err = np.abs(got - want) / np.maximum(np.abs(want), 1e-300)
        if np.any(err > CHECK_RTOL):
            k = int(np.argmax(err))
            raise ValueError(
                f"model: its one-input form loses the response to rounding ({err[k]:.2g} "
                f"relative at {CHECK_HZ[k]:.3g} Hz, output {o}): B0 + A B1 + A^2 B2 is "
                f"{np.abs(one.B).max():.3g} where the response is {np.abs(want[k]):.3g}; "
                "use the stacked model's frequency_response, which sums s^k G_k")
