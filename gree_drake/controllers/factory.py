"""The one controller factory: a design or a controller System from what a user names."""
from __future__ import annotations

from ..params import GreeParams
from ..validation import check_option
from .lead_pid import LeadPid, LeadPidDesign, design_lead_pid
from .lqg import SampledLqg, sampled_lqg_system
from .pid import Pid, PidGains, design_pid

#: The controller kinds a scenario or a study names.
CONTROLLER_KINDS = ("pid", "lead_pid", "lqg")

DEFAULT_F_HZ = (0.01, 500.0, 500.0)
"""Eq. 12's closed-loop break frequencies of the report's design, Hz."""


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
    if kind == "lqg":
        raise ValueError("controller.kind: 'lqg' is designed on the linearized plant, "
                         "gree_drake.analysis.sampled.design_lqg (layers above this one)")
    if kind == "pid":
        return design_pid(params, f_hz)
    return design_lead_pid(params, f_hz)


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
    if isinstance(controller, LeadPidDesign):
        return LeadPid(controller)
    if isinstance(controller, SampledLqg):
        return sampled_lqg_system(controller)
    if isinstance(controller, (PidGains, tuple, list)):
        return Pid(PidGains(*controller))
    return controller


def describe(controller) -> str:
    """One line naming a controller (a System, or a :class:`SampledLqg` design)
    and its gains.

    Parameters
    ----------
    controller : System or SampledLqg
        A controller or its design.
    """
    if isinstance(controller, Pid):
        return "PID " + ", ".join(f"{k}={v:.6g}"
                                  for k, v in controller.gains._asdict().items())
    if isinstance(controller, LeadPid):
        g = controller.design.gains
        leads = "; ".join(f"({z:.6g}, {p:.6g})" for z, p in controller.design.leads)
        return (f"lead PID b1={g.b1:.6g}, b0={g.b0:.6g}, b_minus1={g.b_minus1:.6g}, "
                f"lead (zero, pole) rad/s {leads}")
    if isinstance(controller, SampledLqg):
        return controller.description
    return type(controller).__name__
