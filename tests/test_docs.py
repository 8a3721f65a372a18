"""The documentation site builds with Sphinx, warnings as errors, and its
API reference covers every public module of the package."""
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

pytest.importorskip("sphinx", reason="the docs extra: pip install '.[docs]'")


def test_the_docs_build_with_warnings_as_errors(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q", "-b", "html",
         os.path.join(ROOT, "docs"), str(tmp_path / "html")],
        capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-4000:]
    page = (tmp_path / "html" / "api" / "diagram.html").read_text(encoding="utf-8")
    assert "build_gree_diagram" in page and "connect_elevation" in page
    assert (tmp_path / "html" / "notebooks" / "02_linear_design.html").exists()
    # the API pages document the package, not Drake's inherited API again,
    # with its classes by their names and each concept once
    api = {f: (tmp_path / "html" / "api" / f).read_text(encoding="utf-8")
           for f in os.listdir(tmp_path / "html" / "api") if f.endswith(".html")}
    text = "".join(api.values())
    assert "𝓣" not in text and "ToAutoDiffXd" not in text and "ToScalarType" not in text
    assert 'id="gree_drake.blocks.rotor.Rotor"' in api["blocks.html"]
    assert text.count('id="gree_drake.analysis.lqg_design.LqgWeights"') == 1
    assert 'id="gree_drake.analysis.sampled.LqgWeights"' not in text
    assert "SymbolicVectorSystem``s" not in text


def test_every_module_is_in_the_api_reference():
    text = "".join(open(os.path.join(ROOT, "docs", "api", f), encoding="utf-8").read()
                   for f in os.listdir(os.path.join(ROOT, "docs", "api")))
    missing = []
    for folder, _, files in os.walk(os.path.join(ROOT, "gree_drake")):
        for f in files:
            if f.endswith(".py") and f != "__init__.py" and f != "__main__.py":
                rel = os.path.relpath(os.path.join(folder, f), ROOT)[:-3]
                name = rel.replace(os.sep, ".")
                if f".. automodule:: {name}\n" not in text:
                    missing.append(name)
    assert not missing, f"not in docs/api: {missing}"
