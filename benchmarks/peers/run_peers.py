"""icada and Exudyn side by side at equal error: static cantilever elastica, the flexible
pendulum, the stiff and the flexible eight-link chain and the belt drive, one after the other in
this process. Usage::

    pip install exudyn            # only for this benchmark
    python benchmarks/peers/run_peers.py [--json benchmarks/peers/results.json] [--repeats 3]
                                         [--doc docs/benchmarks.md] [--from-json results.json]

``--doc`` replaces only the Peers section of the document; ``--from-json`` re-renders stored runs.

Accuracy measure (the same for both codes): the relative norm of the tip error, each code against
the exact solution of *its own* constitutive law (the two cable laws differ by O(axial strain)):
for the elastica the extensible elastica of :func:`icada.bench.elastica` (``cable-eb`` /
``exudyn`` law), for the pendulum the code's own finest run (16 elements, h = 1.25e-4 s), for the
stiff chain the rigid chain in minimal coordinates (tests/references/rigid_chain.py), for the
flexible chain (E = 2e8 Pa) the code's own finest run (8 elements per link, h = 1.25e-4 s). The
ratio column is icada's time (wall, or CPU with ``--clock cpu``) over Exudyn's for the cheapest
run of each reaching the level.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

# One BLAS thread, set before numpy loads OpenBLAS: on the shared 2-CPU box a second spinning
# BLAS thread made icada's dense Newton solves (cable2d chain, 160 unknowns) 8-17x slower and
# erratic under load (9-20 s instead of 1.2 s); Exudyn runs single-threaded too.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))  # the repository root
sys.path.insert(0, str(HERE))

from benchmarks.harness import ROOT, load_average, solve_seconds, timed  # noqa: E402

LEVELS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)

E, B, H, L = 2.07e11, 0.1, 0.1, 2.0
EA, EI = E * B * H, E * B * H**3 / 12
P_TIP = 5 * EI / L**2  # the cantilever_elastica scene: PL²/EI = 5


def _row(problem: str, code: str, setting: str, error: float, wall: float, line: str) -> dict:
    """One result row (and its progress line on stdout)."""
    print(line, flush=True)
    return {"problem": problem, "code": code, "setting": setting, "error": error, "time": wall}


def _median(fn, repeats):
    """Result and median wall time of ``repeats`` runs after one untimed warm-up (both codes pay
    one-off costs on a first call: imports, einsum planning, Exudyn's system set-up)."""
    fn()
    vals = [fn() for _ in range(repeats)]
    return vals[0][0], float(np.median([v[1] for v in vals]))


def _icada(scene: str, overrides: dict, probe: str):
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(ROOT / "samples" / scene, overrides))
    t = timed(lambda: run(b))
    res, wall = t.value, solve_seconds(t)
    if not res.success:
        return np.full(2, np.nan), wall
    return res.probes[probe][-1], wall


def elastica_rows(repeats: int) -> list[dict]:
    import exudyn_cases as ex

    from icada.bench import elastica

    refs = {
        "icada": elastica(L, EA, EI, [0, -P_TIP], law="cable-eb"),
        "exudyn": elastica(L, EA, EI, [0, -P_TIP], law="exudyn"),
    }
    rows = []
    for n in (2, 4, 8, 16, 32):
        runs = {
            "icada": lambda n=n: _icada(
                "verification/cantilever_elastica.toml", {"geometry.n_elements": n}, "tip"
            ),
            "exudyn": lambda n=n: ex.cantilever(n, 10),
        }
        for code, fn in runs.items():
            u, wall = _median(fn, repeats)
            err = float(np.linalg.norm(u - refs[code]) / np.linalg.norm(refs[code]))
            line = f"elastica {code:6s} n={n:<3d} err {err:.2e}  {wall:.4f} s"
            rows.append(_row("cantilever elastica", code, f"n={n}", err, wall, line))
    return rows


def pendulum_rows(repeats: int) -> list[dict]:
    import exudyn_cases as ex

    over = lambda n, h: {"geometry.n_elements": n, "integrator.step": h}  # noqa: E731
    fine = {
        "icada": _icada("sweeps/pendulum.toml", over(16, 1.25e-4), "tip")[0],
        "exudyn": ex.pendulum(16, 1.25e-4)[0],
    }
    rows = []
    for n, h in ((2, 5e-3), (4, 5e-3), (4, 2.5e-3), (4, 1e-3), (8, 1e-3), (8, 5e-4)):
        runs = {
            "icada": lambda n=n, h=h: _icada("sweeps/pendulum.toml", over(n, h), "tip"),
            "exudyn": lambda n=n, h=h: ex.pendulum(n, h),
        }
        for code, fn in runs.items():
            r, wall = _median(fn, repeats)
            err = float(np.linalg.norm(r - fine[code]) / L_PEND)
            line = f"pendulum {code:6s} n={n} h={h:g} err {err:.2e}  {wall:.4f} s"
            rows.append(_row("flexible pendulum", code, f"n={n} h={h:g}", err, wall, line))
    return rows


CHAIN_T = np.array([0.25, 0.5, 0.75, 1.0])  # s: sample times of the last link's tip


