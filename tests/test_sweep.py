"""Sweeps on dask.distributed (issue 15): the spec's checks, reproducible
samples, rows as they finish, resume, failure isolation and the clusters."""
import csv
import json
import os
import socket
import subprocess
import sys
import time

import pytest

from gree_drake.sweeps.engine import connect, run_sample, run_sweep
from gree_drake.sweeps.results import SweepResults, read_rows, wilson
from gree_drake.sweeps.spec import spec_from_mapping

SMALL = {"scenario": "paper", "samples": 4, "seed": 11, "settings": {"duration": 0.05},
         "vary": {"params.mass.I1": {"relative_normal": 0.05},
                  "params.friction.Tc": {"relative_uniform": 0.2},
                  "vibration.synthetic.seed": {"integers": [0, 1000]},
                  "controller.f_hz": {"grid": [[0.01, 300, 300], [0.01, 500, 500]]}}}


def _spec(**changes):
    data = json.loads(json.dumps(SMALL))
    data.update(changes)
    return data


@pytest.fixture(scope="module")
def cluster():
    from distributed import Client, LocalCluster
    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                     dashboard_address=":0")
    client = Client(c)
    yield client
    client.close()
    c.close()


@pytest.mark.parametrize("change, message", [
    ({"vary": {"params.mass.I9": {"relative_normal": 0.1}}},
     r"^vary\.params\.mass\.I9: unknown field \(allowed: params\.mass\.I1, "),
    ({"vary": {"params.mass.I1": {"relative_normal": -0.1}}},
     r"^vary\.params\.mass\.I1\.relative_normal: the spread must be a number >= 0"),
    ({"vary": {"params.mass.I1": {"relative_uniform": -0.2}}},
     r"^vary\.params\.mass\.I1\.relative_uniform: the spread must be"),
    ({"vary": {"params.mass.I1": {"normal": [1.0, -1.0]}}}, r"^vary\.params\.mass\.I1\.normal: "),
    ({"vary": {"params.mass.I1": {"uniform": [2.0, 1.0]}}}, r"needs lo < hi"),
    ({"vary": {"params.mass.I1": {"gamma": 1.0}}}, r"unknown distribution 'gamma'"),
    ({"vary": {"controller.f_hz": {"grid": [[0.01, 300, 300], [0.01, -5, 500]]}}},
     r"^vary\.controller\.f_hz\.grid\[1\]: "),
    ({"vary": {"model.friction": {"choice": ["hybrid", "sticky"]}}},
     r"^vary\.model\.friction\.choice\[1\]: "),
    ({"samples": 0}, r"^samples: must be a whole number >= 1"),
    ({"samples": -3}, r"^samples: "),
    ({"seed": 1.5}, r"^seed: "),
    ({"scenario": "nope"}, r"^scenario: unknown 'nope'"),
    ({"threshold_mdeg": 0}, r"^threshold_mdeg: "),
    ({"metric": "speed"}, r"^metric: unknown 'speed'"),
    ({"design": "exact"}, r"^design: unknown 'exact' \(one of nominal, drawn\)"),
    ({"settings": {"duraton": 1.0}}, r"^settings\.duraton"),
    ({"vary": {"vibration.synthetic.seed": {"integers": [0, 1e30]}}},
     r"^vary\.vibration\.synthetic\.seed\.integers: lo and hi must be whole numbers within"),
])
def test_bad_specs_are_refused_by_field(change, message):
    with pytest.raises(ValueError, match=message):
        spec_from_mapping(_spec(**change))


def test_a_sample_is_the_same_drawn_alone_or_in_any_sweep():
    a = spec_from_mapping(_spec())
    b = spec_from_mapping(_spec(samples=40))
    for i in range(4):
        assert a.draw(i) == b.draw(i)
    assert a.draw(0) != a.draw(1)
    assert [a.draw(i)["controller.f_hz"][1] for i in range(4)] == [300, 500, 300, 500]
    assert a.scenario_for(1).controller.f_hz == [0.01, 500, 500]
    with pytest.raises(ValueError, match=r"^index: must be in 0\.\.3"):
        a.draw(4)


def test_wilson_interval():
    lo, hi = wilson(95, 100)
    assert lo == pytest.approx(0.8882, abs=1e-3) and hi == pytest.approx(0.9785, abs=1e-3)
    assert wilson(0, 10)[0] == pytest.approx(0.0, abs=1e-12)
    assert wilson(10, 10)[1] == pytest.approx(1.0, abs=1e-12)


