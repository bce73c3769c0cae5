"""What a step of the peer problems costs: compiled work against interpreted Python (issue 13).

The icada side of benchmarks/peers/run_peers.py (the scenes and settings it runs, through the
scene builder), one whole ``run`` per row, with the process CPU time split into

* ``kernels``: calls of the compiled (numba) functions of ``solver`` — element forces and
  tangents, the model's scatter, the Newton helpers of ``solver.integrators._newton_jit`` — timed
  one by one from Python, so each includes its dispatch (≈0.5–1 µs);
* ``lapack``: the dense LU (``dgetrf``) and solves (``dgetrs``) of the Newton matrix;
* ``python``: the rest — integrator and model bookkeeping in numpy/scipy calls, probes, output.

The CPU time is the least of ``--repeats`` plain runs; the split comes from as many runs with
every compiled function and LAPACK call wrapped by a CPU timer (installed after a warm-up run, so
nothing compiles while wrapped), each call's booked time less the timer's own overhead (calibrated
on an empty function), as shares of the plain run. Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_step_split.py [--repeats 3] [--quick]
        [--peers] [--json PATH]

``--peers`` runs the coarse rungs of run_peers.py instead (pendulum n = 2 and 4 at h = 5 ms,
elastica n = 8), where the fixed cost of a run weighs most.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    ROOT,
    load_average,
    parser,
    print_table,
    single_blas_thread,
    timed,
    write_json,
)

_CABLE = {"element.type": "cable2d", "force.model": "cable-eb"}


def _cases(peers: bool = False) -> list[tuple[str, str, dict, bool]]:
    """``(row, scene, overrides, drop the continuum rule key)``; ``peers``: the coarse rungs of
    benchmarks/peers/run_peers.py."""
    if peers:
        pend = [(f"pendulum n={n} h=5e-3", "sweeps/pendulum.toml",
                 {"geometry.n_elements": n, "integrator.step": 5e-3}, False) for n in (2, 4)]
        return [*pend, ("elastica n=8", "verification/cantilever_elastica.toml",
                        {"geometry.n_elements": 8}, False)]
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
        self._undo.append((owner, name, fn))
        setattr(owner, name, _accumulating(fn, self.acc, self.calls, kind))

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


def _accumulating(fn, acc: dict, calls: dict, kind: str):
    """``fn`` with its CPU seconds added to ``acc[kind]`` and its calls counted in ``calls``."""

    def wrapped(*args, **kwargs):
        t = timed(lambda: fn(*args, **kwargs))
        acc[kind] += t.cpu
        calls[kind] += 1
        return t.value

    return wrapped


def _inner_cost() -> float:
    """CPU seconds the accumulating wrapper books on an empty function's call (its own timer
    overhead inside the measured interval), least of 5 batches."""

    def empty():
        return None

    best = float("inf")
    for _ in range(5):
        acc, calls = {"k": 0.0}, {"k": 0}
        wrapped = _accumulating(empty, acc, calls, "k")
        for _ in range(20000):
            wrapped()
        best = min(best, acc["k"] / calls["k"])
    return best


def run_row(scene: str, over: dict, drop_rule: bool, repeats: int, inner: float) -> dict:
    """Least CPU time of ``repeats`` plain runs and the split of the fastest wrapped run."""
    from icada.scenes.builder import run

    run(_build(scene, over, drop_rule), report=None)  # warm-up: load every compiled function
    total, split_best = float("inf"), None
    for _ in range(repeats):
        b = _build(scene, over, drop_rule)
        t = timed(lambda b=b: run(b, report=None))
        total, res = min(total, t.cpu), t.value
        b = _build(scene, over, drop_rule)
        with _Split() as split:
            tw = timed(lambda b=b: run(b, report=None))
        if split_best is None or tw.cpu < split_best[0]:
            split_best = (tw.cpu, dict(split.acc), dict(split.calls))
    _, acc, calls = split_best
    row = {"total": total, "steps": int(res.counters["steps"]),
           "iters": int(res.counters["n_newton"]), "calls": calls["kernels"]}
    for key in ("kernels", "lapack"):
        row[key] = acc[key] - calls[key] * inner
        row[f"{key}_pct"] = 100 * row[key] / total
    row["python_pct"] = 100 - row["kernels_pct"] - row["lapack_pct"]
    row["us_step"] = total / max(row["steps"], 1) * 1e6
    row["us_iter"] = total / max(row["iters"], 1) * 1e6
    return row


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=3)
    ap.add_argument("--peers", action="store_true", help="the coarse rungs of run_peers.py")
    args = ap.parse_args(argv)
    load0 = load_average()
    inner = _inner_cost()
    rows, cases = [], _cases(args.peers)
    if args.quick:
        cases, args.repeats = cases[:1], 1
    with single_blas_thread():
        for name, scene, over, drop in cases:
            rows.append({"row": name, **run_row(scene, over, drop, args.repeats, inner)})
            print(f"# {name} done", file=sys.stderr, flush=True)
    print_table(rows, [("row", "row", ""), ("total", "CPU s", ".4f"), ("steps", "steps", "d"),
                       ("iters", "Newton it.", "d"), ("us_step", "µs/step", ".0f"),
                       ("us_iter", "µs/iteration", ".0f"),
                       ("kernels_pct", "compiled %", ".0f"), ("lapack_pct", "LAPACK %", ".0f"),
                       ("python_pct", "Python %", ".0f")])
    load = (load0, load_average())
    print(f"timer overhead {inner * 1e6:.2f} µs per wrapped call (subtracted); "
          f"1-min load average {load[0]:.2f} → {load[1]:.2f}")
    write_json(args.json, {"repeats": args.repeats, "load_avg_1min": load, "rows": rows},
               "step_split")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
