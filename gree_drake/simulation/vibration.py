"""Antenna vibration inputs: measured records (CSV, NPZ) and a seeded synthetic default.

A record is the vibration acceleration at the GREE, ``[x0v'', y0v'']`` in
report axes (x down along gravity, y horizontal), sampled at increasing
times; :func:`gree_drake.simulation.playback.vibration_source` feeds it to the diagram's ``base_vibration``
input with Drake's ``TrajectorySource`` of a ``PiecewisePolynomial`` (a
C2 cubic spline through the samples). Fig. 12's DSS-14 data are not published with the
report, so :class:`SyntheticVibration` makes a default.

File formats:

- CSV: a header row naming the columns ``time`` (s), ``ax`` and ``ay``
  (other columns are ignored), numbers below it;
- NPZ: arrays ``time``, ``ax``, ``ay``.

``unit`` is ``"m/s^2"`` or ``"g"`` (standard gravity). Missing columns, NaN
or infinite values, time not strictly increasing, fewer than two samples or
an unknown unit raise :class:`VibrationFileError` (a ``ValueError``) naming
the file and the rule, before anything is simulated.
"""
from __future__ import annotations

import csv
import io
import math
import os
import zipfile
from dataclasses import dataclass, field

import numpy as np

from ..files import MAX_RECORD_BYTES, open_input
from ..validation import NONNEGATIVE, POSITIVE, check_value, check_value_within

from .names import EXTEND_MODES, UNITS

COLUMNS = ("time", "ax", "ay")


#: The largest acceleration a record may hold, m/s^2 (about 100 g).
MAX_ACCELERATION = 1000.0
#: The highest sample rate of a synthetic record, Hz.
MAX_SAMPLE_RATE_HZ = 1e5
#: The most samples a synthetic record is drawn with (drawing that many peaked at
#: 2.0 GB resident, 1.2 GB of it the record's own three arrays).
MAX_SYNTHETIC_SAMPLES = 5e7
#: The synthetic record's block, s: its frequency grid is 1 / 128 Hz, fine
#: enough for the default modes' half-power bandwidths (0.048 Hz and up).
SYNTHETIC_BLOCK_S = 128.0


class VibrationFileError(ValueError):
    """A vibration record that cannot be used, with the reason."""


@dataclass
class VibrationRecord:
    """Samples ``t`` (s) of ``ax``, ``ay`` (m/s^2, report axes).

    Attributes
    ----------
    t : ndarray
        Times, s (increasing).
    ax, ay : ndarray
        Accelerations in report axes, m/s^2.
    source : str
        Where it came from (a path, 'synthetic', 'array').
    extended : tuple, optional
        How it was played past its ends, if it was.
    """

    t: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    source: str = "array"
    #: ``(t0, t1, mode)``: played over ``[t0, t1]``, outside the samples as
    #: ``mode`` (``zero`` or ``hold``, :data:`EXTEND_MODES`); None: the samples' span.
    extended: tuple | None = None

    def __post_init__(self):
        self.t, self.ax, self.ay = (np.asarray(v, float) for v in (self.t, self.ax, self.ay))
        validate_record(self.t, self.ax, self.ay, self.source)

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    def rms(self) -> tuple:
        return (float(np.sqrt(np.mean(self.ax ** 2))), float(np.sqrt(np.mean(self.ay ** 2))))