def _rows(out):
    with open(os.path.join(out, "results.csv"), newline="") as f:
        rows = sorted(csv.DictReader(f), key=lambda r: int(r["index"]))
    for r in rows:
        r.pop("wall_time_s")
    return rows


def test_two_workers_give_the_rows_one_worker_gives(tmp_path, cluster):
    spec = spec_from_mapping(_spec())
    calls = []
    s2 = run_sweep(spec, str(tmp_path / "two"), client=cluster,
                   progress=lambda *a: calls.append(a))
    # done / failed / running / queued / ETA after each sample
    assert [c[0] for c in calls] == [1, 2, 3, 4] and all(c[1] == 0 for c in calls)
    assert all(c[2] + c[3] == 4 - c[0] and c[2] <= 2 and c[4] >= 0 for c in calls)
    row0 = run_sample(spec.to_plain(), 2)
    assert s2["count_by_status"]["ok"] == 4 and s2["finished"] == 4
    one = _rows(str(tmp_path / "two"))
    # the same samples, computed one at a time here, read the same
    assert float(one[2]["peak_error_mdeg"]) == pytest.approx(row0["peak_error_mdeg"], rel=1e-12)
    s1 = run_sweep(spec, str(tmp_path / "one"), workers=1)
    assert _rows(str(tmp_path / "one")) == one
    for name in ("results.parquet", "summary.json", "sweep.png"):
        assert os.path.getsize(tmp_path / "two" / name) > 0
    assert s1["percentiles"] == s2["percentiles"]
    assert s2["versions"]["drake"] and s2["spec"]["seed"] == 11


def test_resume_runs_only_the_missing_samples(tmp_path, cluster):
    out = str(tmp_path / "r")
    spec = spec_from_mapping(_spec())
    run_sweep(spec, out, client=cluster)
    path = os.path.join(out, "results.csv")
    lines = open(path).read().splitlines()
    kept = [lines[0]] + [ln for ln in lines[1:] if not ln.startswith(("1,", "3,"))]
    open(path, "w").write("\n".join(kept) + "\n")          # as if stopped after two rows
    before = {r["index"]: r["wall_time_s"] for r in read_rows(out, list(spec.vary))}
    assert sorted(before) == [0, 2]
    s = run_sweep(spec, out, resume=True, client=cluster)
    after = read_rows(out, list(spec.vary))
    assert [r["index"] for r in after] == [0, 1, 2, 3] and s["finished"] == 4
    assert {r["index"]: r["wall_time_s"] for r in after if r["index"] in before} == before
    loaded = SweepResults.from_dir(out)          # a finished sweep read back, as run_sweep gave it
    assert loaded == dict(s) and loaded.rows == after
    with pytest.raises(ValueError, match="holds no summary.json"):
        SweepResults.from_dir(str(tmp_path / "nothing"))
    with pytest.raises(ValueError, match=r"^--out: .* already holds results\.csv"):
        run_sweep(spec, out, client=cluster)
    with pytest.raises(ValueError, match=r"^--resume: .* holds the rows of another spec"):
        run_sweep(spec_from_mapping(_spec(seed=12)), out, resume=True, client=cluster)


def test_a_resume_with_nothing_missing_runs_nothing_and_more_samples_extend(tmp_path):
    """No cluster is needed when every sample is there (a client of None and
    no workers: nothing is started); raising ``samples`` runs only the new
    ones, whose draws are those the larger spec would have made."""
    out = str(tmp_path / "x")
    spec = spec_from_mapping(_spec())
    run_sweep(spec, out, workers=1)
    first = read_rows(out, list(spec.vary))
    s = run_sweep(spec, out, resume=True, scheduler="tcp://127.0.0.1:9")   # never contacted
    assert s["finished"] == 4 and read_rows(out, list(spec.vary)) == first
    bigger = spec_from_mapping(_spec(samples=6))
    s = run_sweep(bigger, out, resume=True, workers=1)
    rows = read_rows(out, list(spec.vary))
    assert s["finished"] == s["samples"] == 6 and rows[:4] == first
    assert all(rows[i][f"vary.{k}"] == v for i in (4, 5) for k, v in bigger.draw(i).items())
    with pytest.raises(ValueError, match=r"^samples: 3 is fewer than the 6"):
        run_sweep(spec_from_mapping(_spec(samples=3)), out, resume=True, workers=1)


