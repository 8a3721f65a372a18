"""Simulation scenarios: the report's Section IV case and what physics makes of it.

A :class:`Scenario` is everything a run needs: parameters (Tables 1-2), model
options, controller, elevation input, vibration input and integration
settings. Built-in scenarios by name (:data:`SCENARIOS`), or YAML (any subset
of the keys; unknown keys and bad values raise ``ValueError`` naming the
field). ``python -m gree_drake.simulate`` writes the resolved scenario next
to its results, so a run can be repeated exactly.
"""
from __future__ import annotations

import dataclasses
import math
import typing
from dataclasses import dataclass, field

from .diagram import ModelOptions
from .simulate import SimulationSettings
from .params import GreeParams, _check_value, _yaml_number, from_dict, to_dict
from .sources import ElevationInput
from .vibration import Mode, SyntheticVibration, UNITS

SIDEREAL_RATE = 7.2921159e-5
"""Earth's rotation rate, rad/s: the fastest elevation rate of a celestial track."""


@dataclass
class ControllerConfig:
    """``kind``: ``"pid"`` (the report's, Eq. 12) or ``"lead_pid"`` (issue 4's
    full-model design); ``f_hz``: Eq. 12's break frequencies, Hz."""

    kind: str = "pid"
    f_hz: list = field(default_factory=lambda: [0.01, 500.0, 500.0])


@dataclass
class TrackConfig:
    """``kind``: ``"constant"`` or ``"sidereal"`` (a celestial track rising at
    :data:`SIDEREAL_RATE`); the rest as :class:`gree_drake.sources.ElevationInput`."""

    kind: str = "constant"
    elevation_deg: float = 45.0
    jitter_amplitude: float = 0.01
    jitter_hz: float = 20.0
    step_amplitude: float = 0.0
    step_time: float = 0.0
    step_rise_time: float = 0.01
    fade_in_time: float = 0.0

    def elevation_input(self) -> ElevationInput:
        return ElevationInput(
            eps0=math.radians(self.elevation_deg),
            rate=SIDEREAL_RATE if self.kind == "sidereal" else 0.0,
            step_amplitude=self.step_amplitude, step_time=self.step_time,
            step_rise_time=self.step_rise_time,
            jitter_amplitude=self.jitter_amplitude, jitter_hz=self.jitter_hz,
            fade_in_time=self.fade_in_time)


@dataclass
class VibrationConfig:
    """``kind``: ``"synthetic"``, ``"file"`` or ``"none"``; ``file`` a CSV/NPZ
    path with ``unit`` (``m/s^2`` or ``g``); ``synthetic`` its spectrum;
    ``fade_in_time`` s: the record is faded in by the quintic window (0: as
    recorded from t = 0)."""

    kind: str = "synthetic"
    file: str = ""
    unit: str = "m/s^2"
    fade_in_time: float = 0.0
    synthetic: SyntheticVibration = field(default_factory=SyntheticVibration)


@dataclass
class Scenario:
    """A complete simulation: see the module docstring."""

    name: str = "custom"
    description: str = ""
    assumptions: list = field(default_factory=list)
    params: GreeParams = field(default_factory=GreeParams)
    model: ModelOptions = field(default_factory=ModelOptions)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    track: TrackConfig = field(default_factory=TrackConfig)
    vibration: VibrationConfig = field(default_factory=VibrationConfig)
    settings: SimulationSettings = field(default_factory=SimulationSettings)

    def validate(self) -> None:
        self.params.validate(prefix="params.")
        try:
            self.model.validate()
        except ValueError as e:
            raise ValueError(f"model.{e}") from None
        if self.controller.kind not in ("pid", "lead_pid"):
            raise ValueError(f"controller.kind: unknown option "
                             f"{self.controller.kind!r} (one of pid, lead_pid)")
        if len(self.controller.f_hz) != 3:
            raise ValueError("controller.f_hz: must hold three frequencies")
        for i, f in enumerate(self.controller.f_hz):
            _check_value(f"controller.f_hz[{i}]", f, "positive")
        if self.track.kind not in ("constant", "sidereal"):
            raise ValueError(f"track.kind: unknown option {self.track.kind!r} "
                             "(one of constant, sidereal)")
        try:
            self.track.elevation_input().validate()
        except ValueError as e:
            raise ValueError(f"track.{str(e).split('elevation.', 1)[-1]}") from None
        if self.vibration.kind not in ("synthetic", "file", "none"):
            raise ValueError(f"vibration.kind: unknown option {self.vibration.kind!r} "
                             "(one of synthetic, file, none)")
        if self.vibration.unit not in UNITS:
            raise ValueError(f"vibration.unit: unknown unit {self.vibration.unit!r} "
                             f"(one of {', '.join(UNITS)})")
        if self.vibration.kind == "file" and not self.vibration.file:
            raise ValueError("vibration.file: needed when vibration.kind is 'file'")
        self.vibration.synthetic.validate()
        self.settings.validate()

    def to_yaml(self) -> str:
        from pydrake.common.yaml import yaml_dump
        return yaml_dump(to_plain(self))


