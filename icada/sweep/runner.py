"""Running the runs of a study: one task per run, in this process or on a Dask cluster.

:func:`execute` is the task (it runs on a worker): it validates and builds the scene with the run's
overrides, integrates it into ``<id>.h5.part``, tags the file with the run id and moves it to
``<id>.h5`` (atomic: a complete-looking file is always a finished run). Whatever goes wrong, a bad
parameter (:class:`~icada.errors.SceneError`), a divergence (``status = "failed: ..."``) or a bug,
comes back as a row with ``status = "failed"`` and a one-line ``error``; the study goes on.

:func:`summarise` turns a results file into the scalar columns of the table (wall time, steps,
the time reached and the chosen probe statistics), reading only the probes and attributes, so
fresh and resumed runs are summarised the same way.

Workers of a remote cluster must have icada installed and see the scene (and any CAD file it
names) and the study directory at the same paths, i.e. a shared file system.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path

import numpy as np

from icada.sweep.params import SweepError
from icada.sweep.study import Run, resolved_document

__all__ = ["STATS", "execute", "iter_dask", "iter_serial", "output_columns", "summarise"]

#: Statistics over the output times of a probe component.
STATS: dict[str, Callable[[np.ndarray], np.ndarray]] = {
    "end": lambda x: x[-1],
    "min": lambda x: x.min(axis=0),
    "max": lambda x: x.max(axis=0),
    "absmax": lambda x: np.abs(x).max(axis=0),
    "mean": lambda x: x.mean(axis=0),
}
_OUTPUT = re.compile(r"^(?:(?P<probe>[^:.]+)(?:\.(?P<comp>\d+))?:)?(?P<stats>[a-z,]+)$")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def parse_outputs(outputs: Sequence[str]) -> list[tuple[str | None, int | None, str]]:
    """``["end", "tip.1:max,min"]`` → ``[(None, None, "end"), ("tip", 1, "max"), ...]``.

    Raises
    ------
    SweepError
        Text that is not ``[PROBE[.COMPONENT]:]STAT[,STAT]`` or an unknown statistic.
    """
    out = []
    for text in outputs:
        m = _OUTPUT.match(text.strip())
        if not m:
            raise SweepError(f"--stat {text!r}: expected [PROBE[.COMPONENT]:]STAT, "
                             "e.g. tip.1:max")
        comp = None if m["comp"] is None else int(m["comp"])
        for stat in filter(None, m["stats"].split(",")):
            if stat not in STATS:
                raise SweepError(f"--stat {text!r}: unknown statistic '{stat}' "
                                 f"(choose from {', '.join(STATS)})")
            out.append((m["probe"], comp, stat))
    return out


def output_columns(probes: dict[str, np.ndarray], outputs) -> dict[str, float]:
    """Scalar columns from probe histories.

    Parameters
    ----------
    probes : dict name -> ndarray (k, ...)
        Probe values at the k output times, in scene order.
    outputs : sequence of (probe or None, component or None, stat)
        From :func:`parse_outputs`; ``None`` means every probe / every component.

    Returns
    -------
    dict
        ``"<probe>.<stat>"`` for one-component probes, ``"<probe>.<j>.<stat>"`` otherwise.
    """
    cols: dict[str, float] = {}
    for name, hist in probes.items():
        x = np.asarray(hist, dtype=float).reshape(len(hist), -1)  # (k, n_components)
        for probe, comp, stat in outputs:
            if probe not in (None, name):
                continue
            comps = range(x.shape[1]) if comp is None else [comp]
            value = STATS[stat](x) if x.shape[0] else np.full(x.shape[1], np.nan)
            for j in comps:
                key = f"{name}.{stat}" if x.shape[1] == 1 else f"{name}.{j}.{stat}"
                cols[key] = float(value[j]) if j < x.shape[1] else math.nan
    return cols


def summarise(path: Path, probe_order: Sequence[str] | None, outputs) -> dict:
    """Table columns of a results file: ``status, error, wall_time, steps, t_reached, warnings``
    and the outputs (of the probes in ``probe_order``; None: every probe of the file).

    Outputs of a failed run are NaN (its probe histories stop before ``t_end``).
    """
    import h5py

    with h5py.File(path, "r") as f:
        status = str(f.attrs.get("status", "running"))
        k = min([f["times"].shape[0]] + [g["value"].shape[0] for g in f["probes"].values()])
        names = list(f["probes"]) if probe_order is None else probe_order
        probes = {n: f["probes"][n]["value"][:k] for n in names if n in f["probes"]}
        row = {
            "status": "complete" if status == "complete" else "failed",
            "error": "" if status == "complete" else _one_line(status.removeprefix("failed: ")),
            "wall_time": float(f.attrs.get("wall_time", math.nan)),
            "steps": int(f.attrs.get("steps", -1)),
            "t_reached": float(f["times"][k - 1]) if k else math.nan,
            "warnings": int(f.attrs.get("sweep_warnings", 0)),
        }
    cols = output_columns(probes, outputs)
    if row["status"] != "complete":
        cols = dict.fromkeys(cols, math.nan)
    return {**row, "outputs": cols}


def _failure(message: str) -> dict:
    return {"status": "failed", "error": _one_line(message), "wall_time": math.nan, "steps": -1,
            "t_reached": math.nan, "warnings": 0, "outputs": {}}


def _tag(part: Path, run: Run, doc: dict, n_warnings: int) -> None:
    """Record the run id, overrides, resolved scene and warning count in the finished file."""
    import h5py

    with h5py.File(part, "r+") as f:
        f.attrs["sweep_id"] = run.id
        f.attrs["sweep_warnings"] = n_warnings
        f.attrs["sweep_overrides"] = json.dumps(run.overrides, sort_keys=True, default=str)
        f.attrs["sweep_scene"] = json.dumps(doc, sort_keys=True, default=str)


def _simulate(scene_path: str, doc: dict, run: Run, path: Path) -> None:
    # The writer of `icada simulate`: run files get the same /mesh group and scene settings, so
    # `icada plot` and `icada export` read them (a private helper there, see docs/sweeps.md).
    from icada.commands.simulate import _writer
    from icada.scenes import parse_scene
    from icada.scenes.builder import build
    from icada.scenes.builder import run as run_scene

    part = path.with_name(path.name + ".part")
    # As `icada simulate`: numerical warnings (overflow, singular Newton matrices while a step
    # diverges) are collected, so that a failure stays one line; the table counts them.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        built = build(parse_scene(doc, scene_path, run.overrides))
        run_scene(built, writer=_writer(part, built))
    _tag(part, run, resolved_document(doc, run.overrides), len(caught))
    os.replace(part, path)


def execute(scene_path: str, doc: dict, run: Run, path: str, outputs) -> dict:
    """Run one design point (a worker task) and return its table columns.

    Parameters
    ----------
    scene_path : str
        The base scene file (messages, relative CAD paths).
    doc : dict
        Its parsed TOML.
    run : Run
    path : str
        Final results file.
    outputs : sequence of (probe, component, stat)

    Returns
    -------
    dict
        :func:`summarise` columns plus ``worker_time`` [s] (build + simulate on the worker).
    """
    from icada.errors import IcadaError
    from solver.errors import SolverError

    t0 = time.perf_counter()
    path = Path(path)
    # A previous attempt must not be mistaken for this one; a killed one leaves <id>.h5.part and
    # <id>.h5.part.tmp-<pid> files behind.
    for old in (path, *path.parent.glob(f"{path.name}.part*")):
        old.unlink(missing_ok=True)
    try:
        _simulate(scene_path, doc, run, path)
        row = summarise(path, list(doc.get("probes", {})), outputs)
    except (IcadaError, SolverError) as exc:
        row = _failure(str(exc))
    except Exception as exc:  # a bug in one run must not end the study: record it
        row = _failure(f"{type(exc).__name__}: {exc}")
    row["worker_time"] = time.perf_counter() - t0
    return row


Task = tuple[Run, tuple]


def iter_serial(tasks: Iterable[Task]) -> Iterator[tuple[Run, dict]]:
    """Run the tasks one after another in this process."""
    for run, args in tasks:
        yield run, execute(*args)


def iter_dask(client, tasks: Sequence[Task], poll: float = 0.1) -> Iterator[tuple[Run, dict]]:
    """Submit every task to ``client`` and yield ``(run, row)`` as they finish.

    A task lost with its worker (killed, out of memory) is recorded as a failure. Ctrl-C or
    SIGTERM (``timeout``, batch systems) raises KeyboardInterrupt here within ``poll`` seconds:
    while the client waits, either signal only sets a flag, because a KeyboardInterrupt raised
    wherever the main thread happens to be can land in one of distributed's garbage-collector
    callbacks, where Python swallows it ("Exception ignored in ...") and the study would run on.
    """
    from distributed import as_completed

    token = uuid.uuid4().hex[:8]  # this study's keys never collide with another client's
    futures = {}
    for run, args in tasks:
        fut = client.submit(execute, *args, key=f"icada-sweep-{run.id}-{token}", retries=0)
        futures[fut.key] = (fut, run)
    interrupted = threading.Event()
    previous = {}
    if threading.current_thread() is threading.main_thread():  # SIGTERM as `icada simulate`
        previous = {sig: signal.signal(sig, lambda *_: interrupted.set())
                    for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        remaining = as_completed([f for f, _ in futures.values()])
        while not remaining.is_empty():
            if interrupted.is_set():
                raise KeyboardInterrupt
            if not remaining.has_ready():
                time.sleep(poll)
                continue
            for fut in remaining.next_batch(block=False):
                if interrupted.is_set():  # runs of this batch not yet reported stay pending
                    raise KeyboardInterrupt
                run = futures[fut.key][1]
                try:
                    row = fut.result()
                except Exception as exc:  # the worker died or the task could not be sent
                    row = _failure(f"worker: {type(exc).__name__}: {exc}")
                yield run, row
        if interrupted.is_set():
            raise KeyboardInterrupt
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
        # interrupted: do not leave the cluster computing runs nobody waits for (the client
        # may already be closed when this generator is collected late)
        if client.status == "running":
            client.cancel([f for f, _ in futures.values()])
