"""A GREE in one's own loop: the default build works, an unstable one warns,
a servo closes its loop on ``readout`` with nothing between, and an
unconnected input is named by its public port."""
import warnings

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from gree_drake import GreeParams, UnstableLoopWarning, build_gree_diagram, design_pid
from gree_drake.analysis import closed_loop_poles
from gree_drake.diagram.stability import loop_poles


def test_the_default_build_is_a_stable_loop_and_warns_of_nothing():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableLoopWarning)
        d = build_gree_diagram()
    poles = closed_loop_poles(d)
    assert poles.size >= 6 and np.all(poles.real < 0)


@pytest.mark.parametrize("options", [{}, {"friction": "hybrid"}, {"execution": "compiled"},
                                     {"execution": "monolithic", "friction": "hybrid"}])
def test_the_reports_pid_on_the_full_model_warns_with_its_poles(options):
    with pytest.warns(UnstableLoopWarning, match=r"poles at \+590 \+/- 1920j") as rec:
        build_gree_diagram(controller=design_pid(), **options)
    poles = rec[0].message.poles
    assert np.any(poles.real > 500) and np.all(np.isfinite(poles))


def test_the_reports_pid_on_its_own_reduced_model_is_stable_and_silent():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableLoopWarning)
        d = build_gree_diagram(controller=design_pid(), fidelity="reduced")
    assert np.all(loop_poles(d).real < 0)


