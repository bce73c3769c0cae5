"""Drive scenes of issue 5: wall time, steps, Newton iterations, slip and tension numbers.

``python benchmarks/scenes/bench_drives.py [--scenes t_junction,belt_drive_planar,...] [--t-end T]
[--quick] [--json PATH]`` runs the scene files of ``samples/drives`` (default: all, full 2 s) and
prints one row per scene: wall time, accepted/rejected steps, Newton iterations, tangents, and at
the end of the run the driver and driven angular velocities, the slip ``1 − ω₂/ω₁``, the span
tensions, their difference times the radius and the two pulley torques. For the T mechanism: the gap
between the E = 2e11 run and the rigid-body model (tests/references/t_mechanism.py) at points C and
B.

``python benchmarks/scenes/bench_drives.py --ladder [--t-end 0.4] [--json PATH]`` checks the
finest-run reference of ``icada bench samples/drives/t_junction.toml`` against an independent one:
the stiff (E = 2e11) mechanism over the step ladder of ``icada/bench/ladders.py``, each rung's error
at point C (relative to how far C moves) against the icada finest run (a quarter of the smallest
step, what ``icada bench`` uses) and against the rigid-body model in minimal coordinates. Where the
time error dominates the two agree; below it the rigid model's floor is the flexibility (8.5e-5 m at
C, 2.3e-4 m at B for E = 2e11: docs/drives.md), which the finest-run reference does not see. The
package cannot import ``tests/``, hence this script.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, parser, write_json  # noqa: E402

SCENES = ("t_junction", "belt_drive_planar", "belt_drive_c1", "belt_drive_c0c1", "chain_drive")


def _drive_row(name: str, res) -> dict:
    p = {k: np.asarray(v) for k, v in res.probes.items()}
    w1, w2 = float(p["driving_omega"][-1, 0]), float(p["driven_omega"][-1, 0])
    tight, slack = float(p["tight_tension"][-1, 0]), float(p["slack_tension"][-1, 0])
    strains = p["strains"][-1]
    jumps = np.abs(np.roll(strains[:, 0], -1, axis=0) - strains[:, -1]).max(axis=0)
    return {
        "omega_driving": w1,
        "omega_driven": w2,
        "slip": 1.0 - w2 / w1 if w1 else float("nan"),
        "T_tight": tight,
        "T_slack": slack,
        "dT_R": (tight - slack) * (0.058 + 0.004 / 2),
        "torque_driving": float(p["driving_torque"][-1, 0]),
        "torque_driven": float(p["driven_torque"][-1, 0]),
        "jump_exx": float(jumps[0]),
        "jump_eyy": float(jumps[1]),
        "jump_ezz": float(jumps[2]),
        "jump_exz": float(jumps[3]),
        "jump_area": float(jumps[4]),
    }


def _mechanism_row(res, overrides) -> dict:
    from tests.references.t_mechanism import point_trajectories

    ref = point_trajectories(res.t)
    return {
        f"gap_{k}": float(np.linalg.norm(res.probes[k] - ref[k], axis=1).max())
        for k in ("point_c", "point_b")
    } | {"E": overrides.get("material.E", 2e8)}


def _run_scene(path: Path, overrides: dict):
    """A scene file run through the one loader and builder (``icada simulate`` without a file)."""
    from icada.scenes import load_scene
    from icada.scenes.builder import build
    from icada.scenes.builder import run as run_build

    return run_build(build(load_scene(path, overrides)), report=None)


def run(names, t_end: float | None) -> list[dict]:
    """Run the scenes and return one dict per scene."""
    rows = []
    for name in names:
        overrides = {} if t_end is None else {"output.t_end": t_end}
        if name == "t_junction":
            overrides["material.E"] = 2e11  # the rigid-body check
        res = _run_scene(ROOT / "samples" / "drives" / f"{name}.toml", overrides)
        row = {
            "scene": name,
            "success": res.success,
            "t_end": float(res.t[-1]),
            **{
                k: res.counters[k] for k in ("wall_time", "steps", "n_rejected", "n_newton", "njev")
            },
        }
        row |= _mechanism_row(res, overrides) if name == "t_junction" else _drive_row(name, res)
        rows.append(row)
        print(
            " ".join(
                f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()
            ),
            flush=True,
        )
    return rows


def rigid_ladder(t_end: float = 0.4) -> list[dict]:
    """Step ladder of the stiff T mechanism: error against the finest run and the rigid model."""
    from icada.bench.ladders import LADDERS
    from tests.references.t_mechanism import point_trajectories

    steps = LADDERS["t_junction"].steps
    over = {"material.E": 2e11, "output.t_end": t_end, "output.dt": t_end / 10}
    path = ROOT / "samples" / "drives" / "t_junction.toml"
    fine = _run_scene(path, {**over, "integrator.step": min(steps) / 4})
    c_fine = np.asarray(fine.probes["point_c"])
    c_rigid = point_trajectories(fine.t)["point_c"]
    motion = float(np.max(np.linalg.norm(c_rigid - c_rigid[0], axis=1)))
    gap = float(np.max(np.linalg.norm(c_fine - c_rigid, axis=1)))
    rows = []
    for h in steps:
        res = _run_scene(path, {**over, "integrator.step": h})
        c = np.asarray(res.probes["point_c"])
        row = {
            "h": h,
            "wall_time": res.counters["wall_time"],
            "error_vs_finest": float(np.max(np.linalg.norm(c - c_fine, axis=1))) / motion,
            "error_vs_rigid": float(np.max(np.linalg.norm(c - c_rigid, axis=1))) / motion,
            "finest_vs_rigid": gap / motion,
            "motion_m": motion,
        }
        rows.append(row)
        print(" ".join(f"{k}={v:.4g}" for k, v in row.items()), flush=True)
    return rows


def main(argv=None) -> int:
    """Command line entry."""
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--t-end", type=float, default=None, help="shorten the runs [s]")
    ap.add_argument(
        "--ladder", action="store_true", help="stiff T mechanism: finest run vs rigid model"
    )
    args = ap.parse_args(argv)
    if args.quick:
        args.scenes, args.t_end = "belt_drive_planar", 0.01
    if args.ladder:
        rows = rigid_ladder(0.4 if args.t_end is None else args.t_end)
    else:
        rows = run([s for s in args.scenes.split(",") if s], args.t_end)
    write_json(args.json, rows, "drives")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
