"""Timings of the element catalogue, mesh gather/assembly and constraint elimination.

Run ``python benchmarks/kernels/bench_elements.py [--n 2000] [--repeats 5] [--quick]
[--json PATH]``; prints a table (least CPU time per call of 5 batches, µs per element where it applies).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import cpu_per_call, parser, print_table, write_json  # noqa: E402
from solver.constraints import Joint
from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, CubicLinear, Plate, Section
from solver.mesh import Mesh
from solver.quadrature import tensor_rule


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--n", type=int, default=2000, help="number of elements")
    args = ap.parse_args(argv)
    n = 50 if args.quick else args.n

    def best(f, repeats=args.repeats):
        return cpu_per_call(f, repeats=1 if args.quick else repeats)
    sec = Section.rectangle(0.02, 0.04)
    rows = []
    p, _ = tensor_rule(5, 2, 2)
    for el in (
        Cable2D(sec),
        Beam2D(sec),
        Cable3D(sec),
        Beam3D(sec),
        CubicLinear(sec, dim=3),
        Plate(thickness=0.01),
    ):
        size = np.full(n, 0.1) if el.size_width == 1 else np.full((n, 2), 0.1)
        x = p * 0.1 if el.size_width == 1 else np.c_[p[:, :2] * 0.1, np.zeros(len(p))]
        for what, f in (
            ("mass_matrix", lambda el=el, size=size: el.mass_matrix(size, 7850.0)),
            (
                "shape_derivatives 20 pts",
                lambda el=el, size=size, x=x: el.shape_derivatives(x, size),
            ),
            ("shape_second 20 pts", lambda el=el, size=size, x=x: el.shape_second(x, size)),
        ):
            t = best(f)
            rows.append({"element": el.name, "operation": what, "us_per_element": 1e6 * t / n})
    chain = Mesh.straight(Beam2D(sec), 1.0, n, joint="pin")
    ke = np.random.default_rng(0).normal(size=(n, 12, 12))
    rows.append(
        {
            "element": "beam2d",
            "operation": "assemble_matrix",
            "us_per_element": 1e6 * best(lambda: chain.assemble_matrix(ke)) / n,
        }
    )
    rows.append(
        {
            "element": "beam2d",
            "operation": "element_coordinates",
            "us_per_element": 1e6 * best(lambda: chain.element_coordinates()) / n,
        }
    )
    nj = min(n, 500)
    small = Mesh.straight(Beam3D(sec), 1.0, nj, joint="spatial_pin")
    joints = small.joints + (Joint("prescribed", (0,)),)
    rows.append(
        {
            "element": "beam3d",
            "operation": f"eliminate {len(joints)} joints",
            "us_per_element": 1e6
            * best(
                lambda: Mesh(small.element, small.nodes, small.connectivity, small.sizes, joints), 2
            )
            / nj,
        }
    )
    cols = [("element", "element", ""), ("operation", "operation", ""),
            ("us_per_element", "µs/element", ".3f")]
    print_table(rows, cols, f"n = {n} elements")
    write_json(args.json, {"n_elements": n, "rows": rows}, "elements")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
