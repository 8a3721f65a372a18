"""Simulation scenarios: the report's Section IV case and what physics makes of it.

A :class:`Scenario` is everything a run needs: parameters (Tables 1-2), model
options, controller, elevation input, vibration input and integration
settings. Built-in scenarios by name (:data:`SCENARIOS`), or YAML (any subset
of the keys; unknown keys and bad values raise ``ValueError`` naming the
field). ``python -m gree_drake.simulate`` writes the resolved scenario next
to its results, so a run can be repeated exactly.
"""
from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..blocks.sources import fade_window
from ..config import from_mapping, load_yaml_mapping, to_plain, to_yaml
from ..controllers.factory import CONTROLLER_KINDS
from ..diagram.options import ModelOptions, as_built
from ..geometry import check_mount
from ..params import AS_BUILT_MOUNT, AS_BUILT_VOLTAGE_LIMIT, GreeParams
from ..validation import POSITIVE, check_instance, check_option, check_value, check_value_within
from .names import SCENARIO_NAMES
from .run import simulate
from .settings import SimulationDivergedError, SimulationResult, SimulationSettings
from .vibration import (EXTEND_MODES, UNITS, VibrationRecord, extended, load_vibration)
from .configs import ControllerConfig, TrackConfig, VibrationConfig


@dataclass
class Scenario:
    """A complete simulation: see the module docstring.

    Attributes
    ----------
    name : str
        Its name.
    description : str
        One sentence on what it is.
    assumptions : list of str
        What its result rests on (the summary's ``assumptions``).
    params : GreeParams
        Tables 1-2 or the scenario's own.
    model : ModelOptions
        How each block is modelled.
    controller : ControllerConfig
        The controller's kind and design settings.
    track : TrackConfig
        The elevation input.
    vibration : VibrationConfig
        The base vibration.
    settings : SimulationSettings
        Integration, logging, the monitor.
    """

    name: str = "custom"
    description: str = ""
    assumptions: list[str] = field(default_factory=list)
    params: GreeParams = field(default_factory=GreeParams)
    model: ModelOptions = field(default_factory=ModelOptions)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    track: TrackConfig = field(default_factory=TrackConfig)
    vibration: VibrationConfig = field(default_factory=VibrationConfig)
    settings: SimulationSettings = field(default_factory=SimulationSettings)

    def validate(self) -> None:
        self.params.validate(prefix="params.")
        check_instance("model", self.model, ModelOptions)  # checked when it was made
        try:
            check_mount(self.model.mount, self.params.mass.mount_angle)
        except ValueError as e:
            raise ValueError(f"model.{e}") from None
        check_option("controller.kind", self.controller.kind, CONTROLLER_KINDS)
        if len(self.controller.f_hz) != 3:
            raise ValueError("controller.f_hz: must hold three frequencies")
        for i, f in enumerate(self.controller.f_hz):
            check_value(f"controller.f_hz[{i}]", f, POSITIVE)
        try:
            self.controller.lqg.validate()
        except ValueError as e:
            raise ValueError(f"controller.lqg.{e}") from None
        check_option("track.kind", self.track.kind, ("constant", "sidereal"))
        check_value_within("track.elevation_deg", self.track.elevation_deg, "real",
                           -360.0, 360.0, "deg")
        try:
            self.track.elevation_input().validate()
        except ValueError as e:
            raise ValueError(f"track.{str(e).split('elevation.', 1)[-1]}") from None
        check_option("vibration.kind", self.vibration.kind, ("synthetic", "file", "none"))
        if self.vibration.file and self.vibration.kind != "file":
            raise ValueError(f"vibration.file: given ({self.vibration.file!r}) but "
                             f"vibration.kind is {self.vibration.kind!r}; set kind: file")
        check_option("vibration.extend", self.vibration.extend, EXTEND_MODES)
        if self.vibration.extend != "refuse" and self.vibration.kind != "file":
            raise ValueError(f"vibration.extend: {self.vibration.extend!r} is for a "
                             "record (vibration.kind: file)")
        if self.vibration.unit not in UNITS:
            raise ValueError(f"vibration.unit: unknown unit {self.vibration.unit!r} "
                             f"(one of {', '.join(UNITS)})")
        if self.vibration.kind == "file" and not self.vibration.file:
            raise ValueError("vibration.file: needed when vibration.kind is 'file'")
        self.vibration.synthetic.validate()
        self.settings.validate()

    def stated_assumptions(self) -> list:
        """What the run rests on: :attr:`assumptions`, the synthetic
        vibration's only when that is the vibration it runs with, and what
        the vibration is otherwise."""
        v = self.vibration
        out = [a for a in self.assumptions
               if v.kind == "synthetic" or not a.startswith(SYNTHETIC_VIBRATION)]
        if v.kind == "file":
            out.append(f"vibration from the record {v.file} ({v.unit}, past its ends: "
                       f"{v.extend})")
        elif v.kind == "none":
            out.append("no vibration")
        return out

    def to_yaml(self) -> str:
        """The resolved scenario as YAML (``--config`` repeats the run); a
        vibration record's path made absolute, so the file works from anywhere."""
        plain = to_plain(self)
        if self.vibration.file:
            plain["vibration"]["file"] = os.path.abspath(self.vibration.file)
        return to_yaml(plain)

    def vibration_record(self) -> VibrationRecord | None:
        """The vibration record this runs with (None for ``kind: none``): the
        synthetic one covers the run's duration plus two log periods; a
        ``fade_in_time`` fades it in by the quintic window."""
        v, st = self.vibration, self.settings
        if v.kind == "synthetic":
            rec = v.synthetic.record(st.duration + 2 * st.log_period)
        elif v.kind == "file":
            rec = extended(load_vibration(v.file, v.unit), 0.0, st.duration, v.extend)
        else:
            return None
        if v.fade_in_time > 0:
            w = np.array([fade_window(t - rec.t[0], v.fade_in_time)[0] for t in rec.t])
            rec = VibrationRecord(rec.t, rec.ax * w, rec.ay * w, source=rec.source
                                  + f", faded in over {v.fade_in_time:g} s",
                                  extended=rec.extended)
        return rec


