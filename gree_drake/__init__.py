"""gree-drake: the Gravity Referenced Elevation Encoder (TDA PR 42-113) in Drake.

Quick start::

    from gree_drake import GreeParams, ModelOptions, design_pid, build_gree_diagram
    p = GreeParams()                                   # Tables 1-2
    gains = design_pid(p, f_hz=(0.01, 500.0, 500.0))   # Eq. 12
    diagram = build_gree_diagram(p, gains, ModelOptions(fidelity="full"))

The package is laid out by layer (docs/layout.md): ``blocks`` (Fig. 7's
boxes), ``controllers``, ``diagram``, ``analysis``, ``simulation``,
``errors``, ``plots``, ``examples``; each imports only those before it.
"""
from .controllers.lead_pid import LeadPid, LeadPidDesign, design_lead_pid
from .controllers.pid import Pid, PidGains, design_pid
from .diagram.build import (ModelOptions, UnstableLoopWarning, build_gree_diagram,
                            connect_elevation)
from .params import GreeParams

__all__ = ["GreeParams", "PidGains", "Pid", "design_pid", "LeadPid", "LeadPidDesign",
           "design_lead_pid", "ModelOptions", "build_gree_diagram", "connect_elevation",
           "UnstableLoopWarning"]
__version__ = "0.1.0"
