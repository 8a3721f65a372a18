"""The GREE rotor of Fig. 7: Eqs. (4a)-(4b), one-body or two-body (Eq. 7 linearized).

Report axes (Fig. 6): ``x`` down along gravity, ``y`` horizontal; angles
from the gravity vertical, positive from ``x`` toward ``y``. ``theta1`` is
the rotor angle (0 when the imbalance hangs straight down and the
accelerometer reads null), ``theta2`` the accelerometer pendulum's angle.
The encoder reads ``beta = eps - theta1``, so ``theta1`` is the elevation
error. ``L = l1 + k1`` is the accelerometer axis' distance from the rotor
axis.

The equations are module functions (:func:`one_body_terms`,
:func:`two_body_terms`, :func:`two_body_accelerations`, :func:`sensed_tilt`,
:func:`rotor_energy`) on :class:`RotorConstants`, computed once from the
parameters; the :class:`Rotor` block integrates them and the tests compare
them with Drake's ``MultibodyPlant``.
"""
from __future__ import annotations


import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import Value
from pydrake.math import cos, sin
from pydrake.systems.framework import BasicVector_, LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from ..params import GreeParams, resolve_params
from ..validation import check_option
from .friction import (FrictionMemory, declare_friction_events, make_friction,
                       witnesses_with_accuracy)
from .rotor_equations import RotorConstants, one_body_terms, sensed_tilt, two_body_accelerations

SENSOR_MODELS = ("ideal", "physical")
ROTOR_MODELS = ("one_body", "two_body")
#: Where the hybrid friction's reversal memory lives: the rotor's own
#: discrete state, or an input (fed by a hybrid ``BearingFriction``'s ``memory``).
MEMORY_HOMES = ("state", "input")


def rotor_state_view(bodies: str, friction_model):
    """The rotor's state layout as a ``namedview``: angles, rates, friction states.

    Parameters
    ----------
    bodies : {'one_body', 'two_body'}
        The rotor model.
    friction_model : FrictionModel
        Its bearing's model (its states).
    """
    q = ["theta1"] if bodies == "one_body" else ["theta1", "thetaI"]
    return namedview("RotorState", q + [f"{n}dot" for n in q]
                     + list(friction_model.state_names))


