"""The GREE rotor of Fig. 7: Eq. (4b) as a one-body rigid rotor (Eq. 7 when linearized)."""
from __future__ import annotations

import numpy as np
from pydrake.math import cos, sin
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ._common import check_option, resolve_params
from .friction import make_friction
from .params import GreeParams

SENSOR_MODELS = ("ideal", "physical")


@TemplateSystem.define("Rotor_")
def Rotor_(T):

    class Impl(LeafSystem_[T]):
        """Rotor: encoder shaft, motor rotor and accelerometer as one rigid body.

        Report axes (Fig. 6): ``x`` down along gravity, ``y`` horizontal.
        ``theta1`` is the rotor angle from the gravity vertical (0 when the
        imbalance hangs straight down and the accelerometer reads null);
        ``eps`` is the elevation (the housing's angle) and the encoder reads
        ``beta = eps - theta1``, so ``theta1`` is the elevation error.

        Equation (Eq. 4b with the pendulum locked to the rotor, the
        accelerometer a point mass ``m2`` at ``l1 + k1`` from the axis)::

            J theta1'' = -M g sin(theta1)
                         + M (sin(theta1) x0'' - cos(theta1) y0'')
                         + tau + T_f(beta, beta', z)

            J = I1 + m1 l1^2 + m2 (l1 + k1)^2        (Eq. 4b, theta1'' term)
            M = (m1 + m2) l1 + m2 k1 = k_x           (Eq. 4b, g and x0'', y0'')

        Linearized, ``theta1/tau = k_r / (s^2 + omega0^2)`` (Eq. 7) with
        ``k_r = 1/J``, ``omega0^2 = M g / J``; Eq. (7)'s printed forms drop
        the ``m2`` terms (relative effect 2e-6 on k_r, 3.5e-4 on omega0^2).
        ``T_f`` is the bearing friction (see :mod:`gree_drake.friction`;
        ``friction="linear"`` is Eq. 9's spring ``k (beta - beta_rest)``).

        Sensed tilt (the accelerometer block's input), ``sensor=``:

        - ``"ideal"``: ``u = sin(theta1)``, the gravity-only reading the
          report assumes (``u = theta1`` to first order, Fig. 7); the
          ``sensed_tilt_rate`` port gives ``u' = cos(theta1) theta1'``.
        - ``"physical"``: the specific force along the sensitive axis at the
          accelerometer's real location ``L = l1 + k1`` (ERRATA.md)::

              u = sin(theta1)(1 - x0''/g) + cos(theta1) y0''/g + L theta1''/g

          It depends on ``theta1''`` and so on the torque input (direct
          feedthrough); its linearization has zeros at ``+/- j sqrt(g/L)``.

        .. pydrake_system::

            name: Rotor
            input_ports:
            - motor_torque
            - elevation
            - base_acceleration
            output_ports:
            - state
            - encoder_angle
            - elevation_error
            - sensed_tilt
            - sensed_tilt_rate (ideal sensor only)
            - friction_torque
            - relative_speed

        Ports (SI): ``motor_torque`` tau (N m); ``elevation`` ``[eps, eps']``
        (rad, rad/s); ``base_acceleration`` ``[x0'', y0'']`` of the rotor
        axis (m/s^2, report axes); ``state`` ``[theta1, theta1']`` plus any
        friction states; ``encoder_angle`` beta (rad); ``elevation_error``
        theta1 (rad); ``sensed_tilt`` u (rad); ``sensed_tilt_rate`` u'
        (rad/s); ``friction_torque`` T_f (N m); ``relative_speed``
        ``theta1' - eps'``, the rotor's speed relative to the housing, which
        the motor's back EMF sees (rad/s).

        Continuous state: ``[theta1, theta1', z...]``, ``z`` the friction
        model's states (none for ``"none"`` and ``"linear"``).
        """

        def _construct(self, params: GreeParams | None = None,
                       friction: str = "linear", sensor: str = "ideal",
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._sensor = check_option("sensor", sensor, SENSOR_MODELS)
            self._friction_kind = friction
            self._friction = make_friction(friction, self._params)
            p = self._params
            self._J = p.rotor_inertia
            self._M = p.k_x
            self._g = p.g
            self._L = p.sensor_lever_arm
            nz = self._friction.num_states

            self._tau_in = self.DeclareVectorInputPort("motor_torque", 1)
            self._eps_in = self.DeclareVectorInputPort("elevation", 2)
            self._acc_in = self.DeclareVectorInputPort("base_acceleration", 2)
            self.DeclareContinuousState(2 + nz)
            x = {self.xc_ticket()}
            x_eps = {self.xc_ticket(), self._eps_in.ticket()}
            self.DeclareVectorOutputPort(
                "state", 2 + nz, self._calc_state, prerequisites_of_calc=x)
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
                    prerequisites_of_calc={self.xc_ticket(),
                                           self.all_input_ports_ticket()})
            self.DeclareVectorOutputPort(
                "friction_torque", 1, self._calc_friction,
                prerequisites_of_calc=x_eps)
            self.DeclareVectorOutputPort(
                "relative_speed", 1, self._calc_relative_speed,
                prerequisites_of_calc=x_eps)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._friction_kind,
                            other._sensor, converter=converter)

        @property
        def sensor(self) -> str:
            return self._sensor

        @property
        def friction(self):
            return self._friction

        # ----- the equations -----
        def _kinematics(self, context):
            x = context.get_continuous_state_vector().CopyToVector()
            eps = self._eps_in.Eval(context)
            beta = eps[0] - x[0]
            beta_dot = eps[1] - x[1]
            return x, beta, beta_dot

        def _friction_torque(self, x, beta, beta_dot):
            return self._friction.torque(beta, beta_dot, x[2:])

        def _theta1_ddot(self, context, x, beta, beta_dot):
            tau = self._tau_in.Eval(context)[0]
            a = self._acc_in.Eval(context)
            s1, c1 = sin(x[0]), cos(x[0])
            torque = (-self._M * self._g * s1 + self._M * (s1 * a[0] - c1 * a[1])
                      + tau + self._friction_torque(x, beta, beta_dot))
            return torque / self._J

        def DoCalcTimeDerivatives(self, context, derivatives):
            x, beta, beta_dot = self._kinematics(context)
            xdot = [x[1], self._theta1_ddot(context, x, beta, beta_dot)]
            xdot += list(self._friction.derivatives(beta, beta_dot, x[2:]))
            derivatives.get_mutable_vector().SetFromVector(np.array(xdot))

        # ----- outputs -----
        def _calc_state(self, context, output):
            output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

        def _calc_beta(self, context, output):
            _, beta, _ = self._kinematics(context)
            output.SetAtIndex(0, beta)

        def _calc_theta1(self, context, output):
            output.SetAtIndex(0, context.get_continuous_state_vector().GetAtIndex(0))

        def _calc_tilt(self, context, output):
            if self._sensor == "ideal":
                th = context.get_continuous_state_vector().GetAtIndex(0)
                output.SetAtIndex(0, sin(th))
                return
            x, beta, beta_dot = self._kinematics(context)
            a = self._acc_in.Eval(context)
            s1, c1 = sin(x[0]), cos(x[0])
            thdd = self._theta1_ddot(context, x, beta, beta_dot)
            g = self._g
            output.SetAtIndex(0, s1 * (1.0 - a[0] / g) + c1 * a[1] / g
                              + self._L * thdd / g)

        def _calc_tilt_rate(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            output.SetAtIndex(0, cos(x[0]) * x[1])

        def _calc_friction(self, context, output):
            x, beta, beta_dot = self._kinematics(context)
            output.SetAtIndex(0, self._friction_torque(x, beta, beta_dot))

        def _calc_relative_speed(self, context, output):
            _, _, beta_dot = self._kinematics(context)
            output.SetAtIndex(0, -beta_dot)

    return Impl


Rotor = Rotor_[None]
