"""The truth a readout is scored against, as one discrete linear system at
the GREE's sample period: the structure under wind (:mod:`.structure`,
discretized exactly, its noise by the Lyapunov equation), the GREE as built
(its linearized sampled loop), the GREE's drift, the gyro's random walk
and bias (:mod:`.sensors`), and two constants over a track the filters do
not model: the encoder's pointing-model residual and the gyro's constant
rate bias (zero unless given).

Inputs: ``NOISES`` unit Gaussian samples, then the pointing-model gimbal
``g = q + S0 cos(q)`` and its two derivatives (from the axis). Outputs
:data:`PLANT_OUTPUTS`. The fused readouts are designed on this same model
(:mod:`.fusion`), with the gimbal's motion modelled as a white acceleration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..holds import zoh
from ..statespace import StateSpace, lyapunov
from ..analysis.sampled_loop import LOOP_INPUTS
from .sensors import EncoderParams, GreeNoise, GyroParams
from .structure import AntennaDisturbance, structure_model

#: Unit noise inputs after the structure's own: the GREE's white noise, drift
#: and its own encoder's quantization (as the gimbal encoder's), the mean wind's
#: wander, the encoder, the gyro's angle random walk,
#: bias and output noise.
NOISES = ("gree_white", "gree_drift", "gree_encoder", "mean_wander", "encoder", "gyro_arw",
          "gyro_bias", "gyro_angle")
#: Outputs: the true boresight, the three sensors, the GREE's base vibration
#: (report axes x down, y horizontal) and the flexure (boresight less gimbal).
PLANT_OUTPUTS = ("boresight", "gree", "encoder", "gyro", "vib_x", "vib_y", "flexure")
#: The mean wind's wander: its static deflection drifts by this fraction of
#: itself in 10 minutes (rms; an assumption).
MEAN_WANDER_PER_10_MIN = 0.05


@dataclass(frozen=True, eq=False, repr=False)
class Plant(StateSpace):
    """``x[k+1] = A x + B u``, ``y = C x + D u`` every ``dt`` s: a sampled
    :class:`~gree_drake.statespace.StateSpace`. Inputs: the structure's unit
    noises (``structure_noise[k]``), :data:`NOISES`, then the gimbal ``g``,
    ``g_rate``, ``g_acceleration``; outputs :data:`PLANT_OUTPUTS`; states
    the blocks' (``structure[k]``, ``mean``, ``gree[k]``, ``drift``,
    ``walk``, ``bias``, ``residual``, ``gyro_constant``).

    Attributes
    ----------
    A, B, C, D, dt, states, inputs, outputs
        The model, as :class:`~gree_drake.statespace.StateSpace`'s.
    n_noise : int
        Noise inputs (first).
    blocks : dict
        ``{name: slice}`` of the state blocks.
    disturbance : AntennaDisturbance
        The structure and wind.
    structure_cov : ndarray
        The structure's stationary covariance (its state block).
    constants : dict
        ``{block: rms}`` of the states constant over a run, drawn at its
        start (``residual``, rad; ``gyro_constant``, rad/s).
    """

    n_noise: int = 0
    blocks: dict = None
    disturbance: AntennaDisturbance = None
    structure_cov: np.ndarray = None
    constants: dict = field(default_factory=dict)

    def initial_state(self, rng: np.random.Generator | None = None) -> np.ndarray:
        """The mean wind's static deflection and, given ``rng``, the structure
        drawn from its stationary distribution (a run that starts in wind);
        else at rest."""
        x = np.zeros(self.A.shape[0])
        x[self.blocks["mean"]] = self.disturbance.mean_flexure()
        if rng is not None:
            L = sqrt_psd(self.structure_cov)
            x[self.blocks["structure"]] = L @ rng.standard_normal(L.shape[1])
            for k in ("residual", "gyro_constant"):       # drawn after the structure
                x[self.blocks[k]] = self.constants.get(k, 0.0) * rng.standard_normal()
        return x


def sqrt_psd(Q):
    """``L`` with ``L L' = Q`` for a symmetric positive semi-definite ``Q``
    (by its eigenvectors; rounding's negative eigenvalues taken as zero).

    Parameters
    ----------
    Q : ndarray
        The covariance.
    """
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


def discrete_structure(d: AntennaDisturbance, h: float):
    """``(Phi, L, model, P)``: the structure sampled every ``h`` s, its state
    noise ``L xi`` (``xi`` unit Gaussian) with the covariance
    ``Q = P - Phi P Phi'`` of the stationary process (``P`` its Lyapunov
    solution), exact for the sampled continuous model.

    Parameters
    ----------
    d : AntennaDisturbance
        Structure and wind.
    h : float
        The sample period, s.
    """
    m = structure_model(d)
    Phi, _ = zoh(m.A, np.zeros((m.A.shape[0], 1)), h)
    P = lyapunov(m.A, m.B @ m.B.T)
    return Phi, sqrt_psd(P - Phi @ P @ Phi.T), m, P


def plant(d: AntennaDisturbance, loop, gyro: GyroParams | None = None,
          encoder: EncoderParams | None = None, noise: GreeNoise | None = None) -> Plant:
    """The truth for ``d`` with the GREE's ``loop`` (:func:`.sensors.gree_loop`).

    Parameters
    ----------
    d : AntennaDisturbance
        Structure and wind.
    loop : SampledLoop
        The GREE as built, linearized.
    gyro, encoder : GyroParams, EncoderParams, optional
        The other sensors (defaults: their datasheet classes).
    noise : GreeNoise, optional
        The GREE's noise and drift (default the report's).
    """
    gyro, encoder = gyro or GyroParams(), encoder or EncoderParams()
    noise = noise or GreeNoise.report()
    h = loop.dt
    Phi, Ls, m, P0 = discrete_structure(d, h)
    ns, nl = Phi.shape[0], loop.A.shape[0]
    names = ("structure", "mean", "gree", "drift", "walk", "bias", "residual", "gyro_constant")
    sizes = (ns, 1, nl, 1, 1, 1, 1, 1)
    edges = np.cumsum((0,) + sizes)
    blk = {k: slice(int(edges[i]), int(edges[i + 1])) for i, k in enumerate(names)}
    n, nn = int(edges[-1]), Ls.shape[1] + len(NOISES)
    A, B = np.zeros((n, n)), np.zeros((n, nn + 3))
    C, D = np.zeros((len(PLANT_OUTPUTS), n)), np.zeros((len(PLANT_OUTPUTS), nn + 3))
    noise_col = {k: Ls.shape[1] + i for i, k in enumerate(NOISES)}
    S, M, Gr = blk["structure"], blk["mean"].start, blk["gree"]
    A[S, S], B[S, :Ls.shape[1]] = Phi, Ls
    A[M, M] = 1.0
    B[M, noise_col["mean_wander"]] = (MEAN_WANDER_PER_10_MIN * d.load_ratio
                                      * d.static_deflection * math.sqrt(h / 600.0))
    # the GREE's inputs: eps = g + the rotation at its mounting (the flexure
    # where every mode's sensor_ratio is 1), its rates, the horizontal acceleration
    flex, sens = np.zeros(n), np.zeros(n)
    flex[S], flex[M] = m.output_row("flexure"), 1.0
    sens[S], sens[M] = m.output_row("sensor_rotation"), _mean_sensor_ratio(d)
    E = {k: loop.B[:, LOOP_INPUTS.index(k)] for k in LOOP_INPUTS}
    ug = nn                                        # the gimbal's columns g, g', g''
    A[Gr, Gr] = loop.A
    A[Gr] += np.outer(E["eps"], sens)
    A[Gr, S] += np.outer(E["eps_dot"], m.output_row("sensor_rotation_rate"))
    A[Gr, S] += np.outer(E["eps_ddot"], m.output_row("sensor_rotation_acceleration"))
    A[Gr, S] += np.outer(E["vib_y"], m.output_row("acceleration"))
    A[Gr, blk["drift"]] = E["sensor_noise"][:, None]
    for j, k in enumerate(("eps", "eps_dot", "eps_ddot")):
        B[Gr, ug + j] = E[k]
    B[Gr, noise_col["gree_white"]] = E["sensor_noise"] * noise.density / math.sqrt(2 * h)
    A[blk["drift"], blk["drift"]] = 1.0
    B[blk["drift"], noise_col["gree_drift"]] = noise.drift_q * math.sqrt(h)
    a = math.exp(-h / gyro.bias_time_s)
    W, Bi = blk["walk"].start, blk["bias"].start
    A[W, W], A[W, Bi], A[Bi, Bi] = 1.0, h, a
    R, Gc = blk["residual"].start, blk["gyro_constant"].start
    A[R, R], A[Gc, Gc], A[W, Gc] = 1.0, 1.0, h
    B[W, noise_col["gyro_arw"]] = gyro.arw * math.sqrt(h)
    B[Bi, noise_col["gyro_bias"]] = gyro.bias_instability * math.sqrt(1 - a * a)
    # outputs
    fr = loop.readout_feedthrough[0]
    y = {k: i for i, k in enumerate(PLANT_OUTPUTS)}
    C[y["boresight"]], D[y["boresight"], ug] = flex, 1.0
    C[y["gree"], Gr] = loop.readout[0]
    C[y["gree"]] += fr[LOOP_INPUTS.index("eps")] * sens
    C[y["gree"], S] += fr[LOOP_INPUTS.index("eps_dot")] * m.output_row("sensor_rotation_rate")
    C[y["gree"], S] += (fr[LOOP_INPUTS.index("eps_ddot")]
                        * m.output_row("sensor_rotation_acceleration"))
    D[y["gree"], ug:ug + 3] = fr[:3]
    D[y["gree"], noise_col["gree_encoder"]] = encoder.noise
    D[y["encoder"], ug], D[y["encoder"], noise_col["encoder"]] = 1.0, encoder.noise
    C[y["encoder"], R] = 1.0
    C[y["gyro"]], C[y["gyro"], W] = sens, 1.0
    D[y["gyro"], ug], D[y["gyro"], noise_col["gyro_angle"]] = 1.0, gyro.angle_noise
    C[y["vib_y"], S] = m.output_row("acceleration")
    C[y["flexure"]] = flex
    states = sum(((k,) if sizes[i] == 1 else tuple(f"{k}[{j}]" for j in range(sizes[i]))
                  for i, k in enumerate(names)), ())
    inputs = tuple(f"structure_noise[{k}]" for k in range(Ls.shape[1])) + NOISES + (
        "g", "g_rate", "g_acceleration")
    return Plant(A=A, B=B, C=C, D=D, dt=h, states=states, inputs=inputs,
                 outputs=PLANT_OUTPUTS, n_noise=nn, blocks=blk, disturbance=d,
                 structure_cov=P0, constants={"residual": encoder.model_residual,
                                              "gyro_constant": gyro.constant_bias})


def _mean_sensor_ratio(d: AntennaDisturbance) -> float:
    """What the sensors see of the mean wind's static deflection, as a
    fraction of it (1 where no share is given)."""
    total = sum(m.share for m in d.modes)
    return sum(m.share * m.sensor_ratio for m in d.modes) / total if total > 0 else 1.0


def gree_at_rest(p: Plant, eps: float) -> np.ndarray:
    """The GREE loop's state at rest reading ``eps`` (its fixed point under
    a constant elevation).

    Parameters
    ----------
    p : Plant
        The truth.
    eps : float
        The elevation it reads, rad.
    """
    blk = p.blocks["gree"]
    F = p.A[blk, blk]
    ug = p.n_noise
    e = p.B[blk, ug]
    return np.linalg.solve(np.eye(F.shape[0]) - F, e * eps)


__all__ = ["NOISES", "PLANT_OUTPUTS", "Plant", "plant", "discrete_structure",
           "sqrt_psd", "gree_at_rest"]
