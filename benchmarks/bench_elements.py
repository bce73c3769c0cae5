"""Timings of the element catalogue, mesh gather/assembly and constraint elimination.

Run ``python benchmarks/bench_elements.py [--json PATH]``; prints a table (best of 5, µs per element
where it applies).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from solver.constraints import Joint
from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, CubicLinear, Plate, Section
from solver.mesh import Mesh
from solver.quadrature import tensor_rule


def best(f, repeat=5):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", help="write the results to this JSON file")
    ap.add_argument("--n", type=int, default=2000, help="number of elements")
    args = ap.parse_args()
    n = args.n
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
    print(f"{'element':<12} {'operation':<28} {'µs/element':>12}   (n = {n})")
    for r in rows:
        print(f"{r['element']:<12} {r['operation']:<28} {r['us_per_element']:>12.3f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"n_elements": n, "rows": rows}, fh, indent=1)


if __name__ == "__main__":
    main()