def validate_record(t, ax, ay, where="vibration record", lines=None):
    """Refuse a record that cannot be used, naming ``where`` and the sample:
    its file line when ``lines`` (one per sample) is given, else its row.

    Parameters
    ----------
    t, ax, ay : array_like
        Times (s) and accelerations.
    where : str
        What the error messages name.
    lines : sequence, optional
        The file's line number of each row, for the messages.
    """
    def at(k):
        return f"line {int(lines[k])}" if lines is not None else f"row {k}"

    for name, v in (("time", t), ("ax", ax), ("ay", ay)):
        if v.ndim != 1:
            raise VibrationFileError(f"{where}: column {name!r} must be one-dimensional")
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~np.isfinite(v)
        if bad.any():
            raise VibrationFileError(
                f"{where}: column {name!r} has a non-finite value (NaN or inf, or past "
                f"float range in m/s^2) at {at(int(np.argmax(bad)))}")
        if name != "time" and np.any(np.abs(v) > MAX_ACCELERATION):
            k = int(np.argmax(np.abs(v) > MAX_ACCELERATION))
            raise VibrationFileError(
                f"{where}: column {name!r} at {at(k)} is {float(v[k]):.4g} m/s^2, past the "
                f"{MAX_ACCELERATION:g} m/s^2 (about 100 g) of any antenna's vibration")
    if not (len(t) == len(ax) == len(ay)):
        raise VibrationFileError(f"{where}: columns differ in length "
                                 f"({len(t)}, {len(ax)}, {len(ay)})")
    if len(t) < 2:
        raise VibrationFileError(f"{where}: needs at least two samples (got {len(t)})")
    d = np.diff(t)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise VibrationFileError(
            f"{where}: time must increase strictly ({at(k + 1)}: {float(t[k + 1])!r} "
            f"after {float(t[k])!r})")


def _scale(unit: str, where: str) -> float:
    if unit not in UNITS:
        raise VibrationFileError(f"{where}: unknown unit {unit!r} (one of "
                                 f"{', '.join(UNITS)})")
    return UNITS[unit]


def load_vibration(path, unit: str = "m/s^2") -> VibrationRecord:
    """Load a CSV or NPZ record (see the module docstring); ``unit`` of ax, ay.

    Parameters
    ----------
    path : str
        A CSV (``time,ax,ay``) or NPZ (arrays ``time``, ``ax``, ``ay``) file.
    unit : {'m/s^2', 'g'}
        The unit of ``ax``, ``ay``.

    Returns
    -------
    VibrationRecord
        In m/s^2, checked.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path: must be a file name (got {type(path).__name__} {path!r})")
    path = os.fspath(path)
    scale = _scale(unit, path)
    try:
        f = open_input(path, "vibration file", MAX_RECORD_BYTES)
    except ValueError as e:
        raise VibrationFileError(str(e)) from None
    with f:
        ext = os.path.splitext(path)[1].lower()
        if ext == ".npz":
            cols, lines = _read_npz(path, f), None
        elif ext in CSV_SUFFIXES:
            cols, lines = _read_csv(path, f)
        else:
            raise VibrationFileError(
                f"{path}: a record is a CSV ({', '.join(s for s in CSV_SUFFIXES if s)}, or "
                f"no suffix: text with a header time,ax,ay) or an NPZ (.npz) file; "
                f"{ext} is neither")
    with np.errstate(over="ignore"):            # past float range: refused just below
        ax, ay = cols["ax"] * scale, cols["ay"] * scale
    validate_record(cols["time"], ax, ay, path, lines)
    return VibrationRecord(cols["time"], ax, ay, source=path)


#: The suffixes a CSV record may have ('' : none).
CSV_SUFFIXES = (".csv", ".txt", "")


def _read_npz(path, f):
    if not zipfile.is_zipfile(f):
        raise VibrationFileError(f"{path}: not an NPZ archive (numpy.savez writes one: "
                                 f"a zip of arrays {', '.join(COLUMNS)})")
    try:
        f.seek(0)
        with zipfile.ZipFile(f) as zf:
            unpacked = sum(i.file_size for i in zf.infolist())
        if unpacked > MAX_RECORD_BYTES:
            raise VibrationFileError(
                f"{path}: its arrays unpack to {unpacked / 2 ** 20:.1f} MiB, over the "
                f"{MAX_RECORD_BYTES / 2 ** 20:g} MiB a record may have")
        f.seek(0)
        with np.load(f, allow_pickle=False) as z:
            missing = [c for c in COLUMNS if c not in z.files]
            if missing:
                raise VibrationFileError(
                    f"{path}: missing array(s) {', '.join(missing)} (needs "
                    f"{', '.join(COLUMNS)})")
            arrays = {c: z[c] for c in COLUMNS}
        for c, a in arrays.items():
            if a.dtype.kind not in "fiu":
                raise VibrationFileError(
                    f"{path}: array {c!r} is {a.dtype} (needs real numbers: float or int)")
        return {c: np.asarray(a, float) for c, a in arrays.items()}
    except VibrationFileError:
        raise
    except Exception as e:  # a bad member, an object or text dtype
        raise VibrationFileError(f"{path}: not a readable NPZ archive ({e})") from None


def _read_csv(path, f):
    """The columns, parsed in one pass (a BOM accepted), and each sample's file line."""
    try:
        return _parse_csv(path, f)
    except UnicodeDecodeError as e:
        raise VibrationFileError(f"{path}: not UTF-8 text (byte {e.start}): a CSV record "
                                 "is text with a header time,ax,ay") from None
    except csv.Error as e:                  # a NUL byte, a field past csv's limit
        raise VibrationFileError(f"{path}: not a CSV record ({e}): a CSV record is text "
                                 "with a header time,ax,ay") from None