# ---------------------------------------------------------------- built-ins
def _paper() -> Scenario:
    return Scenario(
        name="paper",
        description="Section IV as the report models it: its PID on the reduced "
                    "model, the ideal tilt sensor, hybrid friction, l0 = 1 m, under "
                    "vibration plus 0.01 rad of 20 Hz elevation jitter.",
        assumptions=[
            "the accelerometer reads the gravity-only tilt sin(theta1): it feels no "
            "base or rotor acceleration (ERRATA: a real one would read tens of "
            "degrees of apparent tilt under this jitter)",
            "the reduced model (Fig. 10): static motor and accelerometer; on the full "
            "model the same PID is unstable",
            "acceleration enters only through the rotor's imbalance k_x",
            "vibration is the synthetic default (Fig. 12's record is not published)",
        ],
        model=ModelOptions(fidelity="reduced", sensor="ideal", friction="hybrid"),
        controller=ControllerConfig("pid"),
        track=TrackConfig(kind="constant", elevation_deg=45.0, jitter_amplitude=0.01,
                          jitter_hz=20.0))


def _physical() -> Scenario:
    s = _paper()
    s.name = "physical"
    s.description = ("The same disturbance on the full model with the physical "
                     "sensed tilt, hybrid friction and issue 4's lead PID, reported "
                     "as it comes out.")
    s.assumptions = [
        "the accelerometer senses the specific force at l1 + k1 from the rotor axis "
        "(one-body rotor), including the l0 eps'' of the jitter (16 g tangential)",
        "issue 4's lead PID with lever-arm compensation",
        "the drive amplifier saturates at +/-48 V (the report gives no limit; an "
        "assumption: a common servo rail)",
        "vibration is the synthetic default (Fig. 12's record is not published)",
        "slow to simulate: the stiff loop takes very small steps; the run reports "
        "what it reached when its wall budget ends",
    ]
    s.params.motor.voltage_limit = 48.0
    s.model = ModelOptions(fidelity="full", sensor="physical", friction="hybrid",
                           compensation="lever_arm")
    s.controller = ControllerConfig("lead_pid")
    s.settings.error_bound = 1.0
    s.settings.duration = 0.5           # past the fade-in; the wall budget may end it
    s.settings.max_wall_seconds = 60.0
    # Fade the disturbances in: at full amplitude from t = 0 the physical sensor
    # reads a step of apparent tilt and the PID demands tens of kilovolts.
    s.track.fade_in_time = 0.2
    s.vibration.fade_in_time = 0.2
    s.assumptions.append("jitter and vibration faded in over the first 0.2 s")
    return s


