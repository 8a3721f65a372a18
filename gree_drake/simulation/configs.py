"""The parts of a scenario: its controller, elevation track and vibration (typed
dataclasses, read from and written to YAML field by field)."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field


from ..blocks.sources import ElevationInput
from ..analysis.lqg_design import LqgWeights, design_lqg
from ..controllers.factory import controller_design
from ..controllers.pid import DEFAULT_F_HZ
from ..params import GreeParams
from ..units import SIDEREAL_RATE
from .vibration import SyntheticVibration




@dataclass
class ControllerConfig:
    """``kind``: ``"pid"`` (the report's, Eq. 12), ``"lead_pid"`` (the
    full-model design, :mod:`gree_drake.controllers.lead_pid`) or ``"lqg"``
    (the sampled LQG, :func:`gree_drake.analysis.lqg_design.design_lqg`, with
    the weights ``lqg``); ``f_hz``: Eq. 12's break frequencies, Hz (the PIDs).

    Attributes
    ----------
    kind : {'pid', 'lead_pid', 'lqg'}
        The controller.
    f_hz : list of float
        Eq. 12's break frequencies, Hz.
    lqg : LqgWeights
        The sampled LQG's weights.
    """

    kind: str = "pid"
    f_hz: list[float] = field(default_factory=lambda: list(DEFAULT_F_HZ))
    lqg: LqgWeights = field(default_factory=LqgWeights)

    def design(self, params: GreeParams, eps0: float = 0.0):
        """The design this names, for ``params``; a sampled controller's
        encoder zero is ``eps0`` (rad), where the bearing starts relaxed."""
        if self.kind == "lqg":
            return dataclasses.replace(design_lqg(params, self.lqg), encoder_zero=eps0)
        return controller_design(self.kind, params, self.f_hz)


@dataclass
class TrackConfig:
    """``kind``: ``"constant"`` or ``"sidereal"`` (a celestial track rising at
    :data:`gree_drake.units.SIDEREAL_RATE`); the rest as :class:`gree_drake.blocks.sources.ElevationInput`.

    Attributes
    ----------
    kind : {'constant', 'sidereal'}
        A fixed elevation or a celestial track rising at the sidereal rate.
    elevation_deg : float
        The starting elevation, deg.
    jitter_amplitude : float
        Sinusoidal elevation jitter amplitude, rad.
    jitter_hz : float
        Its frequency, Hz.
    step_amplitude : float
        An elevation step, rad.
    step_time : float
        When it starts, s.
    step_rise_time : float
        Its quintic rise time, s.
    fade_in_time : float
        The jitter faded in over this time, s.
    """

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
    recorded from t = 0); ``extend``: a record that does not cover the run is
    refused (``refuse``), or played past its ends as ``zero`` or ``hold``
    (:data:`~gree_drake.simulation.vibration.EXTEND_MODES`).

    Attributes
    ----------
    kind : {'synthetic', 'file', 'none'}
        The source.
    file : str
        A record's path.
    unit : {'m/s^2', 'g'}
        Its unit.
    extend : {'refuse', 'zero', 'hold'}
        Past its ends.
    fade_in_time : float
        s.
    synthetic : SyntheticVibration
        The synthetic spectrum.
    """

    kind: str = "synthetic"
    file: str = ""
    unit: str = "m/s^2"
    extend: str = "refuse"
    fade_in_time: float = 0.0
    synthetic: SyntheticVibration = field(default_factory=SyntheticVibration)
