"""The brushless DC torque motor of Fig. 7 (Eq. 6)."""
from __future__ import annotations

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ._common import check_option, resolve_params
from ._scalar import saturate
from .params import GreeParams

MOTOR_DYNAMICS = ("inductive", "static")


@TemplateSystem.define("Motor_")
def Motor_(T):

    class Impl(LeafSystem_[T]):
        """Brushless DC motor: drive voltage in, torque on the rotor out.

        The stator sits on the GREE housing, so the back EMF comes from the
        rotor's speed *relative to the housing*, ``omega_rel = theta1' - eps'``
        (wire the rotor's ``relative_speed`` output; wiring its absolute
        speed reproduces the report's Fig. 7, whose Eq. (6) writes
        ``k_v s theta``).

        ``dynamics="inductive"`` (Eq. 6, Fig. 7), state: coil current ``i`` (A)::

            L di/dt = v - R i - k_v omega_rel,     tau = k_tau i

        i.e. ``tau = (k_tau/L)(v - k_v omega_rel) / (s + R/L)``.

        ``dynamics="static"`` (Fig. 10, no state)::

            i = (v - k_v omega_rel) / R,           tau = k_tau i

        Drive-voltage limit: ``v = clip(v_cmd, -V, V)`` with
        ``V = params.motor.voltage_limit`` (V; ``inf``, the default, is none).

        .. pydrake_system::

            name: Motor
            input_ports:
            - voltage_command
            - shaft_speed
            output_ports:
            - torque
            - current
            - voltage

        Ports (SI): ``voltage_command`` v_cmd (V); ``shaft_speed`` omega_rel
        (rad/s); ``torque`` tau (N m); ``current`` i (A); ``voltage`` the
        applied drive voltage v after the limit (V).

        Parameters: ``params.motor``: ``k_tau`` N m/A, ``k_v`` V s/rad,
        ``R`` ohm, ``L`` H, ``voltage_limit`` V.
        """

        def _construct(self, params: GreeParams | None = None,
                       dynamics: str = "inductive", converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._dynamics = check_option("motor.dynamics", dynamics,
                                          MOTOR_DYNAMICS)
            m = self._params.motor
            self._k_tau, self._k_v = m.k_tau, m.k_v
            self._R, self._L, self._vmax = m.R, m.L, m.voltage_limit

            self._v_in = self.DeclareVectorInputPort("voltage_command", 1)
            self._w_in = self.DeclareVectorInputPort("shaft_speed", 1)
            v_ticket = {self._v_in.ticket()}
            if dynamics == "inductive":
                self.DeclareContinuousState(1)
                i_ticket = {self.xc_ticket()}
            else:
                i_ticket = {self._v_in.ticket(), self._w_in.ticket()}
            self.DeclareVectorOutputPort(
                "torque", 1, self._calc_torque, prerequisites_of_calc=i_ticket)
            self.DeclareVectorOutputPort(
                "current", 1, self._calc_current, prerequisites_of_calc=i_ticket)
            self.DeclareVectorOutputPort(
                "voltage", 1, self._calc_voltage, prerequisites_of_calc=v_ticket)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._dynamics,
                            converter=converter)

        @property
        def dynamics(self) -> str:
            return self._dynamics

        def _voltage(self, context):
            return saturate(self._v_in.Eval(context)[0], self._vmax)

        def _current(self, context):
            if self._dynamics == "inductive":
                return context.get_continuous_state_vector().GetAtIndex(0)
            w = self._w_in.Eval(context)[0]
            return (self._voltage(context) - self._k_v * w) / self._R

        def _calc_torque(self, context, output):
            output.SetAtIndex(0, self._k_tau * self._current(context))

        def _calc_current(self, context, output):
            output.SetAtIndex(0, self._current(context))

        def _calc_voltage(self, context, output):
            output.SetAtIndex(0, self._voltage(context))

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self._dynamics != "inductive":
                return
            i = context.get_continuous_state_vector().GetAtIndex(0)
            w = self._w_in.Eval(context)[0]
            v = self._voltage(context)
            derivatives.get_mutable_vector().SetAtIndex(
                0, (v - self._R * i - self._k_v * w) / self._L)

    return Impl


Motor = Motor_[None]
