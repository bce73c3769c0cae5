"""``sweep(scene, vary, ...)``: plan a study, skip finished runs, run the rest, write the table."""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from icada.sweep.params import SweepError
from icada.sweep.runner import iter_dask, iter_serial, parse_outputs, summarise
from icada.sweep.study import Study, completed, plan
from icada.sweep.table import make_table, to_frame, write_table

__all__ = ["Progress", "run_study", "sweep"]

#: Seconds between two rewrites of the study table while runs finish.
_TABLE_INTERVAL = 1.0
#: Seconds to wait for a remote scheduler to answer.
_CONNECT_TIMEOUT = 20.0
#: glibc trim threshold for our local workers. Dask's nanny sets 64 KiB so that workers give memory
#: back to the OS, but the integrators allocate many short-lived arrays per step and with 64 KiB
#: freeing them keeps trimming the heap: runs measured ~1.5x slower than in the parent process.
_LOCAL_WORKER_ENV = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": 128 * 2**20}


@dataclass(frozen=True)
class Progress:
    """State of a study after a run finished (passed to the ``progress`` callback).

    Attributes
    ----------
    done, total : int
        Runs finished (including ``reused``) and runs in the study.
    failed : int
        Finished runs with ``status = "failed"``.
    reused : int
        Runs skipped because a complete file with their id was already in the study directory.
    executed : int
        Runs executed by this call so far.
    elapsed, eta : float
        Seconds since the first run was sent, and the estimate for the remaining ones
        (``inf`` before the first run finished).
    """

    done: int
    total: int
    failed: int
    reused: int
    executed: int
    elapsed: float
    eta: float

    def __post_init__(self) -> None:
        if not 0 <= self.done <= self.total or self.failed > self.done:
            raise SweepError(f"progress: inconsistent counts {self.done}/{self.total}")

    def line(self) -> str:
        """``"4/6 runs done, 1 failed, 2 reused, ETA 3 s"``."""
        eta = "?" if not np.isfinite(self.eta) else f"{self.eta:.0f} s"
        return (f"{self.done}/{self.total} runs done, {self.failed} failed, {self.reused} reused, "
                f"ETA {eta}")


@contextlib.contextmanager
def _local_cluster(n: int) -> Iterator:
    """``n`` single-threaded worker processes on loopback (the solver is numpy-bound and holds
    the GIL, so threads would not run in parallel)."""
    import dask.config
    from distributed import LocalCluster

    with dask.config.set(_LOCAL_WORKER_ENV), LocalCluster(
        n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None, silence_logs=logging.ERROR,
    ) as cluster:
        yield cluster


@contextlib.contextmanager
def _client(scheduler, n_workers: int | None, n_tasks: int) -> Iterator:
    """A Dask client for ``scheduler`` (None for ``"serial"``), closed afterwards if ours."""
    if scheduler == "serial":
        yield None
        return
    if not isinstance(scheduler, str):  # a distributed.Client the caller manages
        yield scheduler
        return
    from distributed import Client

    if scheduler == "local":
        n = max(1, min(n_workers or os.cpu_count() or 1, n_tasks))
        with _local_cluster(n) as cluster, Client(cluster) as client:
            yield client
        return
    if ":" not in scheduler:
        raise SweepError(f"--scheduler {scheduler!r}: expected local, serial or an address such "
                         "as tcp://host:8786")
    try:
        client = Client(scheduler, timeout=_CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"--scheduler {scheduler}: cannot reach the Dask scheduler "
                         f"({' '.join(str(exc).split())})") from None
    with client:
        yield client


class _Tracker:
    """Counts, ETA and throttled table writes while runs finish."""

    def __init__(self, study: Study, rows: dict, meta: dict, callback) -> None:
        self.study, self.rows, self.meta, self.callback = study, rows, meta, callback
        self.reused, self.executed = len(rows), 0
        self.start = self.last_write = time.monotonic()

    def progress(self) -> Progress:
        total = len(self.study.runs)
        done = len(self.rows)
        elapsed = time.monotonic() - self.start
        eta = elapsed / self.executed * (total - done) if self.executed else float("inf")
        failed = sum(r["status"] == "failed" for r in self.rows.values())
        return Progress(done, total, failed, self.reused, self.executed, elapsed,
                        0.0 if done == total else eta)

    def write(self) -> np.ndarray:
        table = make_table(self.study.runs, self.study.keys, self.rows)
        write_table(table, self.study.directory, self.meta)
        self.last_write = time.monotonic()
        return table

    def finished(self, index: int, row: dict) -> None:
        self.rows[index] = row
        self.executed += 1
        if time.monotonic() - self.last_write >= _TABLE_INTERVAL:
            self.write()
        if self.callback is not None:
            self.callback(self.progress())


def _meta(study: Study, outputs, scheduler) -> dict:
    from icada import __version__

    return {"scene": str(study.scene), "mode": study.mode, "n_runs": len(study.runs),
            "parameters": {p.key: p.spec() for p in study.parameters}, "outputs": list(outputs),
            "scheduler": scheduler if isinstance(scheduler, str) else "client",
            "icada_version": __version__}


