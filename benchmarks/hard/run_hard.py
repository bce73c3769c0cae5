"""Long hard cases (issue 7) and the summary table of docs/stability.md.

Each case reaches a correct answer or must stop with a diagnosis naming the cause; the outcome is
classified by :func:`tests.hard.cases.run_doc` (``correct`` / ``diagnosed`` / ``wrong`` / ``nan``).
Usage::

    python benchmarks/hard/run_hard.py [--drift-steps 100000] [--doc docs/stability.md]
                                       [--json hard.json]
                                       [--only thin,locking,hht,rotation,drift,contact,chain]
                                       [--from-json part1.json part2.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmarks.harness import timed  # noqa: E402
from tests.hard.cases import base_doc, run_doc, thin_cantilever  # noqa: E402

MODELS = (
    "cable-eb",
    "simplified-eb",
    "elastic-line",
    "continuum",
    "continuum rule=522",
    "continuum rule=422",
)


def _row(case, setting, out, note=""):
    r = {
        "case": case,
        "setting": setting,
        "outcome": out.status,
        "error": None if not np.isfinite(out.error) else out.error,
        "time": out.time,
        "message": out.message if out.status != "correct" else "",
        "note": note,
    }
    print(
        f"{case:28s} {setting:44s} {out.status:9s} {out.error:10.3e} {out.time:8.2f} s "
        f"{r['message'][:70]}",
        flush=True,
    )
    return r


def thin() -> list[dict]:
    rows = []
    for s in (1e3, 1e4):
        for m in MODELS:
            doc, ref = thin_cantilever(s, m)
            rows.append(
                _row(
                    "thin beam PL²/EI = 1",
                    f"L/h = {s:g}, {m}, 8 el.",
                    run_doc(doc, "tip", ref, tol=1e-4 if "eb" in m else 1e-2),
                )
            )
    return rows


def locking() -> list[dict]:
    rows = []
    for nu, remedy in ((0.3, "none"), (0.3, "centreline"), (0.0, "none")):
        doc, ref = thin_cantilever(20, "continuum", k=1e-4, nu=nu, remedy=remedy, load_steps=1)
        rows.append(
            _row(
                "Poisson locking, L/h = 20",
                f"CM full, ν = {nu}, remedy {remedy}",
                run_doc(doc, "tip", ref, tol=1e-2),
            )
        )
    for m in ("continuum", "continuum rule=522", "continuum rule=422", "elastic-line"):
        doc, ref = thin_cantilever(100, m, k=1e-4, load_steps=1)
        rows.append(_row("shear locking, L/h = 100", f"{m}, ν = 0", run_doc(doc, "tip", ref, 1e-2)))
    return rows


def _pendulum(method: dict, t_end: float, n: int = 4, n_outputs: int = 11) -> dict:
    d = base_doc("pendulum")
    d["integrator"] = method
    d["geometry"]["n_elements"] = n
    d["output"] = {"t_end": t_end, "n_outputs": n_outputs}
    return d


def _energy_case(case, setting, doc, tol):
    """Outcome with error = largest change of total energy over the run divided by the energy
    exchanged (range of the potential energy or the largest kinetic energy, whichever is larger:
    with no gravity the potential is zero)."""
    from icada.scenes import parse_scene
    from icada.scenes.builder import build, run

    out = run_doc(doc, "energy", np.zeros(4), tol=np.inf, final_only=False, scale=1.0)
    if out.status != "correct":
        return _row(case, setting, out)
    E = run(build(parse_scene(doc, "hard.toml"))).probes["energy"]
    scale = max(float(np.ptp(E[:, 2])), float(np.max(E[:, 0])), 1e-300)
    gain = float(np.max(np.abs(E[:, 3] - E[0, 3])) / scale)
    return _row(
        case, setting, type(out)("correct" if gain <= tol else "wrong", gain, out.time, out.message)
    )


def hht() -> list[dict]:
    rows = []
    for h in (1e-3, 1e-2, 5e-2, 1e-1):
        doc = _pendulum({"method": "hht", "step": h, "alpha": -0.3}, 0.4)
        rows.append(_energy_case("HHT large steps (pendulum)", f"α = −0.3, h = {h:g} s", doc, 0.05))
    doc = _pendulum({"method": "RK45", "rtol": 1e-6, "atol": 1e-9}, 0.01)
    rows.append(_energy_case("explicit, stiff axial modes", "RK45 rtol 1e-6, 0.01 s", doc, 1e-3))
    return rows


def rotation() -> list[dict]:
    # Spinning pinned cable, no gravity, ω = 50 rad/s from an unstretched start: the energy is
    # conserved by the trapezoidal rule (α = 0).
    d = _pendulum({"method": "hht", "step": 1e-4, "alpha": 0.0}, 0.1, n=8)
    d.pop("gravity", None)
    d["initial"] = {"angular_velocity": 50.0}
    return [_energy_case("fast rotation", "ω = 50 rad/s (tip 50 m/s), h = 1e-4, 0.1 s", d, 1e-3)]


def drift(steps: int) -> list[dict]:
    h = 1e-4
    d = _pendulum({"method": "hht", "step": h, "alpha": 0.0}, steps * h, n=2, n_outputs=21)
    return [
        _energy_case("long run energy drift", f"{steps} steps, α = 0, h = {h:g}, 2 el.", d, 1e-3)
    ]


def contact() -> list[dict]:
    """Cable on a turning pulley (tests/hard/contact.py), k = 1e9 N/m³, 20 ms (sliding, then
    sticking for the slower pulleys): error = max |v − min(μ g t, U)| / U."""
    from tests.hard.contact import ContactRig, run_rig

    rigs = {
        "μ 1.2, c_t 1e6, U 1 m/s (slides)": ContactRig(mu=1.2, slope=1e6, speed=1.0),
        "μ 2, c_t 1e7, U 0.3 m/s (sticks at 15 ms)": ContactRig(mu=2.0, slope=1e7, speed=0.3),
        "μ 3, c_t 1e8, U 0.1 m/s (sticks at 3.4 ms)": ContactRig(mu=3.0, slope=1e8, speed=0.1),
    }
    runs = [("hht", {"h": h}) for h in (1e-4, 1e-3, 5e-3, 1e-2)]
    runs += [("genalpha", {"h": h, "rho_inf": 0.8}) for h in (1e-3, 5e-3)]
    runs += [(m, {"rtol": 1e-5, "atol": 1e-8}) for m in ("RK45", "DOP853", "adams")]
    rows = []
    for name, rig in rigs.items():
        for method, opts in runs:
            out = run_rig(rig, method, 0.02, n_outputs=11, budget=20_000, **opts)
            setting = f"{name}, {method} " + ", ".join(f"{k} {v:g}" for k, v in opts.items())
            rows.append(_row("stiff contact, friction", setting, out))
    out = run_rig(
        rigs["μ 1.2, c_t 1e6, U 1 m/s (slides)"],
        "RK45",
        5e-4,
        budget=20_000,
        tol=1e-3,
        rtol=1e-6,
        atol=1e-9,
    )
    rows.append(_row("stiff contact, friction", "μ 1.2 slides, RK45 rtol 1e-6, 0.5 ms only", out))
    return rows


def chain() -> list[dict]:
    """Parallelogram four-bar as a closed ANCF ring (tests/hard/chain.py) through the aligned
    configurations, against Newton continuation in minimal coordinates. Error: largest distance
    of the rocker pin from the parallelogram position B + (d, 0) [m] / a."""
    from solver.simulate import simulate
    from tests.hard.cases import Outcome
    from tests.hard.chain import FourBar, build, rigid_position_analysis

    rows = []
    # the ring is flexible: its rocker pin leaves the rigid parallelogram position by the elastic
    # bending, largest at the aligned configurations (the rigid structure has its bifurcation
    # mode there) and ∝ 1/E (the 100x stiffer rows); tolerance 5e-3 a
    cases = [
        (np.pi, 0.5, 2.07e11, m, h) for m, h in (("hht", 1e-3), ("hht", 1e-2), ("genalpha", 1e-3))
    ]
    cases += [
        (4 * np.pi, 2.0, 2.07e11, m, h)
        for m, h in (("hht", 1e-3), ("hht", 1e-2), ("genalpha", 1e-3))
    ]
    cases += [(4 * np.pi, 2.0, 2.07e13, m, 1e-3) for m in ("hht", "genalpha")]
    for sweep, T, E, method, h in cases:
        fb = FourBar(sweep=sweep, duration=T, E=E)
        model, probes = build(fb)
        ts = np.linspace(0.0, T, 81)
        t = timed(
            lambda model=model, T=T, method=method, ts=ts, probes=probes, h=h: simulate(
                model, (0.0, T), model.mesh.q0, None, method=method, output_times=ts,
                probes=probes, h=h,
            )
        )
        res, dt = t.value, t.wall
        if not res.success:
            out = Outcome("diagnosed", np.nan, dt, res.message)
        else:
            err = np.linalg.norm(res.probes["C"] - (fb.crank_pin(res.t) + [fb.d, 0.0]), axis=1)
            gap = float(res.probes["pin_gap"].max())
            worst = float(fb.theta(res.t[np.argmax(err)]) / np.pi)
            e = float(err.max() / fb.a)
            out = Outcome(
                "correct" if e < 5e-3 and gap == 0 else "wrong",
                e,
                dt,
                f"pin gap {gap:.1e} m; largest at θ = {worst:.3f} π",
            )
        setting = f"ANCF ring, {int(sweep / np.pi)} aligned passes, E = {E:.3g}, {method} h = {h:g}"
        rows.append(_row("closed-loop chain (§4.7)", setting, out, out.message))
    for n in (100, 101, 1000):
        th2 = np.linspace(0.5 * np.pi, 1.5 * np.pi, n)
        fb = FourBar()
        t = timed(lambda fb=fb, th2=th2: rigid_position_analysis(fb, th2))
        (th3, _, status), dt = t.value, t.wall
        C = fb.a * np.stack([np.cos(th2), np.sin(th2)], 1)
        C = C + fb.d * np.stack([np.cos(th3), np.sin(th3)], 1)
        err = float(
            np.linalg.norm(
                C
                - (
                    fb.crank_pin(0) * 0
                    + fb.a * np.stack([np.cos(th2), np.sin(th2)], 1)
                    + [fb.d, 0.0]
                ),
                axis=1,
            ).max()
            / fb.a
        )
        jump = th2[np.argmax(np.abs(th3) > 1e-6)] if np.any(np.abs(th3) > 1e-6) else np.nan
        note = f"Newton status {status!r}; θ₃ leaves 0 at θ₂ = {jump:.4f} rad (branch jump)"
        out = Outcome("correct" if err < 1e-3 else "wrong", err, dt, note)
        rows.append(
            _row(
                "closed-loop chain (§4.7)",
                f"rigid minimal coords, Newton continuation, {n} crank steps",
                out,
                note,
            )
        )
    return rows


HEADER = """# Stability and hard cases

