"""The sensor noise's path to the reading: the scenario's loop linearized
(:func:`noise_path`), its stationary covariance by the Lyapunov equation, and a
noisy run that checks it."""
from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from ..analysis.linear import LinearModel, linearize
from ..holds import balance
from ..statespace import lyapunov
from ..analysis.readout import readout_filter
from ..diagram.build import build_gree_diagram
from ..diagram.elevation import connect_elevation
from ..validation import check_value
from .sensor_noise import density_from_rms, tilt_noise_source


# ---------------------------------------------------------------- noise
def analysis_diagram(sc, noise_input: bool = True):
    """The scenario's GREE, noise-free and linearizable, with its
    ``sensor_noise`` input: hybrid friction replaced by its small-signal
    spring (Eq. 9, relaxed at the operating elevation). Returns
    ``(diagram, eps0)``.

    Parameters
    ----------
    sc : Scenario
        The scenario.
    noise_input : bool
        With the ``sensor_noise`` input.
    """
    p = sc.params.copy()
    eps0 = sc.track.elevation_input().eps0
    opts = asdict(sc.model.linear_twin())
    if opts["friction"] == "linear":
        p.friction.spring_rest_angle = eps0
    d = build_gree_diagram(p, controller=sc.controller.design(p),
                           noise_input=noise_input, **opts)
    return d, eps0


class NoisePath(LinearModel):
    """State space from white tilt noise (rad, one input) to one output
    (rad or V): ``x' = A x + B n``, ``y = C x + D n``; the frequency
    response (``response(f_hz)``) and balancing are
    :class:`gree_drake.statespace.StateSpace`'s."""

    def dc_gain(self) -> float:
        return float(abs(self.transfer(0.0)[0, 0]))

    def with_readout(self, readout_hz: float | None) -> "NoisePath":
        """Followed by ``w/(s + w)``, ``w = 2 pi readout_hz``."""
        if readout_hz is None:
            return self
        f = self.series(readout_filter(readout_hz, self.outputs[0]))
        return NoisePath(f.A, f.B, f.C, f.D, states=f.states, inputs=f.inputs,
                         outputs=f.outputs, input_port=self.input_port,
                         output_port=self.output_port)

    def white_noise_rms(self, density: float) -> float:
        """rms output for one-sided input density ``density`` rad/sqrt(Hz)."""
        if abs(self.D.item()) > 0:
            raise ValueError(
                "readout_hz: the raw reading passes white noise straight through "
                "(feedthrough); its rms is unbounded: give a readout bandwidth")
        if np.max(np.linalg.eigvals(self.A).real) >= 0:
            raise ValueError("scenario: its closed loop is unstable; no noise "
                             "variance exists (see gree_drake.analysis.closed_loop_poles)")
        d, Ab = balance(self.A)           # states span orders of magnitude
        Bb, Cb = self.B / d[:, None], self.C * d[None, :]
        P = lyapunov(Ab, Bb @ Bb.T * density ** 2 / 2.0)
        return float(math.sqrt(max((Cb @ P @ Cb.T).item(), 0.0)))


def noisy_run(sc, duration: float = 1.0, seed: int = 0, dt: float = 1e-4,
              density: float | None = None, accuracy: float = 1e-3,
              integrator: str = "runge_kutta3"):
    """Simulate the scenario's loop at rest at its elevation (no vibration,
    no jitter; the analysis diagram's friction) with the white tilt noise
    connected to ``sensor_noise``. Returns ``(t, sensed_noise, error)``: s,
    the noise the sensor added (rad) and the elevation error (rad), sampled
    every ``dt`` s. Full fidelity only (a static sensor has no rate of white
    noise).

    Parameters
    ----------
    sc : Scenario
        The scenario.
    duration : float
        s.
    seed : int
        Noise seed.
    dt : float
        The noise's sample-and-hold period, s.
    density : float, optional
        rad/sqrt(Hz).
    accuracy : float
        The integrator's accuracy.
    integrator : str
        Drake's scheme.
    """
    if sc.model.fidelity != "full":
        raise ValueError("model.fidelity: a noisy run needs 'full' (the reduced "
                         "model's static sensor would need the rate of white noise)")
    check_value("duration", duration, "positive")
    gree, eps0 = analysis_diagram(sc)
    b = DiagramBuilder()
    g = b.AddNamedSystem("gree", gree)
    D = density_from_rms() if density is None else density
    noise = tilt_noise_source(b, D, dt)
    b.Connect(noise, g.GetInputPort("sensor_noise"))
    eps = b.AddNamedSystem("elevation", ConstantVectorSource([eps0, 0.0, 0.0]))
    connect_elevation(b, eps.get_output_port(), g)
    vib = b.AddNamedSystem("no_vibration", ConstantVectorSource([0.0, 0.0]))
    b.Connect(vib.get_output_port(), g.GetInputPort("base_vibration"))
    logs = []
    for port in (noise, g.GetOutputPort("elevation_error")):
        log = b.AddSystem(VectorLogSink(1, dt))
        b.Connect(port, log.get_input_port())
        logs.append(log)
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    d.SetRandomContext(ctx, RandomGenerator(seed))
    ResetIntegratorFromFlags(sim, integrator, dt)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.AdvanceTo(duration)
    data = [lg.FindLog(sim.get_context()) for lg in logs]
    return data[1].sample_times(), data[0].data()[0], data[1].data()[0]


def noise_path(sc, output_port: str = "elevation_error", diagram=None) -> NoisePath:
    """:class:`NoisePath` of a scenario from Drake's linearization of its
    noise-free :func:`analysis_diagram` (or ``diagram``, ``(diagram, eps0)``
    from it, to linearize one build to several outputs). With the reduced
    model the sensor is static and its rate input ``n'`` is folded in:
    ``C (sI - A)^-1 (B0 + s B1) = C B1 + C (sI - A)^-1 (B0 + A B1)``.

    Parameters
    ----------
    sc : Scenario
        The scenario.
    output_port : str
        The output the noise reaches.
    diagram : (Diagram, float), optional
        A built analysis diagram and its elevation.
    """
    d, eps0 = analysis_diagram(sc) if diagram is None else diagram
    lin = linearize(d, "sensor_noise", output_port, elevation=eps0)
    A, B, C, D = lin.A, lin.B, lin.C, lin.D
    if B.shape[1] == 2:
        B0, B1 = B[:, :1], B[:, 1:]
        D = D[:, :1] + C @ B1
        B = B0 + A @ B1
    return NoisePath(A, B, C, np.atleast_2d(D), states=lin.states, input_port="sensor_noise",
                     output_port=output_port)
