"""How the GREE is modelled: :class:`ModelOptions`, the one place its options are documented,
and the values each takes."""
from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass


from ..blocks.friction import FRICTION_MODELS
from ..blocks.rotor import ROTOR_MODELS, SENSOR_MODELS
from ..geometry import MOUNT_FORMS
from ..validation import POSITIVE, check_instance, check_option, check_value


FIDELITIES = ("reduced", "full")
BACK_EMF_MODELS = ("relative", "absolute")
COMPENSATIONS = ("none", "lever_arm")

#: Every model option with a fixed set of values, and those values.
OPTION_VALUES = {"fidelity": FIDELITIES, "sensor": SENSOR_MODELS,
                 "back_emf": BACK_EMF_MODELS, "friction": FRICTION_MODELS,
                 "bodies": ROTOR_MODELS, "compensation": COMPENSATIONS,
                 "mount": MOUNT_FORMS}

#: ``fidelity`` -> each block's ``dynamics``: the one table from the model's
#: words to the blocks' (the two-body rotor's accelerometer is its rebalance
#: servo whatever the fidelity says, which it requires to be full).
BLOCK_DYNAMICS = {"full": {"motor": "inductive", "accelerometer": "second_order"},
                  "reduced": {"motor": "static", "accelerometer": "ideal"}}


class Execution(str, enum.Enum):
    """How the GREE diagram's blocks run (``build_gree_diagram(execution=...)``).

    ``PYTHON`` (``"python"``): the Python blocks themselves. ``COMPILED``
    (``"compiled"``): each block compiled to Drake C++ primitives from the
    Python block (:func:`gree_drake.diagram.compile.compiled`).
    ``MONOLITHIC`` (``"monolithic"``): the whole continuous loop one C++
    ``SymbolicVectorSystem``. A plain string of the value is accepted
    wherever an ``Execution`` is.
    """

    PYTHON = "python"
    COMPILED = "compiled"
    MONOLITHIC = "monolithic"

    @classmethod
    def of(cls, value, field: str = "execution") -> "Execution":
        """``value`` as an ``Execution``; anything else refused naming ``field``."""
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"{field}: unknown option {value!r} (one of "
                             f"{', '.join(repr(e.value) for e in cls)})") from None


