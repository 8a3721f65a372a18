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
"""
from __future__ import annotations

import numpy as np
from pydrake.common.containers import namedview
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from ..blocks.friction import FrictionMemory, make_friction
from ..params import GreeParams, resolve_params
from ..validation import NONNEGATIVE, POSITIVE, check_value

#: The observer's state: the anchor reading (``beta_prev``), the Dahl memory
#: (:data:`gree_drake.blocks.friction.FrictionMemory`) and the torque.
ObserverState = namedview("ObserverState",
                          ["beta_prev"] + list(FrictionMemory.get_fields()) + ["torque"])


class FrictionObserver(LeafSystem):
    """The sampled Dahl friction observer (see the module docstring)."""

    def __init__(self, params: GreeParams | None = None, period: float = 5e-4,
                 deadband: float = 3e-7, spring_stiffness: float = 0.0,
                 spring_zero: float = 0.0):
        super().__init__()
        self._k = check_value("spring_stiffness", spring_stiffness, NONNEGATIVE)
        self._zero = float(spring_zero)
        self._params = resolve_params(params)
        self._period = check_value("period", period, POSITIVE)
        self._deadband = check_value("deadband", deadband, NONNEGATIVE)
        self._model = make_friction("hybrid", self._params)
        self._beta = self.DeclareVectorInputPort("encoder_angle", 1)
        n = len(ObserverState.get_fields())
        self._state = self.DeclareDiscreteState(n)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        ticket = {self.discrete_state_ticket(self._state), self._beta.ticket()}
        self.DeclareVectorOutputPort("friction_torque", 1, self._output,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("torque_correction", 1, self._correction,
                                     prerequisites_of_calc=ticket)

    @property
    def params(self) -> GreeParams:
        return self._params.copy()

    @property
    def period(self) -> float:
        return self._period

    def _initialize(self, context, state):
        beta = self._beta.Eval(context)[0]
        s = ObserverState(np.zeros(len(ObserverState.get_fields())))
        s.beta_prev, s.beta_rev = beta, beta
        s.T0 = s.torque = self._params.friction.initial_torque
        state.get_mutable_vector().SetFromVector(s[:])
        return EventStatus.Succeeded()

    def _next(self, context) -> ObserverState:
        """The state after reading the encoder now: the outputs show it at
        once (no sample of lag), the periodic update stores it."""
        beta = self._beta.Eval(context)[0]
        s = ObserverState(context.get_discrete_state_vector().CopyToVector())
        mem = [s.beta_rev, s.T0, s.direction, s.reversals]
        step = beta - s.beta_prev
        if abs(step) > self._deadband:
            if s.direction == 0 or s.direction * step < 0:   # at the anchor
                mem = self._model.on_reversal(s.beta_prev, step, None, mem)
            s.beta_prev = beta
        s.beta_rev, s.T0, s.direction, s.reversals = mem
        s.torque = self._model.torque(beta, step, None, mem)
        return s

    def _update(self, context, state):
        state.get_mutable_vector().SetFromVector(self._next(context)[:])
        return EventStatus.Succeeded()

    def _output(self, context, output: BasicVector):
        output.SetAtIndex(0, self._next(context).torque)

    def _correction(self, context, output: BasicVector):
        s = self._next(context)
        beta = self._beta.Eval(context)[0]
        output.SetAtIndex(0, s.torque - self._k * (beta - self._zero))
