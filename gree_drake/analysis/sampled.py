"""The sampled LQG design on the full Fig. 7 plant, and the analysis of the sampled loop.

Design (:func:`design_lqg`), on Drake's tools: the plant of
:func:`gree_drake.analysis.plant.plant_model` (full model, physical sensor)
discretized by ``DiscreteTimeApproximation`` (zero-order hold) at the sample
rate, one sample of computation delay appended, then

- the Kalman predictor (``DiscreteTimeSteadyStateKalmanFilter``) on the
  plant augmented by a torque disturbance ``d`` (a random walk: friction the
  design model leaves out, gravity imbalance, anything slow) and the
  elevation ``eps, eps'`` (``eps''`` white), measuring the accelerometer
  voltage and the encoder angle ``beta = eps - theta1``;
- the regulator (``DiscreteTimeLinearQuadraticRegulator``) on the plant and
  the delay, cost ``sum theta1^2 + rho u^2``;
- feedforward of the estimated disturbances ``d`` and ``eps'`` (the back
  EMF of the relative speed) that cancels them in steady state.

Analysis (:func:`sampled_loop`): the discretized plant, every input and
output named, in closed loop with the controller as realized
(:mod:`gree_drake.controllers.lqg`); the sensor-noise-to-drive rms by the
discrete Lyapunov equation (Drake's ``RealDiscreteLyapunovEquation``), the
error rejection ``|theta1 / eps|``, and the margins of the loop broken at
the plant input (:func:`input_margins`, with the disk margin).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import DiscreteAlgebraicRiccatiEquation, RealDiscreteLyapunovEquation
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.controllers import DiscreteTimeLinearQuadraticRegulator
from pydrake.systems.estimators import DiscreteTimeSteadyStateKalmanFilter
from pydrake.systems.primitives import LinearSystem

from ..controllers.lqg import SampledLqg
from ..diagram.build import ModelOptions
from ..params import GreeParams, resolve_params
from ..validation import NONNEGATIVE, POSITIVE, check_value
from .linear import balance
from .loop import Margins, margins
from .plant import PlantModel, plant_model

#: The report's sensor noise as a one-sided tilt density, rad/sqrt(Hz):
#: 0.32 mdeg rms over 250 Hz (Section II; ``errors.sensor_noise``).
REPORT_NOISE_DENSITY = math.radians(0.32e-3) / math.sqrt(250.0)


@dataclass
class LqgWeights:
    """The design's knobs and noise models (SI).

    ``sample_hz``: the controller's rate. ``rho`` (rad^2/V^2): the regulator's
    cost of drive voltage against ``theta1``. ``torque_noise`` (N^2 m^2/s):
    the intensity of the torque disturbance's random walk, which sets how
    fast the estimator follows it (the integral action's bandwidth).
    ``elevation_accel_noise`` (rad^2/s^5): the intensity of the elevation's jerk.
    ``vibration_density`` (m/s^2/sqrt(Hz)): the base vibration as white
    process noise. ``noise_density`` (rad/sqrt(Hz)): the sensor's tilt noise.
    ``adc_noise_V``, ``encoder_noise_rad``: the measurement noise (rms per
    sample) of the accelerometer's converter and of the encoder (a 24-bit
    encoder's quantization, 2 pi / 2^24 / sqrt(12)).
    ``design_friction``: the bearing in the design model (``"none"``: the
    friction torque is the disturbance ``d``, so the design does not count
    on the Dahl model's small-motion spring, which vanishes when the bearing
    slides; ``"linear"``: the spring).
    """

    sample_hz: float = 2000.0
    rho: float = 1e-12
    torque_noise: float = 1e-6
    elevation_accel_noise: float = 1e4
    vibration_density: float = 1e-4
    noise_density: float = REPORT_NOISE_DENSITY
    adc_noise_V: float = 1e-4
    encoder_noise_rad: float = 2 * math.pi / 2 ** 24 / math.sqrt(12.0)
    design_friction: str = "none"

    def validate(self) -> None:
        for name in ("sample_hz", "rho", "adc_noise_V", "encoder_noise_rad"):
            check_value(name, getattr(self, name), POSITIVE)
        for name in ("torque_noise", "elevation_accel_noise", "vibration_density",
                     "noise_density"):
            check_value(name, getattr(self, name), NONNEGATIVE)
        if self.design_friction not in ("none", "linear"):
            raise ValueError(f"design_friction: unknown option {self.design_friction!r} "
                             "(one of none, linear)")


def zoh(A, B, h: float):
    """``(Phi, Gamma)`` of ``x' = A x + B u`` with ``u`` held over ``h``
    (Drake's ``DiscreteTimeApproximation``)."""
    sys = DiscreteTimeApproximation(
        LinearSystem(A, B, np.zeros((0, A.shape[0])), np.zeros((0, B.shape[1]))), h)
    return np.array(sys.A()), np.array(sys.B())


# ------------------------------------------------------------------ design
DESIGN_EXTRA_STATES = ("torque_disturbance", "eps", "eps_dot", "eps_ddot")


def design_model(plant: PlantModel, w: LqgWeights):
    """The continuous design model on ``[theta1, theta1', i, d, eps, eps_dot,
    eps_ddot]``: the plant with the accelerometer's 2 kHz double pole
    residualized (its voltage ``SF`` times the sensed tilt, read at once: the
    pole is far above the loop and badly scaled beside it), a torque
    disturbance ``d`` (a random walk) and the elevation with its acceleration a
    state (its jerk white), so the estimator can predict what the mount's
    tangential acceleration ``l0 eps_ddot`` does to the sensor and the rotor
    (Eq. 5).

    Returns ``(A, B, G, S, Cy, Rv)``: ``x' = A x + B u + G w`` with two-sided
    white ``w`` of intensities ``S`` (the torque's rate, the elevation's jerk),
    measurements ``y = Cy x + v`` (accelerometer voltage, encoder angle) with
    the white part ``Rv`` of the voltage's noise (two-sided V^2 s: the sensor
    noise and the base vibration, through the static sensor)."""
    r = plant.residualized()
    ns = r["A"].shape[0]
    N = ns + 4
    A = np.zeros((N, N))
    A[:ns, :ns] = r["A"]
    A[:ns, ns] = r["B_torque"][:, 0]
    A[:ns, ns + 1:ns + 4] = r["B_eps"]
    A[ns + 1, ns + 2] = 1.0
    A[ns + 2, ns + 3] = 1.0
    B = np.zeros((N, 1))
    B[:ns] = r["B_u"]
    G = np.zeros((N, 2))
    G[ns, 0] = 1.0
    G[ns + 3, 1] = 1.0
    S = np.diag([w.torque_noise, w.elevation_accel_noise])
    Cy = np.zeros((2, N))
    Cy[0, :ns] = r["C_v"][0]
    Cy[0, ns] = r["D_v_torque"][0, 0]
    Cy[0, ns + 1:ns + 4] = r["D_v_eps"][0]
    Cy[1, :ns] = plant.C[plant.output("encoder_angle"), r["slow"]]
    Cy[1, ns + 1] = plant.D_eps[plant.output("encoder_angle"), 0]
    dn, dv = r["D_v_noise"][0, 0], r["D_v_vib"][0]
    Rv = dn ** 2 * w.noise_density ** 2 / 2 + float(dv @ dv) * w.vibration_density ** 2 / 2
    return A, B, G, S, Cy, Rv


def design_lqg(params: GreeParams | None = None, weights: LqgWeights | None = None,
               plant: PlantModel | None = None) -> SampledLqg:
    """The sampled LQG controller (see the module docstring)."""
    w = weights or LqgWeights()
    w.validate()
    p = resolve_params(params)
    if plant is None:
        plant = plant_model(p, ModelOptions(fidelity="full", sensor="physical",
                                            friction=w.design_friction))
    h = 1.0 / w.sample_hz
    Ac, Bc, G, S, Cy, Rv = design_model(plant, w)
    N = Ac.shape[0]
    Phi, Gam = zoh(Ac, np.hstack([Bc, G]), h)
    Gu, Gw = Gam[:, :1], Gam[:, 1:]
    # one sample of delay: z = [xi, a], a the command applied over the sample
    m = N + 1
    A = np.zeros((m, m))
    A[:N, :N], A[:N, N:] = Phi, Gu
    B = np.zeros((m, 1))
    B[N, 0] = 1.0
    C = np.hstack([Cy, np.zeros((2, 1))])
    V = np.diag([Rv / h + w.adc_noise_V ** 2, w.encoder_noise_rad ** 2])
    Mf = _filter_gain(A, C, Gw, S, V, h, N, balance(Ac)[0])
    K = _regulator(Phi, Gu, Cy, N, w.rho)
    names = (plant.residualized()["names"] + DESIGN_EXTRA_STATES + ("applied_command",))
    return SampledLqg(period=h, A=A, B=B, C=C, M=Mf, K=K,
                      voltage_limit=p.motor.voltage_limit, state_names=names,
                      description=f"sampled LQG at {w.sample_hz:g} Hz, rho={w.rho:g}, "
                                  f"torque_noise={w.torque_noise:g}")


def _filter_gain(A, C, Gw, S, V, h, N, scale):
    """The Kalman filter's measurement-update gain ``M = P C' (C P C' + V)^-1``
    from Drake's steady-state predictor (gain ``L = A M``, prior covariance
    ``P``), on the states scaled by ``scale`` (they span many orders)."""
    m = A.shape[0]
    t = np.r_[scale, 1.0]                         # the applied command: V
    As, Cs = A * (1.0 / t)[:, None] * t[None, :], C * t[None, :]
    R = np.zeros((m, Gw.shape[1]))
    R[:N] = Gw / t[:N, None] * np.sqrt(np.diag(S))[None, :]
    W = R @ R.T / h                               # white noise held over the sample
    W = W + 1e-12 * np.max(np.diag(W)) * np.eye(m)   # definite (Drake checks its LDLT)
    L = DiscreteTimeSteadyStateKalmanFilter(As, Cs, W, V)
    P = DiscreteAlgebraicRiccatiEquation(As.T, Cs.T, W, V)
    Ms = P @ Cs.T @ np.linalg.inv(Cs @ P @ Cs.T + V)
    if not np.allclose(As @ Ms, L, rtol=1e-6, atol=1e-9 * np.abs(L).max()):
        raise AssertionError("design: the filter gain disagrees with Drake's predictor gain")
    return Ms * t[:, None]


def _regulator(Phi, Gu, Cy, N, rho):
    """The gain on the design state: LQR on the slow plant and the delay
    (cost ``theta1^2 + rho u^2``), then the feedforward that cancels ``d`` and
    the elevation's states in steady state."""
    ns = N - 4
    Ap = np.zeros((ns + 1, ns + 1))          # [x, a]: the plant and the delay
    Ap[:ns, :ns], Ap[:ns, ns:] = Phi[:ns, :ns], Gu[:ns]
    Bp = np.zeros((ns + 1, 1))
    Bp[ns, 0] = 1.0
    ct = np.zeros((1, ns + 1))
    ct[0, 0] = 1.0                            # theta1
    Kp, _ = DiscreteTimeLinearQuadraticRegulator(Ap, Bp, ct.T @ ct, np.array([[rho]]))
    dc = np.linalg.inv(np.eye(ns + 1) - (Ap - Bp @ Kp))
    t_u = (ct @ dc @ Bp)[0, 0]
    K = np.zeros((1, N + 1))
    K[0, :ns], K[0, N] = Kp[0, :ns], Kp[0, ns]
    for j in range(ns, N):                   # d and the elevation's three
        e = np.zeros((ns + 1, 1))
        e[:ns] = Phi[:ns, j:j + 1]
        K[0, j] = (ct @ dc @ e)[0, 0] / t_u
    return K


# ---------------------------------------------------------------- analysis
#: Inputs of the sampled loop, in order: elevation (3 columns), base vibration
#: (2), sensor tilt noise (1), a torque on the rotor (1).
LOOP_INPUTS = ("eps", "eps_dot", "eps_ddot", "vib_x", "vib_y", "sensor_noise", "torque")


@dataclass
class SampledLoop:
    """The discretized plant in closed loop with the controller, unsaturated:
    ``s[k+1] = F s[k] + E u[k]`` on ``s = [x, q, r]``, inputs
    :data:`LOOP_INPUTS` held over the sample; rows that read the applied
    voltage (``drive``), ``theta1`` and the estimate of ``eps`` (``readout``)."""

    F: np.ndarray
    E: np.ndarray
    drive: np.ndarray
    theta1: np.ndarray
    readout: np.ndarray
    readout_feedthrough: np.ndarray
    period: float
    design: SampledLqg = field(repr=False)

    def poles(self) -> np.ndarray:
        """Closed-loop poles as continuous-time equivalents ``ln(z)/h`` (rad/s)."""
        z = np.linalg.eigvals(self.F)
        return np.sort_complex(np.log(z.astype(complex)) / self.period)

    def spectral_radius(self) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.F))))

    def stable(self) -> bool:
        return self.spectral_radius() < 1.0

    def noise_rms(self, density: float = REPORT_NOISE_DENSITY) -> dict:
        """Rms of the drive voltage (V), ``theta1`` (rad) and the readout error
        (rad) from white tilt noise of one-sided ``density`` (rad/sqrt(Hz)),
        held over each sample (variance ``density^2 / (2 h)``)."""
        if not self.stable():
            return {"drive_V": math.inf, "theta1_rad": math.inf, "readout_rad": math.inf}
        e = self.E[:, [LOOP_INPUTS.index("sensor_noise")]]
        X = RealDiscreteLyapunovEquation(self.F.T, e @ e.T * density ** 2 / (2 * self.period))
        rms = {k: math.sqrt(max((row @ X @ row.T).item(), 0.0)) for k, row in
               (("drive_V", self.drive), ("theta1_rad", self.theta1),
                ("readout_rad", self.readout))}
        return rms

    def elevation_response(self, f_hz, row: str = "theta1") -> np.ndarray:
        """``row / eps`` at ``f_hz`` (the elevation ``[eps, eps', eps'']`` a
        sinusoid, held over the sample: good well below the sample rate)."""
        out = []
        r = {"theta1": self.theta1, "readout": self.readout, "drive": self.drive}[row]
        s_cols = self.E[:, :3]
        for f in np.atleast_1d(f_hz):
            wv = 2 * math.pi * f
            z = np.exp(1j * wv * self.period)
            x = np.linalg.solve(z * np.eye(self.F.shape[0]) - self.F,
                                s_cols @ np.array([1.0, 1j * wv, -wv * wv]))
            y = (r @ x).item()
            if row == "readout":                  # the encoder reads eps at once
                y += (self.readout_feedthrough[:, :3] @ np.array([1.0, 1j * wv, -wv * wv])).item()
            out.append(complex(y))
        return np.array(out)


