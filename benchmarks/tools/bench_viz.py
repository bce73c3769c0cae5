"""Timings of icada.viz: fields, surface sampling, one off-screen picture, XDMF export, GIF.

Usage: ``python benchmarks/tools/bench_viz.py [--json PATH] [--repeats N] [--quick]``. Prints a
table of the least CPU seconds per call (:func:`benchmarks.harness.cpu_per_call`, ``--repeats`` batches)
for beam2d meshes of growing size (a bent configuration).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import cpu_per_call, parser, print_table, write_json  # noqa: E402
from icada.viz import animate_run, export_run, field_values, render_configurations  # noqa: E402
from icada.viz._surface import element_surface  # noqa: E402
from icada.viz.data import Run  # noqa: E402
from solver.elements import Beam2D, Section  # noqa: E402
from solver.mesh import Mesh  # noqa: E402


def _bent(n_el: int) -> tuple[Mesh, np.ndarray]:
    mesh = Mesh.straight(Beam2D(Section.rectangle(0.01, 0.02)), 1.0, n_el)
    nodes = mesh.nodes.copy()
    x = nodes[:, 0, 0]
    nodes[:, 0, 1] = 0.1 * x**2
    nodes[:, 1, 1] = 0.2 * x
    return mesh, nodes.ravel()


def _best(fn, repeat: int) -> float:
    return cpu_per_call(fn, repeats=repeat)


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


def main(argv=None) -> int:
    """Print the table (and write JSON with ``--json``)."""
    args = parser(__doc__, repeats=3).parse_args(argv)
    table = rows((10,), 1, 4) if args.quick else rows(repeat=args.repeats)
    print_table(table, list(table[0]))
    write_json(args.json, table, "viz")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
