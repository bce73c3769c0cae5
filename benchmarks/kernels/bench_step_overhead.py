"""Per-step cost of the implicit solver on the icada side of the peer comparison (issue 7).

The scenes and settings of benchmarks/peers/run_peers.py, icada only, through the scene builder
(as the peers run them), with the work counters and the per-step time:

* flexible pendulum (samples/sweeps/pendulum.toml, HHT, 0.05 s): n = 2, 4 at h = 5 ms,
  n = 4 at h = 1 ms, n = 8 at h = 1 ms;
* static cantilever elastica (samples/verification/cantilever_elastica.toml): n = 4, 8, 16;
* stiff eight-link chain (samples/verification/eight_link_chain_stiff.toml, generalized-α,
  1 s): h = 2 ms, 1 ms; beam2d (continuum) and cable2d (cable-eb).

Each row: median wall and CPU time of ``--repeats`` runs after a warm-up (build excluded; on a
loaded machine the CPU time of this process is the steadier figure), CPU µs per step,
force / tangent evaluations and factorisations per step, and the last value of the scene's first
probe (so that two runs, e.g. before and after a change or full against modified Newton, can be
compared at equal results). ``--newton modified`` runs the dynamic rows with modified Newton.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_step_overhead.py [--repeats 5] [--quick]
        [--newton full|modified] [--json PATH] [--profile ROW]

``--profile ROW`` (e.g. ``pendulum-n2-h0.005``) prints the pyinstrument tree of that row
(pyinstrument is a benchmark-only tool, not a dependency).
"""

from __future__ import annotations

import sys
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


def _cases(quick: bool) -> list[tuple[str, str, dict]]:
    pend = "sweeps/pendulum.toml"
    elas = "verification/cantilever_elastica.toml"
    chain = "verification/eight_link_chain_stiff.toml"
    rows = []
    for n, h in ((2, 5e-3), (4, 5e-3), (4, 1e-3), (8, 1e-3)):
        rows.append(
            (f"pendulum-n{n}-h{h:g}", pend, {"geometry.n_elements": n, "integrator.step": h})
        )
    for n in (4, 8, 16):
        rows.append((f"elastica-n{n}", elas, {"geometry.n_elements": n}))
    cable = {"element.type": "cable2d", "force.model": "cable-eb"}
    for h in (2e-3, 1e-3):
        over = {"output.t_end": 1.0, "integrator.step": h}
        rows.append((f"chain-beam2d-h{h:g}", chain, over))
        rows.append((f"chain-cable2d-h{h:g}", chain, over | cable))
    if quick:
        rows = [r for r in rows if not r[0].startswith("chain") or r[0].endswith("h0.002")]
    return rows


def _build(scene: str, over: dict, newton: str):
    import tomllib

    from icada.scenes.builder import build
    from icada.scenes.parse import parse_scene

    path = ROOT / "samples" / scene
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    if over.get("force.model") == "cable-eb":
        doc["force"].pop("rule", None)  # a continuum quadrature key the cable model refuses
    b = build(parse_scene(doc, path, over))
    if newton != "full" and b.method in ("hht", "genalpha"):
        b.options["newton"] = newton
    return b


def _runner():
    import inspect

    from icada.scenes.builder import run

    # quiet automatic-step reports where the builder has them (older checkouts do not)
    quiet = "report" in inspect.signature(run).parameters
    return (lambda b: run(b, report=None)) if quiet else run


def run_row(scene: str, over: dict, repeats: int, newton: str) -> dict:
    """Median wall time and counters of one scene."""
    run = _runner()

    walls, cpus, res = [], [], None
    for i in range(repeats + 1):
        b = _build(scene, over, newton)
        t = timed(lambda b=b: run(b))
        res = t.value
        if i:  # the first run warms caches (imports, einsum paths)
            walls.append(t.wall)
            cpus.append(t.cpu)
    c = res.counters
    steps = max(int(c.get("steps", 0)), 1)
    probe = next(iter(res.probes.values()))
    return {
        "success": bool(res.success),
        "wall": float(np.median(walls)),
        "cpu": float(np.median(cpus)),
        "us_per_step": float(np.median(cpus)) / steps * 1e6,
        "steps": steps,
        "nfev": int(c.get("nfev", 0)),
        "njev": int(c.get("njev", 0)),
        "nlu": int(c.get("nlu", 0)),
        "last": np.asarray(probe[-1], dtype=float).ravel().tolist(),
    }


def profile_row(scene: str, over: dict, newton: str, repeats: int = 20) -> str:
    from pyinstrument import Profiler

    run = _runner()
    builds = [_build(scene, over, newton) for _ in range(repeats + 1)]
    run(builds[0])
    p = Profiler(interval=0.0002)
    p.start()
    for b in builds[1:]:
        run(b)
    p.stop()
    return p.output_text(unicode=False, show_all=False)


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=5)
    ap.add_argument("--newton", choices=("full", "modified"), default="full")
    ap.add_argument("--profile", metavar="ROW")
    args = ap.parse_args(argv)
    cases = _cases(args.quick)
    if args.quick:
        cases, args.repeats = cases[:1], 1
    if args.profile:
        match = [c for c in cases if c[0] == args.profile]
        if not match:
            ap.error(f"--profile: no row {args.profile!r}; rows: {', '.join(c[0] for c in cases)}")
        print(profile_row(match[0][1], match[0][2], args.newton))
        return 0
    load0 = load_average()
    out = []
    for name, scene, over in cases:
        r = run_row(scene, over, args.repeats, args.newton)
        out.append({"row": name, **r, "fev_per_step": r["nfev"] / r["steps"],
                    "lu_per_step": r["nlu"] / r["steps"],
                    "probe": " ".join(f"{x:.10g}" for x in r["last"][:2])
                    + ("" if r["success"] else "  FAILED")})
        print(f"# {name} done", file=sys.stderr, flush=True)
    print_table(out, [("row", "row", ""), ("wall", "wall s", ".4f"), ("cpu", "cpu s", ".4f"),
                      ("us_per_step", "µs/step", ".1f"), ("steps", "steps", "d"),
                      ("fev_per_step", "fev/st", ".2f"), ("lu_per_step", "lu/st", ".2f"),
                      ("probe", "last probe value", "")])
    load = (load0, load_average())
    print(f"1-min load average {load[0]:.2f} → {load[1]:.2f}")
    write_json(args.json, {"newton": args.newton, "repeats": args.repeats,
                           "load_avg_1min": load, "rows": out}, "step_overhead")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