@dataclass(frozen=True)
class ModelOptions:
    """How the GREE is modelled: the diagram's model options, documented here only.

    Immutable, and checked when made: an instance is always a valid set (a
    rule broken is a ``ValueError`` naming the option and the rule), so
    nothing downstream checks it again; :meth:`with_changes` makes another.

    ``fidelity``
        ``"full"`` (default): Fig. 7, the motor's L/R pole and back EMF, the
        accelerometer's double pole at its break frequency. ``"reduced"``:
        Fig. 10, the motor as the static gain ``k_tau/R`` with its back EMF as
        damping, the accelerometer as the static gain SF.
    ``sensor``
        ``"ideal"`` (default): the report's gravity-only tilt ``sin(theta1)``.
        ``"physical"``: the specific force at the accelerometer's place,
        ``L = l1 + k1`` off the rotor axis
        (:func:`gree_drake.blocks.rotor.sensed_tilt`): it also senses base
        acceleration and ``L theta1''/g``, so the loop is blind at
        ``sqrt(g/L)``. Needs ``fidelity="full"`` (with a static motor and
        sensor the ``theta1''`` term closes an algebraic loop).
    ``back_emf``
        ``"relative"`` (default): the stator sits on the GREE housing, so the
        back EMF comes from the rotor's speed relative to it, ``theta1' -
        eps'``. ``"absolute"``: the report's Eq. (6) and Fig. 7 (``k_v s
        theta``), EMF from ``theta1'``; Eq. (11) holds exactly only with it.
    ``friction``
        The bearing (:mod:`gree_drake.blocks.friction`): ``"linear"``
        (default, Eq. 9's spring), ``"dahl"`` (continuous, material factor
        ``i``), ``"hybrid"`` (Eq. 8 with reversal memory and witness events;
        not linearizable), ``"none"``.
    ``bodies``
        The rotor's bodies: ``"one_body"`` (default): Eq. (4b), the pendulum locked. ``"two_body"``:
        Eqs. (4a)-(4b) with the accelerometer's pendulum and its rebalance
        servo; needs ``fidelity="full"`` and ``sensor="physical"``.
    ``compensation``
        ``"none"`` (default) or ``"lever_arm"``: subtract the rotor's
        estimated angular acceleration from the sensed tilt
        (:class:`gree_drake.controllers.compensator.LeverArmCompensator`);
        needs ``sensor="physical"``. ``compensation_gain`` (kappa, > 0,
        default 1) scales the estimate: kappa < 1 under-subtracts on purpose,
        so that a model error cannot flip the sign of what remains.
    ``mount``
        How the elevation's motion moves the rotor axis
        (:mod:`gree_drake.geometry`): ``"rigid"`` (default), a point fixed to
        the reflector at ``params.mass.l0`` and ``mass.mount_angle``, which
        turns with it; ``"eq5_printed"``: the report's Eq. (5) as printed,
        whose (5b) turns the other way (docs/errata.md), to reproduce the
        report; for the report's geometry only (``mass.mount_angle = -pi/2``,
        refused otherwise when the diagram is built).

    Attributes
    ----------
    fidelity : {'full', 'reduced'}
        Fig. 7 or Fig. 10 (above).
    sensor : {'ideal', 'physical'}
        What the accelerometer senses.
    back_emf : {'relative', 'absolute'}
        Where the back EMF comes from.
    friction : {'linear', 'dahl', 'hybrid', 'none'}
        The bearing.
    bodies : {'one_body', 'two_body'}
        The rotor's bodies.
    compensation : {'none', 'lever_arm'}
        Lever-arm compensation.
    compensation_gain : float
        kappa, > 0.
    mount : {'rigid', 'eq5_printed'}
        The mount kinematics.
    """

    fidelity: str = "full"
    sensor: str = "ideal"
    back_emf: str = "relative"
    friction: str = "linear"
    bodies: str = "one_body"
    compensation: str = "none"
    compensation_gain: float = 1.0
    mount: str = "rigid"

    def __post_init__(self):
        self.validate()

    def validate(self) -> None:
        """Refuse a value outside its option's set or a combination that breaks a
        rule (run when made)."""
        for name, allowed in OPTION_VALUES.items():
            check_option(name, getattr(self, name), allowed)
        check_value("compensation_gain", self.compensation_gain, POSITIVE)
        if self.fidelity == "reduced" and self.sensor == "physical":
            raise ValueError(
                "sensor: 'physical' needs fidelity='full' (with the reduced "
                "model's static motor and accelerometer, the sensed "
                "L theta1''/g term closes an algebraic loop)")
        if self.bodies == "two_body" and (self.fidelity != "full"
                                         or self.sensor != "physical"):
            raise ValueError(
                "bodies: 'two_body' models the accelerometer's own pendulum and "
                "servo, so it needs fidelity='full' and sensor='physical'")
        if self.compensation != "none" and self.sensor != "physical":
            raise ValueError(
                "compensation: 'lever_arm' removes what the physical sensor "
                "senses of the rotor's acceleration; it needs sensor='physical'")

    def block_arguments(self) -> dict:
        """``{block: {argument: value}}``: what each block of the diagram is
        built with, from these options (the one place the model's words become
        the blocks')."""
        two_body = self.bodies == "two_body"
        dyn = BLOCK_DYNAMICS[self.fidelity]
        return {"rotor": dict(friction=self.friction, sensor=self.sensor, bodies=self.bodies),
                "motor": dict(dynamics=dyn["motor"]),
                "mount": dict(form=self.mount),
                "accelerometer": dict(dynamics="rebalance" if two_body
                                      else dyn["accelerometer"])}

    def with_changes(self, **changes) -> "ModelOptions":
        """A copy with ``changes`` (checked as a whole); an unknown name is refused.

        Parameters
        ----------
        **changes
            Fields by name.
        """
        names = [f.name for f in dataclasses.fields(self)]
        for k in changes:
            if k not in names:
                raise ValueError(f"{k}: not a model option (one of {', '.join(names)})")
        return dataclasses.replace(self, **changes)

    def linear_twin(self) -> "ModelOptions":
        """These options with the hybrid bearing as its small-motion spring
        (Eq. 9, ``friction="linear"``: the stuck regime, its slope at a
        reversal), which a linearization can take; the same options for any
        other friction. The one place that choice is made."""
        return self.with_changes(friction="linear") if self.friction == "hybrid" else self

    def continuous_twin(self) -> "ModelOptions":
        """These options with the hybrid bearing as its continuous Dahl form
        (Eq. 8 with ``i = 1``, ``friction="dahl"``), which C++ can run whole
        and which is the same equation between reversals; the same options for
        any other friction."""
        return self.with_changes(friction="dahl") if self.friction == "hybrid" else self


def resolve_options(options: ModelOptions | None) -> ModelOptions:
    """``options`` as given (None: the defaults); anything but a
    :class:`ModelOptions` refused naming the argument.

    Parameters
    ----------
    options : ModelOptions or None
        The options.
    """
    if options is None:
        return ModelOptions()
    return check_instance("options", options, ModelOptions, " (or the options as keywords)")


def as_built(**changes) -> ModelOptions:
    """The GREE as it would be built: the full model (Fig. 7), the physical
    sensor and the hybrid bearing, with ``changes`` (a fresh copy each call).

    Parameters
    ----------
    **changes
        Any :class:`ModelOptions` field (``friction="linear"``: the bearing as
        its small-motion spring, the stuck regime of a linear analysis;
        ``"none"``: sliding).
    """
    return ModelOptions(fidelity="full", sensor="physical", friction="hybrid").with_changes(
        **changes)
