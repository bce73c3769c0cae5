"""Timings of the continuity analysis (``icada.analysis.analyse``) and of ``icada inspect``.

Usage: ``python benchmarks/io/bench_inspect.py [--json PATH] [--repeats N] [--quick]``. Prints one
row per case with the least CPU time per call (:func:`benchmarks.harness.case_rows`): long kinked
curves (every knot C0, so every breakpoint is refined and tested), a creased bicubic surface, a
frame of many line junctions, and the whole command on the committed STEP samples.
"""

from __future__ import annotations

import contextlib
import io
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, case_rows, parser, print_case_rows, write_json  # noqa: E402
from icada.analysis import analyse  # noqa: E402
from icada.geometry import BSplineCurve, BSplineSurface  # noqa: E402
from icada.geometry.model import CadModel, Entity  # noqa: E402


def kinked_curve(rng: np.random.Generator, spans: int) -> CadModel:
    """Cubic with a triple knot (C0) between every pair of spans: spans - 1 breakpoints."""
    inner = np.repeat(np.arange(1, spans, dtype=float), 3)
    knots = np.concatenate([[0.0] * 4, inner, [float(spans)] * 4])
    cp = np.cumsum(rng.normal(size=(len(knots) - 4, 3)), axis=0)
    return CadModel("k", "json", "m", 1.0, (Entity("k", BSplineCurve(3, knots, cp)),))


def creased_surface(rng: np.random.Generator, spans: int) -> CadModel:
    """Bicubic with C0 knot lines in u (triple knots) and simple knots in v."""
    ku = np.concatenate([[0.0] * 4, np.repeat(np.arange(1, spans, dtype=float), 3), [spans] * 4])
    kv = np.concatenate([[0.0] * 3, np.linspace(0.0, 1.0, spans + 1), [1.0] * 3])
    nu, nv = len(ku) - 4, len(kv) - 4
    x, y = np.meshgrid(np.arange(nu, dtype=float), np.arange(nv, dtype=float), indexing="ij")
    cp = np.stack([x, y, 0.3 * rng.normal(size=(nu, nv))], axis=-1)
    return CadModel("s", "json", "m", 1.0, (Entity("s", BSplineSurface((3, 3), (ku, kv), cp)),))


def frame(n: int) -> CadModel:
    """A ladder: two rails of n segments and n + 1 rungs (T and L junctions, found by geometry)."""
    ents = []
    for k in range(n):
        for y in (0.0, 1.0):
            pts = np.array([[k, y, 0], [k + 1, y, 0]], float)
            ents.append(Entity(f"r{y:.0f}_{k}", BSplineCurve(1, [0, 0, 1, 1], pts)))
    for k in range(n + 1):
        pts = np.array([[k, 0, 0], [k, 1, 0]], float)
        ents.append(Entity(f"g{k}", BSplineCurve(1, [0, 0, 1, 1], pts)))
    return CadModel("f", "json", "m", 1.0, tuple(ents))


def inspect_file(path: Path) -> None:
    from icada.cli import main

    with contextlib.redirect_stdout(io.StringIO()):
        main(["inspect", str(path), "--json"])


def cases(rng: np.random.Generator) -> list[tuple[str, int, Callable[[], object]]]:
    c100, c1000 = kinked_curve(rng, 100), kinked_curve(rng, 1000)
    s20 = creased_surface(rng, 20)
    f50 = frame(50)
    out = [
        ("analyse: cubic, 99 C0 knots", 99, lambda: analyse(c100)),
        ("analyse: cubic, 999 C0 knots", 999, lambda: analyse(c1000)),
        ("analyse: bicubic 20x20, 19 creased lines", 38, lambda: analyse(s20)),
        ("analyse: ladder, 151 curves", 151, lambda: analyse(f50)),
    ]
    for name in ("chain.step", "crease.step", "tframe.step"):
        path = ROOT / "samples" / name
        if path.exists():
            out.append((f"icada inspect --json {name}", 1, lambda p=path: inspect_file(p)))
    return out


def main(argv: list[str] | None = None) -> int:
    args = parser(__doc__, repeats=3).parse_args(argv)
    todo = cases(np.random.default_rng(0))
    if args.quick:
        todo, args.repeats = todo[:2], 1
    rows = case_rows(todo, args.repeats, "ms")
    print_case_rows(rows, "ms")
    write_json(args.json, rows, "inspect")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
