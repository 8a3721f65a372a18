"""A GREE embedded in one's own diagram starts at rest where its run starts
(``set_rest_state``), and warns once where it starts away from rest."""
import dataclasses
import math
import warnings

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from gree_drake import RestStateWarning, build_gree_diagram, set_rest_state
from gree_drake.analysis.lqg_design import design_lqg
from gree_drake.blocks.sources import ElevationInput
from gree_drake.design_summary import lqg_params
from gree_drake.diagram.elevation import connect_elevation
from gree_drake.diagram.options import as_built
from gree_drake.units import RAD_TO_MDEG

E = math.radians(45.0)


def _embedded(gree, eps=E, rate=0.0, integrator="radau3"):
    """``gree`` on a track ``eps + rate t`` with no vibration, the readout
    logged; ``integrator`` at accuracy 1e-6 (``radau3``: the loop's fast
    poles; an explicit scheme where Python blocks would be differentiated at
    every implicit step)."""
    b = DiagramBuilder()
    g = b.AddNamedSystem("gree", gree)
    src = b.AddSystem(ConstantVectorSource([eps, rate])) if rate == 0 else None
    if src is not None:
        b.Connect(src.get_output_port(), g.GetInputPort("elevation"))
        b.Connect(b.AddSystem(ConstantVectorSource([0.0])).get_output_port(),
                  g.GetInputPort("elevation_acceleration"))
    else:
        from gree_drake.blocks.sources import ElevationSource
        connect_elevation(b, b.AddSystem(ElevationSource(ElevationInput(
            eps0=eps, rate=rate, jitter_amplitude=0.0))).get_output_port(), g)
    b.Connect(b.AddSystem(ConstantVectorSource([0.0, 0.0])).get_output_port(),
              g.GetInputPort("base_vibration"))
    log = b.AddSystem(VectorLogSink(1, 1e-3))
    b.Connect(g.GetOutputPort("readout"), log.get_input_port())
    sim = Simulator(b.Build())
    ResetIntegratorFromFlags(sim, integrator, 1e-3)
    sim.get_mutable_integrator().set_target_accuracy(1e-6)
    sim.get_mutable_context().SetAccuracy(1e-4)
    return sim, g, log


def _run(sim, duration):
    """Advance, returning the start check's warnings."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim.AdvanceTo(duration)
    return [str(w.message) for w in caught if issubclass(w.category, RestStateWarning)]


def _readout_gap_mdeg(sim, log, eps, rate=0.0):
    data = log.FindLog(sim.get_context())
    return float(np.max(np.abs(data.data()[0] - eps - rate * data.sample_times()))) * RAD_TO_MDEG


def test_a_wound_spring_warns_once_and_the_call_names_what_to_build_with():
    """The default GREE (its linear bearing spring relaxed at 0) embedded at
    45 deg: the start warns once, naming the setting and the call; the call
    itself refuses the elevation, naming the same setting."""
    gree = build_gree_diagram()
    sim, g, _ = _embedded(gree)
    with pytest.raises(ValueError, match=r"elevation: 45 deg.*params\.friction\."
                                         r"spring_rest_angle"):
        set_rest_state(g, sim.get_mutable_context(), E)
    caught = _run(sim, 0.05)
    assert len(caught) == 1
    assert "spring_rest_angle" in caught[0] and "set_rest_state" in caught[0]
    current = g.GetOutputPort("motor_current").Eval(g.GetMyContextFromRoot(sim.get_context()))
    assert abs(current[0]) > 10.0         # the wound spring: tens of amperes
    sim2 = Simulator(sim.get_system())    # the same GREE again: no second warning
    sim2.get_mutable_context().SetAccuracy(1e-4)
    ResetIntegratorFromFlags(sim2, "radau3", 1e-3)
    assert _run(sim2, 0.01) == []


@pytest.mark.parametrize("execution", ["python", "compiled", "monolithic"])
def test_a_gree_built_relaxed_at_its_elevation_starts_at_rest(execution):
    """Built with the spring's rest angle at 45 deg and put at rest there:
    the state's derivatives vanish, and the readout stays at the elevation."""
    p = lqg_params().with_changes(friction={"spring_rest_angle": E})
    sim, g, log = _embedded(build_gree_diagram(p, execution=execution))
    set_rest_state(g, sim.get_mutable_context(), E)
    xdot = sim.get_system().EvalTimeDerivatives(sim.get_context()).CopyToVector()
    assert np.max(np.abs(xdot)) < 1e-12
    assert _run(sim, 0.2) == []
    assert _readout_gap_mdeg(sim, log, E) < 1e-9


