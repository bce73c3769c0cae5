"""Timings of the continuity analysis (``icada.analysis.analyse``) and of ``icada inspect``.

Usage: ``python benchmarks/bench_inspect.py [--json PATH] [--repeat N]``. Prints one row per case
with the best wall time of N repeats: long kinked curves (every knot C0, so every breakpoint is
refined and tested), a creased bicubic surface, a frame of many line junctions, and the whole
command on the committed STEP samples.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from icada.analysis import analyse
from icada.geometry import BSplineCurve, BSplineSurface
from icada.geometry.model import CadModel, Entity

ROOT = Path(__file__).resolve().parents[1]


def best_time(fn: Callable[[], object], repeat: int) -> float:
    """Best wall time of ``repeat`` calls, in seconds."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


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
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    rows = []
    for name, count, fn in cases(np.random.default_rng(0)):
        fn()  # warm-up (imports, OpenCascade start-up)
        t = best_time(fn, args.repeat)
        rows.append({"case": name, "count": count, "seconds": t, "per_item_ms": 1e3 * t / count})
    print(f"{'case':42s} {'count':>6s} {'time [s]':>10s} {'ms/item':>10s}")
    for r in rows:
        print(f"{r['case']:42s} {r['count']:6d} {r['seconds']:10.4f} {r['per_item_ms']:10.3f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