Generated by `python benchmarks/hard/run_hard.py` ({date}); the quick cases run in `tests/hard`.
Outcome: **correct** (error within the case's tolerance), **diagnosed** (stopped with a message
naming the cause), **wrong** (finished with a wrong answer and no diagnosis: a defect),
**nan** (non-finite values: never acceptable). Errors are relative: tip displacement against the
extensible elastica of the cable law (thin beams, locking), or the largest change of total energy
over the run divided by the energy exchanged (range of the potential or largest kinetic
energy; energy cases; the HHT rows with α = −0.3 lose energy by design and are accepted up to 5 %,
a gain would be wrong). Times are wall times on a shared 2-core machine.

| case | setting | outcome | error | time [s] | diagnosis / note |
|---|---|---|---:|---:|---|
"""

FOOTER = """
## Geometry extremes (tests/hard/test_hard_quick.py)

| case | setting | outcome |
|---|---|---|
| unit scale | `samples/chain.step` (m) vs `samples/chain_mm.step` (mm) | correct: same mesh to 1e-9 |
| NURBS weight near zero | w = 1e-3, 1e-8, 1e-14 | evaluation exact (apex w/(1+w)); conversion refuses with "a rational (NURBS) curve has no exact cubic ANCF mesh; give a tolerance"; w = 0 refused by the curve |
| nearly coincident knots | gap 1e-6 | diagnosed: "joint c1 C2: the reference configuration does not satisfy it" |
| nearly coincident knots | gap 1e-12, 0 | correct: finite mesh, positive sizes |
| degenerate control polygon | 4 equal points | diagnosed: "no tangent at u = 0" (one line, no warning) |
| stacked end control points | P0 = P1 | diagnosed: "no tangent at u = 0" (a zero end gradient has no ANCF frame) |

