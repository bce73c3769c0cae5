"""Per-call cost of the joints of the rigid-link half vehicle, and a short run (issue 13).

The thesis's model (1) of the tracked vehicle (samples/vehicle/half_vehicle_rigid.toml: 78
planar bodies, 76 revolute joints with multipliers, 63 of them the track's pins) is built; at
its initial state the CPU time per call is printed of the joints' ``Φ``, ``Φ_q`` and
``∂(Φ_qᵀλ)/∂q`` (:class:`solver.joints.PlanarPins` evaluates the planar pins together), of the
system's forces and tangent, and of what a Newton iteration of the index-3 integrator evaluates:
the residual (forces, ``Φ`` and ``Φ_q``) and the tangent (``K``, ``C`` and ``∂(Φ_qᵀλ)/∂q``),
each alone and one after the other at the same state (the tangent then reuses the contacts'
evaluation of the residual).
Then a run of the scene to ``--t-end`` (0.1 s; after a warm-up run of 0.01 s that loads the
compiled kernels) gives the CPU seconds of the whole simulation.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_joints.py [--repeats 5]
        [--t-end 0.1] [--quick] [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.harness import (  # noqa: E402
    case_rows,
    load_average,
    parser,
    print_case_rows,
    print_table,
    single_blas_thread,
    timed,
    write_json,
)

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle_rigid.toml"


def _cases(system) -> list:
    """``(name, count, fn)`` of the per-call measurements at the initial state.

    The contacts keep their last evaluation for a call at the same state to the last bit (the
    Newton matrix is built where the residual was just evaluated), so the residual and tangent
    rows alternate between the initial state and one a last bit away (the same contacts, the
    same work), each call then evaluated afresh; the Newton-iteration row evaluates the
    residual at a new state and the tangent there, as the integrator does."""
    q0, v = system.initial_state()
    states = [q0, np.nextafter(q0, np.inf)]
    lam = np.ones(system.n_constraints)  # the values do not change the work
    calls = [0]

    def state():
        calls[0] += 1
        return states[calls[0] % 2]

    def residual(q=None):
        q = state() if q is None else q
        Q = system.forces(0.0, q, v)
        J = system.constraint_jacobian(0.0, q)
        return Q - J.T @ lam, system.constraints(0.0, q)

    def tangent(q=None):
        q = state() if q is None else q
        return system.tangent(0.0, q, v), system.constraint_force_jacobian(0.0, q, lam)

    def iteration():
        q = state()
        return residual(q), tangent(q)

    return [
        ("joints Φ", 1, lambda: system.constraints(0.0, q0)),
        ("joints Φ_q", 1, lambda: system.constraint_jacobian(0.0, q0)),
        ("joints ∂(Φ_qᵀλ)/∂q", 1, lambda: system.constraint_force_jacobian(0.0, q0, lam)),
        ("system forces", 1, lambda: system.forces(0.0, state(), v)),
        ("system tangent K, C", 1, lambda: system.tangent(0.0, state(), v)),
        ("residual (Q, Φ, Φ_q)", 1, residual),
        ("tangent (K, C, ∂(Φ_qᵀλ)/∂q)", 1, tangent),
        ("Newton iteration: residual, tangent", 1, iteration),
    ]


def _run(t_end: float):
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(SCENE, {"output.t_end": t_end, "output.dt": 0.01}))
    res = run(b, report=None)
    res.raise_for_status()
    return res


def main(argv=None) -> int:
    """Print the tables (and write JSON with ``--json``)."""
    ap = parser(__doc__)
    ap.add_argument("--t-end", type=float, default=0.1, help="end of the timed run [s]")
    args = ap.parse_args(argv)
    from icada.scenes import load_scene
    from icada.scenes.builder import build

    system = build(load_scene(SCENE)).model
    repeats = 1 if args.quick else args.repeats
    t_end = 0.01 if args.quick else args.t_end
    with single_blas_thread():
        rows = case_rows(_cases(system), repeats=repeats)
        if not args.quick:
            _run(0.01)  # loads (or compiles) the kernels: not part of the timed run
        run_time = timed(lambda: _run(t_end))
    res = run_time.value
    run_row = {"t_end": t_end, "steps": int(res.counters.get("steps", 0)),
               "newton": int(res.counters.get("n_newton", 0)),
               "cpu_s": run_time.cpu, "wall_s": run_time.wall}
    print(f"rigid half vehicle: {len(system.bodies)} bodies, {len(system.joints)} joints, "
          f"{system.n_constraints} constraint rows, n = {system.n} (load {load_average():.1f})")
    print_case_rows(rows)
    print_table([run_row], [("t_end", "t_end [s]", ".3g"), ("steps", "steps", "d"),
                            ("newton", "Newton its", "d"), ("cpu_s", "CPU [s]", ".2f"),
                            ("wall_s", "wall [s]", ".2f")], title="run")
    write_json(args.json, {"rows": rows, "run": run_row}, "bench_joints")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
