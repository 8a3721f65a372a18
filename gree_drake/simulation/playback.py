"""Playing a vibration record: its Drake trajectory and source
(:func:`vibration_trajectory`, :func:`vibration_source`), the memory the
trajectory takes (checked before it is built), the spline built in pieces a
Ctrl-C can stop between, and the peak of the spline between its samples
(which overshoots where samples crowd a jump)."""
from __future__ import annotations

import os

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from .vibration import MAX_ACCELERATION, VibrationRecord

#: What Drake's ``PiecewisePolynomial`` of a record holds, bytes a sample:
#: the cubic spline's (measured 2.1-2.4 KB on drake 1.51.1, 1e5-4e5
#: samples) and the first-order hold's (0.73 KB).
PLAYED_BYTES_PER_SAMPLE = {"cubic": 2500, "linear": 800}
#: Interior points a segment of the spline is checked at for its peak.
PEAK_POINTS = 4


def memory_budget() -> float:
    """Bytes a record may take to play: half of this process's address-space
    limit, or of the machine's memory where there is none."""
    import resource
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    phys = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    return 0.5 * (min(soft, phys) if soft != resource.RLIM_INFINITY else phys)


def check_playable(n: int, interpolation: str = "cubic") -> None:
    """Refuse a record of ``n`` samples whose played form would not fit in
    memory, before it is built: :data:`PLAYED_BYTES_PER_SAMPLE` a sample
    against :func:`memory_budget`.

    Parameters
    ----------
    n : int
        The record's samples.
    interpolation : {'cubic', 'linear'}
        How it is played between samples.
    """
    need, budget = n * PLAYED_BYTES_PER_SAMPLE.get(interpolation, 2500), memory_budget()
    if need > budget:
        raise ValueError(
            f"vibration record: its {n} samples would take about {need / 2 ** 30:.2f} GiB to "
            f"play ({PLAYED_BYTES_PER_SAMPLE.get(interpolation, 2500)} bytes a sample, as "
            f"Drake's {interpolation} trajectory), over the {budget / 2 ** 30:.2f} GiB this "
            "process may use (half its memory); shorten or resample the record")


def check_played_peak(traj, t: np.ndarray, bound: float) -> None:
    """The spline ``traj``'s peak between the samples ``t`` within ``bound``
    (m/s^2; it overshoots where samples crowd a jump), checked at
    :data:`PEAK_POINTS` points a segment, 100,000 segments at a time (a
    Ctrl-C is acted on between them).

    Parameters
    ----------
    traj : PiecewisePolynomial
        The played record.
    t : ndarray
        Its sample times, s.
    bound : float
        The largest acceleration it may reach, m/s^2.
    """
    for i in range(0, len(t) - 1, 100_000):
        t0, dt = t[i:i + 100_001][:-1], np.diff(t[i:i + 100_001])
        frac = np.arange(1, PEAK_POINTS + 1) / (PEAK_POINTS + 1)
        times = (t0[:, None] + dt[:, None] * frac[None, :]).ravel()
        v = traj.vector_values(times)
        k = int(np.argmax(np.max(np.abs(v), axis=0)))
        peak = float(np.max(np.abs(v[:, k])))
        if not peak <= bound:
            raise ValueError(
                f"vibration record: as played (a cubic spline through the samples) it "
                f"reaches {peak:.4g} m/s^2 at t = {times[k]:.6g} s, past the "
                f"{bound:g} m/s^2 bound (samples crowded around a jump make the "
                "spline overshoot); resample it evenly, or play it with interpolation "
                "'linear'")


#: Segments of the cubic spline built per call to Drake: between calls a
#: Ctrl-C is acted on (a call of C++ defers it), and :data:`SPLINE_OVERLAP`
#: samples each side make each piece the whole record's spline to rounding.
SPLINE_CHUNK = 50_000
#: Samples each piece reaches past its segments: the clamped spline's end
#: condition decays by ``2 - sqrt(3)`` a sample, to ``1e-23`` over 40.
SPLINE_OVERLAP = 40


