"""The sampled loop's analysis: the discretized plant, every input and
output named, in closed loop with the controller as realized
(:mod:`gree_drake.controllers.lqg`); the sensor-noise-to-drive rms by the
discrete Lyapunov equation (Drake's ``RealDiscreteLyapunovEquation``), the
error rejection ``|theta1 / eps|``, and the margins of the loop broken at
the plant input (:func:`input_margins`, with the disk margin).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RealDiscreteLyapunovEquation

from ..controllers.lqg import SampledLqg
from ..diagram.build import ModelOptions
from ..params import GreeParams
from .loop import Margins, margins
from .open_loop import PlantModel, plant_model
from ..holds import zoh
from ..statespace import StateSpace
from .readout import append_sampled
from .lqg_design import REPORT_NOISE_DENSITY


# ---------------------------------------------------------------- analysis
#: Inputs of the sampled loop, in order: elevation (3 columns), base vibration
#: (2), sensor tilt noise (1), a torque on the rotor (1).
LOOP_INPUTS = ("eps", "eps_dot", "eps_ddot", "vib_x", "vib_y", "sensor_noise", "torque")


#: Outputs of the sampled loop: the applied voltage (V), theta1 (rad) and the
#: readout, the controller's estimate of eps (rad).
LOOP_OUTPUTS = ("drive", "theta1", "readout")


@dataclass(frozen=True, eq=False, repr=False)
class SampledLoop(StateSpace):
    """The discretized plant in closed loop with the controller, unsaturated:
    a sampled :class:`~gree_drake.statespace.StateSpace` ``s[k+1] = A s[k] +
    B u[k]`` on ``s = [x, q, r]`` (``dt`` the sample period), inputs
    :data:`LOOP_INPUTS` held over the sample, outputs :data:`LOOP_OUTPUTS`
    (``drive``, ``theta1``, ``readout``, each also a one-row property of
    ``C``; only the readout feels the inputs at once, through
    ``readout_feedthrough``, its row of ``D``).

    Attributes
    ----------
    A, B, C, D, dt, states, inputs, outputs
        The model, as :class:`~gree_drake.statespace.StateSpace`'s.
    design : SampledLqg
        The controller's design.
    plant : PlantModel
        The plant.
    """

    design: SampledLqg = None
    plant: PlantModel = None

    def _row(self, name: str) -> np.ndarray:
        return self.C[[self.output_index(name)]]

    drive = property(lambda self: self._row("drive"))
    theta1 = property(lambda self: self._row("theta1"))
    readout = property(lambda self: self._row("readout"))
    readout_feedthrough = property(lambda self: self.D[[self.output_index("readout")]])

    def poles(self) -> np.ndarray:
        """Closed-loop poles as continuous-time equivalents ``ln(z)/h`` (rad/s);
        a pole at ``z = 0`` (a pure delay state, settled in one sample) is
        ``-inf``."""
        z = np.linalg.eigvals(self.A).astype(complex)
        s = np.full(z.shape, -np.inf + 0j)
        live = np.abs(z) > 0
        s[live] = np.log(z[live]) / self.dt
        return np.sort_complex(s)

    def spectral_radius(self) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.A))))

    def stable(self) -> bool:
        return self.spectral_radius() < 1.0

    def noise_rms(self, density: float = REPORT_NOISE_DENSITY,
                  readout_hz: float | None = None) -> dict:
        """Rms of the drive voltage (V), ``theta1`` (rad) and the readout error
        (rad; through a first-order filter of ``readout_hz`` when given, at the
        sample rate) from white tilt noise of one-sided ``density``
        (rad/sqrt(Hz)), held over each sample (variance ``density^2 / (2 h)``).
        Discrete Lyapunov equation (Drake's ``RealDiscreteLyapunovEquation``)."""
        if not self.stable():
            return {"drive_V": math.inf, "theta1_rad": math.inf, "readout_rad": math.inf}
        F, e, rows = self._with_readout_filter(readout_hz)
        X = RealDiscreteLyapunovEquation(F.T, e @ e.T * density ** 2 / (2 * self.dt))
        return {k: math.sqrt(max((row @ X @ row.T).item(), 0.0)) for k, row in rows.items()}

    def noise_dc_gain(self) -> float:
        """The readout's error per radian of a constant sensor tilt error (a
        bias): what a drift of the sensor does to the reading."""
        e = self.B[:, [LOOP_INPUTS.index("sensor_noise")]]
        x = np.linalg.solve(np.eye(self.A.shape[0]) - self.A, e)
        return float(abs((self.readout @ x).item()))

    def _with_readout_filter(self, readout_hz):
        """``(F, e, rows)``: the loop with, for ``readout_hz``, the readout's
        first-order filter appended (its state last); ``e`` the noise column."""
        e = self.B[:, [LOOP_INPUTS.index("sensor_noise")]]
        rows = {"drive_V": self.drive, "theta1_rad": self.theta1, "readout_rad": self.readout}
        if readout_hz is None:
            return self.A, e, rows
        F, e, filtered = append_sampled(self.A, e, self.readout, readout_hz, self.dt)
        pad = {k: np.hstack([v, np.zeros((1, 1))]) for k, v in rows.items()}
        pad["readout_rad"] = filtered
        return F, e, pad

    def elevation_response(self, f_hz, row: str = "theta1") -> np.ndarray:
        """``row / eps`` at the sample instants for the elevation a sinusoid
        at each of ``f_hz`` (Hz): exact for the sampled-data loop. Over a
        sample the plant moves from ``x`` to ``Phi x + (z I - Phi) x_p``, with
        ``x_p = (j w I - A)^-1 B_eps [1, j w, -w^2]`` its forced response; the
        controller reads the elevation (the encoder) at the instant."""
        out = []
        r = {"theta1": self.theta1, "readout": self.readout, "drive": self.drive}[row]
        pl, n = self.plant, self.plant.nstates
        Phi = self.A[:n, :n]
        for f in np.atleast_1d(f_hz):
            wv = 2 * math.pi * f
            z = np.exp(1j * wv * self.dt)
            e = np.array([1.0, 1j * wv, -wv * wv])
            forcing = self.B[:, :3] @ e                 # the controller's rows: exact
            x_p = np.linalg.solve(1j * wv * np.eye(n) - pl.A, pl.B_eps @ e)
            forcing[:n] = (z * np.eye(n) - Phi) @ x_p
            x = np.linalg.solve(z * np.eye(self.A.shape[0]) - self.A, forcing)
            y = (r @ x).item()
            if row == "readout":                  # the encoder reads eps at once
                y += (self.readout_feedthrough[:, :3] @ e).item()
            out.append(complex(y))
        return np.array(out)


def observer_slope(design: SampledLqg, sliding: bool = False) -> float:
    """The slope (N m/rad) of the torque correction the controller is told,
    linearized: the Dahl torque's slope (``Tc / tau_c`` just after a reversal,
    0 once sliding) less the design's spring. 0 without an observer.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    sliding : bool
        Once sliding (0) or just after a reversal.
    """
    p = design.observer_params
    if p is None:
        return 0.0
    return (0.0 if sliding else p.friction.Tc / p.friction.tau_c) - design.design_spring


def _closed_loop_blocks(design: SampledLqg, plant: PlantModel, slope: float):
    """The sampled loop's pieces: the plant's ZOH ``(Phi, Gam)`` on inputs
    ``[u, LOOP_INPUTS...]``, and the controller's rows. State ``[x, ctrl]``;
    the friction observer's correction is ``slope`` times the encoder angle
    at the sample (it reads the encoder when the controller does)."""
    h, n = design.period, plant.nstates
    ins = np.hstack([plant.B_u, plant.B_eps, plant.B_vib, plant.B_noise, plant.B_torque])
    Phi, Gam = zoh(plant.A, ins, h)
    m = design.A.shape[0]
    Ad, Bd, G = design.update_matrices()      # controller: [q, r, o], inputs [y, c, T]
    nc = Ad.shape[0]
    Cy = np.vstack([plant.output_row("accelerometer_voltage"),
                    plant.output_row("encoder_angle")])
    Dy = np.vstack([plant.D_eps[plant.output_index("accelerometer_voltage")],
                    plant.D_eps[plant.output_index("encoder_angle")]])
    # the controller's inputs [y, T] from the plant: T = slope * beta
    Cin = np.vstack([Cy, slope * Cy[1:2]])
    Din = np.vstack([Dy, slope * Dy[1:2]])
    S = n + nc
    F = np.zeros((S, S))
    E = np.zeros((S, len(LOOP_INPUTS)))
    F[:n, :n] = Phi
    E[:n] = Gam[:, 1:]
    # c = G [q, r, o, y, T]
    Gq, Gin = G[:, :nc], G[:, nc:]
    Bin, Bc = np.hstack([Bd[:, :2], Bd[:, 3:]]), Bd[:, 2:3]
    c = slice(n, S)
    F[c, c] = Ad + Bc @ Gq
    F[c, :n] = (Bin + Bc @ Gin) @ Cin
    E[c, :3] = (Bin + Bc @ Gin) @ Din
    return F, E, Phi, Gam, Cy, Dy, m, nc


def sampled_loop(design: SampledLqg, params: GreeParams | None = None,
                 options: ModelOptions | None = None,
                 plant: PlantModel | None = None,
                 observer_slope_Nm_per_rad: float | None = None) -> SampledLoop:
    """``design`` on the plant of ``params`` / ``options`` (default: the full
    model, physical sensor, the bearing's linear spring), its friction
    observer linearized at ``observer_slope_Nm_per_rad`` (default
    :func:`observer_slope`: just after a reversal).

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    params : GreeParams, optional
        Tables 1-2 by default (SI).
    options : ModelOptions, optional
        The plant's options.
    plant : PlantModel, optional
        The plant itself.
    observer_slope_Nm_per_rad : float, optional
        As :func:`input_loop`.
    """
    plant = plant or plant_model(params, options)
    slope = observer_slope(design) if observer_slope_Nm_per_rad is None \
        else observer_slope_Nm_per_rad
    F, E, Phi, Gam, Cy, Dy, m, nc = _closed_loop_blocks(design, plant, slope)
    n, S = plant.nstates, F.shape[0]
    # over [t_k, t_k+1) the drive holds the register's new value r[k+1] =
    # q[k][-1], the command computed at t_k-1 (Drake updates the state at t_k)
    F[:n, n + m - 1] = Gam[:, 0]
    drive = np.zeros((1, S))
    drive[0, n + m - 1] = 1.0
    theta1 = np.zeros((1, S))
    theta1[0, :n] = plant.output_row("elevation_error")
    # readout: the filtered estimate of eps at the sample (the register's next value)
    k_eps = design.state_names.index("eps")
    I_MC = np.eye(m) - design.M @ design.C
    # ... with the friction observer's torque T = slope * beta (fT T)
    f_T = design.torque_update()[k_eps] * slope
    readout = np.zeros((1, S))
    readout[0, n:n + m] = I_MC[k_eps]
    readout[0, :n] = design.M[k_eps] @ Cy + f_T * Cy[1]
    feed = np.zeros((1, len(LOOP_INPUTS)))
    feed[0, :3] = design.M[k_eps] @ Dy + f_T * Dy[1]
    return SampledLoop(A=F, B=E, C=np.vstack([drive, theta1, readout]),
                       D=np.vstack([np.zeros((2, len(LOOP_INPUTS))), feed]), dt=design.period,
                       inputs=LOOP_INPUTS, outputs=LOOP_OUTPUTS, design=design, plant=plant)


class _DiscreteLoop:
    """A discrete SISO transfer ``c (z I - a)^-1 b + d`` with ``frequency_response``,
    for :func:`gree_drake.analysis.loop.margins`."""

    def __init__(self, a, b, c, d, period):
        self.a, self.b, self.c, self.d, self.h = a, b, c, d, period

    def frequency_response(self, f_hz):
        z = np.exp(2j * math.pi * np.atleast_1d(np.asarray(f_hz, float)) * self.h)
        eye = np.eye(self.a.shape[0])
        x = np.linalg.solve(z[:, None, None] * eye - self.a,      # one solve a frequency,
                            np.broadcast_to(self.b, (z.size,) + self.b.shape))   # batched
        return (self.c @ x)[:, 0, 0] + self.d


def input_loop(design: SampledLqg, plant: PlantModel,
               observer_slope_Nm_per_rad: float | None = None) -> _DiscreteLoop:
    """The loop broken at the plant input: ``L = -(command reaching the
    drive) / (voltage applied)``, with the hold, the computation delay, the
    controller as realized and its friction observer linearized (as
    :func:`sampled_loop`).

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    plant : PlantModel
        The plant it runs on.
    observer_slope_Nm_per_rad : float, optional
        The observer's linearized slope (default :func:`observer_slope`), N m/rad.
    """
    slope = observer_slope(design) if observer_slope_Nm_per_rad is None \
        else observer_slope_Nm_per_rad
    F, E, Phi, Gam, Cy, Dy, m, nc = _closed_loop_blocks(design, plant, slope)
    n, S = plant.nstates, F.shape[0]
    b = np.zeros((S, 1))
    b[:n] = Gam[:, :1]
    c = np.zeros((1, S))
    c[0, n + m - 1] = -1.0                   # L = -(command held next) / (applied)
    return _DiscreteLoop(F, b, c, 0.0, design.period)


@dataclass
class InputMargins:
    """Margins at the plant input: classical (:class:`Margins`: its crossovers
    and gain margins), ``phase_margin_deg`` the least distance of the phase
    from -180 deg (mod 360, either way round: a loop with integrators and a
    lightly damped mode crosses ``|L| = 1`` with phase lead as well as lag) at
    ``phase_margin_hz``, and the balanced disk margin ``alpha`` with the
    gain (dB) and phase (deg) it guarantees together.

    Attributes
    ----------
    classical : Margins
        Crossovers and gain margins.
    phase_margin_deg : float
        Least phase distance from -180 deg, deg.
    phase_margin_hz : float
        Where, Hz.
    disk_alpha : float
        The balanced disk margin.
    disk_gain_db, disk_phase_deg : float
        The gain (dB) and phase (deg) variation it guarantees together.
    """

    classical: Margins
    phase_margin_deg: float
    phase_margin_hz: float
    disk_alpha: float
    disk_gain_db: float
    disk_phase_deg: float


def input_margins(design: SampledLqg, plant: PlantModel, n: int = 4000,
                  observer_slope_Nm_per_rad: float | None = None) -> InputMargins:
    """:class:`InputMargins` of :func:`input_loop`, up to just below Nyquist.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    plant : PlantModel
        The plant it runs on.
    n : int
        Frequency grid points.
    observer_slope_Nm_per_rad : float, optional
        As :func:`input_loop`.
    """
    loop = input_loop(design, plant, observer_slope_Nm_per_rad)
    f_nyq = 0.5 / design.period
    m = margins(loop, f_min=1e-4, f_max=0.999 * f_nyq, n=n)
    f = np.geomspace(1e-4, 0.999 * f_nyq, n)
    Lf = loop.frequency_response(f)
    peak = float(np.max(np.abs(1.0 / (1.0 + Lf) - 0.5)))
    alpha = 1.0 / peak
    if alpha >= 2.0:
        gain_db, phase = math.inf, 180.0
    else:
        gain_db = 20 * math.log10((2 + alpha) / (2 - alpha))
        phase = math.degrees(2 * math.atan(alpha / 2))
    pms = [(180.0 - abs((math.degrees(np.angle(loop.frequency_response([fc])[0])) + 180.0)
                        % 360.0 - 180.0), fc) for fc in m.gain_crossovers_hz]
    pm, f_pm = min(pms) if pms else (math.inf, math.nan)
    return InputMargins(classical=m, phase_margin_deg=pm, phase_margin_hz=f_pm,
                        disk_alpha=alpha, disk_gain_db=gain_db, disk_phase_deg=phase)
#: Frequencies of the rejection and readout figures, Hz.
FIGURE_HZ = (0.01, 1.0, 20.0)
#: The band (Hz) over which :func:`peak_response` finds the worst rejection and
#: readout error: an antenna's structural modes and its servo's bandwidth.
PEAK_BAND_HZ = (0.1, 20.0)


def peak_response(loop: SampledLoop, row: str = "theta1", band=PEAK_BAND_HZ,
                  n: int = 400) -> tuple:
    """``(peak, f_hz)``: the largest ``|theta1/eps|`` (``row="theta1"``) or
    ``|readout/eps - 1|`` (``"readout"``) over ``band`` on a log grid, and
    where. The three figure frequencies can miss a resonance between them.

    Parameters
    ----------
    loop : SampledLoop
        The closed loop.
    row : {'theta1', 'readout'}
        Which response.
    band : (float, float)
        Hz.
    n : int
        Log grid points.
    """
    f = np.geomspace(band[0], band[1], n)
    h = loop.elevation_response(f, row)
    mag = np.abs(h - 1.0) if row == "readout" else np.abs(h)
    k = int(np.argmax(mag))
    return float(mag[k]), float(f[k])


def figures_of_merit(design: SampledLqg, stuck: PlantModel, sliding: PlantModel,
             density: float = REPORT_NOISE_DENSITY) -> dict:
    """The figures of merit of ``design`` (SI, dB, deg): the sensor noise's
    drive, ``theta1`` and readout rms; the rejection ``|theta1/eps|`` and the
    readout error ``|readout/eps - 1|`` at :data:`FIGURE_HZ` and their peaks
    over :data:`PEAK_BAND_HZ` (:func:`peak_response`; stuck bearing);
    the margins at the plant input in both regimes.

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    stuck, sliding : PlantModel
        The two bearing regimes.
    density : float
        The sensor's tilt noise, rad/sqrt(Hz).
    """
    out = {}
    for regime, plant in (("stuck", stuck), ("sliding", sliding)):
        slope = observer_slope(design, sliding=regime == "sliding")
        loop = sampled_loop(design, plant=plant, observer_slope_Nm_per_rad=slope)
        out[f"{regime}_stable"] = loop.stable()
        if not loop.stable():
            continue
        m = input_margins(design, plant, n=1500, observer_slope_Nm_per_rad=slope)
        out[f"{regime}_pm_deg"] = m.phase_margin_deg
        out[f"{regime}_gm_db"] = m.classical.gain_margin_db
        out[f"{regime}_disk_deg"] = m.disk_phase_deg
        if regime == "stuck":
            out.update({f"{k}_rms": v for k, v in loop.noise_rms(density).items()})
            out["rejection_db"] = list(20 * np.log10(np.abs(
                loop.elevation_response(FIGURE_HZ))))
            out["readout_error_db"] = list(20 * np.log10(np.abs(
                loop.elevation_response(FIGURE_HZ, "readout") - 1)))
            for row, key in (("theta1", "peak_rejection"), ("readout", "peak_readout_error")):
                peak, f_pk = peak_response(loop, row)
                out[f"{key}_db"], out[f"{key}_hz"] = 20 * math.log10(peak), f_pk
    return out


def evaluate_margins(design: SampledLqg, stuck: PlantModel, sliding: PlantModel) -> dict:
    """``stable``, and the least phase margin (deg), gain margin (dB) and
    disk margin (deg) over the two bearing regimes (``-inf`` if unstable).

    Parameters
    ----------
    design : SampledLqg
        The controller's design.
    stuck, sliding : PlantModel
        The two bearing regimes.
    """
    pm = gm = disk = math.inf
    stable = True
    for regime, plant in (("stuck", stuck), ("sliding", sliding)):
        slope = observer_slope(design, sliding=regime == "sliding")
        if not sampled_loop(design, plant=plant, observer_slope_Nm_per_rad=slope).stable():
            stable = False
            continue
        m = input_margins(design, plant, n=1500, observer_slope_Nm_per_rad=slope)
        pm, gm = min(pm, m.phase_margin_deg), min(gm, m.classical.gain_margin_db)
        disk = min(disk, m.disk_phase_deg)
    if not stable:
        pm = gm = disk = -math.inf
    return {"stable": stable, "pm_deg": pm, "gm_db": gm, "disk_deg": disk}


def vibration_readout_rms(loop: SampledLoop, psd, f_min: float = 1e-3,
                          f_max: float | None = None, n: int = 1500) -> float:
    """The readout error's rms (rad) under base vibration of one-sided PSD
    ``psd(f)`` ((m/s^2)^2/Hz, the same on both report axes, independent):
    ``sqrt(int |H_x|^2 + |H_y|^2) psd df`` over a log grid to just below
    Nyquist, ``H`` the loop's response from each axis to the readout error
    (the readout's share of the vibration is all error: the true elevation
    does not move).

    Parameters
    ----------
    loop : SampledLoop
        The closed loop.
    psd : callable
        One-sided PSD, (m/s^2)^2/Hz.
    f_min, f_max : float
        The band, Hz (default up to just below Nyquist).
    n : int
        Log grid points.
    """
    f_max = f_max or 0.45 / loop.dt
    f = np.geomspace(f_min, f_max, n)
    S = loop.A.shape[0]
    gain = np.zeros(n)
    for k, fk in enumerate(f):
        z = np.exp(2j * math.pi * fk * loop.dt)
        x = np.linalg.solve(z * np.eye(S) - loop.A, loop.B[:, 3:5])
        h = loop.readout @ x + loop.readout_feedthrough[:, 3:5]
        gain[k] = float(np.sum(np.abs(h) ** 2))
    return math.sqrt(float(np.trapezoid(gain * np.asarray(psd(f)), f)))
