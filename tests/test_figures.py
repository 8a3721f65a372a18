"""Figures and results as a notebook user meets them: Figures returned (no
backend chosen, no file needed), Axes accepted, short reprs and HTML tables,
saved atomically."""
import os
import subprocess
import sys

import pytest
from matplotlib.figure import Figure

from gree_drake import build_gree_diagram, plots
from gree_drake.analysis import frequency_response, linearize, log_grid
from gree_drake.figures import save, subplots
from gree_drake.simulation.scenarios import run_scenario, scenario
from gree_drake.sweeps.results import SweepResults


@pytest.fixture(scope="module")
def result():
    sc = scenario("paper")
    sc.settings.duration = 0.05
    return run_scenario(sc)


@pytest.fixture(scope="module")
def response():
    return frequency_response(build_gree_diagram(), log_grid(0.1, 100.0, 30))


def test_a_run_plots_itself_and_reprs_in_a_line(result):
    fig = result.plot()
    assert isinstance(fig, Figure) and len(fig.axes) == 3        # two panels and a twin
    assert fig._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n"          # Jupyter shows it inline
    text = repr(result)
    assert len(text) < 400 and "peak error" in text and "\n" not in text
    table = result._repr_html_()
    assert "<table>" in table and "rms error" in table and "mdeg" in table


def test_a_run_draws_on_the_axes_given(result):
    fig, axes = subplots(2, 1, figsize=(4, 4))
    assert result.plot(axes=axes) is fig
    with pytest.raises(ValueError, match="axes: this figure has 2 panels"):
        result.plot(axes=axes[:1])


def test_frequency_responses_overlay_on_one_bode_plot(response):
    fig = response.plot()
    assert isinstance(fig, Figure) and len(fig.axes) == 2
    other = frequency_response(build_gree_diagram(), log_grid(0.1, 100.0, 30),
                               output_port="readout")
    assert other.plot(axes=fig.axes, label="readout") is fig
    assert len(fig.axes[0].lines) == 2
    text = repr(response)
    assert len(text) < 200 and "elevation -> elevation_error" in text and "Hz" in text
    assert "<table>" in response._repr_html_()


def test_a_linear_models_repr_is_short():
    text = repr(linearize(build_gree_diagram()))
    assert len(text) < 200 and "states" in text


def test_one_panel_study_figures_take_an_axes():
    fig, ax = subplots()
    assert plots.allan(ax=ax) is fig and ax.lines
    with pytest.raises(ValueError, match="ax: this figure has 2 panels"):
        subplots(2, 1, ax=ax)


def test_sweep_results_plot_and_repr():
    rows = [{"index": i, "status": "ok", "peak_error_mdeg": float(i), "vary.params.x": i}
            for i in range(6)]
    summary = {"samples": 6, "finished": 6, "count_by_status": {"ok": 6},
               "percentiles": {"peak_error_mdeg": {"p50": 2.5, "p95": 4.75, "p99": 4.95}},
               "yield": {"metric": "peak_error_mdeg", "threshold_mdeg": 3.0, "passed": 4,
                         "of": 6, "fraction": 4 / 6, "ci95": [0.3, 0.9]},
               "sensitivity": {"params.x": {"rank_correlation": 1.0, "effect_mdeg": 3.0,
                                            "by": "value", "within_grid": False}}}
    res = SweepResults(summary, rows)
    assert res["yield"]["passed"] == 4                      # still the summary dict
    fig = res.plot()
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    assert "4/6" in repr(res) and "<table>" in res._repr_html_()


def test_save_is_atomic_and_keeps_the_last_good_file(tmp_path, result):
    path = str(tmp_path / "r.png")
    save(result.plot(), path)
    good = open(path, "rb").read()
    assert good[:8] == b"\x89PNG\r\n\x1a\n"

    class Broken(Figure):
        def savefig(self, *a, **k):
            raise OSError("disk full")
    with pytest.raises(OSError, match="disk full"):
        save(Broken(), path)
    assert open(path, "rb").read() == good
    assert os.listdir(tmp_path) == ["r.png"]                 # no temporary left behind


def test_the_library_chooses_no_matplotlib_backend():
    code = ("import matplotlib\n"
            "from gree_drake import plots, build_gree_diagram\n"
            "from gree_drake.analysis import frequency_response\n"
            "import gree_drake.sweeps, gree_drake.simulate, gree_drake.sweep\n"
            "frequency_response(build_gree_diagram(), [1.0, 2.0]).plot()\n"
            "plots.allan()\n"
            "print(matplotlib.rcParams._get_backend_or_none())\n")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True).stdout.split()
    assert out[-1] == "None"