@pytest.mark.parametrize("execution", ["python", "monolithic"])
def test_the_gree_as_built_starts_at_rest_anywhere_after_the_call(execution):
    """The GREE as built (hybrid bearing, sampled LQG with its encoder zero at
    0) embedded at 45 deg: started from its default state it warns and reads
    far off (the estimator starts at 0 deg); after ``set_rest_state`` it
    reads the elevation from the start."""
    p = lqg_params()
    design = design_lqg(p)
    kw = {"sensor_substeps": 1} if execution == "monolithic" else {}
    scheme, duration = ("radau3", 0.3) if execution == "monolithic" else ("runge_kutta3", 0.02)

    def build():
        return build_gree_diagram(p, design, as_built(), execution=execution, **kw)
    sim, g, log = _embedded(build(), integrator=scheme)
    caught = _run(sim, duration)
    assert len(caught) == 1 and "set_rest_state(gree, context, elevation)" in caught[0]
    away = _readout_gap_mdeg(sim, log, E)
    assert away > 10.0
    sim, g, log = _embedded(build(), integrator=scheme)
    set_rest_state(g, sim.get_mutable_context(), E)
    assert _run(sim, duration) == []
    assert _readout_gap_mdeg(sim, log, E) < 1e-3


def test_at_a_rate_the_estimator_starts_moving_with_the_track():
    """On a track rising at 1 mdeg/s: put at rest at the rate, the readout
    follows the track closer than put at rest standing still."""
    p = lqg_params()
    design = design_lqg(p)
    rate = math.radians(1e-3)
    gaps = {}
    for start_rate in (0.0, rate):
        sim, g, log = _embedded(build_gree_diagram(p, design, as_built(),
                                                   execution="monolithic",
                                                   sensor_substeps=1), rate=rate)
        set_rest_state(g, sim.get_mutable_context(), E, start_rate)
        assert _run(sim, 0.3) == []
        gaps[start_rate] = _readout_gap_mdeg(sim, log, E, rate)
    assert gaps[rate] < gaps[0.0]


def test_put_at_rest_at_one_elevation_and_started_at_another_warns():
    p = lqg_params()
    sim, g, _ = _embedded(build_gree_diagram(p, design_lqg(p), as_built(),
                                             execution="monolithic", sensor_substeps=1))
    set_rest_state(g, sim.get_mutable_context(), 0.5)
    caught = _run(sim, 0.01)
    assert len(caught) == 1 and "put at rest at 28.6479 deg" in caught[0]


def test_an_lqg_designed_with_a_spring_rests_only_at_its_encoder_zero():
    p = lqg_params()
    design = dataclasses.replace(design_lqg(p), design_spring=1e-3, encoder_zero=0.2)
    sim, g, _ = _embedded(build_gree_diagram(p, design, as_built(), execution="monolithic",
                                             sensor_substeps=1))
    with pytest.raises(ValueError, match="encoder_zero"):
        set_rest_state(g, sim.get_mutable_context(), E)


@pytest.mark.parametrize("args, message", [
    ((math.nan,), "elevation: must be a number"),
    ((E, math.inf), "rate: must be finite"),
    ((E, "fast"), "rate: must be a number"),
])
def test_bad_rest_arguments_are_refused_by_name(args, message):
    gree = build_gree_diagram(lqg_params().with_changes(friction={"spring_rest_angle": E}))
    with pytest.raises(ValueError, match=message):
        set_rest_state(gree, gree.CreateDefaultContext(), *args)


def test_an_open_loop_or_another_diagrams_context_is_refused():
    opened = build_gree_diagram(break_loop=True)
    with pytest.raises(ValueError, match="gree: not a closed-loop GREE"):
        set_rest_state(opened, opened.CreateDefaultContext(), 0.0)
    gree = build_gree_diagram()
    other = build_gree_diagram()
    with pytest.raises(ValueError, match="context: not a root context holding"):
        set_rest_state(gree, other.CreateDefaultContext(), 0.0)


def test_simulate_starts_at_rest_and_does_not_warn():
    from gree_drake.simulation.scenarios import run_scenario, scenario
    sc = scenario("realistic")
    sc.settings.duration = 0.01
    with warnings.catch_warnings():
        warnings.simplefilter("error", RestStateWarning)
        assert run_scenario(sc).summary["status"] == "ok"
