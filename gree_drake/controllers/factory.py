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
#: (:func:`gree_drake.analysis.sampled.design_lqg`, a layer above this one).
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
                         "gree_drake.analysis.sampled.design_lqg (layers above this one)")
    return DESIGNS[kind](params, f_hz)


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
        controller = PidGains(*controller)
    return controller.realize() if hasattr(controller, "realize") else controller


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
