"""The design summary: the docs' copies are the generator's output; figures; studies."""
import math
import os

import numpy as np
import pytest

from matplotlib.figure import Figure

from gree_drake.figures import save
from gree_drake import GreeParams
from gree_drake import design_report, design_summary, plots
from gree_drake.analysis import pid_studies as studies
from gree_drake.analysis.lqg_studies import tradeoff

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.parametrize("page, begin, end, generate", [
    ("findings.md", design_summary.BEGIN, design_summary.END, design_report.summary_markdown),
    ("lqg.md", design_summary.LQG_BEGIN, design_summary.LQG_END, design_report.lqg_markdown),
], ids=["design summary", "sampled LQG"])
def test_readme_blocks_are_the_generated_ones(page, begin, end, generate):
    with open(os.path.join(ROOT, "docs", page), encoding="utf-8") as f:
        readme = f.read()
    start = readme.index(begin)
    stop = readme.index(end) + len(end)
    assert readme[start:stop] == generate(), (
        f"a block of docs/{page} is stale: paste `python -m gree_drake.design_report --full`")


def test_mounting_offset_floor_is_l0_w2_over_g():
    """Within the loop's band the compensated GREE nulls the apparent tilt:
    |theta1/eps| = l0 w^2 cos(eps)/g (to 0.2 dB at 20 Hz)."""
    for eps0 in (0.0, 0.7):
        d = studies.mounting_offset_floor([0.1, 1.0], [20.0], elevation=eps0)
        assert d["response_db"][:, 0] == pytest.approx(d["floor_db"][:, 0], abs=0.2)
    w = 2 * math.pi * 20.0
    g = GreeParams().g
    l0 = studies.largest_mounting_offset(math.radians(1e-3), 0.01, 20.0, g)
    # independent: 1 mdeg = l0 w^2 A / g  ->  l0 = 1.745e-5 g / (w^2 0.01)
    assert l0 == pytest.approx(math.radians(1e-3) * g / (w * w * 0.01), rel=1e-12)
    assert l0 == pytest.approx(1.08e-6, abs=0.005e-6)


def test_lever_arm_sweep_needs_micrometres_without_compensation():
    d = studies.lever_arm_sweep([1e-3, 1e-5])
    assert d["none"][0] > -75.0 > d["none"][1] - 0.2      # 1 mm fails, 10 um ~ meets
    assert np.all(d["lever_arm"] < -79.0)


def test_figures_are_written(tmp_path):
    data = studies.fig11_data(studies.log_grid(1e-3, 5e3, 40))
    for name, fn, kw in (("fig11.png", plots.fig11, {"data": data}),
                         ("lever.png", plots.lever_arm,
                          {"data": studies.lever_arm_sweep([1e-4, 1e-2])}),
                         ("mount.png", plots.mounting_offset,
                          {"data": studies.mounting_offset_floor(
                              [0.0, 1.0], studies.log_grid(0.1, 10, 10))}),
                         ("lqg.png", plots.lqg_tradeoff,
                          {"rows": tradeoff(design_report.lqg_params(),
                                                    torque_noise=(1e-2, 1.0),
                                                    rho=(1e-6, 1e-4))})):
        fig = fn(**kw)
        assert isinstance(fig, Figure) and fig.axes
        path = save(fig, str(tmp_path / name))
        with open(path, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"
        assert os.path.getsize(path) > 10_000



@pytest.mark.parametrize("name, draw, dpi", design_report.DOCS_FIGURES,
                         ids=[n for n, _, _ in design_report.DOCS_FIGURES])
def test_the_docs_figures_are_current(name, draw, dpi):
    """Each figure in docs/figures is what the code draws now: its saved
    fingerprint (the data it shows) against a fresh drawing."""
    from gree_drake.figures import fingerprint, same_data, saved_fingerprint
    saved = saved_fingerprint(os.path.join(ROOT, "docs", "figures", name))
    assert saved is not None, f"docs/figures/{name}: not written by figures.save"
    assert same_data(saved, fingerprint(draw())), (
        f"docs/figures/{name} is stale: python -m gree_drake.design_report --plots docs/figures")


def test_every_figure_the_docs_show_is_generated():
    import re
    shown = set()
    for page in ["README.md"] + [os.path.join("docs", f) for f in os.listdir(
            os.path.join(ROOT, "docs")) if f.endswith(".md")]:
        text = open(os.path.join(ROOT, page), encoding="utf-8").read()
        shown |= set(re.findall(r"figures/([\w.]+\.png)", text))
    generated = {n for n, _, _ in design_report.DOCS_FIGURES} | {"sweep.png"}
    assert shown <= generated, shown - generated
    assert set(os.listdir(os.path.join(ROOT, "docs", "figures"))) == generated


def test_the_default_report_is_quick_and_says_what_it_leaves_out():
    """No --full: the long studies are named, not run; progress goes to stderr."""
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-m", "gree_drake.design_report"],
                         capture_output=True, text=True, check=True)
    assert design_summary.LONG_STUDIES in out.stdout
    assert "Robustness:" not in out.stdout
    assert "design_report: done" in out.stderr


def test_the_commands_flags_reach_the_report(monkeypatch, tmp_path, capsys):
    """--full, --quiet and --plots DIR each do what they say (the generators
    stubbed: this checks the plumbing, the tests above the output)."""
    calls = {}
    monkeypatch.setattr(design_report, "summary_markdown", lambda: "S")
    monkeypatch.setattr(design_report, "lqg_markdown",
                        lambda full, progress: calls.update(full=full, progress=progress) or "L")
    monkeypatch.setattr(design_report, "write_figures",
                        lambda out, progress: calls.update(out=out) or [out + "/f.png"])
    assert design_report.main(["--full", "--quiet", "--plots", str(tmp_path / "p")]) == 0
    assert calls == {"full": True, "progress": False, "out": str(tmp_path / "p")}
    out = capsys.readouterr()
    assert out.out == "S\n\nL\n" and "design_report:" not in out.err
    assert design_report.main([]) == 0
    assert calls["full"] is False and calls["progress"] is True
    assert "design_report: done" in capsys.readouterr().err
