"""A sampled Dahl friction observer: the bearing's torque (Eq. 8) computed from the encoder alone.

The Dahl model is rate-independent: its torque depends only on the path of
the encoder angle ``beta`` (the excursion since the last reversal and the
torque there). The encoder reads ``beta`` to a fraction of a microradian, so
a controller can compute the friction torque the rotor feels and cancel it,
instead of leaving the bearing's small-motion spring ``Tc/tau_c`` (a 5 Hz
coupling to the antenna) to its feedback. At each sample ``t_k``, with
``beta_a`` the last reading that moved by more than ``deadband`` (an anchor,
so that slow motion, a few nrad a sample on a sidereal track, accumulates)::

    d = beta_k - beta_a;  if |d| > deadband:  beta_a = beta_k, and
        moving in direction s, d s < 0:       a reversal at the old beta_a
        at rest (s = 0):                      motion starts at the old beta_a
    T_k = the hybrid model's torque at beta_k           (Eq. 8)

with the reversal bookkeeping of
:class:`gree_drake.blocks.friction.HybridDahlFriction` (its ``torque`` and
``on_reversal``: one home for the equation). A reversal is found up to one
sample late; ``deadband`` (rad) keeps encoder quantization from making
reversals.

.. pydrake_system::

    name: FrictionObserver
    input_ports:
    - encoder_angle
    output_ports:
    - friction_torque
    - torque_correction

``friction_torque`` (N m) is the torque at the current reading (the
reversal bookkeeping as of the last sample plus this reading: what the
next update stores); ``torque_correction`` is
it less a linear spring ``spring_stiffness (beta - spring_zero)`` at the same
reading: what a controller designed with the bearing as that spring (Eq. 9)
has to add to know the Dahl torque (zero just after a reversal; ``Tc`` less
the spring's torque when the bearing slides). Parameters: the model's ``Tc``
(N m), ``tau_c`` (rad) and initial torque from ``params.friction`` (the
controller's belief, which may differ from the bearing), ``period`` s,
``deadband`` rad, ``spring_stiffness`` N m/rad, ``spring_zero`` rad.

The state starts unset (``started = 0``): the first reading sets the anchor
and the reversal point and starts at rest with the initial torque. The
update is written once for every scalar type (``where`` instead of ``if``),
so the block converts to ``symbolic.Expression`` and compiles, with the
controller around it, to one C++ system
(:func:`gree_drake.diagram.compile_discrete.discrete_monolithic`).
"""
from __future__ import annotations

import numpy as np
from pydrake.common.containers import namedview
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from ..blocks.friction import FrictionMemory, make_friction
from ..params import GreeParams, resolve_params
from ..scalar import absolute, where
from ..validation import NONNEGATIVE, POSITIVE, check_value

#: The observer's state: the anchor reading (``beta_prev``), the Dahl memory
#: (:data:`gree_drake.blocks.friction.FrictionMemory`), the torque, and
#: whether the first reading has been taken (``started``, 0 or 1).
ObserverState = namedview("ObserverState",
                          ["beta_prev"] + list(FrictionMemory.get_fields())
                          + ["torque", "started"])
_N = len(ObserverState.get_fields())
_BP, _BR, _T0, _DIR, _CNT, _TQ, _ST = range(_N)


@TemplateSystem.define("FrictionObserver_")
def FrictionObserver_(T):

    class Impl(LeafSystem_[T]):
        """The sampled Dahl friction observer (see the module docstring).

        Parameters
        ----------
        params : GreeParams, optional
            Tables 1-2 by default (SI).
        period : float
            Sample period, s.
        deadband : float
            Reversal deadband of the bearing's rate, rad/s.
        spring_stiffness : float
            The design model's spring, N m/rad, subtracted.
        spring_zero : float
            Where that spring is relaxed, rad.
        """

        def _construct(self, params: GreeParams | None = None, period: float = 5e-4,
                       deadband: float = 3e-7, spring_stiffness: float = 0.0,
                       spring_zero: float = 0.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._k = check_value("spring_stiffness", spring_stiffness, NONNEGATIVE)
            self._zero = float(spring_zero)
            self._params = resolve_params(params)
            self._period = check_value("period", period, POSITIVE)
            self._deadband = check_value("deadband", deadband, NONNEGATIVE)
            self._model = make_friction("hybrid", self._params)
            self._beta = self.DeclareVectorInputPort("encoder_angle", 1)
            self._state = self.DeclareDiscreteState(_N)
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
            ticket = {self.discrete_state_ticket(self._state), self._beta.ticket()}
            self.DeclareVectorOutputPort("friction_torque", 1, self._output,
                                         prerequisites_of_calc=ticket)
            self.DeclareVectorOutputPort("torque_correction", 1, self._correction,
                                         prerequisites_of_calc=ticket)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period, other._deadband,
                            other._k, other._zero, converter=converter)

        @property
        def params(self) -> GreeParams:
            return self._params.copy()

        @property
        def period(self) -> float:
            return self._period

        def step(self, s, beta):
            """The state after reading ``beta`` in state ``s`` (any scalar
            type): the outputs show it at once (no sample of lag), the
            periodic update stores it."""
            started = s[_ST] > 0.5
            T_init = self._params.friction.initial_torque
            beta_prev = where(started, s[_BP], beta)
            mem = [where(started, s[_BR], beta), where(started, s[_T0], T_init),
                   where(started, s[_DIR], 0.0), where(started, s[_CNT], 0.0)]
            step = beta - beta_prev
            moved = absolute(step) > self._deadband
            direction = mem[2]
            turned = self._model.on_reversal(beta_prev, step, None, mem)  # at the anchor
            turning = where(direction * step < 0, 1.0, where(direction == 0, 1.0, 0.0))
            mem = [where(moved, where(turning > 0.5, a, b), b) for a, b in zip(turned, mem)]
            torque = self._model.torque(beta, step, None, mem)
            return [where(moved, beta, beta_prev)] + mem + [torque, 1.0 + 0.0 * beta]

        def _next(self, context):
            beta = self._beta.Eval(context)[0]
            return self.step(context.get_discrete_state(self._state).CopyToVector(), beta)

        def _update(self, context, state):
            state.get_mutable_vector().SetFromVector(np.array(self._next(context)))

        def _output(self, context, output: BasicVector_[T]):
            output.SetAtIndex(0, self._next(context)[_TQ])

        def _correction(self, context, output: BasicVector_[T]):
            torque = self._next(context)[_TQ]
            beta = self._beta.Eval(context)[0]
            output.SetAtIndex(0, torque - self._k * (beta - self._zero))

    return Impl


FrictionObserver = FrictionObserver_[None]
