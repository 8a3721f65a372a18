"""What the simulator is given is bounded as played, not only as sampled:
the spline between a record's samples, and the memory its played form
takes, checked before any simulation time is spent."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gree_drake.simulation.playback import check_playable
from gree_drake.simulation.playback import vibration_trajectory
from gree_drake.simulation.vibration import MAX_ACCELERATION, VibrationRecord


@pytest.mark.parametrize("t1, a1", [(1e-6, 1.0), (1e-9, 1000.0)])
def test_a_spline_that_overshoots_the_bound_is_refused(t1, a1):
    """Samples crowded around a jump make the cubic spline overshoot by
    orders of magnitude (1 m/s^2 played at 1.35e4): refused naming the peak
    and the time; played linearly the same record passes."""
    r = VibrationRecord(t=np.array([0.0, t1, 0.05, 0.2]), ax=np.array([0.0, a1, 0.0, 0.0]),
                        ay=np.zeros(4))
    with pytest.raises(ValueError, match=r"as played .* reaches .* past the 1000 m/s\^2"):
        vibration_trajectory(r)
    traj = vibration_trajectory(r, "linear")
    assert np.max(np.abs(traj.vector_values(np.linspace(0, 0.2, 2001)))) <= MAX_ACCELERATION


def test_an_even_record_well_inside_the_bound_plays():
    rng = np.random.default_rng(0)
    t = np.arange(2000) * 5e-3
    r = VibrationRecord(t=t, ax=rng.uniform(-500, 500, t.size), ay=np.zeros(t.size))
    vibration_trajectory(r)            # a smooth enough record is played


def test_a_record_too_big_to_play_is_refused_before_it_is_built():
    """Under a 3 GB address-space limit, 2e6 samples (1e5 Hz for 20 s, about
    5 GB as Drake's spline) are refused in one line, where they used to end
    in std::bad_alloc after minutes."""
    code = (
        "import resource, numpy as np\n"
        "resource.setrlimit(resource.RLIMIT_AS, (3 * 2 ** 30, resource.RLIM_INFINITY))\n"
        "from gree_drake.simulation.playback import vibration_trajectory\n"
        "from gree_drake.simulation.vibration import VibrationRecord\n"
        "n = 2_000_000\n"
        "r = VibrationRecord(t=np.arange(n) * 1e-5, ax=np.zeros(n), ay=np.zeros(n))\n"
        "try:\n"
        "    vibration_trajectory(r)\n"
        "except ValueError as e:\n"
        "    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert "would take about" in out.stdout and "GiB" in out.stdout, out.stderr[-800:]
    small = VibrationRecord(t=np.arange(10) * 1e-3, ax=np.zeros(10), ay=np.zeros(10))
    check_playable(len(small.t))


def test_the_wall_budget_counts_the_start_up():
    """A run whose start-up (the record's loading, the model's building)
    used its wall budget stops at its first step, saying so, and its
    wall_time_s counts the start-up."""
    import time
    from gree_drake.simulation.run import simulate
    from gree_drake.simulation.settings import SimulationDivergedError, SimulationSettings
    st = SimulationSettings(duration=0.05, max_wall_seconds=1.0)
    with pytest.raises(SimulationDivergedError) as e:
        simulate(settings=st, started=time.monotonic() - 5.0)
    s = e.value.result.summary
    assert s["status"] == "wall_budget" and s["wall_time_s"] >= 5.0
    assert "exceeded at t =" in s["message"]


@pytest.mark.parametrize("hz", [2000.0, 1999.0, 150.0])
def test_a_fixed_step_that_would_alias_the_jitter_is_refused(hz):
    """The jitter sampled by a 0.5 ms fixed step once a period (2000 Hz)
    played as a constant, and 25x too large at 1999 Hz, reported ok: now
    refused naming the step and the jitter, before anything runs."""
    from gree_drake.blocks.sources import ElevationInput
    from gree_drake.simulation.run import simulate
    from gree_drake.simulation.settings import SimulationSettings
    st = SimulationSettings(integrator="runge_kutta3", fixed_step=True, max_step=5e-4,
                            duration=0.01)
    elev = ElevationInput(jitter_hz=hz, jitter_amplitude=1e-5)
    with pytest.raises(ValueError, match=r"settings.max_step: .* jitter; a fixed step aliases fewer"):
        simulate(elevation=elev, settings=st, controller="pid")


@pytest.mark.parametrize("record_hz, refused", [(1e4, True), (2001.0, True), (2000.0, False),
                                                (200.0, False)])
def test_a_fixed_step_longer_than_a_records_sample_interval_is_refused(record_hz, refused):
    """A record sampled finer than the fixed step carries content above the
    step's Nyquist frequency that would alias: refused naming the step, the
    record's rate and the band, before anything runs; a record sampled at or
    below the step's rate, and any record under error control, pass."""
    from gree_drake.simulation.run import check_record_rate
    from gree_drake.simulation.settings import SimulationSettings
    t = np.arange(64) / record_hz
    r = VibrationRecord(t=t, ax=np.zeros(t.size), ay=np.zeros(t.size))
    fixed = SimulationSettings(integrator="runge_kutta3", fixed_step=True, max_step=5e-4)
    if refused:
        with pytest.raises(ValueError, match=r"settings.max_step: .* longer than the vibration "
                                             r"record's .* sample interval .* would alias"):
            check_record_rate(r, fixed)
    else:
        check_record_rate(r, fixed)
    check_record_rate(r, SimulationSettings())          # error-controlled: no aliasing
    check_record_rate(None, fixed)


def test_simulate_refuses_a_record_that_a_fixed_step_would_alias():
    from gree_drake.simulation.run import simulate
    from gree_drake.simulation.settings import SimulationSettings
    t = np.arange(200) * 1e-4
    r = VibrationRecord(t=t, ax=np.sin(2 * np.pi * 1500 * t), ay=np.zeros(t.size))
    st = SimulationSettings(integrator="runge_kutta3", fixed_step=True, max_step=5e-4,
                            duration=0.01)
    with pytest.raises(ValueError, match=r"between 1000 and 5000 Hz would alias"):
        simulate(settings=st, controller="pid", vibration=r)


def test_the_spline_built_in_pieces_is_the_one_call_spline():
    """A long record's spline is built in overlapping pieces (so that a Ctrl-C
    is acted on between them): its values and second derivative equal the
    one-call spline's to rounding, across the pieces' joins."""
    from pydrake.trajectories import PiecewisePolynomial
    from gree_drake.simulation.playback import c2_spline
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 5001))
    v = rng.normal(size=(2, t.size))
    whole = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(t, v, np.zeros(2),
                                                                    np.zeros(2))
    pieces = c2_spline(t, v, chunk=700)
    assert pieces.get_number_of_segments() == whole.get_number_of_segments() == t.size - 1
    tt = np.concatenate([np.linspace(t[0], t[-1], 20001), t[700 * np.arange(1, 7)]])
    for d in (0, 2):
        a = whole.vector_values(tt) if d == 0 else whole.derivative(2).vector_values(tt)
        b = pieces.vector_values(tt) if d == 0 else pieces.derivative(2).vector_values(tt)
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(a))


def test_a_ctrl_c_during_a_long_records_build_is_acted_on_inside_it():
    """SIGINT 0.2 s into building a 400,000-sample record's spline (seconds
    of C++) raises KeyboardInterrupt between the pieces, before the build
    ends: a single C++ call would defer it to the end."""
    code = (
        "import os, signal, threading, traceback, numpy as np\n"
        "from gree_drake.simulation import playback\n"
        "n = 400_000\n"
        "t = np.arange(n) / 200.0\n"
        "v = np.random.default_rng(0).normal(size=(2, n))\n"
        "threading.Timer(0.2, os.kill, (os.getpid(), signal.SIGINT)).start()\n"
        "try:\n"
        "    playback.c2_spline(t, v)\n"
        "    print('finished')\n"
        "except KeyboardInterrupt as e:\n"
        "    print('interrupted in', traceback.extract_tb(e.__traceback__)[-1].name)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)
    assert out.stdout.strip() == "interrupted in c2_spline", out.stdout + out.stderr[-800:]
