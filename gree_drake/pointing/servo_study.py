"""The pointing study: the elevation servo closed on each readout, the
flexible structure under wind, over minutes of sidereal tracking.

The axis ``J q'' = tau`` and the servo (the PID with acceleration
feedforward of :class:`gree_drake.pointing.axis.ElevationServo`, linearized
by Drake) are linear, so both run as Drake ``LinearSystem`` s discretized at
the GREE's period (``DiscreteTimeApproximation``), beside the truth
(:mod:`gree_drake.pointing.truth`) and the readout; the servo reads the
readout one sample late (its computation).
The gravity sag enters the truth through the pointing-model
gimbal ``g = q + S0 cos(q)``, linearized about the start. Pointing error is
the boresight less the command.
"""
from __future__ import annotations

import dataclasses

from dataclasses import dataclass

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import DiscreteTimeApproximation, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Adder, ConstantVectorSource, Demultiplexer, Linearize,
                                        LinearSystem, MatrixGain, Multiplexer, TrajectorySource,
                                        VectorLogSink, ZeroOrderHold)
from pydrake.trajectories import PiecewisePolynomial

from ..error_budget.sensor_noise import band_rms, welch_psd
from .axis import AntennaParams, ElevationServo
from ..validation import check_option, check_value
from .fusion import DEFAULT_GIMBAL_ACCEL, READOUTS
from .truth import plant
from ..units import SIDEREAL_RATE
from .sensors import gree_loop
from .structure import AntennaDisturbance
from .readout_wiring import add_readout, add_truth, start


#: Bands the pointing error is split into, Hz: below the servo's bandwidth, up
#: to the first mode, the modes, above.
POINTING_BANDS_HZ = ((0.0, 0.3), (0.3, 1.5), (1.5, 3.5), (3.5, 50.0))


def servo_system(a: AntennaParams, h: float) -> LinearSystem:
    """The servo :class:`~gree_drake.pointing.axis.ElevationServo` as a
    discrete ``LinearSystem``: Drake's linearization of the block (exact: its
    law is linear) held over ``h`` s (``DiscreteTimeApproximation``). Input
    the command ``[eps, eps', eps'']`` then the measured angle, output the
    torque; states ``[z, m, m']``.

    Parameters
    ----------
    a : AntennaParams
        The axis and servo.
    h : float
        The sample period, s.
    """
    b = DiagramBuilder()
    servo = b.AddSystem(ElevationServo(a))
    split = b.AddSystem(Demultiplexer([3, 1]))
    b.Connect(split.get_output_port(0), servo.GetInputPort("command"))
    b.Connect(split.get_output_port(1), servo.GetInputPort("measured"))
    b.ExportInput(split.get_input_port(), "inputs")
    b.ExportOutput(servo.GetOutputPort("torque"), "torque")
    d = b.Build()
    ctx = d.CreateDefaultContext()
    d.get_input_port().FixValue(ctx, np.zeros(4))
    ctx.SetContinuousState(np.zeros(3))
    return DiscreteTimeApproximation(Linearize(d, ctx), h)


def axis_system(a: AntennaParams, h: float) -> LinearSystem:
    """The elevation axis ``J q'' = tau`` as a discrete ``LinearSystem``
    (zero-order hold): input the torque, outputs ``[q, q', q'']``.

    Parameters
    ----------
    a : AntennaParams
        The axis.
    h : float
        The sample period, s.
    """
    A = np.array([[0, 1], [0, 0]], float)
    B = np.array([[0], [1 / a.J]])
    C = np.array([[1, 0], [0, 1], [0, 0]], float)
    D = np.array([[0], [0], [1 / a.J]])
    return DiscreteTimeApproximation(LinearSystem(A, B, C, D), h)


