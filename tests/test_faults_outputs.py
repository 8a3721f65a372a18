"""A run's outputs become visible together or not at all, and an output
never replaces a symlink, a special file or a read-only file: killed at
each step of publishing, interrupted while it publishes, and aimed at
files it must not touch."""
from __future__ import annotations

import json
import os
import signal
import stat

import pytest

from gree_drake import files
from gree_drake.files import atomic_write, check_output_target, published, write_json

OWNED = ("summary.json", "a.csv", "b.npz", "fig.png")


def _run(folder, tag, names=("a.csv", "fig.png")):
    """A run tagged ``tag`` publishing ``names`` and the summary."""
    with published(folder, "summary.json", OWNED) as stage:
        for n in names:
            with atomic_write(stage(n)) as f:
                f.write(tag)
        write_json(stage("summary.json"), {"run": tag, "files": list(names)})


def _state(folder):
    """``(summary's run or None, {name: content})`` of the owned files."""
    got = {}
    for n in OWNED:
        p = os.path.join(folder, n)
        if os.path.exists(p):
            with open(p) as f:
                got[n] = f.read()
    summary = json.loads(got.pop("summary.json")) if "summary.json" in got else None
    return summary, got


def test_a_folder_with_a_summary_holds_one_runs_outputs_at_every_kill(tmp_path, monkeypatch):
    """Publishing run B (another format) over run A, failing at each rename
    or removal in turn: wherever the summary is present, every owned file is
    that run's, and no other run's file is beside it."""
    real_replace, real_unlink = os.replace, os.unlink
    for k in range(8):
        folder = str(tmp_path / f"k{k}")
        _run(folder, "A", ("a.csv", "fig.png"))
        calls = {"n": 0}

        def counted(fn):
            def wrapper(*args, **kw):
                if os.path.basename(str(args[0])).startswith(".") or \
                        files.STAGING_PREFIX in str(args[0]) and fn is real_unlink:
                    return fn(*args, **kw)          # the staged files' own writes
                calls["n"] += 1
                if calls["n"] == k + 1:
                    raise OSError(5, "killed here")
                return fn(*args, **kw)
            return wrapper

        monkeypatch.setattr(os, "replace", counted(real_replace))
        monkeypatch.setattr(os, "unlink", counted(real_unlink))
        try:
            _run(folder, "B", ("b.npz", "fig.png"))
        except OSError:
            pass
        finally:
            monkeypatch.setattr(os, "replace", real_replace)
            monkeypatch.setattr(os, "unlink", real_unlink)
        summary, got = _state(folder)
        if summary is not None:
            assert set(got) == set(summary["files"]), (k, got)
            assert all(v == summary["run"] for v in got.values()), (k, got)
        assert not [n for n in os.listdir(folder) if n.startswith(files.STAGING_PREFIX)]