def sampled_loop(design: SampledLqg, params: GreeParams | None = None,
                 options: ModelOptions | None = None,
                 plant: PlantModel | None = None) -> SampledLoop:
    """``design`` on the plant of ``params`` / ``options`` (default: the full
    model, physical sensor, the bearing's linear spring)."""
    plant = plant or plant_model(params, options)
    h = design.period
    n = plant.n
    ins = np.hstack([plant.B_u, plant.B_eps, plant.B_vib, plant.B_noise, plant.B_torque])
    Phi, Gam = zoh(plant.A, ins, h)
    m = design.A.shape[0]
    Ad, Bd, G = design.update_matrices()          # controller: [q, r], inputs [y, c]
    Cy = np.vstack([plant.C[plant.output("accelerometer_voltage")],
                    plant.C[plant.output("encoder_angle")]])
    Dy = np.vstack([plant.D_eps[plant.output("accelerometer_voltage")],
                    plant.D_eps[plant.output("encoder_angle")]])
    S = n + m + 1
    F = np.zeros((S, S))
    E = np.zeros((S, len(LOOP_INPUTS)))
    F[:n, :n] = Phi
    # over [t_k, t_k+1) the drive holds the register's new value r[k+1] =
    # q[k][-1], the command computed at t_k-1 (Drake updates the state at t_k)
    F[:n, n + m - 1] = Gam[:, 0]
    E[:n] = Gam[:, 1:]
    # c = G [q, r, y]; y = Cy x + Dy eps
    Gq, Gy = G[:, :m + 1], G[:, m + 1:]
    cx = Gy @ Cy                                  # c from x
    ce = np.zeros((1, len(LOOP_INPUTS)))
    ce[:, :3] = Gy @ Dy
    F[n:, n:] += Ad + Bd[:, 2:] @ Gq
    F[n:, :n] += Bd[:, :2] @ Cy + Bd[:, 2:] @ cx
    E[n:, :3] += Bd[:, :2] @ Dy
    E[n:] += Bd[:, 2:] @ ce
    drive = np.zeros((1, S))
    drive[0, n + m - 1] = 1.0
    theta1 = np.zeros((1, S))
    theta1[0, :n] = plant.C[plant.output("elevation_error")]
    # readout: the filtered estimate of eps (design state 'eps')
    k_eps = design.state_names.index("eps")
    I_MC = np.eye(m) - design.M @ design.C
    readout = np.zeros((1, S))
    readout[0, n:n + m] = I_MC[k_eps]
    readout[0, :n] = (design.M[k_eps] @ Cy)
    feed = np.zeros((1, len(LOOP_INPUTS)))
    feed[0, :3] = design.M[k_eps] @ Dy
    return SampledLoop(F=F, E=E, drive=drive, theta1=theta1, readout=readout,
                       readout_feedthrough=feed, period=h, design=design)


