"""Eqs. (1)-(3) of the report, corrected: the Newton-Euler route to Eqs. (4a)-(4b).

The rotor (member 1) turns about the axis ``(x0, y0)`` with its COM at
``l1``; the accelerometer pendulum (member 2) turns about the accelerometer
axis, ``k1`` further out along the rotor, with its COM ``l2`` from there
(Fig. 6; x down along gravity, y horizontal). These functions are written
for any Drake scalar (float, AutoDiffXd, Expression) so that the tests can
differentiate them symbolically; the systems integrate
:func:`gree_drake.blocks.rotor_equations.two_body_terms`, which these re-derive.

Corrections (docs/errata.md; ``tests/test_derivation.py`` proves each):

- Eq. (1), ``x2''``: the last term is ``-l2 (theta2'^2 c2 + theta2'' s2)``;
  the report prints ``theta1''``.
- Eq. (1), ``y2''``: it begins with ``y0''``; the report prints ``x0''``.
- Eq. (3), ``f_y2``: the ``l1`` term has ``s1`` and the last term ``m2 l2``;
  the report prints ``s2`` and ``m1 l2``.
"""
from __future__ import annotations

from pydrake.math import cos, sin

from ..params import GreeParams


def com_positions(p: GreeParams, theta, base=(0.0, 0.0)):
    """COM positions ``(x1, y1, x2, y2)`` (m), the kinematics above Eq. (1).

    Parameters
    ----------
    p : GreeParams
        The parameters (SI).
    theta : (float, float)
        Angles of members 1 (rotor) and 2 (pendulum), rad.
    base : (float, float)
        The rotor axis' position ``(x0, y0)``, m.
    """
    m = p.mass
    s1, c1, s2, c2 = sin(theta[0]), cos(theta[0]), sin(theta[1]), cos(theta[1])
    x1 = base[0] + m.l1 * c1
    y1 = base[1] + m.l1 * s1
    return x1, y1, x1 + m.k1 * c1 + m.l2 * c2, y1 + m.k1 * s1 + m.l2 * s2


def com_accelerations(p: GreeParams, theta, omega, alpha, accel):
    """Eq. (1), corrected: ``(x1'', y1'', x2'', y2'')`` (m/s^2).

    ``theta``, ``omega``, ``alpha``: angles (rad), rates (rad/s) and angular
    accelerations (rad/s^2) of members 1 and 2; ``accel = [x0'', y0'']``.

    Parameters
    ----------
    p : GreeParams
        The parameters (SI).
    theta : (float, float)
        Angles of members 1 (rotor) and 2 (pendulum), rad.
    omega : (float, float)
        Their rates, rad/s.
    alpha : (float, float)
        Their angular accelerations, rad/s^2.
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    """
    m = p.mass
    s1, c1, s2, c2 = sin(theta[0]), cos(theta[0]), sin(theta[1]), cos(theta[1])
    w1, w2, a1, a2 = omega[0], omega[1], alpha[0], alpha[1]
    r1x = -(w1 * w1 * c1 + a1 * s1)          # d^2/dt^2 of c1
    r1y = -w1 * w1 * s1 + a1 * c1            # d^2/dt^2 of s1
    x1 = accel[0] + m.l1 * r1x
    y1 = accel[1] + m.l1 * r1y
    x2 = x1 + m.k1 * r1x - m.l2 * (w2 * w2 * c2 + a2 * s2)
    y2 = y1 + m.k1 * r1y + m.l2 * (-w2 * w2 * s2 + a2 * c2)
    return x1, y1, x2, y2


def printed_eq1(p: GreeParams, theta, omega, alpha, accel):
    """Eq. (1) as the report prints it (the typos kept), for comparison.

    Parameters
    ----------
    p : GreeParams
        The parameters (SI).
    theta : (float, float)
        Angles of members 1 (rotor) and 2 (pendulum), rad.
    omega : (float, float)
        Their rates, rad/s.
    alpha : (float, float)
        Their angular accelerations, rad/s^2.
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    """
    m = p.mass
    s1, c1, s2, c2 = sin(theta[0]), cos(theta[0]), sin(theta[1]), cos(theta[1])
    w1, w2, a1, a2 = omega[0], omega[1], alpha[0], alpha[1]
    x1 = accel[0] - m.l1 * (w1 * w1 * c1 + a1 * s1)
    y1 = accel[1] + m.l1 * (-w1 * w1 * s1 + a1 * c1)
    x2 = (accel[0] - m.l1 * (w1 * w1 * c1 + a1 * s1) - m.k1 * (w1 * w1 * c1 + a1 * s1)
          - m.l2 * (w2 * w2 * c2 + a1 * s2))                    # printed: theta1''
    y2 = (accel[0] + m.l1 * (-w1 * w1 * s1 + a1 * c1)           # printed: x0''
          + m.k1 * (-w1 * w1 * s1 + a1 * c1) + m.l2 * (-w2 * w2 * s2 + a2 * c2))
    return x1, y1, x2, y2


