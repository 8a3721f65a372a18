"""The brushless DC torque motor of Fig. 7 (Eq. 6)."""
from __future__ import annotations

import math

from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..params import GreeParams, resolve_params
from ..scalar import saturate
from ..validation import check_option

MOTOR_DYNAMICS = ("inductive", "static")


@TemplateSystem.define("Motor_")
def Motor_(T):

    class Impl(LeafSystem_[T]):
        """Brushless DC motor: drive voltage in, torque on the rotor out (Eq. 6).

        ``dynamics="inductive"`` (Fig. 7), state the coil current ``i`` (A)::

            L di/dt = v - R i - k_v omega,   tau = k_tau i,   v = clip(v_cmd, -V, V)

        ``dynamics="static"`` (Fig. 10, no state): ``i = (v - k_v omega) / R``.

        .. pydrake_system::

            name: Motor
            input_ports:
            - voltage_command
            - shaft_speed
            output_ports:
            - torque
            - current
            - voltage

        Ports (SI): ``voltage_command`` v_cmd (V); ``shaft_speed`` omega, the
        speed the back EMF sees (rad/s; :attr:`ModelOptions.back_emf
        <gree_drake.diagram.build.ModelOptions>`); ``torque`` tau (N m);
        ``current`` i (A); ``voltage`` the applied v (V).

        Parameters (``params.motor``): ``k_tau`` N m/A, ``k_v`` V s/rad,
        ``R`` ohm, ``L`` H, ``voltage_limit`` V (``inf``: none).
        """

        def _construct(self, params: GreeParams | None = None,
                       dynamics: str = "inductive", converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._dynamics = check_option("motor.dynamics", dynamics, MOTOR_DYNAMICS)
            m = self._params.motor
            self._k_tau, self._k_v = m.k_tau, m.k_v
            self._R, self._L, self._vmax = m.R, m.L, m.voltage_limit
            self._v_in = self.DeclareVectorInputPort("voltage_command", 1)
            self._w_in = self.DeclareVectorInputPort("shaft_speed", 1)
            if dynamics == "inductive":
                self.DeclareContinuousState(1)
                self._has_state, self._current = True, self._state_current
                i_ticket = {self.xc_ticket()}
            else:
                self._has_state, self._current = False, self._static_current
                i_ticket = {self._v_in.ticket(), self._w_in.ticket()}
            self.DeclareVectorOutputPort(
                "torque", 1, self._calc_torque, prerequisites_of_calc=i_ticket)
            self.DeclareVectorOutputPort(
                "current", 1, self._calc_current, prerequisites_of_calc=i_ticket)
            self.DeclareVectorOutputPort(
                "voltage", 1, self._calc_voltage,
                prerequisites_of_calc={self._v_in.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._dynamics, converter=converter)

        @property
        def params(self) -> GreeParams:
            """A copy of the parameters the block was built with."""
            return self._params.copy()

        @property
        def dynamics(self) -> str:
            """``"inductive"`` or ``"static"``."""
            return self._dynamics

        @property
        def state_names(self) -> tuple:
            """The continuous state's names: the coil ``current`` (A) when
            inductive, else none."""
            return ("current",) if self._has_state else ()

        @property
        def voltage_limit(self) -> float:
            """The drive-voltage limit V (V; ``inf``: none)."""
            return self._vmax

        def input_limit(self):
            """The compiler's hook for a block whose input is clipped:
            ``(port, limit, the same block without the clip)``, or None when
            the drive has no limit. The clip is the only nonlinearity, so the
            rest compiles to a ``LinearSystem`` behind a ``Saturation``."""
            if not math.isfinite(self._vmax):
                return None
            p = self.params
            p.motor.voltage_limit = math.inf
            return "voltage_command", self._vmax, Impl(p, dynamics=self._dynamics)

        def _voltage(self, context):
            return saturate(self._v_in.Eval(context)[0], self._vmax)

        def _state_current(self, context):
            return context.get_continuous_state_vector().GetAtIndex(0)

        def _static_current(self, context):
            v, w = self._voltage(context), self._w_in.Eval(context)[0]
            return (v - self._k_v * w) / self._R

        def _calc_torque(self, context, output):
            output.SetAtIndex(0, self._k_tau * self._current(context))

        def _calc_current(self, context, output):
            output.SetAtIndex(0, self._current(context))

        def _calc_voltage(self, context, output):
            output.SetAtIndex(0, self._voltage(context))

        def DoCalcTimeDerivatives(self, context, derivatives):
            if not self._has_state:
                return                              # static: no state
            i = context.get_continuous_state_vector().GetAtIndex(0)
            v, w = self._voltage(context), self._w_in.Eval(context)[0]
            derivatives.get_mutable_vector().SetAtIndex(
                0, (v - self._R * i - self._k_v * w) / self._L)

    return Impl


Motor = Motor_[None]
