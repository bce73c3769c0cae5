"""icada and Exudyn side by side at equal error: static cantilever elastica and the flexible
pendulum, one after the other in this process. Usage::

    pip install exudyn            # only for this benchmark
    python benchmarks/peers/run_peers.py [--json benchmarks/peers/results.json] [--repeats 3]

Accuracy measure (the same for both codes): the relative norm of the tip error, each code against
the exact solution of *its own* constitutive law (the two cable laws differ by O(axial strain)):
for the elastica the extensible elastica of :func:`icada.bench.elastica` (``cable_eb`` /
``exudyn`` law), for the pendulum the code's own finest run (16 elements, h = 1.25e-4 s). The
ratio column is icada's wall time over Exudyn's for the cheapest run of each reaching the level.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
LEVELS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)

E, B, H, L = 2.07e11, 0.1, 0.1, 2.0
EA, EI = E * B * H, E * B * H**3 / 12
P_TIP = 5 * EI / L**2  # the cantilever_elastica scene: PL²/EI = 5


def _median(fn, repeats):
    """Result and median wall time of ``repeats`` runs after one untimed warm-up (both codes pay
    one-off costs on a first call: imports, einsum planning, Exudyn's system set-up)."""
    fn()
    vals = [fn() for _ in range(repeats)]
    return vals[0][0], float(np.median([v[1] for v in vals]))


def _icada(scene: str, overrides: dict, probe: str):
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(ROOT / "samples" / scene, overrides))
    t0 = time.perf_counter()
    res = run(b)
    wall = time.perf_counter() - t0
    if not res.success:
        return np.full(2, np.nan), wall
    return res.probes[probe][-1], wall


def elastica_rows(repeats: int) -> list[dict]:
    import exudyn_cases as ex

    from icada.bench import elastica

    refs = {
        "icada": elastica(L, EA, EI, [0, -P_TIP], law="cable_eb"),
        "exudyn": elastica(L, EA, EI, [0, -P_TIP], law="exudyn"),
    }
    rows = []
    for n in (2, 4, 8, 16, 32):
        runs = {
            "icada": lambda n=n: _icada(
                "verification/cantilever_elastica.toml", {"geometry.n_elements": n}, "tip"
            ),
            "exudyn": lambda n=n: ex.cantilever(n, 10),
        }
        for code, fn in runs.items():
            u, wall = _median(fn, repeats)
            err = float(np.linalg.norm(u - refs[code]) / np.linalg.norm(refs[code]))
            rows.append(
                {
                    "problem": "cantilever elastica",
                    "code": code,
                    "setting": f"n={n}",
                    "error": err,
                    "time": wall,
                }
            )
            print(f"elastica {code:6s} n={n:<3d} err {err:.2e}  {wall:.4f} s", flush=True)
    return rows


def pendulum_rows(repeats: int) -> list[dict]:
    import exudyn_cases as ex

    over = lambda n, h: {"geometry.n_elements": n, "integrator.step": h}  # noqa: E731
    fine = {
        "icada": _icada("sweeps/pendulum.toml", over(16, 1.25e-4), "tip")[0],
        "exudyn": ex.pendulum(16, 1.25e-4)[0],
    }
    rows = []
    for n, h in ((2, 5e-3), (4, 5e-3), (4, 2.5e-3), (4, 1e-3), (8, 1e-3), (8, 5e-4)):
        runs = {
            "icada": lambda n=n, h=h: _icada("sweeps/pendulum.toml", over(n, h), "tip"),
            "exudyn": lambda n=n, h=h: ex.pendulum(n, h),
        }
        for code, fn in runs.items():
            r, wall = _median(fn, repeats)
            err = float(np.linalg.norm(r - fine[code]) / L_PEND)
            rows.append(
                {
                    "problem": "flexible pendulum",
                    "code": code,
                    "setting": f"n={n} h={h:g}",
                    "error": err,
                    "time": wall,
                }
            )
            print(f"pendulum {code:6s} n={n} h={h:g} err {err:.2e}  {wall:.4f} s", flush=True)
    return rows


L_PEND = 1.0