@TemplateSystem.define("Rotor_")
def Rotor_(T):

    class Impl(LeafSystem_[T]):
        """The GREE rotor: encoder shaft, motor rotor and accelerometer (Eqs. 4a-4b).

        ``bodies="one_body"``: Eq. (4b), the accelerometer a point mass ``m2``
        at ``L = l1 + k1`` locked to the rotor (:func:`one_body_terms`)::

            J theta1'' = -M (g - x0'') sin(theta1) - M y0'' cos(theta1)
                         + tau + T_f(beta, beta', z)

        linearized ``theta1/tau = k_r / (s^2 + omega0^2)`` (Eq. 7) with
        ``k_r = 1/J``, ``omega0^2 = M g / J``. ``bodies="two_body"``: Eqs.
        (4a)-(4b) with the pendulum's deflection ``thetaI = theta2 - theta1``
        (:func:`two_body_accelerations`), its rebalance torque in and
        deflection out (wire both to ``Accelerometer(dynamics="rebalance")``).
        ``T_f`` is the bearing friction (:mod:`gree_drake.blocks.friction`);
        ``sensed_tilt`` is ``sin(theta1)`` (``sensor="ideal"``, one body) or
        :func:`sensed_tilt` (``"physical"``).

        .. pydrake_system::

            name: Rotor
            input_ports:
            - motor_torque
            - elevation
            - base_acceleration
            - rebalance_torque (two_body only)
            - friction_memory (friction_memory="input" only)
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
        axis (m/s^2, report axes); ``rebalance_torque`` tau2 (N m);
        ``friction_memory`` the hybrid friction's memory
        (:data:`gree_drake.blocks.friction.FrictionMemory`), when
        ``friction_memory="input"`` moves it out of the rotor's discrete state
        (to a hybrid :class:`gree_drake.blocks.bearing.BearingFriction`); ``state``
        :func:`rotor_state_view`; ``encoder_angle`` beta (rad);
        ``elevation_error`` theta1 (rad); ``sensed_tilt`` u (rad) and its rate
        (rad/s); ``friction_torque`` T_f (N m); ``relative_speed`` ``theta1' -
        eps'`` (rad/s); ``pendulum_deflection`` ``[thetaI, thetaI']``;
        ``friction_reversals`` the count of bearing reversals.

        Parameters: ``params.mass`` (``I1``, ``I2`` kg m^2; ``m1``, ``m2`` kg;
        ``l1``, ``l2``, ``k1`` m), ``params.g`` m/s^2 and ``params.friction``.
        """

        def _construct(self, params: GreeParams | None = None,
                       friction: str = "linear", sensor: str = "ideal",
                       bodies: str = "one_body", friction_memory: str = "state",
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = p = resolve_params(params)
            self._sensor = check_option("sensor", sensor, SENSOR_MODELS)
            self._bodies = check_option("bodies", bodies, ROTOR_MODELS)
            if bodies == "two_body" and sensor == "ideal":
                raise ValueError(
                    "sensor: the two-body rotor senses what its pendulum feels; "
                    "use sensor='physical' (the ideal tilt is a one-body option)")
            self._friction_kind = friction
            self._friction = make_friction(friction, p)
            self._memory_home = check_option("friction_memory", friction_memory,
                                             MEMORY_HOMES)
            if friction_memory == "input" and not self._friction.num_memory:
                raise ValueError("friction_memory: 'input' is for friction='hybrid' "
                                 f"(the {friction!r} model has no memory)")
            self._k = RotorConstants.of(p)
            self._nq = 1 if bodies == "one_body" else 2
            self._State = rotor_state_view(bodies, self._friction)
            self._declare_inputs()
            self._declare_state()
            self._declare_outputs()

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._friction_kind, other._sensor,
                            other._bodies, other._memory_home, converter=converter)

        def _declare_inputs(self):
            self._tau_in = self.DeclareVectorInputPort("motor_torque", 1)
            self._eps_in = self.DeclareVectorInputPort("elevation", 2)
            self._acc_in = self.DeclareVectorInputPort("base_acceleration", 2)
            self._tau2_in = (self.DeclareVectorInputPort("rebalance_torque", 1)
                             if self._nq == 2 else None)
            self._mem_in = (self.DeclareVectorInputPort(
                "friction_memory", self._friction.num_memory)
                if self._memory_home == "input" else None)

        def _declare_state(self):
            nq, nz = self._nq, self._friction.num_states
            self._z = slice(2 * nq, 2 * nq + nz)
            init = np.concatenate([np.zeros(2 * nq), self._friction.initial_state()])
            self.DeclareContinuousState(BasicVector_[T](init), nq, nq, nz)
            if self._mem_in is None:
                self._mem, self._witnesses = declare_friction_events(
                    self, T, self._friction, self._motion, self._z)
                self._memory = self._state_memory if self._mem is not None else self._no_memory
                self._mem_ticket = self.xd_ticket()
            else:
                self._mem, self._witnesses = None, []
                self._memory, self._mem_ticket = self._input_memory, self._mem_in.ticket()
            everything = {self.all_state_ticket(), self.all_input_ports_ticket()}
            # q'' is needed by the derivatives and, for the physical sensor, by
            # the sensed tilt: computed once per context change.
            self._qdd_cache = self.DeclareCacheEntry(
                "rotor accelerations", ValueProducer(
                    allocate=Value[object](None).Clone, calc=self._calc_qdd_cache),
                prerequisites_of_calc=everything)
            # (the ideal sensor needs no cache: the derivatives alone read q'')
            self._accelerations = (self._cached_accelerations if self._sensor == "physical"
                                   else self._solve_accelerations)

        def _declare_outputs(self):
            x, x_eps = {self.xc_ticket()}, {self.xc_ticket(), self._eps_in.ticket()}
            port = self.DeclareVectorOutputPort
            port("state", self.num_continuous_states(), self._calc_state,
                 prerequisites_of_calc=x)
            port("encoder_angle", 1, self._calc_beta, prerequisites_of_calc=x_eps)
            port("elevation_error", 1, self._calc_theta1, prerequisites_of_calc=x)
            if self._sensor == "ideal":
                port("sensed_tilt", 1, self._calc_ideal_tilt, prerequisites_of_calc=x)
                port("sensed_tilt_rate", 1, self._calc_ideal_tilt_rate,
                     prerequisites_of_calc=x)
            else:
                port("sensed_tilt", 1, self._calc_physical_tilt,
                     prerequisites_of_calc={self.all_state_ticket(),
                                            self.all_input_ports_ticket()})
            port("friction_torque", 1, self._calc_friction,
                 prerequisites_of_calc={self.all_state_ticket(), self._eps_in.ticket(),
                                        self._mem_ticket})
            port("relative_speed", 1, self._calc_relative_speed,
                 prerequisites_of_calc=x_eps)
            if self._nq == 2:
                port("pendulum_deflection", 2, self._calc_deflection,
                     prerequisites_of_calc=x)
            if self._friction.num_memory:
                port("friction_reversals", 1, self._calc_reversals,
                     prerequisites_of_calc={self._mem_ticket})

        @property
        def params(self) -> GreeParams:
            """A copy of the parameters the block was built with."""
            return self._params.copy()

        @property
        def sensor(self) -> str:
            return self._sensor

        @property
        def bodies(self) -> str:
            return self._bodies

        @property
        def friction(self):
            """The friction model (:func:`gree_drake.blocks.friction.make_friction`)."""
            return self._friction

        @property
        def state_view(self):
            """The ``namedview`` class of the continuous state."""
            return self._State

        @property
        def state_names(self) -> tuple:
            """The continuous state's names, in order (:func:`rotor_state_view`):
            angles (rad), their rates (rad/s), the friction's states."""
            return tuple(self._State.get_fields())

        @property
        def friction_memory_index(self):
            """The discrete-state group of the friction memory (or None)."""
            return self._mem

        @property
        def friction_memory(self) -> str:
            """Where the hybrid friction's memory lives: ``"state"`` or ``"input"``."""
            return self._memory_home

        # ----- the equations -----
        def _x(self, context):
            return context.get_continuous_state_vector().CopyToVector()

        def _motion(self, context, x=None):
            """(beta, beta') of the bearing."""
            eps = self._eps_in.Eval(context)
            if x is None:
                xc = context.get_continuous_state_vector()
                return eps[0] - xc.GetAtIndex(0), eps[1] - xc.GetAtIndex(self._nq)
            return eps[0] - x[0], eps[1] - x[self._nq]

        def _no_memory(self, context):
            return ()

        def _state_memory(self, context):
            return context.get_discrete_state(self._mem).CopyToVector()

        def _input_memory(self, context):
            return self._mem_in.Eval(context)

        def _friction_torque(self, context, x, beta, beta_dot):
            return self._friction.torque(beta, beta_dot, x[self._z], self._memory(context))

        def _solve_accelerations(self, context, x=None, beta=None, beta_dot=None,
                                 mem=None):
            """q'' from the equations of motion (Eq. 4b, or Eqs. 4a-4b); ``x``,
            the bearing's motion and the friction memory if the caller has them."""
            if x is None:
                x = self._x(context)
                beta, beta_dot = self._motion(context, x)
                mem = self._memory(context)
            tau1 = (self._tau_in.Eval(context)[0]
                    + self._friction.torque(beta, beta_dot, x[self._z], mem))
            a = self._acc_in.Eval(context)
            if self._nq == 1:
                J, G = one_body_terms(self._k, x[0], a)
                return [(G + tau1) / J]
            return two_body_accelerations(self._k, x[:2], x[2:4], a, tau1,
                                          self._tau2_in.Eval(context)[0])

        def _calc_qdd_cache(self, context, value):
            value.set_value(self._solve_accelerations(context))

        def _cached_accelerations(self, context, *_):
            return self._qdd_cache.Eval(context)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x, nq, mem = self._x(context), self._nq, self._memory(context)
            beta, beta_dot = self._motion(context, x)
            zdot = self._friction.derivatives(beta, beta_dot, x[self._z], mem)
            qdd = self._accelerations(context, x, beta, beta_dot, mem)
            derivatives.get_mutable_vector().SetFromVector(np.array(
                list(x[nq:2 * nq]) + list(qdd) + list(zdot)))

        def DoGetWitnessFunctions(self, context):
            return witnesses_with_accuracy(context, self._witnesses, self.get_name())

        # ----- outputs -----
        def _calc_state(self, context, output):
            output.SetFromVector(self._x(context))

        def _calc_beta(self, context, output):
            output.SetAtIndex(0, self._motion(context)[0])

        def _calc_theta1(self, context, output):
            output.SetAtIndex(0, context.get_continuous_state_vector().GetAtIndex(0))

        def _calc_ideal_tilt(self, context, output):
            output.SetAtIndex(0, sin(context.get_continuous_state_vector().GetAtIndex(0)))

        def _calc_ideal_tilt_rate(self, context, output):
            x = context.get_continuous_state_vector()        # [theta1, theta1dot, ...]
            output.SetAtIndex(0, cos(x.GetAtIndex(0)) * x.GetAtIndex(1))

        def _calc_physical_tilt(self, context, output):
            x, nq = self._x(context), self._nq
            output.SetAtIndex(0, sensed_tilt(self._k, x[:nq], x[nq:2 * nq],
                                             self._accelerations(context),
                                             self._acc_in.Eval(context)))

        def _calc_friction(self, context, output):
            x = self._x(context)
            output.SetAtIndex(0, self._friction_torque(context, x, *self._motion(context, x)))

        def _calc_relative_speed(self, context, output):
            output.SetAtIndex(0, -self._motion(context)[1])

        def _calc_deflection(self, context, output):
            s = self._State(self._x(context))
            output.SetFromVector(np.array([s.thetaI, s.thetaIdot]))

        def _calc_reversals(self, context, output):
            output.SetAtIndex(0, FrictionMemory(self._memory(context)).reversals)

    return Impl


Rotor = Rotor_[None]