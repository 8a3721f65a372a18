"""The uncertainty set (:mod:`gree_drake.pointing.uncertainty`) run on the
sweep engine's workers, and its summary: for each modes' amplitude, each
readout and design, the median, 95th percentile and worst expected rms, the
share of the set within each Ka criterion's rms limit with its 95 % Wilson
interval, and the factors ranked by how far they move the verdict.

Outputs in the run's folder: ``results.csv`` (a row a member as it
finishes), ``spec.json``, ``summary.json`` and ``uncertainty.png`` (each
atomic; the summary and the figure rewritten from every finished row, also
after Ctrl-C).
"""
from __future__ import annotations

import math

import numpy as np

from ..figures import new_figure, save
from ..files import published, write_json
from ..sweeps.engine import run_rows
from ..sweeps.folder import versions
from ..sweeps.rows import read_rows
from ..validation import check_instance
from .fusion import READOUTS
from .scoring import KA_CRITERIA, KA_SOURCE_RMS_MDEG
from .uncertainty import (DESIGNS, FACTORS, FUSED, SERVO_READOUTS, UncertaintySpec, metric,
                          run_member)


def summarize_set(spec: UncertaintySpec, rows: list) -> dict:
    """The summary of ``rows`` (the module docstring): ``{"samples",
    "finished", "errors", "groups": {case: {"members", "readouts":
    {readout: {design: figures}}, "ranking": {readout: [factors]},
    "ranking_rms": {readout: [factors]}, "effects": {readout: {factor:
    ...}}}}, "spec", "versions",
    "wall_time_s"}``, a case per modes' amplitude (``"1x"``) and, in a
    mounting study, mount (``"vertex, 1x"``). ``ranking`` is by the share
    within the source criterion's 2 mdeg (under the nominal design),
    ``ranking_rms`` by the rank correlation with the rms.

    Parameters
    ----------
    spec : UncertaintySpec
        The set.
    rows : list of dict
        Its finished rows.
    """
    ok = [r for r in rows if r["status"] == "ok"]
    out = {"samples": spec.samples, "finished": len(rows), "errors": len(rows) - len(ok),
           "wall_time_s": float(sum(r["wall_time_s"] or 0.0 for r in ok)),
           "groups": {}, "criteria_mdeg_rms": {k: v[0] for k, v in KA_CRITERIA.items()},
           "spec": spec.to_plain(), "versions": versions()}
    for case, group in _groups(spec, ok):
        figs = {r: {d: readout_figures(group, metric(r, d)) for d in _designs(spec, r)}
                for r in READOUTS}
        effects = {r: verdict_effects(group, metric(r), KA_SOURCE_RMS_MDEG) for r in READOUTS}
        out["groups"][case] = {
            "members": len(group), "readouts": figs, "effects": effects,
            "ranking": {r: ranking(e) for r, e in effects.items()},
            "ranking_rms": {r: ranking(e, "correlation") for r, e in effects.items()}}
    return out


def _designs(spec: UncertaintySpec, readout: str) -> tuple:
    """The columns a readout has: its designs, and the servo's pointing."""
    out = DESIGNS if readout in FUSED else ("nominal",)
    out += ("inflated",) if spec.inflated and readout in FUSED else ()
    out += ("pointing",) if spec.servo and readout in SERVO_READOUTS else ()
    return out + (("dsn",) if spec.dsn_servo and readout in SERVO_READOUTS else ())


def _groups(spec: UncertaintySpec, ok: list):
    """``[(case, rows)]``: the rows by mount and modes' amplitude."""
    out = []
    for mount in spec.mounts:
        for scale in spec.mode_scales:
            group = [r for r in ok if r["vary.mode_scale"] == scale
                     and r.get("vary.mount", "assumed") == mount]
            case = f"{scale:g}x" if spec.mounts == ("assumed",) else f"{mount}, {scale:g}x"
            if group:
                out.append((case, group))
    return out


