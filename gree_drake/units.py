"""Unit conversions used where results are reported (SI everywhere else)."""
import math

STANDARD_GRAVITY = 9.80665
"""Standard gravity, m/s^2 (the report's "gravitational constant" g)."""

RAD_TO_MDEG = 180.0 / math.pi * 1e3
"""Millidegrees per radian: results are reported in mdeg."""

SIDEREAL_RATE = 7.2921159e-5
"""The Earth's rotation rate, rad/s: ``2 pi`` over the sidereal day of
86164.0905 s; a sidereal track's elevation rate at most, and what a gyro
reads of the Earth."""

DAY = 86400.0
"""Seconds a day."""
