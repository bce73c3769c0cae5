"""Timings of icada.viz: fields, surface sampling, one off-screen picture, XDMF export, GIF.

Usage: ``python benchmarks/bench_viz.py [--json PATH] [--repeat N]``. Prints a table of the best of
``--repeat`` wall-clock times (s) for beam2d meshes of growing size (a bent configuration).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from icada.viz import animate_run, export_run, field_values, render_configurations
from icada.viz._surface import element_surface
from icada.viz.data import Run
from solver.elements import Beam2D, Section
from solver.mesh import Mesh


def _bent(n_el: int) -> tuple[Mesh, np.ndarray]:
    mesh = Mesh.straight(Beam2D(Section.rectangle(0.01, 0.02)), 1.0, n_el)
    nodes = mesh.nodes.copy()
    x = nodes[:, 0, 0]
    nodes[:, 0, 1] = 0.1 * x**2
    nodes[:, 1, 1] = 0.2 * x
    return mesh, nodes.ravel()


def _best(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def row(n: int, repeat: int = 3, outputs: int = 20) -> dict:
    """Seconds for each operation on an ``n``-element mesh."""
    mesh, e = _bent(n)
    surf = element_surface(mesh, e, 9)
    run = Run(Path("bench.h5"), mesh, np.linspace(0, 1, outputs), np.tile(e, (outputs, 1)))
    with tempfile.TemporaryDirectory() as d:
        return {
            "n_elements": n,
            "surface_s": _best(lambda: element_surface(mesh, e, 9), repeat),
            "exx_s": _best(lambda: field_values(mesh, e, "exx", surf.x), repeat),
            "area_ratio_s": _best(lambda: field_values(mesh, e, "area_ratio", surf.x), repeat),
            "picture_s": _best(lambda: render_configurations(mesh, [e], "exx", Path(d) / "p.png"),
                               repeat),
            f"xdmf_{outputs}_outputs_s": _best(lambda: export_run(run, Path(d) / "x.xdmf"), repeat),
            f"gif_{outputs}_frames_s": _best(lambda: animate_run(run, Path(d) / "a.gif"), repeat),
        }


def rows(sizes=(10, 100, 1000), repeat: int = 3, outputs: int = 20) -> list[dict]:
    """One row per mesh size."""
    return [row(n, repeat, outputs) for n in sizes]


def main() -> None:
    """Print the table (and write JSON with ``--json``)."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", metavar="PATH")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    table = rows(repeat=args.repeat)
    keys = list(table[0])
    print("  ".join(f"{k:>18}" for k in keys))
    for r in table:
        print("  ".join(f"{r[k]:>18.4g}" if isinstance(r[k], float) else f"{r[k]:>18}"
                        for k in keys))
    if args.json:
        Path(args.json).write_text(json.dumps(table, indent=1))


if __name__ == "__main__":
    main()