# ---------------------------------------------------------------- built-ins
#: How a built-in scenario's assumptions name its synthetic vibration (left
#: out of a run with a record or none: :meth:`Scenario.stated_assumptions`).
SYNTHETIC_VIBRATION = "vibration is the synthetic default"


def _paper() -> Scenario:
    return Scenario(
        name="paper",
        description="Section IV as the report models it: its PID on the reduced "
                    "model, the ideal tilt sensor, hybrid friction, l0 = 1 m, under "
                    "vibration plus 0.01 rad of 20 Hz elevation jitter.",
        assumptions=[
            "the accelerometer reads the gravity-only tilt sin(theta1): it feels no "
            "base or rotor acceleration (docs/errata.md: a real one would read tens of "
            "degrees of apparent tilt under this jitter)",
            "the reduced model (Fig. 10): static motor and accelerometer; on the full "
            "model the same PID is unstable",
            "acceleration enters only through the rotor's imbalance k_x",
            SYNTHETIC_VIBRATION + " (Fig. 12's record is not published)",
        ],
        model=ModelOptions(fidelity="reduced", sensor="ideal", friction="hybrid"),
        controller=ControllerConfig("pid"),
        track=TrackConfig(kind="constant", elevation_deg=45.0, jitter_amplitude=0.01,
                          jitter_hz=20.0),
        # the cheapest setting within 1e-3 mdeg of a tight reference
        # (benchmarks/accuracy.py); a fixed 0.5 ms step errs by 3e-3 mdeg in the
        # first millisecond, where the jitter starts at 1.26 rad/s on a rotor at rest
        settings=SimulationSettings(integrator="bogacki_shampine3", accuracy=1e-5,
                                    max_step=1e-3))


