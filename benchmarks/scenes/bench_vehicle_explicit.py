"""Explicit Adams against HHT on the planar half vehicle (docs/vehicle.md §7.4, issue 12).

The thesis (Hamed 2014, §4.6.2 and §4.7) integrates the flexible tracked vehicle with an explicit
Adams–Bashforth predictor–corrector and reports that both the links' physical (viscoelastic)
damping and HHT's numerical damping cut the simulation time by about 30 % against the undamped
explicit Adams. This runs samples/vehicle/half_vehicle.toml (closed ANCF loop of 64 ``cable-eb``
links, 13 joints with multipliers) over the start of its settle, three ways:

* ``hht``: the scene's HHT-α (α = −0.3, h = 2 ms, full Newton);
* ``abm``: the explicit Adams–Bashforth–Moulton PECE (``method = "abm"``), links undamped;
* ``abm damped``: the same with the links' viscoelastic damping ``(ν₁, ν₂)`` (thesis
  Eq. 4.16–4.21: the scene's ``[force] damping`` and the ``cable-eb`` model's
  ``damping_model = "viscoelastic"`` in ``[force]``).

and prints CPU seconds, force evaluations, steps, and the largest error of the chassis height and
travel against a fine HHT run (h = 0.25 ms), with the highest frequency of the linearised model
(``eig(K, M)`` at the start, joints and contacts left out) and ``h ω_max`` of the explicit runs:
what limits their step.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_explicit.py [--t-end 0.02]
        [--damping 3e5 3e5] [--rtol 1e-4] [--order 4] [--quick] [--json PATH]
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import tomllib

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from benchmarks.harness import load_average, parser, print_table, timed, write_json  # noqa: E402

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle.toml"
#: The thesis's saving of the explicit Adams with physical damping (and of HHT) against the
#: undamped explicit Adams (§4.7: "approximately 30% reduction in the simulation time").
THESIS_SAVING = 0.30


def scene_build(integrator: dict, t_end: float, n_out: int, damping=None):
    """The scene with its ``[integrator]`` replaced, outputs every ``t_end / n_out`` [s] and,
    with ``damping = (ν₁, ν₂)`` [Pa·s], the links' viscoelastic damping."""
    from icada.scenes.builder import build
    from icada.scenes.parse import parse_scene

    doc = tomllib.loads(SCENE.read_text(encoding="utf-8"))
    doc["integrator"] = dict(integrator)
    if damping is not None:
        doc["force"]["damping"] = [float(x) for x in damping]
        doc["force"]["damping_model"] = "viscoelastic"  # f = 1/(1 + 2ε): thesis Eq. 4.16–4.21
    return build(parse_scene(doc, SCENE, {"output.t_end": t_end, "output.dt": t_end / n_out}))


def highest_frequency(b) -> float:
    """``ω_max`` [rad/s] of ``K x = ω² M x`` at the initial state (the joints and contacts
    as linearised springs where their tangents are nonzero; multipliers left out)."""
    import scipy.linalg

    system = b.model
    K, _ = system.tangent(0.0, b.q0, b.v0)
    K = K.toarray() if hasattr(K, "toarray") else np.asarray(K)
    lam = scipy.linalg.eigvals(K, system.M.toarray())
    return float(np.sqrt(np.abs(lam[np.isfinite(lam)]).max()))


def chassis(b, res) -> tuple[np.ndarray, np.ndarray]:
    """Chassis height change and forward travel [m] at the outputs."""
    xy = np.array([b.model.body_coordinates("chassis", t, q, v)[0][:2]
                   for t, q, v in zip(res.t, res.q, res.v, strict=True)])
    return xy[:, 1] - xy[0, 1], xy[:, 0] - xy[0, 0]


