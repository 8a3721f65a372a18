"""The commands as a user runs them: each bad input of issue 13's table through a
subprocess, its exit code, one line of error and no traceback; stopped runs keep
what they computed. ``gree_drake.cli.run_command`` is the one place that turns
exceptions into exit codes."""
import json
import os
import subprocess
import sys

import pytest

from gree_drake.cli import EXIT_CODES, run_command
from gree_drake.simulation.settings import SimulationDivergedError
from gree_drake.simulate import main as simulate_main

BAD, STOPPED = EXIT_CODES["bad_input"], EXIT_CODES["saturated"]

FILES = {
    "misspelt.yaml": "name: papr\n",
    "long_log.yaml": "settings: {duration: 0.5, log_period: 1.0}\n",
    "loose.yaml": "settings: {accuracy: 10}\n",
    "twice.yaml": "settings:\n  duration: 1\n  duration: 2\n",
    "none_with_file.yaml": "vibration: {kind: none, file: x.csv}\n",
    "late.csv": "time,ax,ay\n100,0,0\n100.01,0,0\n",
    "short.csv": "time,ax,ay\n0,1,1\n0.01,1,1\n",
    "text.npz": "time,ax,ay\n0,0,0\n",
    "bad_line.csv": "time,ax,ay\n0.0,0,0\n\n0.05,0,0\n0.05,1,1\n",
    "a_file": "x",
    "record.json": '{"time": [0, 1], "ax": [0, 0], "ay": [0, 0]}\n',
}

# (command and arguments, expected exit code, what the error line must say)
CASES = [
    (["simulate", "--config", "misspelt.yaml"], BAD, "name: unknown scenario 'papr'"),
    (["simulate", "--config", "missing.yaml"], BAD, "--config: 'missing.yaml': no such file"),
    (["simulate", "--config", "long_log.yaml"], BAD, "settings.log_period: must be <="),
    (["simulate", "--config", "loose.yaml"], BAD, "settings.accuracy: must be <= 0.001"),
    (["simulate", "--config", "twice.yaml"], BAD, "duration: given twice (lines 2 and 3)"),
    (["simulate", "--config", "none_with_file.yaml"], BAD, "vibration.file: given"),
    (["simulate", "--duration", "1e6"], BAD, "1e+09 rows"),
    (["simulate", "--duration", "1e12"], BAD, "settings.duration: must be within 0..1e+06 s"),
    (["simulate", "--vibration", "late.csv"], BAD, "covers t = 100 to 100.01 s"),
    (["simulate", "--vibration", "short.csv"], BAD, "--vibration-extend"),
    (["simulate", "--vibration", "text.npz"], BAD, "not an NPZ archive"),
    (["simulate", "--vibration", "bad_line.csv"], BAD, "line 5: 0.05 after 0.05"),
    (["simulate", "--vibration", "record.json"], BAD, "or an NPZ (.npz) file; .json is neither"),
    (["simulate", "--vibration-unit", "g"], BAD, "--vibration-unit: only with a vibration"),
    (["simulate", "--vibration-extend", "zero"], BAD, "--vibration-extend: only with"),
    (["simulate", "--out", ""], BAD, "--out: needs a folder name"),
    (["simulate", "--out", "a_file"], BAD, "--out: 'a_file' is a file"),
    (["simulate", "--out", "a_file/below"], BAD, "--out: cannot make the folder"),
    (["budget", "--config", "missing.yaml"], BAD, "--config: 'missing.yaml': no such file"),
    (["budget", "--config", "."], BAD, "--config: '.' is a folder"),
    (["budget", "--json", "no/b.json"], BAD, "--json: the folder of 'no/b.json' does not"),
    (["budget", "--json", "."], BAD, "--json: '.' is a folder"),
    (["budget", "--k-sigma", "-1"], BAD, "--k-sigma: must be > 0"),
    (["budget", "--scenario", "physical"], STOPPED, "drive chatters at its voltage limit"),
    (["design_report", "--plots", "a_file"], BAD, "--plots: 'a_file' is a file"),
]


