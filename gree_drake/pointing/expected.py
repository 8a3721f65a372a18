"""Each readout's expected error over a run, computed, not simulated: the
truth (:mod:`gree_drake.pointing.truth`), the track and the filters as one
linear system driven by unit white noise, its mean and covariance carried
from the start of :func:`~gree_drake.pointing.scoring.score` to the end of
the run.

The readout error is ``e_k = c z_k + d w_k``, ``z`` the stacked state (the
truth's, the track's ``g, g'`` and each filter's) with
``z[k+1] = Abar z_k + Bbar w_k``. Its mean ``m_k`` and covariance ``P_k``
follow exactly from the start the simulation uses (the structure and the
constants over a run drawn from their distributions, the GREE at rest, the
filters at their model's prior mean), so ``E[e_k^2] = (c m_k)^2 + c P_k c' + d d'``. The expected
mean square over the scored window is its average over ``k``:
:attr:`ExpectedScore.rms_mdeg` is its square root, the value the rms of
:func:`~gree_drake.pointing.scoring.score` scatters about from seed to seed
(the tests check it). ``m`` and ``P`` are carried in jumps of ``2^j`` samples
by repeated squaring, and sampled every ``grid_s`` of the window (they vary
slowly once the filters have settled; the tests check the grid).

No peak is computed: the strict criterion's 2 mdeg peak needs a simulated
realization (:func:`~gree_drake.pointing.scoring.score`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_value
from .fusion import READOUTS
from .truth import PLANT_OUTPUTS, Plant
from ..units import SIDEREAL_RATE
from .scoring import within_ka
from .readout_wiring import start_states


@dataclass(frozen=True)
class ExpectedScore:
    """One readout's expected error over the scored window (mdeg).

    Attributes
    ----------
    readout : str
    rms_mdeg : float
        The square root of the expected mean square.
    mean_mdeg : float
        The error's expected mean over the window.
    final_rms_mdeg : float
        The root of ``E[e^2]`` at the window's end (above :attr:`rms_mdeg`
        where a random walk the filter does not follow grows).
    """

    readout: str
    rms_mdeg: float
    mean_mdeg: float
    final_rms_mdeg: float

    def within(self, criterion: str) -> bool:
        """Within ``criterion``'s rms limit
        (:data:`~gree_drake.pointing.scoring.KA_CRITERIA`; the peak is not
        scored here).

        Parameters
        ----------
        criterion : {'strict', 'source'}
            Which criterion.
        """
        return within_ka(self.rms_mdeg, 0.0, criterion)


def closed_system(p: Plant, filters: dict, names):
    """``(Abar, Bbar, Ce, De, n)``: the truth ``p``, the track ``[g, g']`` and
    ``filters`` (``{name: FusedReadout}``) as ``z[k+1] = Abar z + Bbar w``,
    the readout errors ``Ce z + De w`` (one row per readout of ``names``),
    ``n`` the truth's states (then ``g, g'``, then the filters in ``names``
    order).

    Parameters
    ----------
    p : Plant
        The truth.
    filters : dict
        The fused readouts among ``names``.
    names : list of str
        The readouts, of :data:`~gree_drake.pointing.fusion.READOUTS`.
    """
    n, nn, h = p.A.shape[0], p.n_noise, p.dt
    sizes = [filters[k].nstates if k in filters else 0 for k in names]
    N = n + 2 + sum(sizes)
    A, B = np.zeros((N, N)), np.zeros((N, nn))
    Cy, Dy = np.zeros((len(PLANT_OUTPUTS), N)), p.D[:, :nn]
    Cy[:, :n], Cy[:, n], Cy[:, n + 1] = p.C, p.D[:, nn], p.D[:, nn + 1]
    A[:n, :n], A[:n, n], A[:n, n + 1], B[:n] = p.A, p.B[:, nn], p.B[:, nn + 1], p.B[:, :nn]
    A[n, n], A[n, n + 1], A[n + 1, n + 1] = 1.0, h, 1.0
    b = PLANT_OUTPUTS.index("boresight")
    Ce, De = np.zeros((len(names), N)), np.zeros((len(names), nn))
    i = n + 2
    for r, (name, size) in enumerate(zip(names, sizes)):
        rows = [PLANT_OUTPUTS.index(s) for s in READOUTS[name]]
        if size:
            f = filters[name]
            s = slice(i, i + size)
            A[s, s] = f.A
            A[s] += f.B @ Cy[rows]
            B[s] = f.B @ Dy[rows]
            Ce[r, s] = f.C[0]
            Ce[r] += f.D[0] @ Cy[rows]
            De[r] = f.D[0] @ Dy[rows]
            i += size
        else:
            Ce[r], De[r] = Cy[rows[0]], Dy[rows[0]]
        Ce[r] -= Cy[b]
        De[r] -= Dy[b]
    return A, B, Ce, De, n


def initial_moments(p: Plant, design: Plant, filters: dict, names, g0: float, rate: float):
    """``(m0, P0)``: the stacked state's mean and covariance at the start
    :func:`~gree_drake.pointing.readout_wiring.start` makes (the structure
    stationary, the GREE at rest on the boresight at ``g0``, the track at
    ``g0`` moving at ``rate``, each filter at ``design``'s prior mean).

    Parameters
    ----------
    p, design : Plant
        The truth and the filters' model.
    filters : dict
        ``{name: FusedReadout}``.
    names : list of str
        The readouts, in :func:`closed_system`'s order.
    g0, rate : float
        rad, rad/s.
    """
    x0, states = start_states(p, design, g0, rate,
                              {k: filters[k] for k in names if k in filters})
    parts = [x0, np.array([g0, rate])] + [states[k] for k in names if k in states]
    m0 = np.concatenate(parts)
    return m0, initial_covariance(p, m0.size)


class MomentPowers:
    """``Abar^(2^j)`` and the noise they gather, ``Q_j = sum_{i < 2^j}
    Abar^i Q Abar^i'``, built once; :meth:`advance` moves ``(m, P)`` on by
    any number of samples.

    Parameters
    ----------
    A : ndarray
        ``Abar``.
    Q : ndarray
        The noise a sample, ``Bbar Bbar'``.
    steps : int
        The most samples one :meth:`advance` moves by.
    """

    def __init__(self, A, Q, steps: int):
        self.A, self.Q = [A], [Q]
        while (1 << len(self.A)) <= steps:
            a, q = self.A[-1], self.Q[-1]
            self.Q.append(q + a @ q @ a.T)
            self.A.append(a @ a)

    def advance(self, m, P, steps: int):
        """``(m, P)`` moved on by ``steps`` samples.

        Parameters
        ----------
        m, P : ndarray
            The mean and covariance.
        steps : int
            Samples.
        """
        j = 0
        while steps:
            if steps & 1:
                a = self.A[j]
                m, P = a @ m, a @ P @ a.T + self.Q[j]
            steps, j = steps >> 1, j + 1
        return m, 0.5 * (P + P.T)


def expected_scores(p: Plant, design: Plant, filters: dict, names, duration: float,
                    settle: float, eps0: float | None = None, grid_s: float = 2.0) -> dict:
    """``{readout: ExpectedScore}``: each of ``names``' expected error over
    a sidereal track of ``duration`` s scored after ``settle`` s (the module
    docstring), the truth ``p``, the filters ``filters`` designed on
    ``design``.

    Parameters
    ----------
    p, design : Plant
        The truth and the filters' model.
    filters : dict
        ``{name: FusedReadout}`` for the fused readouts among ``names``.
    names : list of str
        Readouts of :data:`~gree_drake.pointing.fusion.READOUTS`.
    duration, settle : float
        s.
    eps0 : float, optional
        The track's start, rad (default ``p.disturbance.elevation``).
    grid_s : float
        The window is sampled this often, s.
    """
    check_value("duration", duration, "positive")
    check_value("settle", settle, "nonnegative")
    check_value("grid_s", grid_s, "positive")
    if settle >= duration:
        raise ValueError(f"settle: must be below duration {duration:g} s (got {settle:g})")
    missing = [k for k in names if len(READOUTS[k]) > 1 and k not in filters]
    if missing:
        raise ValueError(f"filters: no filter given for {', '.join(missing)}")
    eps0 = p.disturbance.elevation if eps0 is None else eps0
    slope, offset = p.disturbance.pointing_model(eps0)
    g0, rate = slope * eps0 + offset, slope * SIDEREAL_RATE
    A, B, Ce, De, _ = closed_system(p, filters, names)
    m0, P0 = initial_moments(p, design, filters, names, g0, rate)
    mean, ms, last = window_moments(A, B, Ce, De, m0, P0, p.dt, settle, duration, grid_s)
    to_mdeg = math.degrees(1.0) * 1e3
    return {name: ExpectedScore(name, float(math.sqrt(max(ms[i], 0.0)) * to_mdeg),
                                float(mean[i] * to_mdeg),
                                float(math.sqrt(max(last[i], 0.0)) * to_mdeg))
            for i, name in enumerate(names)}


def window_moments(A, B, C, D, m0, P0, h: float, settle: float, duration: float,
                   grid_s: float):
    """``(mean, mean_square, last)``: of ``e_k = C z_k + D w_k`` under
    ``z[k+1] = A z + B w`` from ``z_0 ~ (m0, P0)``, each row's expected value
    and expected square averaged over samples ``settle..duration`` s (sampled
    every ``grid_s``), and its expected square at the end.

    Parameters
    ----------
    A, B : ndarray
        The system.
    C, D : ndarray
        The outputs' rows.
    m0, P0 : ndarray
        The start's mean and covariance.
    h : float
        The sample period, s.
    settle, duration : float
        The window, s.
    grid_s : float
        s.
    """
    k0, kn = math.ceil(settle / h - 1e-9), int(math.floor(duration / h + 1e-9))
    every = max(1, int(round(grid_s / h)))
    ks = list(range(k0, kn + 1, every))
    if ks[-1] != kn:
        ks.append(kn)
    powers = MomentPowers(A, B @ B.T, kn)
    m, P = powers.advance(m0, P0, k0)
    direct = np.sum(D * D, axis=1)
    means, squares = [], []
    for k_prev, k in zip([k0] + ks[:-1], ks):
        m, P = powers.advance(m, P, k - k_prev)
        mu = C @ m
        means.append(mu)
        squares.append(mu * mu + np.einsum("ij,jk,ik->i", C, P, C) + direct)
    t = np.array(ks, float)
    return window_average(t, np.array(means)), window_average(t, np.array(squares)), squares[-1]


def initial_covariance(p: Plant, size: int, at: int = 0) -> np.ndarray:
    """The start's covariance of a stacked state of ``size`` holding the truth
    ``p`` from index ``at``: the structure stationary, the constants over a
    run at their rms, the rest known.

    Parameters
    ----------
    p : Plant
        The truth.
    size : int
        The stacked state's size.
    at : int
        The truth's first index in it.
    """
    P0 = np.zeros((size, size))
    S = p.blocks["structure"]
    P0[at + S.start:at + S.stop, at + S.start:at + S.stop] = p.structure_cov
    for k, rms in p.constants.items():
        i = at + p.blocks[k].start
        P0[i, i] = rms * rms
    return P0


def window_average(t, y):
    """The trapezoidal average of ``y`` (rows at ``t``) over ``t``'s span.

    Parameters
    ----------
    t : ndarray
        The sample points.
    y : ndarray
        Values, a row a point.
    """
    if len(t) == 1:
        return y[0]
    return np.trapezoid(y, t, axis=0) / (t[-1] - t[0])
