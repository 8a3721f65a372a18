"""The accelerometer of Fig. 7: a critically damped second-order sensor."""
from __future__ import annotations

import numpy as np
from pydrake.common.containers import namedview
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..params import GreeParams, resolve_params
from ..validation import check_option

ACCELEROMETER_DYNAMICS = ("second_order", "ideal", "rebalance")

#: The second-order sensor's state: its voltage and the voltage's rate.
AccelerometerState = namedview("AccelerometerState", ["v", "vdot"])


@TemplateSystem.define("Accelerometer_")
def Accelerometer_(T):

    class Impl(LeafSystem_[T]):
        """Torque-rebalanced pendulous accelerometer: sensed tilt in, voltage out.

        ``dynamics="second_order"`` (Fig. 7, Table 2), state ``[v, v']``::

            v'' + 2 p v' + p^2 v = p^2 SF u,        p = 2 pi f_break

        ``dynamics="ideal"`` (Fig. 10, no state): ``v = SF u``, ``v' = SF u'``.

        ``dynamics="rebalance"`` (the two-body rotor's servo electronics,
        Fig. 5, no state; ``d = theta2 - theta1`` the pendulum's deflection,
        ``J2 = I2 + m2 l2^2``)::

            tau2 = -(J2 p^2 - m2 l2 g) d - 2 J2 p d',   v = -SF J2 p^2 d / (m2 l2 g)

        which with Eq. (4a) linearized about null is the same
        ``v/u = SF p^2/(s + p)^2``.

        .. pydrake_system::

            name: Accelerometer
            input_ports:
            - tilt (second_order, ideal)
            - tilt_rate (ideal only)
            - pendulum_deflection (rebalance only)
            output_ports:
            - voltage
            - voltage_rate
            - rebalance_torque (rebalance only)

        Ports (SI): ``tilt`` u (rad); ``tilt_rate`` u' (rad/s);
        ``pendulum_deflection`` ``[d, d']`` (rad, rad/s); ``voltage`` v (V);
        ``voltage_rate`` v' (V/s), so the PID's derivative needs no numeric
        differentiation; ``rebalance_torque`` tau2 (N m).

        Parameters (``params.accelerometer``): ``SF`` V/rad, ``f_break_hz``
        Hz; for ``rebalance`` also ``params.mass`` ``I2`` kg m^2, ``m2`` kg,
        ``l2`` m and ``g`` m/s^2.
        """

        def _construct(self, params: GreeParams | None = None,
                       dynamics: str = "second_order", converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = p = resolve_params(params)
            self._dynamics = check_option("accelerometer.dynamics", dynamics,
                                          ACCELEROMETER_DYNAMICS)
            self._SF, self._p = p.accelerometer.SF, p.p_accel
            self._has_state = dynamics == "second_order"
            if dynamics == "rebalance":
                self._declare_rebalance(p)
                return
            self._u_in = self.DeclareVectorInputPort("tilt", 1)
            if dynamics == "second_order":
                self.DeclareContinuousState(2)
                calc_v, calc_rate = self._state_voltage, self._state_rate
                v_ticket = r_ticket = {self.xc_ticket()}
            else:
                self._udot_in = self.DeclareVectorInputPort("tilt_rate", 1)
                calc_v, calc_rate = self._static_voltage, self._static_rate
                v_ticket, r_ticket = {self._u_in.ticket()}, {self._udot_in.ticket()}
            self.DeclareVectorOutputPort("voltage", 1, calc_v,
                                         prerequisites_of_calc=v_ticket)
            self.DeclareVectorOutputPort("voltage_rate", 1, calc_rate,
                                         prerequisites_of_calc=r_ticket)

        def _declare_rebalance(self, p):
            m = p.mass
            J2, mlg = m.I2 + m.m2 * m.l2 ** 2, m.m2 * m.l2 * p.g
            self._kp, self._kd = J2 * self._p ** 2 - mlg, 2.0 * J2 * self._p
            self._readout = -self._SF * J2 * self._p ** 2 / mlg
            self._d_in = self.DeclareVectorInputPort("pendulum_deflection", 2)
            d = {self._d_in.ticket()}
            self.DeclareVectorOutputPort("voltage", 1, self._pickoff_voltage,
                                         prerequisites_of_calc=d)
            self.DeclareVectorOutputPort("voltage_rate", 1, self._pickoff_rate,
                                         prerequisites_of_calc=d)
            self.DeclareVectorOutputPort("rebalance_torque", 1, self._calc_rebalance,
                                         prerequisites_of_calc=d)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._dynamics, converter=converter)

        @property
        def params(self) -> GreeParams:
            """A copy of the parameters the block was built with."""
            return self._params.copy()

        @property
        def dynamics(self) -> str:
            """``"second_order"``, ``"ideal"`` or ``"rebalance"``."""
            return self._dynamics

        @property
        def state_names(self) -> tuple:
            """The continuous state's names, in order: the second order's
            voltage and its rate (``v``, V; ``vdot``, V/s), else none."""
            return ("v", "vdot") if self._has_state else ()

        def _state_voltage(self, context, output):
            output.SetAtIndex(0, context.get_continuous_state_vector().GetAtIndex(0))

        def _state_rate(self, context, output):
            output.SetAtIndex(0, context.get_continuous_state_vector().GetAtIndex(1))

        def _static_voltage(self, context, output):
            output.SetAtIndex(0, self._SF * self._u_in.Eval(context)[0])

        def _static_rate(self, context, output):
            output.SetAtIndex(0, self._SF * self._udot_in.Eval(context)[0])

        def _pickoff_voltage(self, context, output):
            output.SetAtIndex(0, self._readout * self._d_in.Eval(context)[0])

        def _pickoff_rate(self, context, output):
            output.SetAtIndex(0, self._readout * self._d_in.Eval(context)[1])

        def _calc_rebalance(self, context, output):
            d = self._d_in.Eval(context)
            output.SetAtIndex(0, -self._kp * d[0] - self._kd * d[1])

        def DoCalcTimeDerivatives(self, context, derivatives):
            if not self._has_state:
                return                              # no state
            v, vdot = context.get_continuous_state_vector().CopyToVector()  # AccelerometerState
            u, p = self._u_in.Eval(context)[0], self._p
            derivatives.get_mutable_vector().SetFromVector(np.array(
                [vdot, p * p * (self._SF * u - v) - 2.0 * p * vdot]))

    return Impl


Accelerometer = Accelerometer_[None]
