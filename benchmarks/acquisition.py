"""The sampled LQG's 1 deg acquisition over 2 s, with and without anti-windup.

``python benchmarks/acquisition.py``: the rotor starts 1 deg off level under the
hybrid bearing and the 48 V drive (as ``tests/test_lqg.py``, which runs 0.5 s);
prints, for each realization, the largest |theta1| after 1 s, theta1 at the end
and the share of the time the drive sat at its limit. The README's figures for
the acquisition are this script's.
"""
import math
import sys

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from gree_drake import build_gree_diagram
from gree_drake.analysis.sampled import design_lqg
from gree_drake.controllers.lqg import sampled_lqg_system
from gree_drake.design_report import lqg_params
from gree_drake.diagram.build import ModelOptions


def run(anti_windup: bool, duration: float = 2.0):
    p = lqg_params()
    design = design_lqg(p)
    b = DiagramBuilder()
    g = b.AddNamedSystem("gree", build_gree_diagram(
        p, options=ModelOptions(fidelity="full", sensor="physical", friction="hybrid"),
        controller=sampled_lqg_system(design, anti_windup=anti_windup), fast="monolithic"))
    b.Connect(b.AddSystem(ConstantVectorSource([0.0, 0, 0])).get_output_port(),
              g.GetInputPort("elevation"))
    b.Connect(b.AddSystem(ConstantVectorSource([0.0, 0])).get_output_port(),
              g.GetInputPort("base_vibration"))
    logs = {q: b.AddSystem(VectorLogSink(1, 1e-3)) for q in ("elevation_error",
                                                           "motor_voltage")}
    for q, lg in logs.items():
        b.Connect(g.GetOutputPort(q), lg.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-4)
    sim.get_mutable_context().SetAccuracy(1e-4)
    sim.get_mutable_context().get_mutable_continuous_state_vector().SetAtIndex(
        0, math.radians(1.0))
    sim.AdvanceTo(duration)
    th_log = logs["elevation_error"].FindLog(sim.get_context())
    th, t = th_log.data()[0], th_log.sample_times()
    v = logs["motor_voltage"].FindLog(sim.get_context()).data()[0]
    return {"max_abs_theta1_after_1s_deg": math.degrees(np.max(np.abs(th[t >= 1.0]))),
            "theta1_end_deg": math.degrees(th[-1]),
            "saturated_share": float(np.mean(np.abs(v) >= 0.999 * p.motor.voltage_limit))}


def main() -> int:
    for aw in (True, False):
        r = run(aw)
        print(f"anti_windup={aw}: " + ", ".join(f"{k} {v:.3g}" for k, v in r.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
