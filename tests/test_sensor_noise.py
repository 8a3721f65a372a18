"""Accelerometer noise (issue 7, item 1): the report's 0.32 mdeg over 250 Hz."""
import math

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from gree_drake import build_gree_diagram
from gree_drake.analysis import linearize
from gree_drake.error_budget.sensor_noise import (REPORT_NOISE_RMS_RAD, band_rms, density_from_rms,
                                     sensor_noise_run, tilt_noise_source, welch_psd)


def _noise_run(seed, duration):
    return sensor_noise_run(duration, seed)


def test_density_of_the_report_figure():
    assert math.degrees(density_from_rms()) * 1e3 == pytest.approx(0.02024, abs=1e-5)


def test_noise_only_run_reproduces_0_32_mdeg_over_250_hz():
    """Through the accelerometer's 2 kHz second order, measured by our Welch
    estimate: 0.32 mdeg rms over 0-250 Hz within 10 %."""
    tilt = _noise_run(seed=11, duration=1.0)
    f, P = welch_psd(tilt, fs=1e4, nperseg=2048)
    rms = band_rms(f, P, 250.0)
    assert rms == pytest.approx(REPORT_NOISE_RMS_RAD, rel=0.10)
    # White: the density is flat across the band (halves of the band agree).
    assert band_rms(f, P, 125.0) ** 2 == pytest.approx(
        band_rms(f, P, 250.0, 125.0) ** 2, rel=0.2)


def test_seeded_noise_is_reproducible():
    assert np.array_equal(_noise_run(3, 0.05), _noise_run(3, 0.05))
    assert not np.array_equal(_noise_run(3, 0.05), _noise_run(4, 0.05))


def test_a_diagram_with_noise_is_never_handed_to_linearize():
    b = DiagramBuilder()
    gree = b.AddSystem(build_gree_diagram(fidelity="reduced"))
    from pydrake.systems.primitives import Multiplexer, ConstantVectorSource
    noise = tilt_noise_source(b, density_from_rms())
    mux = b.AddSystem(Multiplexer([1, 1]))
    b.Connect(noise, mux.get_input_port(0))
    zero = b.AddSystem(ConstantVectorSource([0.0]))
    b.Connect(zero.get_output_port(), mux.get_input_port(1))
    b.Connect(mux.get_output_port(), gree.GetInputPort("base_vibration"))
    b.ExportInput(gree.GetInputPort("elevation"), "elevation")
    b.ExportInput(gree.GetInputPort("elevation_acceleration"), "elevation_acceleration")
    b.ExportOutput(gree.GetOutputPort("elevation_error"), "elevation_error")
    with pytest.raises(ValueError, match="discrete or abstract state"):
        linearize(b.Build())


def test_welch_recovers_a_known_sine_power():
    fs, n = 1000.0, 2 ** 16
    t = np.arange(n) / fs
    x = 2.0 * np.sin(2 * np.pi * 50.0 * t)
    f, P = welch_psd(x, fs, nperseg=2048)
    assert band_rms(f, P, 60.0, 40.0) == pytest.approx(2.0 / math.sqrt(2), rel=0.02)


def test_sensor_error_source_is_noise_plus_the_drift_bias():
    from gree_drake.error_budget.drift import BiasDrift
    from gree_drake.error_budget.sensor_noise import sensor_error_source
    _, b = BiasDrift.fit_to_report().sample(7 * 86400.0, 3600.0, seed=2)
    bias = float(b[-1])                        # the drift a week after calibration
    builder = DiagramBuilder()
    port = sensor_error_source(builder, density_from_rms(), bias, dt=1e-4)
    log = builder.AddSystem(VectorLogSink(1, 1e-4))
    builder.Connect(port, log.get_input_port())
    d = builder.Build()
    sim = Simulator(d)
    d.SetRandomContext(sim.get_mutable_context(), RandomGenerator(5))
    sim.AdvanceTo(2.0)
    x = log.FindLog(sim.get_context()).data()[0]
    sigma = density_from_rms() / math.sqrt(2e-4)
    assert np.mean(x) == pytest.approx(bias, abs=4 * sigma / math.sqrt(x.size))
    assert np.std(x) == pytest.approx(sigma, rel=0.05)
    with pytest.raises(ValueError, match="^bias: "):
        sensor_error_source(DiagramBuilder(), 1e-7, float("nan"))