def run_study(study: Study, outputs=("end",), scheduler="local", n_workers: int | None = None,
              progress: Callable[[Progress], None] | None = None) -> tuple[np.ndarray, Progress]:
    """Run the runs of ``study`` that have no complete file yet; write and return the table.

    Parameters
    ----------
    study : Study
        From :func:`icada.sweep.study.plan`.
    outputs, scheduler, n_workers, progress
        As :func:`sweep`.

    Returns
    -------
    table : ndarray (n_runs,), structured
    progress : Progress
        Final counts (``executed`` = runs this call ran, ``reused`` = runs it skipped).
    """
    spec = parse_outputs(outputs)
    study.directory.mkdir(parents=True, exist_ok=True)
    probe_order = list(study.document.get("probes", {}))
    rows = {r.index: summarise(study.path(r), probe_order, spec)
            for r in study.runs if completed(study.path(r), r.id)}
    tracker = _Tracker(study, rows, _meta(study, outputs, scheduler), progress)
    pending = [r for r in study.runs if r.index not in rows]
    tasks = [(r, (str(study.scene), study.document, r, str(study.path(r)), spec)) for r in pending]
    try:
        if tasks:
            with _client(scheduler, n_workers, len(tasks)) as client:
                it = iter_serial(tasks) if client is None else iter_dask(client, tasks)
                try:
                    for run, row in it:
                        row.pop("worker_time", None)
                        tracker.finished(run.index, row)
                finally:  # cancel what is left while the client is still open
                    it.close()
    finally:  # interrupted or not, the table on disk shows every finished run
        _collect_finished(study, tracker.rows, probe_order, spec)
        if scheduler in ("local", "serial"):  # our workers are gone: nothing writes any more
            _remove_partials(study, tracker.rows)
        table = tracker.write()
    return table, tracker.progress()


def _remove_partials(study: Study, rows: dict) -> None:
    """Delete the ``<id>.h5.part*`` files of the runs an interrupt left pending (a worker killed
    while writing); the next study runs them again from the start (:func:`execute` does the
    same). A remote cluster's workers may still finish cancelled runs: theirs are left alone."""
    for r in study.runs:
        if r.index not in rows:
            path = study.path(r)
            for part in path.parent.glob(f"{path.name}.part*"):
                part.unlink(missing_ok=True)


def _collect_finished(study: Study, rows: dict, probe_order, spec) -> None:
    """Add the runs whose complete file exists but whose row never reached this process (a
    worker finished while the client was interrupted): they are not pending."""
    for r in study.runs:
        if r.index not in rows and completed(study.path(r), r.id):
            rows[r.index] = summarise(study.path(r), probe_order, spec)


def sweep(scene, vary, mode: str = "grid", samples: int | None = None, seed: int = 0,
          scheduler="local", directory=None, outputs=("end",), n_workers: int | None = None,
          progress: Callable[[Progress], None] | None = None, as_frame: bool | None = None,
          fixed: dict | None = None):
    """Run a design study of a scene: one simulation per parameter point, in parallel on Dask.

    Parameters
    ----------
    scene : str or Path
        Scene TOML file (docs/scenes.md).
    vary : mapping or sequence
        ``{"material.E": "1e9:1e11:5", "geometry.n_elements": [2, 4]}`` or
        ``["material.E=1e9:1e11:5", ...]`` (syntax in :mod:`icada.sweep.params`).
    mode : {"grid", "zip", "samples"}
        Every combination, the i-th values together, or ``samples`` Latin-hypercube points.
    samples : int, optional
        Number of runs of a ``"samples"`` design.
    seed : int
        Seed of the sampling design.
    scheduler : "local", "serial", an address such as ``"tcp://host:8786"``, or a Client
        ``"local"`` starts a cluster of one single-threaded worker process per core (at most one
        per pending run) for this call; ``"serial"`` runs in this process one run after another.
    directory : str or Path, optional
        Study directory (default ``<scene stem>-study``): ``<id>.h5`` per run, ``study.csv``,
        ``study.h5``. Runs already complete there are not run again.
    outputs : sequence of str
        Probe statistics in the table: ``"end"``, ``"max"``, ``"min"``, ``"absmax"``, ``"mean"``
        for every probe, or ``"PROBE[.COMPONENT]:STAT[,STAT]"`` for one.
    n_workers : int, optional
        Worker processes of the ``"local"`` cluster (default: the number of cores).
    progress : callable ``(Progress) -> None``, optional
        Called after every finished run.
    as_frame : bool, optional
        Return a pandas DataFrame (default: when pandas is installed).
    fixed : dict, optional
        Dotted keys set in every run, e.g. ``{"output.t_end": 0.2}``.

    Returns
    -------
    ndarray (n_runs,), structured, or pandas.DataFrame
        The study table (columns in :mod:`icada.sweep.table`).

    Raises
    ------
    SweepError
        A study that cannot be set up (bad ``vary`` text, unknown key, unreachable scheduler).
        Failing runs do not raise: they are rows with ``status = "failed"`` and an ``error``.

    Examples
    --------
    >>> from icada.sweep import sweep                                     # doctest: +SKIP
    >>> t = sweep("beam.toml", {"material.E": "log:1e9:1e11:3"})          # doctest: +SKIP
    >>> t["status"], t["tip.1.end"]                                       # doctest: +SKIP
    """
    study = plan(scene, vary, mode, samples, seed, directory, fixed)
    table, _ = run_study(study, outputs, scheduler, n_workers, progress)
    if as_frame is False:
        return table
    frame = to_frame(table)
    if as_frame and frame is table:
        raise SweepError("as_frame=True needs pandas (pip install pandas)")
    return frame