def test_a_failing_sample_is_a_row_not_a_crashed_sweep(tmp_path, cluster):
    """The report's PID on the full model diverges: a ``diverged`` row with
    the monitor's message; a wall budget is a ``wall_budget`` row; the rest
    run, and a failed sample counts against the yield."""
    spec = spec_from_mapping(_spec(samples=4, settings={  # error-controlled: the run
        "duration": 0.3, "fixed_step": False, "max_step": 1e-3}, vary={  # diverges by physics
        "model.fidelity": {"grid": ["reduced", "full"]},
        "settings.max_wall_seconds": {"grid": [60.0, 1e-6]}}))
    s = run_sweep(spec, str(tmp_path / "f"), client=cluster)
    rows = read_rows(str(tmp_path / "f"), list(spec.vary))
    assert s["finished"] == 4 and sum(s["count_by_status"].values()) == 4
    want = {("reduced", 60.0): "ok", ("full", 60.0): "diverged",
            ("reduced", 1e-6): "wall_budget", ("full", 1e-6): "wall_budget"}
    for r in rows:
        key = (r["vary.model.fidelity"], r["vary.settings.max_wall_seconds"])
        assert r["status"] == want[key], r
        assert (r["message"] is None) == (r["status"] == "ok"), r
    diverged = next(r for r in rows if r["status"] == "diverged")
    assert "exceeds the bound" in diverged["message"] and diverged["simulated_s"] < 0.3
    assert s["yield"]["of"] == 4 and s["yield"]["passed"] <= 1


def test_a_sample_that_raises_is_an_error_row(monkeypatch):
    """A bug or an unforeseen failure in a sample: an ``error`` row with the
    exception's type and message, its wall time, no figures. A chattering
    drive keeps its own status (``saturated``)."""
    from gree_drake.simulation.settings import SimulationDivergedError
    from gree_drake.sweeps import engine

    def boom(sc, **kw):
        raise RuntimeError("boom")
    monkeypatch.setattr(engine, "run_scenario", boom)
    row = run_sample(spec_from_mapping(_spec()).to_plain(), 1)
    assert row["status"] == "error" and row["message"] == "RuntimeError: boom"
    assert row["peak_error_mdeg"] is None and row["wall_time_s"] >= 0
    assert row["vary.controller.f_hz"] == [0.01, 500, 500]

    def chatter(sc, **kw):
        raise SimulationDivergedError("drive chatters", reason="saturated")
    monkeypatch.setattr(engine, "run_scenario", chatter)
    row = run_sample(spec_from_mapping(_spec()).to_plain(), 0)
    assert row["status"] == "saturated" and row["message"] == "drive chatters"


def test_a_draw_the_scenario_refuses_is_bad_input_before_anything_runs(tmp_path):
    """``normal`` on an inertia can draw a negative one: refused naming the
    field, the sample and the value, before a cluster is asked for (the
    scheduler here does not exist) and before the folder is written."""
    spec = spec_from_mapping(_spec(samples=6, vary={
        "params.mass.I1": {"normal": [0.0128, 0.02]}}))
    bad = [i for i in range(6) if spec.draw(i)["params.mass.I1"] <= 0]
    assert bad, "the seed draws no negative inertia: pick another"
    out = tmp_path / "never"
    with pytest.raises(ValueError, match=rf"^vary\.params\.mass\.I1: sample {bad[0]} "
                                         r"draws -[0-9.e-]+, which the scenario refuses "
                                         r"\(params\.mass\.I1: "):
        run_sweep(spec, str(out), scheduler=f"tcp://127.0.0.1:{_free_port()}")
    assert not out.exists()
    good = [i for i in range(6) if i not in bad]
    spec.check_draws(good)                     # the others are fine
    with pytest.raises(ValueError, match=r"^vary\.params\.mass\.I1: sample "):
        spec.check_draws()


