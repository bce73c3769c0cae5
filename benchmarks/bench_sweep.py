"""Speed-up of a design study on the local Dask cluster over running the same runs one by one.

``python benchmarks/bench_sweep.py [--runs 16] [--workers N] [--t-end 1] [--json PATH]`` runs a
study of ``samples/sweeps/pendulum.toml`` (``material.E`` over a log range of ``--runs`` values,
``output.t_end`` set for every run, default 1 s = 1000 steps) twice into fresh directories:
serially in this process (after one warm-up run, so imports are not counted) and on
``icada.sweep``'s default local cluster with ``--workers`` single-threaded worker processes
(start-up, worker imports and teardown included). It prints a table and optionally writes it as
JSON. The cluster start-up alone is timed too.

Read the speed-up with the load average printed beside it: on a shared machine with the kernel's
autogroup scheduling (``/proc/sys/kernel/sched_autogroup_enabled`` = 1), all processes of one
session share one CPU share, so with other sessions busy the workers together get no more CPU than
the serial run did, and the speed-up drops towards 1 whatever the number of workers.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from icada.sweep import plan, run_study

SCENE = Path(__file__).resolve().parents[1] / "samples" / "sweeps" / "pendulum.toml"


def _study(directory: Path, runs: int, t_end: float):
    return plan(SCENE, {"material.E": f"log:1e9:1e11:{runs}"}, directory=directory,
                fixed={"output.t_end": t_end, "output.n_outputs": 21})


def _timed(study, scheduler, workers=None) -> tuple[float, np.ndarray]:
    t0 = time.perf_counter()
    table, prog = run_study(study, scheduler=scheduler, n_workers=workers)
    wall = time.perf_counter() - t0
    if prog.executed != len(study.runs) or prog.failed:
        raise RuntimeError(f"benchmark study: {prog.line()}")
    return wall, table


def _startup(workers: int) -> float:
    """Seconds to start a local cluster, import icada.sweep on every worker, and close it."""
    from distributed import Client

    from icada.sweep.api import _local_cluster

    t0 = time.perf_counter()
    with _local_cluster(workers) as cluster, Client(cluster) as client:
        client.run(lambda: __import__("icada.sweep.runner") and None)
    return time.perf_counter() - t0


def run(runs: int, workers: int, t_end: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _timed(_study(tmp / "warm", 1, t_end), "serial")  # imports, first-call costs
        serial, t_serial = _timed(_study(tmp / "serial", runs, t_end), "serial")
        local, t_local = _timed(_study(tmp / "local", runs, t_end), "local", workers)
    # serial and worker runs differ only by round-off (workers run with OMP_NUM_THREADS=1)
    diff = float(np.max(np.abs(t_serial["tip.1.end"] - t_local["tip.1.end"])
                        / np.abs(t_serial["tip.1.end"])))
    return {"runs": runs, "workers": workers, "cores": os.cpu_count(), "t_end": t_end,
            "steps_per_run": int(t_serial["steps"][0]),
            "serial_s": serial, "local_s": local, "speedup": serial / local,
            "startup_s": _startup(workers),
            "integration_s_serial": float(t_serial["wall_time"].sum()),
            "integration_s_local": float(t_local["wall_time"].sum()),
            "max_rel_diff_tip_y": diff,
            "load_average": os.getloadavg()[0], "sched_autogroup": _autogroup()}


def _autogroup() -> str:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()
    except OSError:
        return "n/a"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--t-end", type=float, default=1.0, help="simulated seconds per run")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    r = run(args.runs, args.workers, args.t_end)
    print(f"{'runs':>5}{'workers':>8}{'steps/run':>10}{'serial s':>10}{'local s':>9}"
          f"{'speed-up':>9}{'start-up s':>11}{'Σ integ. ser/loc s':>20}{'Δtip/tip':>10}{'load':>6}")
    print(f"{r['runs']:>5}{r['workers']:>8}{r['steps_per_run']:>10}{r['serial_s']:>10.2f}"
          f"{r['local_s']:>9.2f}{r['speedup']:>9.2f}{r['startup_s']:>11.2f}"
          f"{r['integration_s_serial']:>10.2f}/{r['integration_s_local']:<9.2f}"
          f"{r['max_rel_diff_tip_y']:>10.1e}{r['load_average']:>6.1f}")
    if args.json:
        args.json.write_text(json.dumps(r, indent=2))


if __name__ == "__main__":
    main()
