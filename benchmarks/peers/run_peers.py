"""icada and Exudyn side by side at equal error: static cantilever elastica, the flexible
pendulum and the stiff eight-link chain, one after the other in this process. Usage::

    pip install exudyn            # only for this benchmark
    python benchmarks/peers/run_peers.py [--json benchmarks/peers/results.json] [--repeats 3]
                                         [--doc docs/benchmarks.md] [--from-json results.json]

``--doc`` replaces only the Peers section of the document; ``--from-json`` re-renders stored runs.

Accuracy measure (the same for both codes): the relative norm of the tip error, each code against
the exact solution of *its own* constitutive law (the two cable laws differ by O(axial strain)):
for the elastica the extensible elastica of :func:`icada.bench.elastica` (``cable_eb`` /
``exudyn`` law), for the pendulum the code's own finest run (16 elements, h = 1.25e-4 s), for the
stiff chain the rigid chain in minimal coordinates (tests/references/rigid_chain.py). The
ratio column is icada's wall time over Exudyn's for the cheapest run of each reaching the level.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
LEVELS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)

E, B, H, L = 2.07e11, 0.1, 0.1, 2.0
EA, EI = E * B * H, E * B * H**3 / 12
P_TIP = 5 * EI / L**2  # the cantilever_elastica scene: PL²/EI = 5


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
    t0 = time.perf_counter()
    res = run(b)
    wall = time.perf_counter() - t0
    if not res.success:
        return np.full(2, np.nan), wall
    return res.probes[probe][-1], wall


def elastica_rows(repeats: int) -> list[dict]:
    import exudyn_cases as ex

    from icada.bench import elastica

    refs = {
        "icada": elastica(L, EA, EI, [0, -P_TIP], law="cable_eb"),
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
            rows.append(
                {
                    "problem": "cantilever elastica",
                    "code": code,
                    "setting": f"n={n}",
                    "error": err,
                    "time": wall,
                }
            )
            print(f"elastica {code:6s} n={n:<3d} err {err:.2e}  {wall:.4f} s", flush=True)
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
            rows.append(
                {
                    "problem": "flexible pendulum",
                    "code": code,
                    "setting": f"n={n} h={h:g}",
                    "error": err,
                    "time": wall,
                }
            )
            print(f"pendulum {code:6s} n={n} h={h:g} err {err:.2e}  {wall:.4f} s", flush=True)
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
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    over = {"output.t_end": float(CHAIN_T[-1]), "integrator.step": step}
    if element == "cable2d":
        over |= {"element.type": "cable2d", "force.model": "cable_eb"}
    b = build(load_scene(ROOT / "samples/verification/eight_link_chain_stiff.toml", over))
    t0 = time.perf_counter()
    res = run(b)
    wall = time.perf_counter() - t0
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
            rows.append(
                {
                    "problem": "eight-link chain (stiff)",
                    "code": code,
                    "setting": f"h={h:g}",
                    "error": err,
                    "time": wall,
                }
            )
            print(f"chain {code:13s} h={h:g} err {err:.2e}  {wall:.4f} s", flush=True)
    return rows


L_PEND = 1.0

#: Belt drive ladder (elements, step [s]) and each code's reference run.
BELT_LADDER = ((16, 2e-3), (16, 1e-3), (24, 1e-3), (32, 1e-3), (32, 5e-4))
BELT_FINE = (48, 2.5e-4)


def belt_rows(repeats: int) -> tuple[list[dict], list[dict]]:
    """Two-pulley belt drive (benchmarks/peers/belt_drive.py): error = max over the sample times
    t = 0.1 … 0.4 s of |ω2 − ω2_ref| / ω1, ω2_ref the code's own finest run (:data:`BELT_FINE`).

    Runs take 1–60 s, so there is no warm-up run and ``repeats`` applies as given. Returns the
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
    for n, h in BELT_LADDER:
        for code, (fn, _) in codes.items():
            vals = [fn(n, h) for _ in range(repeats)]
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


