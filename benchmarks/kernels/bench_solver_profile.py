"""Where the embedded solver spends its time: model calls per force model, and whole runs.

Part 1 — ``AncfModel.forces`` / ``AncfModel.tangent`` (reduced coordinates: gather, element kernel,
scatter, Bᵀ·B) for every force model at 8/64/512 elements, µs per call, next to the bare element
kernel (``model.elastic.forces`` on the gathered coordinates), so the column ``ovh`` is the share of
the call that is not element arithmetic. Planar elements by default (``--dim 3`` for spatial).

Part 2 — whole runs with the split of wall time into force calls, tangent calls, Newton-matrix
factorisation + solves and the rest (integrator Python):

* flexible pendulum (Berzeri–Shabana set: 16 ``cable2d`` elements, 66 coordinates, cable-eb, pinned,
  released horizontally), t ∈ [0, 1] s, HHT h = 2e-3 (full and modified Newton), generalized-α
  (ρ∞ = 0.8), DOP853 (rtol 1e-6); error = max tip distance (m) at t = 0.2 … 1.0 against the
  independent DOP853 reference of ancf-reference.md §4.6 (Green ε + κ, n = 16);
* eight-link chain of thesis §2.6.1 (8 ``beam2d`` links pinned, 1 m, 0.01 × 0.01 m, E = 2e8 Pa,
  ρ = 7800 kg/m³, continuum forces, gravity, base X = −0.01 sin(0.1πt)), t ∈ [0, 0.5] s,
  HHT h = 1e-3; error = tip of link 8 against HHT at h/4 (reported, no reference table).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_solver_profile.py [--quick] [--dim 2|3]
        [--json PATH] [--profile]

``--profile`` prints the 15 most expensive functions (cProfile, internal time) of the pendulum run.
"""

from __future__ import annotations

import cProfile
import os
import pstats
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import cpu_per_call, load_average, parser, timed, write_json  # noqa: E402
from solver.constraints import Joint  # noqa: E402
from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, Section  # noqa: E402
from solver.forces import Material  # noqa: E402
from solver.mesh import Mesh  # noqa: E402
from solver.model import AncfModel, PrescribedMotion  # noqa: E402
from solver.simulate import simulate  # noqa: E402

SIZES = (8, 64, 512)
#: ancf-reference.md §4.6, Green ε + κ = r'×r''/|r'|³, n = 16: tip (x, y) at t = 0.2, 0.4, …, 1.0.
PENDULUM_TIP = np.array([[1.17903, -0.19614], [0.84332, -0.78283], [-0.36484, -1.20281],
                         [-0.91560, -0.77462], [-1.16146, -0.11259]])


def model_cases(dim):
    sec, mat = Section.rectangle(0.02, 0.01), Material(E=2e9, nu=0.3, rho=7800.0)
    cab, beam = (Cable3D, Beam3D) if dim == 3 else (Cable2D, Beam2D)
    return [
        ("simplified-eb", cab(section=sec), "simplified-eb", {}),
        ("cable-eb", cab(section=sec), "cable-eb", {}),
        ("elastic-line", beam(section=sec), "elastic-line", {}),
        ("CM full", beam(section=sec), "continuum", {"rule": "full"}),
        ("CM 522", beam(section=sec), "continuum", {"rule": "522"}),
        ("CM 422", beam(section=sec), "continuum", {"rule": "422"}),
        ("CM full + Poisson fix", beam(section=sec), "continuum", {"poisson_fix": True}),
        ("Neo-Hookean full", beam(section=sec), "neo-hookean", {}),
    ], mat


def model_rows(dim, sizes):
    cases, mat = model_cases(dim)
    rows = []
    for n in sizes:
        for name, el, fm, opts in cases:
            mesh = Mesh.straight(el, 1.0, n).with_joints([Joint("prescribed", nodes=(0,))])
            m = AncfModel(mesh, fm, mat, gravity=[0.0] * (dim - 1) + [-9.81], options=opts)
            q = mesh.q0 + 1e-4 * np.random.default_rng(0).normal(size=mesh.n_dof)
            v = np.zeros_like(q)
            ee = m.coordinates(0.0, q)[0][mesh.dof_map]
            tf = cpu_per_call(lambda m=m, q=q, v=v: m.forces(0.0, q, v)) * 1e6
            tk = cpu_per_call(lambda m=m, q=q, v=v: m.tangent(0.0, q, v)) * 1e6
            kf = cpu_per_call(lambda m=m, e=ee: m.elastic.forces(e)) * 1e6
            kk = cpu_per_call(lambda m=m, e=ee: m.elastic.tangent(e)) * 1e6
            rows.append({"model": name, "elements": n, "n_dof": mesh.n_dof, "forces_us": tf,
                         "tangent_us": tk, "kernel_forces_us": kf, "kernel_tangent_us": kk})
    return rows


