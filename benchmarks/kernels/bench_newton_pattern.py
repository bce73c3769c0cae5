"""Sparse Newton matrix of generalized-α / HHT: scipy sums vs the fixed union pattern (issue 7).

``GeneralizedAlphaBase._factor`` fills the Newton matrix on a union CSC pattern of M, C, K, H
and the constraint blocks built once (solver/integrators/generalized_alpha.py
``_NewtonPattern``). This script times it against the previous implementation (scipy sparse
sums, ``sp.bmat`` and a CSC conversion every factorisation, reproduced below as ``_old_factor``),
old and new alternated, on

* the flexible eight-link chain, beam2d, 4 elements per link, h = 1 ms, 1 s
  (benchmarks/peers/run_peers.py ``_icada_flexchain``);
* samples/drives/belt_drive_c1.toml for 0.02 s (``icada.scenes.builder.run``).

Each row: median CPU time of ``--repeats`` runs per variant (process CPU: the steadier figure on
a loaded machine), factorisations, the formats of the tangent blocks that reach ``_factor``, and
the largest difference of the final probe values between the variants. Prints the 1-min load.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_newton_pattern.py [--repeats 3] [--quick]
        [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

import solver.integrators.generalized_alpha as ga  # noqa: E402
from benchmarks.harness import (  # noqa: E402
    ROOT,
    load_average,
    parser,
    print_table,
    timed,
    write_json,
)

sys.path.insert(0, str(ROOT / "benchmarks" / "peers"))

NEW_FACTOR = ga.GeneralizedAlphaBase._factor


def _old_factor(self, t, h, q, v, lam, Phi_q):
    """The sparse branch of ``_factor`` before the pattern (scipy sums every call)."""
    sys_, af = self.system, self.alpha_f
    if self._dense:
        return NEW_FACTOR(self, t, h, q, v, lam, Phi_q)
    K, C = sys_.tangent(t, q, v)
    H = None if Phi_q is None else sys_.constraint_force_jacobian(t, q, lam)
    bh2 = self.beta * h * h
    self.nlu += 1
    S = (1.0 - self.alpha_m) * sys_.M + (1.0 - af) * (self.gamma * h * C + bh2 * K)
    if Phi_q is not None:
        if H is not None:
            S = S + (1.0 - af) * bh2 * H
        S = sp.bmat([[S, (1.0 - af) * sp.csr_matrix(Phi_q).T], [Phi_q, None]])
    try:
        return spla.splu(sp.csc_matrix(S)).solve
    except RuntimeError:
        raise ga.DivergenceError(f"divergence at t = {t:.9g}: singular Newton matrix") from None


_SEEN: set = set()
_parts = ga._csr_parts


def _recording_parts(M, C, K, H, Phi_q):
    # which formats reach _factor (dense multibody tangent or pattern CSR?)
    def fmt(A):
        return "None" if A is None else (A.format if sp.issparse(A) else "dense")

    _SEEN.add(f"K {fmt(K)}, C {fmt(C)}, H {fmt(H)}, Φq {fmt(Phi_q)}")
    return _parts(M, C, K, H, Phi_q)


def _flexchain():
    from run_peers import _icada_flexchain

    tip, _ = _icada_flexchain(1e-3, 4, "beam2d")
    return np.asarray(tip, dtype=float).ravel()


def _belt():
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    res = run(build(load_scene(ROOT / "samples/drives/belt_drive_c1.toml")), t_end=0.02,
              report=None)
    return np.asarray(res.q[-1], dtype=float).ravel()


def _time(fn, variant):
    ga.GeneralizedAlphaBase._factor = NEW_FACTOR if variant == "new" else _old_factor
    t = timed(fn)
    return t.cpu, t.value


def main(argv=None) -> list[dict]:
    p = parser(__doc__, repeats=3)
    args = p.parse_args(argv)
    ga._csr_parts = _recording_parts
    rows = []
    cases = [("flexchain beam2d 4/link h=1ms 1s", _flexchain), ("belt_drive_c1 0.02 s", _belt)]
    if args.quick:
        cases, args.repeats = cases[1:], 1
    for name, fn in cases:
        _SEEN.clear()
        fn()  # warm-up (imports, caches)
        cpu = {"old": [], "new": []}
        vals = {}
        for _ in range(args.repeats):
            for variant in ("old", "new"):  # alternated: the load drifts
                t, vals[variant] = _time(fn, variant)
                cpu[variant].append(t)
        ga.GeneralizedAlphaBase._factor = NEW_FACTOR
        old, new = np.median(cpu["old"]), np.median(cpu["new"])
        diff = (float(np.abs(vals["old"] - vals["new"]).max())
                if vals["old"].size and vals["old"].shape == vals["new"].shape else float("nan"))
        rows.append({"case": name, "cpu_old_s": old, "cpu_new_s": new,
                     "speedup": old / new, "max_abs_diff": diff,
                     "blocks": sorted(_SEEN), "load1": load_average()})
    ga._csr_parts = _parts
    print_table(
        [{**r, "blocks": "; ".join(r["blocks"])} for r in rows],
        [("case", "case", ""), ("cpu_old_s", "old CPU s", ".3f"), ("cpu_new_s", "new CPU s", ".3f"),
         ("speedup", "speedup", ".2f"), ("max_abs_diff", "max |Δ|", ".2e"),
         ("load1", "load1", ".2f"), ("blocks", "blocks reaching _factor", "")],
    )
    write_json(args.json, rows, "newton_pattern")
    return rows


if __name__ == "__main__":
    main()
