"""A sweep's rows on disk and their summary.

Rows go to ``results.csv`` as samples finish (one line each, flushed: an
interrupted sweep keeps them; ``--resume`` reads them back), and, when the
sweep ends or stops, all of them sorted by index to ``results.parquet``
(pyarrow). Drawn values are columns ``vary.<field>``: JSON text in the CSV
(so they read back as the same type), native in parquet where a column's
values share one kind, else JSON text.
"""
from __future__ import annotations

import json
import math
import os

import numpy as np

from ..files import atomic_write
from ..figures import panels, subplots
from .rows import STATUSES, columns, read_rows


def _column(values: list) -> list:
    """A parquet column: native when its values share one kind (numbers,
    booleans or text, None allowed), else each value as JSON text."""
    kinds = {"bool" if isinstance(v, bool) else "number" if isinstance(v, (int, float))
             else "text" if isinstance(v, str) else "json" for v in values if v is not None}
    if len(kinds) <= 1 and kinds != {"json"}:
        return values
    return [None if v is None else json.dumps(v) for v in values]


def write_parquet(path: str, rows: list, vary_fields):
    """``rows`` (by index) as parquet at ``path``, atomically (a temporary
    file beside it, then renamed); None without pyarrow.

    Parameters
    ----------
    path : str
        The file (``results.parquet``, or its staged path).
    rows : list of dict
        The rows.
    vary_fields : list of str
        The spec's varied fields (its ``vary`` keys), in order.

    Returns
    -------
    str or None
        The path, or None without pyarrow.
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    cols = columns(vary_fields)
    data = {k: _column([r.get(k) for r in rows]) for k in cols}
    with atomic_write(path, "wb") as f:
        pq.write_table(pa.table(data), f)
    return path


def rank_correlation(x, y) -> float:
    """Spearman's rank correlation of two samples (ties by order): nan if
    either is constant or has fewer than 3 values.

    Parameters
    ----------
    x, y : array_like
        Paired values.

    Returns
    -------
    float
        Spearman's rank correlation (nan if either is constant).
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return math.nan
    rx = np.argsort(np.argsort(x)).astype(float)
    ry = np.argsort(np.argsort(y)).astype(float)
    return float(np.corrcoef(rx, ry)[0, 1])


