"""The full vehicle with spatial bodies (samples/vehicle/full_vehicle_turn.toml): settle, turn.

``--settle T``: the scene and the planar-body full vehicle (full_vehicle_3d.toml) for ``T``
seconds, straight (no drive yet): the chassis's drop, forward travel and pitch side by side and
their largest differences, the spatial chassis's lateral position and tilt. ``--turn T``: the
scene with its sprocket ramps moved to ``--drive-at`` (lasting ``--ramp`` s) for ``T`` seconds:
every 0.05 s the chassis's speed, yaw rate and roll against the skid-steer kinematics
``(v_r − v_l)/B`` (B = 2.159 m, ``v = ω R_s`` of each sprocket's rate relative to the chassis).
Printed: the work (wall and CPU time, steps, Newton iterations), the histories and the turn's
end (:func:`summary`, also of saved probes: ``--summary NPZ ...``).
``--scene beam``: the same on beam3d links with spatial pins (full_vehicle_turn_beam.toml, its
planar-body twin full_vehicle_3d_beam.toml; docs/vehicle.md §9.8).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_turn.py --settle 0.02
    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_turn.py --turn 1.2 \\
        [--drive-at 0.25] [--ramp 0.5] [--scene beam] [--track-probes] [--save NPZ] [--json PATH]
    python benchmarks/scenes/bench_vehicle_turn.py --summary out/turn_beam.npz out/turn.npz
    python benchmarks/scenes/bench_vehicle_turn.py --summary out/turn6.npz --steady 3.5-6 4.5-6
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, load_average, parser, print_table, timed, write_json  # noqa: E402

sys.path.insert(0, str(ROOT / "samples" / "vehicle"))

VEHICLE = ROOT / "samples" / "vehicle"
TRACK = 2.159  # m, the tracks' spacing B [F]
EVERY = 0.05  # s between the history rows
YAW_WINDOW, SIDE_WINDOW = 0.2, 0.3  # s before the end: the mean yaw rate, the lateral forces
LINKS = 64  # per track; ``--track-probes``: the position of each link's first node
SPAN = 0.03  # m: a node within this height of the lowest in the chassis frame is on the ground span
#: per ``--scene``: the cornering scene and its planar-body twin (the straight scene it is made of)
SCENES = {"cable": ("full_vehicle_turn.toml", "full_vehicle_3d.toml"),
          "beam": ("full_vehicle_turn_beam.toml", "full_vehicle_3d_beam.toml")}


def _run(scene: Path, over: dict):
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(scene, over))
    return timed(lambda: run(b, report=None))


def _table(rows: list[dict]) -> None:
    """The rows with all their keys as columns."""
    print_table(rows, list(rows[0]))


def _work(r, t_end: float) -> dict:
    c = r.value.counters
    return {"t_end": t_end, "wall_s": r.wall, "cpu_s": r.cpu, "cpu_per_s": r.cpu / t_end,
            "steps": c["steps"], "newton": c["n_newton"], "load_1min": load_average()}


def _frame(row: np.ndarray):
    """Chassis ``A = [u v w]`` and its angular velocity in world axes from a body probe row."""
    A, Ad = row[3:12].reshape(3, 3).T, row[15:24].reshape(3, 3).T
    W = Ad @ A.T
    return A, 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])


def settle(t_end: float, scene: str = "cable") -> dict:
    over = {"output.t_end": t_end, "output.dt": min(0.01, t_end), "integrator.step": 2e-3}
    rs, rp = (_run(VEHICLE / f, over) for f in SCENES[scene])
    s, p = rs.value.probes["chassis"], rp.value.probes["chassis"]
    pitch = np.arctan2(s[:, 4], s[:, 3])
    rows = [{"t": float(t), "drop_mm": 1e3 * (s[0, 1] - s[k, 1]),
             "drop_planar_mm": 1e3 * (p[0, 1] - p[k, 1]), "pitch_mrad": 1e3 * pitch[k],
             "pitch_planar_mrad": 1e3 * p[k, 2]} for k, t in enumerate(rs.value.t)]
    diff = {"drop_m": float(np.abs((s[:, 1] - s[0, 1]) - (p[:, 1] - p[0, 1])).max()),
            "x_m": float(np.abs(s[:, 0] - p[:, 0]).max()),
            "pitch_rad": float(np.abs(pitch - p[:, 2]).max()),
            "lateral_m": float(np.abs(s[:, 2]).max()),
            "axis_tilt": float(np.abs(s[:, 9:11]).max())}
    _table([{"scene": "turn"} | _work(rs, t_end), {"scene": "3d"} | _work(rp, t_end)])
    _table(rows)
    print("largest differences, spatial - planar bodies:", diff)
    return {"settle": rows, "differences": diff}


def _track_probes() -> dict:
    """Overrides adding a position probe at the first node of every link of both tracks."""
    over = {}
    for s, part in (("_l", None), ("_r", "right")):
        for k in range(LINKS):
            over[f"probes.node{k}{s}"] = {"quantity": "position", "node": 2 * k} | (
                {"part": part} if part else {})
    return over


def _span(probes: dict, k: int, side: str) -> dict:
    """The ground span of one track at output ``k`` in the chassis frame: the nodes within
    ``SPAN`` of the lowest, a line z(x) fitted through them; its slope (the span's yaw against
    the chassis), the mean lateral offset and the largest residual (the span's sideways bending)."""
    row = probes["chassis"][k]
    A = _frame(row)[0]
    pts = np.array([probes[f"node{i}{side}"][k] for i in range(LINKS)])
    loc = (pts - row[:3]) @ A  # rows: Aᵀ(p − r)
    on = loc[:, 1] < loc[:, 1].min() + SPAN
    fit = np.polyfit(loc[on, 0], loc[on, 2], 1)
    return {"nodes": int(on.sum()), "yaw_mrad": 1e3 * float(fit[0]),
            "z_mm": 1e3 * float(loc[on, 2].mean()),
            "bend_mm": 1e3 * float(np.abs(loc[on, 2] - np.polyval(fit, loc[on, 0])).max())}


def turn(t_end: float, drive_at: float, ramp: float, save: Path | None = None,
         scene: str = "cable", track_probes: bool = False) -> dict:
    import make_vehicle as mv
    import make_vehicle_turn as mt

    fn = {"type": "ramp", "times": [drive_at, drive_at + ramp], "values": [0.0, 1.0]}
    dt = min(0.01, t_end)
    over = {"output.t_end": t_end, "output.dt": dt, "integrator.step": 2e-3}
    over.update({f"forces.sprocket{s}_drive.function": fn for s in mt.SPEED})
    over.update(_track_probes() if track_probes else {})
    r = _run(VEHICLE / SCENES[scene][0], over)
    res = r.value
    if save:  # the probes, for plots and a second look
        np.savez(save, t=res.t, **res.probes)
    R = float(mv.mt.SPROCKET_PITCH_RADIUS)
    rows = []
    for k in range(0, len(res.t), max(1, round(EVERY / dt))):
        A, om = _frame(res.probes["chassis"][k])
        rates = {}
        for s in mt.SPEED:
            As, oms = _frame(res.probes[f"sprocket{s}_motion"][k])
            rates[s] = float(A[:, 2] @ (oms - om))  # about the chassis's lateral axis
        v_l, v_r = -R * rates["_l"], -R * rates["_r"]  # forward: the sprockets turn −z
        vel = res.probes["chassis"][k][12:15]
        rows.append({"t": float(res.t[k]), "speed": float(vel @ A[:, 0]),
                     "v_l": v_l, "v_r": v_r, "yaw_rate": float(om @ A[:, 1]),
                     "kinematic": (v_r - v_l) / TRACK,
                     "roll_mrad": 1e3 * float(np.arcsin(np.clip(A[1, 2], -1, 1))),
                     "heading_mrad": 1e3 * float(np.arctan2(-A[2, 0], A[0, 0]))})
    _table([_work(r, t_end)])
    _table(rows)
    end = summary(res.t, res.probes)
    _table([end])
    return {"work": _work(r, t_end), "history": rows, "summary": end}


def summary(t: np.ndarray, probes: dict) -> dict:
    """The turn's end from the probes: the mean yaw rate over the last ``YAW_WINDOW`` (heading
    change / time), the largest roll and its time, the chassis's sideways position, forward
    travel, the ground forces (normal, lateral) and teeth torques per side at the end, the
    lateral ground forces' mean magnitude over the last ``SIDE_WINDOW`` and the largest."""
    frames = [_frame(row)[0] for row in probes["chassis"]]
    heading = np.unwrap([np.arctan2(-A[2, 0], A[0, 0]) for A in frames])
    roll = np.array([np.arcsin(np.clip(A[1, 2], -1, 1)) for A in frames])
    k0 = int(np.argmin(np.abs(t - (t[-1] - YAW_WINDOW))))
    side = t >= t[-1] - SIDE_WINDOW - 1e-9
    c = probes["chassis"]
    out = {"t": float(t[-1]),
           "mean_yaw_rate": float((heading[-1] - heading[k0]) / (t[-1] - t[k0])),
           "max_roll_mrad": 1e3 * float(np.abs(roll).max()),
           "t_max_roll": float(t[np.argmax(np.abs(roll))]),
           "sideways_mm": 1e3 * float(c[-1, 2] - c[0, 2]),
           "travel_mm": 1e3 * float(c[-1, 0] - c[0, 0])}
    for s in ("_l", "_r"):
        g = probes[f"ground{s}"]
        out |= {f"normal{s}_kN": 1e-3 * float(g[-1, 1]), f"lateral{s}_kN": 1e-3 * float(g[-1, 2]),
                f"mean_abs_lateral{s}_kN": 1e-3 * float(np.abs(g[side, 2]).mean()),
                f"max_abs_lateral{s}_kN": 1e-3 * float(np.abs(g[side, 2]).max()),
                f"teeth{s}_kNm": 1e-3 * float(probes[f"sprocket{s}"][-1, 0])}
        if f"node0{s}" in probes:  # --track-probes: the ground span, at rest and at the end
            rest, end = _span(probes, 0, s), _span(probes, len(t) - 1, s)
            bend = max(_span(probes, k, s)["bend_mm"] for k in np.flatnonzero(side))
            out |= {f"span{s}_nodes": end["nodes"], f"span{s}_yaw_mrad": end["yaw_mrad"],
                    f"span{s}_shift_mm": end["z_mm"] - rest["z_mm"],
                    f"span{s}_bend_mm": end["bend_mm"], f"span{s}_max_bend_mm": bend}
    return out


def steady(t: np.ndarray, probes: dict, t0: float, t1: float) -> dict:
    """The turn over ``[t0, t1]`` against skid-steer kinematics with the tracks' slip.

    The mean yaw rate ω (heading change / time) and the chassis's mean forward and lateral
    speed v, v_y (chassis axes); each track's speed relative to the chassis at its sprocket,
    ``v_i = N p ω_i / 2π`` (the tooth drive: one pitch per tooth; ``ω_i R_s`` is 1.6 % more, the
    chordal effect) and its centre line's forward speed over the ground ``v ∓ ω B / 2`` (left,
    right); their longitudinal slip ``1 − ground / track``; the kinematic yaw rate without slip
    ``(v_r − v_l) / B`` and the one the measured slips give, ``(v_r (1 − s_r) − v_l (1 − s_l)) /
    B`` (equal to ω by construction: a check of the bookkeeping); the turning radius v / ω and
    the chassis's side-slip angle ``atan(v_y / v)``; the yaw rate's swing (its instantaneous
    values' standard deviation) tells whether the window is steady.
    """
    import make_track as tr
    import make_vehicle_turn as mt

    sel = np.flatnonzero((t >= t0 - 1e-9) & (t <= t1 + 1e-9))
    frames = [_frame(probes["chassis"][k]) for k in sel]
    heading = np.unwrap([np.arctan2(-A[2, 0], A[0, 0]) for A, _ in frames])
    om = float((heading[-1] - heading[0]) / (t[sel[-1]] - t[sel[0]]))
    vel = probes["chassis"][sel, 12:15]
    v = float(np.mean([u @ A[:, 0] for u, (A, _) in zip(vel, frames, strict=True)]))
    v_y = float(np.mean([u @ A[:, 2] for u, (A, _) in zip(vel, frames, strict=True)]))
    tooth = tr.N_TEETH * tr.PITCH / (2 * np.pi)  # m per rad of the sprocket
    track = {}
    for s in mt.SPEED:
        rates = [A[:, 2] @ (_frame(probes[f"sprocket{s}_motion"][k])[1] - w)
                 for k, (A, w) in zip(sel, frames, strict=True)]
        track[s] = -tooth * float(np.mean(rates))  # forward: the sprockets turn −z
    ground = {"_l": v - om * TRACK / 2, "_r": v + om * TRACK / 2}
    slip = {s: 1.0 - ground[s] / track[s] for s in track}
    kin = (track["_r"] - track["_l"]) / TRACK
    yaw = [w @ A[:, 1] for A, w in frames]
    return {"window": f"{t0:g}-{t1:g}", "yaw_rate": om, "yaw_rate_sd": float(np.std(yaw)),
            "kinematic": kin, "of_kinematic": om / kin, "speed": v, "track_l": track["_l"],
            "track_r": track["_r"], "slip_l": slip["_l"], "slip_r": slip["_r"],
            "with_slip": (track["_r"] * (1 - slip["_r"]) - track["_l"] * (1 - slip["_l"]))
            / TRACK, "radius_m": v / om, "kinematic_radius_m": (track["_r"] + track["_l"])
            / (2 * kin), "side_slip_mrad": 1e3 * float(np.arctan2(v_y, v))}


def main(argv=None) -> None:
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--settle", type=float, default=None, metavar="T")
    ap.add_argument("--turn", type=float, default=None, metavar="T")
    ap.add_argument("--drive-at", type=float, default=0.25)
    ap.add_argument("--ramp", type=float, default=0.5)
    ap.add_argument("--scene", choices=tuple(SCENES), default="cable",
                    help="the tracks: cable3d links (default) or beam3d links with spatial pins")
    ap.add_argument("--save", type=Path, default=None, metavar="NPZ",
                    help="also save the turn's probes")
    ap.add_argument("--track-probes", action="store_true",
                    help="probe every link's first node (the ground spans' sideways bending)")
    ap.add_argument("--summary", type=Path, nargs="+", default=None, metavar="NPZ",
                    help="only the end of saved turns (--save files)")
    ap.add_argument("--steady", nargs="+", default=None, metavar="T0-T1",
                    help="with --summary: the turn over these windows against the kinematics "
                         "with the tracks' slip (steady)")
    a = ap.parse_args(argv)
    if a.summary:
        rows, windows = [], []
        for f in a.summary:
            saved = dict(np.load(f))
            rows.append({"file": f.name} | summary(saved["t"], saved))
            for w in a.steady or ():
                t0, t1 = (float(x) for x in w.split("-"))
                windows.append({"file": f.name} | steady(saved["t"], saved, t0, t1))
        for row in rows:  # one per file, its keys down the page
            print("\n".join(f"{k:>24}  {v:.4g}" if isinstance(v, float) else f"{k:>24}  {v}"
                            for k, v in row.items()), end="\n\n")
        if windows:
            _table(windows)
        write_json(a.json, {"summary": rows, "steady": windows}, "bench_vehicle_turn")
        return
    if a.quick:  # smoke: a few steps of each (the numbers are not measurements)
        a.settle, a.turn = 0.01, 0.01
    out = {}
    if a.settle:
        out.update(settle(a.settle, a.scene))
    if a.turn:
        out.update(turn(a.turn, a.drive_at, a.ramp, a.save, a.scene, a.track_probes))
    out["scene"] = a.scene
    write_json(a.json, out, "bench_vehicle_turn")


if __name__ == "__main__":
    main()
