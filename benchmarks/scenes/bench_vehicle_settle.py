"""The half vehicle's first settle under gravity, with the contact discretisation or friction
changed: how much of the gap to the static reference they explain (docs/vehicle.md §4.5).

Each variant runs ``samples/vehicle/half_vehicle.toml`` from its design configuration for
``--t-end`` seconds (default 0.36: the first drop to its peak and the trough after it) through
``load_scene`` overrides, and prints the chassis drop at the first peak and at the trough and
the damped oscillator's equilibrium ``peak² / (2 peak − trough)`` (the estimate
tests/test_vehicle_scene.py compares with tests/references/vehicle_static.py), with the CPU time
and the work:

* ``scene``: as written (4 Gauss points per link on the belts and the ground);
* ``points N``: N Gauss points per link on every belt and the ground (``--points``);
* ``frictionless``: μ = 0 on every contact.

``--rest`` measures the settled vehicle at rest instead: the scene with the sprocket locked to
the chassis (its driver at zero speed: the scene's own state before its ramp) and the
suspension's and tensioner's dampers ×4 (ζ ≈ 0.9: the scene's dampers leave ±1 mm of the
settle's oscillation at 1 s; dampers do no work at rest, so the equilibrium is the scene's), to
``--rest-end`` (default 2.0 s), averaged over its last 0.5 s: the drop, pitch, spring and
tensioner forces, the spans' tensions and the vertical forces of each contact on its wheel,
how far the pin line lies inside the sprocket's and idler's pin circles and how much length the
bottom chain's rocking takes (``vehicle_results.loop_geometry``; what the reference's loop path
models with ``_sinks`` and ``_rocking``), beside
:func:`tests.references.vehicle_static.static_equilibrium` and the reference's
:func:`~tests.references.vehicle_static.settlement` at the scene's span tensions.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_settle.py [--points 12]
        [--t-end 0.36] [--rest [--rest-end 2.0]] [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "samples" / "vehicle"))

from benchmarks.harness import ROOT, load_average, parser, print_table, timed, write_json  # noqa: E402

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle.toml"
PRESSURE = [f"wheel{i}_belt" for i in range(1, 6)] + ["idler_belt", "ground"]
SPRINGS = [f"spring{i}" for i in range(1, 6)]
DAMPING = 4.0  # × the scene's suspension and tensioner dampers for the rest run


def _settle(t_end: float, overrides: dict) -> dict:
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(SCENE, {"output.t_end": t_end, "output.dt": 0.004, **overrides}))
    timing = timed(lambda: run(b, report=None))
    res, cpu = timing.value, timing.cpu
    if not res.success:
        raise SystemExit(f"bench_vehicle_settle: the run failed: {res.message}")
    drop = res.probes["chassis"][0, 1] - res.probes["chassis"][:, 1]
    falls = np.flatnonzero(np.diff(drop) < 0)  # the first maximum: where the drop first turns
    if not falls.size:
        raise SystemExit(f"bench_vehicle_settle: no peak of the drop by t = {t_end} s")
    peak = int(falls[0])
    trough = peak + int(np.argmin(drop[peak:]))
    return {"peak_mm": 1e3 * drop[peak], "t_peak": res.t[peak], "trough_mm": 1e3 * drop[trough],
            "t_trough": res.t[trough],
            "estimate_mm": 1e3 * drop[peak] ** 2 / (2 * drop[peak] - drop[trough]),
            "cpu_s": cpu, "steps": res.counters["steps"], "newton": res.counters["n_newton"]}


def _rest_overrides(t_end: float) -> dict:
    import tomllib

    doc = tomllib.loads(SCENE.read_text(encoding="utf-8"))
    over = {"output.t_end": t_end, "output.dt": 0.01, "drivers.sprocket_drive.velocity": 0.0}
    over.update({f"forces.{f}.damping": [DAMPING * doc["forces"][f]["damping"][0]]
                 for f in [*SPRINGS, "tensioner"]})
    return over


def _wheel_loads(b, res, ks) -> dict:
    """Mean force ``(2,)`` [N] of each contact on each wheel body over the outputs ``ks``."""
    system = b.model
    view, acc = system.view, {}
    for k in ks:
        x, xd = system.expand(res.t[k], res.q[k], res.v[k])
        for item in system.contacts:
            Q = np.zeros_like(x)
            item.add_forces(view, res.t[k], x, xd, Q)
            for n, idx in view.body_index.items():
                if np.any(Q[np.asarray(idx)][:2]):
                    acc.setdefault(n, []).append(Q[np.asarray(idx)][:2])
    return {n: np.mean(f, axis=0) for n, f in acc.items()}


def _reference(s: dict) -> dict:
    """A :func:`tests.references.vehicle_static.settlement` result in :func:`rest`'s terms [mm,
    mrad, kN]; the chain's pull on sprocket and idler is what the wheels carry beyond the
    bodies' weight (the half vehicle without its 64 links)."""
    from tests.references import vehicle_static as ref

    wheels = 1e-3 * np.asarray(s["wheel_forces"])[:, 1]
    bodies = 1e-3 * (s["weight"] - ref.G * ref.N_LINKS * ref.LINK_MASS)
    return {"drop_mm": 1e3 * s["settlement"], "pitch_mrad": 1e3 * s["pitch"],
            "springs_kN": list(1e-3 * np.asarray(s["spring_forces"])),
            "wheels_kN": list(wheels), "sprocket_idler_kN": float(wheels.sum() - bodies)}