def _realistic() -> Scenario:
    s = _physical()
    s.name = "realistic"
    s.description = ("Full physics under a disturbance a 70-m antenna plausibly "
                     "sees: the synthetic vibration plus elevation jitter of 1 mdeg "
                     "rms at 2 Hz, on a sidereal track.")
    s.assumptions = [
        "elevation jitter 1.41 mdeg amplitude (1 mdeg rms) at 2 Hz: an assumed "
        "figure of a mdeg rms at a few Hz, near the 1-3 Hz structural modes assumed "
        "for the vibration; not a measurement",
        "vibration is the synthetic default, 0.5-1 mg rms per mode (an assumption)",
        "the accelerometer senses the specific force at l1 + k1 (one-body rotor); "
        "issue 4's lead PID with lever-arm compensation; drive limit +/-48 V",
        "slow to simulate (very small steps); the run reports what it reached when "
        "its wall budget ends",
    ]
    s.track = TrackConfig(kind="sidereal", elevation_deg=45.0,
                          jitter_amplitude=math.radians(1.41e-3), jitter_hz=2.0,
                          fade_in_time=0.2)
    s.settings.duration = 1.0
    s.assumptions.append("jitter and vibration faded in over the first 0.2 s")
    s.settings.error_bound = 1.0
    return s


SCENARIOS = {"paper": _paper, "physical": _physical, "realistic": _realistic}


def scenario(name: str) -> Scenario:
    """A built-in scenario by name (a fresh copy)."""
    if name not in SCENARIOS:
        raise ValueError(f"scenario: unknown {name!r} (one of {', '.join(SCENARIOS)})")
    s = SCENARIOS[name]()
    s.validate()
    return s


# ---------------------------------------------------------------- YAML
def to_plain(obj):
    """Dataclasses as nested dicts/lists of plain values (YAML-ready)."""
    if isinstance(obj, GreeParams):
        d = to_dict(obj)
        return d
    if dataclasses.is_dataclass(obj):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list):
        return [to_plain(v) for v in obj]
    return obj


def _build(cls, data, prefix):
    if cls is GreeParams:
        try:
            return from_dict(data if data is not None else {})
        except ValueError as e:
            raise ValueError(f"{prefix}{e}") from None
    if not isinstance(data, dict):
        raise ValueError(f"{prefix.rstrip('.') or 'scenario'}: must be a mapping "
                         f"(got {type(data).__name__})")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ValueError(f"{prefix}{unknown[0]}: unknown key (allowed: "
                         f"{', '.join(fields)})")
    base = cls()
    kwargs = {}
    for name, value in data.items():
        path = prefix + name
        default = getattr(base, name)
        hint = hints[name]
        if dataclasses.is_dataclass(default):
            kwargs[name] = _build(type(default), value, path + ".")
        elif isinstance(default, list):
            if not isinstance(value, list):
                raise ValueError(f"{path}: must be a list (got {value!r})")
            if name == "modes":
                kwargs[name] = [_build(Mode, v, f"{path}[{i}].")
                                for i, v in enumerate(value)]
            elif name == "f_hz":
                kwargs[name] = [_check_value(f"{path}[{i}]", _yaml_number(v), "real")
                                for i, v in enumerate(value)]
            else:
                kwargs[name] = [str(v) for v in value]
        elif hint is str or isinstance(default, str):
            if not isinstance(value, str):
                raise ValueError(f"{path}: must be text (got {value!r})")
            kwargs[name] = value
        elif hint is bool or isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError(f"{path}: must be true or false (got {value!r})")
            kwargs[name] = value
        elif hint is int or (isinstance(default, int) and not isinstance(default, bool)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{path}: must be a whole number (got {value!r})")
            kwargs[name] = value
        else:
            kwargs[name] = _check_value(path, _yaml_number(value), "real")
    return cls(**kwargs)


def from_yaml_string(text: str, base: str | None = None) -> Scenario:
    """A scenario from YAML; with ``base`` (a built-in name, or the YAML's own
    ``name`` if it is one) the YAML's keys override that scenario's."""
    from pydrake.common.yaml import yaml_load
    try:
        data = yaml_load(data=text) if text.strip() else {}
    except Exception as e:
        raise ValueError(f"config: not valid YAML: {e}") from None
    data = data or {}
    if not isinstance(data, dict):
        raise ValueError("config: must be a mapping of keys to values")
    base = base or (data.get("name") if data.get("name") in SCENARIOS else None)
    merged = _merge(to_plain(scenario(base)), data) if base else data
    s = _build(Scenario, merged, "")
    s.validate()
    return s


def from_yaml(path, base: str | None = None) -> Scenario:
    with open(path, encoding="utf-8") as f:
        return from_yaml_string(f.read(), base)


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out
