"""Is a compiled scatter of element matrices into the fixed CSR pattern worth having?

``AncfModel`` projects element tangents with ``solver.model._Projector``: for selection ``B`` one
``np.bincount`` of the element entries into ``K̄.data`` plus the CSR constructor. This times the
projector call, its bincount alone and a numba loop doing the same scatter (a candidate for
``solver/_assembly_jit.py``), next to the compiled element tangent of the same model, µs per call
(least CPU time, one BLAS thread). The scatter is a clear win only if it saves a visible share of
projector + element tangent. Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_assembly.py [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def _scatter_kernel():
    from solver._jit import njit

    @njit
    def scatter(pos, wt, x, nnz, unit):
        """``data[pos[i]] += x[i] (· wt[i])`` — the projector's bincount as one compiled loop."""
        data = np.zeros(nnz)
        if unit:
            for i in range(x.size):
                data[pos[i]] += x[i]
        else:
            for i in range(x.size):
                data[pos[i]] += x[i] * wt[i]
        return data

    return scatter


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    from icada.bench.table3 import cpu_per_call, single_blas_thread
    from solver.elements import Beam3D, Cable2D, Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel

    single_blas_thread()
    scatter = _scatter_kernel()
    rows = []
    print(f"{'case':22s} {'projector':>10s} {'bincount':>9s} {'numba':>8s} {'el. tangent':>12s} "
          f"{'saving %':>9s}")
    for El, force, n in ((Cable2D, "cable-eb", 16), (Cable2D, "cable-eb", 512),
                         (Beam3D, "continuum", 64)):
        mesh = Mesh.straight(El(section=Section.rectangle(0.02, 0.01)), 1.0, n)
        m = AncfModel(mesh, force, Material(E=2e9, nu=0.3))
        P = m._project
        nc = mesh.element_coordinates().shape[1]
        ke = np.random.default_rng(0).normal(size=(n, nc, nc))
        x = ke.reshape(-1)
        ref = np.bincount(P.pos, weights=x if P.unit else x * P.wt, minlength=P.nnz)
        assert np.allclose(scatter(P.pos, P.wt, x, P.nnz, P.unit), ref, rtol=1e-13, atol=0)
        t_proj = cpu_per_call(lambda P=P, ke=ke: P(ke)) * 1e6
        t_bc = cpu_per_call(lambda P=P, x=x: np.bincount(
            P.pos, weights=x if P.unit else x * P.wt, minlength=P.nnz)) * 1e6
        t_nb = cpu_per_call(lambda P=P, x=x: scatter(P.pos, P.wt, x, P.nnz, P.unit)) * 1e6
        t_el = cpu_per_call(lambda m=m: m.elastic.tangent(m.elastic.e0)) * 1e6
        saving = 100 * (t_bc - t_nb) / (t_proj + t_el)
        name = f"{El.__name__} {force} {n}"
        rows.append({"case": name, "projector_us": t_proj, "bincount_us": t_bc,
                     "numba_us": t_nb, "element_tangent_us": t_el, "saving_pct": saving})
        print(f"{name:22s} {t_proj:10.1f} {t_bc:9.1f} {t_nb:8.1f} {t_el:12.1f} {saving:9.1f}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
