"""A sampled controller's acquisition: the rotor started off level under the hybrid bearing.

One home for the run that ``tests/test_lqg.py`` checks (0.5 s) and
``benchmarks/acquisition.py`` reports (2 s).
"""
from __future__ import annotations

import math

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from ..controllers.lqg import sampled_lqg_system, start_from_reading
from ..diagram.build import build_gree_diagram
from ..diagram.elevation import connect_elevation
from ..diagram.options import as_built

#: How the estimator starts: from the reading at rest
#: (:func:`~gree_drake.controllers.lqg.start_from_reading`) or at zero.
STARTS = ("reading", "zero")


def acquisition(params, design, anti_windup: bool = True, offset_deg: float = 1.0,
                duration: float = 0.5, accuracy: float = 1e-4, start: str = "reading"):
    """The full model (physical sensor, hybrid bearing) with ``design``
    realized (``anti_windup`` as :func:`~gree_drake.controllers.lqg.sampled_lqg_system`),
    the elevation and vibration still, the rotor ``offset_deg`` off level at
    the start, at rest, its sensor settled there; the estimator started as
    ``start`` says (:data:`STARTS`). Returns ``(t, theta1, motor_voltage)``
    logged every ms.

    Parameters
    ----------
    params : GreeParams
        The plant's parameters.
    design : SampledLqg
        The controller's design.
    anti_windup : bool
        As :func:`~gree_drake.controllers.lqg.sampled_lqg_system`.
    offset_deg : float
        The rotor's start off level, deg.
    duration : float
        Simulated s.
    accuracy : float
        The integrator's accuracy.
    start : str
        How the estimator starts (:data:`STARTS`).
    """
    if start not in STARTS:
        raise ValueError(f"start: unknown {start!r} (one of {', '.join(STARTS)})")
    b = DiagramBuilder()
    ctrl = sampled_lqg_system(design, anti_windup=anti_windup)
    g = b.AddNamedSystem("gree", build_gree_diagram(
        params, options=as_built(),
        controller=ctrl, execution="monolithic"))
    connect_elevation(b, b.AddSystem(ConstantVectorSource([0.0, 0, 0])).get_output_port(), g)
    b.Connect(b.AddSystem(ConstantVectorSource([0.0, 0])).get_output_port(),
              g.GetInputPort("base_vibration"))
    logs = [b.AddSystem(VectorLogSink(1, 1e-3)) for _ in range(2)]
    for port, lg in zip(("elevation_error", "motor_voltage"), logs):
        b.Connect(g.GetOutputPort(port), lg.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(accuracy)
    sim.get_mutable_context().SetAccuracy(1e-4)
    # the fast realization's state: theta1 first (the rotor is the first block)
    x = sim.get_mutable_context().get_mutable_continuous_state_vector()
    x.SetAtIndex(0, math.radians(offset_deg))
    gree_ctx = g.GetMyContextFromRoot(sim.get_context())
    if not np.isclose(g.GetOutputPort("elevation_error").Eval(gree_ctx)[0],
                      math.radians(offset_deg)):
        raise AssertionError("acquisition: theta1 is not the compiled plant's first state")
    _settle_sensor(d, sim.get_mutable_context(),
                   last=g.GetSubsystemByName("dynamics").num_continuous_states())
    if start == "reading":     # the controller as built in (compiled: one C++ system)
        start_from_reading(g.GetSubsystemByName("controller"), sim.get_context(), design)
    sim.AdvanceTo(duration)
    th, v = (lg.FindLog(sim.get_context()) for lg in logs)
    return th.sample_times(), th.data()[0], v.data()[0]


def _settle_sensor(diagram, root, first: int = 3, last: int | None = None) -> None:
    """The physical sensor at rest where the rotor is: its states (those
    after the rotor's two and the motor's one, up to the plant's last) where
    their derivatives vanish. They enter linearly (a second-order filter), so
    three evaluations solve it; checked after."""
    n = root.get_continuous_state_vector().size() if last is None else last
    idx = list(range(first, n))

    def rates(xs):
        x = root.get_mutable_continuous_state_vector()   # (taking it marks the caches stale)
        for j, v in zip(idx, xs):
            x.SetAtIndex(j, float(v))
        return diagram.EvalTimeDerivatives(root).CopyToVector()[idx]

    f0 = rates(np.zeros(len(idx)))
    J = np.column_stack([rates(e) - f0 for e in np.eye(len(idx))])
    f = rates(np.linalg.solve(J, -f0))
    if not np.all(np.abs(f) <= 1e-9 * (1.0 + np.max(np.abs(f0)))):
        raise AssertionError(f"acquisition: the sensor did not settle ({f})")