def measure(label: str, b) -> dict:
    """One run: cost, and the chassis motion for the error columns."""
    from icada.scenes.builder import run

    timing = timed(lambda: run(b, report=None))
    res = timing.value
    if not res.success:
        raise SystemExit(f"bench_vehicle_explicit: {label}: {res.message}")
    height, travel = chassis(b, res)
    c = res.counters
    return {"run": label, "cpu_s": timing.cpu, "nfev": c["nfev"], "steps": c["steps"],
            "rejected": c["n_rejected"], "newton": c["n_newton"],
            "h_mean": (res.t[-1] - res.t[0]) / c["steps"], "height": height, "travel": travel,
            "t": res.t}


def main(argv=None) -> int:
    """Run the reference and the three runs, print the table (and write JSON with ``--json``)."""
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--t-end", type=float, default=0.02)
    ap.add_argument("--damping", type=float, nargs=2, default=[3e5, 3e5])
    ap.add_argument("--rtol", type=float, default=1e-4)
    ap.add_argument("--order", type=int, default=4)
    args = ap.parse_args(argv)
    t_end = 0.004 if args.quick else args.t_end
    n_out = max(2, round(t_end / 2e-3))  # on HHT's 2 ms grid
    hht = {"method": "hht", "step": 2e-3, "alpha": -0.3, "newton": "full"}
    abm = {"method": "abm", "rtol": args.rtol, "atol": 1e-2 * args.rtol}
    ref = measure("reference hht 0.25 ms", scene_build({**hht, "step": 2.5e-4}, t_end, n_out))
    print(f"reference: {ref['cpu_s']:.0f} s CPU, {ref['nfev']} evaluations", flush=True)
    b_abm = scene_build(abm, t_end, n_out)
    omega = highest_frequency(b_abm)
    runs = [("hht (scene)", scene_build(hht, t_end, n_out)), ("abm", b_abm),
            ("abm damped", scene_build(abm, t_end, n_out, args.damping))]
    rows = []
    for label, b in runs:
        if b.method == "abm":
            b.options["order"] = args.order
        rows.append(measure(label, b))
        r = rows[-1]
        print(f"{label}: {r['cpu_s']:.0f} s CPU, {r['nfev']} evaluations", flush=True)
    base = next(r for r in rows if r["run"] == "abm")
    ref_height, ref_travel = ref["height"], ref["travel"]
    drop = float(np.abs(ref_height).max())  # the chassis's largest drop in the window [m]
    for r in [ref, *rows]:
        r["err_height"] = float(np.abs(r.pop("height") - ref_height).max())
        r["err_travel"] = float(np.abs(r.pop("travel") - ref_travel).max())
        r["saving"] = 1.0 - r["cpu_s"] / base["cpu_s"]
        r["h_omega"] = r["h_mean"] * omega if r["run"].startswith("abm") else float("nan")
        r.pop("t")
    print(f"half vehicle, settle 0–{t_end:g} s (load {load_average():.1f}); errors against HHT "
          f"h = 0.25 ms (drop {drop * 1e3:.2f} mm); ω_max = {omega:.3g} rad/s (linearised, "
          f"t = 0); links' damping ν = {args.damping[0]:g}, {args.damping[1]:g} Pa·s; thesis: "
          f"{THESIS_SAVING:.0%} saved against the undamped explicit Adams")
    print_table([ref, *rows],
                [("run", "run", "s"), ("cpu_s", "CPU s", ".1f"), ("nfev", "evaluations", "d"),
                 ("steps", "steps", "d"), ("rejected", "rejected", "d"),
                 ("newton", "Newton", "d"),
                 ("h_mean", "mean h s", ".3g"), ("h_omega", "h ω_max", ".2f"),
                 ("err_height", "height err m", ".2e"), ("err_travel", "travel err m", ".2e"),
                 ("saving", "CPU saved vs abm", ".0%")])
    write_json(args.json, {"rows": [ref, *rows], "t_end": t_end, "omega_max": omega,
                           "damping": args.damping, "rtol": args.rtol, "order": args.order,
                           "thesis_saving": THESIS_SAVING, "drop": drop},
               "bench_vehicle_explicit")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