def test_an_interrupt_while_publishing_waits_for_the_whole_run(tmp_path, monkeypatch):
    """SIGINT arriving between the renames is held until the run is in: the
    interrupt is raised after, and the folder holds the new run whole."""
    folder = str(tmp_path / "out")
    _run(folder, "A")
    real = files._swap_in

    def interrupted(*args):
        os.kill(os.getpid(), signal.SIGINT)
        real(*args)

    monkeypatch.setattr(files, "_swap_in", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _run(folder, "B", ("b.npz", "fig.png"))
    summary, got = _state(folder)
    assert summary["run"] == "B" and set(got) == {"b.npz", "fig.png"}


def test_a_failed_run_publishes_nothing_and_a_killed_ones_staging_is_cleared(tmp_path):
    folder = str(tmp_path / "out")
    _run(folder, "A")
    with pytest.raises(RuntimeError):
        with published(folder, "summary.json", OWNED) as stage:
            with atomic_write(stage("a.csv")) as f:
                f.write("B")
            raise RuntimeError("the run failed")
    assert _state(folder) == ({"run": "A", "files": ["a.csv", "fig.png"]},
                              {"a.csv": "A", "fig.png": "A"})
    dead = os.path.join(folder, files.STAGING_PREFIX + "999999999.x")
    os.makedirs(dead)
    _run(folder, "C")
    assert not os.path.exists(dead)


def test_outputs_never_replace_symlinks_special_or_read_only_files(tmp_path):
    """atomic_write (every output) refuses them by name, and leaves them be."""
    target = tmp_path / "elsewhere.json"
    target.write_text("keep")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    ro = tmp_path / "ro.json"
    ro.write_text("keep")
    ro.chmod(0o444)
    for path, why in ((link, "symlink"), (fifo, "special file"), (ro, "read-only"),
                      (tmp_path, "folder")):
        with pytest.raises(OSError, match=why):
            write_json(str(path), {"x": 1})
    assert target.read_text() == "keep" and ro.read_text() == "keep"
    assert link.is_symlink() and stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert check_output_target(str(tmp_path / "new.json")) == str(tmp_path / "new.json")
    with pytest.raises(OSError, match="symlink"):           # refused before anything is staged
        with published(str(tmp_path), "link.json", ()) as stage:
            stage("link.json")


def test_the_json_option_never_replaces_a_device_or_its_link(tmp_path):
    """``budget --json`` at a symlink to a device: refused (exit 2 or 1 with
    the path named), the link and the device untouched."""
    import subprocess
    import sys
    link = tmp_path / "out.json"
    link.symlink_to("/dev/null")
    r = subprocess.run([sys.executable, "-m", "gree_drake.budget", "--json", str(link)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode != 0 and "symlink" in r.stderr, r.stderr[-500:]
    assert "Traceback" not in r.stderr
    assert link.is_symlink() and os.readlink(link) == "/dev/null"
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_results_parquet_is_written_whole(tmp_path, monkeypatch):
    """A parquet write killed midway leaves the last complete file."""
    pq = pytest.importorskip("pyarrow.parquet")
    from gree_drake.sweeps.results import write_parquet
    path = str(tmp_path / "results.parquet")
    row = {"index": 0, "status": "ok"}
    write_parquet(path, [row], [])
    before = open(path, "rb").read()
    real = pq.write_table

    def dies(table, where, **kw):
        where.write(b"PAR1 partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(pq, "write_table", dies)
    with pytest.raises(OSError):
        write_parquet(path, [row, dict(row, index=1)], [])
    monkeypatch.setattr(pq, "write_table", real)
    assert open(path, "rb").read() == before


def _sweep_spec():
    from gree_drake.sweeps.spec import spec_from_mapping
    return spec_from_mapping({"scenario": "paper", "samples": 4, "seed": 1,
                              "settings": {"duration": 0.02},
                              "vary": {"vibration.synthetic.seed": {"integers": [0, 1000]}}})


def _folder_with_rows(tmp_path, spec):
    """A sweep folder as a run leaves it: spec.json and results.csv."""
    from gree_drake.sweeps.rows import RowWriter
    out = tmp_path / "sweep"
    out.mkdir()
    write_json(str(out / "spec.json"), spec.to_plain())
    w = RowWriter(str(out), list(spec.vary))
    w.close()
    return out


def test_resume_trusts_nothing_it_has_not_checked(tmp_path):
    """Rows with no spec.json, a garbled spec.json, a symlinked results.csv
    (to another sweep's, or dangling) or spec.json: each refused by name
    before anything runs, nothing written outside the folder."""
    from gree_drake.sweeps.engine import run_sweep
    spec = _sweep_spec()
    out = _folder_with_rows(tmp_path, spec)
    os.unlink(out / "spec.json")
    with pytest.raises(ValueError, match="no spec.json"):
        run_sweep(spec, str(out), resume=True)
    (out / "spec.json").write_text("{not json")
    with pytest.raises(ValueError, match="not the JSON a sweep writes"):
        run_sweep(spec, str(out), resume=True)
    (out / "spec.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="another spec"):
        run_sweep(spec, str(out), resume=True)
    write_json(str(out / "spec.json"), spec.to_plain())
    other = tmp_path / "other.csv"
    other.write_text("index,status\n")
    os.unlink(out / "results.csv")
    (out / "results.csv").symlink_to(other)
    with pytest.raises(ValueError, match="--out: .*results.csv is a symlink"):
        run_sweep(spec, str(out), resume=True)
    assert other.read_text() == "index,status\n"
    os.unlink(out / "results.csv")
    (out / "results.csv").symlink_to(tmp_path / "nowhere.csv")
    with pytest.raises(ValueError, match="symlink"):
        run_sweep(spec, str(out), resume=True)
    assert not (tmp_path / "nowhere.csv").exists()


def test_params_from_yaml_reads_by_the_input_rules(tmp_path):
    """``GreeParams.from_yaml`` on a device or a FIFO is refused at once (it
    used to read /dev/zero until memory ran out and block on a FIFO)."""
    from gree_drake import GreeParams
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    for path, why in (("/dev/zero", "a device"), (str(fifo), "FIFO")):
        with pytest.raises(ValueError, match=why):
            GreeParams.from_yaml(path)
    good = tmp_path / "p.yaml"
    GreeParams().to_yaml_file(str(good))
    assert GreeParams.from_yaml(good) == GreeParams()


def test_a_spec_json_without_samples_is_refused_by_name(tmp_path):
    from gree_drake.sweeps.engine import run_sweep
    spec = _sweep_spec()
    out = _folder_with_rows(tmp_path, spec)
    plain = spec.to_plain()
    del plain["samples"]
    (out / "spec.json").write_text(json.dumps(plain))
    with pytest.raises(ValueError, match="no samples count"):
        run_sweep(spec, str(out), resume=True)


@pytest.mark.parametrize("text, why", [("time,ax,ay\n0,1_0,0\n0.1,0,0\n", "not a number"),
                                       ("time,ax,ay,time\n0,1,0,0\n0.1,0,0,0\n",
                                        "more than once")])
def test_a_record_csv_is_read_strictly(tmp_path, text, why):
    """``1_0`` is not 10, and a second ``time`` column is not a choice."""
    from gree_drake.simulation.vibration import load_vibration
    path = tmp_path / "r.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=why):
        load_vibration(str(path))


@pytest.mark.parametrize("command, args, option", [
    ("pointing_study", ["--duration", "1e-300"], "--duration"),
    ("pointing_study", ["--mode-scale", "1000"], "--mode-scale"),
    ("pointing_study", ["--seed", str(2 ** 64)], "--seed"),
    ("budget", ["--readout-hz", "1e-300"], "--readout-hz"),
    ("budget", ["--k-sigma", "1e300"], "--k-sigma"),
    ("budget", ["--horizon-days", "1e9"], "--horizon-days")])
def test_command_bounds_name_the_option(tmp_path, capsys, command, args, option):
    """Values that ran into a library error or printed 300-digit margins are
    refused naming the option typed, exit 2, before anything runs."""
    import importlib
    main = importlib.import_module(f"gree_drake.{command}").main
    code = main([*args, *(["--out", str(tmp_path / "o")] if command == "pointing_study"
                          else [])])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(f"error: {option}:"), err


@pytest.mark.parametrize("text, why", [("settings: {duration: !!float 1}", "a YAML tag (!!float)"),
                                       ("_note: 1\n", "starts with '_'"),
                                       ("settings:\n  _x: 1\n", "starts with '_'")])
def test_yaml_tags_and_underscore_keys_are_refused(text, why):
    """The docs say tags are refused: a standard tag (``!!float``) is too,
    and a key starting with ``_`` (no field does) is not passed over."""
    from gree_drake.config import load_yaml_mapping
    with pytest.raises(ValueError, match=why.replace("(", r"\(").replace(")", r"\)")):
        load_yaml_mapping(text, "config")


def test_a_documented_infinite_rate_reads_back(tmp_path):
    """``saturation_step_rate: .inf`` ("never stops") is read from YAML, and
    the scenario it makes writes a config.yaml that reads back."""
    from gree_drake.simulation.scenarios import from_yaml
    path = tmp_path / "c.yaml"
    path.write_text("name: paper\nsettings:\n  saturation_step_rate: .inf\n")
    sc = from_yaml(str(path))
    assert sc.settings.saturation_step_rate == float("inf")
    again = tmp_path / "again.yaml"
    again.write_text(sc.to_yaml())
    assert from_yaml(str(again)).settings.saturation_step_rate == float("inf")


def test_a_spec_takes_1e_minus_2_as_a_config_does():
    """YAML 1.1 reads ``1e-2`` as text: a config takes it as the number, and
    now a spec's distribution does too."""
    from gree_drake.config import load_yaml_mapping
    from gree_drake.sweeps.spec import spec_from_mapping
    data = load_yaml_mapping("scenario: paper\nsamples: 2\nvary:\n"
                             "  params.mass.I1: {relative_normal: 1e-2}\n", "spec")
    assert spec_from_mapping(data).vary == {"params.mass.I1": {"relative_normal": 0.01}}


def test_an_output_name_taken_by_a_folder_is_refused_before_the_run(tmp_path, capsys):
    """A folder named summary.json inside --out used to be found only after
    the run; now the run is refused at once, naming it."""
    from gree_drake.simulate import main
    out = tmp_path / "out"
    (out / "summary.json").mkdir(parents=True)
    assert main(["--duration", "0.01", "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out:") and "summary.json is a folder" in err


def test_the_pointing_study_leaves_no_earlier_table_beside_its_run(tmp_path):
    """A run without --table removes an earlier run's readout_table.json (a
    stale one used to stay beside the new pointing.json)."""
    from gree_drake.pointing_study import main
    out = tmp_path / "out"
    out.mkdir()
    (out / "readout_table.json").write_text('{"old": true}')
    assert main(["--duration", "2", "--out", str(out)]) == 0
    assert (out / "pointing.json").exists() and not (out / "readout_table.json").exists()


def test_only_refuses_a_folder_a_running_sweep_holds(tmp_path, capsys):
    """``sweep --only N`` writes into ``--out``: not while a sweep holds it."""
    from gree_drake.files import folder_lock
    from gree_drake.sweep import main
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"scenario": "paper", "samples": 2, "seed": 1,
                                "settings": {"duration": 0.01},
                                "vary": {"vibration.synthetic.seed": {"integers": [0, 9]}}}))
    out = tmp_path / "o"
    with folder_lock(str(out), "--out", ".sweep.lock"):
        assert main([str(spec), "--only", "0", "--out", str(out)]) == 2
    assert "in use by another run" in capsys.readouterr().err


@pytest.mark.parametrize("field, value, why", [("accuracy", 1e-300, "accuracy: must be >= 1e-14"),
                                               ("monitor_period", 1e300, "monitor_period: must be <= 10"),
                                               ("max_step", 1e-12, r"over the 1e\+10")])
def test_settings_that_never_finish_are_refused(field, value, why):
    from gree_drake.simulation.settings import SimulationSettings
    kw = {"integrator": "runge_kutta3", "fixed_step": True, "duration": 10.0, field: value}
    with pytest.raises(ValueError, match=why):
        SimulationSettings(**kw).validate()


def test_design_bounds_name_the_argument():
    from gree_drake import GreeParams, design_pid
    from gree_drake.analysis.linear import log_grid
    with pytest.raises(ValueError, match=r"f_hz\[0\]: must be within"):
        design_pid(GreeParams(), f_hz=(1e-300, 500.0, 500.0))
    with pytest.raises(ValueError, match="n: must be a whole number from 2 to 1000000"):
        log_grid(n=10 ** 12)


def test_an_elevation_past_a_turn_is_refused_as_the_elevation(tmp_path):
    """720 deg used to be refused as friction.spring_rest_angle, a field the
    user never typed; now as track.elevation_deg."""
    from gree_drake.simulation.scenarios import from_yaml
    path = tmp_path / "c.yaml"
    path.write_text("name: paper\ntrack:\n  elevation_deg: 720\n")
    with pytest.raises(ValueError, match=r"^track\.elevation_deg: must be within -360\.\.360"):
        from_yaml(str(path)).validate()


def test_a_folder_that_cannot_be_locked_is_named(tmp_path, monkeypatch):
    """A filesystem without flock (ENOLCK): the folder and the reason named."""
    import errno
    import fcntl

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, os.strerror(errno.ENOLCK))

    monkeypatch.setattr(fcntl, "flock", no_locks)
    with pytest.raises(ValueError, match=r"--out: cannot lock .*\.lock .*offers no locks"):
        with files.folder_lock(str(tmp_path / "o"), "--out"):
            pass


def test_api_calls_name_a_wrong_argument():
    """A wrong type names the argument, where it raised AttributeError or a
    bare TypeError from inside."""
    from gree_drake import GreeParams, design_lqg
    from gree_drake.simulation.vibration import load_vibration
    with pytest.raises(TypeError, match="^path: must be a file name"):
        load_vibration(123)
    with pytest.raises(TypeError, match="^weights: must be a LqgWeights"):
        design_lqg(GreeParams(), weights="x")


def test_set_rest_state_names_a_context_that_is_not_one():
    from gree_drake import build_gree_diagram, set_rest_state
    with pytest.raises(TypeError, match="^context: must be a Context"):
        set_rest_state(build_gree_diagram(), "x", 0.0)
