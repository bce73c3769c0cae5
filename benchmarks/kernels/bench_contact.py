"""Drive tangent parts: Kelvin–Voigt damping tangent and the BeltContact Jacobian, old vs new.

For each drive scene (samples/drives/*.toml) the system is built and run to a state with the belt
in contact and moving (``--t-state``, 0.01 s), then the parts of one fresh Newton tangent are
timed, the implementation of a git revision (``--old``, default ``25b5fea``, the commit before the
compiled contact kernel; ``d825b1e`` is the one before the damping tangent work; its
``solver/forces/continuum.py`` and ``solver/contact/belt.py`` (or, before the split,
``solver/contact.py``) loaded from ``git show`` into throw-away modules and bound to copies of the
same objects) alternated with the working tree:

* ``elastic``: ``Continuum.tangent`` (the reference the damping tangent is compared with);
* ``damping``: ``damping_stiffness(e, ė) + damping_matrix(e)`` (what ``AncfModel.tangent`` calls);
* ``damping force``: ``damping_forces`` (every residual);
* ``contact``: ``BeltContact.evaluate(..., jacobian=True)``;
* ``contact force``: ``BeltContact.evaluate`` without the Jacobian (every residual).

Times are medians of ``--repeats`` rounds of CPU time per call
(:func:`benchmarks.harness.cpu_per_call_interleaved`; run with ``OPENBLAS_NUM_THREADS=1``), printed
with the 1-min load average; the largest relative difference between old and new results is printed
too (round-off only). ``--runs`` also times whole scene runs (``icada.scenes.builder.run``)
over ``--t-end`` (new code only: the old one is the previous commit).
``--simulate`` times the CPU seconds of ``simulate`` alone (scene loaded with ``output.t_end =
--sim-t-end``, ``output.dt = --sim-dt``, then built), old and new contact alternated within each
of ``--run-repeats`` rounds (the old class bound to the built system's belt contacts), with the
largest relative difference of the final states.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_contact.py [--repeats 7] [--old REV]
        [--scenes belt_drive_c1 chain_drive belt_drive_planar] [--runs] [--t-end 0.02]
        [--simulate belt_drive_cable] [--sim-t-end 0.1] [--sim-dt 0.02] [--quick] [--json PATH]
"""

from __future__ import annotations

import copy
import subprocess
import sys
import types
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    ROOT,
    cpu_per_call_interleaved,
    load_average,
    parser,
    print_table,
    timed,
    write_json,
)

DRIVES = ROOT / "samples" / "drives"


def _old_module(rev: str, path: str, name: str) -> types.ModuleType:
    """Module ``name`` from the source of ``path`` at git revision ``rev``."""
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"], check=True,
                         capture_output=True, text=True).stdout
    mod = types.ModuleType(name)
    mod.__file__ = f"{rev}:{path}"
    sys.modules[name] = mod  # dataclasses resolve annotations through sys.modules
    exec(compile(src, mod.__file__, "exec"), mod.__dict__)
    return mod


def _rebind(obj, cls):
    """A shallow copy of ``obj`` whose methods are those of ``cls`` (same precomputed state)."""
    new = copy.copy(obj)
    new.__class__ = cls
    return new


def _median_cpu(fns, repeats: int, min_time: float = 0.05) -> list[float]:
    """Median CPU s per call of each function, the functions alternated within every round."""
    return cpu_per_call_interleaved(fns, repeats, min_time, reduce=np.median)


def _state(scene_name: str, t_state: float):
    """System and ``(t, q, v)`` after a short run of the scene."""
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    b = build(load_scene(DRIVES / f"{scene_name}.toml"))
    res = run(b, t_end=t_state, report=None)
    return b.model, (t_state, res.q[-1], res.v[-1])


