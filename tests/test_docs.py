"""The documentation site builds with Sphinx, warnings as errors: each
notebook page shows the notebook's outputs, its figures among them, and the
README's user sections are on it; its API reference covers every public
module of the package."""
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

pytest.importorskip("sphinx", reason="the docs extra: pip install '.[docs]'")
jupyter_cache = pytest.importorskip("jupyter_cache", reason="the docs extra")


def _primed_cache(folder):
    """A jupyter-cache holding each notebook as the suite ran it, so that
    the build (the site's own configuration, cached execution) shows those
    outputs and runs no notebook a second time."""
    from jupyter_cache.base import CacheBundleIn
    from notebook_run import NOTEBOOKS, executed
    cache = jupyter_cache.get_cache(str(folder))
    for path in NOTEBOOKS:
        cache.cache_notebook_bundle(CacheBundleIn(executed(path), path), check_validity=False)
    return cache


def test_the_docs_build_with_warnings_as_errors(tmp_path):
    from notebook_run import NOTEBOOKS
    cache = _primed_cache(tmp_path / "jupyter_cache")
    primed = {r.pk for r in cache.list_cache_records()}
    out = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q", "-b", "html",
         "-D", f"nb_execution_cache_path={tmp_path / 'jupyter_cache'}",
         os.path.join(ROOT, "docs"), str(tmp_path / "html")],
        capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-4000:]
    # every notebook page shows its figures, from the suite's own run
    # none run again (a run would replace its record by a new one)
    assert {r.pk for r in cache.list_cache_records()} == primed and len(primed) == len(NOTEBOOKS)
    for path in NOTEBOOKS:
        name = os.path.basename(path)[:-len(".ipynb")]
        page = (tmp_path / "html" / "notebooks" / f"{name}.html").read_text(encoding="utf-8")
        assert "<img" in page and "cell_output" in page, f"{name}: no outputs on its page"
    use = (tmp_path / "html" / "use.html").read_text(encoding="utf-8")
    for section in ("Exit codes", "A GREE in your own diagram", "On a real antenna",
                    "elevation_acceleration", 'href="faults.html"'):
        assert section in use, f"use.html lacks {section!r}"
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
