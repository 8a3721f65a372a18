"""The sampled LQG design on the full Fig. 7 plant, and the analysis of the sampled loop.

Design (:func:`design_lqg`), on Drake's tools: the plant of
:func:`gree_drake.analysis.open_loop.plant_model` (full model, physical sensor)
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

The analysis of the loop it closes is :mod:`.sampled_loop`; the studies over its
weights, rates and parts :mod:`.lqg_studies`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import DiscreteAlgebraicRiccatiEquation
from pydrake.systems.controllers import DiscreteTimeLinearQuadraticRegulator
from pydrake.systems.estimators import DiscreteTimeSteadyStateKalmanFilter

from ..controllers.lqg import SampledLqg
from ..diagram.options import as_built
from ..params import AS_BUILT_MOUNT, GreeParams, resolve_params
from ..validation import NONNEGATIVE, POSITIVE, check_instance, check_value
from ..holds import balance
from .open_loop import PlantModel, plant_model
from ..holds import zoh

#: The report's sensor noise as a one-sided tilt density, rad/sqrt(Hz):
#: 0.32 mdeg rms over 250 Hz (Section II; ``error_budget.sensor_noise``).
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


#: Where the sampled design's GREE sits (``params.mass``): 1 cm from the
#: elevation axis, above it with the dish at the horizon (:mod:`gree_drake.geometry`).
#: The mount's horizontal travel ``r`` adds to the accelerometer's own lever
#: arm ``L``, and the sensor is blind to elevation at ``sqrt(g / (L + r))``:
#: above the axis ``r = -l0`` at the design's elevation 0 and that frequency
#: is 7.05 Hz; below it (``mount_angle = -pi/2``) 3.15 Hz, among the
#: structure's 1-3 Hz modes (:func:`~gree_drake.analysis.lqg_studies.mount_side_study`,
#: docs/lqg.md).
DESIGN_MOUNT = AS_BUILT_MOUNT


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
    Cy[1, :ns] = plant.C[plant.output_index("encoder_angle"), r["slow"]]
    Cy[1, ns + 1] = plant.D_eps[plant.output_index("encoder_angle"), 0]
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
    w = LqgWeights() if weights is None else check_instance("weights", weights, LqgWeights)
    w.validate()
    p = resolve_params(params)
    if plant is None:
        plant = plant_model(p, as_built(friction="none" if w.friction_observer else "linear"))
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
        raise ValueError("design: the Kalman filter's Riccati solution is too badly "
                         "conditioned on this plant (its filtered gain and Drake's "
                         "predictor gain disagree), its modes spread too far apart: a GREE "
                         "far from the elevation axis (params.mass.l0), or a rotor inertia "
                         "near its lower bound (params.mass.I1, 1e-7 kg m^2), makes it so; "
                         "no sampled LQG is designed for it")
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
    return (plant_model(p, as_built().linear_twin()),
            plant_model(p, as_built(friction="none")))
