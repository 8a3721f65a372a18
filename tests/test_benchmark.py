"""The benchmark runs (issue 8); it times nothing the suite asserts on."""
import importlib.util
import json
import os

import pytest

BENCH = os.path.join(os.path.dirname(__file__), "..", "benchmarks", "bench.py")


def test_benchmark_runs_and_matches_accuracy(tmp_path):
    spec = importlib.util.spec_from_file_location("bench", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = tmp_path / "bench.json"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    rows = {r["case"]: r for r in data["rows"]}
    assert "ours: Drake (paper, Dahl)" in rows
    pytest.importorskip("scipy")
    # the same equations: every integrator's error history within 1e-3 mdeg
    for name, r in rows.items():
        if "max_error_vs_reference_mdeg" in r:
            assert r["max_error_vs_reference_mdeg"] < 1e-3, name