def _cli(command, *args, cwd):
    return subprocess.run([sys.executable, "-m", f"gree_drake.{command}", *args],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.fixture
def folder(tmp_path):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    return tmp_path


def _one_error_line(r, says):
    assert "Traceback" not in r.stderr, r.stderr
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("error: ") and says in last, r.stderr


@pytest.mark.parametrize("args, code, says", CASES, ids=[" ".join(c[0]) for c in CASES])
def test_a_bad_input_is_one_line_and_its_exit_code(folder, args, code, says):
    r = _cli(*args, cwd=folder)
    assert r.returncode == code, r.stderr
    _one_error_line(r, says)
    if code == BAD:       # refused before anything ran: nothing written
        assert not (folder / "gree_out" / "summary.json").exists()


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0,
                    reason="root writes into a read-only folder")
def test_a_read_only_out_is_refused(folder):
    ro = folder / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        r = _cli("simulate", "--out", "ro", cwd=folder)
        assert r.returncode == BAD
        _one_error_line(r, "--out: the folder 'ro' is not writable")
    finally:
        ro.chmod(0o755)


def test_a_saturated_run_writes_what_it_simulated(folder):
    r = _cli("simulate", "--scenario", "physical", "--quiet", "--out", "o", cwd=folder)
    assert r.returncode == STOPPED
    _one_error_line(r, "the drive chatters at its voltage limit")
    s = json.loads((folder / "o" / "summary.json").read_text())
    assert s["status"] == "saturated" and s["simulated_s"] > 0
    assert (folder / "o" / "timeseries.csv").exists()


@pytest.mark.parametrize("mode, low, high", [("zero", 0.40, 0.50), ("hold", 1.0, 1.0)])
def test_a_short_record_extended_reports_the_vibration_applied(folder, mode, low, high):
    """A 10 ms record of 1 m/s^2 in a 50 ms run (logged every 1 ms): played as
    zero past its end the applied rms is about sqrt(11/51); held, exactly 1."""
    r = _cli("simulate", "--vibration", "short.csv", "--vibration-extend", mode,
             "--duration", "0.05", "--quiet", "--out", "o", cwd=folder)
    assert r.returncode == 0, r.stderr
    s = json.loads((folder / "o" / "summary.json").read_text())
    rms = s["vibration"]["rms_m_s2"]
    assert all(low - 1e-9 <= v <= high + 1e-9 for v in rms), rms
    assert f"extended by {mode}" in s["vibration"]["source"]


def test_run_command_maps_what_a_body_raises(capsys, monkeypatch):
    def raising(exc):
        def body(_):
            raise exc
        return body
    assert run_command(lambda _: None, None) == 0
    assert run_command(raising(ValueError("x: must be > 0")), None) == BAD
    assert run_command(raising(FileNotFoundError(2, "No such file", "f.csv")), None) == BAD
    assert capsys.readouterr().err.splitlines()[-1] == "error: f.csv: No such file"
    for reason in ("diverged", "saturated", "wall_budget", "interrupted"):
        assert run_command(raising(SimulationDivergedError("m", reason=reason)),
                           None) == EXIT_CODES[reason]
    assert run_command(raising(KeyboardInterrupt()), None) == 130
    monkeypatch.delenv("GREE_DRAKE_TRACEBACK", raising=False)
    assert run_command(raising(ZeroDivisionError("boom")), None) == 1
    err = capsys.readouterr().err
    assert "internal error: ZeroDivisionError: boom" in err and "Traceback" not in err
    monkeypatch.setenv("GREE_DRAKE_TRACEBACK", "1")
    assert run_command(raising(ZeroDivisionError("boom")), None) == 1
    assert "Traceback" in capsys.readouterr().err


def test_an_unconnected_elevation_is_named_on_first_use():
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource
    from gree_drake import build_gree_diagram
    for fast in ("python", "compiled", "monolithic"):
        b = DiagramBuilder()
        gree = b.AddNamedSystem("gree", build_gree_diagram(execution=fast))
        b.Connect(b.AddSystem(ConstantVectorSource([0.0, 0.0])).get_output_port(),
                  gree.GetInputPort("base_vibration"))
        sim = Simulator(b.Build())
        sim.get_mutable_context().SetAccuracy(1e-4)
        with pytest.raises(RuntimeError, match=r"(\(u0\) of System ::_::gree::\S*u0=elevation[,\]]|"
                                               r"gree::(in_)?elevation ).* is not connected"):
            sim.AdvanceTo(1e-3)


COMMANDS = ("simulate", "budget", "design_report", "sweep")