def _physical() -> Scenario:
    s = _paper()
    s.name = "physical"
    s.description = ("The same disturbance on the full model with the physical "
                     "sensed tilt, hybrid friction and the lead PID, reported "
                     "as it comes out.")
    s.assumptions = [
        "the accelerometer senses the specific force at l1 + k1 from the rotor axis "
        "(one-body rotor), including the l0 eps'' of the jitter (16 g tangential)",
        "the lead PID with lever-arm compensation",
        "the drive amplifier saturates at +/-48 V (the report gives no limit; an "
        "assumption: a common servo rail)",
        SYNTHETIC_VIBRATION + " (Fig. 12's record is not published)",
        "the 48 V drive cannot follow this jitter: it sits at its limit and "
        "chatters, and the run stops after one saturation window, saying so",
    ]
    s.params.motor.voltage_limit = AS_BUILT_VOLTAGE_LIMIT
    # error-controlled: the chattering drive shows as the steps it forces
    s.settings = SimulationSettings()
    s.model = as_built(compensation="lever_arm")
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
        SYNTHETIC_VIBRATION + ", 0.5-1 mg rms per mode and 0.5 mg of "
        "wind sway below 0.1 Hz (an assumption); a gravity reference reads "
        "horizontal acceleration as tilt, 1 mg as 57 mdeg",
        "the accelerometer senses the specific force at l1 + k1 = 15 mm (one-body "
        "rotor); the sampled LQG at 2 kHz with its Dahl friction observer "
        "(gree_drake.analysis.lqg_design.design_lqg); drive limit +/-48 V",
        "the GREE mounted 1 cm above the elevation axis (l0 = 0.01 m, mount_angle "
        "+pi/2): at Table 1's 1 m the mount's tangential acceleration leaves the "
        "sampled design no margin, and below the axis its blind frequency falls to 3.1 Hz",
    ]
    s.model = as_built()
    s.controller = ControllerConfig("lqg")
    for name, value in AS_BUILT_MOUNT.items():
        setattr(s.params.mass, name, value)
    s.track = TrackConfig(kind="sidereal", elevation_deg=45.0,
                          jitter_amplitude=math.radians(1.41e-3), jitter_hz=2.0,
                          fade_in_time=0.2)
    s.settings.duration = 1.0
    s.settings.max_wall_seconds = 300.0
    # the cheapest setting within 1 % of a tight reference (benchmarks/accuracy.py):
    # the accelerometer sampled exactly at the controller's rate, which takes its
    # 2 kHz double pole out of the integration, and one step a sample
    s.settings.integrator, s.settings.max_step, s.settings.sensor_substeps = (
        "runge_kutta2", 5e-4, 1)
    s.settings.fixed_step = False
    s.assumptions.append("jitter and vibration faded in over the first 0.2 s")
    s.assumptions.append("one runge_kutta2 step a 2 kHz controller sample, the accelerometer "
                         "sampled exactly (a first-order hold of its tilt); rms and peak "
                         "errors within 1 % of a tight reference (benchmarks/accuracy.py)")
    s.settings.error_bound = 1.0
    # a fixed-step run cannot chatter into ever shorter steps; the window only
    # spaces the monitor's checks (half a window apart)
    s.settings.saturation_window = 0.04
    return s


SCENARIOS = {"paper": _paper, "physical": _physical, "realistic": _realistic}
if tuple(SCENARIOS) != SCENARIO_NAMES:
    raise ImportError("simulation.names.SCENARIO_NAMES: not the scenarios defined here")


def scenario(name: str) -> Scenario:
    """A built-in scenario by name (a fresh copy).

    Parameters
    ----------
    name : {'paper', 'physical', 'realistic'}
        A built-in scenario.

    Returns
    -------
    Scenario
        A fresh, validated copy.
    """
    if not isinstance(name, str) or name not in SCENARIOS:
        raise ValueError(f"scenario: unknown {name!r} (one of {', '.join(SCENARIOS)})")
    s = SCENARIOS[name]()
    s.validate()
    return s


# ---------------------------------------------------------------- YAML
def from_yaml_string(text: str, base: str | None = None,
                     relative_to: str | None = None, where: str = "config") -> Scenario:
    """A scenario from YAML: its keys override those of the built-in scenario
    ``base``, else of the one its ``name`` names, else of ``paper``. A
    ``name`` that is no built-in is refused with the names (a misspelt one
    would otherwise run the bare defaults).

    Parameters
    ----------
    text : str
        Scenario YAML.
    base : str, optional
        The built-in scenario its keys override.
    relative_to : str, optional
        The folder a relative ``vibration.file`` in ``text`` is read from
        (a config file's own folder); default the working directory.
    where : str
        What a YAML error names (the file).

    Returns
    -------
    Scenario
        Validated.
    """
    data = load_yaml_mapping(text, where)
    name = data.get("name")
    if name is not None and not isinstance(name, str):
        raise ValueError(f"name: must be a string, got {type(name).__name__} {name!r}")
    if name is not None and name not in SCENARIOS and base is None:
        raise ValueError(f"name: unknown scenario {name!r} (one of {', '.join(SCENARIOS)}; "
                         "or give the base with --scenario and any name)")
    vib = data.get("vibration")
    if relative_to is not None and isinstance(vib, dict) and isinstance(vib.get("file"), str) \
            and vib["file"] and not os.path.isabs(vib["file"]):
        data = {**data, "vibration": {**vib, "file": os.path.join(relative_to, vib["file"])}}
    merged = merge_mappings(to_plain(scenario(base or name or "paper")), data)
    s = from_mapping(Scenario, merged, "")
    s.validate()
    return s


