"""Thesis Table III on the planar half vehicle: every force model the vehicle accepts, timed.

The thesis (§5.4, Table III) times whole runs of the 3-D tracked vehicle with five elastic force
models, relative to its simplified Euler–Bernoulli model (EB 1 : elastic line 37 : continuum
mechanics 128 : CM 522 57 : CM 422 47), and shows that the axial strain along the right chain at
5 s agrees between them (Figs. 57, 61). Here the same comparison on the planar half vehicle of
samples/vehicle/half_vehicle.toml (64 planar links, closed loop, sprocket teeth, wheels on belt
contacts, HHT h = 2 ms), one row per force model / element / Gauss rule it accepts:

* ``cable-eb`` on cable2d (the scene's model; exact axial strain and curvature, thesis
  Eq. 4.8–4.10) stands for the thesis's EB: the thesis's EB is the *simplified* model with
  constant stiffness matrices (§4.6, ``simplified-eb``), which the solver refuses on this mesh
  because the links on the arcs are curved at rest (docs/vehicle.md §2.3); its kernel is timed on
  the links' chords instead (same element, same state; cost only, the forces are not the
  vehicle's);
* ``elastic-line`` on beam2d with 7 axial points (EL, as in Table III) and with the solver's 5;
* ``continuum`` on beam2d with the rules full / 522 / 422: 5×3 / 5×2 / 4×2 points in the plane
  (the thesis's 5×3×3 / 5×2×2 / 4×2×2 without the z direction);
* ``neo-hookean`` on beam2d with the same three rules (no thesis label).

``--vehicle 3d``: the same on the full vehicle in 3-D (docs/vehicle.md §9.5), both tracks of
128 links: ``cable3d-eb`` (samples/vehicle/full_vehicle_3d.toml, cable3d + eb_pin; its
``simplified-eb`` kernel on the chords) against every force model of the fully parameterised
links (full_vehicle_3d_beam.toml, beam3d + spatial_pin): ``beam3d-el-7``, ``beam3d-el-5``,
``beam3d-cm-full``, ``-522``, ``-422`` (the thesis's 5×3×3 / 5×2×2 / 4×2×2) and
``beam3d-nh-422``; the force model is set on both parts, the strains are those of both tracks.

The beam2d mesh is ``icada convert track.step --links 64 --link-joint pin --element beam2d
--tol 1e-3`` with the scene's link section (Python API, as make_vehicle.write_mesh writes the
cable mesh), written to a temporary folder; the scene is changed only through ``load_scene``
overrides (``geometry.file``, ``element.type``, ``force.*``, ``output.t_end``).

Measured:

* ``runs``: the scene from rest for ``--t-end`` (default 0.2 s, the settle's first 100 steps) per
  model: CPU and wall time, steps, Newton iterations, residual and tangent calls, the CPU time
  spent inside the elastic force model's calls (forces, tangent, energy) and its share of the
  run; the axial strain at the 64 link middles at the end against the cable-eb run (largest and
  RMS difference, also relative to the mean |strain|);
* ``kernels``: CPU µs of one elastic force call, one tangent call and both (a Newton iteration's
  element work) of the 64 links, on each model's state at the end of its own run (with
  ``--no-run`` on the reference state: the compiled kernels do the same arithmetic for any
  state, so the cost per call does not depend on it), round-robin over the models, least of
  ``--repeats``; ratios against cable-eb and against simplified-eb beside the thesis's.

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/scenes/bench_vehicle_force_models.py [--t-end 0.2]
        [--models all|cable-eb,continuum-full,...] [--no-run] [--repeats 5] [--quick] [--json PATH]
        [--vehicle planar|3d]
"""

from __future__ import annotations

import inspect
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    ROOT,
    cpu_per_call_interleaved,
    load_average,
    parser,
    print_table,
    single_blas_thread,
    timed,
    write_json,
)
from benchmarks.scenes.bench_table3 import THESIS, THESIS_POINTS  # noqa: E402

