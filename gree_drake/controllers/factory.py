"""The one controller factory: a design or a controller System from what a user names.

Each controller is one concept with one face: a design object (``PidGains``,
``LeadPidDesign``, ``SampledLqg``) that can ``realize()`` its Drake system and
``describe()`` itself, and has a ``kind``; the realized systems describe
themselves too. Adding a controller is its module plus one line of
:data:`DESIGNS` (or, for a design that needs the linearized plant, of the
scenario's designer, as the sampled LQG's).
"""
from __future__ import annotations

from ..params import GreeParams
from ..validation import check_option
from .lead_pid import design_lead_pid
from .pid import DEFAULT_F_HZ, PidGains, design_pid

#: The controllers designed from the parameters alone: kind -> ``design(params, f_hz)``.
DESIGNS = {"pid": design_pid, "lead_pid": design_lead_pid}

#: The controller kinds a scenario or a study names: :data:`DESIGNS`, and the
#: sampled LQG, designed on the linearized plant
#: (:func:`gree_drake.analysis.lqg_design.design_lqg`, a layer above this one).
CONTROLLER_KINDS = (*DESIGNS, "lqg")



def controller_design(kind: str = "pid", params: GreeParams | None = None,
                      f_hz=DEFAULT_F_HZ):
    """The design of the kind named: the report's PID (Eq. 12, ``PidGains``)
    or the lead PID (``LeadPidDesign``), at break frequencies ``f_hz`` (Hz).

    Parameters
    ----------
    kind : {'pid', 'lead_pid'}
        The report's PID or the lead PID.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    f_hz : 3 floats
        Eq. 12's closed-loop break frequencies, Hz.

    Returns
    -------
    PidGains or LeadPidDesign
    """
    check_option("controller.kind", kind, CONTROLLER_KINDS)
    if kind not in DESIGNS:
        raise ValueError(f"controller.kind: {kind!r} is designed on the linearized plant, "
                         "gree_drake.analysis.lqg_design.design_lqg (layers above this one)")
    return DESIGNS[kind](params, f_hz)


class _NoController:
    """The open loop's controller: none (``build_gree_diagram`` exports the
    motor's voltage command as an input)."""

    def describe(self) -> str:
        return "no controller (the loop open at the motor's voltage command)"

    def __repr__(self):
        return "NO_CONTROLLER"


#: Build the plant with the loop open: no controller.
NO_CONTROLLER = _NoController()


def default_controller(fidelity: str = "full") -> str:
    """The controller a GREE gets when none is named: one whose loop is
    stable on the model of ``fidelity``. The lead PID on the full model
    (the report's PID destabilizes it), the report's PID on the reduced
    model it was designed for. Both :func:`~gree_drake.diagram.build.build_gree_diagram`
    and :func:`~gree_drake.simulation.run.simulate` use it; ``"pid"`` names
    the report's PID anywhere.

    Parameters
    ----------
    fidelity : {'full', 'reduced'}
        The model's fidelity (``ModelOptions.fidelity``).

    Returns
    -------
    str
        A kind of :data:`CONTROLLER_KINDS`.
    """
    return "lead_pid" if fidelity == "full" else "pid"


def make_controller(params: GreeParams | None = None, controller=None):
    """A controller System from a spec: ``None`` (the report's PID, Eq. 12),
    a kind of :data:`CONTROLLER_KINDS` (its default design), ``PidGains`` or a
    3-tuple, a :class:`LeadPidDesign`, a :class:`~gree_drake.controllers.lqg.SampledLqg`
    (its discrete realization), or a System (returned as it is).

    Parameters
    ----------
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    controller : optional
        The spec (see above); default the report's PID.

    Returns
    -------
    System
        The controller.
    """
    if controller is None:
        controller = "pid"
    if isinstance(controller, str):
        controller = controller_design(controller, params)
    elif isinstance(controller, (tuple, list)) and not hasattr(controller, "realize"):
        if len(controller) != 3:
            raise ValueError(f"controller: a tuple is the report's PID gains b1, b0, "
                             f"b_minus1 (got {len(controller)} values)")
        controller = PidGains(*controller)
    if controller is NO_CONTROLLER:
        return controller
    if hasattr(controller, "realize"):
        return controller.realize()
    if not hasattr(controller, "num_input_ports"):
        raise TypeError(f"controller: must be a kind ({', '.join(CONTROLLER_KINDS)}), a "
                        f"design, PID gains or a Drake System (got "
                        f"{type(controller).__name__} {controller!r})")
    return controller


def describe(controller) -> str:
    """One line naming a controller and its gains: its own ``describe()``
    (every design and realized controller of this package has one), else
    its type's name (a user's System).

    Parameters
    ----------
    controller : System or design
        A controller or its design.
    """
    own = getattr(controller, "describe", None)
    return own() if callable(own) else type(controller).__name__
