"""The full vehicle in 3-D (samples/vehicle/full_vehicle_3d.toml): settle, then the drive's start.

Both tracks are closed loops of 64 cable3d links (128 eb_pins eliminated); docs/vehicle.md §9.
The sprocket drivers' ramp (make_vehicle's 0 → −4 rad/s over 2.5 s) is moved to start at
``--drive-at`` (default 0.25 s, after the settle's first peak) so that a short run covers the
settle and the start of the drive. Printed: the work (wall and CPU time, per simulated second,
steps, Newton iterations, LU factorisations, residuals), the chassis history every 0.05 s (drop,
pitch, forward travel and speed), both tracks' ground forces and sprocket torques (the full
vehicle's two halves must agree: straight driving), and with ``--planar`` the planar half vehicle
run with the same settings, its drop and ground force beside the 3-D ones and the largest
differences over the run (chassis, ground forces, teeth torques; left against right). With
``--beam`` the fully parameterised links' scene (full_vehicle_3d_beam.toml: beam3d + spatial
pins, continuum 4×2×2, the belts on the links' inner face; docs/vehicle.md §9.5) runs too, with
its work and its largest differences against the cable3d scene.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_3d.py [--t-end 0.4]
        [--step 2e-3] [--drive-at 0.25] [--planar] [--beam] [--quick] [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, load_average, parser, print_table, timed, write_json  # noqa: E402

sys.path.insert(0, str(ROOT / "samples" / "vehicle"))

SCENE = ROOT / "samples" / "vehicle" / "full_vehicle_3d.toml"
PLANAR = ROOT / "samples" / "vehicle" / "half_vehicle.toml"
BEAM = ROOT / "samples" / "vehicle" / "full_vehicle_3d_beam.toml"
DRIVERS = ("sprocket_l_drive", "sprocket_r_drive")
EVERY = 0.05  # s between the history rows


def _run(scene: Path, t_end: float, step: float, drive_at: float, drivers: tuple[str, ...]):
    import make_vehicle as mv

    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    ramp = {"type": "ramp", "times": [drive_at, drive_at + mv.DRIVE_TIMES[1] - mv.DRIVE_TIMES[0]],
            "values": [0.0, mv.DRIVE_OMEGA]}
    over = {"output.t_end": t_end, "integrator.step": step, "output.dt": 0.01}
    over.update({f"drivers.{d}.velocity": ramp for d in drivers})
    b = build(load_scene(scene, over))
    return b, timed(lambda: run(b, report=None))


def _work(run, t_end: float, step: float) -> dict:
    res = run.value
    cnt = res.counters
    return {"t_end": t_end, "step": step, "wall_s": run.wall, "cpu_s": run.cpu,
            "wall_per_s": run.wall / t_end, "cpu_per_s": run.cpu / t_end,
            "steps": cnt["steps"], "newton": cnt["n_newton"], "lu": cnt["nlu"],
            "residuals": cnt["nfev"], "load_1min": load_average()}


def _history(res, planar=None) -> list[dict]:
    t, c = res.t, res.probes["chassis"]
    rows = []
    for k in np.flatnonzero(np.isclose(np.mod(t + 1e-9, EVERY), 0.0, atol=2e-9)):
        p = res.probes
        row = {"t": t[k], "drop_mm": 1e3 * (c[0, 1] - c[k, 1]),
               "pitch_mrad": 1e3 * (c[k, 2] - c[0, 2]), "x_mm": 1e3 * (c[k, 0] - c[0, 0]),
               "vx": c[k, 3], "ground_l_kN": 1e-3 * p["ground_l"][k, 1],
               "ground_r_kN": 1e-3 * p["ground_r"][k, 1],
               "teeth_l_Nm": p["sprocket_l"][k, 0], "teeth_r_Nm": p["sprocket_r"][k, 0]}
        if planar is not None:
            cp = planar.probes["chassis"]
            row["planar_drop_mm"] = 1e3 * (cp[0, 1] - cp[k, 1])
            row["planar_ground_kN"] = 1e-3 * planar.probes["ground"][k, 1]
        rows.append(row)
    return rows


def _differences(res, ref, label: str, ground: str, teeth: str) -> dict:
    """The largest differences over all outputs of the 3-D scene ``res`` against ``ref``: the
    chassis, the left track's ground force and teeth torque against ``ref``'s probes ``ground``
    and ``teeth`` (relative to their largest; keys ``*_vs_<label>``), and left against right."""
    p, q = res.probes, ref.probes
    c, cr = p["chassis"], q["chassis"]
    g = np.abs(q[ground][:, 1]).max()
    tq = np.abs(q[teeth][:, 0]).max()
    return {"drop_mm": 1e3 * np.abs((c[:, 1] - c[0, 1]) - (cr[:, 1] - cr[0, 1])).max(),
            "x_mm": 1e3 * np.abs((c[:, 0] - c[0, 0]) - (cr[:, 0] - cr[0, 0])).max(),
            "pitch_mrad": 1e3 * np.abs(c[:, 2] - cr[:, 2]).max(),
            f"ground_vs_{label}": np.abs(p["ground_l"][:, 1] - q[ground][:, 1]).max() / g,
            "ground_l_vs_r": np.abs(p["ground_l"][:, :2] - p["ground_r"][:, :2]).max() / g,
            "ground_lateral_N": np.abs(p["ground_l"][:, 2]).max(),
            f"teeth_vs_{label}": np.abs(p["sprocket_l"][:, 0] - q[teeth][:, 0]).max() / tq,
            "teeth_l_vs_r": np.abs(p["sprocket_l"][:, 0] - p["sprocket_r"][:, 0]).max() / tq}



def main(argv=None) -> None:
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--t-end", type=float, default=0.4, help="simulated time [s] (default 0.4)")
    ap.add_argument("--step", type=float, default=2e-3, help="HHT step [s] (default 2e-3)")
    ap.add_argument("--drive-at", type=float, default=0.25,
                    help="start of the sprocket ramp [s] (default 0.25)")
    ap.add_argument("--planar", action="store_true", help="also run the planar half vehicle")
    ap.add_argument("--beam", action="store_true",
                    help="also run the beam3d + spatial_pin scene (full_vehicle_3d_beam.toml)")
    args = ap.parse_args(argv)
    t_end = 0.02 if args.quick else args.t_end
    b, run = _run(SCENE, t_end, args.step, args.drive_at, DRIVERS)
    run.value.raise_for_status()
    work = [{"scene": "full_vehicle_3d", **_work(run, t_end, args.step)}]
    planar = None
    if args.planar:
        _, prun = _run(PLANAR, t_end, args.step, args.drive_at, ("sprocket_drive",))
        prun.value.raise_for_status()
        planar = prun.value
        work.append({"scene": "half_vehicle", **_work(prun, t_end, args.step)})
    beam = against = None
    if args.beam:
        _, brun = _run(BEAM, t_end, args.step, args.drive_at, DRIVERS)
        brun.value.raise_for_status()
        work.append({"scene": "full_vehicle_3d_beam", **_work(brun, t_end, args.step)})
        against = _differences(brun.value, run.value, "cable", "ground_l", "sprocket_l")
        beam = _history(brun.value)
    print_table(work, list(work[0]), title="work")
    history = _history(run.value, planar)
    print_table(history, list(history[0]) if history else [], title="chassis and both tracks")
    halves = (_differences(run.value, planar, "planar", "ground", "sprocket_torque")
              if planar is not None else None)
    if halves:
        print_table([halves], list(halves), title="largest differences over the run (3-D - "
                    "planar; left - right; forces and torques relative to the planar largest)")
    if beam is not None:
        print_table(beam, list(beam[0]) if beam else [], title="beam3d links: chassis and tracks")
        print_table([against], list(against), title="largest differences over the run (beam3d "
                    "- cable3d; forces and torques relative to the cable's largest)")
    write_json(args.json, {"work": work, "history": history, "halves": halves,
                           "beam_history": beam, "beam_vs_cable": against}, "bench_vehicle_3d")


if __name__ == "__main__":
    main()