sys.path.insert(0, str(ROOT / "samples" / "vehicle"))

__all__ = ["COMBOS", "COMBOS_3D", "beam_mesh", "chord_simplified_eb", "kernel_rows", "main",
           "run_combo"]

SCENE = ROOT / "samples" / "vehicle" / "half_vehicle.toml"
#: The full vehicle in 3-D: cable3d + eb_pin links, beam3d + spatial_pin links (docs/vehicle.md §9)
SCENES_3D = {"cable3d": ROOT / "samples" / "vehicle" / "full_vehicle_3d.toml",
             "beam3d": ROOT / "samples" / "vehicle" / "full_vehicle_3d_beam.toml"}
#: The elastic force model's calls timed inside a run (whatever of them the model has).
ELASTIC_CALLS = ("forces", "tangent", "tangents", "energy", "damping_forces", "damping_matrix",
                 "damping_stiffness")
#: A contact item's calls timed inside a run (solver.multibody's item protocol).
CONTACT_CALLS = ("add_forces", "add_tangent_parts", "add_dense_tangent")
#: name -> (scene force model, element, extra [force] keys, Table III row (a key of
#: bench_table3.THESIS) or None, label, run by default).
COMBOS = {
    "cable-eb": ("cable-eb", "cable2d", {}, "simplified EB", "EB: exact EB (the scene's)", True),
    "simplified-eb": ("simplified-eb", "cable2d", {}, "simplified EB", "EB §4.6 (refused)", True),
    "elastic-line-7": ("elastic-line", "beam2d", {"n_gauss": 7}, "elastic line", "EL", True),
    "elastic-line-5": ("elastic-line", "beam2d", {}, None, "- (EL, 5 points)", False),
    "continuum-full": ("continuum", "beam2d", {"rule": "full"}, "CM full", "CM", True),
    "continuum-522": ("continuum", "beam2d", {"rule": "522"}, "CM 522", "CM522", True),
    "continuum-422": ("continuum", "beam2d", {"rule": "422"}, "CM 422", "CM422", True),
    "neo-hookean-full": ("neo-hookean", "beam2d", {"rule": "full"}, None, "-", True),
    "neo-hookean-522": ("neo-hookean", "beam2d", {"rule": "522"}, None, "-", False),
    "neo-hookean-422": ("neo-hookean", "beam2d", {"rule": "422"}, None, "-", False),
}
#: The same for the full vehicle in 3-D (``--vehicle 3d``): cable3d against the beam3d models.
COMBOS_3D = {
    "cable3d-eb": ("cable-eb", "cable3d", {}, "simplified EB", "EB: exact EB, cable3d + eb_pin",
                   True),
    "simplified-eb-3d": ("simplified-eb", "cable3d", {}, "simplified EB", "EB §4.6 (refused)",
                         True),
    "beam3d-el-7": ("elastic-line", "beam3d", {"n_gauss": 7}, "elastic line", "EL", True),
    "beam3d-el-5": ("elastic-line", "beam3d", {}, None, "- (EL, 5 points)", False),
    "beam3d-cm-full": ("continuum", "beam3d", {"rule": "full"}, "CM full", "CM", True),
    "beam3d-cm-522": ("continuum", "beam3d", {"rule": "522"}, "CM 522", "CM522", True),
    "beam3d-cm-422": ("continuum", "beam3d", {"rule": "422"}, "CM 422",
                      "CM422 (the beam scene's)", True),
    "beam3d-nh-422": ("neo-hookean", "beam3d", {"rule": "422"}, None, "-", True),
}
ALL = {**COMBOS, **COMBOS_3D}
#: The reference model of each study (ratios, strain differences) and its simplified EB.
BASES = {"planar": ("cable-eb", "simplified-eb"), "3d": ("cable3d-eb", "simplified-eb-3d")}


