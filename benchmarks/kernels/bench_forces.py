"""Cost of one elastic force / tangent evaluation, µs per element per call (Chrono's metric).

Chain of straight links along x, slightly perturbed so every term is active. Prints a table with
force, tangent and force + tangent (one Newton iteration's element work) and the thesis Table III
relative cost simplified EB : elastic line : CM full : CM 522 : CM 422 (thesis 1 : 37 : 128 : 57 :
47; the elastic line with the thesis's 7 axial points). ``--sweep`` times 10 … 1000 elements and
fits ``t = a + b·n`` per model: ``a`` is the fixed cost of a call (Python / numpy dispatch), ``b``
the per-element cost, whose ratios are the asymptotic Table III ratios. OpenBLAS runs on one
thread (:func:`benchmarks.harness.single_blas_thread`: threaded BLAS on a loaded 2-core machine
measures the load). Usage::

    python benchmarks/kernels/bench_forces.py [--elements 200] [--dim 3] [--repeats 5]
        [--sweep 10,30,100,300,1000] [--quick] [--json out.json]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import cpu_per_call, parser, single_blas_thread, write_json  # noqa: E402
from benchmarks.scenes.bench_table3 import (  # noqa: E402
    ELASTIC_LINE_POINTS,
    THESIS,
    perturbed,
    size_sweep,
)
from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, Section  # noqa: E402
from solver.forces import CableEB, Continuum, ElasticLine, Material, SimplifiedEB  # noqa: E402

#: Timer settings (:func:`benchmarks.harness.cpu_per_call`); ``--quick`` and ``--repeats`` set them.
TIMER = {"repeats": 5, "min_time": 0.1}


def _timeit(fn) -> float:
    """Least CPU seconds per call (batches of at least ``TIMER['min_time']`` s)."""
    return cpu_per_call(fn, **TIMER)


def chain(el, n, L=1.0):
    d, nk = el.dim, len(el.node_kinds)
    E0 = np.zeros((n, 2, nk, d))
    for a in range(2):
        E0[:, a, 0, 0] = (np.arange(n) + a) * L / n
        for j in range(1, nk):
            E0[:, a, j, j - 1] = 1.0
    return np.full(n, L / n), E0.reshape(n, -1)


def cases(dim):
    sec, mat = Section.rectangle(0.02, 0.01), Material(E=2e9, nu=0.3)
    cab, beam = (Cable3D, Beam3D) if dim == 3 else (Cable2D, Beam2D)
    return [
        ("simplified EB", cab(section=sec), lambda el, l, e0: SimplifiedEB(el, l, e0, mat, sec)),
        ("cable EB (exact)", cab(section=sec), lambda el, l, e0: CableEB(el, l, e0, mat, sec)),
        (
            "elastic line",
            beam(section=sec),
            lambda el, l, e0: ElasticLine(el, l, e0, mat, sec, n_gauss=ELASTIC_LINE_POINTS),
        ),
        ("CM full", beam(section=sec), lambda el, l, e0: Continuum(el, l, e0, mat, sec, "full")),
        ("CM 522", beam(section=sec), lambda el, l, e0: Continuum(el, l, e0, mat, sec, "522")),
        ("CM 422", beam(section=sec), lambda el, l, e0: Continuum(el, l, e0, mat, sec, "422")),
        (
            "CM full + Poisson fix",
            beam(section=sec),
            lambda el, l, e0: Continuum(el, l, e0, mat, sec, "full", poisson_fix=True),
        ),
        (
            "Neo-Hookean full",
            beam(section=sec),
            lambda el, l, e0: Continuum(el, l, e0, mat, sec, "full", law="neo-hookean"),
        ),
    ]


def assembled_rows(dim, n):
    """Whole-model cost through :class:`AncfModel` (gather, element kernels, scatter, Bᵀ)."""
    from solver.constraints import Joint
    from solver.mesh import Mesh
    from solver.model import AncfModel

    sec, mat = Section.rectangle(0.02, 0.01), Material(E=2e9, nu=0.3)
    rows = []
    for name, El, model in (
        ("AncfModel cable-eb", Cable3D if dim == 3 else Cable2D, "cable-eb"),
        ("AncfModel CM full", Beam3D if dim == 3 else Beam2D, "continuum"),
    ):
        mesh = Mesh.straight(El(section=sec), 1.0, n).with_joints([Joint("prescribed", nodes=(0,))])
        m = AncfModel(mesh, model, mat, gravity=[0.0] * (dim - 1) + [-9.81])
        q = mesh.q0 + 1e-4 * np.random.default_rng(0).normal(size=mesh.n_dof)
        v = np.zeros_like(q)
        tf = _timeit(lambda m=m, q=q, v=v: m.forces(0.0, q, v)) / n * 1e6
        tk = _timeit(lambda m=m, q=q, v=v: m.tangent(0.0, q, v)) / n * 1e6
        tn = _timeit(lambda m=m, q=q, v=v: (m.forces(0.0, q, v), m.tangent(0.0, q, v))) / n * 1e6
        rows.append(
            {"model": name, "element": El.name, "force_us": tf, "tangent_us": tk, "newton_us": tn}
        )
    return rows


def case_factory(dim):
    """``(model, n, dim) -> (force, e)`` over :func:`cases` for :func:`size_sweep`."""
    table = {name: (el, build) for name, el, build in cases(dim)}

    def case(name, n, d):
        el, build = table[name]
        l, e0 = chain(el, n)
        return build(el, l, e0), perturbed(e0, el, l)

    return case


def print_sweep(sw):
    """The size sweep as a table: µs per call at each size, fixed cost a and slope b."""
    sizes = sw["sizes"]
    print(
        f"\nsize sweep, dim {sw['dim']}: force µs per call; a = fixed µs per call (3 smallest n), "
        "b = µs per element (3 largest n); F+K: force + tangent"
    )
    head = "".join(f"{'n=' + str(n):>10s}" for n in sizes)
    print(
        f"{'model':24s}{head} {'a µs':>8s} {'b µs/el':>8s} {'b rel':>6s} "
        f"{'F+K a':>8s} {'F+K b':>8s} {'rel':>6s} {'thesis':>6s}"
    )
    for r in sw["rows"]:
        th = THESIS.get(r["model"], "")
        cells = "".join(f"{t:10.1f}" for t in r["force_us"])
        print(
            f"{r['model']:24s}{cells} {r['force_fixed_us']:8.1f} {r['force_us_el']:8.3f} "
            f"{r['force_rel_el']:6.1f} {r['newton_fixed_us']:8.1f} {r['newton_us_el']:8.3f} "
            f"{r['newton_rel_el']:6.1f} {th:>6}"
        )


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--elements", type=int, default=200)
    ap.add_argument("--dim", type=int, choices=(2, 3), default=3)
    ap.add_argument(
        "--sweep",
        default=None,
        metavar="N,N,...",
        help="also time these element counts and fit t = a + b·n",
    )
    args = ap.parse_args(argv)
    n = 10 if args.quick else args.elements
    TIMER.update({"repeats": 1, "min_time": 0.01} if args.quick else {"repeats": args.repeats})
    rows = []
    with single_blas_thread():
        for name, el, build in cases(args.dim):
            l, e0 = chain(el, n)
            model = build(el, l, e0)
            e = perturbed(e0, el, l)
            tf = _timeit(lambda m=model, x=e: m.forces(x)) / n * 1e6
            tk = _timeit(lambda m=model, x=e: m.tangent(x)) / n * 1e6
            tn = _timeit(lambda m=model, x=e: (m.forces(x), m.tangent(x))) / n * 1e6
            rows.append(
                {
                    "model": name,
                    "element": el.name,
                    "force_us": tf,
                    "tangent_us": tk,
                    "newton_us": tn,
                }
            )
        rows += assembled_rows(args.dim, n)
    base, base_n = rows[0]["force_us"], rows[0]["newton_us"]
    print(f"{n} elements, dim {args.dim}; µs per element per call (F+K: force + tangent)")
    print(
        f"{'model':24s} {'element':8s} {'force':>9s} {'tangent':>9s} {'F+K':>9s} {'rel':>7s} "
        f"{'F+K rel':>7s} {'thesis':>7s}"
    )
    for r in rows:
        r["relative"] = r["force_us"] / base
        r["newton_relative"] = r["newton_us"] / base_n
        th = THESIS.get(r["model"])
        print(
            f"{r['model']:24s} {r['element']:8s} {r['force_us']:9.3f} {r['tangent_us']:9.3f} "
            f"{r['newton_us']:9.3f} {r['relative']:7.1f} {r['newton_relative']:7.1f} "
            f"{'' if th is None else th:>7}"
        )
    out = {"elements": n, "dim": args.dim, "rows": rows, "thesis_table_III": THESIS}
    if args.sweep:
        sizes = [int(x) for x in args.sweep.split(",")]
        out["sweep"] = size_sweep(
            sizes,
            args.dim,
            case=case_factory(args.dim),
            models=[name for name, _, _ in cases(args.dim)],
        )
        print_sweep(out["sweep"])
    write_json(args.json, out, "forces")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
