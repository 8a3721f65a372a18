"""Failures a user meets name what they typed or the file that failed, with
what is left: the command line's options, a full disk (a real one, on a
tmpfs, where one can be mounted, and ``/dev/full``), a full standard
output, and a design the plant's conditioning defeats."""
from __future__ import annotations

import os
import subprocess
import sys
import uuid

import pytest

from gree_drake.files import atomic_write, published


def _command(*args, stdout=subprocess.PIPE, cwd=None):
    return subprocess.run([sys.executable, "-m", *args], stdout=stdout,
                          stderr=subprocess.PIPE, text=True, timeout=600, cwd=cwd)


@pytest.mark.parametrize("command", ["gree_drake.simulate", "gree_drake.budget"])
@pytest.mark.parametrize("value, rule", [("1e-300", "settings.log_period: must be <="),
                                         ("nan", "must be a number"),
                                         ("-1", "must be > 0")])
def test_duration_is_refused_as_the_option_typed(tmp_path, command, value, rule):
    """``--duration 1e-300`` was refused as ``settings.log_period``, which the
    user never typed: every refusal now starts with the option and value."""
    r = _command(command, "--duration", value, *(
        ["--out", str(tmp_path / "o")] if command.endswith("simulate") else []))
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: --duration {float(value):g}: "), r.stderr
    assert rule in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_full_standard_output_is_named_after_the_work_is_done(tmp_path):
    """A report printed into a full device was ``error: No space left on
    device``, naming nothing: now it names standard output, and the run's
    files are there, whole."""
    with open("/dev/full", "w") as full:
        r = _command("gree_drake.simulate", "--duration", "0.02", "--out",
                     str(tmp_path / "o"), "--quiet", stdout=full)
    assert r.returncode == 2
    assert r.stderr.startswith("error: standard output: No space left on device: the "
                               "command's report was not printed"), r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert sorted(os.listdir(tmp_path / "o")) == ["config.yaml", "response.png",
                                                  "summary.json", "timeseries.csv"]


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_full_disk_under_a_sweeps_rows_names_results_csv(tmp_path):
    """A row that cannot be written (the kernel's ENOSPC, from /dev/full)
    names ``results.csv`` and what is left of it, where it named nothing."""
    from gree_drake.sweeps.rows import RowWriter
    w = RowWriter(str(tmp_path), ["params.mass.I1"])
    w._f.close()
    w._f = open("/dev/full", "a", newline="", encoding="utf-8")
    import csv
    w._w = csv.DictWriter(w._f, fieldnames=w.columns)
    with pytest.raises(OSError) as e:
        w.write({"index": 0})
    assert e.value.filename == str(tmp_path / "results.csv")
    assert "No space left on device" in str(e.value) and "--resume" in str(e.value)


@pytest.fixture
def small_disk(tmp_path):
    """A 48 KiB tmpfs (root only, and where mounts are allowed), unmounted after."""
    where = tmp_path / f"small-{uuid.uuid4().hex[:6]}"
    where.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=48k", "tmpfs", str(where)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip()[:80]})")
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], capture_output=True)


def test_a_full_disk_while_publishing_names_the_output_and_publishes_nothing(small_disk):
    """A run whose outputs do not fit names the output (not the staging
    folder it was writing in), publishes none of them, keeps the earlier
    run's, and leaves no staging folder."""
    out = small_disk / "run"
    with published(str(out), "summary.json", ("summary.json", "big.bin")) as stage:
        with atomic_write(stage("summary.json")) as f:
            f.write("first")
    with pytest.raises(OSError) as e:
        with published(str(out), "summary.json", ("summary.json", "big.bin")) as stage:
            with atomic_write(stage("big.bin"), "wb") as f:
                f.write(b"x" * 200_000)
            with atomic_write(stage("summary.json")) as f:
                f.write("second")
    assert e.value.filename == str(out / "big.bin")
    assert "none of this run's outputs was published" in str(e.value)
    assert sorted(os.listdir(out)) == ["summary.json"]
    assert (out / "summary.json").read_text() == "first"


def test_a_full_disk_under_simulate_is_one_line_naming_the_output(small_disk):
    r = _command("gree_drake.simulate", "--duration", "0.3", "--out",
                 str(small_disk / "o"), "--quiet")
    assert r.returncode == 2
    assert r.stderr.startswith(f"error: {small_disk / 'o'}/"), r.stderr
    assert "No space left on device: none of this run's outputs was published" in r.stderr
    assert not [n for n in os.listdir(small_disk / "o") if not n.startswith(".")]


def test_an_lqg_the_plants_conditioning_defeats_names_the_parameters(tmp_path):
    """The realistic scenario's sampled LQG on a near-massless rotor
    (I1 = 1e-7, l1 = 0, m1 = 1e-3) was an internal error (AssertionError);
    then a refusal blaming l0 alone. It names the inertia too, before any
    simulation."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text("params:\n  mass:\n    I1: 1.0e-7\n    l1: 0\n    m1: 1.0e-3\n")
    r = _command("gree_drake.simulate", "--scenario", "realistic", "--config", str(cfg),
                 "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "design: the Kalman filter's Riccati solution is too badly conditioned" in r.stderr
    assert "params.mass.I1" in r.stderr and "params.mass.l0" in r.stderr
    assert not (tmp_path / "o" / "summary.json").exists()