def beam_mesh(folder: Path) -> Path:
    """The 64 pinned links as beam2d elements with the scene's section, in ``folder``."""
    import make_track as mt
    import make_vehicle as mv

    from icada.conversion import convert
    from icada.io import read
    from solver.elements import Section

    conv = convert(read(str(SCENE.parent / "track.step")), element="beam2d", tol=1e-3,
                   links=mt.N_LINKS, link_joint="pin",
                   section=Section.rectangle(mv.WIDTH, mv.HEIGHT))
    path = folder / "track_links_beam2d.h5"
    conv.mesh.save(str(path))
    return path


def _scene(name: str) -> Path:
    element = ALL[name][1]
    return SCENES_3D[element] if element in SCENES_3D else SCENE


def _overrides(name: str, beam: Path, t_end: float) -> dict:
    model, element, extra, *_ = ALL[name]
    ov = {"output.t_end": t_end, "output.dt": min(0.01, t_end)}
    if element in SCENES_3D:  # the [force] table of both tracks replaced
        return {**ov, "force": {"model": model, **extra},
                "parts.right.force": {"model": model, **extra}}
    ov.update({"force.model": model, **{f"force.{k}": v for k, v in extra.items()}})
    if element != "cable2d":
        ov.update({"geometry.file": str(beam), "element.type": element})
    return ov


def _parts(b) -> list:
    """The built scene's flexible parts (AncfModel), the first part first."""
    return list(b.model.models)


def _points(name: str, force) -> str:
    """Integration points x y of the model as built (Table III's columns, planar)."""
    from solver.forces import RULES

    model, _, extra, *_ = ALL[name]
    if model in ("continuum", "neo-hookean"):
        return " ".join(map(str, RULES[extra.get("rule", "full")][force.element.dim]))
    if model == "simplified-eb":
        return "- -"
    n = extra.get("n_gauss", inspect.signature(type(force)).parameters["n_gauss"].default)
    return f"{n} -"


def _instrument(obj, box: list[float], calls: tuple[str, ...] = ELASTIC_CALLS) -> None:
    """Wrap ``calls`` of ``obj`` on the instance so their CPU time adds up in ``box[0]``."""
    for call in calls:
        fn = getattr(obj, call, None)
        if fn is None:
            continue

        def timed_call(*args, _fn=fn, **kw):
            tm = timed(lambda: _fn(*args, **kw))
            box[0] += tm.cpu
            return tm.value

        setattr(obj, call, timed_call)


def _mesh_states(b, t: float, q: np.ndarray) -> list[np.ndarray]:
    """Mesh coordinates ``(n_coordinates,)`` of every part at the reduced state ``q``, ``t``."""
    system = b.model
    x, _ = system.expand(t, q, np.zeros_like(q))
    return [m.coordinates(t, x[sl])[0] for m, sl in zip(system.models, system.mesh_slices,
                                                         strict=True)]


def _element_states(b, t: float, q: np.ndarray) -> list[np.ndarray]:
    """Element coordinates ``(64, n_coords)`` of every part (a track each)."""
    return [e[m.mesh.dof_map] for m, e in zip(_parts(b), _mesh_states(b, t, q), strict=True)]


