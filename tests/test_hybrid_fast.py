"""The compiled hybrid friction (issue 12): the rotor's continuous part in C++,
its reversal memory a small Python block beside it, checked against the plain
Python rotor that holds the memory itself; and a hybrid GREE embedded in a
user's own diagram and simulator."""
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from blockcheck import package_calls, python_leaves
from gree_drake.diagram.elevation import connect_elevation
from gree_drake import GreeParams, ModelOptions, build_gree_diagram
from gree_drake.blocks.sources import ElevationInput, ElevationSource
from gree_drake.simulation.run import simulate
from gree_drake.simulation.settings import SimulationSettings

#: (model options, controller, duration s): every rotor and sensor option.
CASES = [
    (dict(fidelity="reduced"), "pid", 0.15),
    (dict(fidelity="full"), "lead_pid", 0.05),
    (dict(fidelity="full", back_emf="absolute"), "lead_pid", 0.05),
    (dict(fidelity="full", sensor="physical", compensation="lever_arm"), "lead_pid", 0.021),
    (dict(fidelity="full", sensor="physical", bodies="two_body"), "pid", 0.021),
]


def _params(opts):
    p = GreeParams()
    p.mass.l0 = 0.0                   # on the axis: the physical sensor reads no l0 eps''
    if opts.get("bodies") == "two_body":
        p.mass.I2 = 1e-9              # a plausible pendulum (docs/errata.md)
    return p


@pytest.mark.parametrize("opts, controller, duration", CASES,
                         ids=[f"{c[1]}-" + "-".join(c[0].values()) for c in CASES])
def test_compiled_hybrid_matches_the_python_rotor(opts, controller, duration):
    # reversals every 6.25 ms: three or more in every case's run
    elev = ElevationInput(eps0=0.7, jitter_amplitude=2e-5, jitter_hz=80.0)
    runs = {}
    for fast in (False, True):
        st = SimulationSettings(duration=duration, accuracy=1e-9, execution="monolithic" if fast else "python",
                                log_period=5e-4)             # 25 rows a jitter period
        runs[fast] = simulate(_params(opts), controller,
                              ModelOptions(friction="hybrid", **opts), elev, st)
    plain, fast = runs[False], runs[True]
    assert plain.summary["friction_reversals"] >= 3       # the memory is exercised
    assert fast.summary["friction_reversals"] == plain.summary["friction_reversals"]
    assert plain.summary["friction_form"] == "hybrid"
    assert fast.summary["friction_form"].startswith("dahl (i = 1)")   # says what ran
    assert fast.summary["realization"] == "monolithic"
    assert np.array_equal(fast.t, plain.t)
    for port in ("elevation_error", "encoder_angle"):
        gap = np.max(np.abs(fast.signals[port] - plain.signals[port]))
        assert gap < 1e-9, (port, gap)
    torque_gap = np.max(np.abs(fast.signals["friction_torque"]
                               - plain.signals["friction_torque"]))
    assert torque_gap < 1e-6 * GreeParams().friction.Tc, torque_gap


def test_the_fast_realization_runs_no_python_and_the_hybrid_as_its_continuous_form():
    """``monolithic``: every leaf a Drake C++ system (no Python on the
    per-step path), no reversal memory, so no ``friction_reversals`` port."""
    d = build_gree_diagram(GreeParams(), fidelity="reduced", friction="hybrid",
                           execution="monolithic")
    assert d.CreateDefaultContext().num_discrete_state_groups() == 0
    assert not d.HasOutputPort("friction_reversals")
    # one Python block, the start check, which runs at initialization only
    assert python_leaves(d) == ["rest_check"]
    b = DiagramBuilder()
    g = b.AddSystem(d)
    for name, value in (("elevation", [0.3, 0.0]), ("elevation_acceleration", [0.0]),
                        ("base_vibration", [0.0, 0.0])):
        b.Connect(b.AddSystem(ConstantVectorSource(value)).get_output_port(),
                  g.GetInputPort(name))
    sim = Simulator(b.Build())
    assert package_calls(sim.Initialize) > 0              # the check ran
    assert package_calls(lambda: sim.AdvanceTo(0.01)) == 0


