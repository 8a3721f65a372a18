"""The fast path's derived pieces, each against the Python block it comes from:
the reversal count from a sampled rate, the compiled friction observer, the
sampled accelerometer, the flat loop core, and the refusal of a fixed step
unstable for the model."""
import math

import numpy as np
import pytest
from blockcheck import python_leaves
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Sine, VectorLogSink

from gree_drake import GreeParams, ModelOptions
from gree_drake.blocks.accelerometer import Accelerometer
from gree_drake.blocks.friction import count_reversals
from gree_drake.controllers.friction_observer import FrictionObserver
from gree_drake.diagram.build import NO_CONTROLLER, build_gree_diagram
from gree_drake.diagram.compile_discrete import agrees_discrete, discrete_monolithic
from gree_drake.diagram.flat import flat_plant
from gree_drake.simulation.run import check_fixed_step
from gree_drake.diagram.flat import sampled_sensor
from gree_drake.simulation.settings import SimulationSettings


def test_count_reversals_follows_the_hybrid_rule():
    d = 1e-7
    # leaving rest is no reversal; a dither inside the deadband makes none
    assert count_reversals([0, 0.5 * d, 2 * d, 3 * d, -0.5 * d, 2 * d], d) == 0
    assert count_reversals([0, 2 * d, -2 * d, 2 * d, -2 * d], d) == 3
    t = np.linspace(0, 1, 1001)
    assert count_reversals(np.cos(2 * math.pi * 5 * t), d) == 10   # two a period


def test_count_reversals_can_fail():
    assert count_reversals([0, 2e-7, -2e-7], 1e-7) != 0


def test_the_compiled_friction_observer_reads_an_encoder_as_the_python_one_does():
    p = GreeParams()
    obs = FrictionObserver(p, 5e-4, 3e-7, spring_stiffness=p.friction.Tc / p.friction.tau_c,
                           spring_zero=0.7)
    compiled = discrete_monolithic(obs)
    assert compiled is not obs and agrees_discrete(obs, compiled)
    outs = {}
    for name, system in (("python", obs), ("compiled", compiled)):
        b = DiagramBuilder()
        sys_ = b.AddSystem(system)
        # an encoder sweeping back and forth past several reversals, with a dither
        enc = b.AddSystem(Sine(np.array([2e-3]), np.array([2 * math.pi * 3.0]),
                               np.zeros(1), 1))
        off = b.AddSystem(ConstantVectorSource([0.7]))
        from pydrake.systems.primitives import Adder
        add = b.AddSystem(Adder(2, 1))
        b.Connect(enc.get_output_port(0), add.get_input_port(0))
        b.Connect(off.get_output_port(), add.get_input_port(1))
        b.Connect(add.get_output_port(), sys_.get_input_port(0))
        log = b.AddSystem(VectorLogSink(1, 5e-4))
        b.Connect(sys_.GetOutputPort("torque_correction"), log.get_input_port())
        sim = Simulator(b.Build())
        sim.AdvanceTo(1.0)
        outs[name] = log.FindLog(sim.get_context()).data()[0]
    assert np.ptp(outs["python"]) > p.friction.Tc            # the branches are exercised
    assert np.max(np.abs(outs["compiled"] - outs["python"])) < 1e-12 * p.friction.Tc


def test_the_sampled_accelerometer_is_exact_for_a_tilt_linear_over_each_sample():
    p = GreeParams()
    block = Accelerometer(p, "second_order")
    h = 5e-4
    disc = sampled_sensor(block, h)
    # a tilt linear in time (a ramp from zero): the hold is exact, so the samples
    # equal the continuous filter's response, integrated tightly
    slope = 1e-3
    ramp = lambda t: slope * t                                     # noqa: E731
    n = 40
    x = np.zeros(disc.num_discrete_states() if hasattr(disc, "num_discrete_states") else 3)
    A, B, C, D = (np.array(disc.A()), np.array(disc.B()), np.array(disc.C()),
                  np.array(disc.D()))
    got = []
    for k in range(n + 1):
        u = ramp(k * h)
        got.append((C @ x + D @ [u])[0])        # the voltage read at the sample
        x = A @ x + B @ [u]
    w = 2 * math.pi * p.accelerometer.f_break_hz
    SF = p.accelerometer.SF
    t = np.arange(n + 1) * h
    # a critically damped double pole under a ramp from rest: SF slope (t - 2/w
    # + (2/w + t) e^{-w t})
    exact = SF * slope * (t - 2 / w + (2 / w + t) * np.exp(-w * t))
    assert np.max(np.abs(np.array(got) - exact)) < 1e-9 * np.max(np.abs(exact))


def test_the_flat_plant_is_the_python_blocks_and_refuses_a_mismatch():
    """An affine output is a dense gain, a nonlinear one reading inputs a small
    symbolic system of its own, and the check can fail."""
    p = GreeParams()
    d = build_gree_diagram(p, options=ModelOptions(fidelity="full", sensor="physical",
                                                   friction="dahl"), controller=NO_CONTROLLER)
    flat = flat_plant(d, "flat")
    kinds = {s.get_name(): type(s).__name__ for s in flat.GetSystems()}
    assert kinds["out_encoder_angle_readout_relative_speed"] == "AffineSystem"
    assert kinds["out_sensed_tilt_base_acceleration"] == "SymbolicVectorSystem"
    with pytest.raises(ValueError, match="disagrees"):
        flat_plant(d, "flat", rtol=-1.0)       # no tolerance: can fail


