"""The planar half vehicle (samples/vehicle/half_vehicle.toml): settle under gravity, then drive.

The scene rests until the sprocket driver's ramp starts (1 s), ramps the sprocket speed relative
to the chassis to −4 rad/s over 2.5 s (2.5 periods of the fore-aft mode, docs/vehicle.md §4.6.1)
and cruises. Printed, with the wall time and the work:

* ``settle``: chassis centre-of-mass drop at the end of the rest (mean over its last 0.2 s and
  the value at 1 s) against the static reference (tests/references/vehicle_static.py, the fixed
  point with the track tension), the tensioner and suspension spring forces against it;
* ``tension``: mean axial force of the top (tight), front (slack) and bottom spans at the end of
  the rest and at the end of the run (samples/vehicle/vehicle_results.py);
* ``drive``: mean forward speed of the chassis over the last 0.3 s against |ω| × pitch radius,
  the slip ``1 − v / (|ω| R)``, and at the end the driver's torque, the teeth's torque on the
  sprocket and (tight − slack tension) × pitch radius, from the span means and from the links
  arriving at and leaving the sprocket.

With ``--results FILE`` nothing is run: a results file of ``icada simulate`` is analysed
(samples/vehicle/vehicle_results.py, reading only the file): the chassis history, the first pin
joint's force every 0.5 s, the axial force and stress by region along the chain at ``--time``,
a link point's path in the chassis frame and the system energy; ``--pictures DIR`` writes the
stress pictures there. ``--compare CLOSED OTHER`` compares two results files output by output:
the closed loop (model 3) and the cut loop (model 2) or the rigid links (model 1).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle.py [--t-end 2.5] [--step 2e-3]
        [--quick] [--json PATH]
    python benchmarks/scenes/bench_vehicle.py --results FILE [--time 5.0] [--pictures DIR]
    python benchmarks/scenes/bench_vehicle.py --compare CLOSED OTHER
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, load_average, parser, print_table, timed, write_json  # noqa: E402

sys.path.insert(0, str(ROOT / "samples" / "vehicle"))

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle.toml"
SETTLE = 1.0  # s: the driver's ramp starts here (make_vehicle.DRIVE_TIMES)


def _run(t_end: float, step: float):
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(SCENE, {"output.t_end": t_end, "integrator.step": step,
                                 "output.dt": 0.01}))
    return b, timed(lambda: run(b, report=None))


def _settle_rows(res, ref) -> list[dict]:
    t, c = res.t, res.probes["chassis"]
    drop = c[0, 1] - c[:, 1]
    window = (t > SETTLE - 0.2 - 1e-9) & (t <= SETTLE + 1e-9)
    at = np.argmin(np.abs(t - min(SETTLE, t[-1])))
    s = ref["settlement"]
    rows = [{"quantity": "settlement (mean 0.8-1 s, still swinging; at rest: "
             "bench_vehicle_settle.py --rest) [mm]", "scene": 1e3 * drop[window].mean()
             if window.any() else None, "reference": 1e3 * s["settlement"]},
            {"quantity": f"settlement at {t[at]:.2f} s [mm]", "scene": 1e3 * drop[at],
             "reference": 1e3 * s["settlement"]},
            {"quantity": "largest settlement [mm]", "scene": 1e3 * drop.max(), "reference": None},
            {"quantity": "pitch [mrad]", "scene": 1e3 * (c[at, 2] - c[0, 2]),
             "reference": 1e3 * s["pitch"]},
            {"quantity": "tensioner [kN]", "scene": -1e-3 * res.probes["tensioner"][at, 0],
             "reference": 1e-3 * ref["tension"]["spring_force"]}]
    for i in range(5):
        rows.append({"quantity": f"spring {i + 1} compression force [kN]",
                     "scene": -1e-3 * res.probes[f"spring{i + 1}"][at, 0],
                     "reference": 1e-3 * s["spring_forces"][i]})
    return rows


def _history_rows(res) -> list[dict]:
    """Chassis drop, pitch, forward position and speed every 0.1 s."""
    c, rows = res.probes["chassis"], []
    for k in range(0, len(res.t), max(1, int(round(0.1 / (res.t[1] - res.t[0]))))):
        rows.append({"t": res.t[k], "drop_mm": 1e3 * (c[0, 1] - c[k, 1]),
                     "pitch_mrad": 1e3 * (c[k, 2] - c[0, 2]), "x_mm": 1e3 * (c[k, 0] - c[0, 0]),
                     "vx": c[k, 3], "tensioner_kN": -1e-3 * res.probes["tensioner"][k, 0]})
    return rows


def _tension_rows(b, res, ref) -> list[dict]:
    import vehicle_results as vr

    rows = []
    for when in sorted({min(SETTLE, res.t[-1]), res.t[-1]}):
        k = int(np.argmin(np.abs(res.t - when)))
        spans = vr.span_tensions(b, res.t[k], res.q[k])
        rows.append({"t": res.t[k], **{f"{n}_kN": 1e-3 * v[0] for n, v in spans.items()},
                     **{f"{n}_links": v[1] for n, v in spans.items()},
                     "reference_kN": 1e-3 * ref["tension"]["tension"]})
    return rows


def _drive_row(b, res) -> dict | None:
    import make_track as mt
    from make_vehicle import DRIVE_OMEGA, DRIVE_TIMES

    t = res.t
    cruise = t > max(DRIVE_TIMES[1], t[-1] - 0.3) - 1e-9
    if t[-1] <= DRIVE_TIMES[1] or cruise.sum() < 2:
        return None
    v = res.probes["chassis"][cruise, 3].mean()
    omega = res.probes["sprocket"][cruise, 5].mean() - res.probes["chassis"][cruise, 5].mean()
    want = abs(DRIVE_OMEGA) * mt.SPROCKET_PITCH_RADIUS
    import vehicle_results as vr

    spans = vr.span_tensions(b, t[-1], res.q[-1])
    return {"window_s": f"{t[cruise][0]:.2f}-{t[-1]:.2f}", "v_mps": v, "omega_rel": omega,
            "omega_R_mps": want, "slip": 1.0 - v / want,
            "x_travel_m": res.probes["chassis"][-1, 0] - res.probes["chassis"][0, 0],
            "driver_Nm": res.probes["drive"][-1, 0],
            "teeth_on_sprocket_Nm": res.probes["sprocket_torque"][-1, 0],
            "dT_R_Nm": (spans["top"][0] - spans["front"][0]) * mt.SPROCKET_PITCH_RADIUS,
            "dT_R_at_sprocket_Nm": float(np.subtract(*vr.sprocket_tensions(
                b, t[-1], res.q[-1], mt.SPROCKET_PITCH_RADIUS))) * mt.SPROCKET_PITCH_RADIUS}


def _results_tables(path: str, time: float, pictures: str | None, periods: int = 1) -> dict:
    """Tables of a results file (no run): chassis, pin force, chain profile, link path, energy."""
    import vehicle_results as vr

    r = vr.open_results(path)
    m, p = vr.chassis_motion(r), vr.pin_force(r)
    t, every = m["t"], max(1, int(round(0.5 / (m["t"][1] - m["t"][0]))))
    path_ = vr.link_point_trajectory(r, 0, 0.5)
    energy = r.run.probes["energy"][1] if "energy" in r.run.probes else None
    rows = [{"t": t[k], "travel_m": m["travel"][k], "vx": m["vx"][k],
             "drop_mm": 1e3 * m["drop"][k], "pitch_mrad": 1e3 * m["pitch"][k],
             "pin_x_kN": 1e-3 * p["estimate"][k, 0], "pin_y_kN": 1e-3 * p["estimate"][k, 1],
             "first_x_kN": 1e-3 * p["first"][k, 0], "first_y_kN": 1e-3 * p["first"][k, 1],
             "link_x": path_[k, 0], "link_y": path_[k, 1],
             "E_total_J": None if energy is None else energy[k, 3]}
            for k in range(0, len(t), every)]
    print_table(rows, [("t", "t s", ".2f"), ("travel_m", "x m", ".4f"), ("vx", "vx m/s", ".4f"),
                       ("drop_mm", "drop mm", ".2f"), ("pitch_mrad", "pitch mrad", ".3f"),
                       ("pin_x_kN", "pin1 x kN", ".3f"), ("pin_y_kN", "pin1 y kN", ".3f"),
                       ("first_x_kN", "link0 side x", ".3f"),
                       ("first_y_kN", "link0 side y", ".3f"),
                       ("link_x", "link0 mid x", ".3f"), ("link_y", "link0 mid y", ".3f"),
                       ("E_total_J", "E total J", ".1f")],
                title="chassis, first pin's force (x forward, y up), link 0's middle")
    prof = vr.chain_profile(r, time)
    regions = []
    for name in ("tight", "sprocket", "slack", "ground", "other"):
        sel = prof["region"] == name
        f = prof["force"][sel]
        regions.append({"region": name, "links": int(sel.sum()), "mean_kN": 1e-3 * f.mean(),
                        "min_kN": 1e-3 * f.min(), "max_kN": 1e-3 * f.max(),
                        "stress_MPa": 1e-6 * prof["stress"][sel].mean()})
    print_table(regions, [("region", "region", ""), ("links", "links", "d"),
                          ("mean_kN", "mean EA e kN", ".2f"), ("min_kN", "min kN", ".2f"),
                          ("max_kN", "max kN", ".2f"), ("stress_MPa", "mean stress MPa", ".3f")],
                title=f"axial force along the chain at t = {prof['t']:.2f} s")
    import make_track as mt
    from make_vehicle import DRIVE_OMEGA

    bal = vr.sprocket_balance(r, time)
    keep = ("t", "tight", "slack", "dT_R", "arm_in", "arm_out", "M_cuts", "M_weight", "teeth",
            "driver", "residual")
    row = {k: bal[k] for k in keep} | {"n_links": bal["links"].size}
    # the chordal action makes every term swing with the tooth passing: average whole periods
    t_end = t[-1] if time is None else time
    period = periods * 2 * np.pi / (mt.N_TEETH * abs(DRIVE_OMEGA))
    window = [vr.sprocket_balance(r, float(s_)) for s_ in t if t_end - period < s_ <= t_end + 1e-9]
    mean = {k: float(np.mean([w[k] for w in window])) for k in keep} | {
        "n_links": float(np.mean([w["links"].size for w in window])),
        "t": f"{t_end - period:.2f}-{t_end:.2f}"}
    print_table([row, mean], [("t", "t s", ""), ("n_links", "links on it", ".1f"),
                        ("tight", "T tight N", ".0f"), ("slack", "T slack N", ".0f"),
                        ("dT_R", "(T_t - T_s) R", ".1f"), ("arm_in", "arm in m", ".5f"),
                        ("arm_out", "arm out m", ".5f"), ("M_cuts", "M cuts", ".1f"),
                        ("M_weight", "M weight", ".1f"), ("teeth", "teeth torque", ".1f"),
                        ("driver", "driver torque", ".1f"), ("residual", "residual", ".1f")],
                title="moments about the sprocket axis of the chain on it [N m], "
                      "counter-clockwise + (vehicle_results.sprocket_balance): at the time, "
                      f"and the mean over the last {periods} tooth period(s)")
    if pictures:
        out = Path(pictures)
        vr.chain_picture(r, out / "vehicle_stress.png", time)
        vr.chain_picture(r, out / "vehicle_links_1e5.png", time, magnify=1e5,
                         window=(-1.1, 0.5, -0.75, 0.45))
        vr.profile_figure(prof, out / "vehicle_stress_profile.png")
        vr.pin_figure(r, out / "vehicle_pin1.png")
        vr.chassis_figure(r, out / "vehicle_chassis.png")
    return {"history": rows, "regions": regions, "sprocket_balance": [row, mean],
            "profile": {k: np.asarray(v).tolist() for k, v in prof.items()}}


def _compare(closed: str, cut: str) -> dict:
    """Two runs output by output (model (3) first, then model (2) or (1)): chassis travel,
    height and pitch differences, the largest travel difference relative to the distance
    travelled."""
    import vehicle_results as vr

    a, c = (vr.chassis_motion(vr.open_results(p)) for p in (closed, cut))
    if a["t"].shape != c["t"].shape or np.abs(a["t"] - c["t"]).max() > 1e-9:
        raise SystemExit("bench_vehicle: the two results files have different output times")
    dx, dy = c["travel"] - a["travel"], c["drop"] - a["drop"]
    cruise = a["t"] > a["t"][-1] - 0.3 - 1e-9
    row = {"t_end": a["t"][-1], "travel_first_m": a["travel"][-1],
           "travel_second_m": c["travel"][-1], "max_dx_mm": 1e3 * np.abs(dx).max(),
           "max_dheight_mm": 1e3 * np.abs(dy).max(),
           "max_dx_rel_travel": np.abs(dx).max() / max(np.abs(a["travel"]).max(), 1e-12),
           "max_dpitch_mrad": 1e3 * np.abs(c["pitch"] - a["pitch"]).max(),
           "vx_first_last_0.3s": a["vx"][cruise].mean(), "vx_second_last_0.3s": c["vx"][cruise].mean()}
    print_table([row], list(row), title=f"{Path(cut).name} - {Path(closed).name}")
    return row


def main(argv=None) -> None:
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--t-end", type=float, default=2.5, help="simulated time [s] (default 2.5)")
    ap.add_argument("--step", type=float, default=2e-3, help="HHT step [s] (default 2e-3)")
    ap.add_argument("--results", help="analyse this results file instead of running")
    ap.add_argument("--time", type=float, default=None, help="profile time [s] (default last)")
    ap.add_argument("--pictures", help="with --results: write the pictures into this folder")
    ap.add_argument("--periods", type=int, default=1,
                    help="with --results: tooth periods the sprocket balance is averaged over")
    ap.add_argument("--compare", nargs=2, metavar=("CLOSED", "OTHER"),
                    help="compare results files of model (3) and model (2) or (1)")
    args = ap.parse_args(argv)
    if args.results or args.compare:
        out = (_results_tables(args.results, args.time, args.pictures, args.periods)
               if args.results
               else _compare(*args.compare))
        write_json(args.json, out, "bench_vehicle")
        return
    t_end = 0.02 if args.quick else args.t_end
    from tests.references import vehicle_static as vs

    ref = vs.static_equilibrium()
    b, run = _run(t_end, args.step)
    res = run.value
    res.raise_for_status()
    cnt = res.counters
    work = {"t_end": t_end, "step": args.step, "wall_s": run.wall, "cpu_s": run.cpu,
            "steps": cnt["steps"], "newton": cnt["n_newton"], "lu": cnt["nlu"],
            "residuals": cnt["nfev"], "load_1min": load_average()}
    print_table([work], list(work), title="work")
    history = _history_rows(res)
    print_table(history, [("t", "t [s]", ".2f"), ("drop_mm", "drop mm", ".2f"),
                          ("pitch_mrad", "pitch mrad", ".3f"), ("x_mm", "x mm", ".2f"),
                          ("vx", "vx m/s", ".4f"), ("tensioner_kN", "tensioner kN", ".2f")],
                title="chassis history")
    settle = _settle_rows(res, ref)
    print_table(settle, [("quantity", "quantity", ""), ("scene", "scene", ".3f"),
                         ("reference", "static reference", ".3f")], title="settle")
    tension = _tension_rows(b, res, ref)
    print_table(tension, [("t", "t [s]", ".2f"), ("top_kN", "top (tight) kN", ".2f"),
                          ("front_kN", "front (slack) kN", ".2f"),
                          ("bottom_kN", "bottom kN", ".2f"),
                          ("reference_kN", "static ref kN", ".2f"), ("top_links", "n top", "d"),
                          ("front_links", "n front", "d"), ("bottom_links", "n bottom", "d")],
                title="span tension (mean axial force of the links in each span)")
    drive = _drive_row(b, res)
    if drive:
        print_table((drive,), list(drive), title="drive")
    write_json(args.json, {"work": work, "history": history, "settle": settle,
                           "tension": tension, "drive": drive},
               "bench_vehicle")


if __name__ == "__main__":
    main()