def _rigid_chain_tip(height: float) -> np.ndarray:
    """Tip of the eighth link of the rigid minimal-coordinate chain (tests/references), (4, 2) m.
    ``height`` = 0.01 m adds the cross-section rotary inertia that icada's beam2d element carries;
    cable elements (icada cable2d, Exudyn ANCFCable2D) carry none, so they are compared with 0."""
    sys.path.insert(0, str(ROOT))
    from tests.references.rigid_chain import RigidChain

    l, w = 0.125, 0.1 * np.pi
    c = RigidChain(
        8,
        l,
        7200 * 1e-4 * l,
        height,
        9.81,
        base_acc=lambda t: 0.01 * w * w * np.sin(w * t),
        base_pos=lambda t: -0.01 * np.sin(w * t),
    )
    th, _ = c.solve(CHAIN_T)
    return c.points(CHAIN_T, th, 1.0)


def _icada_chain(step: float, element: str):
    import tomllib

    from icada.scenes.builder import build
    from icada.scenes.parse import parse_scene

    path = ROOT / "samples/verification/eight_link_chain_stiff.toml"
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    over = {"output.t_end": float(CHAIN_T[-1]), "integrator.step": step}
    if element == "cable2d":
        doc["force"].pop("rule", None)  # a continuum quadrature key the cable model refuses
        over |= {"element.type": "cable2d", "force.model": "cable-eb"}
    b = build(parse_scene(doc, path, over))
    return _chain_tip(b)


def _chain_tip(b):
    """Last link's tip at CHAIN_T (k, 2) [m] and the solve's wall time [s] of a built chain."""
    from icada.scenes.builder import run

    t = timed(lambda: run(b))
    res, wall = t.value, solve_seconds(t)
    if not res.success:
        return np.full((len(CHAIN_T), 2), np.nan), wall
    idx = [int(np.argmin(np.abs(res.t - t))) for t in CHAIN_T]
    return np.asarray(res.probes["link8_tip"])[idx], wall


def chain_rows(repeats: int) -> list[dict]:
    """Stiff eight-link chain (thesis §2.6.1, E = 2e11 Pa, 1 s): error = max over t = 0.25 … 1 s
    of the tip distance to the rigid chain, over the chain length (1 m)."""
    import exudyn_cases as ex

    ref = {0.0: _rigid_chain_tip(0.0), 0.01: _rigid_chain_tip(0.01)}
    codes = {
        "icada beam2d": (lambda h: _icada_chain(h, "beam2d"), 0.01),
        "icada cable2d": (lambda h: _icada_chain(h, "cable2d"), 0.0),
        "exudyn": (lambda h: ex.chain(h, t_end=float(CHAIN_T[-1])), 0.0),
    }
    rows = []
    for h in (4e-3, 2e-3, 1e-3, 5e-4):
        for code, (fn, height) in codes.items():
            r, wall = _median(lambda fn=fn, h=h: fn(h), repeats)
            err = float(np.max(np.linalg.norm(r - ref[height], axis=1)))
            line = f"chain {code:13s} h={h:g} err {err:.2e}  {wall:.4f} s"
            rows.append(_row("eight-link chain (stiff)", code, f"h={h:g}", err, wall, line))
    return rows


#: Flexible chain (E = 2e8 Pa): ladder of (elements per link, step [s]) and each code's reference.
#: The last rung measures the reference's own step error.
FLEX_LADDER = (*((k, h) for k in (1, 2, 4) for h in (2e-3, 1e-3, 5e-4, 2.5e-4)), (8, 2.5e-4))
FLEX_FINE = (8, 1.25e-4)


def _icada_flexchain(step: float, per_link: int, element: str):
    """The flexible chain scene (samples/verification/eight_link_chain.toml, 1 s) with
    ``per_link`` elements per link: the straight pinned line becomes a collinear polyline of the
    eight links whose corners are pins, so the elements inside a link share their nodes (C1) and
    only the links are pinned — Exudyn's ``chain(per_link=...)`` topology. Only the tip probe is
    kept (the strain_yy probe has no meaning for cable2d). Returns the last link's tip at
    :data:`CHAIN_T`, shape (4, 2) m, and the wall time of ``run``."""
    import tomllib

    from icada.scenes.builder import build
    from icada.scenes.parse import parse_scene

    path = ROOT / "samples/verification/eight_link_chain.toml"
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    doc["geometry"] = {
        "type": "polyline",
        "points": [[0.125 * i, 0.0] for i in range(9)],
        "n_per_segment": per_link,
        "corner": "pin",
    }
    doc["probes"] = {"link8_tip": {**doc["probes"]["link8_tip"], "element": 8 * per_link - 1}}
    over = {"output.t_end": float(CHAIN_T[-1]), "integrator.step": step}
    if element == "cable2d":
        doc["force"].pop("rule", None)  # a continuum quadrature key the cable model refuses
        over |= {"element.type": "cable2d", "force.model": "cable-eb"}
    b = build(parse_scene(doc, path, over))
    return _chain_tip(b)


def flexchain_codes() -> dict:
    """``code -> fn(per_link, step) -> (tip (4, 2) m, wall s)`` of the flexible chain."""
    import exudyn_cases as ex

    return {
        "icada beam2d": lambda k, h: _icada_flexchain(h, k, "beam2d"),
        "icada cable2d": lambda k, h: _icada_flexchain(h, k, "cable2d"),
        "exudyn": lambda k, h: ex.chain(h, t_end=float(CHAIN_T[-1]), E=2e8, per_link=k),
    }


