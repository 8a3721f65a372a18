"""The GREE rotor of Fig. 7: Eqs. (4a)-(4b), one-body or two-body (Eq. 7 linearized).

Report axes (Fig. 6): ``x`` down along gravity, ``y`` horizontal; angles
from the gravity vertical, positive from ``x`` toward ``y``. ``theta1`` is
the rotor angle (0 when the imbalance hangs straight down and the
accelerometer reads null), ``theta2`` the accelerometer pendulum's angle.
The encoder reads ``beta = eps - theta1``, so ``theta1`` is the elevation
error. ``L = l1 + k1`` is the accelerometer axis' distance from the rotor
axis.

The equations are module functions (:func:`one_body_terms`,
:func:`two_body_terms`, :func:`rotor_energy`) that the systems integrate and
the tests compare with Drake's ``MultibodyPlant``.
"""
from __future__ import annotations

import numpy as np
from pydrake.math import cos, sin
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ._common import check_option, resolve_params
from .friction import MEM_COUNT, declare_friction_events, make_friction
from .params import GreeParams

SENSOR_MODELS = ("ideal", "physical")
ROTOR_MODELS = ("one_body", "two_body")


def one_body_terms(p: GreeParams, theta1, accel):
    """Eq. (4b) with the pendulum locked: ``J theta1'' = G + tau``.

    Returns ``(J, G)``: the inertia ``J = I1 + m1 l1^2 + m2 L^2`` (kg m^2) and
    the generalized force of gravity and base acceleration ``accel =
    [x0'', y0'']`` (N m): ``G = -M (g - x0'') sin(theta1) - M y0'' cos(theta1)``
    with ``M = (m1 + m2) l1 + m2 k1 = k_x``.
    """
    M = p.k_x
    G = -M * (p.g - accel[0]) * sin(theta1) - M * accel[1] * cos(theta1)
    return p.rotor_inertia, G