def figure(spec: UncertaintySpec, rows: list, axes=None):
    """A Figure: each readout's expected rms over the set (its distribution,
    nominal design solid, scheduled dashed, inflated dash-dotted, the servo's
    pointing dotted), one
    panel per case (modes'
    amplitude, and mount), the two Ka limits marked.

    Parameters
    ----------
    spec : UncertaintySpec
        The set.
    rows : list of dict
        Its rows.
    axes : sequence of Axes, optional
        One per case (default a new Figure's).
    """
    groups = _groups(spec, [r for r in rows if r["status"] == "ok"])
    if axes is None:
        n = max(1, len(groups))
        cols = min(n, 2)
        fig = new_figure((5 * cols, 4 * ((n + cols - 1) // cols)))
        axes = fig.subplots((n + cols - 1) // cols, cols, squeeze=False).ravel()
    fig = axes[0].figure
    for ax, (case, group) in zip(axes, groups):
        for k, r in enumerate(READOUTS):
            for d in _designs(spec, r):
                v = np.sort([x[metric(r, d)] for x in group])
                if v.size:
                    ax.semilogx(v, np.arange(1, v.size + 1) / v.size, color=f"C{k}",
                                ls={"nominal": "-", "scheduled": "--",
                                    "inflated": "-."}.get(d, ":"),
                                label=r if d == "nominal" else f"{r}, {d}")
        for name, (lim, _) in KA_CRITERIA.items():
            ax.axvline(lim, color="k", lw=0.8, ls=":" if name == "strict" else "-")
        ax.set(xlabel="expected readout error rms, mdeg", ylabel="share of the set",
               title=f"{case}, {len(group)} members")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend(fontsize=7)
    return fig


def finish_set(spec: UncertaintySpec, out_dir: str, rows: list) -> dict:
    """``summary.json`` and ``uncertainty.png`` of ``rows``; returns the summary.

    Parameters
    ----------
    spec : UncertaintySpec
        The set.
    out_dir : str
        Its folder.
    rows : list of dict
        Its finished rows.
    """
    rows = sorted({r["index"]: r for r in rows}.values(), key=lambda r: r["index"])
    summary = summarize_set(spec, rows)
    with published(out_dir, "summary.json", ("summary.json", "uncertainty.png")) as stage:
        save(figure(spec, rows), stage("uncertainty.png"), close=True)
        write_json(stage("summary.json"), summary, default=str)
    return summary


def run_uncertainty(spec: UncertaintySpec, out_dir: str, workers: int | None = None,
                    scheduler: str | None = None, resume: bool = False, progress=None,
                    client=None) -> dict:
    """Run ``spec``'s members (the missing ones with ``resume``) on
    dask.distributed workers, writing the module docstring's outputs; returns
    :func:`summarize_set`'s summary.

    Parameters
    ----------
    spec : UncertaintySpec
        The set.
    out_dir : str
        Its folder.
    workers : int, optional
        Local worker processes (default the machine's cores).
    scheduler : str, optional
        An existing dask scheduler, ``tcp://host:port``.
    resume : bool
        Run only the members missing from ``results.csv``.
    progress : callable, optional
        ``progress(done, failed, running, queued, eta_s)``.
    client : distributed.Client, optional
        An existing client.
    """
    check_instance("spec", spec, UncertaintySpec, "")
    return run_rows(spec, out_dir, run_member, finish_set, spec.metrics(), workers=workers,
                    scheduler=scheduler, resume=resume, progress=progress, client=client)


def load_rows(out_dir: str, spec: UncertaintySpec | None = None) -> list:
    """The finished rows in ``out_dir`` (checked against ``spec`` if given).

    Parameters
    ----------
    out_dir : str
        The set's folder.
    spec : UncertaintySpec, optional
        The set.
    """
    fields = list((spec or UncertaintySpec(samples=1)).vary)
    return read_rows(out_dir, fields, spec, (spec or UncertaintySpec(samples=1)).metrics())


def set_table_markdown(summary: dict, criterion: str = "source", readouts=None,
                   designs=None) -> str:
    """A Markdown table of :func:`summarize_set`'s figures: per case and readout
    (and design), median / 95th percentile / worst rms (mdeg) and the share
    within ``criterion``'s rms limit with its 95 % interval.

    Parameters
    ----------
    summary : dict
        :func:`summarize_set`'s.
    criterion : {'source', 'strict'}
        The Ka criterion.
    readouts, designs : sequence of str, optional
        Only these readouts and designs (``pointing``: the servo's pointing
        error); default all.
    """
    lines = ["| case | readout | design | median | p95 | worst | within | 95 % interval |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for case, g in summary["groups"].items():
        for r, by_design in g["readouts"].items():
            if readouts is not None and r not in readouts:
                continue
            for d, f in by_design.items():
                if designs is not None and d not in designs:
                    continue
                w = f[f"within_{criterion}"]
                lines.append(f"| {case} | {r} | {d} | {f['median_mdeg']:.3g} | "
                             f"{f['p95_mdeg']:.3g} | {f['worst_mdeg']:.3g} | "
                             f"{w['within']}/{w['of']} | {w['ci95'][0]:.2f}-{w['ci95'][1]:.2f} |")
    return "\n".join(lines)


def ranking_markdown(summary: dict, readouts=FUSED, top: int = 4, by: str = "verdict") -> str:
    """A Markdown table of each readout's ``top`` factors (:func:`summarize_set`'s
    ranking, ``by`` the verdict or the ``rms``): the factor, the share within
    the source criterion in its lower / upper half, and Spearman's rank
    correlation with the rms.

    Parameters
    ----------
    summary : dict
        :func:`summarize_set`'s.
    readouts : sequence of str
        The readouts shown.
    top : int
        Factors a readout.
    by : {'verdict', 'rms'}
        The ranking.
    """
    lines = ["| case | readout | " + " | ".join(f"#{k + 1}" for k in range(top)) + " |",
             "|" + " --- |" * (top + 2)]
    for case, g in summary["groups"].items():
        for r in readouts:
            cells = []
            for f in g["ranking" if by == "verdict" else "ranking_rms"][r][:top]:
                e = g["effects"][r][f]
                cells.append(f"{f} ({e['share_low']:.2f} / {e['share_high']:.2f}, "
                             f"rho {e['rank_correlation']:+.2f})")
            lines.append(f"| {case} | {r} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _share(ok: list, col: str, limit: float) -> dict:
    from ..sweeps.results import wilson
    n = len(ok)
    k = sum(1 for r in ok if r[col] <= limit)
    lo, hi = wilson(k, n)
    return {"within": k, "of": n, "share": k / n if n else None, "ci95": [lo, hi]}


def readout_figures(ok: list, col: str) -> dict:
    """Over the rows ``ok``: the median, 95th percentile and worst of ``col``,
    and the share within each Ka criterion's rms limit with its 95 % Wilson
    interval.

    Parameters
    ----------
    ok : list of dict
        Finished rows.
    col : str
        A row column (:data:`~gree_drake.pointing.uncertainty.METRICS`).
    """
    v = np.array([r[col] for r in ok], float)
    out = {"median_mdeg": float(np.median(v)), "p95_mdeg": float(np.percentile(v, 95)),
           "worst_mdeg": float(v.max())}
    for name, (rms, _) in KA_CRITERIA.items():
        out[f"within_{name}"] = _share(ok, col, rms)
    return out


def verdict_effects(ok: list, col: str, limit: float) -> dict:
    """``{factor: {"rank_correlation", "share_low", "share_high", "swing"}}``:
    each factor's hold on ``col``: Spearman's rank correlation, and the share
    of the members within ``limit`` in the factor's lower and upper half (by
    rank; for ``spectrum``, Davenport against Kaimal), ``swing`` their
    difference's size, what the factor moves the verdict by.

    Parameters
    ----------
    ok : list of dict
        Finished rows of one mode scale.
    col : str
        The column.
    limit : float
        The rms limit, mdeg.
    """
    from ..sweeps.results import rank_correlation
    y = np.array([r[col] for r in ok], float)
    out = {}
    for f in FACTORS:
        xs = [r[f"vary.{f}"] for r in ok]
        if FACTORS[f][0] == "choice":
            x = np.array([FACTORS[f][1:].index(v) for v in xs], float)
        else:
            x = np.array(xs, float)
        order = np.argsort(x, kind="stable")
        half = len(x) // 2
        lo, hi = order[:half], order[len(x) - half:]
        if FACTORS[f][0] == "choice":
            lo, hi = np.flatnonzero(x == 0), np.flatnonzero(x == 1)
        s_lo = float(np.mean(y[lo] <= limit)) if len(lo) else math.nan
        s_hi = float(np.mean(y[hi] <= limit)) if len(hi) else math.nan
        out[f] = {"rank_correlation": rank_correlation(x, y), "share_low": s_lo,
                  "share_high": s_hi, "swing": abs(s_hi - s_lo)}
    return out


def ranking(effects: dict, by: str = "swing") -> list:
    """The factors of :func:`verdict_effects`, the one that moves the verdict
    most first (``by="swing"``, then by the rank correlation's size), or the
    one whose rank correlation with the rms is largest
    (``by="correlation"``).

    Parameters
    ----------
    effects : dict
        :func:`verdict_effects`'s.
    by : {'swing', 'correlation'}
        The order.
    """
    def size(x):
        return abs(x) if math.isfinite(x) else 0.0

    def key(f):
        e = effects[f]
        if by == "correlation":
            return (-size(e["rank_correlation"]),)
        return (-size(e["swing"]), -size(e["rank_correlation"]))
    return sorted(effects, key=key)