#: Why icada is slower and what would close the gap (cProfile, commands in the text; re-measured
#: 2026-12-14 after the 3–8x solver speed-up, on an idle 2-CPU machine).
NOTES = """**Where icada is slower, and why.** Since the solver speed-up the gap is 1.3–15× on the
elastica (it closes with model size: 15× at 4 elements, 3.2× at 16, 1.3× at 32), 23–43× on the
coarse pendulum rungs, and ~1.7–2.7× on the stiff eight-link chain; icada is *faster* on the fine
pendulum rungs (Exudyn's 8-element pendulum costs 0.2 s, 100× its 4-element one; cause not
investigated) and it is the only code that reaches 1e-4 on the chain: Exudyn's error stalls at
1.4e-4 (h = 1e-3) and grows to 5.6e-4 at h = 5e-4 while its run time jumps to 6 s — its Newton
cannot reach the relative tolerance 1e-8 there (1e-10, used for the other peers, stalls already
at h = 4e-3 on this EA = 2e7 N system: Newton iterates at the round-off floor).

Profile (`python -m cProfile` of `run()` on eight_link_chain_stiff with element cable2d, 1 s,
h = 1e-3, 0.91 s without the profiler): 1000 steps, 3470 residuals (3.5 Newton iterations per
step), 2470 tangent assemblies *and* sparse LU factorisations (full Newton refactorises at every
iteration), 6143 planar cable force calls at ~55 µs (`solver/forces/cable_eb.py` `_planar`,
0.34 s), 0.42 s in tangents, and 0.3 s in `solver/model.py` `prescribed_state`, which evaluates
the scene's Python time functions 40 494 times (12 per residual) for one prescribed base
coordinate. The pendulum profile is the same picture at smaller size: per-call numpy and
scipy.sparse overhead on arrays of a few dozen numbers, not arithmetic. Exudyn does the same
generalized-α Newton in C++ (0.3–1.3 ms per chain step including its own Python offset user
function for the base excitation).

**What would close it:** (1) modified Newton by default for genalpha/HHT/statics (the option
exists): keep one factorisation per step or across steps — removes ~2 of 2.5 tangent+LU per step;
(2) evaluate each prescribed coordinate's time function once per residual (cache by t) instead
of 12 times; (3) a dense LAPACK path below ~300 DOF instead of scipy.sparse (the chain has 48–80
DOF); (4) a compiled (numba) kernel for the cable_eb and beam2d forces and tangents, which removes
the ~55 µs per-call numpy overhead. (1)+(2) alone would remove roughly half of the chain's wall
time by the profile above.

**Not done: the two-pulley belt drive with friction contact** (Exudyn
`ObjectContactFrictionCircleCable2D`, samples/drives/belt_drive_planar.toml) — no Exudyn model yet.
The flexible chain (E = 2e8 Pa) is not compared either; the setup is `exudyn_cases.chain(E=2e8)`
against a fine run of each code."""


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
            f" ({r['belt_repeats']} for the belt drive)"
            if "belt" in (r.get("problems") or ())
            else ""
        )
        + f", 1-min load average {r.get('load_avg_1min', '?')}"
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
        "t = 0.25, 0.5, 0.75, 1 s); wall time of the solve only, model building excluded. "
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
}


def run_problems(names, repeats: int, belt_repeats: int) -> tuple[list[dict], list[dict]]:
    """Rows of the named problems (keys of :data:`PROBLEMS`) and the belt physics checks."""
    rows, checks = [], []
    for name in names:
        if name == "belt":
            r, checks = belt_rows(belt_repeats)
        else:
            r = {"elastica": elastica_rows, "pendulum": pendulum_rows, "chain": chain_rows}[name](
                repeats
            )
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
        "--problems",
        default=",".join(PROBLEMS),
        help="comma-separated subset of " + ",".join(PROBLEMS) + "; the other "
        "problems' rows are kept from --json (their run date is kept per problem)",
    )
    args = ap.parse_args(argv)
    if args.from_json:
        doc = json.loads(Path(args.from_json).read_text())
    else:
        import exudyn

        names = [p.strip() for p in args.problems.split(",") if p.strip()]
        bad = sorted(set(names) - set(PROBLEMS))
        if bad:
            ap.error(f"--problems: unknown {bad[0]!r}; expected some of {sorted(PROBLEMS)}")
        old = json.loads(Path(args.json).read_text()) if Path(args.json).exists() else {}
        load_before = os.getloadavg()
        rows, checks = run_problems(names, args.repeats, args.belt_repeats)
        run = {
            "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
            "repeats": args.repeats,
            "belt_repeats": args.belt_repeats,
            # 1-min load average before and after: timings are comparable only on a quiet box
            "load_avg_1min": [round(load_before[0], 2), round(os.getloadavg()[0], 2)],
            "problems": names,
        }
        kept_names = [PROBLEMS[k] for k in PROBLEMS if k not in names]
        kept = [r for r in old.get("rows", []) if r["problem"] in kept_names]
        runs = [
            r
            for r in old.get("runs", [_legacy_run(old)] if old else [])
            if set(r.get("problems", PROBLEMS)) - set(names)
        ]
        doc = {
            "exudyn_version": exudyn.__version__,
            "cpus": os.cpu_count(),
            **run,
            "runs": runs + [run],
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


def _legacy_run(old: dict) -> dict:
    """The run record of a results file written before ``runs`` existed (all three problems)."""
    keys = ("date_utc", "repeats", "load_avg_1min")
    return {**{k: old.get(k) for k in keys}, "problems": ["elastica", "pendulum", "chain"]}


if __name__ == "__main__":
    raise SystemExit(main())
