"""Run a scene over a ladder: one :class:`Sample` (error, wall time, outcome) per setting.

Each setting is the scene's TOML document with a few keys replaced (``geometry.n_elements``, the
step, the force model with its element type, or the whole ``[integrator]`` table), validated again
by :func:`icada.scenes.parse_scene`, built and run. The wall time is the median over repeats of the
integration alone (mesh and model building are reported separately); a run that fails is kept as
a sample with its message and no error, so the table shows where a setting stops working.

Drive and mechanism scenes (``[drive]`` / ``[mechanism]`` tables) go through their own loader,
:func:`icada.scenes.drives.load_drive_scene`, with the same dotted keys as overrides; the
``elements`` rungs of a belt replace the CAD mesh by the generated belt of that many elements
(pseudo key ``bench.n_elements``, equal to the CAD mesh at its 20 elements). Settings that give the
same scene document (``steps`` and ``integrator=hht`` of an HHT scene) are run once.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import tomllib

from icada.bench.ladders import ADAPTIVE, AXES, FORCE_LINES, Ladder, drive_ladder, ladder_for
from icada.bench.references import BenchError, Reference, drive_reference, scene_reference

__all__ = [
    "Sample",
    "Setting",
    "drive_axes",
    "drive_settings",
    "run_bench",
    "scene_axes",
    "settings_for",
]

#: Pseudo key of the drive ``elements`` axis: a generated belt of that many elements.
N_KEY = "bench.n_elements"
#: Methods a drive / mechanism scene accepts (contact and nonlinear joints need index-3 methods).
DRIVE_METHODS = ("hht", "genalpha")

#: Integrator keys each method accepts (mirrors the scene schema's per-method keys).
_KEEP = {
    "hht": ("alpha", "newton_tol", "max_iterations"),
    "genalpha": ("rho_inf", "newton_tol", "max_iterations"),
    "static": ("newton_tol", "max_iterations"),
}


@dataclass(frozen=True)
class Setting:
    """One run of a ladder.

    Parameters
    ----------
    line : str
        The work-precision line it belongs to, e.g. ``"elements"`` or ``"integrator=Radau"``.
    label : str
        The rung, e.g. ``"n=8"``.
    changes : tuple of (dotted key, value)
        Keys replaced in the scene document; a value of ``dict`` replaces a whole table.
    """

    line: str
    label: str
    changes: tuple[tuple[str, object], ...] = ()


@dataclass(frozen=True)
class Sample:
    """Outcome of one setting: ``error`` is relative (NaN when the run failed), times in s."""

    setting: Setting
    error: float
    time: float
    build_time: float
    success: bool
    message: str
    n_dof: int = 0
    counters: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        """Plain-JSON record (NaN error written as null)."""
        return {
            "line": self.setting.line,
            "label": self.setting.label,
            "changes": {k: v for k, v in self.setting.changes},
            "error": None if math.isnan(self.error) else self.error,
            "time": self.time,
            "build_time": self.build_time,
            "success": self.success,
            "message": self.message,
            "n_dof": self.n_dof,
            "counters": self.counters,
        }


def _apply(doc: dict, changes) -> dict:
    from icada.scenes.parse import apply_overrides

    return apply_overrides(doc, changes)


def _integrator_table(doc: dict, method: str, rung: float) -> dict:
    old = doc.get("integrator", {})
    table = {"method": method, **{k: old[k] for k in _KEEP.get(method, ()) if k in old}}
    if method in ADAPTIVE:
        table.update(rtol=float(rung), atol=float(rung) * 1e-3)
    else:
        table["step"] = float(rung)
    return table


def _step_changes(static: bool, rung, auto: bool = False) -> tuple:
    if auto and not static:  # an automatic step: the rung fixes it, with the method auto uses
        return (("integrator", {"method": "hht", "step": float(rung)}),)
    return (
        (("integrator.load_steps", int(rung)),) if static else (("integrator.step", float(rung)),)
    )


def _line_over_elements(line: str, ladder: Ladder, extra=()) -> list[Setting]:
    return [
        Setting(line, f"n={n}", (*extra, ("geometry.n_elements", int(n)))) for n in ladder.elements
    ]


def scene_axes(scene) -> tuple[str, ...]:
    """Axes that apply to a (non-drive) scene: all but ``contact`` on a generated straight
    geometry, ``steps`` and ``integrator`` on CAD and polyline meshes (fixed by the conversion)."""
    if scene.geometry.type == "straight":
        return ("elements", "steps", "force-model", "integrator")
    return ("steps", "integrator")


def _unknown(axis: str) -> BenchError:
    return BenchError(f"--ladder: unknown axis {axis!r} (choose from {', '.join(AXES)})")


def settings_for(scene, doc: dict, ladder: Ladder, axes) -> list[Setting]:
    """The settings of the requested ``axes`` (names of :data:`AXES`), in order."""
    out: list[Setting] = []
    straight = scene.geometry.type == "straight"
    for axis in axes:
        if axis not in AXES:
            raise _unknown(axis)
        if axis == "contact":
            raise BenchError(f"{scene.path}: axis contact applies to drive scenes only")
        if axis in ("elements", "force-model") and not straight:
            raise BenchError(f"{scene.path}: axis {axis} needs a generated straight geometry")
        if axis == "elements":
            out += _line_over_elements("elements", ladder)
        elif axis == "steps":
            label = "load steps={}" if scene.static else "h={:g}"
            out += [
                Setting(
                    "steps", label.format(h), _step_changes(scene.static, h, scene.integrator.auto)
                )
                for h in ladder.steps
            ]
        elif axis == "force-model":
            for m in ladder.force_models:
                out += _line_over_elements(f"force-model={m}", ladder, FORCE_LINES[m])
        else:
            for m in ladder.integrators:
                if scene.static != (m == "static"):
                    continue
                if m == "static":
                    out += [
                        Setting("integrator=static", f"load steps={k}", _step_changes(True, k))
                        for k in ladder.steps
                    ]
                    continue
                rungs = ladder.rtols if m in ADAPTIVE else ladder.steps
                fmt = "rtol={:g}" if m in ADAPTIVE else "h={:g}"
                out += [
                    Setting(
                        f"integrator={m}",
                        fmt.format(r),
                        (("integrator", _integrator_table(doc, m, r)),),
                    )
                    for r in rungs
                ]
    return out


def _finest(scene, doc: dict, ladder: Ladder) -> Setting:
    """Refinement beyond the ladder: elements ×2 and a quarter of the smallest step with the scene's
    own method (statics: twice the most load steps). For a second-order method the reference's
    time error is then 1/16 of the finest rung's, so errors down to that rung are resolved."""
    changes: list = []
    if scene.geometry.type == "straight" and ladder.refine_elements:
        changes.append(("geometry.n_elements", 2 * max(ladder.elements)))
    if ladder.reference is not None:  # an independent, tightly converged method
        changes.append(("integrator", dict(ladder.reference)))
    elif scene.static:
        changes += _step_changes(True, 2 * max(ladder.steps))
    elif scene.integrator.method in ADAPTIVE:
        changes.append(("integrator.rtol", min(ladder.rtols) * 1e-2))
    else:
        changes += _step_changes(False, min(ladder.steps) / 4, scene.integrator.auto)
    return Setting("reference", "finest", tuple(changes))


