"""Lever-arm compensation: the rotor's angular acceleration taken out of the sensed tilt.

At ``L`` from the rotor axis the accelerometer senses ``theta1 + L theta1''/g``
(docs/errata.md), so the loop is blind at ``sqrt(g/L)``. The rotor's angular
acceleration can be estimated from signals the GREE measures: the motor
current ``i`` and the encoder angle ``beta`` through the friction model::

    theta1''_est = (k_tau i + T_f(beta, beta')) / J

(Eq. 4b without its gravity term ``-M g sin(theta1)``, which needs the
unknown ``theta1``, and without the base-acceleration torque, which needs a
second accelerometer). :class:`LeverArmCompensator` passes ``L
theta1''_est / g`` through a copy of the accelerometer's critically damped
second order and subtracts it from the accelerometer's voltage and rate::

    a'' + 2 p a' + p^2 a = p^2 SF L theta1''_est / g
    y_c = y - a,     y_c' = y' - a'

What is left is ``theta1 (1 - L M / J)``: a gain error of ``L M / J`` (0.6 %
with Tables 1-2) instead of a pair of zeros on the imaginary axis; what base
acceleration adds to the rotor's torque stays in the sensed tilt.

Two forms, the same linear model (the sensor is linear, so filtering the
difference is differencing the filtered signals):

- ``form="output"``: as a digital implementation would do it, on the
  accelerometer's output (the copy of its second order above);
- ``form="input"``: ``L theta1''_est / g`` subtracted from the sensed tilt
  before the accelerometer's own filter (output ``tilt_correction``). The
  cancellation of the large ``L theta1''/g`` is then algebraic, to machine
  precision; in the output form each filter is integrated to the integrator's
  accuracy and that error, times ``L w^2/g``, acts like the model error the
  compensation cannot stand (see the design summary). The diagram uses it for
  the one-body rotor; the two-body rotor's accelerometer has no tilt input.
"""
from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..blocks.friction import make_friction
from ..params import GreeParams, resolve_params
from ..validation import POSITIVE, check_option, check_value

#: The friction model the estimate uses, for each friction option of the
#: plant. The hybrid Eq. 8 model's continuous twin (Dahl, i = 1) gives the
#: same torque without events.
ESTIMATOR_FRICTION = {"none": "none", "linear": "linear", "dahl": "dahl",
                      "hybrid": "dahl"}