@pytest.mark.parametrize("fast", ["compiled"])
def test_every_fast_mode_runs_the_memory_in_python_only(fast):
    d = build_gree_diagram(GreeParams(), fidelity="reduced", friction="hybrid", execution=fast)
    ctx = d.CreateDefaultContext()
    assert ctx.num_discrete_state_groups() == 1          # the reversal memory
    memory = d.GetSubsystemByName("reversal_memory")          # the one Python block
    assert type(memory).__name__.startswith("BearingFriction")
    out = memory.GetOutputPort("memory").get_index()
    assert not memory.HasDirectFeedthrough(0, out)        # its output is its state


def _embedded(accuracy=None, duration=0.2):
    """A user's diagram: a GREE (compiled, hybrid) fed by their own sources."""
    b = DiagramBuilder()
    gree = b.AddNamedSystem("gree", build_gree_diagram(
        GreeParams(), fidelity="reduced", friction="hybrid", execution="compiled"))
    elev = b.AddSystem(ElevationSource(ElevationInput(eps0=0.7, jitter_amplitude=1e-4)))
    vib = b.AddSystem(ConstantVectorSource([0.0, 0.0]))
    connect_elevation(b, elev.get_output_port(), gree)
    b.Connect(vib.get_output_port(), gree.GetInputPort("base_vibration"))
    log = b.AddSystem(VectorLogSink(1, 1e-3))
    b.Connect(gree.GetOutputPort("elevation_error"), log.get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    if accuracy is not None:
        sim.get_mutable_context().SetAccuracy(accuracy)
    sim.AdvanceTo(duration)
    ctx = gree.GetMyContextFromRoot(sim.get_context())
    return int(gree.GetOutputPort("friction_reversals").Eval(ctx)[0]), log.FindLog(
        sim.get_context()).data()[0]


def test_embedded_hybrid_gree_says_how_to_set_the_accuracy():
    with pytest.raises(RuntimeError, match=r"SetAccuracy\(1e-4\)"):
        _embedded(accuracy=None)


def test_embedded_hybrid_gree_runs_once_the_accuracy_is_set():
    reversals, err = _embedded(accuracy=1e-4)
    assert reversals >= 4 and np.all(np.isfinite(err))
    assert np.max(np.abs(err)) < math.radians(1e-3)      # under 1 mdeg


def test_memory_homes_and_fast_modes_are_checked():
    from gree_drake.blocks.rotor import Rotor
    with pytest.raises(ValueError, match="friction_memory: 'input' is for friction='hybrid'"):
        Rotor(GreeParams(), friction="dahl", friction_memory="input")
    with pytest.raises(ValueError, match="friction_memory: unknown option"):
        Rotor(GreeParams(), friction="hybrid", friction_memory="disk")
    with pytest.raises(ValueError, match="execution: unknown option 'fastest'"):
        build_gree_diagram(GreeParams(), execution="fastest")
    with pytest.raises(ValueError, match="execution: unknown option True"):
        build_gree_diagram(GreeParams(), execution=True)
    with pytest.raises(TypeError, match="fast: not an argument; what runs is execution="):
        build_gree_diagram(GreeParams(), fast=True)


def test_monolithic_falls_back_with_a_warning_for_a_controller_without_symbolic_form():
    from pydrake.systems.framework import LeafSystem
    from gree_drake.controllers.pid import declare_controller_ports
    from gree_drake.diagram.compile import PythonFallbackWarning

    class Proportional(LeafSystem):             # no scalar conversion: no symbolic form
        def __init__(self):
            LeafSystem.__init__(self)
            self.DeclareContinuousState(1)
            self.y, _ = declare_controller_ports(self, self._calc)

        def _calc(self, context, output):
            output.SetAtIndex(0, -200.0 * self.y.Eval(context)[0])

    with pytest.warns(PythonFallbackWarning, match="no monolithic form"):
        d = build_gree_diagram(GreeParams(), fidelity="reduced", friction="hybrid",
                               controller=Proportional(), execution="monolithic")
    assert d.HasOutputPort("friction_reversals")
    assert d.HasSubsystemNamed("reversal_memory")              # still beside its memory
    assert d.GetSubsystemByName("gree_continuous").HasSubsystemNamed("controller")