class _Clock:
    """Wall time spent in wrapped callables (nested calls are counted in the innermost only)."""

    def __init__(self):
        self.total = {}
        self._stack = []

    def wrap(self, obj, name, label):
        fn = getattr(obj, name)

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            self._stack.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                dt = time.perf_counter() - t0
                inner = self._stack.pop()
                self.total[label] = self.total.get(label, 0.0) + dt - inner
                if self._stack:
                    self._stack[-1] += dt

        setattr(obj, name, timed)


def pendulum():
    mesh = Mesh.straight(Cable2D(section=Section.rectangle(0.2, 0.009)), 1.2, 16)
    mesh = mesh.with_joints([Joint("prescribed", nodes=(0,), kinds=("r",))])
    model = AncfModel(mesh, "cable-eb", Material(E=0.7e6, nu=0.3, rho=5540.0), gravity=[0, -9.81])
    tip = {"tip": lambda t, q, v: model.coordinates(t, q)[0][-4:-2]}
    return model, mesh.q0, tip


def chain():
    mesh = Mesh.straight(Beam2D(Section.rectangle(0.01, 0.01)), 1.0, 8, joint="pin")
    mesh = mesh.with_joints([Joint("prescribed", (0,), kinds=("r",), name="base")])
    w = 0.1 * np.pi
    base = PrescribedMotion(
        (0, 1), lambda t: np.array([-0.01 * np.sin(w * t), 0.0]),
        lambda t: np.array([-0.01 * w * np.cos(w * t), 0.0]),
        lambda t: np.array([0.01 * w * w * np.sin(w * t), 0.0]), name="base")
    model = AncfModel(mesh, "continuum", Material(E=2e8, nu=0.3, rho=7800.0), gravity=[0, -9.81],
                      prescribed=[base])
    tip = {"tip": lambda t, q, v: model.coordinates(t, q)[0][-6:-4]}
    return model, mesh.q0, tip


def run_case(build, t1, times, method, setting, profile=False):
    model, q0, probes = build()
    clock = _Clock()
    clock.wrap(model, "_forces", "forces")
    clock.wrap(model, "_tangent", "tangent")
    from solver.integrators import generalized_alpha as ga

    orig = ga.GeneralizedAlphaBase._factor

    def factor(self, *a):
        if "_wrapped" not in self.__dict__:
            self._wrapped = True
            clock.wrap(self, "_factor", "factor")
        return orig(self, *a)

    ga.GeneralizedAlphaBase._factor = factor
    prof = cProfile.Profile() if profile else None
    try:
        if prof:
            prof.enable()
        t = timed(lambda: simulate(model, (0.0, t1), q0, None, method, output_times=times,
                                   probes=probes, **setting))
        res, wall, cpu = t.value, t.wall, t.cpu
    finally:
        if prof:
            prof.disable()
        ga.GeneralizedAlphaBase._factor = orig
    if prof:
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
    return res, wall, cpu, clock.total


