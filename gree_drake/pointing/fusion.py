"""Fused readouts of the boresight elevation: steady-state Kalman filters
(Drake's ``DiscreteTimeSteadyStateKalmanFilter``) on the truth's own model
(:mod:`gree_drake.pointing.truth`), blending the GREE with the gimbal encoder and, as an option,
a rate gyro on the reflector.

The filter's model is the plant's with the gimbal's motion a white
acceleration of ``gimbal_accel`` rad/s^2 a sample, and with the states it
cannot tell apart merged: the GREE's drift into the mean deflection (both a
slow offset of the GREE's reading), and without the encoder the mean
deflection into the gimbal (only their sum, the boresight, is seen). Its
output is the filtered estimate ``C_b x[n|n]`` of the boresight elevation,
with the steady-state error variance ``C_b P_f C_b'`` (:attr:`FusedReadout.sigma`).

Readouts (:data:`READOUTS`): ``encoder`` alone (behind the pointing model),
``gree`` alone (its own readout), and the filters ``gree_encoder``,
``gree_gyro`` and ``all``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import DiscreteAlgebraicRiccatiEquation
from pydrake.systems.estimators import DiscreteTimeSteadyStateKalmanFilter
from pydrake.systems.primitives import IsDetectable, LinearSystem

from ..statespace import StateSpace
from ..validation import check_option, check_value
from .truth import PLANT_OUTPUTS, Plant

#: Every readout, and the sensors each reads.
READOUTS = {
    "encoder": ("encoder",),
    "gree": ("gree",),
    "gree_encoder": ("gree", "encoder"),
    "gree_gyro": ("gree", "gyro"),
    "all": ("gree", "encoder", "gyro"),
}
#: The filters' model of the gimbal's motion, rad/s^2 rms a sample.
DEFAULT_GIMBAL_ACCEL = 1e-4
#: Gust components slower than this (periods over 5 minutes) are left out of
#: the filters' model, their slow deflection taken up by the mean deflection's
#: random walk: kept, their eigenvalues within 1e-5 of one make the model
#: fail Drake's detectability test.
FILTER_SLOWEST_HZ = 3e-3


@dataclass(frozen=True, eq=False, repr=False)
class FusedReadout(StateSpace):
    """A steady-state Kalman filter's realization, a sampled
    :class:`~gree_drake.statespace.StateSpace`: ``xh[k+1] = A xh + B y``,
    ``eps_hat = C xh + D y`` every ``dt`` s, its inputs ``y`` the sensors of
    :attr:`sensors` (rad), its output the boresight estimate (named
    :attr:`name`, rad); ``to_linear_system()`` is Drake's.

    Attributes
    ----------
    A, B, C, D, dt, states, inputs, outputs
        The model, as :class:`~gree_drake.statespace.StateSpace`'s.
    name : str
        The readout.
    sensors : tuple of str
        Its inputs, in order.
    sigma : float
        The steady-state rms error of the estimate, rad (its own covariance).
    gimbal_index : int
        The model's gimbal-angle state (then its rate).
    plant_states : tuple of int
        The plant's states the model keeps, in order (before the gimbal's).
    mean_on_gimbal : bool
        The mean deflection rides on the gimbal state (no encoder).
    """

    name: str = ""
    sensors: tuple = ()
    sigma: float = 0.0
    gimbal_index: int = 0
    plant_states: tuple = ()
    mean_on_gimbal: bool = False

    def initial_state(self, plant_x0, g0: float, rate: float = 0.0,
                      mean: float = 0.0) -> np.ndarray:
        """The filter started from the prior mean: the plant's expected
        initial state ``plant_x0`` (its kept states) on a track at ``g0`` rad
        moving at ``rate`` rad/s, with the mean deflection ``mean`` (rad)."""
        x = np.zeros(self.nstates)
        x[:self.gimbal_index] = np.asarray(plant_x0)[list(self.plant_states)]
        x[self.gimbal_index] = g0 + (mean if self.mean_on_gimbal else 0.0)
        x[self.gimbal_index + 1] = rate
        return x


def _slow_gusts(p: Plant):
    """``(states, wander)``: the plant's gust states slower than
    :data:`FILTER_SLOWEST_HZ` and the variance a sample their quasi-static
    deflection adds (``k^2 g h`` a component, ``k`` the structure's static
    rotation per m/s of gust, ``g`` the component's intensity)."""
    d = p.disturbance
    gust = d.gust()
    k = (d.mode_scale * d.static_deflection * 2 * d.wind_mps / d.reference_wind_mps ** 2
         * sum(m.share for m in d.modes))
    pmin = 2 * math.pi * FILTER_SLOWEST_HZ
    states, wander, i0 = [], 0.0, p.blocks["structure"].start
    width = {"lowpass": 1, "bandpass": 2, "lowpass3": 3, "bandpass3": 3}
    for kind, pole, g, i in gust.components():
        if pole < pmin:
            states += [i0 + i + j for j in range(width[kind])]
            wander += k * k * g * p.dt
    return states, wander


def _kept(p: Plant, sensors, slow) -> list:
    keep = ["structure", "gree"]
    if "encoder" in sensors:
        keep.append("mean")
    if "gyro" in sensors:
        keep += ["walk", "bias"]
    return [i for k in keep for i in range(p.A.shape[0])[p.blocks[k]] if i not in slow]


def filter_model(p: Plant, sensors, gimbal_accel: float = DEFAULT_GIMBAL_ACCEL):
    """``(A, G, C, Dv, cb, ig)``: the filter's model, ``x[k+1] = A x + G w``,
    ``y = C x + Dv v`` (``w``, ``v`` unit white), the boresight row ``cb`` and
    the gimbal-angle state ``ig`` (then its rate).

    Parameters
    ----------
    p : Plant
        The truth's model.
    sensors : tuple of str
        The sensors read, of ``gree``, ``encoder``, ``gyro``.
    gimbal_accel : float
        The gimbal's white acceleration, rad/s^2 a sample.
    """
    slow, wander = _slow_gusts(p)
    keep = _kept(p, sensors, slow)
    n0 = len(keep)
    h, nu = p.dt, p.n_noise
    A = np.zeros((n0 + 2, n0 + 2))
    A[:n0, :n0] = p.A[np.ix_(keep, keep)]
    ig = n0
    mean = p.blocks["mean"].start
    # the plant's gimbal inputs g, g', g'' become states g, g' and the white w
    Bg = p.B[keep, nu:nu + 3]
    A[:n0, ig] += Bg[:, 0]
    A[:n0, ig + 1] += Bg[:, 1]
    if "encoder" not in sensors:          # the mean deflection rides on the gimbal
        A[:n0, ig] += p.A[keep, mean]
    A[ig, ig], A[ig, ig + 1], A[ig + 1, ig + 1] = 1.0, h, 1.0
    G = np.zeros((n0 + 2, nu + 2))
    G[:n0, :nu] = p.B[keep, :nu]
    G[:n0, nu] = Bg[:, 2] * gimbal_accel
    G[ig, nu], G[ig + 1, nu] = 0.5 * h * gimbal_accel, gimbal_accel
    # the slow gusts' deflection: on the mean deflection, or with no encoder on
    # the gimbal (the GREE reads it through its elevation input)
    # the GREE's drift reads as a slow offset (its response to a bias and to a
    # tilt agree at DC): it drives the mean deflection, or the gimbal
    drift = p.B[p.blocks["drift"].start, :nu]
    if "encoder" in sensors:
        G[keep.index(mean), nu + 1] = math.sqrt(wander)
        G[keep.index(mean), :nu] += drift
    else:                                 # the mean deflection's own wander too
        G[ig, nu + 1] = math.sqrt(wander)
        G[ig, :nu] += p.B[mean, :nu] + drift
    rows = [PLANT_OUTPUTS.index(s) for s in sensors]
    C = np.zeros((len(rows), n0 + 2))
    C[:, :n0] = p.C[np.ix_(rows, keep)]
    C[:, ig] = p.D[rows, nu]
    C[:, ig + 1] = p.D[rows, nu + 1]
    cb = np.zeros(n0 + 2)
    cb[:n0], cb[ig] = p.C[PLANT_OUTPUTS.index("boresight"), keep], 1.0
    if "encoder" not in sensors:
        C[:, ig] += p.C[rows, mean]
        cb[ig] += p.C[PLANT_OUTPUTS.index("boresight"), mean]
    Dv = p.D[rows, :nu]
    return A, G, C, Dv, cb, ig


def _detectable(A, C) -> bool:
    """Drake's own detectability test of ``(A, C)`` (discrete time), the one
    its Riccati solver demands."""
    n, m = A.shape[0], C.shape[0]
    return IsDetectable(LinearSystem(A, np.zeros((n, 1)), C, np.zeros((m, 1)), 1.0))


def _riccati(A, C, W, V):
    """``(L, P)`` from Drake, or ``None`` where Drake's solver would abort the
    process: the covariances are checked positive definite here first, and the
    pairs its solver checks, ``(A, C)`` and ``(A', W^(1/2)')``, detectable by
    Drake's own test."""
    for label, Q in (("process", W), ("measurement", V)):
        try:
            np.linalg.cholesky(Q)
        except np.linalg.LinAlgError:
            raise ValueError(f"fused readout: the {label} noise covariance is not positive "
                             "definite (a sensor without noise?)") from None
    if not (_detectable(A, C) and _detectable(A.T, np.linalg.cholesky(W).T)):
        return None
    return (DiscreteTimeSteadyStateKalmanFilter(A, C, W, V),
            DiscreteAlgebraicRiccatiEquation(A.T, C.T, W, V))


def _radius(A, L, C) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A - L @ C))))


