"""A sweep folder's claim and what resume checks in it: ``spec.json`` (the
spec whose rows the folder holds, with the package versions that computed
them), and the refusals of a folder whose rows are not this spec's, or not
this version's (:func:`check_resume`)."""
from __future__ import annotations

import json
import os
import sys

from ..files import check_output_target, read_text, write_json


def versions() -> dict:
    """``{package: version}`` of drake, numpy, dask and this package, here.
    """
    from importlib import metadata
    out = {"python": sys.version.split()[0]}
    for name in ("gree-drake", "drake", "numpy", "dask", "distributed"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


#: What a worker must share with this process for its rows to be this
#: process's: the package and the simulator.
SAME_VERSIONS = ("gree-drake", "drake")


def check_resume(out_dir: str, plain: dict, resume: bool) -> None:
    """``--resume`` into a folder whose ``spec.json`` is another spec would
    mix two sweeps' rows: refused. The same spec with more ``samples``
    extends the sweep (each sample is drawn from its own seed, so the rows
    already there are the new spec's first ones); fewer is refused. Rows
    with no ``spec.json`` beside them, a garbled one, and a ``results.csv``
    or ``spec.json`` that is a symlink or a special file are refused too, as
    are rows another version computed (:func:`check_versions`): resume
    trusts nothing it has not checked.

    Parameters
    ----------
    out_dir : str
        The sweep's folder.
    plain : dict
        The spec as plain data (``spec.to_plain()``).
    resume : bool
        Whether the run resumes (else only the targets are checked).
    """
    path, rows = os.path.join(out_dir, "spec.json"), os.path.join(out_dir, "results.csv")
    for p in (path, rows):
        try:
            check_output_target(p)
        except OSError as e:
            raise ValueError(f"--out: {e.strerror}") from None
    if not resume:
        return
    if os.path.exists(rows) and not os.path.exists(path):
        raise ValueError(f"--resume: {out_dir} holds results.csv but no spec.json, so whose "
                         "rows they are cannot be checked; use another --out")
    if not os.path.exists(path):
        return
    try:
        old = json.loads(read_text(path, "--resume"))
    except json.JSONDecodeError as e:
        raise ValueError(f"--resume: {path} is not the JSON a sweep writes ({e.msg}, line "
                         f"{e.lineno}); use another --out") from None
    new = json.loads(json.dumps(plain))
    if isinstance(old, dict):
        check_versions(out_dir, path, old.pop("versions", None), rows)
    if isinstance(old, dict) and not isinstance(old.get("samples"), int):
        raise ValueError(f"--resume: {path} has no samples count, so it is not the spec a "
                         "sweep writes; use another --out")
    if not isinstance(old, dict) or {**old, "samples": None} != {**new, "samples": None}:
        raise ValueError(f"--resume: {out_dir} holds the rows of another spec "
                         f"({path}); resume with that spec or use another --out")
    if new["samples"] < old["samples"]:
        raise ValueError(f"samples: {new['samples']} is fewer than the {old['samples']} "
                         f"of the sweep in {out_dir}; resume with samples >= "
                         f"{old['samples']} (more extends it)")


def check_versions(out_dir: str, path: str, old, rows: str) -> None:
    """Rows computed by another version of :data:`SAME_VERSIONS` than this
    process's (as ``spec.json`` records them) would mix two models' figures
    in one sweep: refused; so are rows whose ``spec.json`` records none.

    Parameters
    ----------
    out_dir : str
        The sweep's folder.
    path : str
        Its ``spec.json``.
    old : dict or None
        The versions ``spec.json`` records.
    rows : str
        Its ``results.csv``.
    """
    here = versions()
    if old is None:
        with open(rows, "rb") as f:
            has_rows = f.read().count(b"\n") > 1
        if has_rows:
            raise ValueError(f"--resume: {path} records no package versions, so whether "
                             f"the rows in {out_dir} are this version's cannot be checked; "
                             "use another --out")
        return
    differ = [f"{k} {old.get(k) if isinstance(old, dict) else None} there, {here[k]} here"
              for k in SAME_VERSIONS if not isinstance(old, dict) or old.get(k) != here[k]]
    if differ:
        raise ValueError(f"--resume: the rows in {out_dir} were computed by another version "
                         f"({'; '.join(differ)}), which may give other figures; resume "
                         "with that version or use another --out")


def claim(out_dir: str, plain: dict) -> None:
    """``DIR/spec.json``: the spec whose rows the folder holds, and the
    versions that compute them (:func:`versions`).

    Parameters
    ----------
    out_dir : str
        The sweep's folder.
    plain : dict
        The spec as plain data.
    """
    write_json(os.path.join(out_dir, "spec.json"), {**plain, "versions": versions()})
