"""Loop analysis: the loop broken at the controller output, its margins and sensitivity."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .linear import LinearModel, linearize, log_grid

@dataclass
class Margins:
    """Stability margins of a loop transfer function ``L`` (negative feedback).

    ``phase_margin_deg`` at ``gain_crossover_hz`` (the worst gain crossover);
    ``gain_margin_db`` the factor by which the gain may *rise* before
    instability, at ``phase_crossover_hz`` (phase crossovers with ``|L| < 1``;
    ``inf`` if none); ``gain_reduction_margin_db`` the factor by which it may
    *fall* (phase crossovers with ``|L| > 1``, the conditionally stable
    ones at the friction resonance; ``inf`` if none); ``sensitivity_peak_db``
    ``max |1/(1 + L)|`` and its frequency. All crossovers are listed too.

    Attributes
    ----------
    phase_margin_deg : float
        At the worst gain crossover, deg.
    gain_crossover_hz : float
        Where, Hz.
    gain_margin_db : float
        The gain rise to instability, dB (inf: none).
    phase_crossover_hz : float
        Where, Hz.
    gain_reduction_margin_db : float
        The gain fall to instability, dB.
    sensitivity_peak_db : float
        ``max |1/(1 + L)|``, dB.
    sensitivity_peak_hz : float
        Where, Hz.
    gain_crossovers_hz, phase_crossovers_hz : tuple of float
        Every crossover found, Hz.
    """

    phase_margin_deg: float
    gain_crossover_hz: float
    gain_margin_db: float
    phase_crossover_hz: float
    gain_reduction_margin_db: float
    sensitivity_peak_db: float
    sensitivity_peak_hz: float
    gain_crossovers_hz: list
    phase_crossovers_hz: list


def loop_transfer(diagram) -> LinearModel:
    """The loop broken at the controller output, ``L = -(controller output /
    motor command)``, from a diagram built with ``break_loop=True``.

    With the controller's own minus sign (``v = -H y``), ``L`` is the usual
    negative-feedback loop gain: the loop closes stably around ``1 + L``.

    Parameters
    ----------
    diagram : Diagram
        Built with ``break_loop=True``.

    Returns
    -------
    LinearModel
        From ``motor_voltage_command`` to ``controller_output``.
    """
    if not (diagram.HasInputPort("motor_voltage_command")
            and diagram.HasOutputPort("controller_output")):
        raise ValueError("diagram: build it with build_gree_diagram(..., "
                         "break_loop=True) to analyse the loop")
    lin = linearize(diagram, "motor_voltage_command", "controller_output")
    return LinearModel(A=lin.A, B=lin.B, C=-lin.C, D=-lin.D, states=lin.states,
                       input_port=lin.input_port, output_port=lin.output_port)


def _wrap180(deg):
    return (np.asarray(deg) + 180.0) % 360.0 - 180.0


def _bisect(fn, a, b, iters=60):
    """Root of fn on [a, b] (a sign change), on a log scale of frequency."""
    fa = fn(a)
    for _ in range(iters):
        m = math.sqrt(a * b)
        fm = fn(m)
        if (fm > 0) == (fa > 0):
            a, fa = m, fm
        else:
            b = m
    return math.sqrt(a * b)


def margins(loop: LinearModel, f_min: float = 1e-4, f_max: float = 1e6,
            n: int = 6000) -> Margins:
    """Gain and phase margins and the sensitivity peak of a loop (see
    :class:`Margins`). A log grid of ``n`` points finds each crossover; 60
    bisections on the exact ``L(j 2 pi f)`` refine it.

    Parameters
    ----------
    loop : LinearModel
        The loop transfer (:func:`loop_transfer`).
    f_min, f_max : float
        The frequency range searched, Hz.
    n : int
        Grid points (log spaced) before the crossovers are refined.

    Returns
    -------
    Margins
        Phase and gain margins with their crossovers, and the sensitivity peak.
    """
    f = log_grid(f_min, f_max, n)

    def L(fr):
        return loop.frequency_response([fr])[0]

    Lg = loop.frequency_response(f)
    logmag = np.log(np.abs(Lg))
    phase = np.degrees(np.unwrap(np.angle(Lg)))
    gc = []
    for k in np.nonzero(np.sign(logmag[:-1]) != np.sign(logmag[1:]))[0]:
        gc.append(_bisect(lambda fr: math.log(abs(L(fr))), f[k], f[k + 1]))
    # Phase crossovers: the unwrapped phase passes -180 + 360 m.
    w = _wrap180(phase + 180.0)
    pc = []
    for k in np.nonzero((np.sign(w[:-1]) != np.sign(w[1:]))
                        & (np.abs(w[:-1]) < 90) & (np.abs(w[1:]) < 90))[0]:
        ref = phase[k]

        def offset(fr, ref=ref):
            # The phase of L near the grid point, unwrapped against it.
            ph = math.degrees(np.angle(L(fr)))
            ph += 360.0 * round((ref - ph) / 360.0)
            return _wrap180(ph + 180.0)

        pc.append(_bisect(offset, f[k], f[k + 1]))
    pms = [float(_wrap180(math.degrees(np.angle(L(fr))) + 180.0)) for fr in gc]
    up = [(-20 * math.log10(abs(L(fr))), fr) for fr in pc if abs(L(fr)) < 1]
    down = [(20 * math.log10(abs(L(fr))), fr) for fr in pc if abs(L(fr)) >= 1]
    S = 1.0 / np.abs(1.0 + Lg)
    k = int(np.argmax(S))
    pm_i = int(np.argmin(pms)) if pms else None
    gm = min(up) if up else (math.inf, math.nan)
    return Margins(
        phase_margin_deg=pms[pm_i] if pms else math.inf,
        gain_crossover_hz=gc[pm_i] if pms else math.nan,
        gain_margin_db=gm[0], phase_crossover_hz=gm[1],
        gain_reduction_margin_db=min(down)[0] if down else math.inf,
        sensitivity_peak_db=float(20 * math.log10(S[k])),
        sensitivity_peak_hz=float(f[k]),
        gain_crossovers_hz=gc, phase_crossovers_hz=pc)
