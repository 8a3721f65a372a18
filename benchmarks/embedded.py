"""The GREE as built embedded in one's own diagram, side by side with ``simulate``:
``python benchmarks/embedded.py``.

Rows, all in one run on one machine (wall times are this machine's; the ratios
carry over):

- ``simulate --scenario realistic`` for ``--duration`` s, start-up included;
- the same GREE (``build_gree_diagram(..., execution="monolithic",
  sensor_substeps=1)``) in a user's diagram fed by the same elevation and
  vibration sources, run by the user's own ``Simulator`` under the scenario's
  ``settings.simulator_config()``: its readout error rms against simulate's;
- the README's axis + PD servo on ``readout`` with that GREE, under the same
  config, for ``--duration`` s;
- the same servo under Drake's default integrator (``SetAccuracy(1e-4)``) with
  the sensor integrated, in each execution, for ``--short`` s (they are slow).

Writes ``benchmarks/embedded.json``.
"""
from __future__ import annotations

import argparse
import os
import platform
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def _gree(sc, execution, substeps, eps0=None):
    from gree_drake import build_gree_diagram
    p = sc.params.copy()
    design = sc.controller.design(p, sc.track.elevation_input().eps0 if eps0 is None
                                  else eps0)
    return build_gree_diagram(p, design, sc.model, execution=execution,
                              sensor_substeps=substeps)


def _servo(gree, step=1e-3):
    """The README's axis J q'' = tau with a 1 Hz PD servo on the GREE's readout."""
    from gree_drake.examples.readout_servo import readout_servo
    return readout_servo(gree, step=step)[0]


def _same_inputs(sc, duration):
    """The fast GREE fed by the scenario's own sources in a user's diagram."""
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Multiplexer, VectorLogSink
    from gree_drake import connect_elevation
    from gree_drake.blocks.sources import ElevationSource
    from gree_drake.simulation.playback import vibration_source
    t0 = time.perf_counter()
    b = DiagramBuilder()
    g = b.AddNamedSystem("gree", _gree(sc, "monolithic", sc.settings.sensor_substeps))
    elev = b.AddNamedSystem("elevation", ElevationSource(sc.track.elevation_input()))
    connect_elevation(b, elev, g)
    vib = b.AddNamedSystem("vibration", vibration_source(sc.vibration_record()))
    b.Connect(vib.get_output_port(), g.GetInputPort("base_vibration"))
    mux = b.AddSystem(Multiplexer([1, 3]))
    b.Connect(g.GetOutputPort("readout"), mux.get_input_port(0))
    b.Connect(elev.get_output_port(), mux.get_input_port(1))
    log = b.AddSystem(VectorLogSink(4, sc.settings.log_period))
    b.Connect(mux.get_output_port(), log.get_input_port())
    sim = Simulator(b.Build())
    ApplySimulatorConfig(sc.settings.simulator_config(), sim)
    sim.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    data = log.FindLog(sim.get_context()).data()
    rms = float(np.sqrt(np.mean((data[0] - data[1]) ** 2))) * 180e3 / np.pi
    return wall, rms, sim.get_integrator().get_num_steps_taken()


def _run_servo(sc, execution, substeps, duration, config):
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
    t0 = time.perf_counter()
    d = _servo(_gree(sc, execution, substeps, eps0=0.0))    # the axis starts at 0
    sim = Simulator(d)
    if config is not None:
        ApplySimulatorConfig(config, sim)
    sim.get_mutable_context().SetAccuracy(1e-4)
    sim.AdvanceTo(duration)
    return time.perf_counter() - t0, sim.get_integrator().get_num_steps_taken()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--short", type=float, default=0.2)
    ap.add_argument("--out", default=os.path.join(HERE, "embedded.json"))
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    from gree_drake.simulation.scenarios import run_scenario, scenario
    sc = scenario("realistic")
    sc.settings.duration = a.duration
    t0 = time.perf_counter()
    r = run_scenario(sc)
    sim_wall = time.perf_counter() - t0
    rows = [{"row": "simulate --scenario realistic", "simulated_s": a.duration,
             "wall_s": sim_wall, "real_time_factor": a.duration / sim_wall,
             "steps": r.summary["integrator_steps"],
             "readout_error_rms_mdeg": r.summary["readout_error_rms_mdeg"]}]
    wall, rms, steps = _same_inputs(sc, a.duration)
    rows.append({"row": "embedded, simulate's inputs, its SimulatorConfig",
                 "simulated_s": a.duration, "wall_s": wall,
                 "real_time_factor": a.duration / wall, "steps": steps,
                 "readout_error_rms_mdeg": rms,
                 "rms_vs_simulate": rms / r.summary["readout_error_rms_mdeg"] - 1.0})
    config = sc.settings.simulator_config()
    wall, steps = _run_servo(sc, "monolithic", sc.settings.sensor_substeps, a.duration, config)
    rows.append({"row": "axis + servo on readout, monolithic, sensor_substeps=1, "
                        "simulate's SimulatorConfig", "simulated_s": a.duration,
                 "wall_s": wall, "real_time_factor": a.duration / wall, "steps": steps})
    for execution in ("monolithic", "compiled", "python"):
        wall, steps = _run_servo(sc, execution, 0, a.short, None)
        rows.append({"row": f"axis + servo on readout, {execution}, sensor integrated, "
                            "Drake's default integrator, SetAccuracy(1e-4)",
                     "simulated_s": a.short, "wall_s": wall,
                     "real_time_factor": a.short / wall, "steps": steps})
    for row in rows:
        print(f"{row['row']:<100} RTF {row['real_time_factor']:7.3f}  steps {row['steps']}"
              f"  {row.get('readout_error_rms_mdeg', '')}", flush=True)
    from gree_drake.files import write_json
    write_json(a.out, {"machine": f"{platform.node()} {platform.processor() or platform.machine()}"
                       f", {os.cpu_count()} cores", "rows": rows})


if __name__ == "__main__":
    main()