def flexchain_rows(repeats: int) -> list[dict]:
    """Flexible eight-link chain (thesis §2.6.1, E = 2e8 Pa, 1 s): error = max over
    t = 0.25 … 1 s of the tip distance to the code's own finest run (:data:`FLEX_FINE`), over the
    chain length (1 m). Also prints the distances between the three references."""
    codes = flexchain_codes()
    ref = {}
    for code, fn in codes.items():
        ref[code], wall = fn(*FLEX_FINE)
        print(
            f"flexchain {code:13s} reference {FLEX_FINE}: {wall:.1f} s {ref[code][-1]}", flush=True
        )
    for a, b in (("icada cable2d", "exudyn"), ("icada beam2d", "icada cable2d")):
        d = float(np.max(np.linalg.norm(ref[a] - ref[b], axis=1)))
        print(f"flexchain reference distance {a} - {b}: {d:.2e} m", flush=True)
    rows = []
    for k, h in FLEX_LADDER:
        for code, fn in codes.items():
            r, wall = _median(lambda fn=fn, k=k, h=h: fn(k, h), repeats)
            err = float(np.max(np.linalg.norm(r - ref[code], axis=1)))
            line = f"flexchain {code:13s} {k}/link h={h:g} err {err:.2e}  {wall:.4f} s"
            rows.append(_row(PROBLEMS["flexchain"], code, f"{k}/link h={h:g}", err, wall, line))
    return rows


L_PEND = 1.0

#: Belt drive ladder (elements, step [s]) and each code's reference run.
BELT_LADDER = ((16, 2e-3), (16, 1e-3), (24, 1e-3), (32, 1e-3), (32, 5e-4))
BELT_FINE = (48, 2.5e-4)
#: Rungs run by one code only, where it is cheap: Exudyn's n = 32, h = 5e-4 stops at 1.1e-3.
BELT_EXTRA = {"exudyn": ((48, 5e-4),)}


def belt_rows(repeats: int, icada_repeats: int = 1) -> tuple[list[dict], list[dict]]:
    """Two-pulley belt drive (benchmarks/peers/belt_drive.py): error = max over the sample times
    t = 0.1 … 0.4 s of |ω2 − ω2_ref| / ω1, ω2_ref the code's own finest run (:data:`BELT_FINE`).

    Runs take 1–60 s, so there is no warm-up run; Exudyn's runs (≈ 1–5 s) are repeated
    ``repeats`` times, icada's (≈ 10–60 s) ``icada_repeats`` times. Returns the
    rows and, per code, the steady-state physics check of the reference run
    (:func:`belt_drive.physics_check`)."""
    import exudyn_cases as ex
    from belt_drive import BELT, icada_belt, physics_check

    codes = {"icada": (icada_belt, "green"), "exudyn": (ex.belt_drive, "stretch")}
    fine, checks = {}, []
    for code, (fn, law) in codes.items():
        r, wall = fn(*BELT_FINE)
        if not r["success"]:
            raise RuntimeError(f"belt drive: the {code} reference run failed")
        fine[code] = r
        chk = physics_check(r["t"], r["omega2"], r["tensions"], BELT, law)
        checks.append({"code": code, "setting": _belt_setting(*BELT_FINE), "time": wall, **chk})
        print(f"belt {code:6s} reference {BELT_FINE}: {wall:.1f} s {chk}", flush=True)
    rows = []
    runs = [(n, h, code) for n, h in BELT_LADDER for code in codes]
    runs += [(n, h, code) for code, extra in BELT_EXTRA.items() for n, h in extra]
    for n, h, code in runs:
        fn = codes[code][0]
        vals = [fn(n, h) for _ in range(repeats if code == "exudyn" else icada_repeats)]
        r, wall = vals[0][0], float(np.median([v[1] for v in vals]))
        err = float(np.max(np.abs(r["omega2"] - fine[code]["omega2"])) / BELT["omega"])
        rows.append(
            {
                "problem": "belt drive (two pulleys, friction)",
                "code": code,
                "setting": _belt_setting(n, h),
                "error": err if r["success"] else float("nan"),
                "time": wall,
            }
        )
        print(f"belt {code:6s} n={n} h={h:g} err {err:.2e}  {wall:.3f} s", flush=True)
    return rows, checks


def _belt_setting(n: int, h: float) -> str:
    return f"n={n} h={h:g}"