def _rel(a, b) -> float:
    a = a.toarray() if hasattr(a, "toarray") else np.asarray(a)
    b = b.toarray() if hasattr(b, "toarray") else np.asarray(b)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _old_contact(rev: str) -> types.ModuleType:
    """The belt contact module at ``rev`` (``solver/contact/belt.py``, before the split of the
    contact kinds ``solver/contact.py``)."""
    try:
        return _old_module(rev, "solver/contact/belt.py", "_old_contact")
    except subprocess.CalledProcessError:
        return _old_module(rev, "solver/contact.py", "_old_contact")


def part_rows(scenes, rev: str, repeats: int, t_state: float) -> list[dict]:
    try:
        old_cont = _old_module(rev, "solver/forces/continuum.py", "_old_continuum")
    except RuntimeError:  # compiled (numba cannot cache code from git show): time it new only
        old_cont = None
    old_contact = _old_contact(rev)
    rows = []
    for name in scenes:
        rows += _scene_rows(name, old_cont, old_contact, repeats, t_state)
    return rows


def _scene_rows(name, old_cont, old_contact, repeats: int, t_state: float) -> list[dict]:
    from solver.contact import BeltContact

    system, (t, q, v) = _state(name, t_state)
    x, xd = system.expand(t, q, v)  # full coordinates
    view = system.view
    model = system.model
    contact = next(c for c in system.contacts if isinstance(c, BeltContact))
    qm, vm = x[system.mesh_slice], xd[system.mesh_slice]
    b, bd, _ = model._prescribed_fast(t)
    ee, ed = model._element_state(t, qm, vm, b, bd)
    e, edot = view.mesh_state(t, x, xd)
    om = contact.omegas(view, t, x, xd)
    cen = contact.centres(view, t, x, xd)
    el = model.elastic
    el_old = None if old_cont is None else _rebind(el, old_cont.Continuum)
    ct_old = _rebind(contact, old_contact.BeltContact)
    n_act = int((contact.evaluate(t, e, edot, om, centres=cen).pressure > 0).sum())
    cases = {
        "elastic": (lambda: el.tangent(ee), None),
        "damping": (lambda: (el.damping_stiffness(ee, ed), el.damping_matrix(ee)),
                    el_old and (lambda: (el_old.damping_stiffness(ee, ed),
                                         el_old.damping_matrix(ee)))),
        "damping force": (lambda: el.damping_forces(ee, ed),
                          el_old and (lambda: el_old.damping_forces(ee, ed))),
        "contact": (lambda: contact.evaluate(t, e, edot, om, jacobian=True, centres=cen),
                    lambda: ct_old.evaluate(t, e, edot, om, jacobian=True, centres=cen)),
        "contact force": (lambda: contact.evaluate(t, e, edot, om, centres=cen),
                          lambda: ct_old.evaluate(t, e, edot, om, centres=cen)),
    }
    rows = []
    for part, (new, old) in cases.items():
        fns = [new] if old is None else [old, new]
        ts = _median_cpu(fns, repeats)
        # None: the old code has no such part (the damping of a compiled old model): new only
        diff = None if old is None else _diff(part, new(), old())
        rows.append({
            "scene": name, "part": part, "n_elements": model.mesh.n_elements,
            "active_pairs": n_act,
            "old_ms": None if old is None else 1e3 * ts[0], "new_ms": 1e3 * ts[-1],
            "speedup": None if old is None else ts[0] / ts[-1], "max_rel_diff": diff,
            "load1": load_average(),
        })
    return rows


def run_rows(scenes, t_end: float, repeats: int) -> list[dict]:
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    rows = []
    for name in scenes:
        ts = []
        for _ in range(repeats):
            path = DRIVES / f"{name}.toml"
            ts.append(timed(lambda p=path: run(build(load_scene(p)), t_end=t_end,
                                               report=None)).cpu)
        rows.append({"scene": name, "t_end": t_end, "cpu_s": float(np.median(ts)),
                     "repeats": repeats, "load1": load_average()})
    return rows


