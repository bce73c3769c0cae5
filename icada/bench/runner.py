"""Run a scene over a ladder: one :class:`Sample` (error, wall time, outcome) per setting.

Each setting is the scene's TOML document with a few keys replaced (``geometry.n_elements``, the
step, the force model with its element type, or the whole ``[integrator]`` table), validated again
by :func:`icada.scenes.parse_scene`, built and run. The wall time is the median over repeats of the
integration alone (mesh and model building are reported separately); a run that fails is kept as
a sample with its message and no error, so the table shows where a setting stops working.

Scenes with belt contacts (the drives of samples/drives) have a ``contact`` axis too: the contact
points per element of every belt contact (``contacts.<name>.points_per_element``). Settings that
give the same scene document (``steps`` and ``integrator=hht`` of an HHT scene) are run once.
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

from icada.bench.ladders import ADAPTIVE, AXES, FORCE_LINES, Ladder, ladder_for
from icada.bench.references import BenchError, Reference, scene_reference

__all__ = [
    "Sample",
    "Setting",
    "run_bench",
    "scene_axes",
    "settings_for",
]

#: Integrator keys each method keeps from the scene (mirrors the scene schema's per-method keys;
#: the Newton variant is not the method: a drive's ``newton = "modified"`` stays).
_KEEP = {
    "hht": ("alpha", "newton_tol", "max_iterations", "newton"),
    "genalpha": ("rho_inf", "newton_tol", "max_iterations", "newton"),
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


def _belts(scene) -> list[str]:
    """Names of the scene's belt contacts (the ``contact`` axis varies their points)."""
    contacts = scene.system.contacts if scene.system is not None else {}
    return [n for n, c in contacts.items() if c["type"] == "belt"]


def scene_axes(scene, ladder: Ladder | None = None) -> tuple[str, ...]:
    """Axes that apply to a scene: ``elements`` and ``force-model`` on a generated straight
    geometry (a CAD or polyline mesh is fixed by the conversion), ``steps`` and ``integrator``
    always, ``contact`` where the scene has a belt contact and ``ladder`` contact-point rungs."""
    axes = ("elements", "steps", "force-model", "integrator")
    if scene.geometry.type != "straight":
        axes = ("steps", "integrator")
    if _belts(scene) and ladder is not None and ladder.contact_points:
        axes += ("contact",)
    return axes


def _unknown(axis: str) -> BenchError:
    return BenchError(f"--ladder: unknown axis {axis!r} (choose from {', '.join(AXES)})")


def settings_for(scene, doc: dict, ladder: Ladder, axes) -> list[Setting]:
    """The settings of the requested ``axes`` (names of :data:`AXES`), in order."""
    out: list[Setting] = []
    straight = scene.geometry.type == "straight"
    for axis in axes:
        if axis not in AXES:
            raise _unknown(axis)
        if axis == "contact" and not (_belts(scene) and ladder.contact_points):
            raise BenchError(f"{scene.path}: axis contact needs a belt contact ([contacts.*] "
                             "type = \"belt\") and contact-point rungs in its ladder")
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
        elif axis == "contact":
            out += [
                Setting("contact", f"points={k}",
                        tuple((f"contacts.{c}.points_per_element", int(k)) for c in _belts(scene)))
                for k in ladder.contact_points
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
    for c in _belts(scene) if ladder.contact_points else ():  # the most contact points
        k = max(max(ladder.contact_points), scene.system.contacts[c]["points_per_element"])
        if k != scene.system.contacts[c]["points_per_element"]:
            changes.append((f"contacts.{c}.points_per_element", int(k)))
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
    return res, t1 - t0, time.perf_counter() - t1, int(b.q0.size)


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
        Scene TOML file.
    axes : sequence of str, optional
        Ladder axes to run (names of :data:`~icada.bench.ladders.AXES`; default: every axis that
        applies to the scene, :func:`scene_axes`).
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
    scene = load_scene(path, overrides)
    if scene.bodies_only:
        raise BenchError(f"{path}: a scene of rigid bodies only (no [geometry]): the ladders "
                         "refine and measure a mesh; a mesh is needed")
    doc = _apply(doc, overrides.items())
    ladder = ladder_for(scene)
    if ladder.t_end is not None:  # benchmark a shorter stretch of a long scene
        doc = _apply(doc, (("output", {"t_end": ladder.t_end, "n_outputs": 11}),))
        scene = _parse(path, doc, ())
    axes = scene_axes(scene, ladder) if axes is None else tuple(axes)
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
    scale = _scale(scene, ref, ref_values, length, ladder.from_start)
    samples = _run_settings(
        settings,
        doc,
        lambda s: _sample(path, doc, s, ref, ref_values, scale, repeats, budget),
        progress,
    )
    return {
        "scene": scene.name,
        "path": str(path),
        "description": scene.description or scene.name,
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


def _scale(scene, ref: Reference, ref_values: np.ndarray, length: float | None = None,
           from_start: bool = False) -> float:
    """Error normaliser: the largest reference value, at least the structure's length (``length``,
    m; the mesh's for CAD geometry) for position probes (a roll-up tip returns to the origin).

    Relative to the change since the first output instead (``from_start``, and always for a
    ``strain_profile``, whose area ratio ≈ 1 would otherwise set the scale): how far a point
    released from rest moves, how much a belt strains.
    """
    r = np.asarray(ref_values).reshape(np.shape(ref_values)[0], -1)
    quantity = {p.name: p.quantity for p in scene.probes}.get(ref.probe)
    if from_start or quantity == "strain_profile":
        big = float(np.max(np.linalg.norm(r - r[:1], axis=1)))
    else:
        big = float(np.max(np.linalg.norm(r[-1:] if ref.final_only else r, axis=1)))
        if quantity == "position":
            big = max(big, float(length or scene.geometry.length or 1.0))
    if big <= 0:
        raise BenchError(f"{scene.path}: reference probe {ref.probe} is zero; no relative error")
    return big