#: Why icada is slower and what would close the gap (profiles named in the text; elastica, pendulum
#: and chain figures from the run of 2026-12-19 23:53 UTC, the others from their own runs).
NOTES = """**Where icada is slower, and why (elastica, pendulum, stiff chain: run of 2026-12-19
23:53 UTC).** The machine was shared with other jobs (1-min load average 4.4–6.4 on 2 CPUs); wall
times measured the load more than the codes (Exudyn's own runs varied 2× between two runs of the
same ladder), so these three problems are timed by each code's process CPU time (`--clock cpu`). At
equal error icada is 1.5–6.1× Exudyn on the elastica (0.81× at 1e-6, 32 elements), 7.4–12× on the
coarse pendulum rungs (and 18× *faster* on the fine one, where Exudyn's 8-element pendulum costs
0.25 s, ~200× its 4-element one; cause not investigated), 1.8–2.0× on the stiff eight-link chain
with icada's beam2d scene element and 0.68–0.84× like for like with cable2d. The same ladders on the
commit before the compiled step work (8b81b23), run by the same script just before, in the same
session (23:51 UTC, load 5.0–6.7): elastica 14 / 6.7 / 6.7 / 2.9 / 1.2×, pendulum 16 / 16 / 16 /
0.087×, chain beam2d 2.0 / 2.5×, chain cable2d 1.3 / 1.3× (levels 1e-2 … 1e-6). icada is the only
code that reaches 1e-4 on the chain: Exudyn's error stalls at 1.4e-4 (h = 1e-3) and grows to 5.6e-4
at h = 5e-4 while its run time jumps to 7 s CPU — its Newton cannot reach the relative tolerance
1e-8 there.

Where icada's time goes now (`OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_step_split.py`,
CPU time, load 4: share of a whole `run` in compiled numba calls / LAPACK getrf+getrs / the
interpreted rest): pendulum n = 4, h = 2.5e-3: 116 µs per Newton iteration, 26 / 7 / 67 %; elastica
n = 16: 180 µs, 26 / 20 / 53 %; stiff chain beam2d h = 4e-3 (1295 iterations, 4.3 per step): 265 µs,
39 / 19 / 42 %; cable2d: 179 µs, 34 / 19 / 47 % (docs/compiled-core.md). The interpreted rest is
spread over some fifty numpy calls and Python frames per iteration (model gather and scatter, the
Newton bookkeeping, the step and output logic, probes), each 1–5 µs; Exudyn does the same
generalized-α Newton in C++ and keeps its Jacobian over several iterations (on the stiff chain
icada's modified Newton saves nothing: it refactorises as often and doubles the residuals).

**Belt drive** (benchmarks/peers/belt_drive.py; both codes: closed belt of cables, EA = 2 kN, EI =
2.7e-3 N·m², ρA = 0.048 kg/m, 2 % initial stretch, pulleys R = 0.05 m at d = 0.2 m, ω1 ramp 0 → 50
rad/s and resisting torque 0 → 0.5 N·m on t = 0.05–0.2 s, J2 = 5e-4 kg·m², thesis contact law k =
9e7 N/m³, c_d = 2e3 N·s/m³, c_t = 1e6 N·s/m³, μ = 0.3, generalized-α ρ∞ = 0.8). Physics (table
above): both codes keep the tensions far inside the capstan limit (T_tight/T_slack = 1.38 ≤ e^{0.3π}
= 2.57) and transmit (T_tight − T_slack)·R = 0.469 (icada) and 0.478 (Exudyn) N·m of the 0.5 N·m
load (a three-sample mean of spans that still ring axially). Both speed ratios lie below the elastic
creep ratio of their belt law — icada 0.99051 vs 0.99545, Exudyn 0.99173 vs 0.99530 — by the slip of
the regularised friction, of order traction/c_t: (M/R)/(πRw)/c_t = 6.4e-3 m/s per pulley against a
belt speed of 2.5 m/s (0.26 % per pulley). The two codes' ratios differ by 1.2e-3; their belt laws
(Green strain vs stretch) move the creep ratio by only 1.5e-4, the rest is the friction transition:
icada's tanh law gives up to 24 % less traction than Exudyn's linear-then-Coulomb law at slips near
μp/c_t ≈ 1e-2 m/s, hence more slip. Both converge slowly towards their reference (the error sits at
the ramp's end, t = 0.2 s, where the driven pulley's ≈ 50 Hz torsional mode on the belt spans is
excited); icada reaches 6.4e-4 at n = 32, h = 5e-4, Exudyn 9.8e-4 at n = 48, h = 5e-4 (1.1e-3 at n =
32). Exudyn runs with `discontinuous.ignoreMaxIterations = False`: its default accepts steps whose
stick/slip states did not settle, which at h = 2 ms made ω2 oscillate by ±50 % and even reverse.

Belt profile *before* the multibody work (pyinstrument, icada n = 16, h = 1e-3: 405 steps, 2576
residuals, 2029 Newton
iterations = 2029 tangent assemblies and dense LU solves; 51.9 s wall, 19.2 s CPU on the loaded
machine): 85 % in the tangent — `MultibodySystem._contact_tangent` 51 % (of which
`BeltContact.evaluate` with its Jacobian 16 % and scipy.sparse plumbing — `_scatter`, `_embed`,
COO→CSR, sparse products and sums — the rest), `AncfModel.tangent` 11 % (the Kelvin–Voigt damping
tangent costs 2.5× the elastic one), rotor tangents and their embedding 11 %, the final block sums 6
%; residuals 13 %. About 60 % of icada's time builds small sparse matrices for a 65-unknown system
that Newton then solves dense. Exudyn (solver statistics, same setting): 433 steps (it halves where
the discontinuous iteration does not settle), 672 discontinuous iterations, 4872 Newton iterations
but only 571 Jacobians (modified Newton); 3.3 s wall in C++.

**What closed part of it.** Done after that profile (`python benchmarks/scenes/bench_multibody.py`,
CPU time, same results to round-off): the multibody tangent is written in place into a dense
array below `DENSE_NEWTON_LIMIT` and onto one fixed CSR pattern above it (no COO→CSR blocks or
sparse sums per call), which took the n = 16, h = 1e-3 belt from 10.6 to 4.8–5.4 s CPU with full
Newton (the rows of 2026-12-14); and `newton = "modified"` now keeps the matrix while its observed
contraction rate predicts convergence within the remaining iterations (Exudyn's idea: 571
Jacobians for 4872 iterations), 1090 instead of 2029 factorisations and 3.8 s CPU at the same
error 6.26e-3 — the default of icada's drive scenes (the peer rows run full Newton). Since then
the cable forces and tangents, the contact pairs (solver/contact/_belt_jit.py) and the Newton
step's vector work are compiled (docs/compiled-core.md).

**Belt drive before the compiled contact assembly (run of 2026-12-20 02:19 UTC, CPU time).**
Two runs of `run_peers.py --clock cpu --problems belt,flexchain --repeats 2` (01:41–01:56 and
01:57–02:19 UTC, 1-min load average 3.6–8.0 on 2 CPUs from other jobs, the second run then in the
tables; one icada run per rung). Same errors as on
2026-12-14 to three digits. icada: 3.9 / 4.1 / 4.2 / 5.1 / 8.4 s CPU on the five rungs (first run
5.1 / 3.6 / 3.9 / 4.2 / 8.4 s), against 4.3 / 4.4 / 5.5 / 6.0 / 9.7 s wall on the quiet machine of
2026-12-14: mostly 5–25 % less (the first run's 5.1 s at n = 16, h = 2e-3 is an outlier). At equal
error icada is 10× Exudyn at 1e-2 (first run 6.4×) and 1.6× at 1e-3 (2.0×), against 17× and 3.5×
then — but most of that change is the load, not icada: Exudyn's CPU times under this load are
1.5–2.3× its quiet wall times (0.38–0.59 s against 0.26 s at n = 16, h = 2e-3; 4.2–5.2 against 2.8
s at n = 48, h = 5e-4), so these ratios flatter icada; a run on a quiet machine is still to do.
Where icada's time goes (n = 16, h = 1e-3: 406 steps, 2029 Newton iterations, each a fresh tangent
and a dense LU of 65 unknowns, 2568 residuals; 2.9–4.7 s CPU = 1.4–2.3 ms per iteration, Exudyn
0.55 s for the whole run; `OPENBLAS_NUM_THREADS=1 python benchmarks/peers/profile_belt.py`):
compiled numba calls 15 %, LAPACK getrf + getrs 4 %, the interpreted rest 81 % (the timers of
benchmarks/kernels/bench_step_split.py around `icada_belt`). By function (`--cprofile`, process
CPU, which inflates small Python calls; before the reuse below): the Newton matrix 65 % — the
contact's part 39 % (`BeltContact.evaluate` with the Jacobian: pair kernels, force sums, the numpy
scatter of the active pairs' blocks in `_assemble_jacobian` 17 %, then the dense block adds), the
belt's cable tangent 6 % (its fused damped kernel 1.4 %), `items.add_block` 10 % and `np.ix_` index
building 7 % (both partly inside the contact's share), `MultibodySystem.expand` with the driver
states 7 % —, the residuals 33 % (contact forces 16 %, cable forces 4 %), the LU itself 1.3 %. So
what is left is numpy and Python glue around arrays of a few dozen numbers: dozens of calls of a
few µs each per iteration in the contact and the multibody tangent. The tangent now reuses the
residual's contact pair forces at the same state (BeltContact keeps the last call's inputs; results
equal to the last bit): the two contact evaluations of an iteration went from 655–893 to 494–838 µs
on belt_drive_cable and from 985–1213 to 895–1061 µs on belt_drive_planar (three runs, median CPU,
load 4–5; `profile_belt.py --contact-pair REV`), i.e. about 0.1 ms of the 1.4–2.3 ms of an
iteration; on whole belt runs (n = 16, h = 1e-3, 6 alternated runs each) 3.43–4.18 s before,
3.14–4.81 s after: below the noise of this load. What would close more: the contact's force sums
and Jacobian scatter (`_assemble`, `_assemble_jacobian`) and the multibody dense tangent's block
adds as one compiled pass writing into the dense matrix (done for the contact, next paragraph), and
modified Newton for the peer rows (the drive scenes' default).

**Belt drive with the compiled contact assembly (runs of 2026-12-20 04:19–04:47 UTC, CPU time; the
tables).** The contact's force sums and its Jacobian scatter are one compiled call each
(`belt_forces`, `belt_jacobian` in solver/contact/_belt_jit.py): per active element Σ_p S_pᵀ
(Σ_wheels F_p) S_p straight into the data of the active elements' cached CSR pattern, with the
wheel rows, columns and centre terms in the same pass, summed in the order of the numpy code they
replace (forces equal to the last bit, the Jacobian to round-off: BLAS summed its blocks before). A
CSR block goes into the dense Newton matrix by one compiled loop (`solver.fastsparse.add_csr`
behind `items.add_block`), the rotor rows and the bodies' blocks without `np.ix_`. Four alternated
runs of `OPENBLAS_NUM_THREADS=1 python benchmarks/peers/run_peers.py --clock cpu --problems belt
--repeats 2`, the commit before (4093ef5) and after (runs 1–2: the contact assembly alone, 6698ab9;
runs 3–4: 4f7f508, the last one in the tables), 1-min load average 5.3–8.1 on 2 CPUs from other
jobs. Errors equal on every rung to three digits (at n = 16, h = 1e-3 the run takes 2019 instead of
2029 Newton iterations: the tangent differs at round-off). icada before → after: 3.1–4.4 → 1.5–2.1
s at n = 16 (h = 2e-3 and 1e-3), 5.9–9.4 → 3.4–5.3 s at n = 32, h = 5e-4, the reference (n = 48, h
= 2.5e-4) 12.5–17.9 → 8.2–9.9 s; Exudyn unchanged (0.35–0.42 s at n = 16, h = 2e-3; 3.7–4.8 s at n
= 48, h = 5e-4). At equal error, the four pairs of runs: 8.5 / 8.6 / 9.9 / 7.8× → 4.9 / 5.0 / 4.4 /
4.6× Exudyn at 1e-2, 1.7 / 1.4 / 2.3 / 1.9× → 1.2 / 1.1 / 0.87 / 0.83× at 1e-3. Per Newton
iteration (n = 16, h = 1e-3; `OPENBLAS_NUM_THREADS=1 python benchmarks/peers/profile_belt.py`,
alternated): 1570 / 1866 / 2098 µs before, 1013 / 1242 / 1073 / 957 µs after; compiled numba calls
13–17 % → 24–32 % of it, LAPACK 3–4 % → 5–6 %, the interpreted rest 79–83 % → 62–71 %. The two
contact evaluations of an iteration (`profile_belt.py --contact-pair 4093ef5`, load 8): 859 → 265
µs on belt_drive_cable, 1137 → 388 µs on belt_drive_planar. By function now (`--cprofile`, shares
of the Newton loop): the tangent 44 % (the contact 22 %, the cable tangent 11 %), the residuals 49
% (the contact 21 %, the cable forces 7 %), `MultibodySystem.driver_states` 12 % (7109
calls, 35550 driver evaluations; `expand` 11 %, partly the same time), the LU 2 %. Inside the
contact, the compiled calls are now the smaller part: each evaluation still pays ≈25 µs of Python
around them (the state key, the
point gather, the wheel state, the dispatch of calls with a dozen array arguments). 0.5× Exudyn
at 1e-2 (0.2 s, 0.1 ms per iteration) needs the system's residual and tangent as one compiled call
per Newton iteration (the multibody expansion and driver states included) and modified Newton for
the peer rows.

**Flexible eight-link chain** (thesis §2.6.1 with E = 2e8 Pa, 1 s; the same two runs of 2026-12-20,
median of 2, CPU time, load 3.6–8.0, one BLAS thread). Each code against its own run at 8 elements
per link and h = 1.25e-4 s (icada: the eight_link_chain scene as a collinear polyline of the eight
links with pin corners, so only the links are pinned, as in `exudyn_cases.chain(per_link=k)`). At
equal error icada cable2d is 1.7× Exudyn at 1e-3 (1/link, h = 2e-3: 0.20 vs 0.12 s; first run
0.99×) and 1.3× at 1e-4 (4/link, h = 2.5e-4: 3.1 vs 2.4 s; first run 1.4×), against 2.4× and 2.5×
on 2026-12-14; as for the belt, Exudyn's CPU times under load are 1.4–2.3× its quiet wall times of
then (0.12–0.20 against 0.086 s, 2.4–2.5 against 1.3 s) while icada cable2d's are about its quiet
wall times (0.20 against 0.21 s, 3.1–3.6 against 3.3 s), so the ratios flatter icada. icada's scene
element beam2d is 2.9× at 1e-3 (first run 2.5×; before 4×) and no longer reaches 1e-4 (it did at
8/link, 14.8 s): its rows changed — after the run of 2026-12-14 the Poisson-locking remedy became
the default of continuum beams with ν ≠ 0 (c2036eb), the most likely cause — its converged answer
moved (below) and its own reference is converged in the step only to 1.7e-4 (8/link, h = 2.5e-4
against 1.25e-4; 2.7e-5 icada cable2d, 2.9e-5 Exudyn, as before). The ladders are not monotonic:
the tip error at t = 1 s mixes the mesh error with unresolved link bending (~110 Hz) and axial
(~670 Hz) ringing that the pins excite, and they cancel at some rungs (icada cable2d and Exudyn
show the *same* pattern, e.g. 2.9e-4 at 1/link h = 2e-3 and 1.2e-3 at h = 1e-3, so it is the
physics, not one code). At a fixed mesh the step ladder converges (1/link levels off at the mesh
error 7e-4, 2/link at 1.6e-4; 4/link reaches 2e-5 at h = 2.5e-4). beam2d now converges in the mesh
at moderate steps (4/link: 2.9e-4 at h = 1e-3, 1.8e-4 at 5e-4) but not in the step at 2/link
(1.5–1.8e-3 at h ≤ 1e-3).

Converged answers against each other: icada cable2d and Exudyn references differ by 2.1e-5 m (max
tip distance; 2.7e-6 m at t ≤ 0.75 s, the rest at t = 1 s). At *identical* discretisations the
difference is the same, 2.1–3.1e-5 m at 1, 2, 4 and 8 elements per link, so it is the difference of
the two cable laws (Green axial strain and icada's curvature vs Exudyn's), not discretisation
error: with the chain's tension of order its weight, 7 N on EA = 2e4 N, the axial strain is ~4e-4
and the laws' O(ε) relative difference in stiffness, amplified by the swinging chain, gives a few
1e-5 m at the tip. beam2d's converged answer is 3.5e-4 m from cable2d's (5.5e-4 m on 2026-12-14,
before the Poisson remedy): rotary inertia of the 1 cm section (which the rigid-chain comparison of
the stiff chain already shows at 1e-4 scale), shear and the continuum law with ν = 0.3 — a model
difference, 17× the law difference.

Why icada was slower here on 2026-12-14 (pyinstrument of `_icada_flexchain(1e-3, 4, ...)`,
unloaded, before the compiled kernels, the dense Newton path and the compiled Newton step):
beam2d, 2.9 s: 71 % in building and factorising the Newton matrix — sparse plumbing of the
effective matrix (csr sums and scalar products of M, C, K, CSC conversion) 33 %, `splu` 19 %, the
continuum tangent 18 % — and residuals 22 %; cable2d, 1.24 s: the dense LU of the 160-unknown
system 44 % (full Newton: a fresh factorisation at every iteration), cable forces and tangents
23 %, prescribed-base bookkeeping 5 %. The matrix is now summed in place (dense below
`DENSE_NEWTON_LIMIT` = 200 unknowns, on one fixed CSC pattern above) and the element kernels are
compiled; not profiled again here (the stiff chain's split, above, is the same kind of
system). Exudyn does modified Newton in C++ and keeps its Jacobian over several iterations and
steps; the `newton = "modified"` option of the drive scenes offered by the verification scenes
too (icada/scenes) would be the next step. Without the single BLAS thread, icada's dense solves
ran 8–17× slower and erratically on the loaded box (9–20 s instead of 1.2 s per run): a spinning
second OpenBLAS thread competing with other jobs; run_peers.py pins one thread for every
problem."""