def _error(values: np.ndarray, ref: Reference, ref_values: np.ndarray, scale: float) -> float:
    v = values.reshape(values.shape[0], -1)
    r = ref_values.reshape(ref_values.shape[0], -1)
    if ref.final_only:
        v, r = v[-1:], r[-1:]
    if v.shape != r.shape:
        return math.nan
    return float(np.max(np.linalg.norm(v - r, axis=1)) / scale)


def _run_once(scene):
    from icada.scenes.builder import build, run

    t0 = time.perf_counter()
    b = build(scene)
    t1 = time.perf_counter()
    res = run(b)
    return res, t1 - t0, time.perf_counter() - t1, b.mesh.n_dof


def _measure(scene, repeats: int, budget: float):
    """Run ``repeats`` times (fewer once ``budget`` seconds are spent); median integration time."""
    res, tb, tr, n = _run_once(scene)
    times = [tr]
    while len(times) < repeats and sum(times) < budget and res.success:
        times.append(_run_once(scene)[2])
    return res, tb, float(np.median(times)), n


def _parse(path: Path, doc: dict, changes):
    from icada.scenes import parse_scene

    return parse_scene(_apply(doc, changes), path)


def _sample(
    path: Path,
    doc: dict,
    s: Setting,
    ref: Reference,
    ref_values,
    scale,
    repeats,
    budget,
    measure=None,
):
    """Measure one setting; a setting the scene or solver refuses becomes a failed sample.

    ``measure(changes) -> (result, build s, run s, n_dof)`` runs it (default: a scene file of the
    scene builder, :func:`_measure` of :func:`_parse`)."""
    from icada.errors import IcadaError
    from solver.errors import SolverError

    if measure is None:

        def measure(changes):
            return _measure(_parse(path, doc, changes), repeats, budget)

    try:
        res, tb, tr, n = measure(s.changes)
    except (IcadaError, SolverError) as exc:
        return Sample(s, math.nan, 0.0, 0.0, False, str(exc))
    err = _error(res.probes[ref.probe], ref, ref_values, scale) if res.success else math.nan
    return Sample(
        s,
        err,
        tr,
        tb,
        res.success,
        res.message,
        n,
        {k: res.counters[k] for k in ("steps", "nfev", "nlu", "n_rejected")},
    )