def test_a_fixed_step_stable_for_the_model_passes_and_returns_the_poles():
    from gree_drake.blocks.sources import ElevationInput
    from gree_drake.controllers.factory import make_controller
    p = GreeParams()
    opts = ModelOptions(fidelity="reduced", friction="hybrid")
    st = SimulationSettings(integrator="runge_kutta3", fixed_step=True, max_step=5e-4)
    poles = check_fixed_step(p, opts, ElevationInput(eps0=0.7), st,
                             make_controller(p, None), None)
    assert poles is not None and np.min(poles.real) < -3e3     # the 3.1e3 rad/s pole
    st.max_step = 1e-3                                         # 3.1 past RK3's 2.51
    with pytest.raises(ValueError, match="settings.max_step: 0.001 s with runge_kutta3"):
        check_fixed_step(p, opts, ElevationInput(eps0=0.7), st, make_controller(p, None),
                         None)


def test_no_python_runs_at_every_step_of_a_default_run(monkeypatch):
    """The periodic monitor is called once a check period, never per step, and
    the run's diagram has no Python system but the start check (every other
    leaf a Drake C++ class)."""
    from gree_drake.simulation import run as run_module
    from gree_drake.simulation.scenarios import run_scenario, scenario
    calls = {"check": 0, "step": 0}
    check, step = run_module.Monitor.check, run_module.Monitor.__call__

    def counted_check(self, *a):
        calls["check"] += 1
        return check(self, *a)

    def counted_step(self, *a):
        calls["step"] += 1
        return step(self, *a)

    monkeypatch.setattr(run_module.Monitor, "check", counted_check)
    monkeypatch.setattr(run_module.Monitor, "__call__", counted_step)
    built = []
    original = run_module.GreeAssembly
    monkeypatch.setattr(run_module, "GreeAssembly",
                        lambda *a, **k: built.append(original(*a, **k)) or built[-1])
    sc = scenario("realistic")
    sc.settings.duration = 0.2
    r = run_scenario(sc)
    assert calls["step"] == 0
    period = sc.settings.check_period(sc.params.motor.voltage_limit)
    assert calls["check"] == round(0.2 / period)
    assert r.summary["integrator_steps"] == round(0.2 / 5e-4)     # one step a sample

    # one Python block, the GREE's start check, run at initialization only
    assert python_leaves(built[0].diagram) == ["rest_check"]


@pytest.mark.parametrize("field, value, message", [
    ("sensor_substeps", -1, "settings.sensor_substeps: must be an integer from 0 to 64"),
    ("sensor_substeps", 1.5, "settings.sensor_substeps: must be an integer"),
    ("sensor_substeps", True, "settings.sensor_substeps: must be an integer"),
    ("fixed_step", "yes", "settings.fixed_step: must be true or false"),
    ("monitor", "sometimes", "settings.monitor: unknown 'sometimes'"),
    ("monitor_period", 0.0, "settings.monitor_period"),
])
def test_the_new_settings_refuse_bad_values_naming_the_field(field, value, message):
    st = SimulationSettings()
    setattr(st, field, value)
    with pytest.raises(ValueError, match=message):
        st.validate()


@pytest.mark.parametrize("substeps", [0, 1, 2])
@pytest.mark.parametrize("fixed, integrator, step", [
    (False, "runge_kutta3", 1e-3), (True, "runge_kutta3", 5e-4), (False, "runge_kutta2", 5e-4)])
def test_every_combination_of_the_new_settings_runs_the_gree_as_built(substeps, fixed,
                                                                      integrator, step):
    """realistic under each integration setting and sensor realization: it runs,
    the summary says what was applied, and the readout agrees with the default
    run's to a few per cent (the settings change the numerics, not the model)."""
    from gree_drake.simulation.scenarios import run_scenario, scenario
    sc = scenario("realistic")
    sc.settings.duration = 0.05
    sc.settings.accuracy = 1e-4
    sc.settings.sensor_substeps, sc.settings.fixed_step = substeps, fixed
    sc.settings.integrator, sc.settings.max_step = integrator, step
    sc.validate()
    if substeps == 0 and (fixed or integrator == "runge_kutta2"):
        # the integrated sensor's -1.26e4 rad/s poles grow under a 0.5 ms fixed step:
        # refused before anything runs, naming the field
        with pytest.raises(ValueError, match="settings.max_step: 0.0005 s with"):
            run_scenario(sc)
        return
    r = run_scenario(sc)
    assert r.summary["status"] == "ok"
    assert r.summary["sensor_substeps"] == (substeps or None)
    assert r.summary["error_controlled"] == (integrator == "runge_kutta3" and not fixed)
    ref = run_scenario(_short_realistic())
    assert r.summary["readout_error_rms_mdeg"] == pytest.approx(
        ref.summary["readout_error_rms_mdeg"], rel=0.05)


def _short_realistic():
    from gree_drake.simulation.scenarios import scenario
    sc = scenario("realistic")
    sc.settings.duration = 0.05
    return sc


def test_sensor_substeps_beside_a_continuous_controller_is_not_applied_and_says_so():
    from gree_drake.simulation.scenarios import run_scenario, scenario
    sc = scenario("paper")
    sc.settings.duration, sc.settings.sensor_substeps = 0.05, 2
    r = run_scenario(sc)
    assert r.summary["sensor_substeps"] is None         # the PID reads the sensor continuously