def test_drawn_values_read_back_as_the_same_type(tmp_path):
    """Booleans, text, lists, whole and real numbers survive results.csv
    (``--resume`` mixes read-back rows with fresh ones) and parquet keeps a
    column of one kind native."""
    import pyarrow.parquet as pq

    from gree_drake.sweeps.results import write_parquet
    from gree_drake.sweeps.rows import RowWriter
    fields = ["settings.fixed_step", "model.friction", "controller.f_hz",
              "vibration.synthetic.seed", "params.mass.I1", "mixed"]
    rows = [{"index": i, "status": "ok", "vary.settings.fixed_step": i == 0,
             "vary.model.friction": ["hybrid", "dahl"][i], "vary.controller.f_hz": [0.01, 300, 300],
             "vary.vibration.synthetic.seed": 7 + i, "vary.params.mass.I1": 0.0128 * (1 + i),
             "vary.mixed": ["1", 1][i]} for i in range(2)]
    w = RowWriter(str(tmp_path), fields)
    for r in rows:
        w.write(r)
    w.close()
    back = read_rows(str(tmp_path), fields)
    for r, b in zip(rows, back):
        for k in r:
            if k.startswith("vary."):
                assert b[k] == r[k] and type(b[k]) is type(r[k]), (k, b[k])
    write_parquet(str(tmp_path / "results.parquet"), back + [dict(back[0], index=2)], fields)
    t = pq.read_table(str(tmp_path / "results.parquet")).to_pydict()
    assert t["vary.settings.fixed_step"] == [True, False, True]
    assert t["vary.vibration.synthetic.seed"] == [7, 8, 7]
    assert t["vary.controller.f_hz"][0] == "[0.01, 300, 300]"
    assert t["vary.mixed"] == ['"1"', "1", '"1"']


def test_two_sweeps_with_one_seed_on_one_scheduler_keep_their_own_results(tmp_path,
                                                                          cluster):
    """Dask shares a result between tasks of the same key: the keys carry
    the spec's digest, so two sweeps at once that differ only in their
    duration each get their own samples."""
    import threading
    specs = {d: spec_from_mapping(_spec(samples=2, settings={"duration": d}))
             for d in (0.05, 0.1)}
    got = {}
    threads = [threading.Thread(target=lambda d=d: got.update({d: run_sweep(
        specs[d], str(tmp_path / str(d)), client=cluster)})) for d in specs]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=600)
    for d in specs:
        rows = read_rows(str(tmp_path / str(d)), list(SMALL["vary"]))
        assert [r["simulated_s"] for r in rows] == pytest.approx([d, d]), d


def test_a_scheduler_that_does_not_answer_is_bad_input():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]          # nothing listens here once closed
    with pytest.raises(ValueError, match=r"^--scheduler: no dask scheduler answers at"):
        connect(f"tcp://127.0.0.1:{port}", timeout=3.0)


def test_workers_with_a_scheduler_is_refused():
    with pytest.raises(ValueError, match=r"^--workers: sizes a local cluster; with "
                                         r"--scheduler"):
        connect("tcp://127.0.0.1:1", workers=2)


def test_a_sweep_stopped_before_any_sample_has_no_interval(tmp_path):
    """Nothing finished: summary.json is plain JSON with no interval (not
    NaN), the figure still drawn."""
    from gree_drake.sweeps.engine import finish
    spec = spec_from_mapping(_spec())
    s = finish(spec, str(tmp_path), [])
    got = json.loads((tmp_path / "summary.json").read_text(),
                     parse_constant=lambda c: pytest.fail(f"{c} in summary.json"))
    assert got["yield"]["ci95"] is None and s["missing"] == 4 and s["finished"] == 0
    assert os.path.getsize(tmp_path / "sweep.png") > 0


