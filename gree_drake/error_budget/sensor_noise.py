"""Accelerometer noise (the report's Section II, Fig. 4a) and a Welch spectrum.

The report measured 0.32 mdeg rms "at a 3.63-Hz sampling resolution and an
accelerometer bandwidth of 250 Hz". Read as white noise on the sensed tilt
whose rms over 0-250 Hz is 0.32 mdeg, its one-sided density is::

    D = 0.32 mdeg / sqrt(250 Hz) = 0.0202 mdeg/sqrt(Hz)

(:func:`density_from_rms`). :func:`tilt_noise_source` makes it a Drake source:
Gaussian samples held over ``dt`` (a ``RandomSource``) scaled by
``D / sqrt(2 dt)``, whose one-sided spectrum is ``D^2`` well below ``1/dt``.
Its state is discrete, so a diagram holding it cannot be linearized:
:func:`gree_drake.analysis.linear.linearize` refuses it; analyse the noise-free
diagram. :func:`welch_psd` is a Welch estimate written here on numpy.
"""
from __future__ import annotations

import math

import numpy as np

from ..blocks.accelerometer import Accelerometer
from ..diagram.compile import compiled
from ..params import resolve_params
from ..validation import check_value

REPORT_NOISE_RMS_RAD = math.radians(0.32e-3)
REPORT_NOISE_BAND_HZ = 250.0


def density_from_rms(rms: float = REPORT_NOISE_RMS_RAD,
                     bandwidth_hz: float = REPORT_NOISE_BAND_HZ) -> float:
    """One-sided white-noise density (rad/sqrt(Hz)) with ``rms`` over the band.

    Parameters
    ----------
    rms : float
        rad (default the report's 0.32 mdeg).
    bandwidth_hz : float
        Hz.
    """
    check_value("rms", rms, "nonnegative")
    check_value("bandwidth_hz", bandwidth_hz, "positive")
    return rms / math.sqrt(bandwidth_hz)


def tilt_noise_source(builder, density: float, dt: float = 1e-4, name: str = "tilt_noise"):
    """Add a white tilt-noise source (rad) to ``builder``; returns its output port.

    ``density`` rad/sqrt(Hz) one-sided, ``dt`` s the sample-and-hold period
    (flat to 0.2 % up to ``0.025/dt``). Seed it through the context:
    ``diagram.SetRandomContext(context, RandomGenerator(seed))``.

    Parameters
    ----------
    builder : DiagramBuilder
        Where to add it.
    density : float
        rad/sqrt(Hz) one-sided.
    dt : float
        Sample-and-hold period, s.
    name : str
        The source's name.
    """
    from pydrake.common import RandomDistribution
    from pydrake.systems.primitives import Gain, RandomSource

    check_value("density", density, "nonnegative")
    check_value("dt", dt, "positive")
    src = builder.AddNamedSystem(name + "_samples",
                                 RandomSource(RandomDistribution.kGaussian, 1, dt))
    gain = builder.AddNamedSystem(name, Gain(density / math.sqrt(2 * dt), 1))
    builder.Connect(src.get_output_port(), gain.get_input_port())
    return gain.get_output_port()


def sensor_error_source(builder, density: float, bias: float = 0.0, dt: float = 1e-4,
                        name: str = "sensor_error"):
    """White tilt noise (``density`` rad/sqrt(Hz)) plus a constant bias
    (rad), e.g. a :class:`gree_drake.drift.BiasDrift` sample at the hour of
    interest: the drift is far slower than any run, so within a run it is a
    constant. Returns the output port to connect to the diagram's
    ``sensor_noise`` input (``build_gree_diagram(..., noise_input=True)``).

    Parameters
    ----------
    builder : DiagramBuilder
        Where to add it.
    density : float
        rad/sqrt(Hz).
    bias : float
        rad.
    dt : float
        Sample-and-hold period, s.
    name : str
        The source's name.
    """
    from pydrake.systems.primitives import Adder, ConstantVectorSource

    check_value("bias", bias, "real")
    noise = tilt_noise_source(builder, density, dt, name=name + "_noise")
    offset = builder.AddNamedSystem(name + "_bias", ConstantVectorSource([float(bias)]))
    add = builder.AddNamedSystem(name, Adder(2, 1))
    builder.Connect(noise, add.get_input_port(0))
    builder.Connect(offset.get_output_port(), add.get_input_port(1))
    return add.get_output_port()


def sensor_noise_run(duration: float = 1.0, seed: int = 11, dt: float = 1e-4,
                     density: float | None = None, params=None):
    """The white tilt noise through the accelerometer block alone (its 2 kHz
    second order), as a spectrum analyser on the breadboard would see it
    (Fig. 4a). Returns the sensed tilt (accelerometer voltage / SF, rad)
    every ``dt`` s over ``duration`` s.

    Parameters
    ----------
    duration : float
        s.
    seed : int
        Noise seed.
    dt : float
        Sample period, s.
    density : float, optional
        rad/sqrt(Hz).
    params : GreeParams, optional
        Tables 1-2 by default.
    """
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import VectorLogSink

    check_value("duration", duration, "positive")
    p = resolve_params(params)
    b = DiagramBuilder()
    noise = tilt_noise_source(b, density_from_rms() if density is None else density, dt)
    acc = b.AddSystem(compiled(Accelerometer(p)))      # C++, checked against the block
    b.Connect(noise, acc.GetInputPort("tilt"))
    log = b.AddSystem(VectorLogSink(1, dt))
    b.Connect(acc.GetOutputPort("voltage"), log.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    d.SetRandomContext(sim.get_mutable_context(), RandomGenerator(seed))
    sim.get_mutable_integrator().set_maximum_step_size(dt)
    sim.AdvanceTo(duration)
    return log.FindLog(sim.get_context()).data()[0] / p.accelerometer.SF


def welch_psd(x, fs: float, nperseg: int = 4096):
    """One-sided PSD by Welch's method (Hann window, 50 % overlap).

    Returns ``(f, P)``: Hz and units^2/Hz. Written here on numpy.

    Parameters
    ----------
    x : array_like
        The signal.
    fs : float
        Its sample rate, Hz.
    nperseg : int
        Segment length.
    """
    x = np.asarray(x, float) - np.mean(x)
    if len(x) < nperseg:
        raise ValueError(f"x: needs at least nperseg = {nperseg} samples (got {len(x)})")
    w = np.hanning(nperseg)
    step = nperseg // 2
    segs = [x[i:i + nperseg] for i in range(0, len(x) - nperseg + 1, step)]
    P = np.mean([np.abs(np.fft.rfft(s * w)) ** 2 for s in segs], axis=0)
    P /= fs * np.sum(w ** 2)
    P[1:-1] *= 2.0                      # one-sided
    return np.fft.rfftfreq(nperseg, 1.0 / fs), P


def band_rms(f, P, f_max: float, f_min: float = 0.0) -> float:
    """``sqrt`` of the PSD's integral over ``[f_min, f_max]`` (rectangle rule).

    Parameters
    ----------
    f : ndarray
        Hz, evenly spaced.
    P : ndarray
        One-sided PSD, units^2/Hz.
    f_max, f_min : float
        The band, Hz.
    """
    df = f[1] - f[0]
    sel = (f >= f_min) & (f <= f_max)
    return float(math.sqrt(np.sum(P[sel]) * df))
