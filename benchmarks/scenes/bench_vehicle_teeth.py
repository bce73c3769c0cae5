"""Slip of the half vehicle driven through its sprocket's teeth.

Runs samples/vehicle/half_vehicle.toml (the sprocket's teeth ``[contacts.sprocket_teeth]``;
``--arc-radius`` overrides the gap arc, the ``--set`` key of ``icada simulate``
``contacts.sprocket_teeth.arc_radius``) to ``--t-end`` and prints, per time window, the chassis
travel against the sprocket's pitch-line travel ``∫ |ω_rel| R_s dt`` and the slip
``1 − travel / pitch-line travel``, with the mean forward speed and the run's cost. The scene
rests 1 s, ramps ω to −4 rad/s over 1.0–3.5 s and cruises (docs/vehicle.md §4.1).
``--rollers N`` replaces the six belt contacts of the road wheels and the idler by one
``roller`` table (``make_vehicle.scene_text(wheels="roller")``, Table II's law per point) with N
points per link: every contact of the track with a
wheel then acts at discrete points (the alternative docs/vehicle.md §4.3 measured).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_teeth.py [--t-end 2.5]
        [--arc-radius 0.089] [--rollers 3] [--quick] [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.harness import (  # noqa: E402
    load_average,
    parser,
    print_table,
    timed,
    write_json,
)

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle.toml"
TEETH = "sprocket_teeth"  # the scene's sprocket contact

WINDOWS = ((1.0, 2.5), (1.0, 3.5), (3.5, 5.0), (4.7, 5.0), (1.0, 5.0))


def slip_rows(t: np.ndarray, chassis: np.ndarray, sprocket: np.ndarray, radius: float) -> list:
    """Per window inside ``t``: chassis travel, pitch-line travel, slip, mean speed.

    ``chassis``, ``sprocket``: ``body`` probe values ``(k, 6)`` (x, y, θ, ẋ, ẏ, θ̇)."""
    omega = np.abs(sprocket[:, 5] - chassis[:, 5])  # the drive: relative to the chassis
    rows = []
    for a, b in WINDOWS:
        m = (t >= a - 1e-9) & (t <= b + 1e-9)
        if t[-1] < b - 1e-9 or m.sum() < 2:
            continue
        line = float(np.trapezoid(omega[m], t[m])) * radius
        travel = float(chassis[m][-1, 0] - chassis[m][0, 0])
        rows.append({"window": f"{a:g}-{b:g} s", "travel": travel, "pitch_line": line,
                     "slip": 1.0 - travel / line if line > 0 else float("nan"),
                     "speed": float(chassis[m, 3].mean())})
    return rows


def main(argv=None) -> int:
    """Run, print the table (and write JSON with ``--json``)."""
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--t-end", type=float, default=2.5)
    ap.add_argument("--arc-radius", type=float, default=None,
                    help="gap arc radius [m] (default: the scene's)")
    ap.add_argument("--rollers", type=int, default=0, metavar="N",
                    help="the wheels' belt contacts replaced by a roller table, N points per link")
    args = ap.parse_args(argv)
    import tomllib

    from icada.scenes import parse_scene
    from icada.scenes.builder import build, run

    t_end = 0.1 if args.quick else args.t_end
    if args.rollers:  # the generator's roller variant (make_vehicle.scene_text(wheels="roller"))
        sys.path.insert(0, str(SCENE.parent))
        import make_vehicle

        doc = tomllib.loads(make_vehicle.scene_text(wheels="roller"))
        doc["contacts"]["rollers"]["points_per_element"] = args.rollers
    else:
        doc = tomllib.loads(SCENE.read_text())
    arc = doc["contacts"][TEETH]["arc_radius"] if args.arc_radius is None else args.arc_radius
    over = {f"contacts.{TEETH}.arc_radius": arc, "output.t_end": t_end}
    b = build(parse_scene(doc, SCENE, over))
    timing = timed(lambda: run(b, report=None))
    res, cpu, wall = timing.value, timing.cpu, timing.wall
    radius = b.model.item(TEETH).wheels[0].pitch_radius
    rows = slip_rows(np.asarray(res.t), res.probes["chassis"], res.probes["sprocket"], radius)
    rollers = f", rollers with {args.rollers} points per link" if args.rollers else ""
    print(f"half vehicle, sprocket teeth (arc radius {arc:g} m){rollers}, {t_end:g} s: "
          f"{cpu:.0f} s CPU, {wall:.0f} s wall, {res.counters['nfev']} residuals "
          f"(load {load_average():.1f})")
    drop = res.probes["chassis"][0, 1] - res.probes["chassis"][:, 1]
    peak = int(np.argmax(drop[: int(np.searchsorted(res.t, 0.25))]))  # the first (about 0.16 s)
    trough = peak + int(np.argmin(drop[peak:]))
    print(f"settle: first peak {1e3 * drop[peak]:.2f} mm at {res.t[peak]:.2f} s, then "
          f"{1e3 * drop[trough]:.2f} mm at {res.t[trough]:.2f} s; steps {res.counters['steps']}, "
          f"Newton {res.counters['n_newton']}")
    print_table(rows, [("window", "window", ""), ("travel", "travel m", ".4f"),
                       ("pitch_line", "ω R_s dt m", ".4f"), ("slip", "slip", ".3f"),
                       ("speed", "mean v m/s", ".3f")])
    write_json(args.json, {"rows": rows, "cpu_s": cpu, "wall_s": wall, "t_end": t_end,
                           "arc_radius": arc, "rollers": args.rollers},
               "bench_vehicle_teeth")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
