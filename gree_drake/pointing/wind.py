"""Wind gusts: Davenport's or Kaimal's spectrum of the along-wind speed, the
aerodynamic admittance of a large structure, and their realization as a sum
of Gauss-Markov processes.

Davenport's spectrum (A. G. Davenport, "The spectrum of horizontal gustiness
near the ground in high winds", Q. J. R. Meteorol. Soc. 87, 194-211, 1961),
one-sided, at mean speed ``V`` (m/s, 10 m above ground)::

    f S_u(f) / (kappa V^2) = 4 x^2 / (1 + x^2)^(4/3),   x = 1200 f / V     (m^2/s^2/Hz)

``kappa`` the surface drag coefficient, 0.005 for open country in Davenport's
paper. Its variance is ``6 kappa V^2`` (:func:`davenport_variance`, checked by
quadrature in the tests).

Kaimal's spectrum (J. C. Kaimal and J. J. Finnigan, "Atmospheric Boundary
Layer Flows", Oxford University Press 1994, as coded in E. Cheynet's
windSimFast ``KaimalModel.m``), with the friction velocity ``u*^2 = kappa
V^2`` (Davenport's own definition of ``kappa``), at height ``z``::

    f S_u(f) / u*^2 = 102 n / (1 + 33 n)^(5/3),   n = f z / V

Its variance is ``(102 / 33) (3 / 2) u*^2`` (:func:`kaimal_variance`).

The aerodynamic admittance (Davenport 1977, as given in SINTEF's SIMA 4.8
documentation, "Wind Spectra", section 3) weighs the gust's spectrum by
``chi^2``, ``chi(f) = 1 / (1 + (2 f L / V)^(4/3))``, ``L = sqrt(A)`` the
structure's effective size (``A`` its characteristic area): gusts shorter
than the structure do not load it coherently. ``L = 0`` is a point gust
(fully coherent over the dish).

A rational filter cannot make these spectra exactly, so :func:`gust_model`
fits it by non-negative least squares, in relative error on a log grid, with
low-pass and band-pass Gauss-Markov components of fixed corners two a decade,
and with an admittance third-order low-pass and band-pass ones as well (its
spectrum falls as ``f^(-13/3)``, faster than a first- or second-order
component can) (:class:`GustModel`). The fit's worst relative error over the band is
reported (:attr:`GustModel.fit_error`) and tested.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..validation import check_value

#: Davenport's surface drag coefficient for open country (Davenport 1961).
DAVENPORT_KAPPA = 0.005
#: Davenport's length scale, m (the 1200 of ``x = 1200 f / V``).
DAVENPORT_LENGTH_M = 1200.0
#: The gust spectra :func:`gust_model` fits.
SPECTRA = ("davenport", "kaimal")
#: Kaimal's constants (``102 n / (1 + 33 n)^(5/3)``) and the height its
#: ``n = f z / V`` is taken at, m: Davenport's reference height (an
#: assumption; a 34 m dish's centre is higher).
KAIMAL_A, KAIMAL_B, KAIMAL_HEIGHT_M = 102.0, 33.0, 10.0
#: The band the fit is made over, Hz: from periods of half an hour to past the
#: structure's modes.
FIT_BAND_HZ = (5e-4, 20.0)


def davenport_psd(f_hz, wind_mps: float, kappa: float = DAVENPORT_KAPPA) -> np.ndarray:
    """Davenport's one-sided spectrum of the along-wind gust, (m/s)^2/Hz.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz (positive).
    wind_mps : float
        Mean wind speed, m/s.
    kappa : float
        Surface drag coefficient.
    """
    f = np.asarray(f_hz, float)
    if wind_mps <= 0:
        return np.zeros_like(f)
    x = DAVENPORT_LENGTH_M * f / wind_mps
    return 4.0 * kappa * wind_mps ** 2 * x ** 2 / (f * (1.0 + x ** 2) ** (4.0 / 3.0))


def davenport_variance(wind_mps: float, kappa: float = DAVENPORT_KAPPA) -> float:
    """The spectrum's integral, ``6 kappa V^2`` ((m/s)^2).

    Parameters
    ----------
    wind_mps : float
        Mean wind speed, m/s.
    kappa : float
        Surface drag coefficient.
    """
    return 6.0 * kappa * wind_mps ** 2


def kaimal_psd(f_hz, wind_mps: float, kappa: float = DAVENPORT_KAPPA,
               height_m: float = KAIMAL_HEIGHT_M) -> np.ndarray:
    """Kaimal's one-sided spectrum of the along-wind gust (module docstring),
    (m/s)^2/Hz.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz (positive).
    wind_mps : float
        Mean wind speed, m/s.
    kappa : float
        Surface drag coefficient (``u*^2 = kappa V^2``).
    height_m : float
        The height ``z``, m.
    """
    f = np.asarray(f_hz, float)
    if wind_mps <= 0:
        return np.zeros_like(f)
    n = f * height_m / wind_mps
    return KAIMAL_A * kappa * wind_mps ** 2 * n / (f * (1.0 + KAIMAL_B * n) ** (5.0 / 3.0))


def kaimal_variance(wind_mps: float, kappa: float = DAVENPORT_KAPPA) -> float:
    """Kaimal's spectrum's integral, ``1.5 (102 / 33) kappa V^2`` ((m/s)^2),
    at any height.

    Parameters
    ----------
    wind_mps : float
        Mean wind speed, m/s.
    kappa : float
        Surface drag coefficient.
    """
    return 1.5 * KAIMAL_A / KAIMAL_B * kappa * wind_mps ** 2


def admittance(f_hz, wind_mps: float, size_m: float) -> np.ndarray:
    """The aerodynamic admittance ``chi^2`` of a structure of effective size
    ``size_m`` (module docstring): 1 for ``size_m = 0``.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz.
    wind_mps : float
        Mean wind speed, m/s (positive where ``size_m > 0``).
    size_m : float
        ``L = sqrt(A)``, m.
    """
    f = np.asarray(f_hz, float)
    if size_m == 0:
        return np.ones_like(f)
    return 1.0 / (1.0 + (2.0 * f * size_m / wind_mps) ** (4.0 / 3.0)) ** 2


def gust_psd(f_hz, wind_mps: float, kappa: float = DAVENPORT_KAPPA,
             spectrum: str = "davenport", admittance_m: float = 0.0) -> np.ndarray:
    """The effective gust's one-sided spectrum: ``spectrum``'s times the
    admittance of a structure of size ``admittance_m``, (m/s)^2/Hz.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz.
    wind_mps : float
        Mean wind speed, m/s.
    kappa : float
        Surface drag coefficient.
    spectrum : {'davenport', 'kaimal'}
        The spectrum.
    admittance_m : float
        The structure's effective size, m (0: a point gust).
    """
    base = davenport_psd if spectrum == "davenport" else kaimal_psd
    return base(f_hz, wind_mps, kappa) * admittance(f_hz, max(wind_mps, 1e-300), admittance_m)


@dataclass(frozen=True)
class GustModel:
    """The gust as a sum of independent low-pass and band-pass Gauss-Markov
    processes driven by unit white noise: ``x' = A x + G xi``, ``u = c x``.

    A low-pass component ``sqrt(g) / (s + p)`` has the one-sided spectrum
    ``2 g / (w^2 + p^2)``; a band-pass one ``sqrt(g) s / (s + p)^2``,
    ``2 g w^2 / (w^2 + p^2)^2``; a third-order low-pass one
    ``sqrt(g) p^2 / (s + p)^3``, ``2 g p^4 / (w^2 + p^2)^3``, and band-pass
    one ``sqrt(g) p s / (s + p)^3``, ``2 g p^2 w^2 / (w^2 + p^2)^3``.

    Attributes
    ----------
    lowpass, bandpass : tuple of (p rad/s, g (m/s)^2/s) pairs
        The components.
    fit_error : float
        The fit's largest relative error of the spectrum over
        :data:`FIT_BAND_HZ`.
    lowpass3, bandpass3 : tuple of (p rad/s, g (m/s)^2/s) pairs
        The third-order components (only with an admittance).
    """

    lowpass: tuple
    bandpass: tuple
    fit_error: float
    lowpass3: tuple = ()
    bandpass3: tuple = ()

    @property
    def n(self) -> int:
        return (len(self.lowpass) + 2 * len(self.bandpass)
                + 3 * (len(self.lowpass3) + len(self.bandpass3)))

    def components(self):
        """``[(kind, p, g, first state)]`` in state order: ``lowpass``
        (one state), ``bandpass`` (two), ``lowpass3`` and ``bandpass3`` (three)."""
        out, i = [], 0
        for kind, comps, width in (("lowpass", self.lowpass, 1), ("bandpass", self.bandpass, 2),
                                   ("lowpass3", self.lowpass3, 3),
                                   ("bandpass3", self.bandpass3, 3)):
            for p, g in comps:
                out.append((kind, p, g, i))
                i += width
        return out

    def psd(self, f_hz) -> np.ndarray:
        """The realization's one-sided spectrum, (m/s)^2/Hz."""
        w2 = (2 * math.pi * np.asarray(f_hz, float)) ** 2
        out = np.zeros_like(w2)
        for p, g in self.lowpass:
            out += 2 * g / (w2 + p * p)
        for p, g in self.bandpass:
            out += 2 * g * w2 / (w2 + p * p) ** 2
        for p, g in self.lowpass3:
            out += 2 * g * p ** 4 / (w2 + p * p) ** 3
        for p, g in self.bandpass3:
            out += 2 * g * p * p * w2 / (w2 + p * p) ** 3
        return out

    def state_space(self):
        """``(A, G, c)``: ``x' = A x + G xi`` (``xi`` unit white, one a
        component), ``u = c x``. A band-pass component's two states are
        ``a' = -p a + sqrt(g) xi``, ``b' = -p b + a``, ``u = a - p b``; a
        third-order one's three ``a, b, c`` (``c' = -p c + b``), ``u = p^2 c``
        (low-pass) or ``p (b - p c)`` (band-pass)."""
        n = self.n
        m = len(self.lowpass) + len(self.bandpass) + len(self.lowpass3) + len(self.bandpass3)
        A, G, c = np.zeros((n, n)), np.zeros((n, m)), np.zeros(n)
        for k, (p, g) in enumerate(self.lowpass):
            A[k, k], G[k, k], c[k] = -p, math.sqrt(g), 1.0
        i, j = len(self.lowpass), len(self.lowpass)
        for p, g in self.bandpass:
            A[i, i], A[i + 1, i + 1], A[i + 1, i] = -p, -p, 1.0
            G[i, j], c[i], c[i + 1] = math.sqrt(g), 1.0, -p
            i, j = i + 2, j + 1
        for band, comps in ((False, self.lowpass3), (True, self.bandpass3)):
            for p, g in comps:
                for k in range(3):
                    A[i + k, i + k] = -p
                A[i + 1, i], A[i + 2, i + 1], G[i, j] = 1.0, 1.0, math.sqrt(g)
                c[i + 1], c[i + 2] = (p, -p * p) if band else (0.0, p * p)
                i, j = i + 3, j + 1
        return A, G, c


