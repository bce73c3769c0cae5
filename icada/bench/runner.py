"""Run a scene over a ladder: one :class:`Sample` (error, wall time, outcome) per setting.

Each setting is the scene's TOML document with a few keys replaced (``geometry.n_elements``, the
step, the force model with its element type, or the whole ``[integrator]`` table), validated again
by :func:`icada.scenes.parse_scene`, built and run. The wall time is the median over repeats of the
integration alone (mesh and model building are reported separately); a run that fails is kept as
a sample with its message and no error, so the table shows where a setting stops working.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomllib

from icada.bench.ladders import ADAPTIVE, AXES, ELEMENT_FOR, Ladder, ladder_for
from icada.bench.references import BenchError, Reference, scene_reference

__all__ = ["Sample", "Setting", "run_bench", "settings_for"]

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
    doc = copy.deepcopy(doc)
    for key, value in changes:
        *head, last = key.split(".")
        node = doc
        for k in head:
            node = node.setdefault(k, {})
        node[last] = copy.deepcopy(value)
    return doc


def _integrator_table(doc: dict, method: str, rung: float) -> dict:
    old = doc.get("integrator", {})
    table = {"method": method, **{k: old[k] for k in _KEEP.get(method, ()) if k in old}}
    if method in ADAPTIVE:
        table.update(rtol=float(rung), atol=float(rung) * 1e-3)
    else:
        table["step"] = float(rung)
    return table


def _step_changes(static: bool, rung) -> tuple:
    return (
        (("integrator.load_steps", int(rung)),) if static else (("integrator.step", float(rung)),)
    )


def _line_over_elements(line: str, ladder: Ladder, extra=()) -> list[Setting]:
    return [
        Setting(line, f"n={n}", (*extra, ("geometry.n_elements", int(n)))) for n in ladder.elements
    ]


def settings_for(scene, doc: dict, ladder: Ladder, axes) -> list[Setting]:
    """The settings of the requested ``axes`` (names of :data:`AXES`), in order."""
    out: list[Setting] = []
    straight = scene.geometry.type == "straight"
    for axis in axes:
        if axis not in AXES:
            raise BenchError(f"--ladder: unknown axis {axis!r} (choose from {', '.join(AXES)})")
        if axis in ("elements", "force-model") and not straight:
            raise BenchError(f"{scene.path}: axis {axis} needs a generated straight geometry")
        if axis == "elements":
            out += _line_over_elements("elements", ladder)
        elif axis == "steps":
            label = "load steps={}" if scene.static else "h={:g}"
            out += [
                Setting("steps", label.format(h), _step_changes(scene.static, h))
                for h in ladder.steps
            ]
        elif axis == "force-model":
            for m in ladder.force_models:
                extra = (("force.model", m), ("element.type", ELEMENT_FOR[m]))
                out += _line_over_elements(f"force-model={m}", ladder, extra)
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
    if scene.static:
        changes += _step_changes(True, 2 * max(ladder.steps))
    elif scene.integrator.method in ADAPTIVE:
        changes.append(("integrator.rtol", min(ladder.rtols) * 1e-2))
    else:
        changes += _step_changes(False, min(ladder.steps) / 4)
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


def _sample(path: Path, doc: dict, s: Setting, ref: Reference, ref_values, scale, repeats, budget):
    """Measure one setting; a setting the scene or solver refuses becomes a failed sample."""
    from icada.errors import IcadaError
    from solver.errors import SolverError

    try:
        res, tb, tr, n = _measure(_parse(path, doc, s.changes), repeats, budget)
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


def run_bench(
    path,
    axes=AXES,
    repeats: int = 3,
    budget: float = 5.0,
    progress: Callable[[Sample], None] | None = None,
) -> dict:
    """Run scene ``path`` over its ladder.

    Parameters
    ----------
    path : str or Path
        Scene TOML file.
    axes : sequence of str
        Ladder axes to run (default all of :data:`~icada.bench.ladders.AXES`).
    repeats : int
        Timed repeats per setting (the median is reported).
    budget : float
        Seconds after which a setting is not repeated further.
    progress : callable, optional
        Called with every finished :class:`Sample`.

    Returns
    -------
    dict
        ``scene, description, reference, ladder target, samples (list of Sample)``.
    """
    from icada.scenes import load_scene

    path = Path(path)
    scene = load_scene(path)
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    ladder = ladder_for(scene)
    if ladder.t_end is not None:  # benchmark a shorter stretch of a long scene
        doc = _apply(doc, (("output", {"t_end": ladder.t_end, "n_outputs": 11}),))
        scene = _parse(path, doc, ())
    settings = settings_for(scene, doc, ladder, axes)
    ref = scene_reference(scene)
    ref_values, ref_note = ref.values, ref.description
    if ref.kind == "finest":
        fine = _finest(scene, doc, ladder)
        res, _, _, _ = _run_once(_parse(path, doc, fine.changes))
        if not res.success:
            raise BenchError(f"{path}: the reference run failed: {res.message}")
        ref_values = res.probes[ref.probe]
        ref_note += " [" + ", ".join(f"{k}={v}" for k, v in fine.changes) + "]"
    scale = _scale(scene, ref, ref_values)
    samples = []
    for s in settings:
        sample = _sample(path, doc, s, ref, ref_values, scale, repeats, budget)
        samples.append(sample)
        if progress is not None:
            progress(sample)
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
        "samples": samples,
    }


def _scale(scene, ref: Reference, ref_values: np.ndarray) -> float:
    """Error normaliser: the largest reference value, at least the structure's length for position
    probes (a roll-up tip returns to the origin, |r_ref| = 0)."""
    r = np.asarray(ref_values).reshape(np.shape(ref_values)[0], -1)
    big = float(np.max(np.linalg.norm(r[-1:] if ref.final_only else r, axis=1)))
    quantity = {p.name: p.quantity for p in scene.probes}.get(ref.probe)
    if quantity == "position":
        big = max(big, float(scene.geometry.length or 1.0))
    if big <= 0:
        raise BenchError(f"{scene.path}: reference probe {ref.probe} is zero; no relative error")
    return big
