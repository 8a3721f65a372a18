"""The rotor's equations of motion, Eqs. (4a)-(4b), and what the accelerometer on it
senses, as functions of any Drake scalar: what the :class:`~gree_drake.blocks.rotor.Rotor`
block evaluates and the tests and the compensator check against."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import cos, sin



@dataclass(frozen=True)
class RotorConstants:
    """The rotor's mass properties as its equations use them (SI).

    ``J = I1 + m1 l1^2 + m2 L^2`` (kg m^2), ``M = (m1 + m2) l1 + m2 k1 =
    k_x`` (kg m), ``L = l1 + k1`` (m), ``J2 = I2 + m2 l2^2`` (kg m^2),
    ``ml2 = m2 l2`` (kg m), ``c = m2 L l2`` (kg m^2), ``g`` (m/s^2).

    Attributes
    ----------
    J : float
        ``I1 + m1 l1^2 + m2 L^2``, kg m^2.
    M : float
        ``(m1 + m2) l1 + m2 k1 = k_x``, kg m.
    L : float
        ``l1 + k1``, m.
    J2 : float
        ``I2 + m2 l2^2``, kg m^2.
    ml2 : float
        ``m2 l2``, kg m.
    c : float
        ``m2 L l2``, kg m^2.
    g : float
        m/s^2.
    """

    J: float
    M: float
    L: float
    J2: float
    ml2: float
    c: float
    g: float

    @classmethod
    def of(cls, p) -> "RotorConstants":
        """From ``GreeParams`` (or itself)."""
        if isinstance(p, cls):
            return p
        m, L = p.mass, p.sensor_lever_arm
        return cls(J=p.rotor_inertia, M=p.k_x, L=L, J2=m.I2 + m.m2 * m.l2 ** 2,
                   ml2=m.m2 * m.l2, c=m.m2 * L * m.l2, g=p.g)


def one_body_terms(p, theta1, accel):
    """Eq. (4b) with the pendulum locked: ``J theta1'' = G + tau``.

    ``p``: :class:`RotorConstants` or ``GreeParams``. Returns ``(J, G)``: the
    inertia (kg m^2) and the generalized force of gravity and base
    acceleration ``accel = [x0'', y0'']`` (N m)::

        G = -M (g - x0'') sin(theta1) - M y0'' cos(theta1)

    Parameters
    ----------
    p : RotorConstants or GreeParams
        The rotor's constants (SI).
    theta1 : float
        rad.
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    """
    k = RotorConstants.of(p)
    return k.J, -k.M * (k.g - accel[0]) * sin(theta1) - k.M * accel[1] * cos(theta1)


def two_body_terms(p, q, v, accel):
    """Eqs. (4a)-(4b): ``M(q) q'' + b(q, v) = G(q, accel) + tau``, q = [theta1, theta2].

    ``M`` (kg m^2)::

        M11 = I1 + m1 l1^2 + m2 L^2
        M12 = m2 L l2 cos(theta2 - theta1)
        M22 = I2 + m2 l2^2

    Velocity terms ``b`` (N m): ``b1 = -m2 L l2 sin(theta2 - theta1) theta2'^2``,
    ``b2 = +m2 L l2 sin(theta2 - theta1) theta1'^2``.
    Gravity and base acceleration ``G`` (N m): ``G1 = -M (g - x0'') s1 - M y0'' c1``,
    ``G2 = -m2 l2 (g - x0'') s2 - m2 l2 y0'' c2``. The torques are
    ``tau = [tau1 - tau2, tau2]``, ``tau1`` motor plus friction, ``tau2`` the
    accelerometer's rebalance torque on its pendulum.

    Parameters
    ----------
    p : RotorConstants or GreeParams
        The rotor's constants (SI).
    q, v : array_like
        ``[theta1, theta2]`` (rad) and their rates (rad/s).
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    """
    k = RotorConstants.of(p)
    d = q[1] - q[0]
    Mmat = np.array([[k.J, k.c * cos(d)], [k.c * cos(d), k.J2]])
    b = np.array([-k.c * sin(d) * v[1] ** 2, k.c * sin(d) * v[0] ** 2])
    gx, gy = k.g - accel[0], -accel[1]
    G = np.array([k.M * (-gx * sin(q[0]) + gy * cos(q[0])),
                  k.ml2 * (-gx * sin(q[1]) + gy * cos(q[1]))])
    return Mmat, b, G


def rotor_energy(p, q, v) -> float:
    """Kinetic plus potential energy (J) without base motion, zero at rest hanging.

    One body: ``q = [theta1]``; two bodies: ``q = [theta1, theta2]`` (the
    report's absolute angles).

    Parameters
    ----------
    p : RotorConstants or GreeParams
        The rotor's constants (SI).
    q : array_like
        Angles, rad.
    v : array_like
        Rates, rad/s.
    """
    k = RotorConstants.of(p)
    if len(q) == 1:
        return 0.5 * k.J * v[0] ** 2 + k.M * k.g * (1 - np.cos(q[0]))
    Mmat = two_body_terms(k, q, v, [0.0, 0.0])[0].astype(float)
    kinetic = 0.5 * np.asarray(v) @ Mmat @ np.asarray(v)
    return float(kinetic + k.g * (k.M * (1 - np.cos(q[0])) + k.ml2 * (1 - np.cos(q[1]))))


def two_body_accelerations(p, q, v, accel, tau1, tau2):
    """``[theta1'', thetaI'']`` in the pendulum's deflection coordinates.

    ``q = [theta1, thetaI]``, ``thetaI = theta2 - theta1`` (the report's
    theta_I). With ``theta = S q``, ``S = [[1, 0], [1, 1]]``, Eqs. (4a)-(4b)
    become ``S^T M S q'' = S^T (G - b + [tau1 - tau2, tau2])``; the rotor row's
    ``tau2`` cancels analytically (an internal torque). Solving for the
    deflection directly keeps its digits: the rebalance servo holds it near
    1e-10 of theta1 with the tabled I2, which ``theta2 - theta1`` would lose.

    Parameters
    ----------
    p : RotorConstants or GreeParams
        The rotor's constants (SI).
    q, v : array_like
        ``[theta1, thetaI]`` (rad) and their rates (rad/s).
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    tau1, tau2 : float
        The motor's and the rebalance torque, N m.
    """
    theta = [q[0], q[0] + q[1]]
    omega = [v[0], v[0] + v[1]]
    M, b, G = two_body_terms(p, theta, omega, accel)
    Mq = np.array([[M[0, 0] + 2.0 * M[0, 1] + M[1, 1], M[0, 1] + M[1, 1]],
                   [M[0, 1] + M[1, 1], M[1, 1]]])
    return _solve2(Mq, [G[0] + G[1] - b[0] - b[1] + tau1, G[1] - b[1] + tau2])


def _solve2(M, f):
    """``M^-1 f`` for a symmetric 2x2, written out (works for every scalar type)."""
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    return [(M[1, 1] * f[0] - M[0, 1] * f[1]) / det,
            (M[0, 0] * f[1] - M[1, 0] * f[0]) / det]


def sensed_tilt(p, q, v, qdd, accel):
    """The specific force along the accelerometer's sensitive axis over g (rad).

    One body (``q = [theta1]``), at ``L`` from the rotor axis (docs/errata.md)::

        u = sin(theta1)(1 - x0''/g) + cos(theta1) y0''/g + L theta1''/g

    It depends on ``theta1''``, so on the torques (direct feedthrough), and
    its linearization has zeros at ``+/- j sqrt(g/L)``: the loop is blind
    there. Two bodies (``q = [theta1, thetaI]``): the torque that holds the
    pendulum at its present deflection (Eq. 4a with ``theta2'' =
    theta1''``) over ``m2 l2 g``; the same with ``theta2`` for ``theta1`` in
    the first terms and ``L_eff = L + J2/(m2 l2)`` for ``L``, plus the
    pendulum's centripetal term.

    Parameters
    ----------
    p : RotorConstants or GreeParams
        The rotor's constants (SI).
    q, v : array_like
        Angles (rad) and rates (rad/s).
    qdd : array_like
        Angular accelerations, rad/s^2.
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    """
    k = RotorConstants.of(p)
    if len(q) == 1:
        return (sin(q[0]) * (1.0 - accel[0] / k.g) + cos(q[0]) * accel[1] / k.g
                + k.L * qdd[0] / k.g)
    d, th2 = q[1], q[0] + q[1]
    hold = (k.J2 * qdd[0] + k.c * (cos(d) * qdd[0] + sin(d) * v[0] ** 2)
            + k.ml2 * ((k.g - accel[0]) * sin(th2) + accel[1] * cos(th2)))
    return hold / (k.ml2 * k.g)