def _nnls(M, b, tol: float = 1e-12, iters: int = 1000):
    """Non-negative least squares, ``min |M x - b|`` with ``x >= 0``
    (Lawson and Hanson's active-set method). A column that enters with a
    non-positive coefficient (it adds nothing the others do not: rounding
    would bring it back at once and cycle) is passed over until the solution
    next moves."""
    n = M.shape[1]
    x, passive, passed = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
    w = M.T @ (b - M @ x)
    for _ in range(iters):
        free = ~passive & ~passed
        if not free.any() or np.max(w[free]) <= tol * np.max(np.abs(w)):
            return x
        j = int(np.argmax(np.where(free, w, -np.inf)))
        passive[j] = True
        z = np.zeros(n)
        z[passive], *_ = np.linalg.lstsq(M[:, passive], b, rcond=None)
        if z[j] <= 0:
            passive[j], passed[j] = False, True
            continue
        while True:
            if np.all(z[passive] > 0):
                break
            neg = passive & (z <= 0)
            alpha = np.min(x[neg] / (x[neg] - z[neg]))
            x = x + alpha * (z - x)
            passive &= x > tol
            z = np.zeros(n)
            z[passive], *_ = np.linalg.lstsq(M[:, passive], b, rcond=None)
        x = z
        passed[:] = False
        w = M.T @ (b - M @ x)
    raise RuntimeError("gust fit: non-negative least squares did not converge")


