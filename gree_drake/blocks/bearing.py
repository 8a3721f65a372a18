"""The bearing friction alone, driven by a prescribed motion (:class:`BearingFriction`),
and the hysteresis loops of Figs. 8-9 it draws (:func:`hysteresis_loop`)."""
from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import (BasicVector_, LeafSystem_)
from pydrake.systems.scalar_conversion import TemplateSystem

from ..params import resolve_params

from .friction import (FrictionMemory, declare_friction_events, make_friction,
                       witnesses_with_accuracy)


@TemplateSystem.define("BearingFriction_")
def BearingFriction_(T):

    class Impl(LeafSystem_[T]):
        """The bearing friction alone, driven by a prescribed motion.

        For studying the models (Figs. 8-9 hysteresis loops, the
        hybrid/continuous cross-check): the same model objects the rotor
        uses, hosted on their own. With ``"hybrid"`` the block has no
        continuous state, and Drake's simulator does not integrate a diagram
        without any: it steps from event to event. Give the diagram events
        (a log sink with a publish period) or continuous states that keep
        the steps below half the motion's shortest period, or reversals
        between steps go unseen.

        .. pydrake_system::

            name: BearingFriction
            input_ports:
            - motion
            output_ports:
            - torque
            - reversals (hybrid only)
            - memory (hybrid only)

        Ports (SI): ``motion`` ``[beta, beta']`` (rad, rad/s); ``torque`` T
        (N m); ``reversals`` the count of reversals so far; ``memory`` the
        hybrid model's :data:`FrictionMemory`, its discrete state as it is
        (nothing flows through it). Beside a rotor built with
        ``friction_memory="input"`` it is the reversal memory that lets the
        rotor's continuous part compile to C++ while Python runs only for the
        witness and at reversals
        (:func:`gree_drake.diagram.build.build_gree_diagram`, ``execution="compiled"``).

        Parameters
        ----------
        params : GreeParams, optional
            Tables 1-2 by default (SI).
        friction : {'hybrid', 'dahl', 'linear', 'none'}
            The model (as ``ModelOptions.friction``).
        """

        def _construct(self, params=None, friction: str = "hybrid",
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = resolve_params(params)
            self._kind = friction
            self._model = make_friction(friction, self._params)
            self._in = self.DeclareVectorInputPort("motion", 2)
            nz = self._model.num_states
            if nz:
                self.DeclareContinuousState(BasicVector_[T](
                    np.array(self._model.initial_state(), float)))
            self._mem, self._witnesses = declare_friction_events(
                self, T, self._model, self._motion, slice(0, nz))
            self.DeclareVectorOutputPort(
                "torque", 1, self._calc_torque,
                prerequisites_of_calc={self.all_state_ticket(), self._in.ticket()})
            if self._mem is not None:
                self.DeclareVectorOutputPort(
                    "reversals", 1, self._calc_reversals,
                    prerequisites_of_calc={self.xd_ticket()})
                self.DeclareStateOutputPort("memory", self._mem)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._kind, converter=converter)

        @property
        def model(self):
            return self._model

        def _motion(self, context):
            m = self._in.Eval(context)
            return m[0], m[1]

        def _memory(self, context):
            if self._mem is None:
                return []
            return context.get_discrete_state(self._mem).CopyToVector()

        def _calc_torque(self, context, output):
            beta, beta_dot = self._motion(context)
            z = context.get_continuous_state_vector().CopyToVector()
            output.SetAtIndex(0, self._model.torque(beta, beta_dot, z,
                                                    self._memory(context)))

        def _calc_reversals(self, context, output):
            output.SetAtIndex(0, FrictionMemory(self._memory(context)).reversals)

        def DoCalcTimeDerivatives(self, context, derivatives):
            if not self._model.num_states:
                return
            beta, beta_dot = self._motion(context)
            z = context.get_continuous_state_vector().CopyToVector()
            derivatives.get_mutable_vector().SetFromVector(np.array(
                self._model.derivatives(beta, beta_dot, z, self._memory(context))))

        def DoGetWitnessFunctions(self, context):
            return witnesses_with_accuracy(context, self._witnesses, self.get_name())

    return Impl


BearingFriction = BearingFriction_[None]


def hysteresis_loop(params=None, amplitude: float = 4e-3, friction: str = "hybrid",
                    f_hz: float = 1.0, cycles: float = 2.0, samples_per_cycle: int = 400,
                    accuracy: float = 1e-10):
    """The friction torque under ``beta = amplitude sin(2 pi f t)`` (Figs. 8-9).

    Returns ``(beta, torque)`` arrays (rad, N m), sampled ``samples_per_cycle``
    times a cycle (the sampling also keeps the simulator's steps short enough
    for the hybrid model's reversals, see :class:`BearingFriction`).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    amplitude : float
        Of ``beta``, rad.
    friction : str
        The model.
    f_hz : float
        Hz.
    cycles : float
        How many.
    samples_per_cycle : int
        Samples a cycle.
    accuracy : float
        The integrator's accuracy.
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Multiplexer, Sine, VectorLogSink

    p = resolve_params(params)
    w = 2 * math.pi * f_hz
    h = 1.0 / (f_hz * samples_per_cycle)
    b = DiagramBuilder()
    sine = b.AddSystem(Sine(amplitude, w, 0.0, 1))
    mux = b.AddSystem(Multiplexer([1, 1]))
    b.Connect(sine.get_output_port(0), mux.get_input_port(0))
    b.Connect(sine.get_output_port(1), mux.get_input_port(1))
    block = b.AddSystem(BearingFriction(p, friction=friction))
    b.Connect(mux.get_output_port(), block.get_input_port())
    logT = b.AddSystem(VectorLogSink(1, h))
    logB = b.AddSystem(VectorLogSink(2, h))
    b.Connect(block.GetOutputPort("torque"), logT.get_input_port())
    b.Connect(mux.get_output_port(), logB.get_input_port())
    sim = Simulator(b.Build())
    sim.get_mutable_context().SetAccuracy(accuracy)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.get_mutable_integrator().set_maximum_step_size(h)
    sim.get_mutable_integrator().request_initial_step_size_target(h)
    sim.AdvanceTo(cycles / f_hz)
    ctx = sim.get_context()
    return logB.FindLog(ctx).data()[0], logT.FindLog(ctx).data()[0]