def two_body_terms(p: GreeParams, q, v, accel):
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
    """
    m = p.mass
    L = m.l1 + m.k1
    c = m.m2 * L * m.l2
    d = q[1] - q[0]
    Mmat = np.array([[p.rotor_inertia, c * cos(d)],
                     [c * cos(d), m.I2 + m.m2 * m.l2 ** 2]])
    b = np.array([-c * sin(d) * v[1] ** 2, c * sin(d) * v[0] ** 2])
    gx, gy = p.g - accel[0], -accel[1]
    G = np.array([p.k_x * (-gx * sin(q[0]) + gy * cos(q[0])),
                  m.m2 * m.l2 * (-gx * sin(q[1]) + gy * cos(q[1]))])
    return Mmat, b, G


def rotor_energy(p: GreeParams, q, v) -> float:
    """Kinetic plus potential energy (J) without base motion, zero at rest hanging.

    One body: ``q = [theta1]``; two bodies: ``q = [theta1, theta2]`` (the
    report's absolute angles).
    """
    m = p.mass
    if len(q) == 1:
        return 0.5 * p.rotor_inertia * v[0] ** 2 + p.k_x * p.g * (1 - np.cos(q[0]))
    Mmat, _, _ = two_body_terms(p, q, v, [0.0, 0.0])
    Mmat = Mmat.astype(float)
    kinetic = 0.5 * np.asarray(v) @ Mmat @ np.asarray(v)
    return float(kinetic + p.g * (p.k_x * (1 - np.cos(q[0]))
                                  + m.m2 * m.l2 * (1 - np.cos(q[1]))))


def two_body_accelerations(p: GreeParams, q, v, accel, tau1, tau2):
    """``[theta1'', thetaI'']`` in the pendulum's deflection coordinates.

    ``q = [theta1, thetaI]``, ``thetaI = theta2 - theta1`` (the report's
    theta_I: the pendulum's angle from the accelerometer case). With
    ``theta = S q``, ``S = [[1, 0], [1, 1]]``, Eqs. (4a)-(4b) become
    ``S^T M S q'' = S^T (G - b + [tau1 - tau2, tau2])``; the rotor row's
    ``tau2`` cancels analytically (an internal torque). Solving for the
    deflection directly keeps its digits: the rebalance servo holds it near
    1e-10 of theta1 with the tabled I2, which ``theta2 - theta1`` would lose.
    """
    theta = [q[0], q[0] + q[1]]
    omega = [v[0], v[0] + v[1]]
    M, b, G = two_body_terms(p, theta, omega, accel)
    Mq = np.array([[M[0, 0] + 2.0 * M[0, 1] + M[1, 1], M[0, 1] + M[1, 1]],
                   [M[0, 1] + M[1, 1], M[1, 1]]])
    f_rotor = G[0] + G[1] - b[0] - b[1] + tau1
    f_pendulum = G[1] - b[1] + tau2
    return _solve2(Mq, [f_rotor, f_pendulum])


def _solve2(M, f):
    """``M^-1 f`` for a symmetric 2x2, written out (works for every scalar type)."""
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    return [(M[1, 1] * f[0] - M[0, 1] * f[1]) / det,
            (M[0, 0] * f[1] - M[1, 0] * f[0]) / det]


@TemplateSystem.define("Rotor_")
def Rotor_(T):

    class Impl(LeafSystem_[T]):
        """The GREE rotor: encoder shaft, motor rotor, accelerometer.

        ``bodies="one_body"`` (default): Eq. (4b) with the pendulum locked
        to the rotor, the accelerometer a point mass ``m2`` at ``L = l1 + k1``::

            J theta1'' = -M (g - x0'') sin(theta1) - M y0'' cos(theta1)
                         + tau + T_f(beta, beta', z)
            J = I1 + m1 l1^2 + m2 L^2,   M = (m1 + m2) l1 + m2 k1 = k_x

        Linearized, ``theta1/tau = k_r / (s^2 + omega0^2)`` (Eq. 7) with
        ``k_r = 1/J``, ``omega0^2 = M g / J``; Eq. (7)'s printed forms drop
        the ``m2`` terms (2e-6 on k_r, 3.5e-4 on omega0^2).

        ``bodies="two_body"``: Eqs. (4a)-(4b), rotor plus pendulum
        (``theta2``, its COM ``l2`` from the accelerometer axis), see
        :func:`two_body_terms`, integrated in the pendulum's deflection from
        the case ``thetaI = theta2 - theta1`` (:func:`two_body_accelerations`);
        the accelerometer's rebalance torque ``tau2`` comes in on
        ``rebalance_torque`` and ``[thetaI, thetaI']`` goes out on
        ``pendulum_deflection`` (wire both to an
        ``Accelerometer(dynamics="rebalance")``).

        ``T_f`` is the bearing friction (:mod:`gree_drake.friction`), a
        function of ``beta``, ``beta' = eps' - theta1'``, its continuous
        states ``z`` and, for ``"hybrid"``, its reversal memory (a discrete
        state, reset by a witness function's unrestricted update).

        ``sensed_tilt`` (the accelerometer's input), ``sensor=``:

        - ``"ideal"`` (one body only): ``u = sin(theta1)``, the gravity-only
          reading the report assumes (``u = theta1`` to first order, Fig. 7);
          ``sensed_tilt_rate`` gives ``u' = cos(theta1) theta1'``.
        - ``"physical"``: the specific force along the sensitive axis at the
          accelerometer's place (ERRATA.md)::

              u = sin(theta1)(1 - x0''/g) + cos(theta1) y0''/g + L theta1''/g

          It depends on ``theta1''``, so on the torques (direct feedthrough);
          its linearization has zeros at ``+/- j sqrt(g/L)``. For two
          bodies, ``u`` is the torque that holds the pendulum at its present
          deflection divided by ``m2 l2 g``: the same with ``theta2`` for
          ``theta1`` in the first terms and ``L_eff = L + (I2 + m2 l2^2) /
          (m2 l2)`` for ``L`` (plus the pendulum's centripetal term).

        .. pydrake_system::

            name: Rotor
            input_ports:
            - motor_torque
            - elevation
            - base_acceleration
            - rebalance_torque (two_body only)
            output_ports:
            - state
            - encoder_angle
            - elevation_error
            - sensed_tilt
            - sensed_tilt_rate (ideal sensor only)
            - friction_torque
            - relative_speed
            - pendulum_deflection (two_body only)
            - friction_reversals (hybrid friction only)

        Ports (SI): ``motor_torque`` tau (N m); ``elevation`` ``[eps, eps']``
        (rad, rad/s); ``base_acceleration`` ``[x0'', y0'']`` of the rotor
        axis (m/s^2, report axes; see :class:`gree_drake.mount.MountKinematics`);
        ``rebalance_torque`` tau2 (N m); ``state`` ``[q, q', z]`` with
        ``q = [theta1]`` or ``[theta1, thetaI]`` (rad, rad/s, friction
        states); ``encoder_angle`` beta (rad); ``elevation_error`` theta1
        (rad); ``sensed_tilt`` u (rad); ``sensed_tilt_rate`` u' (rad/s);
        ``friction_torque`` T_f (N m); ``relative_speed`` ``theta1' - eps'``,
        the rotor's speed relative to the housing, which the motor's back EMF
        sees (rad/s); ``pendulum_deflection`` (rad, rad/s);
        ``friction_reversals`` the count of bearing reversals.
        """

        def _construct(self, params: GreeParams | None = None,
                       friction: str = "linear", sensor: str = "ideal",
                       bodies: str = "one_body", converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._sensor = check_option("sensor", sensor, SENSOR_MODELS)
            self._bodies = check_option("rotor", bodies, ROTOR_MODELS)
            if bodies == "two_body" and sensor == "ideal":
                raise ValueError(
                    "sensor: the two-body rotor senses what its pendulum feels; "
                    "use sensor='physical' (the ideal tilt is a one-body option)")
            self._friction_kind = friction
            self._friction = make_friction(friction, self._params)
            p = self._params
            self._g = p.g
            self._L = p.sensor_lever_arm
            self._nq = nq = 1 if bodies == "one_body" else 2
            nz = self._friction.num_states
            self._z = slice(2 * nq, 2 * nq + nz)

            self._tau_in = self.DeclareVectorInputPort("motor_torque", 1)
            self._eps_in = self.DeclareVectorInputPort("elevation", 2)
            self._acc_in = self.DeclareVectorInputPort("base_acceleration", 2)
            if nq == 2:
                self._tau2_in = self.DeclareVectorInputPort("rebalance_torque", 1)
            init = np.concatenate([np.zeros(2 * nq),
                                   np.array(self._friction.initial_state(), float)])
            self.DeclareContinuousState(BasicVector_[T](init), nq, nq, nz)
            self._mem, self._witnesses = declare_friction_events(
                self, T, self._friction, self._motion, self._z)

            x = {self.xc_ticket()}
            x_eps = {self.xc_ticket(), self._eps_in.ticket()}
            all_x_eps = {self.all_state_ticket(), self._eps_in.ticket()}
            everything = {self.all_state_ticket(), self.all_input_ports_ticket()}
            self.DeclareVectorOutputPort(
                "state", 2 * nq + nz, self._calc_state, prerequisites_of_calc=x)
            self.DeclareVectorOutputPort(
                "encoder_angle", 1, self._calc_beta, prerequisites_of_calc=x_eps)
            self.DeclareVectorOutputPort(
                "elevation_error", 1, self._calc_theta1, prerequisites_of_calc=x)
            if sensor == "ideal":
                self.DeclareVectorOutputPort(
                    "sensed_tilt", 1, self._calc_tilt, prerequisites_of_calc=x)
                self.DeclareVectorOutputPort(
                    "sensed_tilt_rate", 1, self._calc_tilt_rate,
                    prerequisites_of_calc=x)
            else:
                self.DeclareVectorOutputPort(
                    "sensed_tilt", 1, self._calc_tilt,
                    prerequisites_of_calc=everything)
            self.DeclareVectorOutputPort(
                "friction_torque", 1, self._calc_friction,
                prerequisites_of_calc=all_x_eps)
            self.DeclareVectorOutputPort(
                "relative_speed", 1, self._calc_relative_speed,
                prerequisites_of_calc=x_eps)
            if nq == 2:
                self.DeclareVectorOutputPort(
                    "pendulum_deflection", 2, self._calc_deflection,
                    prerequisites_of_calc=x)
            if self._mem is not None:
                self.DeclareVectorOutputPort(
                    "friction_reversals", 1, self._calc_reversals,
                    prerequisites_of_calc={self.xd_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._friction_kind,
                            other._sensor, other._bodies, converter=converter)

        @property
        def sensor(self) -> str:
            return self._sensor

        @property
        def bodies(self) -> str:
            return self._bodies

        @property
        def friction(self):
            return self._friction

        @property
        def friction_memory_index(self):
            """The discrete-state group of the friction memory (or None)."""
            return self._mem

        # ----- the equations -----
        def _motion(self, context):
            """(beta, beta') of the bearing."""
            x = context.get_continuous_state_vector()
            eps = self._eps_in.Eval(context)
            return eps[0] - x.GetAtIndex(0), eps[1] - x.GetAtIndex(self._nq)

        def _memory(self, context):
            if self._mem is None:
                return []
            return context.get_discrete_state(self._mem).CopyToVector()

        def _friction_torque(self, context, x=None):
            x = context.get_continuous_state_vector().CopyToVector() if x is None else x
            beta, beta_dot = self._motion(context)
            return self._friction.torque(beta, beta_dot, x[self._z],
                                         self._memory(context))

        def _accelerations(self, context, x):
            """q'' from the equations of motion."""
            nq = self._nq
            tau1 = self._tau_in.Eval(context)[0] + self._friction_torque(context, x)
            a = self._acc_in.Eval(context)
            if nq == 1:
                J, G = one_body_terms(self._params, x[0], a)
                return [(G + tau1) / J]
            tau2 = self._tau2_in.Eval(context)[0]
            return two_body_accelerations(self._params, x[:2], x[2:4], a, tau1, tau2)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector()
            nq = self._nq
            beta, beta_dot = self._motion(context)
            xdot = list(x[nq:2 * nq]) + self._accelerations(context, x)
            xdot += list(self._friction.derivatives(beta, beta_dot, x[self._z],
                                                    self._memory(context)))
            derivatives.get_mutable_vector().SetFromVector(np.array(xdot))

        def DoGetWitnessFunctions(self, context):
            return self._witnesses

        # ----- outputs -----
        def _calc_state(self, context, output):
            output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

        def _calc_beta(self, context, output):
            output.SetAtIndex(0, self._motion(context)[0])

        def _calc_theta1(self, context, output):
            output.SetAtIndex(0, context.get_continuous_state_vector().GetAtIndex(0))

        def _calc_tilt(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            if self._sensor == "ideal":
                output.SetAtIndex(0, sin(x[0]))
                return
            a = self._acc_in.Eval(context)
            g = self._g
            qdd = self._accelerations(context, x)
            if self._nq == 1:
                output.SetAtIndex(0, sin(x[0]) * (1.0 - a[0] / g)
                                  + cos(x[0]) * a[1] / g + self._L * qdd[0] / g)
                return
            # Torque holding the pendulum at its present deflection (Eq. 4a
            # with theta2'' = theta1''), over m2 l2 g.
            m = self._params.mass
            J2 = m.I2 + m.m2 * m.l2 ** 2
            d = x[1]
            th2 = x[0] + x[1]
            hold = (J2 * qdd[0] + m.m2 * self._L * m.l2 * (cos(d) * qdd[0]
                                                          + sin(d) * x[2] ** 2)
                    + m.m2 * m.l2 * ((g - a[0]) * sin(th2) + a[1] * cos(th2)))
            output.SetAtIndex(0, hold / (m.m2 * m.l2 * g))

        def _calc_tilt_rate(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            output.SetAtIndex(0, cos(x[0]) * x[1])

        def _calc_friction(self, context, output):
            output.SetAtIndex(0, self._friction_torque(context))

        def _calc_relative_speed(self, context, output):
            output.SetAtIndex(0, -self._motion(context)[1])

        def _calc_deflection(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            output.SetFromVector(np.array([x[1], x[3]]))

        def _calc_reversals(self, context, output):
            output.SetAtIndex(0, self._memory(context)[MEM_COUNT])

    return Impl


Rotor = Rotor_[None]
