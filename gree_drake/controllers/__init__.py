"""Controllers of the GREE loop, the lever-arm compensator, and the one controller factory."""
from .compensator import LeverArmCompensator, LeverArmCompensator_
from .factory import CONTROLLER_KINDS, controller_design, describe, make_controller
from .lead_pid import LeadPid, LeadPid_, LeadPidDesign, LeadSection, design_lead_pid
from .lqg import SampledLqg, sampled_lqg_system
from .pid import Pid, Pid_, PidGains, design_pid

__all__ = ["LeverArmCompensator", "LeverArmCompensator_", "CONTROLLER_KINDS",
           "controller_design", "describe", "make_controller", "LeadPid", "LeadPid_",
           "LeadPidDesign", "LeadSection", "design_lead_pid", "Pid", "Pid_", "PidGains",
           "design_pid", "SampledLqg", "sampled_lqg_system"]
