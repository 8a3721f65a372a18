"""The diagram builder: ports, options, scalar conversion, simulation."""
import itertools
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (LinearSystem, Multiplexer, Sine,
                                        ConstantVectorSource, VectorLogSink)

from gree_drake.diagram.elevation import connect_elevation
from gree_drake import GreeParams, build_gree_diagram, design_pid
from gree_drake.analysis import linearize
from gree_drake.controllers.pid import Pid

INPUTS = {"elevation": 2, "elevation_acceleration": 1, "base_vibration": 2}
OUTPUTS = {"encoder_angle": 1, "readout": 1, "elevation_error": 1, "motor_voltage": 1,
           "motor_current": 1, "accelerometer_voltage": 1, "motor_torque": 1,
           "friction_torque": 1, "sensed_tilt": 1, "rotor_state": 2,
           "base_acceleration": 2, "relative_speed": 1}
VALID = [(f, s, e) for f, s, e in itertools.product(
    ("reduced", "full"), ("ideal", "physical"), ("relative", "absolute"))
    if not (f == "reduced" and s == "physical")]


@pytest.mark.parametrize("fidelity, sensor, back_emf", VALID)
def test_ports_and_scalar_conversion(fidelity, sensor, back_emf):
    d = build_gree_diagram(fidelity=fidelity, sensor=sensor, back_emf=back_emf)
    for name, n in INPUTS.items():
        assert d.GetInputPort(name).size() == n
    for name, n in OUTPUTS.items():
        assert d.GetOutputPort(name).size() == n
    assert d.num_input_ports() == len(INPUTS)
    assert d.num_output_ports() == len(OUTPUTS)
    n_states = {"reduced": 3, "full": 9}[fidelity]     # full: the lead PID's 3 more
    assert d.CreateDefaultContext().num_continuous_states() == n_states
    ad = d.ToAutoDiffXd()
    sym = d.ToSymbolic()
    assert ad.num_input_ports() == sym.num_input_ports() == len(INPUTS)


def test_named_subsystems():
    d = build_gree_diagram()
    names = {s.get_name() for s in d.GetSystems()}
    assert {"rotor", "motor", "accelerometer", "controller"} <= names


def test_reduced_with_physical_sensor_is_refused_with_reason():
    with pytest.raises(ValueError, match="algebraic loop"):
        build_gree_diagram(fidelity="reduced", sensor="physical")


@pytest.mark.parametrize("kw, field", [({"fidelity": "medium"}, "fidelity"),
                                       ({"sensor": "laser"}, "sensor"),
                                       ({"back_emf": "none"}, "back_emf"),
                                       ({"friction": "dry"}, "friction")])
def test_unknown_options_name_the_field(kw, field):
    with pytest.raises(ValueError, match=f"^{field}: unknown"):
        build_gree_diagram(**kw)


def test_custom_controller_drops_in():
    """Any system with the PID's port names replaces it."""
    p = GreeParams()
    g = design_pid(p)
    d1 = build_gree_diagram(p, g, fidelity="reduced")
    d2 = build_gree_diagram(p, fidelity="reduced", controller=Pid(g))
    l1, l2 = linearize(d1), linearize(d2)
    assert np.allclose(l1.A, l2.A) and np.allclose(l1.B, l2.B)
    # A different controller gives a different loop.
    d3 = build_gree_diagram(p, fidelity="reduced",
                            controller=Pid(design_pid(p, (0.01, 100, 100))))
    assert not np.allclose(linearize(d3).poles(), l1.poles())


def _elevation_sine(builder, amplitude, f_hz):
    """A Drake Sine source wired as [eps, eps', eps'']."""
    w = 2 * math.pi * f_hz
    sine = builder.AddSystem(Sine(amplitude, w, 0.0, 1))
    mux = builder.AddSystem(Multiplexer([1, 1, 1]))
    for i in range(3):
        builder.Connect(sine.get_output_port(i), mux.get_input_port(i))
    return mux.get_output_port()