def _diff(part: str, new, old) -> float:
    """Largest relative difference of a part's new and old results."""
    if part == "damping":
        return max(_rel(new[0], old[0]), _rel(new[1], old[1]))
    if part == "damping force":
        return _rel(new, old)
    fields = ("Q", "torque") if part == "contact force" else (
        "Q", "dQ_de", "dQ_dedot", "dQ_domega", "dtau_de", "dtau_dedot")
    return max(_rel(getattr(new, f), getattr(old, f)) for f in fields)


def sim_rows(scenes, rev: str, t_end: float, dt: float, repeats: int) -> list[dict]:
    """CPU s of ``simulate`` per scene, old (``rev``) and new belt contact alternated."""
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run
    from solver.contact import BeltContact

    old_cls = _old_contact(rev).BeltContact
    rows = []
    for name in scenes:
        ts, finals = {"old": [], "new": []}, {}
        for _ in range(repeats):
            for variant in ("old", "new"):
                b = build(load_scene(DRIVES / f"{name}.toml",
                                     {"output.t_end": t_end, "output.dt": dt}))
                if variant == "old":
                    for c in b.model.contacts:
                        if isinstance(c, BeltContact):
                            c.__class__ = old_cls
                out = timed(lambda b=b: run(b, report=None))
                ts[variant].append(out.cpu)
                finals[variant] = out.value.q[-1]
        rows.append({"scene": name, "t_end": t_end, "old_cpu_s": float(np.median(ts["old"])),
                     "new_cpu_s": float(np.median(ts["new"])),
                     "speedup": float(np.median(ts["old"]) / np.median(ts["new"])),
                     "max_rel_diff": _rel(finals["new"], finals["old"]), "repeats": repeats,
                     "load1": load_average()})
    return rows


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=7)
    ap.add_argument("--old", default="25b5fea", help="git revision of the old implementation")
    ap.add_argument("--scenes", nargs="+",
                    default=["belt_drive_c1", "chain_drive", "belt_drive_planar"])
    ap.add_argument("--t-state", type=float, default=0.01)
    ap.add_argument("--runs", action="store_true", help="also time whole scene runs")
    ap.add_argument("--t-end", type=float, default=0.02)
    ap.add_argument("--run-repeats", type=int, default=3)
    ap.add_argument("--simulate", nargs="*", default=None, metavar="SCENE",
                    help="time simulate alone, old vs new contact (default: belt_drive_cable)")
    ap.add_argument("--sim-t-end", type=float, default=0.1)
    ap.add_argument("--sim-dt", type=float, default=0.02)
    args = ap.parse_args(argv)
    if args.quick:
        args.scenes, args.repeats, args.t_state = ["belt_drive_planar"], 1, 0.002
    rows = part_rows(args.scenes, args.old, args.repeats, args.t_state)
    print_table(rows, [("scene", "scene", ""), ("part", "part", ""), ("n_elements", "n_el", "d"),
                       ("active_pairs", "pairs", "d"), ("old_ms", "old ms", ".3f"),
                       ("new_ms", "new ms", ".3f"), ("speedup", "speedup", ".2f"),
                       ("max_rel_diff", "max rel diff", ".1e"), ("load1", "load1", ".2f")])
    out = {"parts": rows}
    if args.runs:
        runs = run_rows(args.scenes, args.t_end, args.run_repeats)
        for r in runs:
            print(f"run {r['scene']:20} t_end {r['t_end']:.3g} s: {r['cpu_s']:.2f} CPU s "
                  f"(median of {r['repeats']}, load1 {r['load1']:.2f})")
        out["runs"] = runs
    if args.simulate is not None:
        sims = sim_rows(args.simulate or ["belt_drive_cable"], args.old, args.sim_t_end,
                        args.sim_dt, args.run_repeats)
        print_table(sims, [("scene", "scene", ""), ("t_end", "t_end s", ".3g"),
                           ("old_cpu_s", "old CPU s", ".3f"), ("new_cpu_s", "new CPU s", ".3f"),
                           ("speedup", "speedup", ".2f"), ("max_rel_diff", "max rel diff", ".1e"),
                           ("load1", "load1", ".2f")])
        out["simulate"] = sims
    write_json(args.json, out, "contact")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
