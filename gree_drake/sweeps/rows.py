"""A sweep's rows on disk: ``results.csv``, one line a sample as it finishes
(flushed: an interrupted sweep keeps them), read back by ``--resume`` with
every row checked. Drawn values are columns ``vary.<field>``, JSON text (so
they read back as the same type).
"""
from __future__ import annotations

import csv
import io
import json
import math
import os

#: The columns every row has, then a sweep's numbers.
HEAD = ("index", "status", "message")
#: A GREE sweep's numbers (another kind of row names its own: ``metrics``).
NUMERIC = ("peak_error_mdeg", "rms_error_mdeg", "readout_error_peak_mdeg",
           "readout_error_rms_mdeg", "peak_motor_voltage_V", "friction_reversals",
           "simulated_s", "wall_time_s")
#: The columns of a GREE sweep's row, before the drawn values.
COLUMNS = HEAD + NUMERIC
STATUSES = ("ok", "diverged", "saturated", "wall_budget", "interrupted", "error")


def columns(vary_fields, metrics=NUMERIC) -> list:
    """The ``results.csv`` columns of a spec varying ``vary_fields``.

    Parameters
    ----------
    vary_fields : list of str
        The spec's varied fields (its ``vary`` keys), in order.
    metrics : sequence of str
        The rows' numbers (default a GREE sweep's).
    """
    return list(HEAD) + list(metrics) + [f"vary.{k}" for k in vary_fields]


def _cell(value):
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    if isinstance(value, float) and not math.isfinite(value):
        return ""                 # no figure: read back as None
    return "" if value is None else value


def _drawn_cell(value) -> str:
    """A drawn value as JSON text, so that it reads back as the same type
    (``true``, ``"hybrid"``, ``[0.01, 300, 300]``, ``12``, ``0.5``)."""
    return json.dumps(value)


def _drawn_value(text: str):
    try:
        return json.loads(text)
    except ValueError:                        # not JSON: a hand-edited cell, kept as text
        return text


class RowWriter:
    """Appends rows to ``DIR/results.csv`` (the header once), flushed each row.

    Parameters
    ----------
    out_dir : str
        The sweep's folder.
    vary_fields : list of str
        The spec's varied fields (its ``vary`` keys), in order.
    metrics : sequence of str
        The rows' numbers (default a GREE sweep's).
    """

    def __init__(self, out_dir: str, vary_fields, metrics=NUMERIC):
        self.path = os.path.join(out_dir, "results.csv")
        self.columns = columns(vary_fields, metrics)
        new = not os.path.exists(self.path) or os.path.getsize(self.path) == 0
        if not new:
            drop_partial_row(self.path)
        self._f = open(self.path, "a", newline="", encoding="utf-8")
        self._w = csv.DictWriter(self._f, fieldnames=self.columns)
        if new:
            self._w.writeheader()
            self._f.flush()

    def write(self, row: dict) -> None:
        try:
            self._w.writerow({k: _drawn_cell(row.get(k)) if k.startswith("vary.")
                              else _cell(row.get(k)) for k in self.columns})
            self._f.flush()
        except OSError as e:            # a full disk, a quota: name the file
            raise self._failed(e) from None

    def close(self) -> None:
        try:
            self._f.close()
        except OSError as e:
            raise self._failed(e) from None

    def _failed(self, e: OSError) -> OSError:
        """``e`` naming ``results.csv`` and what is left of it."""
        return OSError(e.errno, f"{e.strerror or e} (its rows up to the last complete "
                                "line are kept; --resume runs the rest)", self.path)


def drop_partial_row(path: str) -> int:
    """Cut ``path`` back to its last complete line (what a run killed while
    writing a row leaves after it); returns the bytes dropped.

    Parameters
    ----------
    path : str
        A ``results.csv``.
    """
    with open(path, "rb+") as f:
        data = f.read()
        end = data.rfind(b"\n") + 1
        if end < len(data):
            f.truncate(end)
    return len(data) - end


