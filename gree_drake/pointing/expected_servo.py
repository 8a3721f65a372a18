"""The pointing error with the servo closed on a readout, computed, not
simulated: :func:`~gree_drake.pointing.study.pointing_run`'s diagram (the
truth, the readout, the servo reading it one sample late, the axis, the
pointing-model gimbal) as one linear system driven by unit white noise, its
moments carried as in :mod:`gree_drake.pointing.expected`.

The stacked state is ``[truth, filter, servo, axis, held, command c, c', 1]``
(the last a constant, for the sag's offset). At each sample the torque is
``Cs xs + Ds [c, c', 0, held]``, the axis reads ``[q, q', q''] = Ca xa + Da
tau``, the gimbal ``g = slope [q, q', q''] + [offset, 0, 0]`` drives the
truth, and the held reading takes the estimate for the next sample.
"""
from __future__ import annotations

import math

import numpy as np

from ..examples.antenna import AntennaParams
from ..validation import check_value
from .expected import initial_covariance, window_moments
from .fusion import READOUTS, FusedReadout
from .plant import PLANT_OUTPUTS, Plant
from .scoring import SIDEREAL_RATE
from .study import axis_system, servo_system
from .wiring import start_states


def _mats(system):
    return system.A(), system.B(), system.C(), system.D()


def servo_closed_system(p: Plant, readout: str, f: FusedReadout | None, a: AntennaParams,
                        slope: float, offset: float):
    """``(Abar, Bbar, ce, de, index)``: the servo closed on ``readout`` (its
    filter ``f``, None for a single sensor), the pointing error ``ce z + de w``
    (boresight less command) and ``index``, the blocks' slices by name.

    Parameters
    ----------
    p : Plant
        The truth.
    readout : str
        Of :data:`~gree_drake.pointing.fusion.READOUTS`.
    f : FusedReadout or None
        Its filter.
    a : AntennaParams
        The axis and servo.
    slope, offset : float
        The pointing model's gimbal ``g = slope q + offset``.
    """
    h, nn, n = p.period, p.n_noise, p.A.shape[0]
    As, Bs, Cs, Ds = _mats(servo_system(a, h))
    Aa, Ba, Ca, Da = _mats(axis_system(a, h))
    nf = 0 if f is None else f.Af.shape[0]
    sizes = {"truth": n, "filter": nf, "servo": As.shape[0], "axis": Aa.shape[0], "held": 1,
             "command": 2, "one": 1}
    idx, i = {}, 0
    for k, s in sizes.items():
        idx[k], i = slice(i, i + s), i + s
    N = i
    # torque row: tau = T z (the servo's input [c, c', c''=0, held])
    T = np.zeros(N)
    T[idx["servo"]] = Cs[0]
    c0 = idx["command"].start
    T[c0], T[c0 + 1], T[idx["held"].start] = Ds[0, 0], Ds[0, 1], Ds[0, 3]
    # the axis's [q, q', q''] and the gimbal [g, g', g''] as rows of z
    Q = np.zeros((3, N))
    Q[:, idx["axis"]] = Ca
    Q += np.outer(Da[:, 0], T)
    Gm = slope * Q
    Gm[0, idx["one"].start] += offset
    # the truth's outputs y = Cy z + Dw w
    Cy = np.zeros((len(PLANT_OUTPUTS), N))
    Cy[:, idx["truth"]] = p.C
    Cy += p.D[:, nn:nn + 3] @ Gm
    Dw = p.D[:, :nn]
    rows = [PLANT_OUTPUTS.index(s) for s in READOUTS[readout]]
    if f is None:
        Ce, De = Cy[rows[0]], Dw[rows[0]]
    else:
        Ce = f.Df[0] @ Cy[rows]
        Ce[idx["filter"]] += f.Cf[0]
        De = f.Df[0] @ Dw[rows]
    A, B = np.zeros((N, N)), np.zeros((N, nn))
    t = idx["truth"]
    A[t, t] = p.A
    A[t] += p.B[:, nn:nn + 3] @ Gm
    B[t] = p.B[:, :nn]
    if f is not None:
        s = idx["filter"]
        A[s, s] = f.Af
        A[s] += f.Bf @ Cy[rows]
        B[s] = f.Bf @ Dw[rows]
    sv = idx["servo"]
    A[sv, sv] = As
    A[sv, c0], A[sv, c0 + 1], A[sv, idx["held"].start] = Bs[:, 0], Bs[:, 1], Bs[:, 3]
    A[idx["axis"], idx["axis"]] = Aa
    A[idx["axis"]] += np.outer(Ba[:, 0], T)
    A[idx["held"].start] = Ce                           # the estimate, held a sample
    B[idx["held"].start] = De
    A[c0, c0], A[c0, c0 + 1], A[c0 + 1, c0 + 1] = 1.0, h, 1.0
    A[idx["one"].start, idx["one"].start] = 1.0
    b = PLANT_OUTPUTS.index("boresight")
    ce, de = Cy[b].copy(), Dw[b].copy()
    ce[c0] -= 1.0
    return A, B, ce, de, idx


def expected_pointing(p: Plant, design: Plant, readout: str, f: FusedReadout | None,
                      duration: float, settle: float, antenna: AntennaParams | None = None,
                      grid_s: float = 2.0) -> float:
    """The expected pointing error's rms (mdeg) over ``settle..duration`` s of
    :func:`~gree_drake.pointing.study.pointing_run` (the truth ``p``, the
    servo on ``readout`` through ``f`` designed on ``design``), from its start.

    Parameters
    ----------
    p, design : Plant
        The truth and the filter's model.
    readout : str
        Of :data:`~gree_drake.pointing.fusion.READOUTS`.
    f : FusedReadout or None
        Its filter (None for a single sensor).
    duration, settle : float
        s.
    antenna : AntennaParams, optional
        The axis and servo (the example's).
    grid_s : float
        The window is sampled this often, s.
    """
    check_value("duration", duration, "positive")
    check_value("settle", settle, "nonnegative")
    if settle >= duration:
        raise ValueError(f"settle: must be below duration {duration:g} s (got {settle:g})")
    if (f is None) != (len(READOUTS[readout]) == 1):
        raise ValueError(f"f: {readout} needs {'no' if f is None else 'a'} filter")
    d = p.disturbance
    eps0 = d.elevation
    slope, offset = d.pointing_model(eps0)
    A, B, ce, de, idx = servo_closed_system(p, readout, f, antenna or AntennaParams(),
                                            slope, offset)
    q0 = (eps0 - offset - d.mean_flexure()) / slope
    g0 = slope * q0 + offset
    m = np.zeros(A.shape[0])
    x0, states = start_states(p, design, g0, 0.0, {} if f is None else {readout: f})
    m[idx["truth"]] = x0
    if f is not None:
        m[idx["filter"]] = states[readout]
    m[idx["servo"]] = [0.0, eps0, 0.0]
    m[idx["axis"]] = [q0, 0.0]
    m[idx["held"]] = eps0
    m[idx["command"]] = [eps0, SIDEREAL_RATE]
    m[idx["one"]] = 1.0
    P = initial_covariance(p, m.size, idx["truth"].start)
    _, ms, _ = window_moments(A, B, ce[None, :], de[None, :], m, P, p.period, settle, duration,
                              grid_s)
    return math.sqrt(max(float(ms[0]), 0.0)) * math.degrees(1.0) * 1e3