#: A filter's spectral radius up to which it is taken as stable: a state no
#: noise drives (the mean deflection in calm air without drift) is held, not
#: corrected, and its mode sits on the unit circle.
MARGINAL = 1.0 + 1e-9


def _doubling(A, C, W, V, iters: int = 60):
    """The filter's stabilizing Riccati solution by the structure-preserving
    doubling algorithm (quadratic convergence), ``(L, P)``."""
    Ak, Gk, Hk = A.T.copy(), C.T @ np.linalg.solve(V, C), W.copy()
    eye = np.eye(A.shape[0])
    for _ in range(iters):
        Wi = np.linalg.inv(eye + Gk @ Hk)
        A1 = Ak @ Wi @ Ak
        G1 = Gk + Ak @ Wi @ Gk @ Ak.T
        H1 = Hk + Ak.T @ Hk @ Wi @ Ak
        done = np.linalg.norm(H1 - Hk) <= 1e-13 * np.linalg.norm(H1)
        Ak, Gk, Hk = A1, 0.5 * (G1 + G1.T), 0.5 * (H1 + H1.T)
        if done:
            break
    P = Hk
    return A @ P @ C.T @ np.linalg.inv(C @ P @ C.T + V), P


def _steady_state(A, G, C, Dv):
    """``(L, P)``: Drake's steady-state gain and the predicted covariance.

    ``W`` gets a relative 1e-12 on its diagonal (and 1e-30 where it has none)
    so that it is positive definite to rounding. The states span m/s to
    micro-radians, and on some models Drake's solver returns a gain whose
    filter is not stable (at 15 m/s for the GREE and gyro, for one), and on
    a model its detectability test refuses it aborts the process: in both
    cases the stabilizing solution is found by doubling (:func:`_doubling`),
    and the filter is refused if it is still not stable."""
    W, V = G @ G.T, Dv @ Dv.T
    W = 0.5 * (W + W.T) + np.diag(1e-12 * np.diag(W) + 1e-30)
    V = 0.5 * (V + V.T)
    drake = _riccati(A, C, W, V)
    if drake is not None and _radius(A, drake[0], C) <= MARGINAL:
        return drake
    L, P = _doubling(A, C, W, V)
    rho = _radius(A, L, C)
    if rho > MARGINAL:
        raise ValueError(f"fused readout: the steady-state filter is not stable (spectral "
                         f"radius {rho:.9f}); its model is too badly conditioned")
    return L, P


