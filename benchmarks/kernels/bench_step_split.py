"""What a step of the peer problems costs: compiled work against interpreted Python (issue 13).

The icada side of benchmarks/peers/run_peers.py (the scenes and settings it runs, through the
scene builder), one whole ``run`` per row, with the process CPU time split into

* ``kernels``: calls of the compiled (numba) functions of ``solver`` — element forces and
  tangents, the model's scatter, the Newton helpers of ``solver.integrators._newton_jit`` — timed
  one by one from Python, so each includes its dispatch (≈0.5–1 µs);
* ``lapack``: the dense LU (``dgetrf``) and solves (``dgetrs``) of the Newton matrix;
* ``python``: the rest — integrator and model bookkeeping in numpy/scipy calls, probes, output.

Every compiled function is wrapped only after a warm-up run (so nothing is compiled while
wrapped); the wrappers' own cost (a calibrated empty call each) is subtracted from the
compiled columns and the whole run. Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_step_split.py [--repeats 3] [--json PATH]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    ROOT,
    load_average,
    parser,
    print_table,
    single_blas_thread,
    write_json,
)

_CABLE = {"element.type": "cable2d", "force.model": "cable-eb"}


def _cases() -> list[tuple[str, str, dict, bool]]:
    """``(row, scene, overrides, drop the continuum rule key)``."""
    chain = "verification/eight_link_chain_stiff.toml"
    return [
        ("pendulum n=4 h=2.5e-3", "sweeps/pendulum.toml",
         {"geometry.n_elements": 4, "integrator.step": 2.5e-3}, False),
        ("elastica n=16", "verification/cantilever_elastica.toml", {"geometry.n_elements": 16},
         False),
        ("chain beam2d h=4e-3", chain, {"output.t_end": 1.0, "integrator.step": 4e-3}, False),
        ("chain cable2d h=4e-3", chain,
         {"output.t_end": 1.0, "integrator.step": 4e-3} | _CABLE, True),
    ]


def _build(scene: str, over: dict, drop_rule: bool):
    import tomllib

    from icada.scenes.builder import build
    from icada.scenes.parse import parse_scene

    path = ROOT / "samples" / scene
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    if drop_rule:
        doc["force"].pop("rule", None)
    return build(parse_scene(doc, path, over))


class _Split:
    """Wraps every compiled function of the loaded ``solver`` modules and LAPACK's getrf/getrs
    with CPU-time accumulators."""

    def __init__(self) -> None:
        self.acc = {"kernels": 0.0, "lapack": 0.0}
        self.calls = {"kernels": 0, "lapack": 0}
        self._undo: list[tuple[object, str, object]] = []

    def _wrap(self, owner, name: str, kind: str) -> None:
        fn = getattr(owner, name)
        acc, calls, clock = self.acc, self.calls, time.process_time

        def timed(*args, **kwargs):
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                acc[kind] += clock() - t0
                calls[kind] += 1

        self._undo.append((owner, name, fn))
        setattr(owner, name, timed)

    def __enter__(self):
        from numba.core.registry import CPUDispatcher
        from scipy.linalg import lapack

        for modname, mod in list(sys.modules.items()):
            if not modname.startswith("solver.") or mod is None:
                continue
            # where it is defined and where it is imported: a call goes through one of them
            for name, obj in list(vars(mod).items()):
                if isinstance(obj, CPUDispatcher):
                    self._wrap(mod, name, "kernels")
        for name in ("dgetrf", "dgetrs"):
            self._wrap(lapack, name, "lapack")
        return self

    def __exit__(self, *exc) -> None:
        for owner, name, fn in reversed(self._undo):
            setattr(owner, name, fn)


def _wrapper_cost() -> float:
    """CPU seconds one accumulator wrapper adds to a call (an empty function, least of 5)."""
    acc = {"k": 0.0}
    clock = time.process_time

    def empty():
        return None

    def timed():
        t0 = clock()
        try:
            return empty()
        finally:
            acc["k"] += clock() - t0

    best = np.inf
    for _ in range(5):
        t0 = clock()
        for _ in range(20000):
            timed()
        t1 = clock()
        for _ in range(20000):
            empty()
        best = min(best, ((t1 - t0) - (clock() - t1)) / 20000)
    return max(best, 0.0)


def run_row(scene: str, over: dict, drop_rule: bool, repeats: int, cost: float) -> dict:
    from icada.scenes.builder import run

    run(_build(scene, over, drop_rule), report=None)  # warm-up: load every compiled function
    best = None
    for _ in range(repeats):
        b = _build(scene, over, drop_rule)
        with _Split() as split:
            t0 = time.process_time()
            res = run(b, report=None)
            total = time.process_time() - t0
        n_calls = sum(split.calls.values())
        total -= n_calls * cost
        k = split.acc["kernels"] - split.calls["kernels"] * cost
        la = split.acc["lapack"] - split.calls["lapack"] * cost
        row = {"total": total, "kernels": k, "lapack": la, "python": total - k - la,
               "calls": split.calls["kernels"], "steps": int(res.counters["steps"]),
               "iters": int(res.counters["n_newton"])}
        if best is None or row["total"] < best["total"]:
            best = row
    best["us_step"] = best["total"] / max(best["steps"], 1) * 1e6
    best["us_iter"] = best["total"] / max(best["iters"], 1) * 1e6
    for key in ("kernels", "lapack", "python"):
        best[f"{key}_pct"] = 100 * best[key] / best["total"]
    return best


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=3)
    args = ap.parse_args(argv)
    load0 = load_average()
    cost = _wrapper_cost()
    rows = []
    with single_blas_thread():
        for name, scene, over, drop in _cases():
            rows.append({"row": name, **run_row(scene, over, drop, args.repeats, cost)})
            print(f"# {name} done", file=sys.stderr, flush=True)
    print_table(rows, [("row", "row", ""), ("total", "CPU s", ".4f"), ("steps", "steps", "d"),
                       ("iters", "Newton it.", "d"), ("us_step", "µs/step", ".0f"),
                       ("us_iter", "µs/iteration", ".0f"),
                       ("kernels_pct", "compiled %", ".0f"), ("lapack_pct", "LAPACK %", ".0f"),
                       ("python_pct", "Python %", ".0f")])
    load = (load0, load_average())
    print(f"wrapper cost {cost * 1e6:.2f} µs per call (subtracted); "
          f"1-min load average {load[0]:.2f} → {load[1]:.2f}")
    write_json(args.json, {"repeats": args.repeats, "load_avg_1min": load, "rows": rows},
               "step_split")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