def test_the_physical_sensors_blind_mode_is_marginal_and_not_warned_of():
    """At sqrt(g/L) the physical sensor cannot see the rotor: the default loop
    leaves that pair undamped (real part zero to rounding); no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableLoopWarning)
        d = build_gree_diagram(sensor="physical")
    p, gp = loop_poles(d), GreeParams()
    w_blind = np.sqrt(gp.g / gp.sensor_lever_arm)
    blind = p[np.argmin(np.abs(np.abs(p) - w_blind))]
    assert abs(blind.real) < 1e-6 * abs(blind)
    assert abs(blind) == pytest.approx(w_blind, rel=1e-3)


def test_no_output_is_direct_feedthrough_from_the_elevation_acceleration():
    d = build_gree_diagram(sensor="physical")
    acc = d.GetInputPort("elevation_acceleration").get_index()
    through = {d.get_output_port(k).get_name() for k in range(d.num_output_ports())
               if d.HasDirectFeedthrough(acc, k)}
    assert through == {"base_acceleration", "sensed_tilt"}


def _servo_on_readout(kp_hz=1.0, step=1e-3, gree_system=None):
    """The README's axis and PD servo on the GREE's readout
    (:func:`gree_drake.examples.readout_servo.readout_servo`), ``[q, q']`` logged."""
    from gree_drake.examples.readout_servo import readout_servo
    return readout_servo(build_gree_diagram() if gree_system is None else gree_system,
                         step=step, f_hz=kp_hz, log_period=0.01)


def test_a_proportional_servo_closes_its_loop_on_the_readout():
    """It builds (no algebraic loop) and points: a critically damped 1 Hz PD
    loop reaches 1 - (1 + wt) e^-wt of its step; the GREE's own error
    (theta1) costs it little."""
    d, log = _servo_on_readout()
    sim = Simulator(d)
    sim.AdvanceTo(0.8)
    data = log.FindLog(sim.get_context())
    t, q = data.sample_times(), data.data()[0]
    w = 2 * np.pi
    ideal = 1e-3 * (1 - (1 + w * t) * np.exp(-w * t))
    assert q[-1] == pytest.approx(ideal[-1], rel=0.02)
    assert np.max(np.abs(q - ideal)) < 0.02 * 1e-3


def test_an_unconnected_base_vibration_is_named_by_its_public_port():
    b = DiagramBuilder()
    gree = b.AddNamedSystem("gree", build_gree_diagram())
    b.ExportInput(gree.GetInputPort("elevation"), "elevation")
    b.ExportInput(gree.GetInputPort("elevation_acceleration"), "elevation_acceleration")
    b.ExportOutput(gree.GetOutputPort("readout"), "readout")
    d = b.Build()
    ctx = d.CreateDefaultContext()
    d.GetInputPort("elevation").FixValue(ctx, [0.5, 0.0])
    d.GetInputPort("elevation_acceleration").FixValue(ctx, [0.0])
    with pytest.raises(RuntimeError, match="base_vibration"):
        d.EvalTimeDerivatives(ctx)


def test_the_readme_embedding_example_runs():
    """The README's servo on ``readout`` runs as printed and points the axis."""
    import os
    import re
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    text = open(os.path.join(root, "README.md"), encoding="utf-8").read()
    section = text[text.index("### A GREE in your own diagram"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    env = {}
    exec(compile(code, "README.md", "exec"), env)
    sim, axis = env["sim"], env["axis"]
    assert sim.get_context().get_time() == pytest.approx(0.2)
    q = axis.GetMyContextFromRoot(sim.get_context()).get_continuous_state_vector()[0]
    w, t = 2 * np.pi, 0.2
    assert q == pytest.approx(1e-3 * (1 - (1 + w * t) * np.exp(-w * t)), rel=0.02)
    # the wiring the tests and benchmarks build is the README's, to the last digit
    from gree_drake.examples.readout_servo import readout_servo
    again = Simulator(readout_servo(build_gree_diagram())[0])
    again.AdvanceTo(0.2)
    mine = again.get_system().GetSubsystemByName("axis")
    assert mine.GetMyContextFromRoot(again.get_context()).get_continuous_state_vector()[0] \
        == pytest.approx(q, rel=1e-12, abs=0.0)


def test_the_readme_states_each_executions_state_count():
    """README: the default GREE has 9 continuous states in python, 10 compiled or
    monolithic; as built, 5 continuous and 21 discrete in python, 6 and 20
    monolithic with ``sensor_substeps=1``."""
    def counts(d):
        c = d.CreateDefaultContext()
        return c.num_continuous_states(), sum(c.get_discrete_state(i).size()
                                              for i in range(c.num_discrete_state_groups()))
    assert [counts(build_gree_diagram(execution=e)) for e in
            ("python", "compiled", "monolithic")] == [(9, 0), (10, 0), (10, 0)]
    assert counts(_as_built("python")) == (5, 21)
    assert counts(_as_built("monolithic", 1)) == (6, 20)


def test_connect_elevation_refuses_a_source_that_is_not_eps_and_two_derivatives():
    from gree_drake import connect_elevation
    b = DiagramBuilder()
    gree = b.AddNamedSystem("gree", build_gree_diagram())
    two = b.AddSystem(ConstantVectorSource([0.5, 0.0]))
    with pytest.raises(ValueError, match=r"source: must carry \[eps, eps', eps''\] \(3 elements; got 2\)"):
        connect_elevation(b, two.get_output_port(), gree)


def _as_built(execution, substeps=0):
    from gree_drake import design_lqg
    from gree_drake.design_summary import lqg_params
    from gree_drake.diagram.options import as_built
    p = lqg_params()
    return build_gree_diagram(p, design_lqg(p), as_built(), execution=execution,
                              sensor_substeps=substeps)


@pytest.mark.parametrize("execution,substeps", [("python", 0), ("compiled", 0),
                                                ("monolithic", 0), ("monolithic", 1)])
def test_the_gree_as_built_has_the_plain_feedthrough_in_every_execution(execution, substeps):
    """Nothing but the base acceleration and what senses it feeds through from
    eps''; where the sensor is sampled its voltage does too (exact at the
    samples, it reads the tilt now); ``readout`` never does."""
    d = _as_built(execution, substeps)
    acc = d.GetInputPort("elevation_acceleration").get_index()
    through = {d.get_output_port(k).get_name() for k in range(d.num_output_ports())
               if d.HasDirectFeedthrough(acc, k)}
    expected = {"base_acceleration", "sensed_tilt"} | (
        {"accelerometer_voltage"} if substeps else set())
    assert through == expected


def test_the_fast_realization_follows_the_plain_blocks_in_the_readme_servo():
    """The README's servo on the default GREE, plain and fast: the same axis
    trajectory (the fast realization is the plain blocks' own expressions)."""
    import re
    qs = []
    for execution in ("python", "monolithic"):
        b_gree = build_gree_diagram(execution=execution)
        from gree_drake.diagram.state import continuous_state_names
        names = continuous_state_names(b_gree)
        assert names[:3] == ["rotor.theta1", "rotor.theta1dot", "motor.current"]
        assert all(re.match(r"^[\w.]+$", n) for n in names)
        d, log = _servo_on_readout(gree_system=b_gree)
        sim = Simulator(d)
        sim.get_mutable_context().SetAccuracy(1e-6)
        sim.AdvanceTo(0.3)
        qs.append(log.FindLog(sim.get_context()).data()[0])
    assert np.max(np.abs(qs[0] - qs[1])) < 1e-9


def test_connect_elevation_takes_a_system_with_one_output():
    from gree_drake import connect_elevation
    from gree_drake.blocks.sources import ElevationInput, ElevationSource
    b = DiagramBuilder()
    gree = b.AddNamedSystem("gree", build_gree_diagram(execution="monolithic"))
    connect_elevation(b, b.AddSystem(ElevationSource(ElevationInput(eps0=0.0))), gree)
    b.Connect(b.AddSystem(ConstantVectorSource([0.0, 0.0])).get_output_port(),
              gree.GetInputPort("base_vibration"))
    Simulator(b.Build()).AdvanceTo(1e-3)
    with pytest.raises(ValueError, match="source: a System must have one output port"):
        connect_elevation(DiagramBuilder(), gree, gree)


def test_the_simulator_config_is_the_settings_integration():
    from gree_drake.simulation.scenarios import scenario
    st = scenario("realistic").settings
    c = st.simulator_config()
    assert (c.integration_scheme, c.max_step_size, c.use_error_control) == (
        st.integrator, st.max_step, False)
    # an embedder's way to the same: the settings for the model as built
    from gree_drake import design_lqg
    from gree_drake.design_summary import lqg_params
    from gree_drake.diagram.options import as_built
    from gree_drake.simulation.settings import SimulationSettings
    mine = SimulationSettings.for_model(as_built(), design_lqg(lqg_params()))
    assert (mine.integrator, mine.max_step, mine.sensor_substeps, mine.error_controlled) == (
        st.integrator, st.max_step, st.sensor_substeps, st.error_controlled)
    with pytest.raises(ValueError, match="sensor_substeps: needs execution='monolithic'"):
        build_gree_diagram(execution="python", sensor_substeps=1)
    with pytest.raises(ValueError, match="sensor_substeps: needs a sampled controller"):
        build_gree_diagram(execution="monolithic", sensor_substeps=1)


@pytest.mark.parametrize("bad,match", [
    (-1, "sensor_substeps: must be an integer from 0 to 64"),
    (65, "sensor_substeps: must be an integer from 0 to 64"),
    (1.5, "sensor_substeps: must be an integer from 0 to 64"),
    (True, "sensor_substeps: must be an integer from 0 to 64")])
def test_a_bad_sensor_substeps_is_refused_by_name(bad, match):
    from gree_drake import design_lqg
    from gree_drake.design_summary import lqg_params
    p = lqg_params()
    design = design_lqg(p)
    with pytest.raises(ValueError, match=match):
        build_gree_diagram(p, design, execution="monolithic", sensor_substeps=bad)


@pytest.mark.parametrize("changes,match", [
    (dict(execution="compiled"), "sensor_substeps: needs execution='monolithic'"),
    (dict(compensation="lever_arm", sensor="physical"),
     "sensor_substeps: needs bodies='one_body', fidelity='full' and compensation='none'"),
    (dict(noise_input=True), "noise_input: not offered with sensor_substeps")])
def test_sensor_substeps_where_the_sensor_cannot_stand_apart_is_refused(changes, match):
    from gree_drake import design_lqg
    from gree_drake.design_summary import lqg_params
    p = lqg_params()
    design = design_lqg(p)
    kw = dict(dict(execution="monolithic"), **changes)
    with pytest.raises(ValueError, match=match):
        build_gree_diagram(p, design, sensor_substeps=1, **kw)


@pytest.mark.parametrize("substeps", [0, 1, 4])
@pytest.mark.parametrize("break_loop", [False, True])
def test_the_sampled_fast_realization_builds_with_every_option(substeps, break_loop):
    """Open or closed, sensor integrated or sampled: the ports of the plain
    sampled loop (less friction_reversals), the plant's states first."""
    d = _as_built("monolithic", substeps) if not break_loop else None
    if break_loop:
        from gree_drake import design_lqg
        from gree_drake.design_summary import lqg_params
        from gree_drake.diagram.options import as_built
        p = lqg_params()
        d = build_gree_diagram(p, design_lqg(p), as_built(), execution="monolithic",
                               sensor_substeps=substeps, break_loop=True)
        assert d.HasInputPort("motor_voltage_command") and d.HasOutputPort("controller_output")
    plain = _as_built("python")
    names = {d.get_output_port(k).get_name() for k in range(d.num_output_ports())}
    plain_names = {plain.get_output_port(k).get_name() for k in range(plain.num_output_ports())}
    assert plain_names - {"friction_reversals"} <= names
    from gree_drake.diagram.state import continuous_state_names
    assert continuous_state_names(d)[0] == "rotor.theta1"