@dataclass(frozen=True)
class PointingRun:
    """One readout's pointing over a run.

    Attributes
    ----------
    readout : str
    t : ndarray
        s.
    pointing_error : ndarray
        Boresight less command, rad.
    readout_error : ndarray
        The readout less the boresight, rad.
    settle : float
        Start-up left out of the figures, s.
    """

    readout: str
    t: np.ndarray
    pointing_error: np.ndarray
    readout_error: np.ndarray
    settle: float

    def _after(self, x):
        return np.degrees(x[self.t >= self.settle]) * 1e3

    def figures(self) -> dict:
        """rms and peak (mdeg) of the pointing and readout errors after settling."""
        p, r = self._after(self.pointing_error), self._after(self.readout_error)
        return {"pointing_rms_mdeg": float(np.sqrt(np.mean(p ** 2))),
                "pointing_peak_mdeg": float(np.max(np.abs(p))),
                "readout_rms_mdeg": float(np.sqrt(np.mean(r ** 2))),
                "readout_peak_mdeg": float(np.max(np.abs(r)))}

    def band_rms(self, bands=POINTING_BANDS_HZ) -> dict:
        """``{"lo-hi Hz": rms mdeg}``: the pointing error's rms in each band
        (from :meth:`spectrum`).

        Parameters
        ----------
        bands : sequence of (float, float)
            Hz.
        """
        f, P = self.spectrum()
        return {f"{lo:g}-{hi:g} Hz": band_rms(f, P, hi, lo) for lo, hi in bands}

    def spectrum(self):
        """``(f Hz, PSD mdeg^2/Hz)`` of the pointing error after settling (Welch)."""
        x = self._after(self.pointing_error)
        dt = float(self.t[1] - self.t[0])
        return welch_psd(x - x.mean(), 1.0 / dt, nperseg=min(len(x), 2 ** 13))