def fused_readout(p: Plant, name: str, gimbal_accel: float = DEFAULT_GIMBAL_ACCEL) -> FusedReadout:
    """The Kalman filter of readout ``name`` (one of the filters of
    :data:`READOUTS`) on plant ``p``.

    Parameters
    ----------
    p : Plant
        The truth's model.
    name : str
        ``gree_encoder``, ``gree_gyro`` or ``all``.
    gimbal_accel : float
        The gimbal's white acceleration, rad/s^2 a sample.
    """
    check_option("readout", name, [k for k, v in READOUTS.items() if len(v) > 1])
    check_value("gimbal_accel", gimbal_accel, "positive")
    sensors = READOUTS[name]
    A, G, C, Dv, cb, ig = filter_model(p, sensors, gimbal_accel)
    keep = _kept(p, sensors, _slow_gusts(p)[0])
    L, P = _steady_state(A, G, C, Dv)
    V = Dv @ Dv.T
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + V)              # filtered gain
    Pf = P - M @ C @ P
    eye = np.eye(A.shape[0])
    return FusedReadout(A=A - L @ C, B=L, C=(cb @ (eye - M @ C))[None, :],
                        D=(cb @ M)[None, :], dt=p.dt, inputs=sensors, outputs=(name,),
                        name=name, sensors=sensors, sigma=math.sqrt(max(cb @ Pf @ cb, 0.0)),
                        gimbal_index=ig, plant_states=tuple(keep),
                        mean_on_gimbal="encoder" not in sensors)
