"""Speed-up of a design study on the local Dask cluster over running the same runs one by one.

``python benchmarks/tools/bench_sweep.py [--runs 16] [--workers N] [--t-end 1] [--quick]
[--json PATH]`` runs a study of ``samples/sweeps/pendulum.toml`` (``material.E`` over a log range of ``--runs`` values,
``output.t_end`` set for every run, default 1 s = 1000 steps) twice into fresh directories:
serially in this process (after one warm-up run, so imports are not counted) and on
``icada.sweep``'s default local cluster with ``--workers`` single-threaded worker processes
(start-up, worker imports and teardown included). It prints a table and optionally writes it as
JSON. The cluster start-up alone is timed too.

Read the speed-up with the load average printed beside it: on a shared machine with the kernel's
autogroup scheduling (``/proc/sys/kernel/sched_autogroup_enabled`` = 1), all processes of one
session share one CPU share, so with other sessions busy the workers together get no more CPU than
the serial run did, and the speed-up drops towards 1 whatever the number of workers. Wall time, not CPU time: the runs
are in other processes.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    ROOT,
    load_average,
    parser,
    print_table,
    timed,
    write_json,
)
from icada.sweep import plan, run_study  # noqa: E402

SCENE = ROOT / "samples" / "sweeps" / "pendulum.toml"


def _study(directory: Path, runs: int, t_end: float):
    return plan(SCENE, {"material.E": f"log:1e9:1e11:{runs}"}, directory=directory,
                fixed={"output.t_end": t_end, "output.n_outputs": 21})


def _timed(study, scheduler, workers=None) -> tuple[float, np.ndarray]:
    t = timed(lambda: run_study(study, scheduler=scheduler, n_workers=workers))
    (table, prog), wall = t.value, t.wall
    if prog.executed != len(study.runs) or prog.failed:
        raise RuntimeError(f"benchmark study: {prog.line()}")
    return wall, table


def _startup(workers: int) -> float:
    """Seconds to start a local cluster, import icada.sweep on every worker, and close it."""
    from distributed import Client

    from icada.sweep.api import _local_cluster

    def start_stop():
        with _local_cluster(workers) as cluster, Client(cluster) as client:
            client.run(lambda: __import__("icada.sweep.runner") and None)

    return timed(start_stop).wall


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
            "load_average": load_average(), "sched_autogroup": _autogroup()}


def _autogroup() -> str:
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()
    except OSError:
        return "n/a"


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--t-end", type=float, default=1.0, help="simulated seconds per run")
    args = ap.parse_args(argv)
    if args.quick:
        args.runs, args.workers, args.t_end = 2, 1, 0.01
    r = run(args.runs, args.workers, args.t_end)
    print_table([r], [("runs", "runs", "d"), ("workers", "workers", "d"),
                      ("steps_per_run", "steps/run", "d"), ("serial_s", "serial s", ".2f"),
                      ("local_s", "local s", ".2f"), ("speedup", "speed-up", ".2f"),
                      ("startup_s", "start-up s", ".2f"),
                      ("integration_s_serial", "Σ integ. serial s", ".2f"),
                      ("integration_s_local", "Σ integ. local s", ".2f"),
                      ("max_rel_diff_tip_y", "Δtip/tip", ".1e"), ("load_average", "load", ".1f")])
    write_json(args.json, r, "sweep")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
