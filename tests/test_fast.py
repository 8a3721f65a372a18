"""The fast path (issue 8): linear blocks compiled to C++ from the Python blocks."""
import math

import numpy as np
import pytest

from gree_drake import GreeParams, build_gree_diagram
from gree_drake.blocks.accelerometer import Accelerometer
from gree_drake.diagram.compile import (PythonFallbackWarning, agrees, compiled, is_linear,
                                       linear_model)
from gree_drake.blocks.mount import MountKinematics
from gree_drake.controllers.lead_pid import LeadPid, design_lead_pid
from gree_drake.blocks.motor import Motor
from gree_drake.controllers.pid import Pid, design_pid
from gree_drake.blocks.rotor import Rotor
from gree_drake.simulation.scenarios import from_yaml_string, scenario
from gree_drake.simulation.run import simulate
from gree_drake.simulation.scenarios import run_scenario
from gree_drake.simulation.settings import SimulationSettings
from gree_drake.blocks.sources import ElevationInput


def test_linear_blocks_compile_and_nonlinear_ones_stay_python():
    p = GreeParams()
    for block in (Motor(p), Motor(p, "static"), Accelerometer(p), Accelerometer(p, "ideal"),
                  Pid(design_pid(p)), LeadPid(design_lead_pid(p))):
        fast = compiled(block)
        assert fast is not block
        assert [fast.get_input_port(i).get_name() for i in range(fast.num_input_ports())] == \
            [block.get_input_port(i).get_name() for i in range(block.num_input_ports())]
    rotor = Rotor(p)
    assert not is_linear(rotor, linear_model(rotor))   # sin(theta1)
    fast = compiled(rotor)                             # ... but smooth: symbolic
    assert fast is not rotor and agrees(rotor, fast)
    assert fast.HasSubsystemNamed("dynamics")
    hybrid = Rotor(p, friction="hybrid")               # discrete memory, witnesses
    with pytest.warns(PythonFallbackWarning):
        assert compiled(hybrid) is hybrid
    mount = MountKinematics(p)
    assert agrees(mount, compiled(mount))
    p.motor.voltage_limit = 48.0
    limited = compiled(Motor(p))
    assert limited.HasInputPort("voltage_command") and limited.HasOutputPort("voltage")


def _feedthrough(s):
    return {(s.get_input_port(i).get_name(), s.get_output_port(j).get_name())
            for i in range(s.num_input_ports()) for j in range(s.num_output_ports())
            if s.HasDirectFeedthrough(i, j)}


@pytest.mark.parametrize("make", [
    lambda p: Motor(p), lambda p: Accelerometer(p, "ideal"),
    lambda p: Rotor(p, friction="dahl"), lambda p: Rotor(p, friction="dahl", sensor="physical"),
    lambda p: MountKinematics(p)])
def test_compiled_block_keeps_the_python_blocks_feedthrough(make):
    """Port by port: no spurious algebraic loops from the compiled form."""
    p = GreeParams()
    block = make(p)
    fast = compiled(block)
    assert fast is not block
    assert _feedthrough(fast) <= _feedthrough(block)


@pytest.mark.parametrize("opts,controller,limit", [
    (dict(fidelity="reduced", friction="hybrid"), "pid", math.inf),
    (dict(fidelity="full", friction="hybrid"), "lead_pid", 48.0),
    (dict(fidelity="full", sensor="physical", friction="dahl",
          compensation="lever_arm"), "lead_pid", 48.0),
])
def test_fast_and_plain_paths_give_the_same_trajectories(opts, controller, limit):
    """Same equations: the elevation-error histories agree within 1e-9 rad
    under jitter that drives the 48 V limit and the friction through reversals."""
    from gree_drake.diagram import ModelOptions
    p = GreeParams()
    p.motor.voltage_limit = limit
    elev = ElevationInput(eps0=math.radians(45.0), jitter_amplitude=2e-3, jitter_hz=20.0)
    runs = []
    for fast in (False, True):
        short = "sensor" in opts
        st = SimulationSettings(duration=0.004 if short else 0.05,
                                log_period=2e-4 if short else 1e-3,   # at least 10 rows
                                execution="monolithic" if fast else "python", max_wall_seconds=120.0,
                                saturation_step_rate=math.inf)   # run through the chatter
        runs.append(simulate(p, controller, ModelOptions(**opts), elev, st))
    e0, e1 = (r.signals["elevation_error"] for r in runs)
    assert np.max(np.abs(e0)) > 1e-7
    assert np.max(np.abs(e0 - e1)) < 1e-9


