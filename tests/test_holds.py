"""The one zero-order hold (Drake's ``DiscreteTimeApproximation``) against a
reference, scipy's matrix exponential of the balanced augmented matrix
(``tests/exact_hold.py``), its errors measured in the balanced coordinates
(each state on its own scale): exact to 2e-9 on the models the package
discretizes, not on the stiff default loop, which it does not."""
import numpy as np
import pytest

from gree_drake.holds import zoh

scipy_linalg = pytest.importorskip("scipy.linalg")
from exact_hold import augmented  # noqa: E402  (needs scipy)


def _error(A, B, h):
    """``zoh``'s largest error on ``(Phi, Gamma)`` in balanced coordinates,
    relative to the largest balanced element."""
    n, m = A.shape[0], B.shape[1]
    d, Mb = augmented(A, B, h)
    Eb = scipy_linalg.expm(Mb)
    Phi, Gam = zoh(A, B, h)
    E = np.block([[Phi, Gam], [np.zeros((m, n)), np.eye(m)]])
    got = E / d[:, None] * d[None, :]                     # D^-1 E D
    return float(np.abs(got - Eb)[:n].max() / np.abs(Eb[:n]).max())


@pytest.mark.parametrize("hz", [5000.0, 2000.0, 1000.0])
def test_zoh_is_exact_on_the_lqg_plant(hz):
    from gree_drake.analysis.open_loop import plant_model
    p = plant_model()
    assert _error(p.A, p.B, 1.0 / hz) < 2e-9          # the figure holds.zoh states


def test_zoh_is_exact_on_the_structure():
    from gree_drake.pointing.structure import AntennaDisturbance, structure_model
    m = structure_model(AntennaDisturbance(wind_mps=10.0))
    assert _error(m.A, m.B, 1.0 / 2000) < 1e-12


def test_zoh_is_not_exact_on_the_stiff_default_loop():
    """The default GREE's loop (poles to 7e4 rad/s, states over ten orders):
    1.5e-4 off at 2 kHz; nothing in the package discretizes it."""
    from gree_drake import build_gree_diagram
    from gree_drake.analysis.linear import linearize
    lin = linearize(build_gree_diagram(), "elevation", "elevation_error")
    assert 1e-4 < _error(lin.A, lin.B, 1.0 / 2000) < 2e-4  # 1.5e-4, as holds.zoh states