class _DiscreteLoop:
    """A discrete SISO transfer ``c (z I - a)^-1 b + d`` with ``frequency_response``,
    for :func:`gree_drake.analysis.loop.margins`."""

    def __init__(self, a, b, c, d, period):
        self.a, self.b, self.c, self.d, self.h = a, b, c, d, period

    def frequency_response(self, f_hz):
        out = []
        for f in np.atleast_1d(f_hz):
            z = np.exp(2j * math.pi * f * self.h)
            out.append(complex((self.c @ np.linalg.solve(z * np.eye(self.a.shape[0]) - self.a,
                                                         self.b)).item() + self.d))
        return np.array(out)


def input_loop(design: SampledLqg, plant: PlantModel) -> _DiscreteLoop:
    """The loop broken at the plant input: ``L = -(command reaching the
    drive) / (voltage applied)``, with the hold, the computation delay and the
    controller as realized."""
    h = design.period
    n = plant.n
    Phi, Gam = zoh(plant.A, plant.B_u, h)
    m = design.A.shape[0]
    Ad, Bd, G = design.update_matrices()
    Cy = np.vstack([plant.C[plant.output("accelerometer_voltage")],
                    plant.C[plant.output("encoder_angle")]])
    Gq, Gy = G[:, :m + 1], G[:, m + 1:]
    S = n + m + 1
    a = np.zeros((S, S))
    b = np.zeros((S, 1))
    a[:n, :n] = Phi
    b[:n] = Gam
    a[n:, n:] = Ad + Bd[:, 2:] @ Gq
    a[n:, :n] = Bd[:, :2] @ Cy + Bd[:, 2:] @ (Gy @ Cy)
    c = np.zeros((1, S))
    c[0, n + m - 1] = -1.0                   # L = -(command held next) / (applied)
    return _DiscreteLoop(a, b, c, 0.0, h)


