"""solver.fastsparse against scipy's public constructors (issue 15: hand-rolled parts).

``square_constructor`` copies a constructor-made matrix's internal state (private attributes) to
skip scipy's index validation. The public alternatives, timed here in the two places that use it
(``solver.model._csr``, reduced stiffness; ``generalized_alpha._csc``, Newton matrix):

* ``constructor``: ``csr_matrix((data, indices, indptr), shape)`` (validates every call);
* ``copy``: ``copy.copy`` of a validated template of the same pattern with new ``.data`` (public
  API only: the stdlib ``copy`` module and the ``data`` attribute);
* ``fast``: the current private-attribute copy.

Rows: per-call µs of each variant on a 200 × 200 pattern with 2000 entries, and the process CPU
time of the flexible eight-link chain (beam2d, 4 elements per link, h = 1 ms, 1 s;
benchmarks/peers/run_peers.py) with each variant, alternated, median of ``--repeats``.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_fastsparse.py [--repeats 3] [--json PATH]
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import sys
import time
import timeit
from pathlib import Path

import numpy as np
import scipy.sparse as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "benchmarks" / "peers")]

import solver.integrators.generalized_alpha as ga  # noqa: E402
import solver.model as model  # noqa: E402
from solver.fastsparse import square_constructor  # noqa: E402


def public_constructor(fmt: str):
    cls = {"csr": sp.csr_matrix, "csc": sp.csc_matrix}[fmt]
    return lambda data, indices, indptr, n: cls((data, indices, indptr), shape=(n, n))


def public_copy(fmt: str):
    """A validated template per pattern; each call a shallow copy with the new data."""
    cls = {"csr": sp.csr_matrix, "csc": sp.csc_matrix}[fmt]
    cache: dict = {}

    def make(data, indices, indptr, n):
        key = (id(indices), id(indptr), n)
        hit = cache.get(key)
        if hit is None or hit[0] is not indices or hit[1] is not indptr:
            hit = (indices, indptr, cls((data, indices, indptr), shape=(n, n)))
            cache.clear()
            cache[key] = hit
        A = copy.copy(hit[2])
        A.data = data
        return A

    return make


VARIANTS = {
    "fast": lambda fmt, canonical=False: square_constructor(fmt, canonical),
    "copy": lambda fmt, canonical=False: public_copy(fmt),
    "constructor": lambda fmt, canonical=False: public_constructor(fmt),
}


def per_call() -> dict:
    A = sp.random(200, 200, density=0.05, format="csc", random_state=0)
    A.sum_duplicates()
    out = {}
    for name, make in VARIANTS.items():
        f = make("csc", True)
        f(A.data, A.indices, A.indptr, 200)
        t = min(timeit.repeat(lambda f=f: f(A.data, A.indices, A.indptr, 200), number=2000,
                              repeat=5)) / 2000
        out[name] = t * 1e6
    return out


def _flexchain(variant: str):
    from run_peers import _icada_flexchain

    model._csr = VARIANTS[variant]("csr")
    ga._csc = VARIANTS[variant]("csc", True)
    c0 = time.process_time()
    tip, _ = _icada_flexchain(1e-3, 4, "beam2d")
    return time.process_time() - c0, np.asarray(tip, dtype=float).ravel()


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", type=Path)
    args = p.parse_args(argv)
    calls = per_call()
    _flexchain("fast")  # warm-up
    cpu = {name: [] for name in VARIANTS}
    tips = {}
    for _ in range(args.repeats):
        for name in VARIANTS:
            t, tips[name] = _flexchain(name)
            cpu[name].append(t)
    rows = {name: {"us_per_call": calls[name], "flexchain_cpu_s": float(np.median(cpu[name])),
                   "max_abs_diff_tip": float(np.abs(tips[name] - tips["fast"]).max())}
            for name in VARIANTS}
    print(f"{'variant':12s} {'µs/call':>9s} {'flexchain CPU s':>16s} {'max |Δ tip|':>12s}  "
          f"(load1 {os.getloadavg()[0]:.2f})")
    for name, r in rows.items():
        print(f"{name:12s} {r['us_per_call']:9.2f} {r['flexchain_cpu_s']:16.3f} "
              f"{r['max_abs_diff_tip']:12.2e}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2), encoding="utf-8")
    return rows


if __name__ == "__main__":
    main()
