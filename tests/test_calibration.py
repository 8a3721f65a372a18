"""Mounting calibration (issue 7, item 2)."""
import math

import numpy as np
import pytest

from gree_drake.error_budget.calibration import calibrate, reading

MDEG = math.radians(1e-3)


def test_what_each_misalignment_does_to_the_reading():
    eps = np.radians([0.0, 30.0, 45.0, 60.0, 90.0])
    # An offset adds itself everywhere.
    assert reading(eps, delta=2 * MDEG) - eps == pytest.approx(2 * MDEG)
    # A cross-elevation tilt: (phi^2/4) sin(2 eps), nothing at 0 or 90 deg.
    phi = math.radians(0.5)
    err = reading(eps, phi=phi) - eps
    assert err[[0, 4]] == pytest.approx([0.0, 0.0], abs=1e-15)
    assert err == pytest.approx(phi ** 2 / 4 * np.sin(2 * eps), rel=1e-3, abs=1e-15)
    assert err[2] / MDEG == pytest.approx(1.09, abs=0.01)   # 0.5 deg tilt: 1.09 mdeg at 45
    assert np.array_equal(reading(eps, phi=phi), reading(eps, phi=-phi))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_calibration_recovers_offset_and_tilt_within_the_noise(seed):
    rng = np.random.default_rng(seed)
    delta, phi = 2.0 * MDEG, math.radians(0.5)
    eps = np.radians(np.linspace(10, 80, 15))
    noise = 0.05 * MDEG
    read = reading(eps, delta, phi) + rng.normal(scale=noise, size=eps.size)
    cal = calibrate(eps, read)
    assert abs(cal.delta - delta) < 3 * cal.delta_std
    assert abs(cal.phi - phi) < 3 * cal.phi_std
    assert cal.delta_std < noise and cal.residual_rms < 2 * noise
    # The corrected readings are the true elevations to the noise.
    assert np.max(np.abs(cal.correct(read) - eps)) < 4 * noise


def test_calibration_rejects_bad_input():
    with pytest.raises(ValueError, match="need the same number"):
        calibrate([0.1, 0.2], [0.1, 0.2])
    with pytest.raises(ValueError, match="^eps_read: must be finite"):
        calibrate([0.1, 0.2, 0.3], [0.1, float("nan"), 0.3])
