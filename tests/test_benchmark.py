"""The benchmark runs (issue 8); it times nothing the suite asserts on."""
import importlib.util
import json
import os

import pytest

BENCH = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "bench.py")


def test_benchmark_runs_and_every_tool_matches_the_reference(tmp_path):
    spec = importlib.util.spec_from_file_location("bench", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = tmp_path / "bench.json"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    rows = {r["case"]: r for r in data["rows"]}
    assert "ours: Drake (paper, Dahl)" in rows
    pytest.importorskip("scipy")
    pytest.importorskip("control")
    # The same equations: a tool keeps its row only if some tolerance brings
    # its error history within 1e-3 mdeg of the Radau reference; our
    # tightest setting and each peer's tightest must be well inside it.
    for name in ("ours: Drake (paper, Dahl)", "ours, plain path (paper, Dahl)",
                 "scipy solve_ivp RK45", "scipy solve_ivp LSODA", "scipy solve_ivp Radau",
                 "python-control nlsys (LSODA)"):
        assert name in rows, name
        tightest = min(rows[name]["tried"],
                       key=lambda r: float(r["setting"].split()[-1]))
        assert tightest["max_error_vs_reference_mdeg"] < 1e-4, name
