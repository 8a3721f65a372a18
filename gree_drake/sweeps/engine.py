"""Running a sweep on dask.distributed: the samples' descriptions go to the
workers, which build and simulate their scenarios (Drake systems do not
pickle); rows come back as they finish.

:func:`run_sweep` uses a ``LocalCluster`` of one-thread worker processes, as
many as the machine has cores unless told, or an existing scheduler
(``scheduler="tcp://host:port"``). A sample that diverges, hits its wall
budget or raises is a row with that status and the message; a worker lost
mid-sample is retried (``retries``); Ctrl-C keeps the finished rows.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import threading
import time

from ..figures import save
from ..files import folder_lock, published, signals_held, write_json
from .folder import SAME_VERSIONS, check_resume, claim, versions
from .signals import hold_until_finished, release, sigint_ignored
from ..validation import check_instance
from ..simulation.scenarios import run_scenario
from ..simulation.settings import SimulationDivergedError
from . import results
from .rows import NUMERIC, RowWriter
from .spec import SweepSpec, spec_from_mapping

#: Summary keys copied into a row.
ROW_KEYS = ("peak_error_mdeg", "rms_error_mdeg", "readout_error_peak_mdeg",
            "readout_error_rms_mdeg", "peak_motor_voltage_V", "friction_reversals",
            "simulated_s", "wall_time_s")


def run_sample(spec_plain: dict, index: int) -> dict:
    """Sample ``index`` of the spec (plain data), simulated here: its row.
    Never raises for the sample's own failure (status ``diverged``,
    ``wall_budget``, ``interrupted`` or ``error``, with the message).

    Parameters
    ----------
    spec_plain : dict
        The spec as plain data (what a worker is sent).
    index : int
        The sample.

    Returns
    -------
    dict
        Its row.
    """
    return simulate_sample(spec_from_mapping(spec_plain), index)[0]


def simulate_sample(spec: SweepSpec, index: int) -> tuple:
    """``(row, result)``: sample ``index``'s row (:func:`run_sample`) and its
    :class:`~gree_drake.simulation.settings.SimulationResult`, what was
    simulated (None if nothing was: an ``error`` row).

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    index : int
        The sample.

    Returns
    -------
    (dict, SimulationResult or None)
        Its row and what was simulated.
    """
    drawn = spec.draw(index)
    row = {"index": index, **{f"vary.{k}": v for k, v in drawn.items()}}
    t0 = time.perf_counter()
    result = None
    try:
        result = run_scenario(spec.scenario_for(index), design_params=spec.design_params(index))
        row.update(status="ok", message=None)
    except SimulationDivergedError as e:
        result = e.result
        row.update(status=e.reason if e.reason in results.STATUSES else "diverged",
                   message=str(e))
    except Exception as e:                        # a bad draw or a bug: a row, not a crash
        row.update(status="error", message=f"{type(e).__name__}: {e}")
    summary = result.summary if result is not None else {}
    row.update({k: summary.get(k) for k in ROW_KEYS})
    if row.get("wall_time_s") is None:
        row["wall_time_s"] = time.perf_counter() - t0
    return row, result


def check_workers(client, where: str = "--scheduler") -> None:
    """Every worker of ``client`` imports gree-drake, with the versions of
    :data:`SAME_VERSIONS` this process has: else ``ValueError`` naming the
    worker, prefixed ``where`` (a worker without the package would fail
    every sample; one with another version would write rows this spec does
    not reproduce).

    Parameters
    ----------
    client : distributed.Client
        The client.
    where : str
        What the errors are prefixed with.
    """
    here = {k: versions()[k] for k in SAME_VERSIONS}
    for worker, got in client.run(versions, on_error="return").items():
        if isinstance(got, BaseException):
            raise ValueError(f"{where}: worker {worker} cannot run gree-drake "
                             f"({type(got).__name__}: {got}); install it there, as here")
        theirs = {k: got.get(k) for k in SAME_VERSIONS}
        if theirs != here:
            raise ValueError(f"{where}: worker {worker} runs {theirs}, this process "
                             f"{here}: install the same versions on every worker")


def ready(client, timeout: float = 10.0, where: str = "--scheduler") -> None:
    """``client``'s cluster can run a sweep: a worker within ``timeout`` s
    (else the sweep would wait forever) and every worker as
    :func:`check_workers` wants it; ``ValueError`` prefixed ``where`` (the
    command's ``--scheduler``, or ``client`` for a client passed in).

    Parameters
    ----------
    client : distributed.Client
        The client.
    timeout : float
        s.
    where : str
        What the errors are prefixed with.
    """
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        address = getattr(client.scheduler, "address", "?")
        raise ValueError(f"{where}: the scheduler at {address} has no workers (none "
                         f"joined within {timeout:g} s; start them with "
                         f"`dask worker {address}`)") from None
    check_workers(client, where)


#: The most local worker processes a core is given.
MAX_WORKERS_PER_CORE = 4
#: The address schemes of a dask scheduler.
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx", "inproc")


def _client_within(Client, scheduler: str, timeout: float):
    """A client of ``scheduler`` within ``timeout`` s (and 2 s for its
    handshake), or a ``ValueError`` naming ``--scheduler``: a server that
    accepts the connection but never speaks dask (an HTTP server on the
    port) cannot hold the command."""
    scheme = scheduler.split("://", 1)[0] if "://" in scheduler else "tcp"
    if scheme not in SCHEMES:
        raise ValueError(f"--scheduler: {scheduler!r} is not a dask scheduler's address "
                         f"(tcp://host:port; schemes {', '.join(SCHEMES)})")
    box = {}

    def attempt():
        try:
            box["client"] = Client(scheduler, timeout=f"{timeout}s")
        except BaseException as e:          # noqa: BLE001 -- reported below
            box["error"] = e

    t = threading.Thread(target=attempt, name="gree-connect", daemon=True)
    t.start()
    t.join(timeout + 2.0)
    if t.is_alive():
        raise ValueError(f"--scheduler: {scheduler} accepted the connection but gave no "
                         f"dask handshake within {timeout + 2.0:g} s (is it a dask "
                         "scheduler?)")
    if "error" in box:
        e = box["error"]
        raise ValueError(f"--scheduler: no dask scheduler answers at {scheduler} "
                         f"within {timeout:g} s ({type(e).__name__})") from None
    return box["client"]


def connect(scheduler: str | None = None, workers: int | None = None, timeout: float = 10.0):
    """A dask ``Client``: on ``scheduler``, or a ``LocalCluster`` of
    ``workers`` one-thread processes (default: the machine's cores).
    ``ValueError`` naming ``--scheduler`` if none answers within ``timeout`` s.

    Parameters
    ----------
    scheduler : str, optional
        ``tcp://host:port``.
    workers : int, optional
        Local processes.
    timeout : float
        s.
    """
    from distributed import Client, LocalCluster
    if scheduler is not None and workers is not None:
        raise ValueError("--workers: sizes a local cluster; with --scheduler the workers "
                         "are the cluster's own (give one of the two)")
    if scheduler is not None:
        client = _client_within(Client, scheduler, timeout)
        try:
            ready(client, timeout)
        except ValueError:
            client.close()
            raise
        return client
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ValueError(f"--workers: must be a whole number >= 1 (got {workers!r})")
    cores = os.cpu_count() or 1
    if workers is not None and workers > MAX_WORKERS_PER_CORE * cores:
        raise ValueError(f"--workers: {workers} is over the {MAX_WORKERS_PER_CORE * cores} "
                         f"({MAX_WORKERS_PER_CORE} a core) this machine's {cores} cores run")
    n = workers or cores
    # silence_logs: a worker's warnings (a task cancelled by Ctrl-C) are not the
    # command's; a sample that fails comes back as its row's error
    # the workers ignore Ctrl-C (they inherit an ignored SIGINT): a terminal's
    # Ctrl-C reaches the whole process group, and the sweep itself stops them
    with sigint_ignored():
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster)


def run_sweep(spec: SweepSpec, out_dir: str, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False, progress=None,
              retries: int = 2, client=None) -> results.SweepResults:
    """Run ``spec``'s samples (the missing ones with ``resume``), writing
    ``results.csv`` as they finish, then ``results.parquet``,
    ``summary.json`` and ``sweep.png``; returns the summary with its rows
    (:class:`~gree_drake.sweeps.results.SweepResults`: a dict, ``.plot()``). Every sample's
    draw is checked first (:meth:`SweepSpec.check_draws`). ``progress``:
    ``callable(done, failed, running, queued, eta_s)`` or None. ``client``:
    an existing dask client (checked by :func:`ready`; else :func:`connect`).

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    out_dir : str
        The sweep's folder.
    workers : int, optional
        Local worker processes (default the machine's cores).
    scheduler : str, optional
        An existing dask scheduler's address, ``tcp://host:port``.
    resume : bool
        Run only the samples missing from ``results.csv``; more samples extend the
        sweep.
    progress : callable, optional
        ``progress(done, failed, running, queued, eta_s)``.
    retries : int
        Retries of a sample whose worker was lost.
    client : distributed.Client, optional
        An existing client (checked first).
    """
    check_instance("spec", spec, SweepSpec, " (load_spec or spec_from_mapping)")
    return run_rows(spec, out_dir, run_sample, finish, NUMERIC, workers=workers,
                    scheduler=scheduler, resume=resume, progress=progress, retries=retries,
                    client=client)


def run_rows(spec, out_dir: str, task, finish_rows, metrics, workers: int | None = None,
             scheduler: str | None = None, resume: bool = False, progress=None,
             retries: int = 2, client=None):
    """The engine of :func:`run_sweep` for any kind of row: ``task(plain,
    index)`` (a module-level function, sent to the workers with the spec as
    plain data) returns sample ``index``'s row (``index``, ``status``,
    ``message``, ``metrics`` and the drawn ``vary.<field>`` values), written
    to ``results.csv`` as it finishes; ``finish_rows(spec, out_dir, rows)``
    writes the summary of every finished row (also after Ctrl-C or a
    failure) and returns it. ``spec`` has ``samples``, ``vary``,
    ``to_plain()``, ``draw(index)`` and ``check_draws(indices)``.

    Parameters
    ----------
    spec : object
        The set's description.
    out_dir : str
        Its folder.
    task : callable
        ``task(plain, index) -> row``.
    finish_rows : callable
        ``finish_rows(spec, out_dir, rows) -> summary``.
    metrics : sequence of str
        The rows' numeric columns.
    workers, scheduler, resume, progress, retries, client
        As for :func:`run_sweep`.
    """
    if not isinstance(out_dir, (str, os.PathLike)) or os.path.exists(out_dir) and \
            not os.path.isdir(out_dir):
        raise ValueError(f"--out: {out_dir!r} is not a folder")
    out_dir = os.fspath(out_dir)
    checked = not os.path.isdir(out_dir)
    if checked:              # a new folder: every draw checked before it is made
        spec.check_draws()
    job = (task, finish_rows, tuple(metrics))
    with folder_lock(out_dir, "--out", ".sweep.lock"):     # one sweep at a time in it
        return _run_locked(spec, out_dir, workers, scheduler, resume, progress, retries,
                           client, checked, job)


def _run_locked(spec, out_dir, workers, scheduler, resume, progress, retries, client,
                checked, job):
    """:func:`run_rows` with the folder's lock held."""
    task, finish_rows, metrics = job
    fields = list(spec.vary)
    if not resume and os.path.exists(os.path.join(out_dir, "results.csv")):
        raise ValueError(f"--out: {out_dir} already holds results.csv (use --resume to "
                         "finish that sweep, or another folder)")
    check_resume(out_dir, spec.to_plain(), resume)
    done_rows = results.read_rows(out_dir, fields, spec, metrics) if resume else []
    todo = sorted(set(range(spec.samples)) - {r["index"] for r in done_rows})
    if not checked:
        spec.check_draws(todo)
    if not todo:                # nothing to run: no cluster, the outputs rebuilt
        claim(out_dir, spec.to_plain())
        return finish_rows(spec, out_dir, done_rows)
    own = client is None
    if own:
        client = connect(scheduler, workers)
    else:
        ready(client, where="client")          # a notebook's own cluster: checked as well
    rows, writer = list(done_rows), None
    try:
        os.makedirs(out_dir, exist_ok=True)
        claim(out_dir, spec.to_plain())
        writer = RowWriter(out_dir, fields, metrics)
        _gather(client, spec, todo, rows, writer, progress, retries, task)
    finally:
        try:
            with signals_held():   # nor can one cut the summary short
                try:
                    if writer is not None:
                        writer.close()
                        summary = finish_rows(spec, out_dir, rows)
                finally:           # a full disk there still stops the cluster
                    if own:
                        _close(client)
        finally:
            release()
    return summary


def _task_key(plain: dict, index: int) -> str:
    """Sample ``index``'s dask key: the spec's digest in it, so two sweeps
    with the same seed on one shared scheduler never share a result."""
    digest = hashlib.sha1(json.dumps(plain, sort_keys=True).encode()).hexdigest()[:16]
    return f"gree-sample-{digest}-{index}"


def _gather(client, spec, todo, rows, writer, progress, retries, task):
    from distributed import as_completed
    plain = spec.to_plain()
    futures = [client.submit(task, plain, i, pure=False, retries=retries,
                             key=_task_key(plain, i)) for i in todo]
    t0, failed = time.perf_counter(), 0
    slots = max(1, sum(client.nthreads().values()))
    try:
        for k, fut in enumerate(as_completed(futures), 1):
            try:
                row = fut.result()
            except Exception as e:                 # lost worker beyond its retries
                i = futures.index(fut)
                row = {"index": todo[i], **{f"vary.{f}": v for f, v in
                                            spec.draw(todo[i]).items()},
                       "status": "error", "message": f"{type(e).__name__}: {e}"}
            writer.write(row)
            rows.append(row)
            failed += row["status"] != "ok"
            if progress is not None:
                left = len(todo) - k
                rate = (time.perf_counter() - t0) / k
                progress(k, failed, min(slots, left), max(0, left - slots), rate * left)
    except KeyboardInterrupt:
        hold_until_finished()     # a second Ctrl-C waits until the summary is written
        client.cancel(futures)
        raise


def finish(spec: SweepSpec, out_dir: str, rows: list) -> dict:
    """``results.parquet``, ``summary.json`` and ``sweep.png`` of ``rows``;
    returns them as :class:`~gree_drake.sweeps.results.SweepResults`.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    out_dir : str
        The sweep's folder.
    rows : list of dict
        Its finished rows.

    Returns
    -------
    SweepResults
        The summary with the rows.
    """
    rows = sorted({r["index"]: r for r in rows}.values(), key=lambda r: r["index"])
    grids = [k for k, v in spec.vary.items() if "grid" in v]
    sens = results.sensitivity(rows, spec.metric, list(spec.vary), grids)
    summary = results.summarize(rows, spec.to_plain(), spec.samples, spec.metric,
                                spec.threshold_mdeg, versions(), sens)
    out = results.SweepResults(summary, rows)
    with published(out_dir, "summary.json", SWEEP_OUTPUTS) as stage:
        results.write_parquet(stage("results.parquet"), rows, list(spec.vary))
        save(out.plot(), stage("sweep.png"), close=True)
        write_json(stage("summary.json"), summary, default=str)
    return out


#: What :func:`finish` publishes together (``results.csv`` and ``spec.json``
#: are written as the sweep runs).
SWEEP_OUTPUTS = ("summary.json", "results.parquet", "sweep.png")


def _close(client):
    """Close the client and its own cluster, quietly: workers a Ctrl-C reached
    first make distributed log closed connections, which are no error here."""
    import logging
    cluster = getattr(client, "cluster", None)
    loggers = [logging.getLogger(n) for n in ("distributed", "tornado", "asyncio")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL)
    try:
        client.close()
        if cluster is not None:
            cluster.close()
    finally:
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


__all__ = ["run_sample", "simulate_sample", "run_sweep", "run_rows", "connect",
           "check_workers", "finish"]