def _parse_csv(path, raw):
    values, lines = [], []
    with io.TextIOWrapper(raw, newline="", encoding="utf-8-sig") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise VibrationFileError(f"{path}: empty file")
        header = [h.strip() for h in header]
        twice = sorted({c for c in COLUMNS if header.count(c) > 1})
        if twice:
            raise VibrationFileError(f"{path}: column(s) {', '.join(twice)} appear more than "
                                     f"once in the header {header}")
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise VibrationFileError(
                f"{path}: missing column(s) {', '.join(missing)} in the header "
                f"{header} (needs {', '.join(COLUMNS)})")
        idx = [header.index(c) for c in COLUMNS]
        for row in reader:
            if not row or all(not c.strip() for c in row):
                continue
            try:
                values.extend(_number(row[k]) for k in idx)
            except (ValueError, IndexError):
                raise VibrationFileError(
                    f"{path}: line {reader.line_num}: not a number in columns "
                    f"{', '.join(COLUMNS)} ({_excerpt(','.join(row))})") from None
            lines.append(reader.line_num)
    arr = np.array(values, float).reshape(-1, 3)
    return dict(zip(COLUMNS, arr.T)), lines


def _number(cell: str) -> float:
    """A CSV cell as a number, strictly: Python's ``float`` reads ``1_0`` as
    10, which no record means."""
    if "_" in cell:
        raise ValueError(cell)
    return float(cell)


def _excerpt(text: str, n: int = 60) -> str:
    """``text`` for a message: its first ``n`` characters, control bytes escaped."""
    escaped = text[:4 * n].encode("unicode_escape").decode("ascii")
    return escaped[:n] + ("..." if len(escaped) > n else "")


def write_vibration_csv(record: VibrationRecord, path, unit: str = "m/s^2") -> None:
    """Write ``record`` as CSV (``time,ax,ay``) in ``unit``; floats to 17 digits.

    Parameters
    ----------
    record : VibrationRecord
        The record.
    path : str
        Where to write (atomically).
    unit : {'m/s^2', 'g'}
        The unit of the written ``ax``, ``ay``.
    """
    scale = _scale(unit, os.fspath(path))
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for row in zip(record.t, record.ax / scale, record.ay / scale):
            w.writerow([repr(float(v)) for v in row])


@dataclass
class Mode:
    """A lightly damped structural mode: ``f_hz`` Hz, ``zeta``, ``rms`` m/s^2.

    Attributes
    ----------
    f_hz : float
        Hz.
    zeta : float
        Damping ratio.
    rms : float
        m/s^2.
    """

    f_hz: float = 1.0
    zeta: float = 0.02
    rms: float = 0.01


