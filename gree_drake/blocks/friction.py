"""Bearing friction of the optical encoder (Eqs. 8-9, Figs. 8-9).

The friction torque acts on the rotor as a function of the encoder angle
``beta = eps - theta1`` and its rate, in the sense of increasing ``beta``
(it drags the rotor along with the housing). Models, chosen by name with
:func:`make_friction`:

``"none"``
    No bearing friction (Eq. 7's free rotor).

``"linear"``
    Eq. (9): ``T = k (beta - beta_rest)``, ``k = Tc / tau_c``. Valid only for
    motion small against ``tau_c``.

``"dahl"``
    Continuous Dahl model (Fig. 8), the torque a continuous state::

        dT/dt = (Tc/tau_c) beta' (1 - sgn(beta') T/Tc)^i

    ``i`` the material factor (``params.friction.material_factor >= 1``).
    For ``i = 1`` this is ``dT/dt = (Tc beta' - T |beta'|) / tau_c``, which
    integrates to Eq. (8) exactly (docs/errata.md). Only continuous state, so a
    diagram with it can be linearized; at rest (``beta' = 0``, ``T = 0``)
    its linearization is the spring ``k = Tc/tau_c`` of Eq. (9).

``"hybrid"``
    Eq. (8) with reversal memory, the reversals found by a Drake witness
    function (:class:`HybridDahlFriction` says how, and what it needs of
    the integrator).

A model is arithmetic on scalars of any Drake scalar type; hosts (the rotor,
:class:`BearingFriction`) give it its continuous states ``z`` and its
memory, and :func:`declare_friction_events` declares its events on them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.containers import namedview
from pydrake.math import exp
from pydrake.systems.framework import (UnrestrictedUpdateEvent_, WitnessFunctionDirection)

from pydrake.symbolic import Expression

from ..scalar import absolute, clamp_nonnegative, sign, where
from ..validation import check_option

FRICTION_MODELS = ("none", "linear", "dahl", "hybrid")

#: The hybrid model's memory (a discrete state vector): the encoder angle at
#: the last reversal (rad), the torque there (N m), the direction of motion
#: since (+1, -1; 0 at rest) and the count of reversals.
FrictionMemory = namedview("FrictionMemory",
                           ["beta_rev", "T0", "direction", "reversals"])
# Its indices, for the hot path (a view per call costs more than the torque).
_BETA_REV, _T0, _DIR, _COUNT = (FrictionMemory.get_fields().index(f) for f in
                                ("beta_rev", "T0", "direction", "reversals"))


class _Model:
    """No states, no memory, no events (the defaults of the protocol)."""

    num_states = 0
    num_memory = 0
    state_names = ()

    def initial_state(self):
        return []

    def initial_memory(self):
        return []

    def derivatives(self, beta, beta_dot, z, mem):
        return []


@dataclass(frozen=True)
class NoFriction(_Model):
    """No friction torque."""

    name = "none"

    def torque(self, beta, beta_dot, z, mem):
        return beta * 0.0


@dataclass(frozen=True)
class LinearSpringFriction(_Model):
    """Eq. (9): ``T = k (beta - beta_rest)``, k in N m/rad, beta_rest in rad.

    Attributes
    ----------
    k : float
        Stiffness, N m/rad.
    beta_rest : float
        Where it is relaxed, rad.
    """

    k: float
    beta_rest: float = 0.0
    name = "linear"

    def torque(self, beta, beta_dot, z, mem):
        return self.k * (beta - self.beta_rest)


@dataclass(frozen=True)
class DahlFriction(_Model):
    """Continuous Dahl model with material factor ``i`` (Fig. 8).

    ``Tc`` N m, ``tau_c`` rad, ``i >= 1``, ``T_init`` N m.

    Attributes
    ----------
    Tc : float
        Coulomb torque, N m.
    tau_c : float
        Spatial constant, rad.
    i : float
        Material factor (Fig. 8), >= 1.
    T_init : float
        Starting torque, N m.
    """

    Tc: float
    tau_c: float
    i: float = 1.0
    T_init: float = 0.0
    name = "dahl"
    num_states = 1
    state_names = ("friction_torque",)

    def initial_state(self):
        return [self.T_init]

    def torque(self, beta, beta_dot, z, mem):
        return z[0]

    def derivatives(self, beta, beta_dot, z, mem):
        T = z[0]
        if self.i == 1.0:
            return [(self.Tc * beta_dot - T * absolute(beta_dot)) / self.tau_c]
        base = clamp_nonnegative(1.0 - sign(beta_dot) * T / self.Tc)
        return [self.Tc / self.tau_c * beta_dot * base ** self.i]


@dataclass(frozen=True)
class HybridDahlFriction(_Model):
    """Eq. (8) with reversal memory ``(beta_rev, T0, s)``, ``T0`` the torque at
    the last reversal and ``s = +/-1`` the direction of motion since (``s =
    0``: at rest, not yet moving)::

        T = s Tc + (T0 - s Tc) exp(-|s| |beta - beta_rev| / tau_c)

    (so ``T = T0`` at rest).

    The report prints ``exp(-beta/tau_c)`` with ``beta`` "the angular change
    from the last reversal"; it must be the unsigned excursion
    ``|beta - beta_rev|`` (docs/errata.md). A Drake witness function on the
    relative rate, ``w = s beta' + delta`` (``w = delta - |beta'|`` at
    rest), finds each reversal (``w`` turning non-positive) and an
    unrestricted update resets the memory there: ``beta_rev = beta``,
    ``T0 = T`` (so the torque is continuous), ``s = -s`` (from rest: the
    sign of the rate), and counts the reversals (a start from rest is not
    one). At initialization ``beta_rev`` is the starting angle, ``T0`` the
    starting torque (``params.friction.initial_torque``) and ``s`` the sign
    of the starting rate, or 0 if it is within the deadband.

    Near zero relative rate: ``delta`` is ``params.friction.
    reversal_rate_deadband`` (rad/s, default 1e-7). A reversal is declared
    only once the rate has turned past ``delta`` the other way, so a rate
    dithering within ``+/-delta`` makes no events at all (the torque then
    retraces its current branch, an error of at most ``2 Tc/tau_c`` times the
    dither's excursion), and after each reversal the witness starts at
    ``|beta'| + delta > 0``, so it cannot re-trigger at once. A dither
    larger than ``delta`` is followed reversal by reversal; each costs the
    simulator one event isolation, so the work grows with the number of
    reversals, never without bound. The witness is evaluated at the ends
    of integrator steps: two reversals within one step are not seen (the
    rate has its old sign at both ends), so keep the integrator's maximum
    step below half the period of the fastest relative motion (a host with
    stiff continuous dynamics, like the closed loop, does this by itself;
    :class:`BearingFriction` alone has no state to limit the step).
    The error-controlled integrators need ``context.SetAccuracy(...)`` for
    the witness isolation; :func:`gree_drake.simulation.run.simulate` sets it.

    ``Tc`` N m, ``tau_c`` rad, ``T_init`` N m, ``deadband`` rad/s; the
    memory is a :data:`FrictionMemory`.

    Attributes
    ----------
    Tc : float
        Coulomb torque, N m.
    tau_c : float
        Spatial constant, rad.
    T_init : float
        Starting torque, N m.
    deadband : float
        Reversal deadband of the relative rate, rad/s.
    """

    Tc: float
    tau_c: float
    T_init: float = 0.0
    deadband: float = 1e-7
    name = "hybrid"
    num_memory = 4

    def initial_memory(self):
        return [0.0, self.T_init, 0.0, 0.0]

    def torque(self, beta, beta_dot, z, mem):
        s = mem[_DIR]
        return s * self.Tc + (mem[_T0] - s * self.Tc) * exp(
            -absolute(s) * absolute(beta - mem[_BETA_REV]) / self.tau_c)

    def witness(self, beta_dot, mem):
        """Positive while moving in direction ``s`` (or turned by < deadband);
        at rest (``s = 0``), positive until the rate leaves the deadband."""
        s = mem[_DIR]
        if _value(s) == 0:
            return self.deadband - absolute(beta_dot)
        return s * beta_dot + self.deadband

    def on_reversal(self, beta, beta_dot, z, mem):
        """The memory after a reversal at ``beta`` (any scalar type: the
        friction observer compiles it to an Expression)."""
        T = self.torque(beta, beta_dot, z, mem)
        s, count = mem[_DIR], mem[_COUNT]
        at_rest = _is_zero(s)                          # leaving rest: not a reversal
        return [beta, T, where(at_rest, where(beta_dot > 0, 1.0, -1.0), -s),
                where(at_rest, count, count + 1.0)]

    def on_initialize(self, beta, beta_dot, z, mem):
        s = _sign_of(beta_dot) if abs(_value(beta_dot)) > self.deadband else 0.0
        m = FrictionMemory(mem)
        return [beta, m.T0, s, m.reversals]


def _is_zero(x):
    """``x == 0`` as a bool (float, AutoDiffXd) or a Formula (Expression)."""
    return x == 0 if isinstance(x, Expression) else _value(x) == 0


def count_reversals(rate, deadband: float) -> int:
    """Reversals in a sampled relative rate ``beta'`` (rad/s), by the hybrid
    model's rule (:meth:`HybridDahlFriction.witness`): motion starts once the
    rate leaves ``+/- deadband`` (not a reversal), and a reversal is counted
    each time the rate then passes ``deadband`` the other way. Exact for
    reversals further apart than two samples.

    Parameters
    ----------
    rate : array_like
        The logged relative rate ``beta'``, rad/s.
    deadband : float
        The hybrid model's reversal deadband, rad/s.
    """
    s, count = 0.0, 0
    for r in np.asarray(rate, float):
        if s == 0.0:
            if abs(r) > deadband:
                s = 1.0 if r > 0 else -1.0
        elif s * r < -deadband:
            s, count = -s, count + 1
    return count


def _value(x):
    """The float value of a float or AutoDiffXd (events run on values)."""
    return float(x.value()) if hasattr(x, "value") else float(x)


def _sign_of(x) -> float:
    return 1.0 if _value(x) > 0 else -1.0


def make_friction(kind: str, params):
    """The friction model named ``kind`` built from ``params.friction``.

    Parameters
    ----------
    kind : {'hybrid', 'dahl', 'linear', 'none'}
        The model.
    params : GreeParams
        Its ``friction`` group is used.
    """
    check_option("friction", kind, FRICTION_MODELS)
    f = params.friction
    if kind == "none":
        return NoFriction()
    if kind == "linear":
        return LinearSpringFriction(k=params.k, beta_rest=f.spring_rest_angle)
    if kind == "dahl":
        return DahlFriction(Tc=f.Tc, tau_c=f.tau_c, i=f.material_factor,
                            T_init=f.initial_torque)
    return HybridDahlFriction(Tc=f.Tc, tau_c=f.tau_c, T_init=f.initial_torque,
                              deadband=f.reversal_rate_deadband)


def witnesses_with_accuracy(context, witnesses, name: str):
    """``witnesses``, once ``context`` has the accuracy Drake's witness
    isolation needs; else a ``RuntimeError`` saying how to set it (raised at
    the simulator's first step, before any time is spent).

    Parameters
    ----------
    context : Context
        The context Drake asks for witnesses in.
    witnesses : list
        The witness functions.
    name : str
        The system's name, for the message.
    """
    if witnesses and context.get_accuracy() is None:
        raise RuntimeError(
            f"{name}: the hybrid friction's reversals are found by witness functions, "
            "and Drake isolates them only in a context whose accuracy is set: call "
            "simulator.get_mutable_context().SetAccuracy(1e-4) before AdvanceTo "
            "(gree_drake.simulation.run.simulate uses settings.event_accuracy, 1e-4; "
            "it sets the isolation window, 0.01 x accuracy s)")
    return witnesses


def declare_friction_events(system, T, model, motion, z_slice):
    """Declare a friction model's memory and events on a LeafSystem host.

    ``motion(context) -> (beta, beta_dot)`` gives the bearing's motion;
    ``z_slice`` locates the model's continuous states in the host's state;
    ``T`` is the host's scalar type.
    Returns ``(memory_index, witnesses)``: the discrete-state group holding
    the memory (None if the model has none) and the list the host returns
    from ``DoGetWitnessFunctions``.

    Parameters
    ----------
    system : LeafSystem
        The host.
    T : type
        Its scalar type.
    model : FrictionModel
        The friction model.
    motion : callable
        ``motion(context) -> (beta, beta_dot)``.
    z_slice : slice
        Where the friction states sit in the host's continuous state.
    """
    if not model.num_memory:
        return None, []
    index = system.DeclareDiscreteState(np.array(model.initial_memory()))

    def z_of(context):
        return context.get_continuous_state_vector().CopyToVector()[z_slice]

    def write(context, state, fn):
        beta, beta_dot = motion(context)
        mem = context.get_discrete_state(index).CopyToVector()
        new = fn(beta, beta_dot, z_of(context), mem)
        state.get_mutable_discrete_state().get_mutable_vector(index).SetFromVector(
            np.array(new))

    def on_init(context, state):
        write(context, state, model.on_initialize)

    def on_reversal(context, event, state):
        write(context, state, model.on_reversal)

    def calc(context):
        _, beta_dot = motion(context)
        return model.witness(beta_dot, context.get_discrete_state(index).CopyToVector())

    system.DeclareInitializationUnrestrictedUpdateEvent(on_init)
    witness = system.MakeWitnessFunction(
        "bearing reversal", WitnessFunctionDirection.kPositiveThenNonPositive,
        calc, UnrestrictedUpdateEvent_[T](on_reversal))
    return index, [witness]