"""Work-precision of the verification scenes: error against the independent references vs wall time.

For each case and each integrator, a ladder of steps / tolerances is run through the scene API
(``load_scene(path, overrides)``, the same path as ``icada simulate``) and the table reports the
error, wall time, steps and force evaluations.

* ``chain``: eight_link_chain_stiff.toml over 2 s against the rigid 8-bar chain (minimal
  coordinates, DOP853 at rtol 1e-11); error = link-8 tip distance at 0.5, 1.0, 1.5, 2.0 s.
* ``pendulum``: flexible_pendulum.toml over 1 s; error = tip distance to a DOP853 rtol 1e-11 run of
  the same model (self reference) and, for information, to ancf-reference §4.6 (16 elements);
  energy drift = max |E − E0| / max kinetic energy.
* ``statics``: cantilever_elastica.toml vs the extensible elastica and rollup.toml vs the roll-up
  circle for N = 4..64 elements.

Usage::

    python benchmarks/scenes/bench_verification.py [--cases chain,pendulum,statics] [--quick]
        [--json PATH]

``--quick`` shortens the dynamic runs (chain 0.5 s, pendulum 0.2 s) and the ladders.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, parser, timed, write_json  # noqa: E402
from icada.scenes import load_scene  # noqa: E402
from icada.scenes.builder import build, run  # noqa: E402
from tests.references import (  # noqa: E402
    RigidChain,
    extensible_elastica,
    rollup_circle,
)

SCENES = ROOT / "samples" / "verification"
PENDULUM_TABLE = {
    0.2: (1.17903, -0.19614),
    0.4: (0.84332, -0.78283),
    0.6: (-0.36484, -1.20281),
    0.8: (-0.91560, -0.77462),
    1.0: (-1.16146, -0.11259),
}


def _integrator(method: str, **keys) -> dict:
    """Overrides that replace the whole [integrator] table."""
    return {"integrator": {"method": method, **keys}}


def _go(name: str, overrides: dict):
    """Run a scene with overrides (a dotted-key dict; key "integrator" replaces the table)."""
    over = dict(overrides)
    table = over.pop("integrator", None)
    scene = load_scene(SCENES / f"{name}.toml", over)
    if table is not None:
        from icada.scenes import parse_scene

        raw = dict(scene.raw)
        raw["integrator"] = table
        scene = parse_scene(raw, scene.path)
    b = build(scene)
    t = timed(lambda: run(b))
    return b, t.value, t.wall


def _near(r, t):
    return int(np.argmin(np.abs(r.t - t)))


def chain_case(quick: bool) -> list[dict]:
    t_end = 0.5 if quick else 2.0
    ts = np.array([t for t in (0.5, 1.0, 1.5, 2.0) if t <= t_end + 1e-9])
    l, w = 0.125, 0.1 * math.pi
    ref = RigidChain(
        8,
        l,
        7200 * 1e-4 * l,
        0.01,
        9.81,
        base_acc=lambda t: 0.01 * w * w * math.sin(w * t),
        base_pos=lambda t: -0.01 * math.sin(w * t),
    )
    th, _ = ref.solve(ts)
    tip = ref.points(ts, th, 1.0)
    steps = (4e-3, 2e-3) if quick else (4e-3, 2e-3, 1e-3, 5e-4)
    rows = []
    for label, table in (
        ("hht α=-0.2", lambda h: _integrator("hht", alpha=-0.2, step=h)),
        ("genalpha ρ∞=0.8", lambda h: _integrator("genalpha", rho_inf=0.8, step=h)),
    ):
        for h in steps:
            b, r, wall = _go("eight_link_chain_stiff", {"output.t_end": t_end, **table(h)})
            errs = [
                float(np.linalg.norm(r.probes["link8_tip"][_near(r, t)] - tip[k]))
                if r.success
                else float("nan")
                for k, t in enumerate(ts)
            ]
            rows.append(
                {
                    "case": "chain",
                    "method": label,
                    "setting": f"h={h:g}",
                    "wall_s": wall,
                    "steps": r.counters["steps"],
                    "nfev": r.counters["nfev"],
                    "error_m": dict(zip((f"t={t:g}" for t in ts), errs, strict=True)),
                    "ok": bool(r.success),
                }
            )
            print(_fmt(rows[-1]), flush=True)
    return rows


def pendulum_case(quick: bool) -> list[dict]:
    t_end = 0.2 if quick else 1.0
    over = {"output.t_end": t_end, "output.dt": 0.01}
    _, ref, _ = _go("flexible_pendulum", {**over, **_integrator("DOP853", rtol=1e-11, atol=1e-13)})
    ladders = [
        ("hht α=0", lambda h: _integrator("hht", alpha=0.0, step=h), (2e-3, 1e-3, 5e-4)),
        (
            "genalpha ρ∞=0.8",
            lambda h: _integrator("genalpha", rho_inf=0.8, step=h),
            (2e-3, 1e-3, 5e-4),
        ),
        (
            "DOP853",
            lambda tol: _integrator("DOP853", rtol=tol, atol=tol * 1e-3),
            (1e-5, 1e-7, 1e-9),
        ),
        ("adams", lambda tol: _integrator("adams", rtol=tol, atol=tol * 1e-3), (1e-5, 1e-7)),
    ]
    rows = []
    for label, table, ladder in ladders:
        for x in ladder[:2] if quick else ladder:
            b, r, wall = _go("flexible_pendulum", {**over, **table(x)})
            k = len(r.t) - 1
            err = (
                float(np.linalg.norm(r.probes["tip"][k] - ref.probes["tip"][k]))
                if r.success
                else math.nan
            )
            E = r.probes["energy"]
            drift = (
                float(np.abs(E[:, 3] - E[0, 3]).max() / E[:, 0].max()) if r.success else math.nan
            )
            table_err = (
                float(np.linalg.norm(r.probes["tip"][k] - PENDULUM_TABLE[round(r.t[k], 1)]))
                if r.success and round(r.t[k], 1) in PENDULUM_TABLE
                else math.nan
            )
            rows.append(
                {
                    "case": "pendulum",
                    "method": label,
                    "setting": f"{x:g}",
                    "wall_s": wall,
                    "steps": r.counters["steps"],
                    "nfev": r.counters["nfev"],
                    "error_m": {"self": err, "table": table_err},
                    "energy_drift": drift,
                    "ok": bool(r.success),
                }
            )
            print(_fmt(rows[-1]), flush=True)
    return rows


def statics_case(quick: bool) -> list[dict]:
    E, L = 2.07e11, 2.0
    rows = []
    ref = extensible_elastica(L, E * 0.01, E * 0.1**4 / 12, 5 * E * 0.1**4 / 12 / L**2)
    A, I = 1e-3, 0.1 * 0.01**3 / 12
    M = 2 * math.pi * E * I / L
    circle = rollup_circle(L, E * A, E * I, M, np.array([L]))[0]
    for n in (4, 8, 16) if quick else (4, 8, 16, 32, 64):
        for name, exact, probe in (
            ("cantilever_elastica", ref.displacement, "tip"),
            ("rollup", circle, "tip"),
        ):
            b, r, wall = _go(name, {"geometry.n_elements": n})
            err = float(np.linalg.norm(r.probes[probe][-1] - exact) / L) if r.success else math.nan
            rows.append(
                {
                    "case": name,
                    "method": "static",
                    "setting": f"N={n}",
                    "wall_s": wall,
                    "steps": r.counters["steps"],
                    "nfev": r.counters["nfev"],
                    "error_m": {"tip/L": err},
                    "ok": bool(r.success),
                }
            )
            print(_fmt(rows[-1]), flush=True)
    return rows


def _fmt(row: dict) -> str:
    errs = "  ".join(f"{k} {v:9.3e}" for k, v in row["error_m"].items())
    extra = f"  drift {row['energy_drift']:8.2e}" if "energy_drift" in row else ""
    return (
        f"{row['case']:<20} {row['method']:<16} {row['setting']:<9} {row['wall_s']:8.2f} s "
        f"{row['steps']:6d} steps {row['nfev']:7d} f  {errs}{extra}"
    )


def main(argv=None) -> int:
    p = parser(__doc__, repeats=None)
    p.add_argument("--cases", default="statics,pendulum,chain")
    args = p.parse_args(argv)
    cases = {"chain": chain_case, "pendulum": pendulum_case, "statics": statics_case}
    rows = []
    print(
        f"{'case':<20} {'method':<16} {'setting':<9} {'wall':>10} {'steps':>12} "
        f"{'f-evals':>9}  errors"
    )
    for name in args.cases.split(","):
        rows += cases[name.strip()](args.quick)
    write_json(args.json, {"quick": args.quick, "rows": rows}, "verification")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