@TemplateSystem.define("LeverArmCompensator_")
def LeverArmCompensator_(T):

    class Impl(LeafSystem_[T]):
        """Subtracts the estimated ``L theta1''/g`` from the accelerometer output.

        See the module docstring for the equations; ``gain`` (kappa,
        default 1) scales what is subtracted, ``a'' + 2 p a' + p^2 a = kappa
        p^2 SF L theta1''_est / g``. ``lever_arm`` L (m) is
        ``l1 + k1`` for the one-body rotor, ``L_eff = l1 + k1 + (I2 + m2
        l2^2)/(m2 l2)`` for the two-body one; ``friction`` names the plant's
        friction option (the estimate uses :data:`ESTIMATOR_FRICTION` of it).

        .. pydrake_system::

            name: LeverArmCompensator
            input_ports:
            - accelerometer_voltage
            - accelerometer_voltage_rate
            - motor_current
            - encoder_angle
            - relative_speed
            output_ports:
            - voltage (output form)
            - voltage_rate (output form)
            - tilt_correction (input form)

        Ports (SI): accelerometer voltage y (V) and its rate (V/s); motor
        current i (A); encoder angle beta (rad); ``relative_speed``
        ``theta1' - eps' = -beta'`` (rad/s); ``voltage``, ``voltage_rate``
        the compensated y_c (V) and y_c' (V/s).

        Parameters
        ----------
        params : GreeParams, optional
            Tables 1-2 by default (SI).
        friction : str
            The bearing model the estimate assumes.
        lever_arm : float, optional
            L, m (default ``params.sensor_lever_arm``).
        gain : float
            kappa, > 0.
        form : {'output', 'input'}
            Subtract from the accelerometer's voltage, or from the tilt before its
            filter.
        """

        def _construct(self, params: GreeParams | None = None,
                       friction: str = "linear", lever_arm: float | None = None,
                       gain: float = 1.0, form: str = "output", converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._friction_kind = check_option("friction", friction,
                                               tuple(ESTIMATOR_FRICTION))
            self._model = make_friction(ESTIMATOR_FRICTION[friction], self._params)
            p = self._params
            self._lever = p.sensor_lever_arm if lever_arm is None else float(lever_arm)
            self._kappa = check_value("compensation_gain", gain, POSITIVE)
            self._form = check_option("compensator.form", form, ("output", "input"))
            self._gain = self._kappa * p.accelerometer.SF * self._lever / p.g
            self._J = p.rotor_inertia
            self._k_tau = p.motor.k_tau
            self._pa = p.p_accel
            self._output_form = form == "output"
            self._nf = nf = 2 if self._output_form else 0
            if form == "output":
                self._y = self.DeclareVectorInputPort("accelerometer_voltage", 1)
                self._yd = self.DeclareVectorInputPort("accelerometer_voltage_rate", 1)
            self._i = self.DeclareVectorInputPort("motor_current", 1)
            self._beta = self.DeclareVectorInputPort("encoder_angle", 1)
            self._rel = self.DeclareVectorInputPort("relative_speed", 1)
            init = np.concatenate([np.zeros(nf),
                                   np.array(self._model.initial_state(), float)])
            if len(init):
                self.DeclareContinuousState(BasicVector_[T](init))
            if form == "output":
                self.DeclareVectorOutputPort(
                    "voltage", 1, self._calc_voltage,
                    prerequisites_of_calc={self.xc_ticket(), self._y.ticket()})
                self.DeclareVectorOutputPort(
                    "voltage_rate", 1, self._calc_rate,
                    prerequisites_of_calc={self.xc_ticket(), self._yd.ticket()})
            else:
                self.DeclareVectorOutputPort(
                    "tilt_correction", 1, self._calc_correction,
                    prerequisites_of_calc={self.xc_ticket(), self._i.ticket(),
                                           self._beta.ticket(), self._rel.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._friction_kind,
                            other._lever, other._kappa, other._form,
                            converter=converter)

        @property
        def lever_arm(self) -> float:
            return self._lever

        def _bearing(self, context):
            return self._beta.Eval(context)[0], -self._rel.Eval(context)[0]

        def theta1_ddot_estimate(self, context, x=None, bearing=None):
            """``(k_tau i + T_f) / J`` (rad/s^2); ``x`` and ``bearing``
            ``(beta, beta')`` if the caller has them."""
            x = context.get_continuous_state_vector().CopyToVector() if x is None else x
            beta, beta_dot = self._bearing(context) if bearing is None else bearing
            T_f = self._model.torque(beta, beta_dot, x[self._nf:], [])
            return (self._k_tau * self._i.Eval(context)[0] + T_f) / self._J

        def _calc_correction(self, context, output):
            output.SetAtIndex(0, self._kappa * self._lever / self._params.g
                              * self.theta1_ddot_estimate(context))

        def _calc_voltage(self, context, output):
            a = context.get_continuous_state_vector().GetAtIndex(0)
            output.SetAtIndex(0, self._y.Eval(context)[0] - a)

        def _calc_rate(self, context, output):
            ad = context.get_continuous_state_vector().GetAtIndex(1)
            output.SetAtIndex(0, self._yd.Eval(context)[0] - ad)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector()
            if not len(x):
                return
            beta, beta_dot = self._bearing(context)
            xdot = list(self._model.derivatives(beta, beta_dot, x[self._nf:], []))
            if self._output_form:               # the copy of the sensor's filter, [a, a']
                pa, estimate = self._pa, self.theta1_ddot_estimate(context, x, (beta, beta_dot))
                add = pa * pa * (self._gain * estimate - x[0]) - 2.0 * pa * x[1]
                xdot = [x[1], add] + xdot
            derivatives.get_mutable_vector().SetFromVector(np.array(xdot))

    return Impl


LeverArmCompensator = LeverArmCompensator_[None]
