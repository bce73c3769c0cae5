"""Cost of one elastic force / tangent evaluation, µs per element per call (Chrono's metric).

Chain of straight links along x, slightly perturbed so every term is active. Prints a table and the
thesis Table III relative cost simplified EB : elastic line : CM full : CM 522 : CM 422
(thesis 1 : 37 : 128 : 57 : 47). Usage::

    python benchmarks/bench_forces.py [--elements 200] [--dim 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, Section
from solver.forces import CableEB, Continuum, ElasticLine, Material, SimplifiedEB

THESIS = {"simplified EB": 1, "elastic line": 37, "CM full": 128, "CM 522": 57, "CM 422": 47}


def chain(el, n, L=1.0):
    d, nk = el.dim, len(el.node_kinds)
    E0 = np.zeros((n, 2, nk, d))
    for a in range(2):
        E0[:, a, 0, 0] = (np.arange(n) + a) * L / n
        for j in range(1, nk):
            E0[:, a, j, j - 1] = 1.0
    return np.full(n, L / n), E0.reshape(n, -1)


def timeit(fn, repeats=5, min_time=0.1):
    """Best (minimum) CPU seconds per call over ``repeats`` runs of at least ``min_time`` each;
    CPU time (one BLAS thread: set OPENBLAS_NUM_THREADS=1) and the minimum are the least disturbed
    by other processes on a shared machine."""
    fn()
    best = np.inf
    for _ in range(repeats):
        reps, t0 = 0, time.process_time()
        while (t := time.process_time() - t0) < min_time:
            fn()
            reps += 1
        best = min(best, t / reps)
    return best


def cases(dim):
    sec, mat = Section.rectangle(0.02, 0.01), Material(E=2e9, nu=0.3)
    cab, beam = (Cable3D, Beam3D) if dim == 3 else (Cable2D, Beam2D)
    return [
        ("simplified EB", cab(section=sec), lambda el, l, e0: SimplifiedEB(el, l, e0, mat, sec)),
        ("cable EB (exact)", cab(section=sec), lambda el, l, e0: CableEB(el, l, e0, mat, sec)),
        ("elastic line", beam(section=sec), lambda el, l, e0: ElasticLine(el, l, e0, mat, sec)),
        ("CM full", beam(section=sec), lambda el, l, e0: Continuum(el, l, e0, mat, sec, "full")),
        ("CM 522", beam(section=sec), lambda el, l, e0: Continuum(el, l, e0, mat, sec, "522")),
        ("CM 422", beam(section=sec), lambda el, l, e0: Continuum(el, l, e0, mat, sec, "422")),
        ("CM full + Poisson fix", beam(section=sec),
         lambda el, l, e0: Continuum(el, l, e0, mat, sec, "full", poisson_fix=True)),
        ("Neo-Hookean full", beam(section=sec),
         lambda el, l, e0: Continuum(el, l, e0, mat, sec, "full", law="neo-hookean")),
    ]


def assembled_rows(dim, n):
    """Whole-model cost through :class:`AncfModel` (gather, element kernels, scatter, Bᵀ)."""
    from solver.constraints import Joint
    from solver.mesh import Mesh
    from solver.model import AncfModel

    sec, mat = Section.rectangle(0.02, 0.01), Material(E=2e9, nu=0.3)
    rows = []
    for name, El, model in (("AncfModel cable-eb", Cable3D if dim == 3 else Cable2D, "cable-eb"),
                            ("AncfModel CM full", Beam3D if dim == 3 else Beam2D, "continuum")):
        mesh = Mesh.straight(El(section=sec), 1.0, n).with_joints([Joint("prescribed", nodes=(0,))])
        m = AncfModel(mesh, model, mat, gravity=[0.0] * (dim - 1) + [-9.81])
        q = mesh.q0 + 1e-4 * np.random.default_rng(0).normal(size=mesh.n_dof)
        v = np.zeros_like(q)
        tf = timeit(lambda m=m, q=q, v=v: m.forces(0.0, q, v)) / n * 1e6
        tk = timeit(lambda m=m, q=q, v=v: m.tangent(0.0, q, v)) / n * 1e6
        rows.append({"model": name, "element": El.name, "force_us": tf, "tangent_us": tk})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=200)
    ap.add_argument("--dim", type=int, choices=(2, 3), default=3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    n = args.elements
    rows = []
    for name, el, build in cases(args.dim):
        l, e0 = chain(el, n)
        model = build(el, l, e0)
        e = e0 + 1e-3 * np.random.default_rng(0).normal(size=e0.shape)
        tf = timeit(lambda m=model, x=e: m.forces(x)) / n * 1e6
        tk = timeit(lambda m=model, x=e: m.tangent(x)) / n * 1e6
        rows.append({"model": name, "element": el.name, "force_us": tf, "tangent_us": tk})
    rows += assembled_rows(args.dim, n)
    base = rows[0]["force_us"]
    print(f"{n} elements, dim {args.dim}; µs per element per call")
    print(f"{'model':24s} {'element':8s} {'force':>9s} {'tangent':>9s} {'rel':>7s} {'thesis':>7s}")
    for r in rows:
        r["relative"] = r["force_us"] / base
        th = THESIS.get(r["model"])
        print(f"{r['model']:24s} {r['element']:8s} {r['force_us']:9.3f} {r['tangent_us']:9.3f} "
              f"{r['relative']:7.1f} {'' if th is None else th:>7}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"elements": n, "dim": args.dim, "rows": rows, "thesis_table_III": THESIS},
                      fh, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
