"""Timings of the geometry kernels: curve evaluation/derivatives, knot insertion, surfaces.

Usage: ``python benchmarks/bench_geometry.py [--json PATH] [--repeat N]``. Prints one row per case
with the best wall time of N repeats. Target (issue 2): 10^6 evaluations of a cubic curve with 100
spans in <= 0.2 s.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import numpy as np

from icada.geometry import BSplineCurve, BSplineSurface, fit_points


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """Best wall time of ``repeat`` calls, in seconds."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def cubic_curve(rng: np.random.Generator, spans: int, rational: bool) -> BSplineCurve:
    knots = np.concatenate([[0.0] * 3, np.linspace(0.0, 1.0, spans + 1), [1.0] * 3])
    n_cp = spans + 3
    w = rng.uniform(0.5, 2.0, n_cp) if rational else None
    return BSplineCurve(3, knots, rng.normal(size=(n_cp, 3)), w)


def cases(rng: np.random.Generator) -> list[tuple[str, int, Callable[[], object]]]:
    c, cw = cubic_curve(rng, 100, False), cubic_curve(rng, 100, True)
    u = rng.random(10**6)
    u5 = u[: 10**5]
    s = BSplineSurface(
        (3, 3),
        tuple(np.concatenate([[0.0] * 3, np.linspace(0, 1, 21), [1.0] * 3]) for _ in range(2)),
        rng.normal(size=(23, 23, 3)),
        rng.uniform(0.5, 2, (23, 23)),
    )
    v5 = rng.random(10**5)
    new_knots = np.sort(rng.random(100))
    doubled = c.refine(c.breakpoints()[0])  # every interior knot twice: 100 copies removable
    t = np.linspace(0, np.pi, 1000)
    arc = np.column_stack([np.cos(t), np.sin(t), 0.1 * t])
    return [
        ("curve evaluate, cubic, 100 spans", u.size, lambda: c.evaluate(u)),
        ("NURBS curve evaluate, cubic, 100 spans", u.size, lambda: cw.evaluate(u)),
        ("curve derivatives order 1", u.size, lambda: c.derivatives(u, 1)),
        ("curve derivatives order 2", u.size, lambda: c.derivatives(u, 2)),
        ("NURBS curve derivatives order 2", u.size, lambda: cw.derivatives(u, 2)),
        ("curve basis_matrix (csr)", u5.size, lambda: c.basis_matrix(u5)),
        ("curve refine, 100 knots", 100, lambda: c.refine(new_knots)),
        ("curve bezier_segments", 100, lambda: cw.bezier_segments()),
        ("curve elevate_degree(1)", 100, lambda: cw.elevate_degree(1)),
        ("curve simplified(1e-9), 99 removable", 99, lambda: doubled.simplified(1e-9)),
        ("NURBS curve bounding_box (exact)", 100, lambda: cw.bounding_box()),
        ("NURBS curve hodograph", 100, lambda: cw.hodograph()),
        ("fit_points tol 1e-6, 1000 points", 1000, lambda: fit_points(arc, 3, tol=1e-6)),
        ("NURBS surface evaluate, bicubic 20x20", u5.size, lambda: s.evaluate(u5, v5)),
        ("NURBS surface derivatives order 1", u5.size, lambda: s.derivatives(u5, v5, 1)),
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    rows = []
    for name, count, fn in cases(rng):
        fn()  # warm-up
        t = best_time(fn, args.repeat)
        rows.append({"case": name, "count": count, "seconds": t, "per_item_ns": 1e9 * t / count})
    print(f"{'case':42s} {'count':>9s} {'time [s]':>10s} {'ns/item':>10s}")
    for r in rows:
        print(f"{r['case']:42s} {r['count']:9d} {r['seconds']:10.4f} {r['per_item_ns']:10.1f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