@pytest.mark.parametrize("command", COMMANDS)
def test_help_loads_no_drake_and_every_option_says_its_default(command):
    """``--help`` reads the command line before anything heavy is imported
    (no pydrake, matplotlib or dask), and each option's help gives its default."""
    import subprocess
    import sys
    code = (f"import sys, contextlib, io\n"
            f"from gree_drake import {command} as m\n"
            f"buf = io.StringIO()\n"
            f"with contextlib.redirect_stdout(buf):\n"
            f"    try:\n"
            f"        m.main(['--help'])\n"
            f"    except SystemExit:\n"
            f"        pass\n"
            f"print(sorted(k for k in ('pydrake', 'matplotlib', 'distributed') if k in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
    import importlib
    mod = importlib.import_module(f"gree_drake.{command}")
    parser = mod._parser() if hasattr(mod, "_parser") else None
    if parser is None:
        return
    for action in parser._actions:
        if action.option_strings and action.dest != "help":
            assert action.help and "default" in action.help, (command, action.option_strings)


def test_a_record_run_states_its_record_and_stores_a_path_that_works_anywhere(tmp_path,
                                                                               monkeypatch):
    import json
    (tmp_path / "rec").mkdir()
    (tmp_path / "rec" / "vib.csv").write_text("time,ax,ay\n0,0,0\n1,0.001,0\n")
    monkeypatch.chdir(tmp_path / "rec")
    assert simulate_main(["--duration", "0.02", "--vibration", "vib.csv", "--out",
                          str(tmp_path / "o"), "--quiet"]) == 0
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert not any("synthetic" in a for a in summary["assumptions"])
    assert any(a.startswith("vibration from the record vib.csv") for a in summary["assumptions"])
    monkeypatch.chdir(tmp_path)                         # elsewhere: the config still runs
    assert simulate_main(["--config", str(tmp_path / "o" / "config.yaml"), "--out",
                          str(tmp_path / "o2"), "--quiet"]) == 0


def test_the_table_says_when_the_drive_has_no_limit(capsys, tmp_path):
    assert simulate_main(["--duration", "0.02", "--out", str(tmp_path / "o"), "--quiet"]) == 0
    assert "(no drive limit: the report's model has none)" in capsys.readouterr().out


def test_a_relative_record_in_a_config_is_read_from_the_configs_folder(tmp_path, monkeypatch):
    """``vibration.file: rec.csv`` in ``cfg/run.yaml`` is ``cfg/rec.csv``,
    whichever folder the command runs in; a missing one is named by the path read."""
    (tmp_path / "cfg").mkdir()
    (tmp_path / "cfg" / "rec.csv").write_text("time,ax,ay\n0,0,0\n1,0.001,0\n")
    (tmp_path / "cfg" / "run.yaml").write_text(
        "settings: {duration: 0.02}\nvibration: {kind: file, file: rec.csv}\n")
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert simulate_main(["--config", str(tmp_path / "cfg" / "run.yaml"), "--out",
                          str(tmp_path / "o"), "--quiet"]) == 0
    (tmp_path / "cfg" / "rec.csv").unlink()
    from gree_drake.simulation.scenarios import from_yaml
    sc = from_yaml(str(tmp_path / "cfg" / "run.yaml"))
    assert sc.vibration.file == str(tmp_path / "cfg" / "rec.csv")


@pytest.mark.parametrize("command", ["simulate", "budget", "sweep", "pointing_study",
                                     "pointing_uncertainty", "design_report"])
def test_every_commands_help_states_its_exit_codes(command):
    import subprocess
    import sys
    r = subprocess.run([sys.executable, "-m", f"gree_drake.{command}", "--help"],
                       capture_output=True, text=True, timeout=120)
    text = " ".join(r.stdout.split())
    assert r.returncode == 0 and "Exit codes" in text and "``" not in text, text[:400]


def test_the_command_reads_a_record_once(tmp_path, monkeypatch):
    """The record was read to check it, then again to run: a 512 MiB record
    twice. The checked record is the one the run plays."""
    from gree_drake.simulation import scenarios
    calls = []
    real = scenarios.load_vibration

    def counted(*args, **kw):
        calls.append(args)
        return real(*args, **kw)

    monkeypatch.setattr(scenarios, "load_vibration", counted)
    (tmp_path / "vib.csv").write_text("time,ax,ay\n0,0,0\n1,0.001,0\n")
    assert simulate_main(["--duration", "0.02", "--vibration", str(tmp_path / "vib.csv"),
                          "--out", str(tmp_path / "o"), "--quiet"]) == 0
    assert len(calls) == 1