def read_rows(out_dir: str, vary_fields, spec=None, metrics=NUMERIC) -> list:
    """The rows of ``DIR/results.csv`` (typed back), one for each index.

    A last line without its newline (a run killed mid-row) is left out, so
    its sample runs again. A row that cannot be read, or (with ``spec``)
    one that is not this spec's (an index outside its samples, a drawn value
    other than the one it draws: another spec's or seed's row), is refused
    naming the file and line; so are an index given twice and a figure
    that is not finite (``nan``, ``inf``), which a sweep never writes.

    Parameters
    ----------
    out_dir : str
        The sweep's folder.
    vary_fields : list of str
        The spec's varied fields (its ``vary`` keys), in order.
    spec : SweepSpec, optional
        The spec every row is checked against (anything with ``samples``
        and ``draw(index)``).
    metrics : sequence of str
        The rows' numbers (default a GREE sweep's).

    Returns
    -------
    list of dict
        Typed rows, sorted by index.
    """
    path = os.path.join(out_dir, "results.csv")
    if not os.path.exists(path):
        return []
    with open(path, "rb") as f:
        data = f.read()
    data = data[:data.rfind(b"\n") + 1]            # a partial last row: rerun
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not UTF-8 text (byte {e.start}); not a sweep's "
                         "results (use another --out)") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    cols = columns(vary_fields, metrics)
    header = next(reader, None)
    if header is None:
        return []
    if header != cols:
        raise ValueError(f"{path}: its columns are not this spec's "
                         "(a different sweep; use another --out)")
    rows, lines = {}, {}
    for cells in reader:
        if not cells:
            continue
        row = _typed_row(path, reader.line_num, dict(zip(cols, cells)), len(cells),
                         len(cols), vary_fields, metrics)
        if spec is not None:
            _check_row(path, reader.line_num, row, spec, vary_fields)
        if row["index"] in rows:
            raise ValueError(f"{path}, line {reader.line_num}: sample {row['index']} is "
                             f"given twice (first at line {lines[row['index']]}), which a "
                             "sweep never writes; remove one of the rows")
        rows[row["index"]], lines[row["index"]] = row, reader.line_num
    return [rows[i] for i in sorted(rows)]


def _typed_row(path, line, raw, n, want, vary_fields, metrics) -> dict:
    where = f"{path}, line {line}"
    if n != want:
        raise ValueError(f"{where}: {n} cells where the header has {want} (a garbled "
                         "row: mend or remove it, or use another --out)")
    try:
        row = {"index": int(raw["index"]), "status": raw["status"],
               "message": raw["message"] or None}
        for k in metrics:
            row[k] = float(raw[k]) if raw[k] != "" else None
    except ValueError as e:
        raise ValueError(f"{where}: not a row of a sweep ({e}); mend or remove it, or "
                         "use another --out") from None
    bad = next((k for k in metrics if row[k] is not None and not math.isfinite(row[k])), None)
    if bad is not None:
        raise ValueError(f"{where}: {bad} is {raw[bad]}, which a sweep never writes (a "
                         "missing figure is an empty cell); mend or remove the row")
    if row["status"] not in STATUSES:
        raise ValueError(f"{where}: status {row['status']!r} is not one of "
                         f"{', '.join(STATUSES)} (mend or remove the row)")
    for k in vary_fields:
        row[f"vary.{k}"] = _drawn_value(raw[f"vary.{k}"])
    return row


def _json(value) -> str:
    """``value`` as JSON text, numpy scalars as their Python values."""
    return json.dumps(value, default=lambda o: o.item() if hasattr(o, "item") else str(o))


def _check_row(path, line, row, spec, vary_fields) -> None:
    where = f"{path}, line {line}"
    i = row["index"]
    if not 0 <= i < spec.samples:
        raise ValueError(f"{where}: index {i} is outside this spec's samples 0.."
                         f"{spec.samples - 1} (a row of another sweep; use another --out)")
    drawn = spec.draw(i)
    for k in vary_fields:
        if _json(row[f"vary.{k}"]) != _json(drawn[k]):
            raise ValueError(f"{where}: sample {i}'s {k} is {row[f'vary.{k}']!r} where "
                             f"this spec draws {drawn[k]!r} (a row of another spec or "
                             "seed; use another --out)")
