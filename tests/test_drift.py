"""Bias drift in slow time (issue 7, item 1): the 27-day figure and the Allan deviation."""
import math

import numpy as np
import pytest

from gree_drake.error_budget.drift import (REPORT_3SIGMA_RAD, REPORT_RECORD_S, BiasDrift,
                              allan_deviation, detrended)


def test_fitted_drift_reproduces_the_27_day_3_sigma_over_many_seeds():
    """Over 300 seeds the detrended 3-sigma of 27-day records averages to the
    report's 0.8 mdeg within 15 %."""
    d = BiasDrift.fit_to_report()
    dt = 600.0
    three_sigma = []
    for seed in range(300):
        t, b = d.sample(REPORT_RECORD_S, dt, seed=seed)
        three_sigma.append(3 * np.std(detrended(t, b)))
    mean = float(np.mean(three_sigma))
    assert mean == pytest.approx(REPORT_3SIGMA_RAD, rel=0.15)
    # and the report's trend is there before detrending
    t, b = BiasDrift(q=0.0, trend=d.trend).sample(REPORT_RECORD_S, dt)
    assert b[-1] - b[0] == pytest.approx(math.radians(0.2e-3))


def test_random_walk_allan_deviation_is_q_sqrt_tau_over_3():
    d = BiasDrift(q=1e-8)
    t, b = d.sample(2e6, 10.0, seed=4)
    taus = np.array([100.0, 1000.0, 10000.0])
    adev = allan_deviation(b, 10.0, taus)
    assert adev == pytest.approx(d.q * np.sqrt(taus / 3), rel=0.1)
    slope = np.polyfit(np.log(taus), np.log(adev), 1)[0]
    assert slope == pytest.approx(0.5, abs=0.05)


def test_same_seed_same_drift():
    d = BiasDrift.fit_to_report()
    assert np.array_equal(d.sample(1e5, 60.0, seed=3)[1], d.sample(1e5, 60.0, seed=3)[1])
    assert not np.array_equal(d.sample(1e5, 60.0, seed=3)[1], d.sample(1e5, 60.0, seed=4)[1])