## Findings

* **Thin beams: locking, diagnosed.** The static load stepping accepts an increment at the
  residual's round-off floor (energy of the Newton correction) and lets a good Newton step raise
  the residual up to the stiffness ratio 12 (l/h)² (solver/integrators/static.py), so the thin
  rows no longer end in "Newton did not converge": the thin cable (L/h = 1e4) needs 52 instead
  of 921 Newton iterations. What remains is real: the fully parameterised beams (continuum rules,
  elastic line) lock through the transverse normal strain of their linear r_y
  (curvature–thickness locking; the shear share is only 5e-5), and scenes stop them with a
  "locking" diagnosis naming the energy share (L/h = 1e3: 34 % / 9 % / 0.9 % / 0.06 % at 8 / 16 /
  32 / 64 elements against tip errors 0.50 / 0.15 / 0.016 / 1.0e-3). The exact-strain cable
  keeps 2.6e-3 / 3.4e-3 of membrane locking at 8 elements (converging under refinement,
  tests/hard/test_hard_quick.py), which an energy share cannot tell from real tension: not
  diagnosed. Reproduce: `python benchmarks/hard/run_hard.py --only thin`.
* **Poisson locking** is reproduced (9.2 % too stiff at ν = 0.3, the planar factor 0.91 of the
  shared ancf-reference, quick table #6) and removed by `poisson_remedy = "centreline"` (2.3e-3, the ν = 0 value
  2.7e-3). No shear locking of the continuum rules at L/h = 100 in the linear range (3.9e-3, the
  shear-flexibility difference to the Euler–Bernoulli reference).