@dataclass
class InputMargins:
    """Margins at the plant input: classical (:class:`Margins`) and the
    balanced disk margin ``alpha`` with the gain (dB) and phase (deg) it
    guarantees together."""

    classical: Margins
    disk_alpha: float
    disk_gain_db: float
    disk_phase_deg: float


def input_margins(design: SampledLqg, plant: PlantModel, n: int = 4000) -> InputMargins:
    """:class:`InputMargins` of :func:`input_loop`, up to just below Nyquist."""
    loop = input_loop(design, plant)
    f_nyq = 0.5 / design.period
    m = margins(loop, f_min=1e-4, f_max=0.999 * f_nyq, n=n)
    f = np.geomspace(1e-4, 0.999 * f_nyq, n)
    Lf = loop.frequency_response(f)
    peak = float(np.max(np.abs(1.0 / (1.0 + Lf) - 0.5)))
    alpha = 1.0 / peak
    if alpha >= 2.0:
        gain_db, phase = math.inf, 180.0
    else:
        gain_db = 20 * math.log10((2 + alpha) / (2 - alpha))
        phase = math.degrees(2 * math.atan(alpha / 2))
    return InputMargins(classical=m, disk_alpha=alpha, disk_gain_db=gain_db,
                        disk_phase_deg=phase)
