"""The truth and the readouts as Drake systems in a builder, and their start:
the one wiring :mod:`gree_drake.pointing.scoring` (the readouts on a track)
and :mod:`gree_drake.pointing.servo_study` (the servo closed on one) share.
"""
from __future__ import annotations

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.primitives import Demultiplexer, Multiplexer, RandomSource

from .fusion import READOUTS, fused_readout
from .truth import PLANT_OUTPUTS, Plant, gree_at_rest


def add_truth(b, p: Plant, gimbal_port) -> dict:
    """Add the truth ``p`` (a ``LinearSystem`` named ``truth``, driven by a
    ``RandomSource`` named ``noise``) to builder ``b``, its gimbal input from
    ``gimbal_port`` (``[g, g', g'']``): ``{output name: port}`` of
    :data:`~gree_drake.pointing.truth.PLANT_OUTPUTS`.

    Parameters
    ----------
    b : DiagramBuilder
        The builder.
    p : Plant
        The truth.
    gimbal_port : OutputPort
        The pointing-model gimbal and its rates.
    """
    noise = b.AddNamedSystem("noise", RandomSource(RandomDistribution.kGaussian, p.n_noise,
                                                   p.dt))
    u = b.AddNamedSystem("plant_inputs", Multiplexer([p.n_noise, 3]))
    truth = b.AddNamedSystem("truth", p.to_linear_system())
    out = b.AddNamedSystem("outputs", Demultiplexer(len(PLANT_OUTPUTS)))
    b.Connect(noise.get_output_port(0), u.get_input_port(0))
    b.Connect(gimbal_port, u.get_input_port(1))
    b.Connect(u.get_output_port(), truth.get_input_port())
    b.Connect(truth.get_output_port(), out.get_input_port())
    return {k: out.get_output_port(i) for i, k in enumerate(PLANT_OUTPUTS)}


def add_readout(b, model: Plant, name: str, ports: dict, gimbal_accel: float):
    """``(estimate port, FusedReadout or None)``: readout ``name`` of
    :data:`~gree_drake.pointing.fusion.READOUTS` added to ``b``, reading the
    truth's ``ports``; a filter is designed on ``model`` and named ``name``.

    Parameters
    ----------
    b : DiagramBuilder
        The builder.
    model : Plant
        What the filter is designed on.
    name : str
        The readout.
    ports : dict
        :func:`add_truth`'s.
    gimbal_accel : float
        The filter's gimbal model, rad/s^2 a sample.
    """
    if len(READOUTS[name]) == 1:
        return ports[READOUTS[name][0]], None
    f = fused_readout(model, name, gimbal_accel)
    filt = b.AddNamedSystem(name, f.to_linear_system())
    mux = b.AddNamedSystem(name + "_sensors", Multiplexer(len(f.sensors)))
    for j, s in enumerate(f.sensors):
        b.Connect(ports[s], mux.get_input_port(j))
    b.Connect(mux.get_output_port(), filt.get_input_port())
    return filt.get_output_port(), f


def start_states(p: Plant, model: Plant, g0: float, rate: float, filters: dict,
                 rng: np.random.Generator | None = None):
    """``(x0, {name: filter state})``: the truth's start (the structure drawn
    with ``rng``, else its mean; the GREE at rest on the boresight at ``g0``)
    and each of ``filters`` at the prior mean of ``model`` on a track at
    ``g0`` moving at ``rate``: the start :func:`start` sets and
    :mod:`~gree_drake.pointing.expected` carries.

    Parameters
    ----------
    p, model : Plant
        The truth and the filters' model.
    g0, rate : float
        rad, rad/s.
    filters : dict
        ``{name: FusedReadout}``.
    rng : numpy.random.Generator, optional
        The structure's draw (None: its mean).
    """
    x0 = p.initial_state(rng)
    x0[p.blocks["gree"]] = gree_at_rest(p, g0 + p.disturbance.mean_sensor_rotation())
    prior = model.initial_state()
    prior[model.blocks["gree"]] = gree_at_rest(model, g0 + model.disturbance.mean_sensor_rotation())
    mean = model.disturbance.mean_flexure()
    return x0, {name: f.initial_state(prior, g0, rate, mean) for name, f in filters.items()}


def start(diagram, ctx, p: Plant, model: Plant, g0: float, rate: float, filters: dict,
          seed: int) -> None:
    """Set the truth in its stationary state (a draw of ``seed``) with the
    GREE at rest on the boresight at ``g0``, and each of ``filters``
    (``{name: FusedReadout}``, systems named so) at the prior mean of
    ``model`` on a track at ``g0`` moving at ``rate``. Call after
    ``SetRandomContext``, which would reset them.

    Parameters
    ----------
    diagram, ctx : Diagram, Context
        The built diagram and its root context.
    p, model : Plant
        The truth and the filters' model.
    g0, rate : float
        rad, rad/s.
    filters : dict
        The fused readouts in the diagram.
    seed : int
        The structure's draw.
    """
    x0, states = start_states(p, model, g0, rate, filters, np.random.default_rng(seed))
    diagram.GetSubsystemByName("truth").GetMyMutableContextFromRoot(ctx).SetDiscreteState(x0)
    for name, x in states.items():
        diagram.GetSubsystemByName(name).GetMyMutableContextFromRoot(ctx).SetDiscreteState(x)
