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

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_settle.py [--points 12]
        [--t-end 0.36] [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    ROOT, load_average, parser, print_table, timed, write_json)

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle.toml"
PRESSURE = [f"wheel{i}_belt" for i in range(1, 6)] + ["idler_belt", "ground"]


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


def main(argv=None) -> None:
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--t-end", type=float, default=0.36, help="simulated time [s]")
    ap.add_argument("--points", type=int, default=12, help="Gauss points per link (variant)")
    args = ap.parse_args(argv)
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