def test_atomic_files_keep_the_usual_permissions_and_refuse_a_bad_mode(tmp_path):
    """A new file gets 0666 less the umask (not mkstemp's 0600); a rewritten one
    keeps its own mode; ``mode`` other than w/wb is refused before anything is written."""
    import stat
    from gree_drake.files import atomic_write, write_json
    umask = os.umask(0o022)
    try:
        path = write_json(str(tmp_path / "a.json"), {"x": 1})
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o644
        os.chmod(path, 0o600)
        write_json(path, {"x": 2})
        assert stat.S_IMODE(os.stat(path).st_mode) == 0o600
        assert open(path).read() == '{\n  "x": 2\n}'
    finally:
        os.umask(umask)
    with pytest.raises(ValueError, match="mode: 'w' or 'wb'"):
        with atomic_write(str(tmp_path / "b.txt"), "a"):
            pass
    assert sorted(os.listdir(tmp_path)) == ["a.json"]


def _script(code: str) -> list:
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-1500:]
    return r.stdout.split()


def test_figures_are_pyplots_where_the_program_uses_pyplot():
    """After ``fr.plot()`` a script's ``plt.get_fignums()`` was [] (so
    ``plt.show()`` showed nothing, ``fig.show()`` raised): where the program
    has imported pyplot, the figures are pyplot's, and a figure the
    library only writes is closed after."""
    out = _script(
        "import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\n"
        "from gree_drake import build_gree_diagram, plots\n"
        "from gree_drake.analysis import frequency_response\n"
        "from gree_drake.figures import save\n"
        "fig = frequency_response(build_gree_diagram(), [1.0, 2.0]).plot()\n"
        "print(plt.get_fignums() == [fig.number], type(fig).__name__)\n"
        "import os, tempfile\n"
        "path = os.path.join(tempfile.mkdtemp(), 'allan.png')\n"
        "save(plots.allan(), path, close=True)\n"
        "print(plt.get_fignums() == [fig.number])\n")
    assert out == ["True", "Figure", "True"]


def test_figures_are_no_pyplots_in_a_kernel_or_without_pyplot():
    """Without pyplot the library does not import it (nor choose a backend);
    in a Jupyter kernel a figure is shown inline once, by its own repr, so
    pyplot does not hold it too (it would show twice)."""
    out = _script(
        "import sys, types\n"
        "from gree_drake import build_gree_diagram\n"
        "from gree_drake.analysis import frequency_response\n"
        "fr = frequency_response(build_gree_diagram(), [1.0, 2.0])\n"
        "fr.plot()\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
        "sys.modules['ipykernel'] = types.ModuleType('ipykernel')\n"
        "import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt\n"
        "fig = fr.plot()\n"
        "print(plt.get_fignums(), hasattr(fig, '_repr_png_'))\n")
    assert out == ["False", "[]", "True"]


def test_every_plot_takes_ax_as_python_control_does(result, response):
    """``fr.plot(ax=...)`` raised (it took ``axes=``); every ``plot``
    method takes either name, and refuses both at once."""
    fig, axes = subplots(2, 1)
    assert response.plot(ax=axes) is fig
    fig, axes = subplots(2, 1)
    assert result.plot(ax=axes) is fig
    with pytest.raises(ValueError, match="ax, axes: give the Axes once"):
        response.plot(axes=axes, ax=axes)
    with pytest.raises(ValueError, match="axes: this figure has 2 panels"):
        response.plot(ax=axes[0])


def test_results_have_a_dataframe_view_and_the_time_series_holds_the_vibration(result,
                                                                               tmp_path):
    """``to_pandas()``: the run's logs by signal name with time as the index,
    and a sweep's rows by sample index; ``timeseries.csv`` has the applied
    vibration's columns, which the plot and the signals had and it had not."""
    import csv
    import numpy as np
    from gree_drake.simulation.outputs import write_outputs
    df = result.to_pandas()
    assert df.index.name == "time" and list(df.index) == list(result.t)
    assert set(result.signals) | {"eps"} == set(df.columns)
    assert np.array_equal(df["vibration_ax"].to_numpy(), result.signals["vibration_ax"])
    write_outputs(result, str(tmp_path))
    with open(tmp_path / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    k = rows[0].index("vibration_ay_m_s2")
    assert np.array_equal(np.array([r[k] for r in rows[1:]], float),
                          result.signals["vibration_ay"])
    rows = [{"index": 2, "status": "ok", "m": 1.0}, {"index": 0, "status": "ok", "m": 2.0}]
    s = SweepResults({"yield": {}}, rows).to_pandas()
    assert list(s.index) == [0, 2] and list(s["m"]) == [2.0, 1.0]
    assert SweepResults({"yield": {}}, []).to_pandas().empty     # no sample finished
