"""Bearing friction of the optical encoder (Eqs. 8-9): the rotor's seam.

The rotor block asks a friction model for the torque it applies to the rotor
as a function of the encoder angle ``beta = eps - theta1``, its rate and the
model's own continuous state. The torque acts on the rotor in the sense of
increasing ``beta`` (it drags the rotor along with the housing), so the linear
spring is ``T = k (beta - beta_rest)`` with ``dT/dbeta = +k``.

Models here (chosen by name through :func:`make_friction`):

- ``"none"``: no bearing friction (Eq. 7's free rotor).
- ``"linear"``: the spring of Eq. (9), ``T = k (beta - beta_rest)``,
  ``k = Tc / tau_c``; valid for motion small against ``tau_c``.

A model is pure arithmetic on scalars of any Drake scalar type; it declares
how many continuous states it needs (``num_states``) and gives their time
derivatives. Models with memory that changes at events (the hybrid Eq. 8
model) extend this protocol with the rotor's event hooks.
"""
from __future__ import annotations

from dataclasses import dataclass

FRICTION_MODELS = ("none", "linear")


@dataclass(frozen=True)
class NoFriction:
    """No friction torque."""

    name = "none"
    num_states = 0

    def torque(self, beta, beta_dot, z):
        return beta * 0.0

    def derivatives(self, beta, beta_dot, z):
        return []


@dataclass(frozen=True)
class LinearSpringFriction:
    """Eq. (9): ``T = k (beta - beta_rest)``, k in N m/rad, beta_rest in rad."""

    k: float
    beta_rest: float = 0.0
    name = "linear"
    num_states = 0

    def torque(self, beta, beta_dot, z):
        return self.k * (beta - self.beta_rest)

    def derivatives(self, beta, beta_dot, z):
        return []


def make_friction(kind: str, params):
    """The friction model named ``kind`` built from ``params.friction``."""
    from ._common import check_option
    if kind == "none":
        return NoFriction()
    if kind == "linear":
        return LinearSpringFriction(k=params.k,
                                    beta_rest=params.friction.spring_rest_angle)
    check_option("friction", kind, FRICTION_MODELS)
    raise AssertionError(kind)  # a listed model without a constructor
