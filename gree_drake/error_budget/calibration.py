"""Mounting calibration: the GREE's offset and cross-elevation tilt on the reflector.

The report takes the calibration matrix between the GREE and the boresight as
identity (Section III). Two misalignments matter to the elevation reading:

- an offset angle ``delta`` (rad) about the elevation axis: the reading is
  ``eps + delta``;
- a cross-elevation tilt ``phi`` (rad): the GREE's rotor axis turned by
  ``phi`` about the boresight, so the rotor turns in a plane tilted out of
  the elevation plane. It nulls the component of gravity in that plane and
  reads::

      eps_read = atan2(sin(eps), cos(eps) cos(phi)) + delta

  i.e. ``eps + (phi^2 / 4) sin(2 eps)`` to second order: invisible at 0 and
  90 deg, largest at 45 deg, and even in ``phi`` (its sign cannot be seen
  from elevation readings).

:func:`calibrate` estimates ``(delta, |phi|)`` from readings at several known
elevations by Gauss-Newton least squares on that model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_value


def reading(eps, delta: float = 0.0, phi: float = 0.0):
    """The GREE's elevation reading (rad) for true elevations ``eps`` (rad).

    Parameters
    ----------
    eps : array_like
        True elevations, rad.
    delta : float
        Offset, rad.
    phi : float
        Tilt, rad.
    """
    eps = np.asarray(eps, float)
    return np.arctan2(np.sin(eps), np.cos(eps) * math.cos(phi)) + delta


def _jacobian(eps, phi: float, h: float = 1e-7):
    """d(reading)/d(delta, phi) at true elevations ``eps`` (central difference in phi)."""
    return np.column_stack([np.ones_like(eps),
                            (reading(eps, 0.0, phi + h) - reading(eps, 0.0, phi - h)) / (2 * h)])


@dataclass
class Calibration:
    """Estimated ``delta`` and ``phi`` (rad, ``phi >= 0``), their standard
    errors (rad), and the rms residual of the fit (rad).

    Attributes
    ----------
    delta, phi : float
        Offset and tilt, rad.
    delta_std, phi_std : float
        Their standard errors, rad.
    residual_rms : float
        rad.
    covariance : list, optional
        2x2, rad^2.
    """

    delta: float
    phi: float
    delta_std: float
    phi_std: float
    residual_rms: float
    covariance: list | None = None

    def elevation_std(self, eps) -> np.ndarray:
        """Standard error (rad) of the corrected elevation at ``eps`` (rad)
        from the fit's covariance (the offset and tilt estimates correlate)."""
        if self.covariance is None:
            raise ValueError("covariance: this calibration carries none")
        g = _jacobian(np.atleast_1d(np.asarray(eps, float)), self.phi)
        cov = np.asarray(self.covariance)
        return np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", g, cov, g), 0.0))

    def correct(self, eps_read):
        """True elevation (rad) from readings (rad), inverting the model."""
        e = np.asarray(eps_read, float) - self.delta
        return np.arctan2(np.sin(e) * math.cos(self.phi), np.cos(e))


def calibrate(eps_true, eps_read, phi0: float = math.radians(1.0),
              iterations: int = 50, reading_sigma: float | None = None) -> Calibration:
    """Least-squares ``(delta, phi)`` from readings ``eps_read`` at known
    elevations ``eps_true`` (rad; at least three, not all at 0 or 90 deg).

    The covariance uses ``reading_sigma`` (rad, each reading's error) when
    it is known, else the residual variance of the fit.

    Parameters
    ----------
    eps_true, eps_read : array_like
        Known elevations and readings, rad.
    phi0 : float
        Starting tilt, rad.
    iterations : int
        Gauss-Newton iterations.
    reading_sigma : float, optional
        Each reading's error, rad.
    """
    t = np.asarray(eps_true, float)
    y = np.asarray(eps_read, float)
    if t.shape != y.shape or t.ndim != 1 or len(t) < 3:
        raise ValueError("eps_true, eps_read: need the same number (>= 3) of readings")
    for name, v in (("eps_true", t), ("eps_read", y)):
        if not np.all(np.isfinite(v)):
            raise ValueError(f"{name}: must be finite numbers")
    check_value("phi0", phi0, "positive")
    x = np.array([float(np.mean(y - t)), float(phi0)])
    for _ in range(iterations):
        r = y - reading(t, x[0], x[1])
        J = _jacobian(t, x[1])
        step, *_ = np.linalg.lstsq(J, r, rcond=None)
        x = x + step
        x[1] = abs(x[1])
        if np.max(np.abs(step)) < 1e-15:
            break
    r = y - reading(t, x[0], x[1])
    dof = max(len(t) - 2, 1)
    s2 = float(r @ r) / dof
    if reading_sigma is not None:
        check_value("reading_sigma", reading_sigma, "positive")
        s2 = reading_sigma ** 2
    J = _jacobian(t, x[1])
    cov = s2 * np.linalg.pinv(J.T @ J)
    return Calibration(delta=float(x[0]), phi=float(x[1]),
                       delta_std=float(math.sqrt(max(cov[0, 0], 0.0))),
                       phi_std=float(math.sqrt(max(cov[1, 1], 0.0))),
                       residual_rms=float(math.sqrt(np.mean(r ** 2))),
                       covariance=cov.tolist())