def _key(doc: dict, changes) -> str:
    """Identity of the scene document a setting produces (identical settings are run once)."""
    return json.dumps(_apply(doc, changes), sort_keys=True, default=str)


def _ladder_info(ladder: Ladder, axes) -> dict:
    return {"axes": list(axes), "t_end": ladder.t_end, "rationale": ladder.rationale}


def run_bench(
    path,
    axes=None,
    repeats: int = 3,
    budget: float = 5.0,
    progress: Callable[[Sample], None] | None = None,
    overrides: dict | None = None,
) -> dict:
    """Run scene ``path`` over its ladder.

    Parameters
    ----------
    path : str or Path
        Scene TOML file (a scene of the builder, or a drive / mechanism scene).
    axes : sequence of str, optional
        Ladder axes to run (names of :data:`~icada.bench.ladders.AXES`; default: every axis that
        applies to the scene, :func:`scene_axes` / :func:`drive_axes`).
    repeats : int
        Timed repeats per setting (the median is reported).
    budget : float
        Seconds after which a setting is not repeated further.
    progress : callable, optional
        Called with every finished :class:`Sample`.
    overrides : dict, optional
        Dotted keys changed before anything runs (``icada bench --set``).

    Returns
    -------
    dict
        ``scene, path, description, reference, target, ladder (axes, t_end, rationale),
        samples (list of Sample)``.
    """
    from icada.scenes import load_scene

    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        doc = None  # load_scene reports the problem in one line
    overrides = dict(overrides or {})
    if doc is not None and ("drive" in doc or "mechanism" in doc):
        return _run_drive_bench(path, doc, axes, repeats, budget, progress, overrides)
    scene = load_scene(path, overrides)
    doc = _apply(doc, overrides.items())
    ladder = ladder_for(scene)
    if ladder.t_end is not None:  # benchmark a shorter stretch of a long scene
        doc = _apply(doc, (("output", {"t_end": ladder.t_end, "n_outputs": 11}),))
        scene = _parse(path, doc, ())
    axes = scene_axes(scene) if axes is None else tuple(axes)
    settings = settings_for(scene, doc, ladder, axes)
    ref = scene_reference(scene, ladder.probe)
    ref_values, ref_note = ref.values, ref.description
    length = scene.geometry.length
    if ref.kind == "finest":
        fine = _finest(scene, doc, ladder)
        res, _, _, _ = _run_once(_parse(path, doc, fine.changes))
        if not res.success:
            raise BenchError(f"{path}: the reference run failed: {res.message}")
        ref_values = res.probes[ref.probe]
        if ladder.reference is not None:
            ref_note = "converged run of a method independent of the ladder's step rungs"
        ref_note += " [" + ", ".join(f"{k}={v}" for k, v in fine.changes) + "]"
    if length is None:
        from icada.scenes.builder import build

        length = float(np.sum(build(scene).mesh.sizes))  # CAD / polyline: the mesh's length
    scale = _scale(scene, ref, ref_values, length)
    samples = _run_settings(
        settings,
        doc,
        lambda s: _sample(path, doc, s, ref, ref_values, scale, repeats, budget),
        progress,
    )
    return {
        "scene": scene.name,
        "path": str(path),
        "description": scene.description,
        "reference": {
            "probe": ref.probe,
            "kind": ref.kind,
            "description": ref_note,
            "scale": scale,
        },
        "target": ladder.target,
        "ladder": _ladder_info(ladder, axes),
        "samples": samples,
    }


def _run_settings(settings, doc: dict, sample, progress) -> list[Sample]:
    """Samples of ``settings`` in order; a setting whose document equals an earlier one's reuses
    that sample (same run, same time) instead of running again."""
    done: dict[str, Sample] = {}
    samples = []
    for s in settings:
        key = _key(doc, s.changes)
        if key in done:
            out = replace(done[key], setting=s)
        else:
            out = done[key] = sample(s)
        samples.append(out)
        if progress is not None:
            progress(out)
    return samples


