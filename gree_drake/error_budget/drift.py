"""Accelerometer bias drift over days, in slow time (the report's Section II, Fig. 4b).

The report: over 27 days, 0.8 mdeg 3-sigma after detrending, with a trend of
0.2 mdeg. Simulating 27 days at the loop's kHz rates is not the way; the
drift is slow, so it is modelled and sampled on its own clock:

    b(t) = trend t / T + q W(t)

``W`` a standard Wiener process (a random walk), ``q`` in rad/sqrt(s). For a
random walk the expected mean square left after removing the least-squares
line over a record of length ``T`` is ``q^2 T / 15``, so the report's figure
fixes ``q = (0.8 mdeg / 3) / sqrt(T / 15)`` (:meth:`BiasDrift.fit_to_report`).
:func:`allan_deviation` gives the overlapping Allan deviation of a sampled
series; a random walk's is ``q sqrt(tau / 3)``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..units import DAY
from ..validation import check_value

REPORT_RECORD_S = 27 * DAY
REPORT_3SIGMA_RAD = math.radians(0.8e-3)
REPORT_TREND_RAD = math.radians(0.2e-3)


@dataclass
class BiasDrift:
    """``q`` rad/sqrt(s) random walk; ``trend`` rad over ``trend_period`` s.

    Attributes
    ----------
    q : float
        Random walk, rad/sqrt(s).
    trend : float
        rad over ``trend_period``.
    trend_period : float
        s.
    """

    q: float = 0.0
    trend: float = 0.0
    trend_period: float = REPORT_RECORD_S

    @classmethod
    def fit_to_report(cls, record_s: float = REPORT_RECORD_S,
                      three_sigma: float = REPORT_3SIGMA_RAD,
                      trend: float = REPORT_TREND_RAD) -> "BiasDrift":
        """The random walk whose detrended 3-sigma over ``record_s`` is
        ``three_sigma`` (rad) on average, with the report's trend."""
        check_value("record_s", record_s, "positive")
        return cls(q=three_sigma / 3.0 / math.sqrt(record_s / 15.0), trend=trend,
                   trend_period=record_s)

    def sample(self, duration_s: float, dt_s: float, seed: int = 0):
        """``(t, b)``: the bias (rad) every ``dt_s`` s over ``duration_s``, seeded."""
        check_value("duration_s", duration_s, "positive")
        check_value("dt_s", dt_s, "positive")
        n = int(round(duration_s / dt_s)) + 1
        t = np.arange(n) * dt_s
        steps = np.random.default_rng(seed).normal(scale=self.q * math.sqrt(dt_s),
                                                   size=n - 1)
        return t, np.concatenate([[0.0], np.cumsum(steps)]) + self.trend * t / self.trend_period


def detrended(t, x):
    """``x`` less its least-squares line in ``t``.

    Parameters
    ----------
    t, x : array_like
        Times and samples.
    """
    A = np.column_stack([np.ones_like(t), t])
    coef, *_ = np.linalg.lstsq(A, x, rcond=None)
    return x - A @ coef


def allan_deviation(x, dt_s: float, taus_s):
    """Overlapping Allan deviation of samples ``x`` (every ``dt_s`` s) at the
    averaging times ``taus_s`` (whole multiples of ``dt_s``).

    Parameters
    ----------
    x : array_like
        Samples.
    dt_s : float
        Their spacing, s.
    taus_s : array_like
        Averaging times, s.
    """
    x = np.asarray(x, float)
    c = np.concatenate([[0.0], np.cumsum(x)])
    out = []
    for tau in taus_s:
        m = int(round(tau / dt_s))
        if m < 1 or 2 * m >= len(x):
            raise ValueError(f"taus_s: {tau!r} s needs 1 <= tau/dt < len(x)/2")
        avg = (c[m:] - c[:-m]) / m                  # running means over m samples
        d = avg[m:] - avg[:-m]
        out.append(math.sqrt(0.5 * np.mean(d * d)))
    return np.array(out)