def test_a_scheduler_without_workers_is_bad_input():
    """A scheduler that answers but has no worker would leave the sweep
    waiting forever: refused after the timeout, naming the remedy."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    p = subprocess.Popen([os.path.join(os.path.dirname(sys.executable), "dask"), "scheduler",
                          "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with pytest.raises(ValueError, match=r"^--scheduler: the scheduler at .* has no "
                                             r"workers .*dask worker"):
            connect(addr, timeout=8.0)
    finally:
        p.terminate()
        p.wait(timeout=30)


def test_the_command_line(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(json.dumps(_spec(samples=2)))
    run = [sys.executable, "-m", "gree_drake.sweep", str(spec)]
    out = tmp_path / "o"
    got = subprocess.run(run + ["--only", "1", "--out", str(out)], capture_output=True,
                         text=True, timeout=300)
    assert got.returncode == 0, got.stderr
    assert "f_hz" in got.stdout and "status: ok" in got.stdout
    for name in ("summary.json", "timeseries.csv", "config.yaml", "response.png"):
        assert (out / "sample_1" / name).stat().st_size > 0, name
    s = json.loads((out / "sample_1" / "summary.json").read_text())
    row = {k.split(": ")[0]: k.split(": ", 1)[1] for k in got.stdout.splitlines()
           if k.startswith("peak_error_mdeg: ")}
    assert float(row["peak_error_mdeg"]) == s["peak_error_mdeg"]
    assert "designed on the nominal ones" in got.stdout       # I1 and Tc are drawn
    bad = tmp_path / "bad.yaml"
    bad.write_text(json.dumps(_spec(vary={"params.mass.nope": {"normal": [0, 1]}})))
    got = subprocess.run([sys.executable, "-m", "gree_drake.sweep", str(bad)],
                         capture_output=True, text=True, timeout=300)
    assert got.returncode == 2 and got.stderr.startswith("error: vary.params.mass.nope")
    assert "Traceback" not in got.stderr
    got = subprocess.run(run + ["--only", "5", "--out", str(out)], capture_output=True,
                         text=True, timeout=300)
    assert got.returncode == 2 and "--only: must be in 0..1" in got.stderr


def _free_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_a_scheduler_and_two_workers_started_as_processes(tmp_path):
    """As the README shows: ``dask scheduler`` and two ``dask worker`` processes,
    and the sweep command with ``--scheduler``."""
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    bindir = os.path.dirname(sys.executable)
    procs = [subprocess.Popen([os.path.join(bindir, "dask"), "scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        time.sleep(3)
        for _ in range(2):
            procs.append(subprocess.Popen(
                [os.path.join(bindir, "dask"), "worker", addr, "--nthreads", "1",
                 "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        spec = tmp_path / "spec.yaml"
        spec.write_text(json.dumps(_spec()))
        got = subprocess.run([sys.executable, "-m", "gree_drake.sweep", str(spec), "--out",
                              str(tmp_path / "o"), "--scheduler", addr],
                             capture_output=True, text=True, timeout=600)
        assert got.returncode == 0, got.stderr
        assert "4 of 4 samples: ok 4" in got.stdout
        s = json.loads((tmp_path / "o" / "summary.json").read_text())
        assert s["count_by_status"]["ok"] == 4
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            p.wait(timeout=30)


def test_ctrl_c_keeps_the_finished_rows(tmp_path):
    """SIGINT mid-sweep: exit 130, the rows finished so far in results.csv and
    summarized, the rest missing (``--resume`` would run them)."""
    import signal
    spec = tmp_path / "spec.yaml"
    spec.write_text(json.dumps(_spec(samples=40, settings={"duration": 0.3})))
    out = tmp_path / "o"
    p = subprocess.Popen([sys.executable, "-m", "gree_drake.sweep", str(spec), "--out", str(out),
                          "--workers", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    csv_path = out / "results.csv"
    deadline = time.time() + 300
    while time.time() < deadline:
        if csv_path.exists() and len(csv_path.read_text().splitlines()) >= 3:
            break
        time.sleep(0.2)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    rows = read_rows(str(out), list(SMALL["vary"]))
    assert 2 <= len(rows) < 40
    s = json.loads((out / "summary.json").read_text())
    assert s["finished"] == len(rows) and s["missing"] == 40 - len(rows)


def _exit_now():
    os._exit(1)


def test_a_worker_lost_mid_sample_is_retried(tmp_path):
    """A worker process killed while it simulates: its nanny restarts it, the
    scheduler reruns the sample, and every row is ``ok``."""
    import threading

    from distributed import Client, LocalCluster
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0")
    client = Client(cluster)
    try:
        spec = spec_from_mapping(_spec(samples=6, settings={"duration": 0.5}))
        got = {}
        th = threading.Thread(target=lambda: got.update(
            s=run_sweep(spec, str(tmp_path / "k"), client=client)))
        th.start()
        busy, deadline = [], time.time() + 120
        while not busy and time.time() < deadline:
            busy = [w for w, keys in client.processing().items() if keys]
            time.sleep(0.05)
        assert busy, "no sample started"
        time.sleep(0.5)                                    # mid-sample
        try:
            client.run(_exit_now, workers=busy[:1])
        except Exception:                                  # the worker died answering
            pass
        th.join(timeout=600)
        assert not th.is_alive()
        assert got["s"]["count_by_status"]["ok"] == 6, got["s"]["count_by_status"]
        assert busy[0] not in client.scheduler_info()["workers"]   # it was lost
    finally:
        client.close()
        cluster.close()


def test_two_grids_form_their_cartesian_product_in_order():
    import itertools
    f_hz = [[0.01, 300, 300], [0.01, 500, 500], [0.01, 400, 400]]
    spec = spec_from_mapping(_spec(samples=13, vary={
        "controller.f_hz": {"grid": f_hz}, "model.friction": {"grid": ["hybrid", "dahl"]}}))
    want = list(itertools.product(f_hz, ["hybrid", "dahl"]))
    assert spec.grid_size() == 6
    for i in range(13):
        d = spec.draw(i)
        assert (d["controller.f_hz"], d["model.friction"]) == want[i % 6], i


def test_the_example_sweep_gives_the_figures_docs_sweeps_quotes(tmp_path, cluster):
    """``docs/sweep_example.yaml`` as docs/sweeps.md quotes it: 40 ok, readout
    error peak p50 / p95 / p99, the yield 40 / 40 with its interval, and the
    sensitivity: the crossover grid moves the error by 0.46 mdeg; within
    each crossover the bearing's Coulomb torque is the consistent factor,
    with an effect under 0.001 mdeg."""
    from gree_drake.sweeps.spec import load_spec
    spec = load_spec(os.path.join(os.path.dirname(__file__), "..", "docs", "sweep_example.yaml"))
    s = run_sweep(spec, str(tmp_path / "ex"), client=cluster)
    assert s["count_by_status"]["ok"] == 40
    p = s["percentiles"]["readout_error_peak_mdeg"]
    assert [round(p[k], 3) for k in ("p50", "p95", "p99")] == SWEEPS_DOC_PERCENTILES
    with open(os.path.join(os.path.dirname(__file__), "..", "docs", "sweeps.md")) as f:
        page = " ".join(f.read().split())
    assert "p50 / p95 / p99 " + " / ".join(f"{v:.3f}" for v in SWEEPS_DOC_PERCENTILES) in page
    assert (s["yield"]["passed"], s["yield"]["of"]) == (40, 40)
    assert [round(c, 3) for c in s["yield"]["ci95"]] == [0.912, 1.0]
    sens = s["sensitivity"]
    f_hz, tc = sens["controller.f_hz"], sens["params.friction.Tc"]
    assert f_hz["by"] == "entry" and not f_hz["within_grid"]
    assert f_hz["effect_mdeg"] == pytest.approx(-0.46, abs=0.01)      # 500 Hz: less error
    assert tc["within_grid"] and tc["rank_correlation"] > 0.9
    assert abs(tc["effect_mdeg"]) < 1e-3
    assert max(sens, key=lambda f: abs(sens[f]["effect_mdeg"])) == "controller.f_hz"
    # docs/figures/sweep.png is this sweep's figure, current
    from gree_drake.figures import fingerprint, same_data, saved_fingerprint
    shown = saved_fingerprint(os.path.join(os.path.dirname(__file__), "..", "docs", "figures",
                                           "sweep.png"))
    assert shown is not None and same_data(shown, fingerprint(s.plot())), (
        "docs/figures/sweep.png is stale: python -m gree_drake.sweep docs/sweep_example.yaml "
        "--out sweep_out, then copy sweep_out/sweep.png")


#: The figures docs/sweeps.md quotes for docs/sweep_example.yaml (mdeg).
SWEEPS_DOC_PERCENTILES = [0.494, 0.727, 0.727]


def test_sensitivity_within_grid_groups_removes_a_grids_confounding():
    """A field with no effect that happens to differ between two grid groups
    reads as correlated overall, not within each group; the effect is the
    upper half's median less the lower half's."""
    from gree_drake.sweeps.results import sensitivity
    rows = [{"index": i, "status": "ok", "vary.g": ["a", "b"][i // 10],
             "vary.x": float(i), "vary.z": float((7 * i) % 10),
             "m": (10.0 if i >= 10 else 0.0) + 0.1 * ((7 * i) % 10)} for i in range(20)]
    pooled = sensitivity(rows, "m", ["x", "z", "g"])
    within = sensitivity(rows, "m", ["x", "z", "g"], grid_fields=["g"])
    assert pooled["x"]["rank_correlation"] > 0.5 and pooled["x"]["effect_mdeg"] > 5
    assert abs(within["x"]["rank_correlation"]) < 0.5 and abs(within["x"]["effect_mdeg"]) < 0.5
    assert within["z"]["rank_correlation"] == pytest.approx(1.0)
    assert within["z"]["effect_mdeg"] == pytest.approx(0.5)
    assert within["g"]["by"] == "entry" and within["g"]["effect_mdeg"] == pytest.approx(10.0, abs=0.5)


def test_the_controller_is_designed_on_the_nominal_parts_unless_told():
    """A tolerance study: the sample's plant has its drawn inertia, its
    controller the design made from the nominal one (Eq. 12's gains do not
    know the part); a grid entry is a design alternative, designed for.
    ``design: drawn`` designs on the sample's own parameters, and the two
    differ."""
    from gree_drake.simulation.scenarios import run_scenario
    data = _spec(samples=2, vary={"params.mass.I1": {"relative_normal": 0.3},
                                  "params.accelerometer.SF": {"grid": [287.0, 300.0]}})
    spec = spec_from_mapping(data)
    base = spec.base()["params"]
    for i in range(2):
        drawn = spec.draw(i)
        dp, sc = spec.design_params(i), spec.scenario_for(i)
        assert dp.mass.I1 == base["mass"]["I1"] != sc.params.mass.I1
        assert dp.accelerometer.SF == drawn["params.accelerometer.SF"] == sc.params.accelerometer.SF
    nominal = run_sample(spec.to_plain(), 1)
    by_hand = run_scenario(spec.scenario_for(1), design_params=spec.design_params(1)).summary
    assert nominal["peak_error_mdeg"] == by_hand["peak_error_mdeg"]
    drawn = spec_from_mapping(dict(data, design="drawn"))
    assert drawn.design_params(1) is None
    own = run_sample(drawn.to_plain(), 1)
    assert own["status"] == nominal["status"] == "ok"
    assert own["peak_error_mdeg"] != pytest.approx(nominal["peak_error_mdeg"], rel=1e-6)


def test_the_tolerance_study_spec_is_the_robustness_analysis_tolerances():
    """``docs/sweep_tolerance.yaml`` (``benchmarks/tolerance_sweep.py``, the
    README's tolerance figures) varies exactly the parameters the linear
    robustness analysis draws, by the same +/-10 %, and every draw builds."""
    from gree_drake.analysis.lqg_studies import TOLERANCED
    from gree_drake.sweeps.spec import load_spec
    spec = load_spec(os.path.join(os.path.dirname(__file__), "..", "docs",
                                  "sweep_tolerance.yaml"))
    assert set(spec.vary) == {f"params.{g}.{n}" for g, n in TOLERANCED}
    assert all(v == {"relative_uniform": 0.1} for v in spec.vary.values())
    assert spec.design == "nominal" and spec.scenario == "realistic"
    spec.check_draws()


class _Workers:
    """A stand-in client: what ``client.run(versions)`` returns, by worker."""

    def __init__(self, answers):
        self.answers = answers

    def run(self, function, on_error="raise"):
        return self.answers


def test_workers_must_run_the_same_gree_drake_and_drake(cluster):
    """A cluster's workers checked before a sweep: the real ones pass; one
    without the package, or with another drake, is refused by name."""
    from gree_drake.sweeps.engine import check_workers, versions
    check_workers(cluster)
    here = versions()
    check_workers(_Workers({"tcp://a": dict(here), "tcp://b": dict(here)}))
    with pytest.raises(ValueError, match=r"^--scheduler: worker tcp://b cannot run gree-drake "
                                         r"\(ModuleNotFoundError: .*\); install it there"):
        check_workers(_Workers({"tcp://a": here, "tcp://b": ModuleNotFoundError("gree_drake")}))
    with pytest.raises(ValueError, match=r"^--scheduler: worker tcp://a runs .*'drake': '0\.1'"):
        check_workers(_Workers({"tcp://a": dict(here, drake="0.1")}))
    with pytest.raises(ValueError, match=r"^client: worker tcp://a runs "):   # a client passed in
        check_workers(_Workers({"tcp://a": dict(here, drake="0.1")}), where="client")
