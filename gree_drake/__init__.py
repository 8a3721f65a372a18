"""gree-drake: the Gravity Referenced Elevation Encoder (TDA PR 42-113) in Drake.

Quick start::

    from gree_drake import GreeParams, design_pid, build_gree_diagram
    p = GreeParams()                                   # Tables 1-2
    gains = design_pid(p, f_hz=(0.01, 500.0, 500.0))   # Eq. 12
    diagram = build_gree_diagram(p, gains, fidelity="full")
"""
from .params import GreeParams
from .pid import PidGains, design_pid
from .diagram import ModelOptions, build_gree_diagram

__all__ = ["GreeParams", "PidGains", "design_pid", "ModelOptions",
           "build_gree_diagram"]
__version__ = "0.1.0"
