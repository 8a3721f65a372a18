"""gree-drake: the Gravity Referenced Elevation Encoder (TDA PR 42-113) in Drake.

Quick start::

    from gree_drake import GreeParams, build_gree_diagram, design_pid
    p = GreeParams()                                   # Tables 1-2
    diagram = build_gree_diagram(p)                    # Fig. 7, the lead PID: stable
    gains = design_pid(p, f_hz=(0.01, 500.0, 500.0))   # Eq. 12
    reduced = build_gree_diagram(p, gains, fidelity="reduced")   # Fig. 10

The package is laid out by layer (docs/layout.md): ``blocks`` (Fig. 7's
boxes), ``controllers``, ``diagram``, ``analysis``, ``simulation``,
``error_budget``, ``plots``, ``sweeps``, ``pointing``, ``examples``; each
imports only those before it, and nothing imports the examples. The
names below are imported on first use, so that a command's ``--help`` does
not load Drake.
"""
from .lazy import lazy_namespace

#: Each public name and the module it comes from.
_EXPORTS = {
    "GreeParams": "params",
    "PidGains": "controllers.pid", "Pid": "controllers.pid", "design_pid": "controllers.pid",
    "LeadPid": "controllers.lead_pid", "LeadPidDesign": "controllers.lead_pid",
    "design_lead_pid": "controllers.lead_pid",
    "SampledLqg": "controllers.lqg", "design_lqg": "analysis.lqg_design",
    "LqgWeights": "analysis.lqg_design",
    "ModelOptions": "diagram.build", "build_gree_diagram": "diagram.build",
    "connect_elevation": "diagram.elevation", "UnstableLoopWarning": "diagram.stability",
    "set_rest_state": "diagram.rest", "RestStateWarning": "diagram.rest",
}
__all__ = list(_EXPORTS)
__version__ = "0.1.0"


__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