#: Why icada is slower and what would close the gap (cProfile of the pendulum scene, 4 elements,
#: 50 HHT steps: 0.198 s, 100 Newton iterations, 100 LU factorisations, 251 force calls).
NOTES = """Why icada is slower at equal error (profile: `python -m cProfile` of the 4-element
pendulum, 50 HHT steps, 0.20 s): the time is Python/numpy overhead per call, not arithmetic.
One planar cable force evaluation of 4 elements costs ~0.3 ms (`solver/forces/cable_eb.py`
`_planar`, dozens of numpy calls on arrays of a few dozen numbers), the Newton loop does ~5 scipy.sparse
mat-vecs per iteration (519 `__matmul__` calls, 43 ms of 198 ms) and factorises the Jacobian at
every iteration (full Newton, 100 LU for 50 steps). Exudyn runs a comparable implicit Newton scheme in C++
(5–30 µs per step for this size, measured above). The gap is largest for small models (pendulum: 140–250×) and
shrinks as element work dominates (elastica: 78× at 4 elements, 6× at 8, 1.6× at 32). What would close it:
(1) modified Newton by default for HHT/statics (the option exists: reuse the factorisation,
fewer LU); (2) dense LAPACK path instead of scipy.sparse below ~300 DOF (removes the sparse call
overhead); (3) a compiled (numba) element kernel for cable_eb forces and tangents, which removes the
per-call numpy overhead (~0.3 ms per call at 4 elements). At the finest pendulum rungs icada is
faster (Exudyn's 8-element pendulum runs take ~0.85 s, 100× its 4-element
runs; cause not investigated)."""


def equal_error(rows: list[dict]) -> list[dict]:
    """Per problem and error level: cheapest run of each code reaching it and the time ratio."""
    out = []
    for prob in dict.fromkeys(r["problem"] for r in rows):
        for lv in LEVELS:
            best = {}
            for code in ("icada", "exudyn"):
                ok = [
                    r
                    for r in rows
                    if r["problem"] == prob
                    and r["code"] == code
                    and np.isfinite(r["error"])
                    and r["error"] <= lv
                ]
                best[code] = min(ok, key=lambda r: r["time"]) if ok else None
            if best["icada"] and best["exudyn"]:
                out.append(
                    {
                        "problem": prob,
                        "level": lv,
                        "icada": best["icada"],
                        "exudyn": best["exudyn"],
                        "ratio": best["icada"]["time"] / best["exudyn"]["time"],
                    }
                )
    return out


def to_markdown(doc: dict) -> str:
    """The peers section of docs/benchmarks.md."""
    lines = [
        "## Peers: icada vs Exudyn at equal error",
        "",
        f"Exudyn {doc.get('exudyn_version', '?')}, `python benchmarks/peers/run_peers.py`. "
        "Each code against the exact solution of its own cable law (elastica) or its own "
        "finest run (pendulum); wall time of the solve only, model building excluded.",
        "",
        "| problem | error ≤ | icada (setting, s) | Exudyn (setting, s) | icada / Exudyn |",
        "|---|---:|---|---|---:|",
    ]
    for e in doc["equal_error"]:
        i, x = e["icada"], e["exudyn"]
        lines.append(
            f"| {e['problem']} | {e['level']:g} | {i['setting']}, {i['time']:.3g} | "
            f"{x['setting']}, {x['time']:.3g} | {e['ratio']:.2g} |"
        )
    lines += [
        "",
        "All runs:",
        "",
        "| problem | code | setting | error | time [s] |",
        "|---|---|---|---:|---:|",
    ]
    for r in doc["rows"]:
        lines.append(
            f"| {r['problem']} | {r['code']} | {r['setting']} | {r['error']:.2e} | "
            f"{r['time']:.3g} |"
        )
    if doc.get("notes"):
        lines += ["", doc["notes"]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=str(HERE / "results.json"))
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    import exudyn

    rows = elastica_rows(args.repeats) + pendulum_rows(args.repeats)
    doc = {
        "exudyn_version": exudyn.__version__,
        "rows": rows,
        "equal_error": equal_error(rows),
        "notes": NOTES,
    }
    Path(args.json).write_text(json.dumps(doc, indent=1))
    print(to_markdown(doc))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
