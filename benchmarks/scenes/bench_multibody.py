"""Multibody tangent assembly and modified Newton on the belt drives (issue 7).

Three tables:

* ``assembly``: median CPU µs of one tangent of the belt peer system (benchmarks/peers/
  belt_drive.py, ``cable2d`` loop of ``n`` elements, two rotors): the sparse route
  ``MultibodySystem.tangent`` (COO/CSR blocks) against ``dense_tangent`` (in place into dense
  arrays, what the dense Newton path uses), and of its parts (mesh tangent, contact Jacobian);
* ``belt``: ``icada_belt(n, h, newton=…)``, full and modified Newton: CPU s, CPU ms per step,
  factorisations, residuals, rejected / retried steps and the error ``max |ω2 − ω2_ref| / ω1``
  at the sample times, ``ω2_ref`` from ``--reference`` (a JSON with ``omega2``, e.g. a
  ``--write-reference`` run of the fine peer setting n = 48, h = 2.5e-4, ≈ 3 min);
* ``planar``: samples/drives/belt_drive_planar.toml over ``--t-end`` (0.1 s), full and modified,
  with the difference of the final probes between the two.

Runs alternate full / modified ``--repeats`` times; medians are reported with the 1-min load
average (the machine is shared: CPU time of this process is the steadier figure).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_multibody.py [--repeats 3] [--quick]
        [--json PATH]
        [--reference REF.json | --write-reference REF.json] [--skip-planar]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    ROOT,
    cpu_per_call_interleaved,
    format_table,
    load_average,
    parser,
    timed,
    write_json,
)

sys.path.insert(0, str(ROOT / "benchmarks" / "peers"))

PLANAR = ROOT / "samples" / "drives" / "belt_drive_planar.toml"


def _median_us(fn, repeats: int = 7) -> float:
    """Median CPU µs per call over ``repeats`` batches of at least 20 ms."""
    return 1e6 * cpu_per_call_interleaved([fn], repeats, 0.02, reduce=np.median)[0]


def _belt_system(n: int):
    """The peer belt system at a state from a short run (contact active, belt moving)."""
    import belt_drive as bd

    from solver.simulate import simulate

    captured = {}
    orig = simulate

    def grab(system, span, q0, v0, **kw):  # icada_belt builds the system and calls simulate
        captured["system"] = system
        kw["output_times"] = np.array([0.0, 0.06])
        kw.pop("probes", None)
        res = orig(system, (0.0, 0.06), q0, v0, **kw)
        captured["state"] = (0.06, res.q[-1], res.v[-1])
        raise StopIteration

    import solver.simulate as ss

    ss.simulate = grab
    try:
        bd.icada_belt(n, 1e-3)
    except StopIteration:
        pass
    finally:
        ss.simulate = orig
    return captured["system"], captured["state"]


def assembly_rows(sizes=(16, 32)) -> list[dict]:
    rows = []
    for n in sizes:
        system, (t, q, v) = _belt_system(n)
        ms = system.mesh_slice
        Ks = system.tangent(t, q, v)[0].toarray()
        Kd = system.dense_tangent(t, q, v)[0]
        rows.append(
            {
                "n_elements": n,
                "unknowns": system.n,
                # each timed call runs inside this iteration: the loop variables are current
                "sparse_us": _median_us(lambda: system.tangent(t, q, v)),  # noqa: B023
                "dense_us": _median_us(lambda: system.dense_tangent(t, q, v)),  # noqa: B023
                "mesh_us": _median_us(lambda: system.model.tangent(t, q[ms], v[ms])),  # noqa: B023
                "contact_us": _median_us(lambda: system.contact_state(t, q, v, True)),  # noqa: B023
                "max_rel_diff": float(np.abs(Kd - Ks).max() / np.abs(Ks).max()),
                "load_1min": load_average(),
            }
        )
    return rows


def _counters_row(name, newton, cpu, wall, c) -> dict:
    return {
        "case": name,
        "newton": newton,
        "cpu_s": cpu,
        "wall_s": wall,
        "cpu_ms_per_step": 1e3 * cpu / max(c["steps"], 1),
        "steps": c["steps"],
        "factorisations": c["nlu"],
        "residuals": c["nfev"],
        "newton_solves": c["n_newton"],
        "rejected": c["n_rejected"],
        "retried": c.get("n_retried", 0),
        "load_1min": load_average(),
    }


def belt_rows(n: int, h: float, repeats: int, ref: np.ndarray | None) -> list[dict]:
    from belt_drive import BELT, icada_belt

    runs: dict[str, list] = {"full": [], "modified": []}
    for _ in range(repeats):
        for newton in runs:  # alternate, so that load changes hit both alike
            t = timed(lambda newton=newton: icada_belt(n, h, newton=newton))
            r, wall = t.value
            runs[newton].append((t.cpu, wall, r))
    rows = []
    for newton, vals in runs.items():
        r = vals[0][2]
        row = _counters_row(
            f"belt n={n} h={h:g}",
            newton,
            float(np.median([x[0] for x in vals])),
            float(np.median([x[1] for x in vals])),
            r["counters"],
        )
        row["omega2"] = [float(x) for x in r["omega2"]]
        if ref is not None:
            row["error"] = float(np.max(np.abs(r["omega2"] - ref)) / BELT["omega"])
        rows.append(row)
    return rows


def planar_rows(t_end: float, repeats: int) -> list[dict]:
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    runs: dict[str, list] = {"full": [], "modified": []}
    for _ in range(repeats):
        for newton in runs:
            t = timed(lambda newton=newton: run(
                build(load_scene(PLANAR, {"integrator.newton": newton})), t_end=t_end,
                report=None))
            runs[newton].append((t.cpu, t.wall, t.value))
    final = {k: {p: np.asarray(v)[-1].ravel() for p, v in x[0][2].probes.items()}
             for k, x in runs.items()}
    rows = []
    for newton, vals in runs.items():
        res = vals[0][2]
        row = _counters_row(
            f"planar {t_end:g} s",
            newton,
            float(np.median([x[0] for x in vals])),
            float(np.median([x[1] for x in vals])),
            res.counters,
        )
        row["success"] = bool(res.success)
        # largest difference of the final probes from the full-Newton run, per probe
        row["probe_diff"] = {
            p: float(np.abs(final[newton][p] - final["full"][p]).max()) for p in final["full"]
        }
        rows.append(row)
    return rows


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=3)
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--t-end", type=float, default=0.1, help="planar drive run length [s]")
    ap.add_argument("--reference", type=Path, help="JSON with the reference omega2")
    ap.add_argument("--write-reference", type=Path, help="run n=48, h=2.5e-4 and save it")
    ap.add_argument("--skip-planar", action="store_true")
    args = ap.parse_args(argv)
    if args.quick:
        args.n, args.h, args.t_end, args.repeats = 4, 4e-3, 0.01, 1

    ref = None
    if args.write_reference:
        from belt_drive import icada_belt

        r, wall = icada_belt(48, 2.5e-4)
        doc = {"n": 48, "h": 2.5e-4, "wall": wall, "omega2": [float(x) for x in r["omega2"]]}
        args.write_reference.write_text(json.dumps(doc))
        ref = np.array(doc["omega2"])
    elif args.reference:
        ref = np.array(json.loads(args.reference.read_text())["omega2"])

    out = {"load_1min_start": load_average()}
    out["assembly"] = assembly_rows((8,) if args.quick else (16, 32))
    print(format_table(out["assembly"], list(out["assembly"][0])), flush=True)
    out["belt"] = belt_rows(args.n, args.h, args.repeats, ref)
    keys = ["case", "newton", "cpu_s", "wall_s", "cpu_ms_per_step", "steps", "factorisations",
            "residuals", "rejected", "retried", "error", "load_1min"]
    print(format_table(out["belt"], keys), flush=True)
    if not args.skip_planar:
        out["planar"] = planar_rows(args.t_end, args.repeats)
        print(format_table(out["planar"], keys[:-2] + ["probe_diff", "load_1min"]), flush=True)
    write_json(args.json, out, "multibody")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
