"""The design summary: ``python -m gree_drake.design_report [--full] [--plots DIR]``.

Prints, in Markdown, the report's design and the full-model design side by
side on every fidelity, the lever-arm study, the mounting-offset study and
the sampled LQG's design. The design summary of docs/findings.md and the LQG
block of docs/lqg.md are the ``--full`` output (``tests/test_design_report.py``
checks that they agree); without ``--full`` the two long studies are left
out. ``--plots DIR`` also writes the docs' figures (``DOCS_FIGURES``; the
tests check that ``docs/figures`` holds what they draw now).
"""
from __future__ import annotations

if __name__ == "__main__":          # Ctrl-C while the command starts: one line, exit 130
    from .startup import guard_startup
    guard_startup()

import argparse
import os
import sys

from .cli import HELP_EXIT_CODES, run_command, writable_dir
from .design_summary import ROBUSTNESS_DRAWS, lqg_params, report_progress, summary_markdown
from .lqg_summary import lqg_markdown


def _fig13():
    from .simulation.scenarios import run_scenario, scenario
    sc = scenario("paper")
    sc.settings.duration = 1.0
    return run_scenario(sc).plot()


def _plot(name, **kw):
    """A drawing of :mod:`gree_drake.plots` by name (imported when drawn)."""
    def draw():
        from . import plots
        return getattr(plots, name)(**{k: v() for k, v in kw.items()})
    return draw


#: Every figure the docs show that this command writes: file name, the
#: function that draws it, dpi. ``docs/figures/sweep.png`` is the sweep
#: command's (``python -m gree_drake.sweep docs/sweep_example.yaml``).
DOCS_FIGURES = (("fig11.png", _plot("fig11"), 110), ("lever_arm.png", _plot("lever_arm"), 110),
                ("mounting_offset.png", _plot("mounting_offset"), 110),
                ("mount_geometry.png", _plot("mount_geometry"), 110),
                ("lqg_tradeoff.png", _plot("lqg_tradeoff", params=lqg_params), 110),
                ("fig13_paper.png", _fig13, 100),
                ("noise_spectrum.png", _plot("noise_spectrum"), 110),
                ("allan.png", _plot("allan"), 110))


def write_figures(out_dir: str, progress: bool = False) -> list:
    """Every figure of :data:`DOCS_FIGURES` into ``out_dir``; returns the paths.

    Parameters
    ----------
    out_dir : str
        The folder.
    progress : bool
        Each figure's step on stderr.
    """
    from .figures import save
    written = []
    for name, draw, dpi in DOCS_FIGURES:
        report_progress(progress, f"figure {name}")
        written.append(save(draw(), os.path.join(out_dir, name), dpi=dpi, close=True))
    return written


def _run(a) -> int:
    if a.plots:
        writable_dir("--plots", a.plots)
    progress = not a.quiet
    report_progress(progress, "the design summary")
    print(summary_markdown())
    print()
    report_progress(progress, "the sampled LQG")
    print(lqg_markdown(full=a.full, progress=progress))
    if a.plots:
        for path in write_figures(a.plots, progress):
            print("wrote", path, file=sys.stderr)
    report_progress(progress, "done")
    return 0


def main(argv=None) -> int:
    return run_command(_run, _parser().parse_args(argv))


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m gree_drake.design_report",
                                 description="The design summary, in Markdown: the report's "
                                 "design beside the full-model design on every fidelity, the "
                                 "lever-arm and mounting-offset studies and the sampled LQG. "
                                 + HELP_EXIT_CODES)
    ap.add_argument("--plots", metavar="DIR",
                    help="also write the docs' figures into DIR: "
                         + ", ".join(n for n, _, _ in DOCS_FIGURES) + " (default: none)")
    ap.add_argument("--full", action="store_true",
                    help="also run the long studies (the LQG's robustness over "
                         f"{ROBUSTNESS_DRAWS} draws, the lever-arm weight search: most of "
                         "the full report's time and memory); docs/lqg.md is the --full output "
                         "(default: off)")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress lines on stderr (default: progress shown)")
    return ap


if __name__ == "__main__":
    from .cli import exit_command
    exit_command(main())