def _default_modes():
    return [Mode(1.2, 0.02, 0.01), Mode(2.0, 0.02, 0.008), Mode(2.9, 0.03, 0.005)]


@dataclass
class SyntheticVibration:
    """A seeded synthetic antenna vibration (the default: Fig. 12 is not published).

    Spectrum of each axis: wind-driven content below ``wind_corner_hz``
    (first-order shape, ``wind_rms`` m/s^2) plus ``modes`` (second-order
    resonances, each with its own rms). ``x_scale``, ``y_scale`` scale the
    two axes (x along gravity, y horizontal). Samples at ``sample_rate_hz``.

    The defaults are assumptions of order of magnitude, not measurements:
    lowest structural modes of a 70-m antenna between 1 and 3 Hz with a few
    per cent of damping, and accelerations of 0.005-0.01 m/s^2 rms
    (0.5-1 mg) at the reflector. Scale them to a measured record when one is
    at hand.

    Synthesis: one record without end, of which a run plays the start. It is
    drawn in blocks of :data:`SYNTHETIC_BLOCK_S` s, half a block apart: block
    ``k`` is the one-sided PSD on the grid ``j / SYNTHETIC_BLOCK_S`` Hz with
    random phases from ``numpy.random.default_rng([seed, k])``, inverted with
    ``irfft`` and shaped by a sine window; the windows' squares sum to one, so
    the blocks overlap-add to a stationary record of the PSD (smoothed over
    ``1 / SYNTHETIC_BLOCK_S`` Hz). The same seed gives the same samples bit for
    bit, and a record's first seconds do not depend on how long it is.

    Attributes
    ----------
    seed : int
        The random seed of the record.
    sample_rate_hz : float
        Samples per second of the record, Hz.
    wind_rms : float
        The wind part's rms, m/s^2.
    wind_corner_hz : float
        Its first-order corner, Hz.
    modes : list of Mode
        The structural modes (frequency Hz, damping, rms m/s^2).
    x_scale, y_scale : float
        Scale of each axis (x along gravity, y horizontal).
    """

    seed: int = 0
    sample_rate_hz: float = 200.0
    wind_rms: float = 0.005
    wind_corner_hz: float = 0.1
    modes: list[Mode] = field(default_factory=_default_modes)
    x_scale: float = 1.0
    y_scale: float = 1.0

    def validate(self, prefix: str = "vibration.synthetic.") -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"{prefix}seed: must be a whole number >= 0 "
                             f"(got {self.seed!r})")
        check_value_within(prefix + "sample_rate_hz", self.sample_rate_hz, POSITIVE,
                           1.0, MAX_SAMPLE_RATE_HZ, "Hz")
        check_value_within(prefix + "wind_rms", self.wind_rms, NONNEGATIVE,
                           0.0, MAX_ACCELERATION, "m/s^2")
        check_value(prefix + "wind_corner_hz", self.wind_corner_hz, POSITIVE)
        check_value_within(prefix + "x_scale", self.x_scale, NONNEGATIVE, 0.0, 1e3)
        check_value_within(prefix + "y_scale", self.y_scale, NONNEGATIVE, 0.0, 1e3)
        for i, m in enumerate(self.modes):
            check_value(f"{prefix}modes[{i}].f_hz", m.f_hz, POSITIVE)
            check_value_within(f"{prefix}modes[{i}].zeta", m.zeta, POSITIVE, 0.0, 10.0)
            check_value_within(f"{prefix}modes[{i}].rms", m.rms, NONNEGATIVE,
                               0.0, MAX_ACCELERATION, "m/s^2")
            if m.f_hz >= self.sample_rate_hz / 2:
                raise ValueError(f"{prefix}modes[{i}].f_hz: must be below the Nyquist "
                                 f"frequency {self.sample_rate_hz / 2:g} Hz")

    def psd(self, f_hz) -> np.ndarray:
        """One-sided PSD of one axis before scaling, (m/s^2)^2/Hz."""
        f = np.asarray(f_hz, float)
        out = self.wind_rms ** 2 * (2 / (math.pi * self.wind_corner_hz)) / (
            1 + (f / self.wind_corner_hz) ** 2)
        for m in self.modes:
            r = f / m.f_hz
            shape = 1.0 / ((1 - r * r) ** 2 + (2 * m.zeta * r) ** 2)
            # normalise: the integral of |H|^2 over f is pi f_n / (4 zeta).
            out = out + m.rms ** 2 * shape / (math.pi * m.f_hz / (4 * m.zeta))
        return out

    def record(self, duration: float) -> VibrationRecord:
        """Samples from t = 0 to at least ``duration`` s (one extra sample)."""
        self.validate()
        check_value("duration", duration, POSITIVE)
        fs = float(self.sample_rate_hz)
        if duration * fs > MAX_SYNTHETIC_SAMPLES:
            raise ValueError(
                f"vibration.synthetic.sample_rate_hz: {fs:g} Hz over {duration:g} s is "
                f"{duration * fs:.3g} samples, over the {MAX_SYNTHETIC_SAMPLES:g} a synthetic "
                "record is drawn with (lower the rate or shorten the run)")
        n = int(math.ceil(duration * fs)) + 2
        nb = 2 * max(2, int(math.ceil(SYNTHETIC_BLOCK_S * fs / 2)))
        h = nb // 2
        f = np.arange(h + 1) * fs / nb
        amp = np.sqrt(2 * self.psd(f) * fs / nb)          # cosine amplitude per bin
        amp[0] = 0.0
        window = np.sin(np.pi * np.arange(nb) / nb)     # w[j]^2 + w[j + h]^2 = 1
        axes = np.zeros((2, n))
        for k in range((n - 1) // h + 2):               # block k spans (k - 1) h .. (k + 1) h
            rng = np.random.default_rng([self.seed, k])
            start = (k - 1) * h
            lo, hi = max(start, 0), min(start + nb, n)
            for axis, scale in enumerate((self.x_scale, self.y_scale)):
                phase = rng.uniform(0.0, 2 * math.pi, h + 1)
                block = np.fft.irfft(0.5 * nb * amp * np.exp(1j * phase), nb) * window
                axes[axis, lo:hi] += scale * block[lo - start:hi - start]
        t = np.arange(n) / fs
        return VibrationRecord(t, axes[0], axes[1], source=f"synthetic(seed={self.seed})")


def extended(record: VibrationRecord, t0: float, t1: float, mode: str) -> VibrationRecord:
    """``record`` played over ``[t0, t1]``, outside its samples as ``mode``
    (:data:`EXTEND_MODES`; ``refuse`` raises if the samples do not cover it).

    Parameters
    ----------
    record : VibrationRecord
        The record.
    t0, t1 : float
        The run's span, s.
    mode : {'refuse', 'zero', 'hold'}
        How to play it outside its own span.
    """
    if mode not in EXTEND_MODES:
        raise ValueError(f"vibration.extend: unknown option {mode!r} (one of "
                         f"{', '.join(EXTEND_MODES)})")
    if record.t[0] <= t0 and record.t[-1] >= t1:
        return record
    if mode == "refuse":
        raise ValueError(
            f"vibration.file: {record.source} covers t = {float(record.t[0]):g} to "
            f"{float(record.t[-1]):g} s, but the run needs {t0:g} to {t1:g} s (times "
            "are in seconds from the run's start). Give a longer record, or "
            "vibration.extend (--vibration-extend) 'zero' or 'hold' to play it past "
            "its ends")
    return VibrationRecord(record.t, record.ax, record.ay,
                           source=f"{record.source}, extended by {mode} to "
                                  f"{t0:g}-{t1:g} s", extended=(t0, t1, mode))
