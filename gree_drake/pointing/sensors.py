"""The sensors a pointing loop can read, as discrete models at the GREE's
sample period: the GREE as built (its sampled loop, linearized), the gimbal
encoder behind the pointing model, and a rate gyro on the reflector.

Every default and its source is in docs/disturbance.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..validation import check_value

#: The default gyro's datasheet class: a fibre-optic gyro of the KVH DSP-1760
#: class; angle random walk 0.004 deg/sqrt(h) and bias instability 0.05 deg/h
#: as summarized from its datasheet in stored public code (docs/disturbance.md).
GYRO_CLASS = "KVH DSP-1760 class fibre-optic gyro"
GYRO_ARW_DEG_PER_SQRT_H = 0.004
GYRO_BIAS_DEG_PER_H = 0.05
#: The gimbal encoder: 24 bits a turn (an assumption), quantization LSB/sqrt(12).
ENCODER_BITS = 24


@dataclass(frozen=True)
class GyroParams:
    """A rate gyro on the reflector, read as the integral of its rate (the
    angle increments a fibre-optic gyro puts out).

    Attributes
    ----------
    arw : float
        Angle random walk, rad/sqrt(s).
    bias_instability : float
        The bias's standard deviation, rad/s (a Gauss-Markov process).
    bias_time_s : float
        Its correlation time, s.
    angle_noise : float
        White noise on the integrated angle, rad (its output's resolution).
    constant_bias : float
        A rate bias constant over a track, rad/s rms, that the filters do not
        model (0 by default): the turn-on bias, the Earth rate's residual
        after its compensation, and the scale factor's error times the
        track's rate (100 ppm at the sidereal rate is 0.0015 deg/h).
    """

    arw: float = math.radians(GYRO_ARW_DEG_PER_SQRT_H) / 60.0
    bias_instability: float = math.radians(GYRO_BIAS_DEG_PER_H) / 3600.0
    bias_time_s: float = 100.0
    angle_noise: float = 1e-8
    constant_bias: float = 0.0

    def __post_init__(self):
        for name in ("arw", "bias_instability", "bias_time_s", "angle_noise"):
            check_value(f"gyro.{name}", getattr(self, name), "positive")
        check_value("gyro.constant_bias", self.constant_bias, "nonnegative")


@dataclass(frozen=True)
class EncoderParams:
    """The gimbal encoder, behind the pointing model that removes the
    gravity sag it cannot see.

    Attributes
    ----------
    noise : float
        White noise a sample, rad (default 24-bit quantization).
    model_residual : float
        The pointing model's residual in elevation, rad rms, constant over a
        track and unknown to the filters (0 by default: a perfect model).
    """

    noise: float = 2 * math.pi / 2 ** ENCODER_BITS / math.sqrt(12.0)
    model_residual: float = 0.0

    def __post_init__(self):
        check_value("encoder.noise", self.noise, "positive")
        check_value("encoder.model_residual", self.model_residual, "nonnegative")


@dataclass(frozen=True)
class GreeNoise:
    """The GREE's own errors (the report's Section II).

    Attributes
    ----------
    density : float
        White tilt noise, rad/sqrt(Hz) (the report's 0.32 mdeg rms over
        250 Hz).
    drift_q : float
        Bias random walk, rad/sqrt(s) (the report's 27-day drift).
    """

    density: float
    drift_q: float

    @classmethod
    def report(cls) -> "GreeNoise":
        from ..error_budget.drift import BiasDrift
        from ..error_budget.sensor_noise import density_from_rms
        return cls(density=density_from_rms(), drift_q=BiasDrift.fit_to_report().q)

    def __post_init__(self):
        check_value("gree_noise.density", self.density, "nonnegative")
        check_value("gree_noise.drift_q", self.drift_q, "nonnegative")


def gree_loop():
    """The GREE as built, its sampled LQG loop linearized
    (:func:`gree_drake.analysis.sampled_loop.sampled_loop` of the design report's
    parameters)."""
    from ..analysis.lqg_design import design_lqg
    from ..analysis.sampled_loop import sampled_loop
    from ..params import GreeParams
    p = GreeParams.as_built()
    return sampled_loop(design_lqg(p), p)