def coupling_forces(p: GreeParams, theta, omega, alpha, accel):
    """Eqs. (2)-(3), corrected: ``(f_x1, f_y1, f_x2, f_y2)`` (N).

    ``f_1`` is the force of the axis on the rotor, ``f_2`` the force of the
    rotor on the pendulum at the accelerometer axis (Eq. 2:
    ``m1 a1 = f1 - f2 + m1 g``, ``m2 a2 = f2 + m2 g``).

    Parameters
    ----------
    p : GreeParams
        The parameters (SI).
    theta : (float, float)
        Angles of members 1 (rotor) and 2 (pendulum), rad.
    omega : (float, float)
        Their rates, rad/s.
    alpha : (float, float)
        Their angular accelerations, rad/s^2.
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    """
    m = p.mass
    x1, y1, x2, y2 = com_accelerations(p, theta, omega, alpha, accel)
    fx2 = m.m2 * x2 - m.m2 * p.g
    fy2 = m.m2 * y2
    fx1 = m.m1 * x1 + fx2 - m.m1 * p.g
    fy1 = m.m1 * y1 + fy2
    return fx1, fy1, fx2, fy2


def printed_f_y2(p: GreeParams, theta, omega, alpha, accel):
    """Eq. (3)'s ``f_y2`` as printed (``s2`` in the l1 term, ``m1 l2`` last).

    Parameters
    ----------
    p : GreeParams
        The parameters (SI).
    theta : (float, float)
        Angles of members 1 (rotor) and 2 (pendulum), rad.
    omega : (float, float)
        Their rates, rad/s.
    alpha : (float, float)
        Their angular accelerations, rad/s^2.
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    """
    m = p.mass
    s1, c1, s2, c2 = sin(theta[0]), cos(theta[0]), sin(theta[1]), cos(theta[1])
    w1, w2, a1, a2 = omega[0], omega[1], alpha[0], alpha[1]
    return (m.m2 * accel[1] + m.m2 * m.l1 * (-w1 * w1 * s2 + a1 * c1)
            + m.m2 * m.k1 * (-w1 * w1 * s1 + a1 * c1)
            + m.m1 * m.l2 * (-w2 * w2 * s2 + a2 * c2))


def newton_euler_residuals(p: GreeParams, theta, omega, alpha, accel, tau1, tau2):
    """Each member's rotation about its own COM: ``I_i alpha_i - torques_i`` (N m).

    Rotor: the axis force ``f1`` acts at ``-l1 (c1, s1)`` from COM1, the
    pendulum's reaction ``-f2`` at ``k1 (c1, s1)``, plus ``tau1 - tau2``.
    Pendulum: ``f2`` acts at ``-l2 (c2, s2)`` from COM2, plus ``tau2``. Zero
    for motions that obey Eqs. (4a)-(4b).

    Parameters
    ----------
    p : GreeParams
        The parameters (SI).
    theta : (float, float)
        Angles of members 1 (rotor) and 2 (pendulum), rad.
    omega : (float, float)
        Their rates, rad/s.
    alpha : (float, float)
        Their angular accelerations, rad/s^2.
    accel : (float, float)
        The rotor axis' acceleration ``[x0'', y0'']``, m/s^2.
    tau1, tau2 : float
        The motor's torque on the rotor and the rebalance torque on the pendulum, N m.
    """
    m = p.mass
    s1, c1, s2, c2 = sin(theta[0]), cos(theta[0]), sin(theta[1]), cos(theta[1])
    fx1, fy1, fx2, fy2 = coupling_forces(p, theta, omega, alpha, accel)
    torque1 = (-m.l1 * c1 * fy1 + m.l1 * s1 * fx1      # axis force at -l1 (c1, s1)
               - m.k1 * c1 * fy2 + m.k1 * s1 * fx2     # -f2 at k1 (c1, s1)
               + tau1 - tau2)
    torque2 = -m.l2 * c2 * fy2 + m.l2 * s2 * fx2 + tau2
    return m.I1 * alpha[0] - torque1, m.I2 * alpha[1] - torque2
