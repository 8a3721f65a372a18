"""The pointing error with the servo closed on a readout, computed, not
simulated: :func:`~gree_drake.pointing.servo_study.pointing_run`'s diagram (the
truth, the readout, the servo reading it one sample late, the axis, the
pointing-model gimbal) as one linear system driven by unit white noise, its
moments carried as in :mod:`gree_drake.pointing.expected`.

The stacked state is ``[truth, filter, drive, held, command c, c', 1]``
(the last a constant, for the sag's offset). The drive (a
:class:`~.drive.DriveModel`: the example's PID on its rigid axis, or the
DSN's loops on the flexible drive) takes ``[c, c', held, tau_w]``, the wind's
torque from the truth's gust, and gives ``[q, q', q'']``; the gimbal ``g =
slope [q, q', q''] + [offset, 0, 0]`` drives the truth, and the held reading
takes the estimate for the next sample.
"""
from __future__ import annotations

import math

import numpy as np

from .axis import AntennaParams
from ..validation import check_value
from .expected import initial_covariance, window_moments
from .fusion import READOUTS, FusedReadout
from .antenna_blocks import WindTorqueParams
from .drive import DriveModel, DriveParams, design_dsn_servo, dsn_drive_model
from .structure import structure_model
from .truth import PLANT_OUTPUTS, Plant
from ..units import SIDEREAL_RATE
from .servo_study import axis_system, servo_system
from .readout_wiring import start_states


def _mats(system):
    return system.A(), system.B(), system.C(), system.D()


def pid_drive_model(a: AntennaParams, h: float) -> DriveModel:
    """The example's PID servo (:func:`~.servo_study.servo_system`) on its rigid
    axis (:func:`~.servo_study.axis_system`) as one :class:`~.drive.DriveModel`
    (states ``[z, m, m', q, q']``; no wind torque).

    Parameters
    ----------
    a : AntennaParams
        The axis and servo.
    h : float
        The sample period, s.
    """
    As, Bs, Cs, Ds = _mats(servo_system(a, h))
    Aa, Ba, Ca, Da = _mats(axis_system(a, h))
    u = [0, 1, 3]                                   # the servo's c, c', measured (c'' = 0)
    ns, na = As.shape[0], Aa.shape[0]
    A = np.block([[As, np.zeros((ns, na))], [Ba @ Cs, Aa]])
    B = np.block([[Bs[:, u], np.zeros((ns, 1))], [Ba @ Ds[:, u], Ba]])
    C = np.hstack([Da @ Cs, Ca])
    D = np.hstack([Da @ Ds[:, u], Da])
    return DriveModel(A=A, B=B, C=C, D=D, rest_q=np.array([0.0, 0, 0, 1, 0]),
                      rest_cmd=np.array([0.0, 1, 0, 0, 0]), wind_slope=0.0,
                      name="the example's PID, rigid axis")


