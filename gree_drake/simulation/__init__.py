"""Closed-loop runs: settings, the simulator and its monitor, vibration, scenarios, outputs.

The names below are imported on first use (a command's ``--help`` loads no Drake)."""
from ..lazy import lazy_namespace

_EXPORTS = {"Monitor": "run", "simulate": "run", "SCENARIOS": "scenarios",
            "Scenario": "scenarios", "from_yaml": "scenarios", "from_yaml_string": "scenarios",
            "run_scenario": "scenarios", "scenario": "scenarios",
            "SimulationDivergedError": "settings", "SimulationResult": "settings",
            "SimulationSettings": "settings", "SyntheticVibration": "vibration",
            "VibrationRecord": "vibration", "load_vibration": "vibration"}
__all__ = list(_EXPORTS)


__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