def test_the_execution_is_a_setting_of_the_scenario():
    sc = from_yaml_string("settings: {execution: python}", base="paper")
    assert sc.settings.execution == "python"
    with pytest.raises(ValueError, match="settings.execution: unknown 'compiled'"):
        from_yaml_string("settings: {execution: compiled}", base="paper")
    with pytest.raises(ValueError, match="settings.execution"):
        from_yaml_string("settings: {execution: 3}", base="paper")


def test_continuous_loop_compiles_to_one_system_and_hybrid_does_not():
    from gree_drake.diagram.compile import monolithic
    p = GreeParams()
    d = build_gree_diagram(p, fidelity="reduced", friction="dahl", execution="compiled")
    mono = monolithic(d)
    assert mono is not d and mono.HasSubsystemNamed("closed_loop")
    assert agrees(d, mono)
    assert [mono.get_output_port(i).get_name() for i in range(mono.num_output_ports())] == \
        [d.get_output_port(i).get_name() for i in range(d.num_output_ports())]
    hybrid = build_gree_diagram(p, fidelity="reduced", friction="hybrid", execution="compiled")
    assert monolithic(hybrid) is hybrid


def test_monolithic_paper_loop_matches_the_plain_python_blocks():
    """The paper scenario with Dahl friction (one C++ system on the fast
    path) against the plain Python blocks: 1e-9 rad over 0.3 s."""
    runs = []
    for fast in (True, False):
        sc = scenario("paper")
        sc.model = sc.model.with_changes(friction="dahl")
        sc.settings.duration = 0.3
        # one step sequence for both (a check of the realization, not of an
        # error-controlled integrator's step choice)
        sc.settings.integrator, sc.settings.fixed_step, sc.settings.max_step = (
            "runge_kutta3", True, 5e-4)
        sc.settings.execution = "monolithic" if fast else "python"
        runs.append(run_scenario(sc).signals["elevation_error"])
    assert np.max(np.abs(runs[0])) > 1e-7
    assert np.max(np.abs(runs[0] - runs[1])) < 1e-9


@pytest.mark.parametrize("elev", [
    ElevationInput(),
    ElevationInput(jitter_amplitude=0.01, jitter_hz=20.0, fade_in_time=0.2),
    ElevationInput(step_amplitude=0.01, step_time=0.1, rate=1e-4, jitter_amplitude=0.0)])
def test_elevation_source_compiles_from_the_same_formulas(elev):
    """ElevationInput.terms on an Expression of time gives the C++ source;
    it matched the float formulas at its sample times (else it is Python)."""
    from pydrake.systems.primitives import SymbolicVectorSystem
    from gree_drake.diagram.compile import elevation_source
    fast = elevation_source(elev)
    assert isinstance(fast, SymbolicVectorSystem)
    ctx = fast.CreateDefaultContext()
    for t in (0.05, 0.1049, 0.15, 0.7):
        ctx.SetTime(t)
        assert fast.get_output_port().Eval(ctx) == pytest.approx(elev.at(t), rel=1e-12,
                                                                abs=1e-15)


def test_compiled_says_when_it_falls_back_to_python():
    """A block without a compiled form is returned as it is, with a warning
    naming it and why; ``strict=True`` raises instead."""
    import warnings

    hybrid = Rotor(GreeParams(), friction="hybrid")
    hybrid.set_name("hybrid_rotor")
    with pytest.warns(PythonFallbackWarning, match="hybrid_rotor: runs as Python .*discrete"):
        assert compiled(hybrid) is hybrid
    with pytest.raises(ValueError, match="hybrid_rotor: runs as Python"):
        compiled(hybrid, strict=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PythonFallbackWarning)
        assert compiled(Rotor(GreeParams(), friction="dahl")) is not None
