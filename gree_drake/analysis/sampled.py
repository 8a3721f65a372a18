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
- feedforward of the estimated disturbances (the torque and the elevation)
  from the regulator equations, which cancels them in steady state.

Analysis (:func:`sampled_loop`): the discretized plant, every input and
output named, in closed loop with the controller as realized
(:mod:`gree_drake.controllers.lqg`); the sensor-noise-to-drive rms by the
discrete Lyapunov equation (Drake's ``RealDiscreteLyapunovEquation``), the
error rejection ``|theta1 / eps|``, and the margins of the loop broken at
the plant input (:func:`input_margins`, with the disk margin).
"""
from __future__ import annotations

import dataclasses
import itertools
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
    """The design's knobs and noise models (SI); the defaults are the design
    point (docs/lqg.md).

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
    ``friction_observer``: compute the bearing's Dahl torque from the
    encoder (:mod:`gree_drake.controllers.friction_observer`; ``observer_
    deadband`` rad its reversal deadband). The design model has the bearing
    as its small-motion spring ``Tc/tau_c`` (Eq. 9, the Dahl slope at a
    reversal); the observer tells the controller how far the Dahl torque is
    from that spring (nothing just after a reversal; all of the spring's
    torque past ``Tc`` once the bearing slides), so the design holds in both
    regimes. Without it the spring is the model, and a sliding bearing
    (a slewing or tracking antenna) is a growing torque error for ``d``.

    Why these defaults (docs/lqg.md): the
    accelerometer reads ``theta1 + L theta1''/g`` and the encoder ``eps -
    theta1``, so near the sensor's blind frequency ``sqrt(g/L)`` (4.1 Hz at
    15 mm) a rotor motion that ``d`` could explain and an elevation motion
    look alike. A fast ``d`` (``torque_noise`` 1, the best rejection at 1 Hz)
    leaves a lightly damped closed-loop pair near 7 Hz, where the rotor
    follows 80 % of the elevation and the readout misses 69 % of it; 0.1
    with ``rho`` 1e-5 keeps the peak near -15 dB. ``vibration_density``
    2e-3: the synthetic spectrum's is 5e-3 at 1 Hz and 1.4e-4 at 10 Hz; at
    1e-4 (which underrated it below 15 Hz) the estimator leans on the
    sensor's scale factor, and a 10 % error in it, or in the lever arm,
    destabilizes the loop.

    Attributes
    ----------
    sample_hz : float
        Controller rate, Hz.
    rho : float
        Drive cost against theta1, rad^2/V^2.
    torque_noise : float
        Intensity of the torque disturbance's random walk, N^2 m^2/s.
    elevation_accel_noise : float
        Intensity of the elevation's jerk, rad^2/s^5.
    vibration_density : float
        The base vibration as white process noise, m/s^2/sqrt(Hz).
    noise_density : float
        The sensor's tilt noise, rad/sqrt(Hz).
    adc_noise_V : float
        The accelerometer converter's noise, V rms per sample.
    encoder_noise_rad : float
        The encoder's noise, rad rms per sample.
    friction_observer : bool
        Compute the bearing's Dahl torque from the encoder.
    observer_deadband : float
        The friction observer's reversal deadband, rad/s.
    """

    sample_hz: float = 2000.0
    rho: float = 1e-5
    torque_noise: float = 0.1
    elevation_accel_noise: float = 1e4
    vibration_density: float = 2e-3
    noise_density: float = REPORT_NOISE_DENSITY
    adc_noise_V: float = 1e-4
    encoder_noise_rad: float = 2 * math.pi / 2 ** 24 / math.sqrt(12.0)
    friction_observer: bool = True
    observer_deadband: float = 3e-7

    def validate(self) -> None:
        for name in ("sample_hz", "rho", "adc_noise_V", "encoder_noise_rad"):
            check_value(name, getattr(self, name), POSITIVE)
        for name in ("torque_noise", "elevation_accel_noise", "vibration_density",
                     "noise_density"):
            check_value(name, getattr(self, name), NONNEGATIVE)
        check_value("observer_deadband", self.observer_deadband, NONNEGATIVE)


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
    noise and the base vibration, through the static sensor).

    Parameters
    ----------
    plant : PlantModel
        The plant it runs on.
    w : LqgWeights
        The noise models.
    """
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
    """The sampled LQG controller (see the module docstring).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    weights : LqgWeights, optional
        Default the design point.
    plant : PlantModel, optional
        Default the stuck-bearing plant of ``params``.

    Returns
    -------
    SampledLqg
    """
    w = weights or LqgWeights()
    w.validate()
    p = resolve_params(params)
    if plant is None:
        plant = plant_model(p, ModelOptions(fidelity="full", sensor="physical",
                                            friction="none" if w.friction_observer
                                            else "linear"))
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
                                  f"torque_noise={w.torque_noise:g}"
                                  + (", Dahl friction observer" if w.friction_observer else ""),
                      observer_params=p.copy() if w.friction_observer else None,
                      observer_deadband=w.observer_deadband,
                      design_spring=0.0)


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
    (cost ``theta1^2 + rho u^2``), and the feedforward of the disturbance
    states that the regulator equations give (Francis): with ``w = [d, eps,
    eps_dot, eps_ddot]`` evolving as ``w+ = S w``, ``Pi S = Ap Pi + Bp Gamma +
    Ep`` and ``theta1 = Ct Pi = 0`` make ``theta1`` vanish in steady state under
    a constant torque and an elevation up to a parabola, through the motor's
    lag and the computation delay."""
    ns = N - 4
    Ap = np.zeros((ns + 1, ns + 1))          # [x, a]: the plant and the delay
    Ap[:ns, :ns], Ap[:ns, ns:] = Phi[:ns, :ns], Gu[:ns]
    Bp = np.zeros((ns + 1, 1))
    Bp[ns, 0] = 1.0
    ct = np.zeros((1, ns + 1))
    ct[0, 0] = 1.0                            # theta1
    Kp, _ = DiscreteTimeLinearQuadraticRegulator(Ap, Bp, ct.T @ ct, np.array([[rho]]))
    S = Phi[ns:N, ns:N]
    Ep = np.zeros((ns + 1, N - ns))
    Ep[:ns] = Phi[:ns, ns:N]
    Pi, Gamma = _regulator_equations(Ap, Bp, ct, Ep, S)
    K = np.zeros((1, N + 1))
    K[0, :ns], K[0, N] = Kp[0, :ns], Kp[0, ns]
    K[0, ns:N] = -(Gamma + Kp @ Pi)[0]
    return K


def _regulator_equations(A, B, C, E, S):
    """``(Pi, Gamma)`` with ``Pi S = A Pi + B Gamma + E`` and ``C Pi = 0``."""
    n, m, q = A.shape[0], B.shape[1], S.shape[0]
    # unknowns vec(Pi) (n q), vec(Gamma) (m q); column-major vec
    top = np.hstack([np.kron(S.T, np.eye(n)) - np.kron(np.eye(q), A),
                     -np.kron(np.eye(q), B)])
    bottom = np.hstack([np.kron(np.eye(q), C), np.zeros((C.shape[0] * q, m * q))])
    rhs = np.concatenate([E.flatten(order="F"), np.zeros(C.shape[0] * q)])
    sol = np.linalg.solve(np.vstack([top, bottom]), rhs)
    Pi = sol[:n * q].reshape((n, q), order="F")
    Gamma = sol[n * q:].reshape((m, q), order="F")
    return Pi, Gamma


# ---------------------------------------------------------------- analysis
#: Inputs of the sampled loop, in order: elevation (3 columns), base vibration
#: (2), sensor tilt noise (1), a torque on the rotor (1).
LOOP_INPUTS = ("eps", "eps_dot", "eps_ddot", "vib_x", "vib_y", "sensor_noise", "torque")


@dataclass
class SampledLoop:
    """The discretized plant in closed loop with the controller, unsaturated:
    ``s[k+1] = F s[k] + E u[k]`` on ``s = [x, q, r]``, inputs
    :data:`LOOP_INPUTS` held over the sample; rows that read the applied
    voltage (``drive``), ``theta1`` and the estimate of ``eps`` (``readout``).

    Attributes
    ----------
    F, E : ndarray
        ``s[k+1] = F s[k] + E u[k]``.
    drive, theta1, readout : ndarray
        Rows reading the applied voltage, theta1 and the readout.
    readout_feedthrough : ndarray
        The readout's feedthrough from the inputs.
    period : float
        The sample period, s.
    design : SampledLqg
        The controller's design.
    plant : PlantModel
        The plant.
    """

    F: np.ndarray
    E: np.ndarray
    drive: np.ndarray
    theta1: np.ndarray
    readout: np.ndarray
    readout_feedthrough: np.ndarray
    period: float
    design: SampledLqg = field(repr=False)
    plant: PlantModel = field(repr=False, default=None)

    def poles(self) -> np.ndarray:
        """Closed-loop poles as continuous-time equivalents ``ln(z)/h`` (rad/s);
        a pole at ``z = 0`` (a pure delay state, settled in one sample) is
        ``-inf``."""
        z = np.linalg.eigvals(self.F).astype(complex)
        s = np.full(z.shape, -np.inf + 0j)
        live = np.abs(z) > 0
        s[live] = np.log(z[live]) / self.period
        return np.sort_complex(s)

    def spectral_radius(self) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.F))))

    def stable(self) -> bool:
        return self.spectral_radius() < 1.0

    def noise_rms(self, density: float = REPORT_NOISE_DENSITY,
                  readout_hz: float | None = None) -> dict:
        """Rms of the drive voltage (V), ``theta1`` (rad) and the readout error
        (rad; through a first-order filter of ``readout_hz`` when given, at the
        sample rate) from white tilt noise of one-sided ``density``
        (rad/sqrt(Hz)), held over each sample (variance ``density^2 / (2 h)``).
        Discrete Lyapunov equation (Drake's ``RealDiscreteLyapunovEquation``)."""
        if not self.stable():
            return {"drive_V": math.inf, "theta1_rad": math.inf, "readout_rad": math.inf}
        F, e, rows = self._with_readout_filter(readout_hz)
        X = RealDiscreteLyapunovEquation(F.T, e @ e.T * density ** 2 / (2 * self.period))
        return {k: math.sqrt(max((row @ X @ row.T).item(), 0.0)) for k, row in rows.items()}

    def noise_dc_gain(self) -> float:
        """The readout's error per radian of a constant sensor tilt error (a
        bias): what a drift of the sensor does to the reading."""
        e = self.E[:, [LOOP_INPUTS.index("sensor_noise")]]
        x = np.linalg.solve(np.eye(self.F.shape[0]) - self.F, e)
        return float(abs((self.readout @ x).item()))

    def _with_readout_filter(self, readout_hz):
        """``(F, e, rows)``: the loop with, for ``readout_hz``, the readout's
        first-order filter appended (its state last); ``e`` the noise column."""
        e = self.E[:, [LOOP_INPUTS.index("sensor_noise")]]
        rows = {"drive_V": self.drive, "theta1_rad": self.theta1, "readout_rad": self.readout}
        if readout_hz is None:
            return self.F, e, rows
        check_value("readout_hz", readout_hz, POSITIVE)
        a = math.exp(-2 * math.pi * readout_hz * self.period)
        S = self.F.shape[0]
        F = np.zeros((S + 1, S + 1))
        F[:S, :S] = self.F
        F[S, :S] = (1 - a) * self.readout[0]
        F[S, S] = a
        pad = {k: np.hstack([v, np.zeros((1, 1))]) for k, v in rows.items()}
        pad["readout_rad"] = np.zeros((1, S + 1))
        pad["readout_rad"][0, S] = 1.0
        return F, np.vstack([e, np.zeros((1, 1))]), pad

    def elevation_response(self, f_hz, row: str = "theta1") -> np.ndarray:
        """``row / eps`` at the sample instants for the elevation a sinusoid
        at each of ``f_hz`` (Hz): exact for the sampled-data loop. Over a
        sample the plant moves from ``x`` to ``Phi x + (z I - Phi) x_p``, with
        ``x_p = (j w I - A)^-1 B_eps [1, j w, -w^2]`` its forced response; the
        controller reads the elevation (the encoder) at the instant."""
        out = []
        r = {"theta1": self.theta1, "readout": self.readout, "drive": self.drive}[row]
        pl, n = self.plant, self.plant.n
        Phi = self.F[:n, :n]
        for f in np.atleast_1d(f_hz):
            wv = 2 * math.pi * f
            z = np.exp(1j * wv * self.period)
            e = np.array([1.0, 1j * wv, -wv * wv])
            forcing = self.E[:, :3] @ e                 # the controller's rows: exact
            x_p = np.linalg.solve(1j * wv * np.eye(n) - pl.A, pl.B_eps @ e)
            forcing[:n] = (z * np.eye(n) - Phi) @ x_p
            x = np.linalg.solve(z * np.eye(self.F.shape[0]) - self.F, forcing)
            y = (r @ x).item()
            if row == "readout":                  # the encoder reads eps at once
                y += (self.readout_feedthrough[:, :3] @ e).item()
            out.append(complex(y))
        return np.array(out)


def observer_slope(design: SampledLqg, sliding: bool = False) -> float:
    """The slope (N m/rad) of the torque correction the controller is told,
    linearized: the Dahl torque's slope (``Tc / tau_c`` just after a reversal,
    0 once sliding) less the design's spring. 0 without an observer.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    sliding : bool
        Once sliding (0) or just after a reversal.
    """
    p = design.observer_params
    if p is None:
        return 0.0
    return (0.0 if sliding else p.friction.Tc / p.friction.tau_c) - design.design_spring


def _closed_loop_blocks(design: SampledLqg, plant: PlantModel, slope: float):
    """The sampled loop's pieces: the plant's ZOH ``(Phi, Gam)`` on inputs
    ``[u, LOOP_INPUTS...]``, and the controller's rows. State ``[x, ctrl]``;
    the friction observer's correction is ``slope`` times the encoder angle
    at the sample (it reads the encoder when the controller does)."""
    h, n = design.period, plant.n
    ins = np.hstack([plant.B_u, plant.B_eps, plant.B_vib, plant.B_noise, plant.B_torque])
    Phi, Gam = zoh(plant.A, ins, h)
    m = design.A.shape[0]
    Ad, Bd, G = design.update_matrices()      # controller: [q, r, o], inputs [y, c, T]
    nc = Ad.shape[0]
    Cy = np.vstack([plant.C[plant.output("accelerometer_voltage")],
                    plant.C[plant.output("encoder_angle")]])
    Dy = np.vstack([plant.D_eps[plant.output("accelerometer_voltage")],
                    plant.D_eps[plant.output("encoder_angle")]])
    # the controller's inputs [y, T] from the plant: T = slope * beta
    Cin = np.vstack([Cy, slope * Cy[1:2]])
    Din = np.vstack([Dy, slope * Dy[1:2]])
    S = n + nc
    F = np.zeros((S, S))
    E = np.zeros((S, len(LOOP_INPUTS)))
    F[:n, :n] = Phi
    E[:n] = Gam[:, 1:]
    # c = G [q, r, o, y, T]
    Gq, Gin = G[:, :nc], G[:, nc:]
    Bin, Bc = np.hstack([Bd[:, :2], Bd[:, 3:]]), Bd[:, 2:3]
    c = slice(n, S)
    F[c, c] = Ad + Bc @ Gq
    F[c, :n] = (Bin + Bc @ Gin) @ Cin
    E[c, :3] = (Bin + Bc @ Gin) @ Din
    return F, E, Phi, Gam, Cy, Dy, m, nc


def sampled_loop(design: SampledLqg, params: GreeParams | None = None,
                 options: ModelOptions | None = None,
                 plant: PlantModel | None = None,
                 observer_slope_Nm_per_rad: float | None = None) -> SampledLoop:
    """``design`` on the plant of ``params`` / ``options`` (default: the full
    model, physical sensor, the bearing's linear spring), its friction
    observer linearized at ``observer_slope_Nm_per_rad`` (default
    :func:`observer_slope`: just after a reversal).

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    options : ModelOptions, optional
        The plant's options.
    plant : PlantModel, optional
        The plant itself.
    observer_slope_Nm_per_rad : float, optional
        As :func:`input_loop`.
    """
    plant = plant or plant_model(params, options)
    slope = observer_slope(design) if observer_slope_Nm_per_rad is None \
        else observer_slope_Nm_per_rad
    F, E, Phi, Gam, Cy, Dy, m, nc = _closed_loop_blocks(design, plant, slope)
    n, S = plant.n, F.shape[0]
    # over [t_k, t_k+1) the drive holds the register's new value r[k+1] =
    # q[k][-1], the command computed at t_k-1 (Drake updates the state at t_k)
    F[:n, n + m - 1] = Gam[:, 0]
    drive = np.zeros((1, S))
    drive[0, n + m - 1] = 1.0
    theta1 = np.zeros((1, S))
    theta1[0, :n] = plant.C[plant.output("elevation_error")]
    # readout: the filtered estimate of eps at the sample (the register's next value)
    k_eps = design.state_names.index("eps")
    I_MC = np.eye(m) - design.M @ design.C
    # ... with the friction observer's torque T = slope * beta (fT T)
    f_T = design.torque_update()[k_eps] * slope
    readout = np.zeros((1, S))
    readout[0, n:n + m] = I_MC[k_eps]
    readout[0, :n] = design.M[k_eps] @ Cy + f_T * Cy[1]
    feed = np.zeros((1, len(LOOP_INPUTS)))
    feed[0, :3] = design.M[k_eps] @ Dy + f_T * Dy[1]
    return SampledLoop(F=F, E=E, drive=drive, theta1=theta1, readout=readout,
                       readout_feedthrough=feed, period=design.period, design=design,
                       plant=plant)


class _DiscreteLoop:
    """A discrete SISO transfer ``c (z I - a)^-1 b + d`` with ``frequency_response``,
    for :func:`gree_drake.analysis.loop.margins`."""

    def __init__(self, a, b, c, d, period):
        self.a, self.b, self.c, self.d, self.h = a, b, c, d, period

    def frequency_response(self, f_hz):
        z = np.exp(2j * math.pi * np.atleast_1d(np.asarray(f_hz, float)) * self.h)
        eye = np.eye(self.a.shape[0])
        x = np.linalg.solve(z[:, None, None] * eye - self.a,      # one solve a frequency,
                            np.broadcast_to(self.b, (z.size,) + self.b.shape))   # batched
        return (self.c @ x)[:, 0, 0] + self.d


def input_loop(design: SampledLqg, plant: PlantModel,
               observer_slope_Nm_per_rad: float | None = None) -> _DiscreteLoop:
    """The loop broken at the plant input: ``L = -(command reaching the
    drive) / (voltage applied)``, with the hold, the computation delay, the
    controller as realized and its friction observer linearized (as
    :func:`sampled_loop`).

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    plant : PlantModel
        The plant it runs on.
    observer_slope_Nm_per_rad : float, optional
        The observer's linearized slope (default :func:`observer_slope`), N m/rad.
    """
    slope = observer_slope(design) if observer_slope_Nm_per_rad is None \
        else observer_slope_Nm_per_rad
    F, E, Phi, Gam, Cy, Dy, m, nc = _closed_loop_blocks(design, plant, slope)
    n, S = plant.n, F.shape[0]
    b = np.zeros((S, 1))
    b[:n] = Gam[:, :1]
    c = np.zeros((1, S))
    c[0, n + m - 1] = -1.0                   # L = -(command held next) / (applied)
    return _DiscreteLoop(F, b, c, 0.0, design.period)


@dataclass
class InputMargins:
    """Margins at the plant input: classical (:class:`Margins`: its crossovers
    and gain margins), ``phase_margin_deg`` the least distance of the phase
    from -180 deg (mod 360, either way round: a loop with integrators and a
    lightly damped mode crosses ``|L| = 1`` with phase lead as well as lag) at
    ``phase_margin_hz``, and the balanced disk margin ``alpha`` with the
    gain (dB) and phase (deg) it guarantees together.

    Attributes
    ----------
    classical : Margins
        Crossovers and gain margins.
    phase_margin_deg : float
        Least phase distance from -180 deg, deg.
    phase_margin_hz : float
        Where, Hz.
    disk_alpha : float
        The balanced disk margin.
    disk_gain_db, disk_phase_deg : float
        The gain (dB) and phase (deg) variation it guarantees together.
    """

    classical: Margins
    phase_margin_deg: float
    phase_margin_hz: float
    disk_alpha: float
    disk_gain_db: float
    disk_phase_deg: float


def input_margins(design: SampledLqg, plant: PlantModel, n: int = 4000,
                  observer_slope_Nm_per_rad: float | None = None) -> InputMargins:
    """:class:`InputMargins` of :func:`input_loop`, up to just below Nyquist.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    plant : PlantModel
        The plant it runs on.
    n : int
        Frequency grid points.
    observer_slope_Nm_per_rad : float, optional
        As :func:`input_loop`.
    """
    loop = input_loop(design, plant, observer_slope_Nm_per_rad)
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
    pms = [(180.0 - abs((math.degrees(np.angle(loop.frequency_response([fc])[0])) + 180.0)
                        % 360.0 - 180.0), fc) for fc in m.gain_crossovers_hz]
    pm, f_pm = min(pms) if pms else (math.inf, math.nan)
    return InputMargins(classical=m, phase_margin_deg=pm, phase_margin_hz=f_pm,
                        disk_alpha=alpha, disk_gain_db=gain_db, disk_phase_deg=phase)


# ------------------------------------------------------------------ studies
#: The design weights swept for the trade-off (README): the estimator's torque
#: noise (N^2 m^2/s) and the regulator's cost of drive (rad^2/V^2).
TRADEOFF_TORQUE_NOISE = (1e-3, 1e-2, 0.1, 1.0)
TRADEOFF_RHO = (1e-7, 1e-5, 1e-4)
#: Frequencies of the rejection and readout figures, Hz.
FIGURE_HZ = (0.01, 1.0, 20.0)
#: The band (Hz) over which :func:`peak_response` finds the worst rejection and
#: readout error: an antenna's structural modes and its servo's bandwidth.
PEAK_BAND_HZ = (0.1, 20.0)


def peak_response(loop: SampledLoop, row: str = "theta1", band=PEAK_BAND_HZ,
                  n: int = 400) -> tuple:
    """``(peak, f_hz)``: the largest ``|theta1/eps|`` (``row="theta1"``) or
    ``|readout/eps - 1|`` (``"readout"``) over ``band`` on a log grid, and
    where. The three figure frequencies can miss a resonance between them.

    Parameters
    ----------
    loop : SampledLoop
        The closed loop.
    row : {'theta1', 'readout'}
        Which response.
    band : (float, float)
        Hz.
    n : int
        Log grid points.
    """
    f = np.geomspace(band[0], band[1], n)
    h = loop.elevation_response(f, row)
    mag = np.abs(h - 1.0) if row == "readout" else np.abs(h)
    k = int(np.argmax(mag))
    return float(mag[k]), float(f[k])


def design_plants(params: GreeParams | None = None):
    """The plant with the bearing stuck (its small-motion spring) and sliding
    (none): the two regimes a design must hold in.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).

    Returns
    -------
    (PlantModel, PlantModel)
        Stuck, sliding.
    """
    p = resolve_params(params)
    return (plant_model(p, ModelOptions(fidelity="full", sensor="physical", friction="linear")),
            plant_model(p, ModelOptions(fidelity="full", sensor="physical", friction="none")))


def evaluate(design: SampledLqg, stuck: PlantModel, sliding: PlantModel,
             density: float = REPORT_NOISE_DENSITY) -> dict:
    """The figures of merit of ``design`` (SI, dB, deg): the sensor noise's
    drive, ``theta1`` and readout rms; the rejection ``|theta1/eps|`` and the
    readout error ``|readout/eps - 1|`` at :data:`FIGURE_HZ` and their peaks
    over :data:`PEAK_BAND_HZ` (:func:`peak_response`; stuck bearing);
    the margins at the plant input in both regimes.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    stuck, sliding : PlantModel
        The two bearing regimes.
    density : float
        The sensor's tilt noise, rad/sqrt(Hz).
    """
    out = {}
    for regime, plant in (("stuck", stuck), ("sliding", sliding)):
        slope = observer_slope(design, sliding=regime == "sliding")
        loop = sampled_loop(design, plant=plant, observer_slope_Nm_per_rad=slope)
        out[f"{regime}_stable"] = loop.stable()
        if not loop.stable():
            continue
        m = input_margins(design, plant, n=1500, observer_slope_Nm_per_rad=slope)
        out[f"{regime}_pm_deg"] = m.phase_margin_deg
        out[f"{regime}_gm_db"] = m.classical.gain_margin_db
        out[f"{regime}_disk_deg"] = m.disk_phase_deg
        if regime == "stuck":
            out.update({f"{k}_rms": v for k, v in loop.noise_rms(density).items()})
            out["rejection_db"] = list(20 * np.log10(np.abs(
                loop.elevation_response(FIGURE_HZ))))
            out["readout_error_db"] = list(20 * np.log10(np.abs(
                loop.elevation_response(FIGURE_HZ, "readout") - 1)))
            for row, key in (("theta1", "peak_rejection"), ("readout", "peak_readout_error")):
                peak, f_pk = peak_response(loop, row)
                out[f"{key}_db"], out[f"{key}_hz"] = 20 * math.log10(peak), f_pk
    return out


def tradeoff(params: GreeParams | None = None, torque_noise=TRADEOFF_TORQUE_NOISE,
             rho=TRADEOFF_RHO, base: LqgWeights | None = None) -> list:
    """:func:`evaluate` over the grid of design weights: ``[(weights, figures)]``.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    torque_noise : sequence of float
        Values of ``LqgWeights.torque_noise``.
    rho : sequence of float
        Values of ``LqgWeights.rho``.
    base : LqgWeights, optional
        The weights not varied (default the design point).
    """
    stuck, sliding = design_plants(params)
    base = base or LqgWeights()
    rows = []
    for tn in torque_noise:
        for r in rho:
            w = dataclasses.replace(base, torque_noise=tn, rho=r)
            rows.append((w, evaluate(design_lqg(params, w, plant=sliding), stuck, sliding)))
    return rows


def sample_rate_study(params: GreeParams | None = None,
                      rates_hz=(500.0, 1000.0, 2000.0, 5000.0),
                      base: LqgWeights | None = None) -> list:
    """:func:`evaluate` of the design point at each sample rate.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    rates_hz : sequence of float
        Controller rates, Hz.
    base : LqgWeights, optional
        The weights not varied (default the design point).
    """
    stuck, sliding = design_plants(params)
    base = base or LqgWeights()
    return [(f, evaluate(design_lqg(params, dataclasses.replace(base, sample_hz=f),
                                    plant=sliding), stuck, sliding)) for f in rates_hz]


#: Accelerometer distances from the rotor axis, ``l1 + k1`` (m), for
#: :func:`lever_arm_study`: the design point's 15 mm down to nearly on the axis.
LEVER_ARMS_M = (15e-3, 5e-3, 1e-3, 1e-4)


#: The weights :func:`best_margins` searches (90 designs): the estimator's
#: torque noise, the regulator's cost of drive and the vibration density.
WEIGHT_GRID = {"torque_noise": (1e-4, 1e-3, 1e-2, 0.1, 1.0),
               "rho": (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3),
               "vibration_density": (2e-4, 2e-3, 2e-2)}


def best_margins(params: GreeParams | None = None, grid=None,
                 base: LqgWeights | None = None, plants=None) -> dict:
    """The weights of ``grid`` (default :data:`WEIGHT_GRID`, each key a field
    of :class:`LqgWeights` and its values) whose design has the most margin,
    ``min(PM / 45 deg, GM / 10 dB)`` (the design targets) over both bearing
    regimes: ``{"weights", "pm_deg", "gm_db", "designs", "stable"}`` (the
    number tried and how many were stable), ``weights`` None if none was.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    grid : dict, optional
        ``{LqgWeights field: values}`` (default :data:`WEIGHT_GRID`).
    base : LqgWeights, optional
        The weights not varied (default the design point).
    plants : (PlantModel, PlantModel), optional
        The stuck and sliding plants (default from ``params``).
    """
    grid = WEIGHT_GRID if grid is None else grid
    stuck, sliding = plants or design_plants(params)
    base = base or LqgWeights()
    best = {"weights": None, "pm_deg": -math.inf, "gm_db": -math.inf, "designs": 0,
            "stable": 0}
    score = -math.inf
    for values in itertools.product(*grid.values()):
        w = dataclasses.replace(base, **dict(zip(grid, values)))
        e = evaluate_margins(design_lqg(params, w, plant=sliding), stuck, sliding)
        best["designs"] += 1
        if not e["stable"]:
            continue
        best["stable"] += 1
        s = min(e["pm_deg"] / 45.0, e["gm_db"] / 10.0)
        if s > score:
            score = s
            best.update(weights=w, pm_deg=e["pm_deg"], gm_db=e["gm_db"])
    return best


def lever_arm_study(params: GreeParams | None = None, arms_m=LEVER_ARMS_M,
                    base: LqgWeights | None = None, psd=None, search=None) -> list:
    """:func:`evaluate` with the accelerometer at each distance ``l1 + k1``
    from the rotor axis (``k1`` moved, the rotor as it is), the LQG
    redesigned for each with the design point's weights; with ``psd`` (a
    base vibration's one-sided PSD, :func:`vibration_readout_rms`) also the
    readout's rms under it, ``vibration_readout_rad_rms``; with ``search`` (a
    weight grid, :func:`best_margins`) also the best margins any of its
    weights reach there, ``best``. ``[(arm_m, figures)]``.

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    arms_m : sequence of float
        Accelerometer distances ``l1 + k1`` from the rotor axis, m.
    base : LqgWeights, optional
        The weights not varied (default the design point).
    psd : callable, optional
        A base vibration's one-sided PSD, (m/s^2)^2/Hz.
    search : dict, optional
        A weight grid searched for each distance (:func:`best_margins`).
    """
    p0 = resolve_params(params)
    out = []
    for arm in arms_m:
        p = p0.copy()
        p.mass.k1 = arm - p.mass.l1
        stuck, sliding = design_plants(p)
        design = design_lqg(p, base, plant=sliding)
        e = evaluate(design, stuck, sliding)
        if psd is not None and e.get("stuck_stable"):
            e["vibration_readout_rad_rms"] = vibration_readout_rms(
                sampled_loop(design, plant=stuck), psd)
        if search is not None:
            e["best"] = best_margins(p, search, base, plants=(stuck, sliding))
        out.append((arm, e))
    return out


#: Table 1-2 parameters varied by :func:`robustness`: ``(group, name)``.
TOLERANCED = (("mass", "I1"), ("mass", "I2"), ("mass", "m1"), ("mass", "m2"),
              ("mass", "l1"), ("mass", "l2"), ("mass", "k1"), ("mass", "l0"),
              ("motor", "k_tau"), ("motor", "L"), ("motor", "R"), ("motor", "k_v"),
              ("accelerometer", "SF"), ("accelerometer", "f_break_hz"),
              ("friction", "Tc"), ("friction", "tau_c"))


def robustness(design: SampledLqg, params: GreeParams | None = None, draws: int = 40,
               spread: float = 0.10, seed: int = 0) -> list:
    """``design`` (its beliefs unchanged) on ``draws`` plants whose every
    :data:`TOLERANCED` parameter is drawn uniformly within ``+/- spread``
    of ``params``; in both bearing regimes. Returns one dict a draw: the
    factors drawn, ``stable``, and the least PM / GM / disk margin.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    draws : int
        How many plants.
    spread : float
        Relative half-width of the uniform draws.
    seed : int
        Random seed.
    """
    check_value("draws", draws, POSITIVE)
    p0 = resolve_params(params)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(int(draws)):
        factors = 1.0 + spread * rng.uniform(-1.0, 1.0, len(TOLERANCED))
        p = p0.copy()
        for (group, name), f in zip(TOLERANCED, factors):
            setattr(getattr(p, group), name, getattr(getattr(p, group), name) * f)
        row = {"factors": dict(zip([n for _, n in TOLERANCED], factors))}
        e = evaluate_margins(design, *design_plants(p))
        row.update(e)
        out.append(row)
    return out


def evaluate_margins(design: SampledLqg, stuck: PlantModel, sliding: PlantModel) -> dict:
    """``stable``, and the least phase margin (deg), gain margin (dB) and
    disk margin (deg) over the two bearing regimes (``-inf`` if unstable).

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    stuck, sliding : PlantModel
        The two bearing regimes.
    """
    pm = gm = disk = math.inf
    stable = True
    for regime, plant in (("stuck", stuck), ("sliding", sliding)):
        slope = observer_slope(design, sliding=regime == "sliding")
        if not sampled_loop(design, plant=plant, observer_slope_Nm_per_rad=slope).stable():
            stable = False
            continue
        m = input_margins(design, plant, n=1500, observer_slope_Nm_per_rad=slope)
        pm, gm = min(pm, m.phase_margin_deg), min(gm, m.classical.gain_margin_db)
        disk = min(disk, m.disk_phase_deg)
    if not stable:
        pm = gm = disk = -math.inf
    return {"stable": stable, "pm_deg": pm, "gm_db": gm, "disk_deg": disk}


def vibration_readout_rms(loop: SampledLoop, psd, f_min: float = 1e-3,
                          f_max: float | None = None, n: int = 1500) -> float:
    """The readout error's rms (rad) under base vibration of one-sided PSD
    ``psd(f)`` ((m/s^2)^2/Hz, the same on both report axes, independent):
    ``sqrt(int |H_x|^2 + |H_y|^2) psd df`` over a log grid to just below
    Nyquist, ``H`` the loop's response from each axis to the readout error
    (the readout's share of the vibration is all error: the true elevation
    does not move).

    Parameters
    ----------
    loop : SampledLoop
        The closed loop.
    psd : callable
        One-sided PSD, (m/s^2)^2/Hz.
    f_min, f_max : float
        The band, Hz (default up to just below Nyquist).
    n : int
        Log grid points.
    """
    f_max = f_max or 0.45 / loop.period
    f = np.geomspace(f_min, f_max, n)
    S = loop.F.shape[0]
    gain = np.zeros(n)
    for k, fk in enumerate(f):
        z = np.exp(2j * math.pi * fk * loop.period)
        x = np.linalg.solve(z * np.eye(S) - loop.F, loop.E[:, 3:5])
        h = loop.readout @ x + loop.readout_feedthrough[:, 3:5]
        gain[k] = float(np.sum(np.abs(h) ** 2))
    return math.sqrt(float(np.trapezoid(gain * np.asarray(psd(f)), f)))