def run_rows(quick, profile):
    times = np.array([0.2, 0.4, 0.6, 0.8, 1.0])
    t1 = 0.4 if quick else 1.0
    ptimes = times[times <= t1 + 1e-12]
    cases = [("pendulum", pendulum, t1, ptimes, "hht", {"h": 2e-3, "newton": "full"}),
             ("pendulum", pendulum, t1, ptimes, "hht", {"h": 2e-3, "newton": "modified"}),
             ("pendulum", pendulum, t1, ptimes, "genalpha", {"h": 2e-3, "rho_inf": 0.8}),
             ("pendulum", pendulum, t1, ptimes, "DOP853", {"rtol": 1e-6, "atol": 1e-9})]
    ct1 = 0.1 if quick else 0.5
    ctimes = np.linspace(ct1 / 5, ct1, 5)
    cases += [("chain8", chain, ct1, ctimes, "hht", {"h": 1e-3, "newton": "full"}),
              ("chain8", chain, ct1, ctimes, "hht", {"h": 1e-3, "newton": "modified"})]
    chain_ref = None
    rows = []
    for k, (problem, build, tt, ts, method, setting) in enumerate(cases):
        res, wall, cpu, split = run_case(build, tt, ts, method, setting, profile and k == 0)
        tip = res.probes["tip"]
        if problem == "pendulum":
            err = float(np.linalg.norm(tip - PENDULUM_TIP[: len(ts)], axis=1).max())
        else:
            if chain_ref is None:
                ref = run_case(build, tt, ts, "hht", {"h": setting["h"] / 4})[0]
                chain_ref = ref.probes["tip"]
            err = float(np.linalg.norm(tip - chain_ref, axis=1).max())
        c = res.counters
        rows.append({"problem": problem, "method": method, "setting": setting, "t_end": tt,
                     "success": res.success, "error_m": err, "wall_s": wall, "cpu_s": cpu,
                     "steps": c["steps"], "nfev": c["nfev"], "njev": c["njev"], "nlu": c["nlu"],
                     "forces_s": split.get("forces", 0.0), "tangent_s": split.get("tangent", 0.0),
                     "factor_s": split.get("factor", 0.0)})
    return rows


def _fmt_setting(s):
    return ",".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in s.items())


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=None)  # --quick: 8/64 elements, short runs
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2)
    ap.add_argument("--profile", action="store_true", help="cProfile the first pendulum run")
    ap.add_argument("--skip-models", action="store_true")
    args = ap.parse_args(argv)
    load = load_average()
    print(f"load average {load:.2f}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    mrows = [] if args.skip_models else model_rows(args.dim, SIZES[:2] if args.quick else SIZES)
    if mrows:
        print(f"\nAncfModel calls, dim {args.dim}; µs per call (ovh = 1 − kernel/model)")
        print(f"{'model':22s} {'n_el':>5s} {'n_dof':>6s} {'forces':>9s} {'kernel':>9s} {'ovh':>5s} "
              f"{'tangent':>9s} {'kernel':>9s} {'ovh':>5s}")
        for r in mrows:
            of = 1 - r["kernel_forces_us"] / r["forces_us"]
            ok = 1 - r["kernel_tangent_us"] / r["tangent_us"]
            print(f"{r['model']:22s} {r['elements']:5d} {r['n_dof']:6d} {r['forces_us']:9.1f} "
                  f"{r['kernel_forces_us']:9.1f} {of:5.0%} {r['tangent_us']:9.1f} "
                  f"{r['kernel_tangent_us']:9.1f} {ok:5.0%}")
        big = max(r["elements"] for r in mrows)
        ref = next(r for r in mrows if r["elements"] == big and r["model"] == "simplified-eb")
        print(f"relative kernel force cost at {big} elements (thesis Table III 1:37:128:57:47): " +
              " : ".join(f"{r['model']} {r['kernel_forces_us'] / ref['kernel_forces_us']:.1f}"
                         for r in mrows if r["elements"] == big))
    rrows = run_rows(args.quick, args.profile)
    print("\nwhole runs; wall split into force calls, tangent calls, factorisation+solves, rest")
    print(f"{'problem':9s} {'method':9s} {'setting':28s} {'ok':>3s} {'error[m]':>9s} "
          f"{'wall[s]':>8s} {'cpu[s]':>7s} {'steps':>6s} {'nfev':>6s} {'njev':>5s} {'nlu':>5s} "
          f"{'forces':>6s} {'tang':>6s} {'factor':>6s} {'rest':>6s}")
    for r in rrows:
        w = r["wall_s"]
        rest = w - r["forces_s"] - r["tangent_s"] - r["factor_s"]
        print(f"{r['problem']:9s} {r['method']:9s} {_fmt_setting(r['setting']):28s} "
              f"{'y' if r['success'] else 'n':>3s} {r['error_m']:9.2e} {w:8.3f} {r['cpu_s']:7.3f} "
              f"{r['steps']:6d} "
              f"{r['nfev']:6d} {r['njev']:5d} {r['nlu']:5d} {r['forces_s'] / w:6.0%} "
              f"{r['tangent_s'] / w:6.0%} {r['factor_s'] / w:6.0%} {rest / w:6.0%}")
    write_json(args.json, {"dim": args.dim, "model_rows": mrows, "run_rows": rrows},
               "solver_profile")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