# ------------------------------------------------------------------------ drive / mechanism scenes


def drive_axes(scene, ladder: Ladder) -> tuple[str, ...]:
    """Axes that apply to a drive / mechanism scene (see :func:`_drive_axis_error`)."""
    return tuple(a for a in AXES if _drive_axis_error(scene, ladder, a) is None)


def _drive_axis_error(scene, ladder: Ladder, axis: str) -> str | None:
    """Why ``axis`` does not apply to the drive / mechanism ``scene`` (None: it does)."""
    if axis == "force-model":
        return "drive scenes are Neo-Hookean continuum, the mechanism elastic line, only"
    if axis == "elements":
        if scene.kind == "mechanism":
            return "the mechanism's members are its topology (mesh of the CAD file)"
        if scene.spec.joint_model == "chain":
            return "a chain's links are its topology"
        if not ladder.refine_elements or len(ladder.elements) < 2:
            return "this ladder keeps the CAD mesh (a refined reference is too slow in 3-D)"
    if axis == "contact" and (scene.kind != "drive" or not ladder.contact_points):
        return "no contact-points rungs (belts and chains only)"
    return None


def drive_settings(scene, ladder: Ladder, axes) -> list[Setting]:
    """Settings of a drive / mechanism scene for ``axes``: dotted keys of its loader
    (``integrator.step``, the ``[integrator]`` table, ``drive.contact.points_per_element``) and
    :data:`N_KEY` for the element count of a generated belt."""
    out: list[Setting] = []
    keep = {k: v for k, v in _drive_integrator(scene).items() if k != "method"}
    for axis in axes:
        if axis not in AXES:
            raise _unknown(axis)
        why = _drive_axis_error(scene, ladder, axis)
        if why is not None:
            raise BenchError(
                f"{scene.path}: axis {axis} does not apply: {why} "
                f"(axes here: {', '.join(drive_axes(scene, ladder))})"
            )
        if axis == "elements":
            out += [Setting("elements", f"n={n}", ((N_KEY, int(n)),)) for n in ladder.elements]
        elif axis == "contact":
            out += [
                Setting("contact", f"points={k}", (("drive.contact.points_per_element", int(k)),))
                for k in ladder.contact_points
            ]
        elif axis == "steps":
            out += [
                Setting("steps", f"h={h:g}", (("integrator.step", float(h)),)) for h in ladder.steps
            ]
        else:
            for m in ladder.integrators:
                if m not in DRIVE_METHODS:
                    raise BenchError(
                        f"{scene.path}: ladder method {m!r} cannot run a drive scene "
                        f"(choose from {', '.join(DRIVE_METHODS)})"
                    )
                table = {k: v for k, v in keep.items() if m == "hht" or k != "alpha"}
                out += [
                    Setting(
                        f"integrator={m}",
                        f"h={h:g}",
                        (("integrator", {"method": m, **table, "step": float(h)}),),
                    )
                    for h in ladder.steps
                ]
    return out


def _drive_integrator(scene) -> dict:
    """The scene's ``[integrator]`` table in file keys (the loader renames them)."""
    names = {
        "h": "step",
        "alpha": "alpha",
        "newton_tol": "newton_tol",
        "newton_max_iter": "max_iterations",
    }
    return {"method": scene.method, **{names[k]: v for k, v in scene.options.items() if k in names}}


def _drive_finest(scene, ladder: Ladder) -> Setting:
    """Reference of a drive ladder: a quarter of the smallest step with the scene's method, twice
    the most elements where the elements axis applies, the most contact points of the ladder."""
    changes: list = [("integrator.step", min(ladder.steps) / 4)]
    if _drive_axis_error(scene, ladder, "elements") is None:
        changes.append((N_KEY, 2 * max(ladder.elements)))
    if _drive_axis_error(scene, ladder, "contact") is None:
        k = max(max(ladder.contact_points), scene.spec.n_contact)
        if k != scene.spec.n_contact:
            changes.append(("drive.contact.points_per_element", int(k)))
    return Setting("reference", "finest", tuple(changes))