def servo_closed_system(p: Plant, readout: str, f: FusedReadout | None, drive: DriveModel,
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
    drive : DriveModel
        The servo and axis (:func:`pid_drive_model`,
        :func:`~.drive.dsn_drive_model`).
    slope, offset : float
        The pointing model's gimbal ``g = slope q + offset``.
    """
    h, nn, n = p.dt, p.n_noise, p.A.shape[0]
    Ad, Bd, Cd, Dd = drive.A, drive.B, drive.C, drive.D
    nf = 0 if f is None else f.A.shape[0]
    sizes = {"truth": n, "filter": nf, "drive": Ad.shape[0], "held": 1, "command": 2, "one": 1}
    idx, i = {}, 0
    for k, s in sizes.items():
        idx[k], i = slice(i, i + s), i + s
    N = i
    c0, hd = idx["command"].start, idx["held"].start
    # the drive's input u = U z: [c, c', held, the wind's torque on the gust]
    U = np.zeros((4, N))
    U[0, c0], U[1, c0 + 1], U[2, hd] = 1.0, 1.0, 1.0
    if drive.wind_slope:
        S = p.blocks["structure"]
        t0 = idx["truth"].start
        U[3, t0 + S.start:t0 + S.stop] = (drive.wind_slope
                                          * structure_model(p.disturbance).output_row("gust"))
    # the axis's [q, q', q''] and the gimbal [g, g', g''] as rows of z
    Q = Dd @ U
    Q[:, idx["drive"]] += Cd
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
        Ce = f.D[0] @ Cy[rows]
        Ce[idx["filter"]] += f.C[0]
        De = f.D[0] @ Dw[rows]
    A, B = np.zeros((N, N)), np.zeros((N, nn))
    t = idx["truth"]
    A[t, t] = p.A
    A[t] += p.B[:, nn:nn + 3] @ Gm
    B[t] = p.B[:, :nn]
    if f is not None:
        s = idx["filter"]
        A[s, s] = f.A
        A[s] += f.B @ Cy[rows]
        B[s] = f.B @ Dw[rows]
    dv = idx["drive"]
    A[dv] = Bd @ U
    A[dv, dv] += Ad
    A[hd] = Ce                                      # the estimate, held a sample
    B[hd] = De
    A[c0, c0], A[c0, c0 + 1], A[c0 + 1, c0 + 1] = 1.0, h, 1.0
    A[idx["one"].start, idx["one"].start] = 1.0
    b = PLANT_OUTPUTS.index("boresight")
    ce, de = Cy[b].copy(), Dw[b].copy()
    ce[c0] -= 1.0
    return A, B, ce, de, idx


def expected_pointing(p: Plant, design: Plant, readout: str, f: FusedReadout | None,
                      duration: float, settle: float, antenna: AntennaParams | None = None,
                      grid_s: float = 2.0, drive: DriveModel | None = None) -> float:
    """The expected pointing error's rms (mdeg) over ``settle..duration`` s of
    :func:`~gree_drake.pointing.servo_study.pointing_run` (the truth ``p``, the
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
    drive : DriveModel, optional
        The servo and axis (default the example's PID on ``antenna``,
        :func:`pid_drive_model`; :func:`~.drive.dsn_drive_model` for the DSN's).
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
    drive = drive or pid_drive_model(antenna or AntennaParams(), p.dt)
    A, B, ce, de, idx = servo_closed_system(p, readout, f, drive, slope, offset)
    q0 = (eps0 - offset - d.mean_flexure()) / slope
    g0 = slope * q0 + offset
    m = np.zeros(A.shape[0])
    x0, states = start_states(p, design, g0, 0.0, {} if f is None else {readout: f})
    m[idx["truth"]] = x0
    if f is not None:
        m[idx["filter"]] = states[readout]
    m[idx["drive"]] = drive.rest_at(q0, eps0)
    m[idx["held"]] = eps0
    m[idx["command"]] = [eps0, SIDEREAL_RATE]
    m[idx["one"]] = 1.0
    P = initial_covariance(p, m.size, idx["truth"].start)
    _, ms, _ = window_moments(A, B, ce[None, :], de[None, :], m, P, p.dt, settle, duration,
                              grid_s)
    return math.sqrt(max(float(ms[0]), 0.0)) * math.degrees(1.0) * 1e3


def dsn_pointing(p: Plant, design: Plant, readout: str, f: FusedReadout | None,
                 duration: float, settle: float, drive: DriveParams | None = None,
                 wind_torque: WindTorqueParams | None = None, grid_s: float = 2.0) -> float:
    """:func:`expected_pointing` with the DSN-structured servo on the
    flexible drive (:func:`~.drive.dsn_drive_model` of ``drive`` and its
    :func:`~.drive.design_dsn_servo` gains), the wind's torque on the axis
    from the truth's gust (``wind_torque`` at the truth's mean wind).

    Parameters
    ----------
    p, design : Plant
        The truth and the filter's model.
    readout : str
        Of :data:`~gree_drake.pointing.fusion.READOUTS`.
    f : FusedReadout or None
        Its filter.
    duration, settle : float
        s.
    drive : DriveParams, optional
        The drive.
    wind_torque : WindTorqueParams, optional
        The wind's moment.
    grid_s : float
        The window is sampled this often, s.
    """
    drive = drive or DriveParams()
    slope = (wind_torque or WindTorqueParams()).slope(p.disturbance.wind_mps)
    model = dsn_drive_model(p.dt, drive, design_dsn_servo(drive), slope)
    return expected_pointing(p, design, readout, f, duration, settle, grid_s=grid_s,
                             drive=model)