@pytest.mark.parametrize("fidelity", ["reduced", "full"])
def test_nonlinear_simulation_agrees_with_its_linearization(fidelity):
    """Small elevation jitter: the nonlinear diagram and Drake's linearization of
    it, simulated side by side, give the same elevation error history.

    The full model uses a stabilizing PID (poles at 0.1/20/20 Hz): the
    report's gains make it unstable (test_analysis.py).
    """
    p = GreeParams()
    f = (0.01, 500.0, 500.0) if fidelity == "reduced" else (0.1, 20.0, 20.0)
    gree_float = build_gree_diagram(p, design_pid(p, f), fidelity=fidelity)
    lin = linearize(gree_float, "elevation", "elevation_error")
    b = DiagramBuilder()
    gree = b.AddSystem(gree_float)
    linsys = b.AddSystem(LinearSystem(lin.A, lin.B, lin.C, lin.D))
    eps = _elevation_sine(b, 1e-4, 7.0)
    connect_elevation(b, eps, gree)
    b.Connect(eps, linsys.get_input_port())
    zero = b.AddSystem(ConstantVectorSource(np.zeros(2)))
    b.Connect(zero.get_output_port(), gree.GetInputPort("base_vibration"))
    log_nl = b.AddSystem(VectorLogSink(1))
    log_lin = b.AddSystem(VectorLogSink(1))
    b.Connect(gree.GetOutputPort("elevation_error"), log_nl.get_input_port())
    b.Connect(linsys.get_output_port(), log_lin.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.get_mutable_integrator().set_target_accuracy(1e-8)
    sim.AdvanceTo(0.5)
    ctx = sim.get_context()
    y_nl = log_nl.FindLog(ctx).data()[0]
    y_lin = log_lin.FindLog(ctx).data()[0]
    scale = np.max(np.abs(y_lin))
    assert scale > 0
    assert np.max(np.abs(y_nl - y_lin)) < 1e-5 * scale


def _on_axis():
    p = GreeParams()
    p.mass.l0 = 0.0
    return p


@pytest.mark.parametrize("fidelity", ["reduced", "full"])
def test_dahl_linearizes_to_the_linear_spring_at_rest(fidelity):
    """At rest with T = 0 the continuous Dahl model is Eq. 9's spring k = Tc/tau_c.

    Its torque is a state, so its linearization has one more pole, at 0
    (the conserved T - k beta), which cancels in every transfer function.
    """
    from gree_drake.analysis import closed_loop_poles, frequency_response, log_grid
    p = _on_axis()
    g = design_pid(p, (0.01, 500, 500) if fidelity == "reduced" else (0.1, 20, 20))
    f = log_grid(1e-3, 5e3, 60)
    h_lin = frequency_response(build_gree_diagram(p, g, fidelity=fidelity,
                                                  friction="linear"), f).response
    d_dahl = build_gree_diagram(p, g, fidelity=fidelity, friction="dahl")
    h_dahl = frequency_response(d_dahl, f).response
    assert np.max(np.abs(h_dahl / h_lin - 1)) < 1e-9
    poles_lin = closed_loop_poles(build_gree_diagram(p, g, fidelity=fidelity))
    poles_dahl = closed_loop_poles(d_dahl)
    assert len(poles_dahl) == len(poles_lin) + 1
    assert np.min(np.abs(poles_dahl)) < 1e-9
    rest = poles_dahl[np.abs(poles_dahl) > 1e-9]
    assert np.sort_complex(rest) == pytest.approx(np.sort_complex(poles_lin), rel=1e-9)


def test_hybrid_diagram_refuses_linearization_with_a_clear_error():
    from gree_drake.analysis import closed_loop_poles, linearize
    d = build_gree_diagram(friction="hybrid")
    assert d.HasOutputPort("friction_reversals")
    with pytest.raises(ValueError, match="discrete or abstract state.*dahl"):
        linearize(d)
    with pytest.raises(ValueError, match="discrete or abstract state"):
        closed_loop_poles(d)


def test_render_png_draws_with_dot_or_says_what_is_missing(tmp_path, monkeypatch):
    import shutil
    from gree_drake.diagram.render import render_png
    d = build_gree_diagram()
    if shutil.which("dot"):
        path = render_png(d, str(tmp_path / "d.png"))
        with open(path, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(RuntimeError, match="apt-get install graphviz"):
        render_png(d, str(tmp_path / "e.png"))
