"""Bad input refused before any simulation time is spent (part of issue 13)."""
import numpy as np
import pytest

from gree_drake.diagram.elevation import connect_elevation
from gree_drake import build_gree_diagram
from gree_drake.analysis import frequency_response, log_grid
from gree_drake.simulation.settings import SimulationSettings
from gree_drake.simulation.vibration import VibrationFileError, load_vibration


@pytest.mark.parametrize("changes, message", [
    (dict(duration=0.5, log_period=1.0), "settings.log_period: must be <= settings.duration / 10"),
    (dict(duration=0.5, log_period=0.06), "settings.log_period: must be <= settings.duration / 10"),
    (dict(accuracy=10.0), "settings.accuracy: must be <= 0.001"),
    (dict(duration=1e6), "settings.duration: 1e+06 s logged every 0.001 s is 1e+09 rows"),
    (dict(duration=1e12), "settings.duration: must be within 0..1e+06 s, the range"),
    (dict(saturation_step_rate=-1.0), "settings.saturation_step_rate: must be > 0"),
])
def test_settings_that_would_mean_nothing_are_refused(changes, message):
    with pytest.raises(ValueError, match=message.replace("+", r"\+")):
        SimulationSettings(**changes).validate()


def test_frequencies_are_checked_before_linearizing():
    d = build_gree_diagram(fidelity="reduced")
    for bad in ([1.0, -1.0], [np.nan], [[1.0, 2.0]], "x"):
        with pytest.raises(ValueError, match="f_hz: must be"):
            frequency_response(d, bad)
    for args, name in (((0, 1), "f_min"), ((1, 1), "f_max"), ((1, 10, 1), "n")):
        with pytest.raises(ValueError, match=f"{name}: must be"):
            log_grid(*args)


def test_a_text_file_named_npz_is_not_an_npz_archive(tmp_path):
    path = tmp_path / "vib.npz"
    path.write_text("time,ax,ay\n0,0,0\n")
    with pytest.raises(VibrationFileError, match="not an NPZ archive"):
        load_vibration(path)


def test_csv_errors_name_the_file_line_in_plain_numbers(tmp_path):
    path = tmp_path / "vib.csv"
    path.write_text("\ufefftime,ax,ay\n0.0,0,0\n\n0.05,0,0\n0.05,1,1\n",
                    encoding="utf-8")                   # line 5 repeats line 4's time
    with pytest.raises(VibrationFileError) as e:
        load_vibration(path)
    text = str(e.value)
    assert "line 5: 0.05 after 0.05" in text and "np.float64" not in text
    path.write_text("\ufefftime,ax,ay\n0,0,0\n1,0,0\n", encoding="utf-8")
    assert load_vibration(path).duration == 1.0          # the BOM is accepted
    path.write_text("time,ax,ay\n0,0,0\n1,nan,0\n")
    with pytest.raises(VibrationFileError, match="at line 3"):
        load_vibration(path)


def test_a_wall_budget_stop_says_so_and_how_far_it_got():
    from gree_drake.simulation.scenarios import run_scenario, scenario
    from gree_drake.simulation.settings import SimulationDivergedError
    sc = scenario("realistic")
    sc.settings.duration = 600.0            # far more than half a second of work
    sc.settings.max_wall_seconds = 0.5
    with pytest.raises(SimulationDivergedError) as e:
        run_scenario(sc)
    assert e.value.reason == "wall_budget"
    text = str(e.value)
    assert "wall-clock budget of 0.5 s exceeded at t = " in text
    assert "unstable" not in text
    assert e.value.result.summary["simulated_s"] > 0


def test_config_names_are_checked_and_the_default_base_is_paper(tmp_path):
    from gree_drake.simulation import scenarios
    with pytest.raises(ValueError, match="name: unknown scenario 'papr' .one of paper"):
        scenarios.from_yaml_string("name: papr\n")
    for text in ("", "settings: {duration: 0.5}\n"):
        sc = scenarios.from_yaml_string(text)
        assert sc.name == "paper" and sc.model.fidelity == "reduced"
    sc = scenarios.from_yaml_string("name: mine\n", base="physical")
    assert sc.name == "mine" and sc.model.sensor == "physical"
    with pytest.raises(ValueError, match="vibration.file: given"):
        scenarios.from_yaml_string("vibration: {kind: none, file: x.csv}\n")


