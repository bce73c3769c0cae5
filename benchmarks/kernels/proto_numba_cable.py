"""Prototype (issue 7): the planar ``cable-eb`` force and tangent kernels compiled with numba.

Not part of icada (numba is not a dependency): this script measures what a compiled kernel would
gain, to decide whether to add one. It compiles one loop over elements and Gauss points that
evaluates the same closed forms as :meth:`solver.forces.cable_eb.CableEB._planar` (Green axial
strain + signed curvature, thesis Eq. 4.8–4.10) and contracts them with the shape-function rows,
checks it against ``CableEB.forces`` / ``CableEB.tangent`` (relative difference at round-off),
and prints µs per call for both at several mesh sizes, next to the numpy kernel. The last column
estimates the per-step saving in the flexible-pendulum scene (3.1 force and 2 tangent calls per
HHT step, docs of benchmarks/kernels/bench_step_overhead.py).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/proto_numba_cable.py [--json PATH]

Prints "numba not installed" and exits 0 when numba is missing.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np


def _kernels():
    import numba

    @numba.njit(cache=False, fastmath=False)
    def forces_tangent(E, G, w, kappa0, ea_m, ea_1, ea_4c03, ei_c0, want_k):
        """E (n_el, ns, 2) nodal vectors; returns Q (n_el, 2 ns) and K (n_el, 2 ns, 2 ns)."""
        ne, nq, _, ns = G.shape
        Q = np.zeros((ne, 2 * ns))
        K = np.zeros((ne, 2 * ns, 2 * ns)) if want_k else np.zeros((ne, 0, 0))
        y = np.empty(4)
        D = np.empty((2, 4))
        H = np.empty((4, 4))
        Hn = np.array(
            [
                [0.0, 0.0, 0.0, 1.0],
                [0.0, 0.0, -1.0, 0.0],
                [0.0, -1.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0],
            ]
        )
        for e in range(ne):
            for q in range(nq):
                for r in range(4):  # y = (a0, a1, b0, b1) = G E
                    al, i = r // 2, r % 2
                    s = 0.0
                    for k in range(ns):
                        s += G[e, q, al, k] * E[e, k, i]
                    y[r] = s
                a0, a1, b0, b1 = y[0], y[1], y[2], y[3]
                m = a0 * a0 + a1 * a1
                mi = 1.0 / m
                m15 = mi * np.sqrt(mi)
                kap = (a0 * b1 - a1 * b0) * m15
                dev = kap - kappa0[e, q]
                dkm = -1.5 * kap * mi
                t = ei_c0[e, q] * dev
                Wm = ea_m[e, q] * m - ea_1[e, q] + t * dkm
                Wn = t * m15
                D[0, 0], D[0, 1], D[0, 2], D[0, 3] = 2 * a0, 2 * a1, 0.0, 0.0
                D[1, 0], D[1, 1], D[1, 2], D[1, 3] = b1, -b0, -a1, a0
                wq = w[e, q]
                for r in range(4):
                    g = Wm * D[0, r] + Wn * D[1, r]
                    al, i = r // 2, r % 2
                    for k in range(ns):
                        Q[e, 2 * k + i] -= wq * G[e, q, al, k] * g
                if not want_k:
                    continue
                Wmm = ea_4c03[e, q] + ei_c0[e, q] * (dkm * dkm + 3.75 * dev * kap * mi * mi)
                Wmn = ei_c0[e, q] * m15 * (dkm - 1.5 * dev * mi)
                Wnn = ei_c0[e, q] * m15 * m15
                for r in range(4):
                    for c in range(4):
                        H[r, c] = (
                            D[0, r] * (Wmm * D[0, c] + Wmn * D[1, c])
                            + D[1, r] * (Wmn * D[0, c] + Wnn * D[1, c])
                            + Wn * Hn[r, c]
                        )
                    H[r, r] += 2.0 * Wm if r < 2 else 0.0
                for r in range(4):
                    al, i = r // 2, r % 2
                    for c in range(4):
                        be, j = c // 2, c % 2
                        h = wq * H[r, c]
                        if h == 0.0:
                            continue
                        for k in range(ns):
                            gk = h * G[e, q, al, k]
                            for l in range(ns):
                                K[e, 2 * k + i, 2 * l + j] += gk * G[e, q, be, l]
        return Q, K

    return forces_tangent


def _model(n_el: int):
    from solver.elements import Cable2D, Section
    from solver.forces import Material
    from solver.forces.cable_eb import CableEB

    el = Cable2D(Section.rectangle(0.02, 0.02))
    L = 1.0
    x = np.linspace(0.0, L, n_el + 1)
    e0 = np.zeros((n_el, el.n_coords))
    e0[:, 0], e0[:, 2], e0[:, 4], e0[:, 6] = x[:-1], 1.0, x[1:], 1.0
    f = CableEB(el, np.full(n_el, L / n_el), e0, Material(E=2e9, rho=7850.0), el.section)
    rng = np.random.default_rng(n_el)
    e = e0 + 0.02 * rng.standard_normal(e0.shape)  # bent and stretched
    return f, e


def _best(fn, min_time=0.05, repeats=5) -> float:
    """Least CPU µs per call (benchmarks.harness.cpu_per_call)."""
    from benchmarks.harness import cpu_per_call

    return cpu_per_call(fn, repeats=repeats, min_time=min_time) * 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    try:
        kern = _kernels()
    except ImportError:
        print("numba not installed")
        return 0
    rows = []
    print(
        f"{'n_el':>5s} {'np Q µs':>8s} {'np K µs':>8s} {'nb Q µs':>8s} {'nb Q+K µs':>9s} "
        f"{'rel dQ':>8s} {'rel dK':>8s} {'step saving µs':>14s}"
    )
    for n_el in (2, 4, 8, 16, 64, 512):
        f, e = _model(n_el)
        E = np.ascontiguousarray(e.reshape(n_el, -1, 2))
        G = np.ascontiguousarray(f.G)
        args_k = (G, f.w, f.kappa0, f._ea_m, f._ea_1, f._ea_4c03, f._ei_c0)
        Qn, Kn = kern(E, *args_k, True)
        Q, K = f.forces(e), f.tangent(e)
        dQ = float(np.abs(Qn - Q).max() / np.abs(Q).max())
        dK = float(np.abs(Kn - K).max() / np.abs(K).max())
        # numpy: a fresh e each call, so the tangent does not reuse the force call's quantities
        es = [e + 1e-12 * i for i in range(2)]
        i = [0]

        def np_q(f=f, es=es, i=i):
            i[0] ^= 1
            return f.forces(es[i[0]])

        def np_k(f=f, es=es, i=i):
            i[0] ^= 1
            return f.tangent(es[i[0]])

        tq, tk = _best(np_q), _best(np_k)
        nq = _best(lambda E=E, a=args_k: kern(E, *a, False))
        nqk = _best(lambda E=E, a=args_k: kern(E, *a, True))
        # per HHT step: 3.1 force calls and 2 tangent calls (the tangent after a force call at
        # the same e reuses it in numpy; count the numpy tangent as measured, an upper bound)
        saving = 3.1 * (tq - nq) + 2.0 * (tk - (nqk - nq))
        rows.append(
            {
                "n_el": n_el,
                "numpy_forces_us": tq,
                "numpy_tangent_us": tk,
                "numba_forces_us": nq,
                "numba_forces_tangent_us": nqk,
                "rel_diff_Q": dQ,
                "rel_diff_K": dK,
                "step_saving_us": saving,
            }
        )
        print(
            f"{n_el:5d} {tq:8.1f} {tk:8.1f} {nq:8.1f} {nqk:9.1f} {dQ:8.1e} {dK:8.1e} "
            f"{saving:14.0f}",
            flush=True,
        )
    print(f"1-min load average {os.getloadavg()[0]:.2f}, {os.cpu_count()} CPUs")
    if args.json:
        args.json.write_text(
            json.dumps({"rows": rows, "load_avg_1min": os.getloadavg()[0]}, indent=1)
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