* **Large HHT steps** up to 100× the scene step (0.1 s, far beyond the axial period) stay
  bounded and only dissipate; the trapezoidal rule (α = 0) conserves energy to 1.1e-7 over 10⁵
  steps, and a spinning cable at ω = 50 rad/s to 2.4e-5 (peak radial stretch 6.4e-3 m in the first 0.02 s, twice the
  static centrifugal elongation ρω²L³/3E = 3.3e-3 m, as for a suddenly applied load).

## Stiff contact and high friction (tests/hard/test_hard_contact.py)

Rig (`tests/hard/contact.py`): a 0.1 m cable (2 elements, 1 cm square, E = 1 GPa, ρ = 1000) on
top of a pulley of R = 10 m whose surface moves at U, pressed by gravity, k = 1e9 N/m³ (contact
period 2π/√(k w/ρA) = 0.63 ms), started on its static penetration ρAg/(kw) along the arc.
Reference: Coulomb sliding then sticking, v(t) = min(μ g t, U); error max |v − v_ref| / U.

* **Implicit** (HHT α = −0.3, generalized-α ρ∞ = 0.8) reach the answer to 3e-5 (sliding) and
  2e-4 / 5e-6 (sticking) with steps from 0.16x to 16x the contact period, including the
  steepest law (μ = 3, c_t = 1e8 N·s/m³) at h = 5 and 10 ms. There Newton used to cycle between
  two states of equal residual at the stick transition (t = U/μg = 3.4 ms; the tanh's transition
  width in slip speed, μ p / c_t = 2.9e-6 m/s, is below the velocity change of even the smallest
  step) and stopped with "Newton did not converge"; the non-monotone line search of
  solver/integrators/generalized_alpha.py now shortens an update that does not lower ‖F‖₂ below
  the last two iterates, and the run ends within 1.5e-5 U of the h = 1e-4 run. A Newton starved
  of iterations (newton_max_iter = 2) still stops with a diagnosis naming the stick time.