def _effect(x, y) -> float:
    """The median of ``y`` over the upper half of ``x`` less that over the
    lower half (by rank): nan if ``x`` is constant."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return math.nan
    order = np.argsort(x, kind="stable")
    half = len(x) // 2
    return float(np.median(y[order[len(x) - half:]]) - np.median(y[order[:half]]))


def sensitivity(rows: list, metric: str, fields, grid_fields=()) -> dict:
    """Each varied field's hold on ``metric`` over the ``ok`` rows:
    ``{field: {"rank_correlation", "effect_mdeg", "by", "within_grid"}}``.
    ``effect_mdeg``: the metric's median over the samples in the field's upper
    half less that over its lower half (the size, where the correlation is
    the consistency). A field that is not numbers (a choice of options, a
    list) goes by its entry, in the order the samples first use them
    (``by: entry``). A field that is not a grid is taken within each
    combination of the grid fields' entries and the figures averaged,
    weighted by the group's size (``within_grid``): a grid's large effect
    would otherwise read as a correlation of every field that happened to
    differ between its groups.

    Parameters
    ----------
    rows : list of dict
        Finished rows.
    metric : str
        The column scored.
    fields : list of str
        The varied fields.
    grid_fields : sequence of str
        Those that are grids (compared within each grid combination).
    """
    ok = sorted((r for r in rows if r["status"] == "ok" and r.get(metric) is not None),
                key=lambda r: r["index"])
    grid_fields = list(grid_fields)
    out = {}
    for f in fields:
        xs = [r[f"vary.{f}"] for r in ok]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in xs)
        if not numeric:
            entry = {}
            for v in xs:
                entry.setdefault(json.dumps(v, sort_keys=True), len(entry))
            xs = [entry[json.dumps(v, sort_keys=True)] for v in xs]
        strata = [] if f in grid_fields else grid_fields
        groups = {}
        for r, x in zip(ok, xs):
            key = json.dumps([r[f"vary.{g}"] for g in strata], sort_keys=True)
            groups.setdefault(key, ([], []))
            groups[key][0].append(x)
            groups[key][1].append(r[metric])
        figs = [(len(gx), rank_correlation(gx, gy), _effect(gx, gy))
                for gx, gy in groups.values()]
        figs = [t for t in figs if math.isfinite(t[1])]
        n = sum(t[0] for t in figs)
        out[f] = {"rank_correlation": sum(t[0] * t[1] for t in figs) / n if n else None,
                  "effect_mdeg": sum(t[0] * t[2] for t in figs) / n if n else None,
                  "by": "value" if numeric else "entry", "within_grid": bool(strata)}
    return out


def wilson(successes: int, n: int, z: float = 1.959964) -> tuple:
    """The Wilson score interval of a proportion (95 % by default).

    Parameters
    ----------
    successes : int
        Passes.
    n : int
        Trials.
    z : float
        The normal quantile (1.96: 95 %).

    Returns
    -------
    (float, float)
        Wilson's score interval.
    """
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def summarize(rows: list, spec_plain: dict, samples: int, metric: str,
              threshold: float, versions: dict, sensitivities: dict | None = None) -> dict:
    """Counts by status; percentiles 50 / 95 / 99 of each error over the
    ``ok`` rows; the yield (``metric <= threshold`` over every finished row: a
    failed sample is not a pass) with its 95 % Wilson interval.

    Parameters
    ----------
    rows : list of dict
        Finished rows.
    spec_plain : dict
        The spec as plain data.
    samples : int
        The spec's sample count.
    metric : str
        The yield's column.
    threshold : float
        The yield's threshold, mdeg.
    versions : dict
        Package versions.
    sensitivities : dict, optional
        From :func:`sensitivity`.
    """
    counts = {s: sum(1 for r in rows if r["status"] == s) for s in STATUSES}
    ok = [r for r in rows if r["status"] == "ok"]
    pct = {}
    for k in ("peak_error_mdeg", "rms_error_mdeg", "readout_error_peak_mdeg",
              "readout_error_rms_mdeg", "peak_motor_voltage_V"):
        v = np.array([r[k] for r in ok if r.get(k) is not None], float)
        pct[k] = ({f"p{q}": float(np.percentile(v, q)) for q in (50, 95, 99)}
                  if v.size else None)
    passed = sum(1 for r in ok if r.get(metric) is not None and r[metric] <= threshold)
    ci = list(wilson(passed, len(rows))) if rows else None     # none finished: no interval
    return {"samples": samples, "finished": len(rows), "missing": samples - len(rows),
            "count_by_status": counts, "percentiles": pct,
            "yield": {"metric": metric, "threshold_mdeg": threshold, "passed": passed,
                      "of": len(rows), "fraction": passed / len(rows) if rows else None,
                      "ci95": ci},
            "sensitivity": sensitivities, "spec": spec_plain, "versions": versions}


class SweepResults(dict):
    """A sweep's summary (the dict ``summary.json`` holds) with its rows.

    Attributes
    ----------
    rows : list of dict
        One a finished sample, sorted by index (``results.csv``'s columns).

    Parameters
    ----------
    summary : dict
        What ``summary.json`` holds.
    rows : list of dict
        The finished rows.
    """

    def __init__(self, summary: dict, rows: list):
        super().__init__(summary)
        self.rows = list(rows)

    def to_pandas(self):
        """The rows as a pandas ``DataFrame`` indexed by sample index (a
        varied field's column ``vary.<field>``). Needs pandas.

        Returns
        -------
        pandas.DataFrame
        """
        import pandas as pd
        if not self.rows:                        # no sample finished
            return pd.DataFrame(index=pd.Index([], name="index"))
        return pd.DataFrame(self.rows).set_index("index").sort_index()

    @classmethod
    def from_dir(cls, out_dir: str) -> "SweepResults":
        """The results a sweep wrote to ``out_dir`` (``summary.json`` and
        ``results.csv``)."""
        path = os.path.join(out_dir, "summary.json")
        if not os.path.isfile(path):
            raise ValueError(f"out_dir: {out_dir} holds no summary.json (not a finished "
                             "sweep's folder)")
        with open(path, encoding="utf-8") as f:
            summary = json.load(f)
        fields = list(summary["spec"]["vary"])
        return cls(summary, read_rows(out_dir, fields))

    def plot(self, axes=None, *, ax=None):
        """Histogram and CDF of the metric with the yield's threshold, and
        each varied field's rank correlation with it (:func:`sweep_figure`);
        ``axes`` (or ``ax``): three Axes. Returns the Figure."""
        from ..figures import axes_given
        y = self["yield"]
        return sweep_figure(self.rows, y["metric"], y["threshold_mdeg"],
                            self.get("sensitivity") or {}, axes_given(axes, ax))

    def __repr__(self) -> str:
        y = self["yield"]
        frac = "-" if y["fraction"] is None else f"{y['fraction']:.3g}"
        return (f"<SweepResults {self['finished']} of {self['samples']} samples; yield "
                f"({y['metric']} <= {y['threshold_mdeg']:g} mdeg) {y['passed']}/{y['of']}"
                f" = {frac}>")

    def _repr_html_(self) -> str:
        y = self["yield"]
        rows = [("finished", f"{self['finished']} of {self['samples']}"),
                ("by status", ", ".join(f"{k} {v}" for k, v in
                                        self["count_by_status"].items() if v) or "-"),
                ("yield", f"{y['passed']}/{y['of']} with {y['metric']} <= "
                          f"{y['threshold_mdeg']:g} mdeg"
                          + ("" if y["ci95"] is None else
                             f" (95 % {y['ci95'][0]:.3f}-{y['ci95'][1]:.3f})"))]
        pct = (self.get("percentiles") or {}).get(y["metric"])
        if pct:
            rows.append((f"{y['metric']} p50 / p95 / p99",
                         " / ".join(f"{pct[k]:.4g}" for k in ("p50", "p95", "p99"))))
        body = "".join(f"<tr><td>{k}</td><td>{v}</td></tr>" for k, v in rows)
        return f"<b>SweepResults</b><table>{body}</table>"


def sweep_figure(rows, metric: str, threshold: float, sensitivity: dict, axes=None):
    """A sweep's ``metric`` (mdeg) over its ``ok`` rows: histogram, CDF with
    the yield's threshold, and ``sensitivity`` (:func:`sensitivity`: each
    varied field's rank correlation with the metric, its effect in mdeg
    beside the bar).

    Returns
    -------
    matplotlib.figure.Figure

    Parameters
    ----------
    rows : list of dict
        Finished rows.
    metric : str
        The column shown, mdeg.
    threshold : float
        The yield's threshold, mdeg.
    sensitivity : dict
        From :func:`sensitivity`.
    axes : sequence of three Axes, optional
        Where to draw.
    """
    ok = [r for r in rows if r["status"] == "ok" and r.get(metric) is not None]
    y = np.array([r[metric] for r in ok], float)
    if axes is None:
        fig, axes = subplots(1, 3, figsize=(15, 4.2))
    else:
        fig, axes = panels(3, axes, figsize=None)
    if y.size:
        axes[0].hist(y, bins=max(5, min(40, y.size // 3)))
        axes[1].plot(np.sort(y), np.arange(1, y.size + 1) / y.size, drawstyle="steps-post")
    axes[1].axvline(threshold, color="k", ls="--", label=f"threshold {threshold:g} mdeg")
    axes[0].set_xlabel(f"{metric}")
    axes[0].set_ylabel("samples")
    axes[0].set_title(f"{len(ok)} ok of {len(rows)} finished")
    axes[1].set_xlabel(f"{metric}")
    axes[1].set_ylabel("fraction at or below")
    axes[1].legend(fontsize=8)
    _sensitivity_bars(axes[2], sensitivity)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig


def _sensitivity_bars(ax, sensitivity: dict) -> None:
    names = [f + (" (entry)" if s["by"] == "entry" else "") + (" *" if s["within_grid"] else "")
             for f, s in sensitivity.items()]
    rho = [s["rank_correlation"] for s in sensitivity.values()]
    rho = [math.nan if r is None else r for r in rho]
    if names:
        ax.barh(names, np.nan_to_num(rho))
        for k, (r, s) in enumerate(zip(rho, sensitivity.values())):
            e = s["effect_mdeg"]
            text = "constant" if not np.isfinite(r) else f"{r:+.2f}, {e:+.2g} mdeg"
            ax.annotate(text, (0, k), xytext=(4 if not r < 0 else -4, 0),
                        textcoords="offset points", ha="left" if not r < 0 else "right",
                        va="center", fontsize=8)
    ax.set_xlim(-1, 1)
    ax.set_xlabel("rank correlation (* within each grid combination)")
    ax.set_title("sensitivity: correlation, and effect (upper half less lower)", fontsize=10)
