"""Closed-loop runs: settings, the simulator and its monitor, vibration, scenarios, outputs."""
from .run import Monitor, simulate
from .scenarios import SCENARIOS, Scenario, from_yaml, from_yaml_string, run_scenario, scenario
from .settings import SimulationDivergedError, SimulationResult, SimulationSettings
from .vibration import SyntheticVibration, VibrationRecord, load_vibration

__all__ = ["Monitor", "simulate", "SCENARIOS", "Scenario", "from_yaml", "from_yaml_string",
           "run_scenario", "scenario", "SimulationDivergedError", "SimulationResult",
           "SimulationSettings", "SyntheticVibration", "VibrationRecord", "load_vibration"]
