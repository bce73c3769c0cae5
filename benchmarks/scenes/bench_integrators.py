"""Work–precision of every integrator: error against a reference vs wall time.

Problems
--------
oscillator
    ``q̈ = −4 q``, ``q(0) = 1``, t ∈ [0, 10] (≈ 3 periods); error = max state error at 10 outputs
    against the analytic solution (velocity scaled by 1/ω).
pendulum
    Rigid pendulum released horizontally, t ∈ [0, 2]; error = max angle error [rad] at 21 outputs
    against DOP853 at rtol 1e-12 on the minimal coordinate θ. HHT/gen-α run the Cartesian index-3
    form (``x² + y² = L²``, Lagrange multiplier); the ODE methods run the θ form.

ancf (with ``--ancf``)
    Berzeri–Shabana flexible pendulum, 16 Cable2D elements (66 reduced coordinates), t ∈ [0, 0.4];
    error = max tip distance [m] at t = 0.2, 0.4 against the ancf-reference.md §4.6 table
    (independent DOP853, rtol 1e-9). Shows full vs modified Newton on a real ANCF model.

Usage: ``python benchmarks/scenes/bench_integrators.py [--quick] [--ancf] [--json PATH]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import scipy.integrate
import scipy.sparse as sp

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import parser, print_table, timed, write_json  # noqa: E402
from solver.simulate import simulate  # noqa: E402
from solver.system import LinearSystem, MechanicalSystem  # noqa: E402
from tests.references.toy_systems import CartesianPendulum  # noqa: E402

G, L = 9.81, 1.0
FIXED = {"hht": {}, "genalpha": {"rho_inf": 0.8}}
ADAPTIVE = ["adams", "RK45", "DOP853", "Radau", "BDF", "LSODA"]


class PendulumTheta(MechanicalSystem):
    """The same pendulum in the minimal coordinate θ (from the downward vertical), unit mass."""

    def __init__(self):
        super().__init__(sp.csr_matrix([[L * L]]))

    def _forces(self, t, q, v):
        return -G * L * np.sin(q)

    def _tangent(self, t, q, v):
        return sp.csr_matrix([[G * L * np.cos(q[0])]]), sp.csr_matrix((1, 1))


def oscillator_case(method, setting):
    times = np.linspace(1.0, 10.0, 10)
    res = simulate(
        LinearSystem(np.eye(1), [[4.0]]),
        (0.0, 10.0),
        [1.0],
        [0.0],
        method,
        output_times=times,
        **setting,
    )
    err = np.hypot(res.q[:, 0] - np.cos(2 * times), (res.v[:, 0] + 2 * np.sin(2 * times)) / 2)
    return res, float(err.max())


def pendulum_case(method, setting, reference):
    times = np.linspace(0.0, 2.0, 21)
    if method in FIXED:
        res = simulate(
            CartesianPendulum(L, 1.0, G),
            (0.0, 2.0),
            [L, 0.0],
            [0.0, 0.0],
            method,
            output_times=times,
            **setting,
        )
        theta = np.arctan2(res.q[:, 0], -res.q[:, 1])
    else:
        res = simulate(
            PendulumTheta(), (0.0, 2.0), [np.pi / 2], [0.0], method, output_times=times, **setting
        )
        theta = res.q[:, 0]
    return res, float(np.abs(theta - reference).max())


ANCF_TIP = np.array([[1.17903, -0.19614], [0.84332, -0.78283]])


def ancf_cases(quick):
    """Rows for the flexible pendulum (imports the model stack only when asked for)."""
    from solver.constraints import Joint
    from solver.elements import Cable2D, Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel

    mesh = Mesh.straight(Cable2D(section=Section.rectangle(0.2, 0.009)), 1.2, 16)
    mesh = mesh.with_joints([Joint("prescribed", nodes=(0,), kinds=("r",))])
    model = AncfModel(mesh, "cable-eb", Material(E=0.7e6, nu=0.3, rho=5540.0), gravity=[0, -9.81])
    tip = {"tip": lambda t, q, v: model.coordinates(t, q)[0][-4:-2]}
    hs = [2e-3] if quick else [2e-3, 1e-3]
    cases = [("hht", {"h": h, "newton": nw}) for h in hs for nw in ("full", "modified")]
    cases += [("genalpha", {"h": h, "rho_inf": 0.8, "newton": "modified"}) for h in hs]
    cases += [(m, {"rtol": 1e-6, "atol": 1e-9}) for m in ("adams", "DOP853", "LSODA")]
    rows = []
    for method, setting in cases:
        t = timed(lambda method=method, setting=setting: simulate(
            model, (0.0, 0.4), mesh.q0, None, method, output_times=[0.2, 0.4], probes=tip, **setting
        ))
        res, wall = t.value, t.wall
        err = float(np.linalg.norm(res.probes["tip"] - ANCF_TIP, axis=1).max())
        rows.append(_row("ancf", method, setting, err, wall, res))
    return rows


def _row(problem, method, setting, err, wall, res):
    return {
        "problem": problem,
        "method": method,
        "setting": setting,
        "error": err,
        "wall_s": wall,
        "steps": res.counters["steps"],
        "nfev": res.counters["nfev"],
        "nlu": res.counters["nlu"],
        "success": res.success,
    }


def settings(method, quick):
    if method in FIXED:
        hs = [4e-3, 1e-3] if quick else [8e-3, 4e-3, 2e-3, 1e-3, 5e-4]
        return [{"h": h, **FIXED[method]} for h in hs]
    rtols = [1e-5, 1e-8] if quick else [1e-4, 1e-6, 1e-8, 1e-10]
    return [{"rtol": r, "atol": r * 1e-2} for r in rtols]


def run(quick=False):
    ref = scipy.integrate.solve_ivp(
        lambda t, y: [y[1], -G / L * np.sin(y[0])],
        (0, 2),
        [np.pi / 2, 0.0],
        "DOP853",
        t_eval=np.linspace(0, 2, 21),
        rtol=1e-12,
        atol=1e-14,
    ).y[0]
    rows = []
    for problem in ("oscillator", "pendulum"):
        for method in [*FIXED, *ADAPTIVE]:
            for setting in settings(method, quick):
                case = (
                    (lambda m=method, s=setting: oscillator_case(m, s))
                    if problem == "oscillator"
                    else (lambda m=method, s=setting: pendulum_case(m, s, ref))
                )
                t = timed(case)
                (res, err), wall = t.value, t.wall
                rows.append(_row(problem, method, setting, err, wall, res))
    return rows


def main(argv=None):
    ap = parser(__doc__, repeats=None)  # --quick: two settings per method
    ap.add_argument("--ancf", action="store_true", help="add the ANCF flexible pendulum")
    args = ap.parse_args(argv)
    rows = run(args.quick) + (ancf_cases(args.quick) if args.ancf else [])
    shown = [
        {**r, "setting": ", ".join(
            f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in r["setting"].items()
        )}
        for r in rows
    ]
    print_table(shown, [("problem", "problem", ""), ("method", "method", ""),
                        ("setting", "setting", ""), ("error", "error", ".2e"),
                        ("wall_s", "wall [s]", ".4f"), ("steps", "steps", "d"),
                        ("nfev", "nfev", "d"), ("nlu", "nlu", "d")])
    write_json(args.json, rows, "integrators")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
