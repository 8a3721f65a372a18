"""Closed-loop runs: settings, the simulator and its monitor, vibration, scenarios, outputs.

The names below are imported on first use (a command's ``--help`` loads no Drake)."""
import importlib

_EXPORTS = {"Monitor": "run", "simulate": "run", "SCENARIOS": "scenarios",
            "Scenario": "scenarios", "from_yaml": "scenarios", "from_yaml_string": "scenarios",
            "run_scenario": "scenarios", "scenario": "scenarios",
            "SimulationDivergedError": "settings", "SimulationResult": "settings",
            "SimulationSettings": "settings", "SyntheticVibration": "vibration",
            "VibrationRecord": "vibration", "load_vibration": "vibration"}
__all__ = list(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    try:
        return importlib.import_module(f".{name}", __name__)     # a submodule
    except ModuleNotFoundError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