@functools.lru_cache(maxsize=64)
def gust_model(wind_mps: float, kappa: float = DAVENPORT_KAPPA,
               per_decade: int = 2, slowest_hz: float = 0.0, spectrum: str = "davenport",
               admittance_m: float = 0.0) -> GustModel:
    """The effective gust (:func:`gust_psd`) at ``wind_mps`` as a sum of
    components (module docstring), corners ``per_decade`` a decade from a
    decade below the band to half a decade above; no states for calm air. The
    fit is kept (the model is immutable), so the truth and its filters share one.

    Parameters
    ----------
    wind_mps : float
        Mean wind speed, m/s (0 for calm).
    kappa : float
        Surface drag coefficient.
    per_decade : int
        Corners a decade.
    slowest_hz : float
        Components with corners below this, Hz, are left out after the fit
        (0: none).
    spectrum : {'davenport', 'kaimal'}
        The gust spectrum (:data:`SPECTRA`).
    admittance_m : float
        The structure's effective size for the aerodynamic admittance, m (0:
        a point gust, no admittance).
    """
    check_value("wind_mps", wind_mps, "nonnegative")
    check_value("slowest_hz", slowest_hz, "nonnegative")
    check_value("kappa", kappa, "positive")
    check_value("admittance_m", admittance_m, "nonnegative")
    if spectrum not in SPECTRA:
        raise ValueError(f"spectrum: must be one of {', '.join(SPECTRA)} (got {spectrum!r})")
    if wind_mps == 0:
        return GustModel((), (), 0.0)
    lo, hi = (math.log10(b) for b in FIT_BAND_HZ)
    p = 2 * math.pi * np.logspace(lo - 1, hi + 0.5, int(per_decade * (hi - lo + 1.5)) + 1)
    f = np.logspace(lo, hi, 300)
    target = gust_psd(f, wind_mps, kappa, spectrum, admittance_m)
    w2 = (2 * math.pi * f[:, None]) ** 2
    cols = [2 / (w2 + p ** 2), 2 * w2 / (w2 + p ** 2) ** 2]
    scale = np.ones(2 * len(p))
    if admittance_m > 0:                  # columns scaled to unit norm
        cols += [2 * p ** 4 / (w2 + p ** 2) ** 3, 2 * p ** 2 * w2 / (w2 + p ** 2) ** 3]
    M = np.hstack(cols) / target[:, None]
    if admittance_m > 0:
        scale = np.sqrt(np.sum(M * M, axis=0))
    g = _nnls(M / scale, np.ones(len(f))) / scale
    n = len(p)

    def family(k):
        return tuple((float(p[j]), float(g[k * n + j])) for j in range(n)
                     if k * n + j < len(g) and g[k * n + j] > 0)

    model = GustModel(family(0), family(1), 0.0, family(2), family(3))
    err = float(np.max(np.abs(model.psd(f) / target - 1.0)))
    pmin = 2 * math.pi * slowest_hz
    lp, bp, lp3, bp3 = (tuple(c for c in fam if c[0] >= pmin) for fam in
                        (model.lowpass, model.bandpass, model.lowpass3, model.bandpass3))
    return GustModel(lp, bp, err, lp3, bp3)