def pointing_run(readout: str, d: AntennaDisturbance | None = None, duration: float = 660.0,
                 settle: float = 60.0, eps0: float | None = None, seed: int = 0,
                 antenna: AntennaParams | None = None, loop=None,
                 log_period: float = 0.01,
                 design: AntennaDisturbance | None = None) -> PointingRun:
    """The servo closed on ``readout`` (:data:`.fusion.READOUTS`) for
    ``duration`` s of sidereal tracking from ``eps0`` rad under ``d``.

    Parameters
    ----------
    readout : str
        What the servo reads.
    d : AntennaDisturbance, optional
        Structure and wind (default 10 m/s, modes at 1x).
    duration, settle : float
        s.
    eps0 : float, optional
        The track's start, rad (default ``d.elevation``); the structure's
        geometry is evaluated there.
    seed : int
        The noise's seed.
    antenna : AntennaParams, optional
        The axis and servo (the example's).
    loop : SampledLoop, optional
        The GREE (default as built).
    log_period : float
        s.
    design : AntennaDisturbance, optional
        The structure and wind the readout's filter is designed for (default
        ``d``: the truth's own).
    """
    check_option("readout", readout, list(READOUTS))
    check_value("duration", duration, "positive")
    check_value("settle", settle, "nonnegative")
    check_value("log_period", log_period, "positive")
    if settle >= duration:
        raise ValueError(f"settle: must be below duration {duration:g} s (got {settle:g})")
    d = d or AntennaDisturbance()
    if eps0 is None:
        eps0 = d.elevation
    elif eps0 != d.elevation:
        d = dataclasses.replace(d, elevation=eps0)
    a = antenna or AntennaParams()
    loop = loop or gree_loop()
    p = plant(d, loop)
    pd = p if design is None else plant(dataclasses.replace(design, elevation=eps0), loop)
    h = p.dt
    slope, offset = d.pointing_model(eps0)         # g = slope q + offset
    q0 = (eps0 - offset - d.mean_flexure()) / slope     # boresight starts on the track
    b = DiagramBuilder()
    cmd = b.AddNamedSystem("command", TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        [0.0, duration], np.array([[eps0, eps0 + SIDEREAL_RATE * duration]])), 2))
    servo = b.AddNamedSystem("servo", servo_system(a, h))
    axis = b.AddNamedSystem("axis", axis_system(a, h))
    sag = b.AddNamedSystem("pointing_model", MatrixGain(slope * np.eye(3)))
    off = b.AddNamedSystem("sag_offset", ConstantVectorSource(np.array([offset, 0, 0])))
    gim = b.AddNamedSystem("gimbal", Adder(2, 3))
    b.Connect(servo.get_output_port(), axis.get_input_port())
    b.Connect(axis.get_output_port(), sag.get_input_port())
    b.Connect(sag.get_output_port(), gim.get_input_port(0))
    b.Connect(off.get_output_port(), gim.get_input_port(1))
    port = add_truth(b, p, gim.get_output_port())
    est, f = add_readout(b, pd, readout, port, DEFAULT_GIMBAL_ACCEL)
    servo_in = b.AddNamedSystem("servo_inputs", Multiplexer([3, 1]))
    held = b.AddNamedSystem("servo_sample", ZeroOrderHold(h, 1))   # one sample's delay
    b.Connect(cmd.get_output_port(), servo_in.get_input_port(0))
    b.Connect(est, held.get_input_port())
    b.Connect(held.get_output_port(), servo_in.get_input_port(1))
    b.Connect(servo_in.get_output_port(), servo.get_input_port())
    both = b.AddNamedSystem("errors_in", Multiplexer([1, 1, 3]))
    b.Connect(port["boresight"], both.get_input_port(0))
    b.Connect(est, both.get_input_port(1))
    b.Connect(cmd.get_output_port(), both.get_input_port(2))
    err = b.AddNamedSystem("errors", MatrixGain(np.array([[1.0, 0, -1, 0, 0], [-1, 1, 0, 0, 0]])))
    b.Connect(both.get_output_port(), err.get_input_port())
    log = b.AddNamedSystem("log", VectorLogSink(2, log_period))
    b.Connect(err.get_output_port(), log.get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.SetRandomContext(ctx, RandomGenerator(seed))
    start(diagram, ctx, p, pd, slope * q0 + offset, 0.0, {readout: f} if f else {}, seed)
    axis.GetMyMutableContextFromRoot(ctx).SetDiscreteState(np.array([q0, 0.0]))
    servo.GetMyMutableContextFromRoot(ctx).SetDiscreteState(np.array([0.0, eps0, 0.0]))
    held.GetMyMutableContextFromRoot(ctx).SetDiscreteState(np.array([eps0]))
    sim.AdvanceTo(duration)
    data = log.FindLog(ctx)
    return PointingRun(readout, data.sample_times(), data.data()[0], data.data()[1], settle)


@dataclass(frozen=True)
class PointingStudy:
    """Every readout's :class:`PointingRun` under one disturbance.

    Attributes
    ----------
    disturbance : AntennaDisturbance
    runs : dict
        ``{readout: PointingRun}``.
    """

    disturbance: AntennaDisturbance
    runs: dict

    def table(self) -> str:
        """A Markdown table of the pointing and readout errors (mdeg)."""
        lines = ["| servo reads | pointing rms | pointing peak | readout rms | readout peak |",
                 "| --- | --- | --- | --- | --- |"]
        for name, r in self.runs.items():
            fm = r.figures()
            lines.append(f"| {name} | {fm['pointing_rms_mdeg']:.3g} | "
                         f"{fm['pointing_peak_mdeg']:.3g} | {fm['readout_rms_mdeg']:.3g} | "
                         f"{fm['readout_peak_mdeg']:.3g} |")
        return "\n".join(lines)

    def plot(self, ax=None):
        """A Figure of the pointing error's spectrum per readout; ``ax``: an
        Axes to draw on."""
        from ..figures import subplots
        fig, ax = subplots(figsize=(7, 4), ax=ax)
        for name, r in self.runs.items():
            f, P = r.spectrum()
            ax.loglog(f[1:], P[1:], label=name)
        d = self.disturbance
        ax.set(xlabel="Hz", ylabel="pointing error PSD, mdeg$^2$/Hz",
               title=f"pointing error, wind {d.wind_mps:g} m/s, modes x{d.mode_scale:g}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        return fig


def pointing_study(d: AntennaDisturbance | None = None, duration: float = 600.0,
                   readouts=None, seed: int = 0, progress=None,
                   settle: float = 60.0) -> PointingStudy:
    """:func:`pointing_run` for each readout (default all): ``settle`` s of
    start-up, then ``duration`` s scored.

    Parameters
    ----------
    d : AntennaDisturbance, optional
        Structure and wind.
    duration : float
        Scored s.
    readouts : list of str, optional
        Default all of :data:`.fusion.READOUTS`.
    seed : int
        The noise's seed (the same for every readout).
    progress : callable, optional
        Called with each readout's name as it starts.
    settle : float
        Start-up left out, s.
    """
    d = d or AntennaDisturbance()
    loop = gree_loop()
    runs = {}
    for name in readouts or READOUTS:
        if progress:
            progress(name)
        runs[name] = pointing_run(name, d, duration=settle + duration, settle=settle,
                                  seed=seed, loop=loop)
    return PointingStudy(d, runs)