def rest(t_end: float) -> dict:
    """The scene at rest (see the module docstring) against the static reference."""
    import vehicle_results as vr

    from icada.scenes import load_scene
    from icada.scenes.builder import build, run
    from tests.references import vehicle_static as ref

    b = build(load_scene(SCENE, _rest_overrides(t_end)))
    timing = timed(lambda: run(b, report=None))
    res = timing.value
    if not res.success:
        raise SystemExit(f"bench_vehicle_settle: the rest run failed: {res.message}")
    ks = np.flatnonzero(res.t >= t_end - 0.5 - 1e-9)
    c = res.probes["chassis"]
    loads = _wheel_loads(b, res, ks)
    spans = [vr.span_tensions(b, res.t[k], res.q[k]) for k in ks]
    chain = ref._chain_pins(ref.DEFAULTS)["index"]  # the reference's bottom chain: its pins
    geo = [vr.loop_geometry(b, res.t[k], res.q[k], {"sprocket": ref.PIN_RADIUS_SPROCKET,
                                                     "idler": ref.PIN_RADIUS_IDLER}, chain)
           for k in ks]
    scene = {"drop_mm": 1e3 * (c[0, 1] - c[ks, 1].mean()),
             "swing_mm": 1e3 * np.ptp(c[ks, 1]),
             "pitch_mrad": 1e3 * (c[ks, 2].mean() - c[0, 2]),
             "springs_kN": [-1e-3 * res.probes[s][ks, 0].mean() for s in SPRINGS],
             "tensioner_kN": -1e-3 * res.probes["tensioner"][ks, 0].mean(),
             "spans_kN": {n: 1e-3 * np.mean([s[n][0] for s in spans]) for n in spans[0]},
             "wheels_kN": [1e-3 * loads[f"wheel{i}"][1] for i in range(1, 6)],
             "sprocket_idler_kN": -1e-3 * (loads["sprocket"][1] + loads["idler"][1]),
             "sinks_mm": [1e3 * np.mean([g[n][0] for g in geo]) for n in ("sprocket", "idler")],
             "rocking_mm": 1e3 * np.mean([g["rocking"] for g in geo]),
             "cpu_s": timing.cpu, "steps": res.counters["steps"]}
    eq = ref.static_equilibrium()
    s_eq = eq["settlement"]
    refs = {"reference": {**_reference(s_eq),
                          "tension_kN": 1e-3 * eq["tension"]["tension"],
                          "tensioner_kN": 1e-3 * eq["tension"]["spring_force"],
                          "sinks_mm": [1e3 * d for d in ref._sinks(ref.DEFAULTS, s_eq["tension"])],
                          "rocking_mm": 1e3 * ref._rocking(s_eq)}}
    for n, T in scene["spans_kN"].items():
        refs[f"reference at the {n} span's tension"] = {**_reference(ref.settlement(None, 1e3 * T)),
                                                        "tension_kN": T}
    return {"scene": scene, **refs}


