"""The GREE embedded as a sensor in an antenna elevation loop (issue 6)."""
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (DiagramBuilder, InputPortSelection,
                                       OutputPortSelection)
from pydrake.systems.primitives import Linearize, VectorLogSink

from gree_drake.examples.antenna_loop import AntennaParams, build_pointing_diagram, example_pointing_run

RAD_TO_MDEG = 180 / math.pi * 1e3


def _run(feedback, duration=5.0):
    b = DiagramBuilder()
    d = b.AddSystem(build_pointing_diagram(feedback))
    log = b.AddSystem(VectorLogSink(1, 0.01))
    b.Connect(d.GetOutputPort("pointing_error"), log.get_input_port())
    sim = Simulator(b.Build())
    sim.get_mutable_integrator().set_target_accuracy(1e-8)
    sim.AdvanceTo(duration)
    lg = log.FindLog(sim.get_context())
    return lg.sample_times(), lg.data()[0] * RAD_TO_MDEG


def test_gree_pointing_beats_the_gimbal_encoder_under_gravity_sag():
    """The servo on the gimbal encoder points the axis, not the boresight: it
    keeps the sag S0 cos(q) (4.4 mdeg at 0.5 rad). On the GREE it points the
    reflector: after the start-up the error is several times smaller."""
    a = AntennaParams()
    sag = a.sag_amplitude * math.cos(0.5) * RAD_TO_MDEG
    assert sag == pytest.approx(4.39, abs=0.01)
    t, e_gimbal = _run("gimbal")
    _, e_gree = _run("gree")
    late = t > 3.0
    rms_gimbal = np.sqrt(np.mean(e_gimbal[late] ** 2))
    rms_gree = np.sqrt(np.mean(e_gree[late] ** 2))
    assert rms_gimbal == pytest.approx(sag, rel=0.25)
    assert rms_gree < 0.5 * rms_gimbal


def test_the_gree_is_wired_by_port_name_and_the_loops_are_stable():
    for feedback in ("gree", "gimbal"):
        d = build_pointing_diagram(feedback, track_rate=0.0)
        names = {s.get_name() for s in d.GetSystems()}
        assert {"gree", "antenna", "servo"} <= names
        gree = [s for s in d.GetSystems() if s.get_name() == "gree"][0]
        assert gree.HasInputPort("elevation") and gree.HasOutputPort("encoder_angle")
        lin = Linearize(d, d.CreateDefaultContext(), InputPortSelection.kNoInput,
                        OutputPortSelection.kNoOutput, equilibrium_check_tolerance=1e-3)
        poles = np.linalg.eigvals(lin.A())
        # Dahl friction's conserved mode sits at 0 to rounding; all else is stable.
        assert np.max(poles.real) < 1e-9


def test_bad_feedback_option():
    with pytest.raises(ValueError, match="^feedback: unknown option"):
        build_pointing_diagram("radar")


def test_the_sampled_gree_as_built_reads_the_boresight_in_the_antenna_loop():
    """Issue 14 (5b): the GREE as built (full model, physical sensor, hybrid
    bearing, the sampled LQG, 1 cm off the elevation axis) in the antenna
    loop under gravity sag and the 2 Hz flexible mode, the servo on its
    readout: the readout follows the boresight within Ka band's 2 mdeg by
    far, and the servo points the reflector, not the axis (the sag, 4.4 mdeg,
    is gone)."""
    import dataclasses as dc

    from gree_drake.analysis.lqg_design import design_lqg
    from gree_drake.design_report import lqg_params
    p = lqg_params()
    got = example_pointing_run("gree", duration=1.5, settle=0.5, gree_params=p,
                       gree_controller=design_lqg(p))
    assert all(np.isfinite(v) for v in got.values()), got
    assert 0 < got["reading_peak_mdeg"] < 0.05, got
    assert 0 < got["pointing_rms_mdeg"] < 2.0, got
    with pytest.raises(ValueError, match="^settle: must be below duration"):
        example_pointing_run("gree", duration=1.0, settle=1.0)
    with pytest.raises(ValueError, match="^gree_options: not with gree_controller"):
        build_pointing_diagram("gree", gree_params=p, gree_options={"friction": "none"},
                               gree_controller=dc.replace(design_lqg(p)))


def test_every_feedback_builds_with_the_sampled_gree():
    from gree_drake.analysis.lqg_design import design_lqg
    from gree_drake.design_report import lqg_params
    p = lqg_params()
    design = design_lqg(p)
    for feedback in ("gree", "gimbal"):
        d = build_pointing_diagram(feedback, gree_params=p, gree_controller=design)
        for port in ("pointing_error", "gree_reading", "gree_reading_error", "boresight"):
            assert d.HasOutputPort(port), (feedback, port)
        gree = [s for s in d.GetSystems() if s.get_name() == "gree"][0]
        assert gree.HasOutputPort("readout")