def equal_error(rows: list[dict]) -> list[dict]:
    """Per problem, icada variant and error level: the cheapest run of that icada variant and of
    Exudyn reaching the level, and the time ratio."""
    out = []
    for prob in dict.fromkeys(r["problem"] for r in rows):
        mine = [r for r in rows if r["problem"] == prob and np.isfinite(r["error"])]
        variants = [c for c in dict.fromkeys(r["code"] for r in mine) if c.startswith("icada")]
        for var in variants:
            for lv in LEVELS:
                best = {}
                for code in (var, "exudyn"):
                    ok = [r for r in mine if r["code"] == code and r["error"] <= lv]
                    best[code] = min(ok, key=lambda r: r["time"]) if ok else None
                if best[var] and best["exudyn"]:
                    out.append(
                        {
                            "problem": prob if var == "icada" else f"{prob}, {var}",
                            "level": lv,
                            "icada": best[var],
                            "exudyn": best["exudyn"],
                            "ratio": best[var]["time"] / best["exudyn"]["time"],
                        }
                    )
    return out


def to_markdown(doc: dict) -> str:
    """The peers section of docs/benchmarks.md."""
    runs = doc.get("runs") or [_legacy_run(doc)]
    when = "; ".join(
        f"{', '.join(r.get('problems') or PROBLEMS)}: {r.get('date_utc', '?')} UTC, median of "
        f"{r.get('repeats', '?')} repeats"
        + (
            f" ({r['belt_repeats']} for icada's belt drive)"
            if "belt" in (r.get("problems") or ())
            else ""
        )
        + f", 1-min load average {r.get('load_avg_1min', '?')}"
        + (", CPU time" if r.get("clock") == "cpu" else "")
        for r in runs
    )
    lines = [
        "## Peers: icada vs Exudyn at equal error",
        "",
        f"Exudyn {doc.get('exudyn_version', '?')}, `python benchmarks/peers/run_peers.py` "
        f"({when}; {doc.get('cpus', '?')} CPUs). "
        "Each code against the exact solution of its own cable law (elastica), its own "
        "finest run (pendulum; belt drive: n = 48, h = 2.5e-4 s, error = max |Δω2|/ω1 at "
        "t = 0.1, 0.15, …, 0.4 s) or the rigid chain in minimal coordinates with the rotary "
        "inertia its elements carry (stiff chain, E = 2e11 Pa, 1 s, max tip distance at "
        "t = 0.25, 0.5, 0.75, 1 s; flexible chain, E = 2e8 Pa: the same measure against the "
        "code's own finest run, 8 elements per link, h = 1.25e-4 s; setting k/link = elements "
        "per link); wall time (or, where the run says so, process CPU time) of the solve only, "
        "model building excluded. "
        "The chain is run with icada's scene element (beam2d, shear-deformable) and, like for "
        "like with Exudyn's ANCFCable2D + revolute joints, with icada cable2d + pins. The belt "
        "drive (benchmarks/peers/belt_drive.py) is cable2d / ANCFCable2D in both codes "
        "(n elements; per element 4 contact Gauss points in icada, 4 contact segments per "
        "pulley in Exudyn).",
        "",
        "| problem | error ≤ | icada (setting, s) | Exudyn (setting, s) | icada / Exudyn |",
        "|---|---:|---|---|---:|",
    ]
    for e in doc["equal_error"]:
        i, x = e["icada"], e["exudyn"]
        lines.append(
            f"| {e['problem']} | {e['level']:g} | {i['setting']}, {i['time']:.3g} | "
            f"{x['setting']}, {x['time']:.3g} | {e['ratio']:.2g} |"
        )
    lines += [
        "",
        "All runs:",
        "",
        "| problem | code | setting | error | time [s] |",
        "|---|---|---|---:|---:|",
    ]
    for r in doc["rows"]:
        lines.append(
            f"| {r['problem']} | {r['code']} | {r['setting']} | {r['error']:.2e} | "
            f"{r['time']:.3g} |"
        )
    if doc.get("belt_physics"):
        lines += [
            "",
            "Belt drive, steady transmission (mean over t = 0.3–0.4 s of each code's reference "
            "run; ω1 = 50 rad/s, M = 0.5 N·m, pretension ≈ 40 N): speed ratio against the "
            "elastic creep ratio (1 + ε_slack)/(1 + ε_tight) of the code's belt law, span "
            "tensions against the capstan limit e^{μπ}, (T_tight − T_slack)·R against M:",
            "",
            "| code | ω2/ω1 | creep ratio | T_tight [N] | T_slack [N] | T_tight/T_slack | "
            "e^{μπ} | (T_t − T_s)·R [N·m] | time [s] |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for c in doc["belt_physics"]:
            lines.append(
                f"| {c['code']} | {c['ratio']:.5f} | {c['creep']:.5f} | {c['tight']:.2f} | "
                f"{c['slack']:.2f} | {c['capstan']:.3f} | {c['capstan_limit']:.3f} | "
                f"{c['torque']:.3f} | {c['time']:.3g} |"
            )
    if doc.get("notes"):
        lines += ["", doc["notes"]]
    return "\n".join(lines) + "\n"


def splice_section(path: Path, md: str) -> None:
    """Replace the ``## Peers`` section of ``path`` (up to the next ``## `` heading) by ``md``, so
    the rest of the generated document (benchmarks/run_all.py) is left as it is."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    start = next(i for i, x in enumerate(lines) if x.startswith("## Peers"))
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    path.write_text("".join(lines[:start]) + md + "\n" + "".join(lines[end:]), encoding="utf-8")


PROBLEMS = {
    "elastica": "cantilever elastica",
    "pendulum": "flexible pendulum",
    "chain": "eight-link chain (stiff)",
    "belt": "belt drive (two pulleys, friction)",
    "flexchain": "eight-link chain (flexible)",
}


def run_problems(names, repeats: int, belt_repeats: int) -> tuple[list[dict], list[dict]]:
    """Rows of the named problems (keys of :data:`PROBLEMS`) and the belt physics checks."""
    rows, checks = [], []
    for name in names:
        if name == "belt":
            r, checks = belt_rows(repeats, belt_repeats)
        else:
            r = {
                "elastica": elastica_rows,
                "pendulum": pendulum_rows,
                "chain": chain_rows,
                "flexchain": flexchain_rows,
            }[name](repeats)
        rows += r
    return rows, checks


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=str(HERE / "results.json"))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--belt-repeats",
        type=int,
        default=1,
        help="timed runs per belt-drive setting (icada runs take 5-60 s)",
    )
    ap.add_argument("--doc", help="also replace the Peers section of this markdown file")
    ap.add_argument("--from-json", help="skip the runs; render this results file")
    ap.add_argument(
        "--clock",
        choices=("wall", "cpu"),
        default="wall",
        help="time of a solve: wall seconds, or process CPU seconds (both codes; for a machine "
        "shared with other jobs, where a descheduled run's wall time measures the load)",
    )
    ap.add_argument(
        "--problems",
        default=",".join(PROBLEMS),
        help="comma-separated subset of " + ",".join(PROBLEMS) + "; the other "
        "problems' rows are kept from --json (their run date is kept per problem)",
    )
    args = ap.parse_args(argv)
    os.environ["ICADA_BENCH_CLOCK"] = args.clock  # read by harness.solve_seconds
    if args.from_json:
        doc = json.loads(Path(args.from_json).read_text())
    else:
        import exudyn

        names = [p.strip() for p in args.problems.split(",") if p.strip()]
        bad = sorted(set(names) - set(PROBLEMS))
        if bad:
            ap.error(f"--problems: unknown {bad[0]!r}; expected some of {sorted(PROBLEMS)}")
        old = json.loads(Path(args.json).read_text()) if Path(args.json).exists() else {}
        load_before = load_average()
        rows, checks = run_problems(names, args.repeats, args.belt_repeats)
        run = {
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
            "repeats": args.repeats,
            "belt_repeats": args.belt_repeats,
            # 1-min load average before and after: timings are comparable only on a quiet box
            "load_avg_1min": [round(load_before, 2), round(load_average(), 2)],
            "problems": names,
            "clock": args.clock,
        }
        kept_names = [PROBLEMS[k] for k in PROBLEMS if k not in names]
        kept = [r for r in old.get("rows", []) if r["problem"] in kept_names]
        runs = _current_runs([*old.get("runs", [_legacy_run(old)] if old else []), run])
        doc = {
            "exudyn_version": exudyn.__version__,
            "cpus": os.cpu_count(),
            **run,
            "runs": runs,
            "rows": [r for k in PROBLEMS for r in kept + rows if r["problem"] == PROBLEMS[k]],
            "belt_physics": checks if "belt" in names else old.get("belt_physics", []),
        }
    doc["notes"] = NOTES
    doc["equal_error"] = equal_error(doc["rows"])
    Path(args.json).write_text(json.dumps(doc, indent=1))
    md = to_markdown(doc)
    if args.doc:
        splice_section(Path(args.doc), md)
    print(md)
    return 0


def _current_runs(runs: list[dict]) -> list[dict]:
    """The run records, oldest first, each naming only the problems whose rows it still holds (a
    problem re-run later belongs to the later record); records left with none are dropped."""
    out, later = [], set()
    for r in reversed(runs):
        own = [p for p in r.get("problems") or PROBLEMS if p not in later]
        later |= set(own)
        if own:
            out.append({**r, "problems": own})
    return out[::-1]


def _legacy_run(old: dict) -> dict:
    """The run record of a results file written before ``runs`` existed (all three problems)."""
    keys = ("date_utc", "repeats", "load_avg_1min")
    return {**{k: old.get(k) for k in keys}, "problems": ["elastica", "pendulum", "chain"]}


if __name__ == "__main__":
    raise SystemExit(main())
