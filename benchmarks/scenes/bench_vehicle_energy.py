"""Energy conservation of the half vehicle on its springs (docs/vehicle.md §6.1, issue 12).

Runs samples/vehicle/half_vehicle.toml made conservative by overrides (:func:`conservative`):
every contact's damping and friction off (``mu = 0``), the spring-dampers' dampings 0, the
sprocket locked to the chassis (its driver prescribes zero relative speed: a scleronomic
constraint, whose reaction torque does no work), HHT α = 0 (the trapezoidal rule), an output
every step. The vehicle falls from its design configuration onto its springs; the ``energy``
probe (kinetic + mesh strain + springs + contact penalty potentials + gravity) must stay
constant. Per step ``h`` it prints the largest ``|E(t) − E(0)|`` over the run over the peak
kinetic energy, the CPU time, steps and Newton iterations, and the observed order of that drift
with ``h``. Contact switching (a contact point or pin entering or leaving contact between two
outputs) is measured too: the share of the steps that switch, the share of ``Σ |ΔE_step|`` they
carry, and the largest cumulative energy change of the switching and of the smooth steps apart.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_energy.py [--t-end 1.0]
        [--steps 4e-3 2e-3 1e-3] [--quick] [--json PATH]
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
DRIVE = "sprocket_drive"  # the scene's sprocket driver (relative to the chassis)


def undamped(t_end: float, step: float) -> dict:
    """``load_scene`` overrides: every spring-damper's and contact's damping 0, HHT α = 0 and
    an output every ``step`` [s] to ``t_end`` [s] (friction and the drive as in the scene)."""
    doc = tomllib.loads(SCENE.read_text(encoding="utf-8"))
    over = {"output.t_end": t_end, "output.dt": step, "integrator.step": step,
            "integrator.alpha": 0.0}
    over.update({f"forces.{f}.damping": [0.0] for f, s in doc["forces"].items()
                 if s["type"] == "spring_damper"})
    over.update({f"contacts.{c}.damping": 0.0 for c in doc["contacts"]})
    return over


def conservative(t_end: float, step: float) -> dict:
    """:func:`undamped` with the friction off (``mu = 0`` on every contact) and the sprocket
    locked to the chassis (its driver at zero relative speed: no work)."""
    over = undamped(t_end, step)
    over.update({k.replace(".damping", ".mu"): 0.0 for k in over if k.startswith("contacts.")})
    over[f"drivers.{DRIVE}.velocity"] = 0.0
    return over


def contact_defects(system, res) -> dict:
    """Per contact, the energy the trapezoidal rule loses or gains on it in each step between
    outputs, and its active set per output.

    Over a step the rule makes the kinetic energy change by exactly the trapezoidal work
    ``½ (Q₀ + Q₁)·Δx`` of every force (constant mass matrix); a contact's share of
    ``E₁ − E₀`` is therefore its defect ``D = ΔV + ½ (Q₀ + Q₁)·Δx`` (``V`` its penalty
    potential). ``D = 0`` for a potential quadratic in the coordinates over the step (the ground:
    a plane, δ linear); a pair entering contact (δ₀ < 0 < δ₁) gives ``½ k dA δ₀ δ₁`` (loss), one
    leaving ``−½ k dA δ₀ δ₁`` (gain): the switching error, ``O(k (v_n h)²)`` per event.

    Returns ``{name: (D (n_out − 1,) [J], active (n_out, n_pairs) bool)}``."""
    out = {}
    states = [(t, *system.expand(t, q, v)) for t, q, v in zip(res.t, res.q, res.v, strict=True)]
    view = system.view  # one mesh: the contacts' view
    for item in system.contacts:
        V, Q, act = [], [], []
        for t, x, xd in states:
            V.append(item.energy(view, t, x)[0])
            f = np.zeros_like(x)
            item.add_forces(view, t, x, xd, f)
            Q.append(f)
            r = item.state(view, t, x, xd)  # pressure (belt, ground) or pin normal force
            load = r.pressure if hasattr(r, "pressure") else r.normal_force
            act.append(np.asarray(load).ravel() > 0)
        X, Q = np.array([s[1] for s in states]), np.array(Q)
        work = 0.5 * ((Q[1:] + Q[:-1]) * np.diff(X, axis=0)).sum(axis=1)
        out[item.name] = (np.diff(V) + work, np.array(act))
    return out


def split(E: np.ndarray, defects: dict, scale: float) -> dict:
    """The drift of ``E (n_out,)`` [J] split into the contacts' defects (the ground's apart)
    and the rest (mesh strain, springs, joints, Newton), each its largest cumulative value over
    ``scale`` [J]; with the share of steps in which some pair switches."""
    dE = np.diff(E)
    contacts = sum(d for d, _ in defects.values())
    ground = sum(d for name, (d, _) in defects.items() if "ground" in name)
    flips = sum((a[1:] != a[:-1]).sum(axis=1) for _, a in defects.values())

    def drift(x):
        return float(np.abs(np.cumsum(x)).max() / scale)

    return {"drift_contacts": drift(contacts), "drift_ground": drift(ground),
            "drift_each": {name: drift(d) for name, (d, _) in defects.items()},
            "drift_rest": drift(dE - contacts), "switch_steps": float((flips > 0).mean()),
            "flips_per_step": float(flips.mean())}


def measure(t_end: float, step: float) -> dict:
    """One conservative run at ``step``: the drift over the peak kinetic energy, its cost and
    the switching statistics."""
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(SCENE, conservative(t_end, step)))
    timing = timed(lambda: run(b, report=None))
    res = timing.value
    if not res.success:
        raise SystemExit(f"bench_vehicle_energy: h = {step:g} s: {res.message}")
    e = res.probes["energy"]  # kinetic, elastic, potential, total
    peak = float(e[:, 0].max())
    drift = np.abs(e[:, 3] - e[0, 3])
    row = {"step": step, "drift": float(drift.max() / peak), "t_max": float(res.t[drift.argmax()]),
           "end": float((e[-1, 3] - e[0, 3]) / peak), "peak_kinetic": peak,
           "cpu_s": timing.cpu, "steps": res.counters["steps"],
           "newton": res.counters["n_newton"]}
    row.update(split(e[:, 3], contact_defects(b.model, res), peak))
    return row


def orders(rows: list) -> None:
    """Observed order ``log(drift_i / drift_{i+1}) / log(h_i / h_{i+1})`` in place."""
    for a, b in zip(rows, rows[1:], strict=False):
        b["order"] = float(np.log(a["drift"] / b["drift"]) / np.log(a["step"] / b["step"]))


def main(argv=None) -> int:
    """Run every step, print the table (and write JSON with ``--json``)."""
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--steps", type=float, nargs="+", default=[4e-3, 2e-3, 1e-3])
    args = ap.parse_args(argv)
    t_end, steps = (0.02, [4e-3, 2e-3]) if args.quick else (args.t_end, sorted(args.steps)[::-1])
    rows = []
    for h in steps:  # each row as it comes (the finest steps take minutes)
        rows.append(measure(t_end, h))
        r = rows[-1]
        print(f"h = {h:g} s: drift {r['drift']:.3e}, {r['cpu_s']:.0f} s CPU", flush=True)
    orders(rows)
    print(f"half vehicle, conservative, {t_end:g} s (load {load_average():.1f}); drift = "
          "max |E(t) − E(0)| / peak kinetic energy")
    print_table(rows, [("step", "h s", "g"), ("drift", "drift", ".2e"), ("order", "order", ".2f"),
                       ("t_max", "at s", ".3f"), ("end", "E(end)−E(0)", ".2e"),
                       ("peak_kinetic", "peak T J", ".0f"), ("cpu_s", "CPU s", ".0f"),
                       ("steps", "steps", "d"), ("newton", "Newton", "d"),
                       ("switch_steps", "switching steps", ".2f"),
                       ("flips_per_step", "flips/step", ".1f"),
                       ("drift_contacts", "drift contacts", ".2e"),
                       ("drift_ground", "of it ground", ".2e"),
                       ("drift_rest", "drift rest", ".2e")])
    write_json(args.json, {"rows": rows, "t_end": t_end}, "bench_vehicle_energy")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
