"""The accelerometer of Fig. 7: a critically damped second-order sensor."""
from __future__ import annotations

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ._common import check_option, resolve_params
from .params import GreeParams

ACCELEROMETER_DYNAMICS = ("second_order", "ideal", "rebalance")


@TemplateSystem.define("Accelerometer_")
def Accelerometer_(T):

    class Impl(LeafSystem_[T]):
        """Torque-rebalanced pendulous accelerometer, as seen by the loop.

        Its input is the tilt sensed along its sensitive axis (rad; the
        rotor block computes it, either the gravity-only tilt the report
        assumes or the specific force at the sensor's real location, see
        ERRATA.md). It outputs its voltage and that voltage's rate, so the
        PID's derivative needs no numeric differentiation.

        ``dynamics="second_order"`` (Fig. 7; Table 2), state ``[v, v']``::

            v'' + 2 p v' + p^2 v = p^2 SF u,        p = 2 pi f_break

        i.e. ``v/u = SF p^2 / (s + p)^2``: both poles at the break frequency.

        ``dynamics="ideal"`` (Fig. 10, no state): ``v = SF u`` and
        ``v' = SF u'``; the sensed tilt's rate comes in on ``tilt_rate``
        (only this variant has that port).

        ``dynamics="rebalance"`` (the two-body rotor, no state of its own):
        the servo electronics of the torque-rebalanced pendulum (Fig. 5). Its
        input is the pendulum's deflection from the case, ``[d, d']`` with
        ``d = theta2 - theta1``; it returns the rebalance torque ``tau2`` to
        the rotor's pendulum and reads the voltage off the pickoff::

            tau2 = -(J2 p^2 - m2 l2 g) d - 2 J2 p d',      J2 = I2 + m2 l2^2
            v    = -SF J2 p^2 d / (m2 l2 g)

        Linearized about null, Eq. (4a) then gives ``J2 (s + p)^2 d =
        -m2 l2 g u`` (``u`` the tilt the pendulum feels), so
        ``v/u = SF p^2/(s + p)^2``: the same critically damped sensor.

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
        ``voltage_rate`` v' (V/s); ``rebalance_torque`` tau2 (N m).

        Parameters: ``params.accelerometer``: ``SF`` V/rad, ``f_break_hz`` Hz;
        for ``rebalance`` also ``params.mass`` ``I2``, ``m2``, ``l2`` and ``g``.
        """

        def _construct(self, params: GreeParams | None = None,
                       dynamics: str = "second_order", converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._dynamics = check_option("accelerometer.dynamics", dynamics,
                                          ACCELEROMETER_DYNAMICS)
            self._SF = self._params.accelerometer.SF
            self._p = self._params.p_accel

            if dynamics == "rebalance":
                m = self._params.mass
                J2 = m.I2 + m.m2 * m.l2 ** 2
                mlg = m.m2 * m.l2 * self._params.g
                self._kp, self._kd = J2 * self._p ** 2 - mlg, 2.0 * J2 * self._p
                self._readout = -self._SF * J2 * self._p ** 2 / mlg
                self._d_in = self.DeclareVectorInputPort("pendulum_deflection", 2)
                d = {self._d_in.ticket()}
                self.DeclareVectorOutputPort(
                    "voltage", 1, self._calc_voltage, prerequisites_of_calc=d)
                self.DeclareVectorOutputPort(
                    "voltage_rate", 1, self._calc_rate, prerequisites_of_calc=d)
                self.DeclareVectorOutputPort(
                    "rebalance_torque", 1, self._calc_rebalance,
                    prerequisites_of_calc=d)
                return
            self._u_in = self.DeclareVectorInputPort("tilt", 1)
            if dynamics == "second_order":
                self.DeclareContinuousState(2)
                v_ticket = r_ticket = {self.xc_ticket()}
            else:
                self._udot_in = self.DeclareVectorInputPort("tilt_rate", 1)
                v_ticket = {self._u_in.ticket()}
                r_ticket = {self._udot_in.ticket()}
            self.DeclareVectorOutputPort(
                "voltage", 1, self._calc_voltage, prerequisites_of_calc=v_ticket)
            self.DeclareVectorOutputPort(
                "voltage_rate", 1, self._calc_rate,
                prerequisites_of_calc=r_ticket)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._dynamics,
                            converter=converter)

        @property
        def dynamics(self) -> str:
            return self._dynamics

        def _calc_rebalance(self, context, output):
            d = self._d_in.Eval(context)
            output.SetAtIndex(0, -self._kp * d[0] - self._kd * d[1])

        def _calc_voltage(self, context, output):
            if self._dynamics == "rebalance":
                v = self._readout * self._d_in.Eval(context)[0]
            elif self._dynamics == "second_order":
                v = context.get_continuous_state_vector().GetAtIndex(0)
            else:
                v = self._SF * self._u_in.Eval(context)[0]
            output.SetAtIndex(0, v)

        def _calc_rate(self, context, output):
            if self._dynamics == "rebalance":
                vdot = self._readout * self._d_in.Eval(context)[1]
            elif self._dynamics == "second_order":
                vdot = context.get_continuous_state_vector().GetAtIndex(1)
            else:
                vdot = self._SF * self._udot_in.Eval(context)[0]
            output.SetAtIndex(0, vdot)

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self._dynamics != "second_order":
                return
            x = context.get_continuous_state_vector().CopyToVector()
            u = self._u_in.Eval(context)[0]
            p = self._p
            vddot = p * p * (self._SF * u - x[0]) - 2.0 * p * x[1]
            d = derivatives.get_mutable_vector()
            d.SetAtIndex(0, x[1])
            d.SetAtIndex(1, vddot)

    return Impl


Accelerometer = Accelerometer_[None]
