"""Input sources for the GREE diagram: the elevation trajectory."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from .params import _check_value


@dataclass
class ElevationInput:
    """Elevation ``eps(t) = eps0 + rate t + step(t) + A sin(2 pi f t + phase)``.

    - ``eps0`` rad, ``rate`` rad/s (a constant track rate; 0: constant);
    - ``step_amplitude`` rad, starting at ``step_time`` s and rising over
      ``step_rise_time`` s along the quintic ``10 u^3 - 15 u^4 + 6 u^5``
      (continuous rate and acceleration, zero at both ends);
    - jitter ``jitter_amplitude`` A rad at ``jitter_hz`` f Hz,
      ``jitter_phase`` rad, faded in over ``fade_in_time`` s by the quintic
      window ``w(t)`` (0: at full amplitude from t = 0, a jump in the rate).
    """

    eps0: float = math.radians(45.0)
    rate: float = 0.0
    step_amplitude: float = 0.0
    step_time: float = 0.0
    step_rise_time: float = 0.01
    jitter_amplitude: float = 1e-4
    jitter_hz: float = 20.0
    jitter_phase: float = 0.0
    fade_in_time: float = 0.0

    def validate(self) -> None:
        for name, rule in (("eps0", "real"), ("rate", "real"),
                           ("step_amplitude", "real"), ("step_time", "nonnegative"),
                           ("step_rise_time", "positive"),
                           ("jitter_amplitude", "nonnegative"),
                           ("jitter_hz", "positive"), ("jitter_phase", "real"),
                           ("fade_in_time", "nonnegative")):
            _check_value(f"elevation.{name}", getattr(self, name), rule)

    def at(self, t: float) -> np.ndarray:
        """``[eps, eps', eps'']`` at time ``t`` (rad, rad/s, rad/s^2)."""
        e = self.eps0 + self.rate * t
        ed, edd = self.rate, 0.0
        if self.step_amplitude and t > self.step_time:
            u = min((t - self.step_time) / self.step_rise_time, 1.0)
            S, Tr = self.step_amplitude, self.step_rise_time
            e += S * (10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5)
            if u < 1.0:
                ed += S * (30 * u ** 2 - 60 * u ** 3 + 30 * u ** 4) / Tr
                edd += S * (60 * u - 180 * u ** 2 + 120 * u ** 3) / Tr ** 2
        if self.jitter_amplitude:
            w = 2 * math.pi * self.jitter_hz
            ph = w * t + self.jitter_phase
            A = self.jitter_amplitude
            win, wd, wdd = fade_window(t, self.fade_in_time)
            sn, cs = math.sin(ph), math.cos(ph)
            e += A * win * sn
            ed += A * (wd * sn + win * w * cs)
            edd += A * (wdd * sn + 2 * wd * w * cs - win * w * w * sn)
        return np.array([e, ed, edd])


def fade_window(t: float, T: float):
    """The quintic fade-in ``w(t)`` over ``[0, T]`` and its two derivatives
    (``w = 1`` for ``T = 0`` or ``t >= T``)."""
    if T <= 0 or t >= T:
        return 1.0, 0.0, 0.0
    if t <= 0:
        return 0.0, 0.0, 0.0
    u = t / T
    return (10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5,
            (30 * u ** 2 - 60 * u ** 3 + 30 * u ** 4) / T,
            (60 * u - 180 * u ** 2 + 120 * u ** 3) / T ** 2)


@TemplateSystem.define("ElevationSource_")
def ElevationSource_(T):

    class Impl(LeafSystem_[T]):
        """The elevation trajectory of an :class:`ElevationInput` as a source.

        .. pydrake_system::

            name: ElevationSource
            output_ports:
            - elevation

        ``elevation`` is ``[eps, eps', eps'']`` (rad, rad/s, rad/s^2), the
        layout of the GREE diagram's ``elevation`` input.
        """

        def _construct(self, elevation: ElevationInput | None = None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._elev = ElevationInput() if elevation is None else elevation
            self._elev.validate()
            self.DeclareVectorOutputPort(
                "elevation", 3, self._calc,
                prerequisites_of_calc={self.time_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._elev, converter=converter)

        def _calc(self, context, output):
            t = context.get_time()
            t = t.value() if hasattr(t, "value") else float(t)
            output.SetFromVector(self._elev.at(t))

    return Impl


ElevationSource = ElevationSource_[None]
