"""Every readout scored against the truth: the readout error is the estimate
less the true boresight elevation (never less the gimbal angle), over a
sidereal track, under the disturbance of :mod:`.structure`.

:func:`readout_diagram` wires the truth (:mod:`gree_drake.pointing.truth`, driven by Drake's
``RandomSource``), the five readouts of :data:`.fusion.READOUTS` and their
errors; :func:`score` simulates it; :func:`readout_table` runs the table of
mean winds and mode amplitudes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Multiplexer, TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from ..units import SIDEREAL_RATE
from ..validation import check_option, check_value
from .fusion import DEFAULT_GIMBAL_ACCEL, READOUTS
from .truth import Plant, plant
from .sensors import gree_loop
from .structure import AntennaDisturbance
from .readout_wiring import add_readout, add_truth, start

#: Sidereal rate, rad/s.
#: Ka band as the DSN states it: a pointing accuracy of 2 mdeg rms (IPN
#: Progress Report 42-164, 2006, for the 34 m BWG antennas at Ka band; 42-159,
#: 2004: "2 mdeg for Ka-band"). No peak is given there.
KA_SOURCE_RMS_MDEG = 2.0
#: This package's own, stricter criterion (not from a source): rms 0.5 mdeg
#: and peak 2 mdeg, a quarter of the source's rms left to the rest of the
#: pointing budget.
KA_PEAK_MDEG, KA_RMS_MDEG = 2.0, 0.5
#: The two criteria by name: ``{name: (rms limit, peak limit)}`` (mdeg).
KA_CRITERIA = {"strict": (KA_RMS_MDEG, KA_PEAK_MDEG),
               "source": (KA_SOURCE_RMS_MDEG, float("inf"))}


def within_ka(rms_mdeg: float, peak_mdeg: float, criterion: str = "strict") -> bool:
    """Whether an error of ``rms_mdeg`` and ``peak_mdeg`` is within Ka band by
    ``criterion`` (:data:`KA_CRITERIA`: ``"strict"``, this package's 0.5 rms
    and 2 peak; ``"source"``, the DSN's 2 mdeg rms).

    Parameters
    ----------
    rms_mdeg, peak_mdeg : float
        The error, mdeg.
    criterion : {'strict', 'source'}
        Which criterion.
    """
    check_option("criterion", criterion, list(KA_CRITERIA))
    rms, peak = KA_CRITERIA[criterion]
    return rms_mdeg <= rms and peak_mdeg <= peak


def track(eps0: float, duration: float, d: AntennaDisturbance, rate: float = SIDEREAL_RATE):
    """``(source, g0, g')``: the pointing-model gimbal of the track ``q = eps0
    + rate t`` (:meth:`AntennaDisturbance.pointing_model`, linearized about
    ``eps0``: the sag's curvature left out is 0.0067 mdeg at most over 660 s
    of sidereal tracking from 0.5 rad; the encoder's pointing model is
    linearized alike, so readout errors do not see it) as a
    ``TrajectorySource`` of ``[g, g', g'']``, its start and its rate.

    Parameters
    ----------
    eps0 : float
        The track's start, rad.
    duration : float
        s.
    d : AntennaDisturbance
        Its sag.
    rate : float
        rad/s.
    """
    slope, offset = d.pointing_model(eps0)
    g0, gdot = slope * eps0 + offset, slope * rate
    pp = PiecewisePolynomial.FirstOrderHold([0.0, duration],
                                            np.array([[g0, g0 + gdot * duration]]))
    return TrajectorySource(pp, output_derivative_order=2), g0, gdot


def readout_diagram(p: Plant, eps0: float | None = None, duration: float = 600.0, readouts=None,
                    log_period: float | None = None, gimbal_accel: float = DEFAULT_GIMBAL_ACCEL,
                    design: Plant | None = None):
    """``(diagram, logger, names, filters, (g0, slope))``: the truth ``p`` on a
    sidereal track from ``eps0`` rad, the readouts ``readouts`` (default all
    of :data:`READOUTS`) and a logger of their errors (rad, one row each in
    ``names`` order) every ``log_period`` s (default the sample period); the
    filters model the gimbal's motion as ``gimbal_accel``; the track's
    pointing-model gimbal starts at ``g0`` and moves at ``slope`` rad/s.

    Parameters
    ----------
    p : Plant
        The truth.
    eps0 : float, optional
        The track's start, rad: the elevation the truth's structure is
        evaluated at (``p.disturbance.elevation``, the default); another is refused.
    duration : float
        The track's length, s.
    readouts : list of str, optional
        Default all.
    log_period : float, optional
        s.
    gimbal_accel : float
        rad/s^2 a sample.
    design : Plant, optional
        The model the filters are designed on (default ``p``: the truth's own).
    """
    eps0 = p.disturbance.elevation if eps0 is None else eps0
    if abs(eps0 - p.disturbance.elevation) > 1e-12:
        raise ValueError(f"eps0: the truth's structure is evaluated at disturbance.elevation "
                         f"= {p.disturbance.elevation:g} rad; build it with the track's start "
                         f"there (got eps0 = {eps0:g})")
    names = list(readouts or READOUTS)
    b = DiagramBuilder()
    src, g0, slope = track(eps0, duration, p.disturbance)
    port = add_truth(b, p, b.AddNamedSystem("track", src).get_output_port())
    est = b.AddNamedSystem("estimates", Multiplexer(len(names) + 1))
    filters = {}
    for i, name in enumerate(names):
        out, f = add_readout(b, design or p, name, port, gimbal_accel)
        if f is not None:
            filters[name] = f
        b.Connect(out, est.get_input_port(i))
    b.Connect(port["boresight"], est.get_input_port(len(names)))
    diff = np.hstack([np.eye(len(names)), -np.ones((len(names), 1))])
    err = b.AddNamedSystem("errors", MatrixGain(diff))
    b.Connect(est.get_output_port(), err.get_input_port())
    log = b.AddNamedSystem("log", VectorLogSink(len(names), log_period or p.dt))
    b.Connect(err.get_output_port(), log.get_input_port())
    return b.Build(), log, names, filters, (g0, slope)


@dataclass(frozen=True)
class ReadoutScore:
    """One readout's error over a run (mdeg): rms and peak after the start-up,
    and its filter's own steady-state rms prediction (``nan`` for a single
    sensor).

    Attributes
    ----------
    readout : str
    rms_mdeg, peak_mdeg, predicted_rms_mdeg : float
    """

    readout: str
    rms_mdeg: float
    peak_mdeg: float
    predicted_rms_mdeg: float

    @property
    def within_ka(self) -> bool:
        """Within this package's strict criterion (rms 0.5, peak 2 mdeg)."""
        return within_ka(self.rms_mdeg, self.peak_mdeg, "strict")

    @property
    def within_ka_source(self) -> bool:
        """Within the DSN's 2 mdeg rms (:data:`KA_SOURCE_RMS_MDEG`)."""
        return within_ka(self.rms_mdeg, self.peak_mdeg, "source")


def score(d: AntennaDisturbance, duration: float = 660.0, settle: float = 60.0,
          seed: int = 0, loop=None, readouts=None, noise=None,
          gimbal_accel: float = DEFAULT_GIMBAL_ACCEL,
          design: AntennaDisturbance | None = None) -> dict:
    """Simulate every readout under ``d`` for ``duration`` s and score it after
    ``settle`` s: ``{readout: ReadoutScore}``. The structure starts in its
    stationary state (a draw of ``seed``); the filters start from the prior
    mean and settle by their own dynamics.

    Parameters
    ----------
    d : AntennaDisturbance
        Structure and wind.
    duration, settle : float
        s.
    seed : int
        The noise's seed.
    loop : SampledLoop, optional
        The GREE (default :func:`.sensors.gree_loop`).
    readouts : list of str, optional
        Default all.
    noise : GreeNoise, optional
        The GREE's noise and drift (default the report's).
    gimbal_accel : float
        The filters' model of the gimbal's motion, rad/s^2 a sample.
    design : AntennaDisturbance, optional
        The structure and wind the filters are designed for (default ``d``);
        it must have as many modes and gust states as ``d``.
    """
    check_value("duration", duration, "positive")
    check_value("settle", settle, "nonnegative")
    if settle >= duration:
        raise ValueError(f"settle: must be below duration {duration:g} s (got {settle:g})")
    loop = loop or gree_loop()
    p = plant(d, loop, noise=noise)
    pd = None if design is None else plant(design, loop, noise=noise)
    if pd is not None and pd.A.shape != p.A.shape:
        raise ValueError("design: must have the truth's modes and gust states "
                         f"({pd.A.shape[0]} states against {p.A.shape[0]})")
    diagram, log, names, filters, (g0, slope) = readout_diagram(
        p, duration=duration, readouts=readouts, gimbal_accel=gimbal_accel, design=pd)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.SetRandomContext(ctx, RandomGenerator(seed))     # before the states are set
    start(diagram, ctx, p, pd or p, g0, slope, filters, seed)
    sim.AdvanceTo(duration)
    data = log.FindLog(ctx)
    keep = data.sample_times() >= settle
    x = np.degrees(data.data()[:, keep]) * 1e3
    return {n: ReadoutScore(n, float(np.sqrt(np.mean(x[i] ** 2))), float(np.max(np.abs(x[i]))),
                            math.degrees(filters[n].sigma) * 1e3 if n in filters else math.nan)
            for i, n in enumerate(names)}


#: The table's mean winds (m/s) and mode amplitudes.
TABLE_WINDS = (0.0, 5.0, 10.0, 15.0)
TABLE_MODE_SCALES = (1.0, 10.0)


def readout_table(winds=TABLE_WINDS, mode_scales=TABLE_MODE_SCALES, duration: float = 660.0,
                  settle: float = 60.0, seed: int = 0, progress=None) -> list:
    """Rows ``{"wind_mps", "mode_scale", "readout", "rms_mdeg", "peak_mdeg",
    "predicted_rms_mdeg", "within_ka", "within_ka_source"}`` of :func:`score` over ``winds`` and
    ``mode_scales``, one seed for all.

    Parameters
    ----------
    winds, mode_scales : sequence of float
        The cases.
    duration, settle : float
        s.
    seed : int
        The noise's seed.
    progress : callable, optional
        Called with ``(wind, scale)`` as each case starts.
    """
    loop, rows = gree_loop(), []
    for s in mode_scales:
        for v in winds:
            if progress:
                progress(v, s)
            for r in score(AntennaDisturbance(wind_mps=v, mode_scale=s), duration, settle,
                           seed, loop).values():
                rows.append({"wind_mps": v, "mode_scale": s, "readout": r.readout,
                             "rms_mdeg": r.rms_mdeg, "peak_mdeg": r.peak_mdeg,
                             "predicted_rms_mdeg": r.predicted_rms_mdeg,
                             "within_ka": r.within_ka,
                             "within_ka_source": r.within_ka_source})
    return rows


def ka_limits(mode_scale: float = 1.0, winds=tuple(float(v) for v in range(0, 21)),
              duration: float = 240.0, settle: float = 60.0, seed: int = 0,
              criterion: str = "strict") -> dict:
    """``{readout: wind}``: the lowest wind of ``winds`` (m/s) at which each
    readout leaves Ka band by ``criterion`` (:func:`within_ka`), ``None``
    if it never does on the grid, ``0.0`` if it is out already in calm air.

    Parameters
    ----------
    mode_scale : float
        The modes' amplitude.
    winds : sequence of float
        The grid, m/s, rising.
    duration, settle : float
        Each run's, s.
    seed : int
        The noise's seed.
    criterion : {'strict', 'source'}
        Which Ka criterion (:data:`KA_CRITERIA`).
    """
    check_option("criterion", criterion, list(KA_CRITERIA))
    loop = gree_loop()
    out = {name: None for name in READOUTS}
    for v in winds:
        pending = [n for n, w in out.items() if w is None]
        if not pending:
            break
        res = score(AntennaDisturbance(wind_mps=v, mode_scale=mode_scale), duration, settle,
                    seed, loop, readouts=pending)
        for n, r in res.items():
            if not within_ka(r.rms_mdeg, r.peak_mdeg, criterion):
                out[n] = v
    return out


def table_markdown(rows) -> str:
    """The rows of :func:`readout_table` as a Markdown table (mdeg, rms / peak;
    ``*`` outside the strict Ka criterion, ``**`` outside the DSN's 2 mdeg rms too).

    Parameters
    ----------
    rows : list of dict
        :func:`readout_table`'s.
    """
    names = list(dict.fromkeys(r["readout"] for r in rows))
    cases = list(dict.fromkeys((r["mode_scale"], r["wind_mps"]) for r in rows))
    head = "| modes | wind m/s | " + " | ".join(names) + " |"
    lines = [head, "|" + " --- |" * (len(names) + 2)]
    for s, v in cases:
        cells = []
        for n in names:
            r = next(x for x in rows if x["readout"] == n and x["mode_scale"] == s
                     and x["wind_mps"] == v)
            mark = "" if r["within_ka"] else (" *" if r["within_ka_source"] else " **")
            cells.append(f"{r['rms_mdeg']:.3g} / {r['peak_mdeg']:.3g}{mark}")
        lines.append(f"| {s:g}x | {v:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