def _print_rest(out: dict) -> None:
    rows = []
    for name, r in out.items():
        rows.append({"case": name, "drop": r["drop_mm"], "pitch": r["pitch_mrad"],
                     "springs": sum(r["springs_kN"]), "wheels": sum(r["wheels_kN"]),
                     "pull": r["sprocket_idler_kN"],
                     "tension": r.get("tension_kN", float("nan")),
                     "tensioner": r.get("tensioner_kN", float("nan"))})
    print_table(rows, [("case", "case", ""), ("drop", "drop mm", ".2f"),
                       ("pitch", "pitch mrad", ".2f"), ("springs", "springs kN", ".2f"),
                       ("wheels", "chain on wheels kN", ".2f"),
                       ("pull", "chain on sprocket+idler kN", ".2f"),
                       ("tension", "tension kN", ".2f"), ("tensioner", "tensioner kN", ".2f")],
                title=f"half vehicle at rest (1-min load {load_average():.1f})")
    s = out["scene"]
    print(f"scene: swing over the last 0.5 s {s['swing_mm']:.3f} mm; springs "
          + ", ".join(f"{f:.2f}" for f in s["springs_kN"]) + " kN; chain on wheels "
          + ", ".join(f"{f:.2f}" for f in s["wheels_kN"]) + " kN; spans "
          + ", ".join(f"{n} {T:.2f}" for n, T in s["spans_kN"].items())
          + f" kN; {s['cpu_s']:.0f} s CPU, {s['steps']} steps")
    for name in ("scene", "reference"):  # the loop path's deviations from the circles' path
        r = out[name]
        print(f"{name}: pin line inside the sprocket's pitch circle {r['sinks_mm'][0]:.2f} mm, "
              f"inside the idler's {r['sinks_mm'][1]:.2f} mm; the bottom chain's rocking "
              f"{r['rocking_mm']:.2f} mm")


def main(argv=None) -> None:
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--t-end", type=float, default=0.36, help="simulated time [s]")
    ap.add_argument("--points", type=int, default=12, help="Gauss points per link (variant)")
    ap.add_argument("--rest", action="store_true", help="the vehicle at rest (see above)")
    ap.add_argument("--rest-end", type=float, default=2.0, help="rest run's length [s]")
    args = ap.parse_args(argv)
    if args.rest:
        out = rest(0.6 if args.quick else args.rest_end)
        _print_rest(out)
        write_json(args.json, out, "bench_vehicle_settle")
        return
    t_end = 0.2 if args.quick else args.t_end
    variants = {
        "scene": {},
        f"points {args.points}": {f"contacts.{c}.points_per_element": args.points
                                  for c in PRESSURE},
        "frictionless": {f"contacts.{c}.mu": 0.0 for c in [*PRESSURE, "sprocket_teeth"]},
    }
    rows = [{"variant": name, **_settle(t_end, over)} for name, over in variants.items()]
    print_table(rows, [("variant", "variant", ""), ("peak_mm", "peak mm", ".2f"),
                       ("t_peak", "at s", ".3f"), ("trough_mm", "trough mm", ".2f"),
                       ("t_trough", "at s", ".3f"), ("estimate_mm", "estimate mm", ".2f"),
                       ("cpu_s", "CPU s", ".1f"), ("steps", "steps", "d"),
                       ("newton", "Newton", "d")],
                title=f"half vehicle, settle to {t_end} s (1-min load {load_average():.1f})")
    write_json(args.json, {"t_end": t_end, "rows": rows}, "bench_vehicle_settle")


if __name__ == "__main__":
    main()
