"""The readout filter is one definition: its sampled form is the zero-order
hold of its continuous form, and each loop appends the same filter."""
import math

import numpy as np
import pytest

from gree_drake.holds import zoh
from gree_drake.analysis.readout import append_continuous, append_sampled, readout_pole


def test_the_sampled_filter_is_the_zero_order_hold_of_the_continuous_one():
    T, f = 5e-4, 30.0
    A, B, C, D = append_continuous(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                   np.ones((1, 1)), f)          # the filter alone
    Phi, Gam = zoh(A, B, T)
    F, E, Cs = append_sampled(np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1)), f, T)
    # the sampled filter reads the held readout r_k = x_k (a 1-state loop that holds x)
    assert F[1, 1] == pytest.approx(Phi[0, 0], rel=1e-12)
    assert F[1, 0] == pytest.approx(Gam[0, 0], rel=1e-12)
    assert Cs.tolist() == [[0.0, 1.0]]


def test_the_continuous_filter_has_unit_dc_gain_and_its_corner():
    A, B, C, D = append_continuous(np.array([[-1.0]]), np.array([[1.0]]),
                                   np.array([[1.0]]), np.zeros((1, 1)), 10.0)
    w = readout_pole(10.0)
    assert w == pytest.approx(2 * math.pi * 10.0)
    dc = (C @ np.linalg.solve(-A, B) + D).item()
    assert dc == pytest.approx(1.0)
    with pytest.raises(ValueError, match="^readout_hz: must be > 0"):
        readout_pole(0.0)
