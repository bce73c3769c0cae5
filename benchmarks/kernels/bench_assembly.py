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

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    cpu_per_call,
    parser,
    print_table,
    single_blas_thread,
    write_json,
)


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


def _row(El, force: str, n: int, scatter) -> dict:
    """µs per call of the projector, its bincount, the numba scatter and the element tangent."""
    from solver.elements import Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel

    mesh = Mesh.straight(El(section=Section.rectangle(0.02, 0.01)), 1.0, n)
    m = AncfModel(mesh, force, Material(E=2e9, nu=0.3))
    P = m._project
    nc = mesh.element_coordinates().shape[1]
    ke = np.random.default_rng(0).normal(size=(n, nc, nc))
    x = ke.reshape(-1)
    ref = np.bincount(P.pos, weights=x if P.unit else x * P.wt, minlength=P.nnz)
    assert np.allclose(scatter(P.pos, P.wt, x, P.nnz, P.unit), ref, rtol=1e-13, atol=0)
    t_proj = cpu_per_call(lambda: P(ke)) * 1e6
    t_bc = cpu_per_call(lambda: np.bincount(
        P.pos, weights=x if P.unit else x * P.wt, minlength=P.nnz)) * 1e6
    t_nb = cpu_per_call(lambda: scatter(P.pos, P.wt, x, P.nnz, P.unit)) * 1e6
    t_el = cpu_per_call(lambda: m.elastic.tangent(m.elastic.e0)) * 1e6
    return {"case": f"{El.__name__} {force} {n}", "projector_us": t_proj, "bincount_us": t_bc,
            "numba_us": t_nb, "element_tangent_us": t_el,
            "saving_pct": 100 * (t_bc - t_nb) / (t_proj + t_el)}


def main(argv=None) -> int:
    """Print the table; ``--json PATH`` also writes the rows."""
    from solver.elements import Beam3D, Cable2D

    args = parser(__doc__, repeats=None).parse_args(argv)
    scatter = _scatter_kernel()
    cases = [(Cable2D, "cable-eb", 16)]
    if not args.quick:
        cases += [(Cable2D, "cable-eb", 512), (Beam3D, "continuum", 64)]
    with single_blas_thread():
        rows = [_row(*case, scatter) for case in cases]
    print_table(rows, [("case", "case", ""), ("projector_us", "projector µs", ".1f"),
                       ("bincount_us", "bincount µs", ".1f"), ("numba_us", "numba µs", ".1f"),
                       ("element_tangent_us", "el. tangent µs", ".1f"),
                       ("saving_pct", "saving %", ".1f")])
    write_json(args.json, rows, "bench_assembly")
    return 0


if __name__ == "__main__":
    sys.exit(main())
