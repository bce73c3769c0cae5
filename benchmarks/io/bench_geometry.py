"""Timings of the geometry kernels: curve evaluation/derivatives, knot insertion, surfaces.

Usage: ``python benchmarks/io/bench_geometry.py [--json PATH] [--repeats N] [--quick]``. Prints one
row per case with the least CPU time per call (:func:`benchmarks.harness.case_rows`). Target (issue
2): 10^6 evaluations of a cubic curve with 100 spans in <= 0.2 s.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import case_rows, parser, print_case_rows, write_json  # noqa: E402
from icada.geometry import BSplineCurve, BSplineSurface, fit_points  # noqa: E402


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
    args = parser(__doc__, repeats=3).parse_args(argv)
    todo = cases(np.random.default_rng(0))
    if args.quick:
        todo, args.repeats = todo[:2], 1
    rows = case_rows(todo, args.repeats, "ns")
    print_case_rows(rows, "ns")
    write_json(args.json, rows, "geometry")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