def _strains(b, t: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial Green strain at the link middles of every part ``(64 n_parts,)`` and the middles
    in the chassis frame ``(64 n_parts, 2)`` [m]."""
    import vehicle_results as vr

    x, _ = b.model.expand(t, q, np.zeros_like(q))
    pose = x[b.model.body_index["chassis"]]
    design = b.scene.system.bodies["chassis"]["position"]
    eps, mids = [], []
    for m, e in zip(_parts(b), _mesh_states(b, t, q), strict=True):
        strain, mid = vr._strain_and_middles(m.mesh, e)
        eps.append(strain)
        mids.append(vr.to_chassis(mid[:, :2], pose, design))
    return np.concatenate(eps), np.concatenate(mids)


def run_combo(name: str, beam: Path, t_end: float) -> dict:
    """Build and run the scene with one force model; the measured row (failures as measured).

    Returns a dict with ``status`` ("ok", "refused" when the scene cannot be built, "failed" when
    the run stops early, with ``message``), the work, the elastic CPU share and, when built, the
    build ``b`` and the end state (``t``, ``q``) under the keys ``_b``, ``_t``, ``_q``.
    """
    from icada.errors import IcadaError
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    row = {"combo": name, "thesis": ALL[name][4]}
    try:
        b = build(load_scene(_scene(name), _overrides(name, beam, t_end)))
    except IcadaError as exc:
        return {**row, "status": "refused", "message": str(exc).split(": ", 1)[-1]}
    row["points"] = _points(name, _parts(b)[0].elastic)
    box, contact = [0.0], [0.0]
    for ancf, ee0 in zip(_parts(b), _element_states(b, 0.0, b.q0), strict=True):
        for call in ("forces", "tangent", "energy"):  # load the compiled kernels, untimed
            getattr(ancf.elastic, call)(ee0)
        _instrument(ancf.elastic, box)
    for item in b.model.contacts:
        _instrument(item, contact, CONTACT_CALLS)
    try:
        tm = timed(lambda: run(b, report=None))
    except Exception as exc:  # noqa: BLE001  (a solver failure is a measured outcome)
        return {**row, "status": "failed", "message": f"{type(exc).__name__}: {exc}", "_b": b,
                "_t": 0.0, "_q": b.q0}
    res, c = tm.value, tm.value.counters
    ok = res.status == 0
    row.update({"status": "ok" if ok else "failed", "message": "" if ok else res.message,
                "t_reached": float(res.t[-1]), "cpu_s": tm.cpu, "wall_s": tm.wall,
                "steps": c["steps"], "newton": c["n_newton"], "residuals": c["nfev"],
                "tangents": c["njev"], "rejected": c["n_rejected"], "elastic_cpu_s": box[0],
                "elastic_share": box[0] / tm.cpu, "contact_cpu_s": contact[0],
                "contact_share": contact[0] / tm.cpu,
                "load_1min": load_average(), "_b": b, "_t": float(res.t[-1]), "_q": res.q[-1]})
    row["strain"], row["middles"] = _strains(b, row["_t"], row["_q"])
    return row


def _compare(rows: list[dict], base: str = "cable-eb") -> None:
    """Strain at the end against the ``base`` run, in place: largest / RMS |Δε|, relative to the
    mean |ε| of the base, and the largest distance of the link middles [mm]."""
    ref = next((r for r in rows if r["combo"] == base and "strain" in r), None)
    if ref is None:
        return
    eb = next(r for r in rows if r["combo"] == base)
    scale = float(np.mean(np.abs(ref["strain"])))
    for r in rows:
        if "cpu_s" in r:
            r["cpu_ratio"] = r["cpu_s"] / eb["cpu_s"]
        if "strain" not in r or abs(r["_t"] - ref["_t"]) > 1e-9:
            continue
        d = r["strain"] - ref["strain"]
        r.update({"worst_link": int(np.argmax(np.abs(d))),
                  "mean_strain": float(np.mean(r["strain"])),
                  "max_dstrain": float(np.abs(d).max()),
                  "rms_dstrain": float(np.sqrt(np.mean(d**2))),
                  "max_rel": float(np.abs(d).max()) / scale,
                  "rms_rel": float(np.sqrt(np.mean(d**2))) / scale,
                  "max_dmid_mm": 1e3 * float(np.linalg.norm(r["middles"] - ref["middles"],
                                                            axis=1).max())})


def chord_simplified_eb(mesh, ancf):
    """SimplifiedEB on the cable links' chords of one part (``Mesh``, ``AncfModel``; cost
    proxy: the solver refuses curved links).

    Each link's reference keeps its pins and gets the chord ``(r_B − r_A)/l`` as both end
    gradients, ``l`` the link's size (so the reference is straight, parameterised over ``l``).
    """
    from solver.forces import SimplifiedEB

    el = mesh.element
    ref = mesh.element_coordinates()  # (n_el, n_coords): per node r, r_x
    e0 = ref.reshape(mesh.n_elements, el.n_nodes, -1, el.dim).copy()
    chord = (e0[:, 1, 0] - e0[:, 0, 0]) / mesh.sizes[:, None]
    e0[:, :, 1] = chord[:, None]
    return SimplifiedEB(el, mesh.sizes, e0.reshape(ref.shape), ancf.material, el.section)


def kernel_rows(rows: list[dict], repeats: int, min_time: float,
                bases: tuple[str, str] = BASES["planar"]) -> list[dict]:
    """CPU µs per force, tangent and force + tangent call of each built model on all its parts
    (the links of every track), interleaved; ratios against ``bases`` (exact EB, simplified EB)."""
    cases = []
    for r in rows:
        if "_b" in r:
            cases.append((r["combo"], r["points"], [m.elastic for m in _parts(r["_b"])],
                          _element_states(r["_b"], r["_t"], r["_q"])))
    eb = next((r for r in rows if r["combo"] == bases[0] and "_b" in r), None)
    if eb is not None and bases[1] in {r["combo"] for r in rows}:
        ees = _element_states(eb["_b"], eb["_t"], eb["_q"])
        cases.append((bases[1], "- - (chords)",
                      [chord_simplified_eb(m.mesh, m) for m in _parts(eb["_b"])], ees))
    fns = []
    for _, _, fs, ees in cases:
        pairs = list(zip(fs, ees, strict=True))
        fns += [lambda p=pairs: [f.forces(e) for f, e in p],
                lambda p=pairs: [f.tangent(e) for f, e in p],
                lambda p=pairs: [(f.forces(e), f.tangent(e)) for f, e in p]]
    with single_blas_thread():
        t = cpu_per_call_interleaved(fns, repeats=repeats, min_time=min_time)
    out = [{"combo": n, "thesis": ALL[n][4], "points": p,
            "thesis_points": THESIS_POINTS.get(ALL[n][3] or "", ""),
            "force_us": 1e6 * t[3 * i], "tangent_us": 1e6 * t[3 * i + 1],
            "fk_us": 1e6 * t[3 * i + 2]} for i, (n, p, _, _) in enumerate(cases)]
    for base, key in zip(bases, ("ratio_cable_eb", "ratio_simplified"), strict=True):
        ref = next((r for r in out if r["combo"] == base), None)
        for r in out:
            r[key] = r["fk_us"] / ref["fk_us"] if ref else float("nan")
            r["thesis_ratio"] = THESIS.get(ALL[r["combo"]][3] or "")
    return out


def _print(kernels: list[dict], runs: list[dict]) -> None:
    print_table(kernels, [("combo", "model", ""), ("thesis", "Table III", ""),
                          ("points", "points x y", ""),
                          ("thesis_points", "thesis x y z", ""), ("force_us", "force µs", ".1f"),
                          ("tangent_us", "tangent µs", ".1f"), ("fk_us", "F+K µs", ".1f"),
                          ("ratio_cable_eb", "F+K / cable-eb", ".1f"),
                          ("ratio_simplified", "F+K / simplified-eb", ".1f"),
                          ("thesis_ratio", "thesis", "")],
                title="elastic force kernels of all links (64 per track; CPU µs per call)")
    print_table(runs, [("combo", "model", ""), ("thesis", "Table III", ""),
                       ("status", "status", ""), ("cpu_s", "CPU s", ".1f"),
                       ("wall_s", "wall s", ".1f"), ("cpu_ratio", "CPU / cable-eb", ".2f"),
                       ("steps", "steps", "d"), ("rejected", "rejected", "d"),
                       ("newton", "Newton", "d"),
                       ("residuals", "residuals", "d"), ("tangents", "tangents", "d"),
                       ("elastic_cpu_s", "elastic CPU s", ".2f"),
                       ("elastic_share", "elastic share", ".1%"),
                       ("contact_cpu_s", "contact CPU s", ".1f"),
                       ("contact_share", "contact share", ".0%"),
                       ("mean_strain", "mean ε", ".3e"), ("max_dstrain", "max |Δε|", ".2e"),
                       ("rms_dstrain", "RMS Δε", ".2e"), ("max_rel", "max/mean|ε|", ".2%"),
                       ("worst_link", "at link", "d"),
                       ("rms_rel", "RMS/mean|ε|", ".2%"), ("max_dmid_mm", "max Δmid mm", ".3f")],
                title="whole runs (strain at the link middles at the end against cable-eb)")
    for r in runs:
        if r.get("message"):
            print(f"{r['combo']}: {r['status']}: {r['message']}")


def _plain_rows(rows: list[dict]) -> list[dict]:
    return [{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items()
             if not k.startswith("_")} for r in rows]


def main(argv=None) -> None:
    ap = parser(__doc__, repeats=5)
    ap.add_argument("--t-end", type=float, default=0.2, help="simulated time [s] (default 0.2)")
    ap.add_argument("--vehicle", choices=tuple(BASES), default="planar",
                    help="the planar half vehicle (default) or the full vehicle in 3-D")
    ap.add_argument("--models", default=None,
                    help=f"comma-separated, of {', '.join(COMBOS)} (planar) or "
                         f"{', '.join(COMBOS_3D)} (3d), or all (default: all but "
                         "elastic-line-5, neo-hookean-522/422, beam3d-el-5)")
    ap.add_argument("--no-run", action="store_true",
                    help="time the kernels on the reference state only (no run)")
    args = ap.parse_args(argv)
    combos = COMBOS if args.vehicle == "planar" else COMBOS_3D
    names = ([n for n, c in combos.items() if c[5]] if args.models is None
             else list(combos) if args.models == "all" else args.models.split(","))
    unknown = sorted(set(names) - set(combos))
    if unknown:
        raise SystemExit(f"bench_vehicle_force_models: unknown models {unknown}")
    t_end = 0.01 if args.quick else args.t_end
    with tempfile.TemporaryDirectory(prefix="icada-vehicle-models-") as tmp:
        beam = beam_mesh(Path(tmp))
        if not args.no_run:  # load the compiled contact and integrator kernels, untimed
            run_combo(names[0], beam, 0.004)
        rows = [_built_only(n, beam) if args.no_run else run_combo(n, beam, t_end)
                for n in names]
    bases = BASES[args.vehicle]
    _compare(rows, bases[0])
    kernels = kernel_rows(rows, 1 if args.quick else args.repeats, 0.01 if args.quick else 0.05,
                          bases)
    runs = [r for r in rows if not args.no_run or r["status"] == "refused"]
    _print(kernels, runs)
    write_json(args.json, {"vehicle": args.vehicle, "t_end": t_end, "load_1min": load_average(),
                           "kernels": kernels, "runs": _plain_rows(runs)},
               "bench_vehicle_force_models")


def _built_only(name: str, beam: Path) -> dict:
    """The model built on the reference state (no run), or the reason it is refused."""
    from icada.errors import IcadaError
    from icada.scenes import load_scene
    from icada.scenes.builder import build

    row = {"combo": name, "thesis": ALL[name][4]}
    try:
        b = build(load_scene(_scene(name), _overrides(name, beam, 0.01)))
    except IcadaError as exc:
        return {**row, "status": "refused", "message": str(exc).split(": ", 1)[-1]}
    return {**row, "status": "built", "points": _points(name, _parts(b)[0].elastic), "_b": b,
            "_t": 0.0, "_q": b.q0}


if __name__ == "__main__":
    main()
