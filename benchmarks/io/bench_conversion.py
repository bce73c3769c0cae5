"""Conversion time and geometric error: NURBS circle and cylinder vs tolerance, large C2 curves.

Usage: ``python benchmarks/io/bench_conversion.py [--json PATH] [--repeats N] [--quick]``. Prints a
table; times are the least CPU seconds of ``--repeats`` runs of :func:`icada.conversion.convert`.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import best_of, format_table, parser, write_json  # noqa: E402
from icada.conversion import convert  # noqa: E402
from icada.geometry import BSplineCurve, BSplineSurface  # noqa: E402
from icada.geometry.model import CadModel, Entity  # noqa: E402


def _model(curve: BSplineCurve) -> CadModel:
    return CadModel("bench", "json", "m", 1.0, (Entity("c", curve),))


def circle(radius: float = 1.0) -> BSplineCurve:
    """The 9-point quadratic NURBS circle."""
    s = np.sqrt(0.5)
    pts = (
        np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]])
        * radius
    )
    return BSplineCurve(
        2, [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1], pts, [1, s, 1, s, 1, s, 1, s, 1]
    )


def large_curve(n: int, seed: int = 0) -> BSplineCurve:
    """A C2 cubic random walk in 3-D with n control points (uniform clamped knots)."""
    rng = np.random.default_rng(seed)
    inner = np.linspace(0, 1, n - 2)[1:-1]
    knots = np.concatenate([[0.0] * 4, inner, [1.0] * 4])
    return BSplineCurve(3, knots, np.cumsum(rng.normal(size=(n, 3)), axis=0))


def _time(fn, repeat: int):
    t = best_of(fn, repeat)
    return t.cpu, t.value


def run(repeat: int, quick: bool = False) -> list[dict]:
    """All benchmark rows (``quick``: two tolerances and sizes, no before/after or surfaces)."""
    rows = []
    for tol in (1e-2, 1e-4) if quick else (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        t, conv = _time(lambda tol=tol: convert(_model(circle()), tol=tol), repeat)
        rows.append(
            {
                "case": "nurbs circle R=1",
                "tol": tol,
                "n_elements": conv.mesh.n_elements,
                "n_dof": conv.mesh.n_dof,
                "error": conv.geometry_error,
                "time_s": t,
            }
        )
    for n in (12, 100) if quick else (12, 100, 200, 1000, 5000):
        # exact C2 (the banded batch elimination of solver.constraints, linear) and relaxed C1
        for relax in (False, True):
            t, conv = _time(
                lambda n=n, relax=relax: convert(_model(large_curve(n)), relax_c2=relax), repeat
            )
            rows.append(
                {
                    "case": f"cubic C2 3-D, {n} cps" + (" relax-c2" if relax else ""),
                    "tol": None,
                    "n_elements": conv.mesh.n_elements,
                    "n_dof": conv.mesh.n_dof,
                    "error": conv.geometry_error,
                    "time_s": t,
                }
            )
    if not quick:
        rows += _c2_before(repeat) + _surfaces(repeat)
    return rows


def _c2_before(repeat: int) -> list[dict]:
    """Exact C2 curves through the joint-by-joint elimination (the path before the banded batch
    of solver.constraints; forced by raising its batch threshold)."""
    import solver.constraints as sc

    rows, saved = [], sc._BATCH_MIN
    try:
        sc._BATCH_MIN = 10**9
        for n in (100, 200):
            t, conv = _time(lambda n=n: convert(_model(large_curve(n))), repeat)
            rows.append(_row(f"cubic C2 3-D, {n} cps one-by-one", None, conv, t))
    finally:
        sc._BATCH_MIN = saved
    return rows


def cylinder(radius: float = 2.0, height: float = 1.5) -> BSplineSurface:
    """Quarter of a cylinder: quadratic rational arc in u × linear in v."""
    arc = np.array([[radius, 0], [radius, radius], [0, radius]])
    cps = np.stack([np.column_stack([arc, np.full(3, z)]) for z in (0.0, height)], axis=1)
    w = np.array([[1, 1], [np.sqrt(0.5)] * 2, [1, 1]])
    return BSplineSurface((2, 1), ([0, 0, 0, 1, 1, 1], [0, 0, 1, 1]), cps, w, name="cyl")


def _surfaces(repeat: int) -> list[dict]:
    rows = []
    for tol in (1e-3, 1e-5, 1e-7):
        for el in ("auto", "plate"):
            t, conv = _time(
                lambda tol=tol, el=el: convert(_model(cylinder()), el, tol=tol), repeat
            )
            rows.append(_row(f"nurbs cylinder R=2 {el} -> {conv.element}", tol, conv, t))
    return rows


def _row(case: str, tol, conv, t: float) -> dict:
    return {
        "case": case,
        "tol": tol,
        "n_elements": conv.mesh.n_elements,
        "n_dof": conv.mesh.n_dof,
        "error": conv.geometry_error,
        "time_s": t,
    }


def table(rows: list[dict]) -> str:
    """Plain-text table of the rows."""
    shown = [{**r, "tol": "exact" if r["tol"] is None else f"{r['tol']:.0e}"} for r in rows]
    return format_table(shown, [("case", "case", ""), ("tol", "tol (m)", ">"),
                                ("n_elements", "elements", "d"), ("n_dof", "dof", "d"),
                                ("error", "error (m)", ".3e"), ("time_s", "CPU (s)", ".4f")])


def main(argv=None) -> int:
    """Command-line entry point."""
    ap = parser(__doc__, repeats=3)
    args = ap.parse_args(argv)
    rows = run(1 if args.quick else args.repeats, args.quick)
    print(table(rows))
    write_json(args.json, rows, "conversion")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