def _drive_once(path: Path, base, changes):
    """Load, build and run a drive / mechanism scene with ``changes``: (result, build s, run s,
    n_dof)."""
    from icada.scenes.drives import build_drive, build_drive_scene, load_drive_scene
    from solver.simulate import simulate

    over = {k: v for k, v in (*base, *changes) if k != N_KEY}
    scene = load_drive_scene(path, over)
    n = dict(changes).get(N_KEY)
    t0 = time.perf_counter()
    if n is None:
        system, q0, v0, probes = build_drive_scene(scene)
    else:  # generated belt of n elements (the same stadium the CAD file holds at 20)
        b = build_drive(replace(scene.spec, n_elements=int(n)))
        system, q0, v0, probes = b.system, b.q0, b.v0, b.probes
    t1 = time.perf_counter()
    res = simulate(
        system,
        (0.0, float(scene.times[-1])),
        q0,
        v0,
        method=scene.method,
        output_times=scene.times,
        probes=probes,
        **scene.options,
    )
    return res, t1 - t0, time.perf_counter() - t1, int(q0.size)


def _drive_measure(path: Path, base, repeats: int, budget: float):
    def measure(changes):
        res, tb, tr, n = _drive_once(path, base, changes)
        times = [tr]
        while len(times) < repeats and sum(times) < budget and res.success:
            times.append(_drive_once(path, base, changes)[2])
        return res, tb, float(np.median(times)), n

    return measure


def _run_drive_bench(path: Path, doc: dict, axes, repeats, budget, progress,
                     overrides: dict) -> dict:
    """:func:`run_bench` of a drive / mechanism scene."""
    from icada.scenes.drives import load_drive_scene

    scene = load_drive_scene(path, overrides)
    name = str(doc.get("scene", {}).get("name", path.stem))
    ladder = drive_ladder(name, scene)
    t_end = float(scene.times[-1]) if ladder.t_end is None else float(ladder.t_end)
    # ten output intervals: the ladders' steps divide t_end / 10, so no step is cut at an output
    base = (*overrides.items(), ("output.t_end", t_end), ("output.dt", t_end / 10))
    axes = drive_axes(scene, ladder) if axes is None else tuple(axes)
    settings = drive_settings(scene, ladder, axes)
    ref = drive_reference(scene, ladder.probe)
    fine = _drive_finest(scene, ladder)
    res, _, _, _ = _drive_once(path, base, fine.changes)
    if not res.success:
        raise BenchError(f"{path}: the reference run failed: {res.message}")
    ref_values = np.asarray(res.probes[ref.probe])
    r = ref_values.reshape(ref_values.shape[0], -1)
    if ref.probe.startswith("point_") or ref.probe == "strains":
        # relative to the change from the start: how far a point released from rest moves, how
        # much the belt strains (the area ratio, ≈ 1 at rest, would otherwise set the scale)
        scale = float(np.max(np.linalg.norm(r - r[:1], axis=1)))
    else:
        scale = float(np.max(np.linalg.norm(r, axis=1)))
    if not scale > 0:
        raise BenchError(f"{path}: reference probe {ref.probe} is zero; no relative error")
    measure = _drive_measure(path, base, repeats, budget)
    samples = _run_settings(
        settings,
        doc,
        lambda s: _sample(path, doc, s, ref, ref_values, scale, repeats, budget, measure),
        progress,
    )
    kind = "mechanism" if scene.kind == "mechanism" else f"{scene.spec.joint_model} drive"
    desc = doc.get("mechanism", {}).get("description") if scene.kind == "mechanism" else None
    if desc is None:
        spec = scene.spec
        belt = "cable belt" if spec.cable else "belt"
        desc = f"Two-pulley {kind} (thesis §3.4), {spec.dim}-D {belt} from {Path(scene.cad).name}"
    desc += f"; benchmarked over the first {t_end:g} s of {float(scene.times[-1]):g} s."
    return {
        "scene": name,
        "path": str(path),
        "description": desc,
        "reference": {
            "probe": ref.probe,
            "kind": ref.kind,
            "description": ref.description
            + " ["
            + ", ".join(f"{k}={v}" for k, v in fine.changes)
            + "]",
            "scale": scale,
        },
        "target": ladder.target,
        "ladder": _ladder_info(ladder, axes),
        "samples": samples,
    }


def _scale(scene, ref: Reference, ref_values: np.ndarray, length: float | None = None) -> float:
    """Error normaliser: the largest reference value, at least the structure's length (``length``,
    m; the mesh's for CAD geometry) for position probes (a roll-up tip returns to the origin)."""
    r = np.asarray(ref_values).reshape(np.shape(ref_values)[0], -1)
    big = float(np.max(np.linalg.norm(r[-1:] if ref.final_only else r, axis=1)))
    quantity = {p.name: p.quantity for p in scene.probes}.get(ref.probe)
    if quantity == "position":
        big = max(big, float(length or scene.geometry.length or 1.0))
    if big <= 0:
        raise BenchError(f"{scene.path}: reference probe {ref.probe} is zero; no relative error")
    return big
