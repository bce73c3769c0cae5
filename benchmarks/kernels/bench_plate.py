"""Plate models: error against plate theory, mesh size and time (issue 14).

For each force model (``plate-kl``: exact Kirchhoff–Love, ``simplified-plate``: constant matrices,
thesis §4.6 analogue, ``plate-director``: the fully parameterised ``fullplate``, and for
comparison ``continuum-plate``: the beams' 3-D continuum forces with their Poisson remedy on the
``fullplate``, which shear-locks) and an n × n mesh
of the unit square plate (h = 0.01 m, E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³):

* ``ss``, ``cl``: relative error of the centre deflection under a uniform pressure, simply
  supported (against Navier's series) and clamped (against 0.00126532 q a⁴/D), small-deflection
  solution ``K̄(q0) Δq = Q̄``;
* ``f11``, ``f22``: relative error of ω₁₁ and ω₂₂ of the simply supported plate (shift-invert
  Lanczos on the reduced K̄, M̄; the 4 lowest modes are (1,1), (1,2), (2,1), (2,2));
* ``dof``; ``Q µs``, ``K ms``: least CPU time per call of one element-force and one
  element-tangent evaluation of the whole mesh (``benchmarks.harness.cpu_per_call``);
  ``solve s``: CPU time of model set-up + tangent + sparse solve.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_plate.py [--quick] [--json PATH]
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import cpu_per_call, parser, print_table, timed, write_json  # noqa: E402

A, H, E, NU, RHO = 1.0, 0.01, 2.0e11, 0.3, 7800.0
MODELS = {"plate-kl": "plate", "simplified-plate": "plate", "plate-director": "fullplate",
          "continuum-plate": "fullplate"}


def _model(force: str, n: int, support: str, pressure: bool):
    from solver.elements import ELEMENTS
    from solver.forces import Material
    from solver.forces.plate_loads import Pressure
    from solver.mesh import Mesh
    from solver.model import AncfModel
    from solver.plate_edges import rectangle_supports

    mesh = Mesh.rectangle(ELEMENTS[MODELS[force]](thickness=H), A, A, n, n)
    mesh = mesh.with_joints(rectangle_supports(mesh, support))
    loads = [Pressure(1.0)] if pressure else []
    if force == "continuum-plate":  # the comparison model, not in FORCE_MODELS
        from solver.forces.plate_director import PlateContinuum as force
    return AncfModel(mesh, force, Material(E=E, nu=NU, rho=RHO), loads=loads)


def _centre(force: str, n: int, support: str) -> float:
    import scipy.sparse.linalg as spla

    model = _model(force, n, support, True)
    mesh, q0 = model.mesh, model.mesh.q0
    K, _ = model.tangent(1.0, q0, np.zeros_like(q0))
    q = q0 + spla.spsolve(K.tocsc(), model.forces(1.0, q0, np.zeros_like(q0)))
    e = model.coordinates(1.0, q)[0].reshape(mesh.nodes.shape)
    r = mesh.nodes[:, 0]
    c = np.flatnonzero(np.hypot(r[:, 0] - A / 2, r[:, 1] - A / 2) < 1e-12)[0]
    D = E * H**3 / (12 * (1 - NU**2))
    return e[c, 0, 2] / (A**4 / D)


def _frequencies(force: str, n: int) -> np.ndarray:
    import scipy.sparse.linalg as spla

    model = _model(force, n, "simply", False)
    q0 = model.mesh.q0
    K, _ = model.tangent(0.0, q0, np.zeros_like(q0))
    w2 = spla.eigsh(K.tocsc(), k=4, M=model.M.tocsc(), sigma=0.0, which="LM",
                    return_eigenvectors=False)
    return np.sqrt(np.sort(w2))


def row(force: str, n: int) -> dict:
    """One table row (see the module docstring)."""
    from tests.references.plates import (
        CLAMPED_SQUARE_CENTRE,
        flexural_rigidity,
        navier_centre,
        ss_frequency,
    )

    run = timed(lambda: _centre(force, n, "simply"))
    ss, solve = run.value, run.cpu
    cl = _centre(force, n, "clamped")
    om = _frequencies(force, n)
    D = flexural_rigidity(E, H, NU)
    ref11, ref22 = (ss_frequency(k, k, A, A, D, RHO * H) for k in (1, 2))
    model = _model(force, n, "simply", False)
    el = model.elastic
    e = model.mesh.element_coordinates() + 1e-4
    return {
        "model": force,
        "n": n,
        "dof": int(model.mesh.n_dof),
        "ss": abs(ss / navier_centre() - 1),
        "cl": abs(cl / CLAMPED_SQUARE_CENTRE - 1),
        "f11": abs(om[0] / ref11 - 1),
        "f22": abs(om[3] / ref22 - 1),
        "force_us": 1e6 * cpu_per_call(lambda: el.forces(e)),
        "tangent_ms": 1e3 * cpu_per_call(lambda: el.tangent(e)),
        "solve_s": solve,
    }


COLUMNS = [("model", "model", ""), ("n", "n", "d"), ("dof", "dof", "d"), ("ss", "ss", ".2e"),
           ("cl", "cl", ".2e"), ("f11", "f11", ".2e"), ("f22", "f22", ".2e"),
           ("force_us", "Q µs", ".0f"), ("tangent_ms", "K ms", ".2f"),
           ("solve_s", "solve s", ".3f")]


def main(argv: list[str] | None = None) -> int:
    """Print the table; ``--json PATH`` also writes the rows."""
    args = parser(__doc__, repeats=None).parse_args(argv)
    sizes = (2, 4, 8) if args.quick else (2, 4, 8, 16)
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    rows = [row(force, n) for force in MODELS for n in sizes]
    print_table(rows, COLUMNS)
    orders = []
    for force in MODELS:
        sel = [r for r in rows if r["model"] == force]
        ns = np.array([r["n"] for r in sel], dtype=float)
        for key in ("ss", "cl", "f11"):
            err = np.array([max(r[key], 1e-300) for r in sel])
            order = float(np.polyfit(np.log(1 / ns), np.log(err), 1)[0])
            orders.append({"model": force, "quantity": key, "order": order})
            print(f"{force:17s} observed order of {key}: {order:.2f}")
    write_json(args.json, {"rows": rows, "orders": orders}, "bench_plate")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