def from_yaml(path, base: str | None = None) -> Scenario:
    """A scenario from a YAML file (see :func:`from_yaml_string`); a relative
    ``vibration.file`` in it is read from the file's own folder.

    Parameters
    ----------
    path : str
        A scenario YAML file.
    base : str, optional
        The built-in scenario its keys override (default: the one it names, else
        ``paper``).

    Returns
    -------
    Scenario
        Validated.
    """
    from ..files import read_text
    return from_yaml_string(read_text(path, "config"), base, where=path,
                            relative_to=os.path.dirname(os.path.abspath(path)))


def merge_mappings(base: dict, over: dict) -> dict:
    """``base`` with ``over``'s keys on top, nested mappings merged key by key.

    Parameters
    ----------
    base, over : dict
        Mappings.
    """
    out = dict(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge_mappings(out[k], v)
        else:
            out[k] = v
    return out


# ---------------------------------------------------------------- running
def run_scenario(sc: Scenario, progress: bool = False,
                 design_params: GreeParams | None = None,
                 started: float | None = None, vibration=None) -> SimulationResult:
    """Simulate a scenario (already validated); its summary names it.
    ``design_params``: the parameters the controller is designed on, when
    they are not the plant's own (a tolerance study: the parts vary, the
    design made from their nominal values does not); default ``sc.params``.

    Raises :class:`gree_drake.simulation.settings.SimulationDivergedError`
    (with the partial result, also named) if the monitor stops the run,
    ``ValueError`` for bad inputs.

    Parameters
    ----------
    sc : Scenario
        A validated scenario.
    progress : bool
        A progress bar on stderr.
    design_params : GreeParams, optional
        The parameters the controller is designed on (default ``sc.params``).
    started : float, optional
        ``time.monotonic()`` when the wall budget starts (default now: the
        record's loading and the controller's design count).
    vibration : VibrationRecord, optional
        ``sc.vibration_record()`` when it has been built already (a command
        checks it before the run), so that it is not built twice.

    Returns
    -------
    SimulationResult
        Its summary headed by the scenario's name and assumptions.

    Examples
    --------
    >>> from gree_drake.simulation.scenarios import run_scenario, scenario
    >>> sc = scenario("paper")
    >>> sc.settings.duration = 0.05
    >>> r = run_scenario(sc)
    >>> r.summary["status"], round(r.summary["peak_error_mdeg"], 3)
    ('ok', 0.263)
    >>> df = r.to_pandas()                       # the logs by signal name
    """
    started = time.monotonic() if started is None else float(started)
    check_instance("sc", sc, Scenario, " (scenario(name), from_yaml)")
    p = sc.params.copy()
    dp = p if design_params is None else design_params.copy()
    try:
        result = simulate(p, sc.controller.design(dp, sc.track.elevation_input().eps0), sc.model,
                          sc.track.elevation_input(), sc.settings,
                          vibration=sc.vibration_record() if vibration is None else vibration,
                          progress=progress, started=started)
    except SimulationDivergedError as e:
        if e.result is not None:
            e.result.summary = with_scenario(e.result.summary, sc)
        raise
    result.summary = with_scenario(result.summary, sc)
    return result


def with_scenario(summary: dict, sc: Scenario) -> dict:
    """``summary`` headed by the scenario's name, description and assumptions.

    Parameters
    ----------
    summary : dict
        A run's summary.
    sc : Scenario
        Its scenario.
    """
    return {"scenario": sc.name, "description": sc.description,
            "assumptions": sc.stated_assumptions(), **summary}