* **Explicit** (RK45, DOP853, VODE Adams) are stable but creep at their stability limit
  (~3 µs steps, set by the cable's axial modes and the friction slope): correct on a 0.5 ms run,
  and over 20 ms they exhaust a budget of force evaluations and stop with a message naming the
  time. The harness sets a small budget (20 000); the scipy adapters have their own
  (`max_evaluations`, default 500 000: "explicit stability limit … (N force evaluations …)").
* No row records a non-finite value.

## Closed-loop chain (tests/hard/test_hard_chain.py, thesis §4.7)

A parallelogram four-bar (crank = rocker = 0.5 m, coupler = ground = 1 m) meshed as one ring of
8 cable elements (steel, 2 cm square), pins at the corners and a pin closing the ring on itself;
ground corners and the crank pin prescribed (crank θ = π/2 → π/2 + sweep, smooth start/stop).
At θ = kπ all links lie on one line: the minimal-coordinate loop-closure Jacobian has
det = −d a sin θ₂ and cond ≈ 2.5/|θ₂ − π| (→ 2e16 at π).

* **ANCF ring**: the pins and prescribed nodes are linear and eliminated once (B 48 × 34, full
  rank, constant), M̄ = BᵀMB is constant (cond 1.27e4), the pin gap is exactly 0 throughout, and
  the HHT iteration matrix M̄ + βh²K stays well conditioned through the aligned configuration
  (4.6e4 → 8.2e4 at θ = π). The rocker pin follows the parallelogram branch within 1.4e-4 a
  (one pass) and 2e-3 a (four passes, 2 s); the deviation is elastic bending, largest at the
  aligned configurations, and falls ∝ 1/E (E ×100: 3.5e-5 a).
* **Rigid minimal coordinates**: Newton continuation of (θ₃, θ₄) reports success at every crank
  step but leaves the parallelogram branch just past θ₂ = π (anti-parallelogram or a wound
  solution): the rocker pin ends 1.79 a away — wrong *without* a diagnosis; it needs branch
  tracking (special handling) at the singular configuration, the ANCF model does not.
* Solver defect found on the way and fixed: a `PrescribedMotion` on a node pin-joined to another
  copy used to move only that copy (the pin opened); the prescribed values now reach every
  coordinate joined to them, b(t) = b + G (p(t) − p0)
  (`tests/hard/test_hard_chain.py::test_prescribed_motion_reaches_pinned_copy`).

## Long chains (tests/test_newton_roundoff.py)

The elastic forces of a chain cancel terms of size E·A·|r|/l down to the gravity load, so the
HHT residual has a round-off floor that grows like n² with the links (relative to the Newton
test's scale: 1.5e-9 at 16, 7.5e-9 at 32, 3.3e-8 at 64, 1.5e-7 at 128 links) and passes the
default newton_tol = 1e-8 at about 64 links. Newton then stalled at the floor until its
iteration limit: a pinned 128-link simplified-EB chain collapsed its step after 2104 halvings
(199 s for 11 ms simulated), a 64-link pinned chain too. A fresh-matrix Newton update that no
longer halves the residual while it is below `roundoff_tol` = 1e-5 of the scale is now
accepted as converged: 3.0–3.7 iterations per step, no halving, 0.3 s (c1 and pinned, 32–128
links, simplified EB and CM full); the states agree with a run converged above the floor
(newton_tol = 1e-6) to 1e-8 of the motion.
"""

#: Sections of the document from this heading on are hand-written and kept on regeneration.
KEEP = "## Thin beams"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drift-steps", type=int, default=100_000)
    ap.add_argument("--only", default="thin,locking,hht,rotation,drift,contact,chain")
    ap.add_argument("--doc", default=str(ROOT / "docs" / "stability.md"))
    ap.add_argument("--json", default=None)
    ap.add_argument(
        "--from-json",
        nargs="*",
        default=None,
        help="build the document from rows saved by earlier --json runs, in order",
    )
    args = ap.parse_args(argv)
    groups = {
        "thin": thin,
        "locking": locking,
        "hht": hht,
        "rotation": rotation,
        "drift": lambda: drift(args.drift_steps),
        "contact": contact,
        "chain": chain,
    }
    rows = []
    if args.from_json:
        for path in args.from_json:
            rows += json.loads(Path(path).read_text())
    else:
        for name in args.only.split(","):
            rows += groups[name]()
    lines = [HEADER.format(date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()))]
    for r in rows:
        err = "—" if r["error"] is None else f"{r['error']:.2e}"
        msg = (r["message"] or r["note"]).replace("|", "/")[:160]
        lines.append(
            f"| {r['case']} | {r['setting']} | {r['outcome']} | {err} | {r['time']:.3g} | {msg} |\n"
        )
    doc = Path(args.doc)
    old = doc.read_text(encoding="utf-8") if doc.exists() else ""
    kept = old[old.index(KEEP) :] if KEEP in old else ""  # hand-written sections
    doc.write_text("".join(lines) + FOOTER + ("\n" + kept if kept else ""), encoding="utf-8")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