def _sigint_default():
    """In the child before it starts: SIGINT's default disposition. A shell
    that starts the tests in the background has SIGINT ignored, and a child
    inherits that (Python then installs no handler), so Ctrl-C would be lost."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_writes_what_was_simulated_and_exits_130(tmp_path):
    import json
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "run"
    p = subprocess.Popen([sys.executable, "-m", "gree_drake.simulate", "--duration", "300",
                          "--out", str(out), "--quiet"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                         preexec_fn=_sigint_default)
    deadline = time.monotonic() + 120
    while not out.exists() and time.monotonic() < deadline:     # --out is made first
        time.sleep(0.2)
    time.sleep(4.0)                                              # into the run
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted (Ctrl-C or SIGTERM) at t = " in stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "interrupted" and 0 < s["simulated_s"] < 300
    assert (out / "timeseries.csv").exists() and (out / "response.png").exists()


def test_an_embedded_diverging_gree_is_stopped_by_the_attached_monitor():
    """The report's PID on the full model, in a user's plain Simulator: the
    monitor stops it at its error bound instead of running on to hundreds of rad."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource
    from gree_drake.simulation.monitor import attach_monitor

    b = DiagramBuilder()
    with pytest.warns(UserWarning, match="unstable"):
        gree = b.AddNamedSystem("gree", build_gree_diagram(fidelity="full", controller="pid"))
    connect_elevation(b, b.AddSystem(ConstantVectorSource([0.7, 0.0, 0.0])).get_output_port(),
                      gree)
    b.Connect(b.AddSystem(ConstantVectorSource([0.0, 0.0])).get_output_port(),
              gree.GetInputPort("base_vibration"))
    sim = Simulator(b.Build())
    attach_monitor(sim, gree, SimulationSettings(error_bound=0.01))
    with pytest.raises(RuntimeError, match="exceeds the bound"):     # current or error
        sim.AdvanceTo(0.1)
    t = sim.get_context().get_time()
    assert 0 < t < 0.1


def test_a_key_given_twice_is_refused():
    from gree_drake import GreeParams
    from gree_drake.simulation import scenarios
    with pytest.raises(ValueError, match=r"config: duration: given twice \(lines 2 and 3\)"):
        scenarios.from_yaml_string("settings:\n  duration: 1\n  duration: 2\n")
    with pytest.raises(ValueError, match="GREE parameters: motor: given twice"):
        GreeParams.from_yaml_string("motor: {R: 1}\nmotor: {R: 2}\n")


def test_linearizing_an_output_that_does_not_depend_on_the_input_does_not_crash():
    """Drake's Linearize crashes the process on an output with no dependence on
    the state or the chosen input (the open loop's motor voltage from the
    elevation); ``linearize`` answers C = 0, D = 0. In a subprocess, so that a
    crash fails this test instead of the suite."""
    import subprocess
    import sys
    code = ("from gree_drake import build_gree_diagram\n"
            "from gree_drake.analysis import linearize\n"
            "lin = linearize(build_gree_diagram(break_loop=True), 'elevation', "
            "'motor_voltage')\n"
            "assert not lin.C.any() and not lin.D.any() and lin.D.shape == (1, 3)\n"
            "lin = linearize(build_gree_diagram(break_loop=True), "
            "'motor_voltage_command', 'motor_voltage')\n"
            "assert lin.D[0, 0] == 1.0\n"
            "print('ok')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", (r.returncode, r.stderr)


def test_ctrl_c_in_process_stops_the_run_with_what_it_simulated():
    """In a notebook or a script (no command line): Ctrl-C mid-run raises
    ``SimulationDivergedError`` with reason ``interrupted`` and the result so
    far, not a bare ``KeyboardInterrupt``. (Python's own SIGINT handler is set
    for the test: a shell that starts pytest in the background has it
    ignored.)"""
    import os
    import signal
    import threading

    from gree_drake.simulation.scenarios import run_scenario, scenario
    from gree_drake.simulation.settings import SimulationDivergedError
    sc = scenario("paper")
    sc.settings.duration = 300.0
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(3.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(SimulationDivergedError) as got:
            run_scenario(sc)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, before)
    assert got.value.reason == "interrupted"
    assert "interrupted (Ctrl-C or SIGTERM) at t = " in str(got.value)
    assert 0 < got.value.result.summary["simulated_s"] < 300