def c2_spline(t: np.ndarray, values: np.ndarray, chunk: int = SPLINE_CHUNK):
    """The cubic spline with continuous second derivative through ``values``
    at ``t``, zero slope at both ends (Drake's
    ``CubicWithContinuousSecondDerivatives``), built ``chunk`` segments at a
    time from overlapping windows so that a long record's build can be
    interrupted; equal to the one-call spline to rounding.

    Parameters
    ----------
    t : ndarray
        Sample times, s, increasing.
    values : ndarray
        ``(rows, len(t))`` samples.
    chunk : int
        Segments built per call.
    """
    n, zero = len(t), np.zeros(values.shape[0])
    if n - 1 <= chunk:
        return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(t, values, zero, zero)
    out = None
    for a in range(0, n - 1, chunk):
        b = min(a + chunk, n - 1)                   # segments a .. b-1
        lo, hi = max(0, a - SPLINE_OVERLAP), min(n - 1, b + SPLINE_OVERLAP)
        piece = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            t[lo:hi + 1], values[:, lo:hi + 1], zero, zero).slice(a - lo, b - a)
        if out is None:
            out = piece
        else:
            out.ConcatenateInTime(piece)
    return out


def vibration_source(record: VibrationRecord, interpolation: str = "cubic"):
    """A Drake ``TrajectorySource`` of ``[ax, ay]``.

    ``interpolation``: ``"cubic"`` (default; a cubic spline with continuous
    second derivative through the samples) or ``"linear"`` (first-order
    hold). The spline matters to a high-gain loop: a first-order hold's slope
    jumps at every sample, and the physical sensor passes those jumps to the
    controller's derivative.

    Parameters
    ----------
    record : VibrationRecord
        The record.
    interpolation : {'cubic', 'linear'}
        How it is played between samples.

    Returns
    -------
    TrajectorySource
        ``[ax, ay]``, m/s^2.
    """
    return TrajectorySource(vibration_trajectory(record, interpolation))


def vibration_trajectory(record: VibrationRecord, interpolation: str = "cubic"):
    """The ``PiecewisePolynomial`` of ``[ax, ay]`` :func:`vibration_source`
    plays, refused before it is built if it would not fit in memory
    (:func:`~gree_drake.simulation.playback.check_playable`), and after if the
    spline between the samples passes :data:`MAX_ACCELERATION`.

    Parameters
    ----------
    record : VibrationRecord
        The record.
    interpolation : {'cubic', 'linear'}
        How it is played between samples.
    """
    check_playable(len(record.t), interpolation)
    values = np.vstack([record.ax, record.ay])
    if interpolation == "cubic" and len(record.t) >= 3:
        traj = c2_spline(np.asarray(record.t, float), values)
        check_played_peak(traj, np.asarray(record.t, float), MAX_ACCELERATION)
    elif interpolation in ("cubic", "linear"):
        traj = PiecewisePolynomial.FirstOrderHold(record.t, values)
    else:
        raise ValueError(f"interpolation: unknown option {interpolation!r} "
                         "(one of cubic, linear)")
    if record.extended is None:
        return traj
    t0, t1, mode = record.extended
    first, last = ((np.zeros(2), np.zeros(2)) if mode == "zero"
                   else (values[:, 0], values[:, -1]))
    if t0 < record.t[0]:        # a constant piece before the samples
        head = PiecewisePolynomial.ZeroOrderHold(
            [t0, record.t[0]], np.column_stack([first, first]))
        head.ConcatenateInTime(traj)
        traj = head
    if t1 > record.t[-1]:       # and after them
        traj.ConcatenateInTime(PiecewisePolynomial.ZeroOrderHold(
            [record.t[-1], t1], np.column_stack([last, last])))
    return traj
