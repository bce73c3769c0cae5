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
* ``dof``; ``Q µs``, ``K ms``: median CPU time of one element-force and one element-tangent
  evaluation of the whole mesh; ``solve s``: CPU time of model set-up + tangent + sparse solve.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_plate.py [--quick] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

A, H, E, NU, RHO = 1.0, 0.01, 2.0e11, 0.3, 7800.0
MODELS = {"plate-kl": "plate", "simplified-plate": "plate", "plate-director": "fullplate",
          "continuum-plate": "fullplate"}


def _cpu(fn, repeats: int = 5) -> float:
    ts = []
    for _ in range(repeats):
        c = time.process_time()
        fn()
        ts.append(time.process_time() - c)
    return float(np.median(ts))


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

    c = time.process_time()
    ss = _centre(force, n, "simply")
    solve = time.process_time() - c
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
        "force_us": 1e6 * _cpu(lambda: el.forces(e)),
        "tangent_ms": 1e3 * _cpu(lambda: el.tangent(e)),
        "solve_s": solve,
    }


def main(argv: list[str] | None = None) -> int:
    """Print the table; ``--json PATH`` also writes the rows."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="meshes 2, 4, 8 only")
    p.add_argument("--json", type=Path, help="write the rows to this JSON file")
    args = p.parse_args(argv)
    sizes = (2, 4, 8) if args.quick else (2, 4, 8, 16)
    load = os.getloadavg()[0]
    print(f"load average {load:.2f}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    head = (f"{'model':17s} {'n':>3s} {'dof':>5s} {'ss':>9s} {'cl':>9s} {'f11':>9s} {'f22':>9s}"
            f" {'Q µs':>8s} {'K ms':>7s} {'solve s':>8s}")
    print(head)
    rows = []
    for force in MODELS:
        for n in sizes:
            r = row(force, n)
            rows.append(r)
            print(f"{r['model']:17s} {n:3d} {r['dof']:5d} {r['ss']:9.2e} {r['cl']:9.2e} "
                  f"{r['f11']:9.2e} {r['f22']:9.2e} {r['force_us']:8.0f} {r['tangent_ms']:7.2f}"
                  f" {r['solve_s']:8.3f}")
    for force in MODELS:
        sel = [r for r in rows if r["model"] == force]
        ns = np.array([r["n"] for r in sel], dtype=float)
        for key in ("ss", "cl", "f11"):
            err = np.array([max(r[key], 1e-300) for r in sel])
            order = np.polyfit(np.log(1 / ns), np.log(err), 1)[0]
            print(f"{force:17s} observed order of {key}: {order:.2f}")
    if args.json:
        args.json.write_text(json.dumps({"load": load, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
