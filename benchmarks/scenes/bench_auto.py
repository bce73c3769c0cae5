"""``[integrator] method = "auto"`` against the benchmark-recommended setting, per scene.

For each verification scene (dynamics) and the README's chain_swing the scene is run twice:

* **auto**: the ``[integrator]`` table removed (HHT, step chosen by the pilot of
  icada.scenes.auto for ``--tolerance``); the wall time includes the pilot;
* **recommended**: the setting docs/benchmarks.md recommends for the scene (its summary table;
  chain_swing: the step the task notes it needs, 2.5e-4 s, with the scene's HHT α).

Both are compared with a reference run of the same scene (same mesh: the time error only) by
generalized-α (ρ∞ = 0.8, a different integrator) at ``1/--ref-factor`` (default 1/4) of the
smaller of the two steps. The
error is the auto error measure: the largest node distance over the outputs divided by the centre
line's length. Timings are medians of ``--repeats`` runs; the 1-min load average is printed with
them (the machine is shared).

    python benchmarks/scenes/bench_auto.py [--tolerance 1e-3] [--repeats 3] [--quick]
        [--json out.json]
        [--scenes flexible_pendulum,chain_swing] [--ref-factor 4]
"""

from __future__ import annotations

import copy
import statistics
import sys
from pathlib import Path

import tomllib

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import ROOT, load_average, parser, timed, write_json  # noqa: E402
from icada.scenes import parse_scene  # noqa: E402
from icada.scenes.auto import position_error  # noqa: E402
from icada.scenes.builder import build, run  # noqa: E402

#: scene name -> (file, t_end [s] or None for the scene's, recommended [integrator] table, source)
CASES = {
    "flexible_pendulum": (
        "samples/verification/flexible_pendulum.toml",
        None,
        {"method": "hht", "step": 4e-3},
        "benchmarks.md: hht h=0.004",
    ),
    "eight_link_chain_0.5s": (
        "samples/verification/eight_link_chain.toml",
        0.5,
        {"method": "genalpha", "rho_inf": 0.8, "step": 4e-3},
        "benchmarks.md: steps h=0.004 (genalpha)",
    ),
    "eight_link_chain": (
        "samples/verification/eight_link_chain.toml",
        None,
        {"method": "genalpha", "rho_inf": 0.8, "step": 4e-3},
        "benchmarks.md: steps h=0.004 (genalpha)",
    ),
    "eight_link_chain_stiff": (
        "samples/verification/eight_link_chain_stiff.toml",
        None,
        {"method": "genalpha", "rho_inf": 0.8, "step": 4e-3},
        "benchmarks.md: steps h=0.004 (genalpha)",
    ),
    "pendulum": (
        "samples/sweeps/pendulum.toml",
        None,
        {"method": "hht", "step": 5e-3, "alpha": -0.05},
        "benchmarks.md: hht h=0.005",
    ),
    "chain_swing": (
        "samples/chain_swing.toml",
        None,
        {"method": "hht", "step": 2.5e-4, "alpha": -0.05},
        "task note: h=2.5e-4",
    ),
}


def _doc(file: str, t_end: float | None, integrator: dict | None) -> dict:
    doc = tomllib.loads((ROOT / file).read_text(encoding="utf-8"))
    doc = copy.deepcopy(doc)
    if t_end is not None:
        doc["output"]["t_end"] = t_end
    doc.pop("integrator", None)
    if integrator is not None:
        doc["integrator"] = integrator
    return doc


def _timed(file: str, doc: dict, repeats: int):
    """Median wall time (build excluded, pilot included) and the last build and result."""
    times, out = [], None
    for _ in range(repeats):
        b = build(parse_scene(doc, ROOT / file))
        t = timed(lambda b=b: run(b, report=None))
        times.append(t.wall)
        out = (b, t.value)
    return statistics.median(times), out


def bench_case(name: str, tolerance: float, repeats: int, ref_factor: float = 4.0) -> dict:
    """One table row: auto and recommended runs against the fine reference."""
    file, t_end, recommended, source = CASES[name]
    auto_doc = _doc(file, t_end, {"method": "auto", "tolerance": tolerance})
    t_auto, (b_auto, r_auto) = _timed(file, auto_doc, repeats)
    t_rec, (b_rec, r_rec) = _timed(file, _doc(file, t_end, recommended), repeats)
    h_ref = min(b_auto.choice.h, recommended["step"]) / ref_factor
    ref_doc = _doc(file, t_end, {"method": "genalpha", "rho_inf": 0.8, "step": h_ref})
    t_ref, (_, r_ref) = _timed(file, ref_doc, 1)

    def error(r) -> float | None:
        if not r.success or not r_ref.success:
            return None
        return float(position_error(b_auto.mesh, r.q, r_ref.q).max())

    c = b_auto.choice
    return {
        "scene": name,
        "t_end": float(b_auto.scene.output.t_end),
        "tolerance": tolerance,
        "auto_h": c.h,
        "auto_limited_by": c.limited_by,
        "auto_predicted": c.predicted_error,
        "auto_order": c.order,
        "auto_error": error(r_auto),
        "auto_time": t_auto,
        "auto_pilot_time": c.wall_time,
        "auto_message": "" if r_auto.success else r_auto.message,
        "recommended": source,
        "recommended_h": recommended["step"],
        "recommended_error": error(r_rec),
        "recommended_time": t_rec,
        "recommended_message": "" if r_rec.success else r_rec.message,
        "reference_h": h_ref,
        "reference_time": t_ref,
    }


def _fmt(x, spec: str) -> str:
    return "failed" if x is None else format(x, spec)


def main(argv: list[str] | None = None) -> int:
    p = parser(__doc__, repeats=3)
    p.add_argument("--tolerance", type=float, default=1e-3)
    p.add_argument("--scenes", default=",".join(CASES))
    p.add_argument("--ref-factor", type=float, default=4.0, help="reference step divisor")
    args = p.parse_args(argv)
    if args.quick:
        args.scenes, args.repeats = "flexible_pendulum", 1
    rows = []
    for name in args.scenes.split(","):
        rows.append(bench_case(name, args.tolerance, args.repeats, args.ref_factor))
        print(f"# {name} done", file=sys.stderr, flush=True)
    print(
        f"tolerance {args.tolerance:g}, median of {args.repeats}, "
        f"1-min load average {load_average():.2f}"
    )
    print(
        "| scene | t_end [s] | auto h [s] (limited by) | auto error | auto time [s] (pilot) "
        "| recommended | error | time [s] |"
    )
    print("|---|---:|---|---:|---:|---|---:|---:|")
    for r in rows:
        print(
            f"| {r['scene']} | {r['t_end']:g} | {r['auto_h']:.3g} ({r['auto_limited_by']}) "
            f"| {_fmt(r['auto_error'], '.2e')} | {r['auto_time']:.3g} ({r['auto_pilot_time']:.2g}) "
            f"| {r['recommended']} | {_fmt(r['recommended_error'], '.2e')} "
            f"| {r['recommended_time']:.3g} |"
        )
    write_json(args.json, {"repeats": args.repeats, "rows": rows}, "auto")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
