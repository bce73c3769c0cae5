"""Read and validate scene files: TOML → :class:`~icada.scenes.scene.Scene`.

Every problem raises :class:`~icada.errors.SceneError` with one line naming the file, the table and
the key, e.g. ``beam.toml: [material] unknown key 'Young' (did you mean 'E'?)``. Checks run in
three passes: keys and types per table (:data:`~icada.scenes.schema.SCHEMA`), then the contents of
each table, then combinations across tables (element vs force model, vector lengths vs dimension,
method vs integrator options). Checks that need the mesh (indices, curved references) are made by
the builder with the same message format.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import tomllib

from icada.errors import SceneError
from icada.scenes.auto import DEFAULT_TOLERANCE
from icada.scenes.bodies_only import body_only_dim, mesh_marker_error
from icada.scenes.checks import Ctx as _Ctx
from icada.scenes.checks import PartCtx as _PartCtx
from icada.scenes.checks import check_table as _check_table
from icada.scenes.checks import is_number as _is_number
from icada.scenes.checks import named as _named
from icada.scenes.checks import suggest as _suggest
from icada.scenes.checks import unused as _unused
from icada.scenes.plates import PLATE_ELEMENTS, parse_plate
from icada.scenes.scene import (
    Geometry,
    IntegratorSpec,
    JointSpec,
    LoadSpec,
    Location,
    OutputSpec,
    Part,
    ProbeSpec,
    Scene,
    TimeFunction,
)
from icada.scenes.schema import (
    _LOCATION as _MARKER_LOCATION,
)
from icada.scenes.schema import (
    ELEMENT_DIMS,
    FORCE_ELEMENTS,
    FUNCTION_KEYS,
    PART_TABLES,
    RULE_MODELS,
    SCHEMA,
)
from icada.scenes.system import MARKER_JOINTS, SYSTEM_TABLES, parse_system

__all__ = ["apply_overrides", "load_scene", "parse_scene"]

#: Integrator keys each method accepts.
_METHOD_KEYS = {
    "auto": ("tolerance", "max_step", "alpha", "newton_tol", "max_iterations", "newton"),
    "hht": ("step", "alpha", "newton_tol", "max_iterations", "newton"),
    "genalpha": ("step", "rho_inf", "newton_tol", "max_iterations", "newton"),
    "static": ("load_steps", "newton_tol", "max_iterations"),
    **{m: ("rtol", "atol", "step") for m in ("adams", "abm", "RK45", "DOP853", "Radau", "BDF",
                                                  "LSODA")},
}
_DEFAULT_OUTPUTS = 101
_DEFAULT_LOAD_STEPS = 10


# ------------------------------------------------------------------------------- table contents
def _function(ctx: _Ctx, table: str, key: str, v, functions: dict) -> TimeFunction:
    if _is_number(v):
        return TimeFunction("constant", value=float(v), name=f"{table}.{key}")
    if isinstance(v, str):
        if v not in functions:
            raise ctx.error(
                table,
                f"{key} = '{v}' names no [functions.{v}] table"
                + (_suggest(v, functions) if functions else ""),
            )
        return functions[v]
    return _make_function(ctx, f"{table}.{key}", v)


def _make_function(ctx: _Ctx, table: str, data) -> TimeFunction:
    vals = _check_table(ctx, table, data, SCHEMA["functions"])
    need, allow = FUNCTION_KEYS[vals["type"]]
    for key in need:
        if key not in vals:
            raise ctx.error(table, f"type '{vals['type']}' needs key '{key}'")
    given = set(data) - {"type"}
    extra = sorted(given - set(need) - set(allow))
    if extra:
        raise ctx.error(table, f"key '{extra[0]}' does not apply to type '{vals['type']}'")
    if vals["type"] == "smooth" and (len(vals["times"]) != 2 or len(vals["values"]) != 2):
        raise ctx.error(table, "a smooth function has times = [t0, t1] and values = [v0, v1]")
    if vals["type"] in ("ramp", "smooth"):
        t = np.asarray(vals["times"])
        if len(vals["times"]) != len(vals["values"]):
            raise ctx.error(table, "times and values must have the same length")
        if np.any(np.diff(t) <= 0):
            raise ctx.error(table, "times must be strictly increasing")
    return TimeFunction(
        **{k: v for k, v in vals.items() if k in TimeFunction.__dataclass_fields__}, name=table
    )


def _part_of(ctx: _Ctx, table: str, vals: dict) -> str | None:
    """The ``part`` a table names (None: the first part), checked against ``[parts.*]``."""
    part = vals.get("part")
    if part is not None and part not in ctx.parts:
        hint = _suggest(part, ctx.parts).replace("valid keys", "parts") if ctx.parts else ""
        raise ctx.error(table, f"part = '{part}' names no [parts.{part}] table"
                        + (hint or " (the scene has none)"))
    return part


def _location(ctx: _Ctx, table: str, vals: dict, allow_point: bool, dim: int = 0
              ) -> Location | None:
    part = _part_of(ctx, table, vals)
    keys = [k for k in ("at", "node", "element", "fraction", "point") if k in vals]
    if len(keys) > 1:
        raise ctx.error(
            table, f"give one of at, node, element, fraction, point (got {', '.join(keys)})"
        )
    if not keys:
        return None
    for k in ("element", "fraction"):
        if k in vals and not allow_point:
            raise ctx.error(
                table, f"key '{k}' is not allowed here (joints act on nodes: use at or node)"
            )
    if "xi" in vals and "element" not in vals:
        raise ctx.error(table, "key 'xi' needs 'element'")
    for k in ("node", "element"):
        if vals.get(k, 0) < 0:
            raise ctx.error(table, f"{k} must be >= 0, got {vals[k]}")
    xi = vals.get("xi", 0.0 if "element" in vals else None)
    if xi is not None and not 0.0 <= xi <= 1.0:
        raise ctx.error(table, f"xi must lie in [0, 1], got {xi}")
    if not 0.0 <= vals.get("fraction", 0.0) <= 1.0:
        raise ctx.error(table, f"fraction must lie in [0, 1], got {vals['fraction']}")
    if "point" in vals and dim and len(vals["point"]) != dim:
        raise ctx.error(table, f"point has {len(vals['point'])} components, the element is {dim}-D")
    return Location(vals.get("at"), vals.get("node"), vals.get("element"), xi, vals.get("fraction"),
                    vals.get("point"), part)


def _loop_keys(ctx: _Ctx, vals: dict, kind: str, element: str) -> None:
    """``connection = "c0c1"`` and ``axis`` (icada.scenes.loops): beam3d section frames."""
    if kind == "straight" and vals["connection"] == "c0c1":
        raise ctx.error("geometry", "connection 'c0c1' applies to type 'cad' (a closed loop)")
    axis = vals.get("axis")
    if axis is not None and element != "beam3d":
        raise ctx.error("geometry", f"axis sets the frames of beam3d elements, not {element}")
    if axis is not None and (len(axis) != 3 or np.linalg.norm(axis) == 0):
        raise ctx.error("geometry", f"axis must be a non-zero [x, y, z], got {list(axis)}")
    if vals["connection"] == "c0c1" and "axis" not in vals:
        raise ctx.error("geometry", "connection 'c0c1' shares r_y: give the axis it runs along "
                        "(beam3d), e.g. axis = [0.0, 0.0, 1.0]")


def _geometry(ctx: _Ctx, data: dict, dim: int, element: str = "") -> Geometry:
    vals = _check_table(ctx, "geometry", data, SCHEMA["geometry"])
    kind = vals["type"]
    keys = {
        "straight": ("length", "n_elements", "origin", "direction", "connection"),
        "polyline": ("points", "n_per_segment", "corner"),
        "cad": ("file", "tolerance", "kinks", "junctions", "relax_c2", "connection", "axis"),
        "mesh": ("file", "omit_joints"),
    }[kind]
    _unused(ctx, "geometry", data, ("type", *keys), f"to type '{kind}'")
    need = {"straight": ("length", "n_elements"), "polyline": ("points",), "cad": ("file",),
            "mesh": ("file",)}[kind]
    for key in need:
        if key not in vals:
            raise ctx.error("geometry", f"type '{kind}' needs key '{key}'")
    for key in ("origin", "direction"):
        if key in vals and len(vals[key]) != dim:
            raise ctx.error(
                "geometry", f"{key} has {len(vals[key])} components, the element is {dim}-D"
            )
    if "direction" in vals and np.linalg.norm(vals["direction"]) == 0:
        raise ctx.error("geometry", "direction must not be the zero vector")
    _loop_keys(ctx, vals, kind, element)
    pts = vals.get("points", ())
    if pts:
        if len(pts[0]) != dim:
            raise ctx.error(
                "geometry", f"points have {len(pts[0])} components, the element is {dim}-D"
            )
        seg = np.linalg.norm(np.diff(np.asarray(pts), axis=0), axis=1)
        if np.any(seg <= 0):
            raise ctx.error(
                "geometry", f"points {int(np.argmin(seg))} and {int(np.argmin(seg)) + 1} coincide"
            )
    file = None
    omit = vals.get("omit_joints", ())
    if len(set(omit)) != len(omit):
        raise ctx.error("geometry", f"omit_joints names a joint twice: {list(omit)}")
    if kind in ("cad", "mesh"):
        file = (ctx.path.parent / vals["file"]).resolve()
        if not file.exists():
            raise ctx.error("geometry", f"file '{vals['file']}' not found (looked for {file})")
    return Geometry(
        kind,
        vals.get("length"),
        vals.get("n_elements"),
        vals.get("origin"),
        vals.get("direction"),
        vals["connection"],
        pts,
        vals["n_per_segment"],
        vals["corner"],
        file,
        vals.get("tolerance"),
        vals["kinks"],
        vals["junctions"],
        vals["relax_c2"],
        vals.get("axis"),
        omit,
    )


def _section(ctx: _Ctx, data: dict, element: str) -> dict:
    vals = _check_table(ctx, "section", data, SCHEMA["section"])
    rect = "width" in vals or "height" in vals
    if rect and ("A" in vals or "I" in vals or "Iy" in vals):
        raise ctx.error("section", "give either width and height or A and I, not both")
    if rect and not ("width" in vals and "height" in vals):
        raise ctx.error("section", "a rectangle needs both width and height")
    if not rect and not ("A" in vals and "I" in vals):
        raise ctx.error("section", "give width and height, or A and I")
    if element.startswith("beam") and not rect:
        raise ctx.error(
            "section", f"element '{element}' integrates over the section: give width and height"
        )
    if element == "cable3d":
        # a spatial cable has one bending stiffness EI (its r_x carries no section orientation)
        iy = vals["height"] * vals["width"] ** 3 / 12 if rect else vals.get("Iy", vals["I"])
        iz = vals["width"] * vals["height"] ** 3 / 12 if rect else vals["I"]
        if not math.isclose(iy, iz, rel_tol=1e-12):
            raise ctx.error(
                "section", f"a cable3d has one bending stiffness, but this section has Iy = "
                f"{iy:.4g} and Iz = {iz:.4g} m⁴ (use a square or round section, or beam3d)"
            )
    return vals


def _material(ctx: _Ctx, data: dict, model: str) -> dict:
    vals = _check_table(ctx, "material", data, SCHEMA["material"])
    if not -1.0 < vals["nu"] < 0.5:
        raise ctx.error("material", f"nu must lie in (-1, 0.5), got {vals['nu']}")
    extra = [k for k in ("mu", "k") if k in data]
    if model != "neo-hookean" and extra:
        raise ctx.error(
            "material",
            f"key '{extra[0]}' is a Neo-Hookean parameter; force model '{model}' does not use it",
        )
    return vals


def _force(ctx: _Ctx, data: dict, element: str) -> dict:
    vals = _check_table(ctx, "force", data, SCHEMA["force"])
    model = vals["model"]
    if element not in FORCE_ELEMENTS[model]:
        ok = [m for m, els in FORCE_ELEMENTS.items() if element in els]
        raise ctx.error(
            "force",
            f"model '{model}' does not work with element '{element}' "
            f"(it needs {' or '.join(FORCE_ELEMENTS[model])}; for '{element}' use "
            f"{', '.join(ok)})",
        )
    allowed = {"model"}
    if model in RULE_MODELS:
        allowed |= {"rule"}
    if model == "continuum":
        allowed |= {"poisson_remedy"}
    if model in ("cable-eb", "elastic-line"):
        allowed |= {"n_gauss", "damping"}
    if model == "cable-eb":
        allowed |= {"damping_model"}
    if model in ("continuum", "neo-hookean"):
        allowed |= {"damping"}
    _unused(ctx, "force", data, allowed, f"to model '{model}'")
    if model not in RULE_MODELS:
        vals.pop("rule", None)  # the schema default applies to the rule models only
    if "damping_model" in vals and "damping" not in vals:
        raise ctx.error("force", "key 'damping_model' needs key 'damping' (the factors it applies)")
    if "damping" in vals:
        n = 1 if model == "elastic-line" else 2
        if len(vals["damping"]) != n or min(vals["damping"]) < 0:
            raise ctx.error("force", f"damping for '{model}' is {n} non-negative number(s)")
    return vals


def _integrator(ctx: _Ctx, data: dict) -> IntegratorSpec:
    vals = _check_table(ctx, "integrator", data, SCHEMA["integrator"])
    method = vals["method"]
    _unused(ctx, "integrator", data, ("method", *_METHOD_KEYS[method]), f"to method '{method}'")
    if method in ("hht", "genalpha") and "step" not in vals:
        raise ctx.error("integrator", f"method '{method}' needs key 'step' (s)")
    if "tolerance" in vals and not 0.0 < vals["tolerance"] < 1.0:
        raise ctx.error(
            "integrator",
            f"tolerance must lie in (0, 1) (a relative error), got {vals['tolerance']:g}",
        )
    if method == "auto":
        vals.setdefault("tolerance", DEFAULT_TOLERANCE)
    if "alpha" in vals and not -1.0 / 3.0 <= vals["alpha"] <= 0.0:
        raise ctx.error("integrator", f"alpha must lie in [-1/3, 0], got {vals['alpha']}")
    if "rho_inf" in vals and not 0.0 <= vals["rho_inf"] <= 1.0:
        raise ctx.error("integrator", f"rho_inf must lie in [0, 1], got {vals['rho_inf']}")
    if "newton_tol" in vals and vals["newton_tol"] >= 1:
        raise ctx.error("integrator", f"newton_tol must be < 1, got {vals['newton_tol']}")
    opts = tuple((k, v) for k, v in vals.items() if k != "method")
    return IntegratorSpec(method, opts)


def _output(ctx: _Ctx, data: dict, static: bool, load_steps: int) -> OutputSpec:
    vals = _check_table(ctx, "output", data, SCHEMA["output"])
    t_end = vals.get("t_end", 1.0 if static else None)
    if t_end is None:
        raise ctx.error("output", "missing required key 't_end'")
    given = [k for k in ("n_outputs", "dt", "times") if k in vals]
    if len(given) > 1:
        raise ctx.error("output", f"give one of n_outputs, dt, times (got {', '.join(given)})")
    if "times" in vals:
        t = np.asarray(vals["times"])
        if np.any(np.diff(t) <= 0) or t[0] < 0 or t[-1] > t_end:
            raise ctx.error("output", f"times must increase inside [0, t_end = {t_end}]")
        times = t
    elif "dt" in vals:
        n = round(t_end / vals["dt"])
        if n < 1 or abs(n * vals["dt"] - t_end) > 1e-9 * t_end:
            raise ctx.error("output", f"dt = {vals['dt']} does not divide t_end = {t_end}")
        times = np.linspace(0.0, t_end, n + 1)
    else:
        # statics: one output per load step unless asked otherwise
        default = load_steps + 1 if static else _DEFAULT_OUTPUTS
        times = np.linspace(0.0, t_end, vals.get("n_outputs", default))
    return OutputSpec(float(t_end), tuple(float(x) for x in times))


_AXES = ("x", "y", "z")


def _joint(ctx: _Ctx, name: str, data, functions: dict, dim: int) -> JointSpec:
    table = f"joints.{name}"
    vals = _check_table(ctx, table, data, SCHEMA["joints"])
    loc = _location(ctx, table, vals, allow_point=False, dim=dim)
    if loc is None:
        raise ctx.error(table, 'say where: at = "start"/"end", node = <index> or point = [x, y]')
    if vals["type"] == "rigid" and loc.point is None:
        raise ctx.error(table, "a rigid joint replaces the converter's pin at point = [x, y]")
    comps = {}
    if vals["type"] == "prescribed":
        for i, ax in enumerate(_AXES[:dim]):
            if ax in vals:
                comps[i] = _function(ctx, table, ax, vals[ax], functions)
        if dim == 2 and "z" in vals:
            raise ctx.error(table, "key 'z' does not apply to a 2-D element")
        if not comps:
            raise ctx.error(table, "prescribed needs at least one of " + ", ".join(_AXES[:dim]))
    else:
        _unused(ctx, table, data, ("type", "at", "node", "point"), f"to type '{vals['type']}'")
    return JointSpec(name, vals["type"], loc, vals["kind"], tuple(sorted(comps.items())))


def _load(ctx: _Ctx, name: str, data, functions: dict, dim: int) -> LoadSpec:
    table = f"loads.{name}"
    vals = _check_table(ctx, table, data, SCHEMA["loads"])
    kind = vals["type"]
    n_val = (1 if dim == 2 else 3) if kind == "moment" else dim
    if len(vals["value"]) != n_val:
        what = "the moment about z" if kind == "moment" and dim == 2 else f"{n_val} components"
        raise ctx.error(table, f"value must be {what} ({len(vals['value'])} given)")
    fn = (
        _function(ctx, table, "function", vals["function"], functions)
        if "function" in vals
        else None
    )
    part = _part_of(ctx, table, vals)
    if kind == "distributed":
        _unused(ctx, table, data, ("type", "value", "elements", "function", "part"),
                "to a distributed load")
        return LoadSpec(name, kind, vals["value"], None, vals.get("elements"), fn, part)
    if "elements" in vals:
        raise ctx.error(table, "key 'elements' applies to distributed loads only")
    loc = _location(ctx, table, vals, allow_point=True, dim=dim)
    if loc is None:
        raise ctx.error(table, "say where: at, node, element (+ xi), fraction or point")
    return LoadSpec(name, kind, vals["value"], loc, None, fn, part)


_PROBE_KEYS = {
    "position": ("at", "node", "element", "xi", "fraction", "point"),
    "displacement": ("at", "node", "element", "xi", "fraction", "point"),
    "velocity": ("at", "node", "element", "xi", "fraction", "point"),
    "strain": ("at", "element", "xi", "fraction", "point", "component"),
    "gradients": ("at", "node", "element", "xi", "fraction", "point"),
    "energy": (),
    "reaction": ("joint",),
    "pin_force": ("joint",),  # a joint of the mesh, checked when the mesh is built
    "relative_rotation": ("elements", "xis"),
    "body": ("body", "coordinate"),
    "force": ("item",),
    "contact": ("item", "body"),
    "driver": ("item",),
    "slip": ("item",),
    "tension": ("between", "offset", "point"),
    "tension_field": ("between", "offset", "point"),
    "strain_profile": (),
    "momentum": (),
    "joint_force": ("joint",),
}
#: Mesh probes that take ``part`` (a ``[parts.<name>]``; default the first part).
_PART_PROBES = ("position", "displacement", "velocity", "strain", "gradients", "reaction",
                "relative_rotation",
                "strain_profile")
#: The multibody tables a probe's ``body`` / ``item`` must name.
_PROBE_TARGETS = {"body": "bodies", "force": "forces", "contact": "contacts", "driver": "drivers",
                  "slip": "contacts", "joint_force": "joints"}


def _probe(ctx: _Ctx, name: str, data, part_joints: dict, dim: int, system=None) -> ProbeSpec:
    """``part_joints``: part name (None: the first) -> its mesh joints."""
    table = f"probes.{name}"
    vals = _check_table(ctx, table, data, SCHEMA["probes"])
    q = vals["quantity"]
    part_key = ("part",) if q in _PART_PROBES else ()
    _unused(ctx, table, data, ("quantity", *_PROBE_KEYS[q], *part_key), f"to quantity '{q}'")
    part = _part_of(ctx, table, vals)
    joints = part_joints.get(part, {})
    if q == "joint_force" and vals.get("joint") in joints:
        raise ctx.error(table, f"[joints.{vals['joint']}] is a joint of the mesh, eliminated "
                        "with no multiplier: its force is quantity 'reaction' or 'pin_force'")
    if q in _PROBE_TARGETS:
        key, tab = _PROBE_KEYS[q][0], _PROBE_TARGETS[q]
        names = getattr(system, tab, None) or {}
        if key not in vals:
            raise ctx.error(table, f"quantity '{q}' needs key '{key}' (a [{tab}.*] name)")
        if vals[key] not in names:
            raise ctx.error(table, f"{key} = '{vals[key]}' names no [{tab}.{vals[key]}]"
                            + (_suggest(vals[key], names) if names else ""))
        return _target_probe(ctx, table, name, q, vals, system)
    if q in ("tension", "tension_field"):
        return _tension_probe(ctx, table, name, q, vals, system, dim)
    if q in ("strain_profile", "momentum"):
        return ProbeSpec(name, q, part=part)
    loc = (
        _location(ctx, table, vals, allow_point=True, dim=dim)
        if q in ("position", "displacement", "velocity", "strain", "gradients")
        else None
    )
    if q in ("position", "displacement", "velocity", "strain", "gradients") and loc is None:
        raise ctx.error(
            table, f"quantity '{q}' needs a location: at, node, element (+ xi) or fraction"
        )
    if q == "strain" and dim == 2 and "z" in vals.get("component", ""):
        raise ctx.error(table, f"component '{vals['component']}' does not exist in 2-D")
    if q == "pin_force" and "joint" not in vals:
        raise ctx.error(table, "quantity 'pin_force' needs key 'joint' (a joint of the mesh)")
    if q == "reaction":
        if "joint" not in vals:
            raise ctx.error(table, "quantity 'reaction' needs key 'joint'")
        if vals["joint"] not in joints:
            where = f"parts.{part}.joints" if part else "joints"
            raise ctx.error(
                table,
                f"joint = '{vals['joint']}' names no [{where}.{vals['joint']}]"
                + (_suggest(vals["joint"], joints) if joints else ""),
            )
    elements, xis = vals.get("elements", ()), vals.get("xis", (1.0, 0.0))
    if q == "relative_rotation":
        if len(elements) != 2 or len(xis) != 2:
            raise ctx.error(
                table, "relative_rotation needs elements = [i, j] and optionally xis = [xi_i, xi_j]"
            )
        if min(elements) < 0 or not all(0.0 <= x <= 1.0 for x in xis):
            raise ctx.error(table, "elements must be >= 0 and xis in [0, 1]")
        if dim != 2:
            raise ctx.error(table, "relative_rotation is defined for planar (2-D) scenes only")
    return ProbeSpec(
        name,
        q,
        loc,
        vals["component"],
        vals.get("joint"),
        tuple(elements),
        tuple(xis) if q == "relative_rotation" else (),
        part=part,
    )


def _target_probe(ctx: _Ctx, table: str, name: str, q: str, vals: dict, system) -> ProbeSpec:
    """A probe of a multibody item; ``coordinate`` picks one of a body's, ``body`` one wheel of
    a belt contact."""
    target = vals[_PROBE_KEYS[q][0]]
    if q == "body" and "coordinate" in vals and system.bodies[target]["type"] == "spatial":
        raise ctx.error(table, f"[bodies.{target}] is a spatial body: its probe is every "
                        "coordinate (r, u, v, w and their rates), without 'coordinate'")
    if q == "contact" and "body" in vals:
        contact = system.contacts[target]
        if vals["body"] not in contact.get("wheels", ()):
            raise ctx.error(table, f"body = '{vals['body']}' is not a wheel of [contacts.{target}]"
                            + _suggest(vals["body"], contact.get("wheels", ())))
    if q == "slip" and system.contacts[target]["type"] != "belt":
        raise ctx.error(table, f"quantity 'slip' is the slip of a belt; [contacts.{target}] is "
                        f"a {system.contacts[target]['type']} contact")
    return ProbeSpec(name, q, target=target, coordinate=vals.get("coordinate"),
                     body=vals.get("body") if q == "contact" else None)


def _tension_probe(ctx: _Ctx, table: str, name: str, q: str, vals: dict, system, dim: int
                   ) -> ProbeSpec:
    """The axial force near a spatial point: ``point``, or the midpoint of the centres of the
    two ``between`` bodies plus ``offset`` (a span's middle)."""
    if ("point" in vals) == ("between" in vals):
        raise ctx.error(table, f"quantity '{q}' needs point = [x, y] or between = [BODY, BODY]")
    if "offset" in vals and "between" not in vals:
        raise ctx.error(table, "key 'offset' goes with 'between'")
    bodies, between = getattr(system, "bodies", None) or {}, vals.get("between", ())
    for b in (b for b in between if b not in bodies):
        raise ctx.error(table, f"between names '{b}', no [bodies.{b}]"
                        + (_suggest(b, bodies) if bodies else ""))
    if between and len(between) != 2:
        raise ctx.error(table, f"between names two bodies, got {len(between)}")
    for key in ("point", "offset"):
        if key in vals and len(vals[key]) not in (2, dim):
            raise ctx.error(table, f"{key} must have 2 components (the wheels' plane)")
    return ProbeSpec(name, q, between=tuple(between),
                     offset=tuple(vals.get("offset", vals.get("point", (0.0, 0.0))))[:2])


# ------------------------------------------------------------------------------------ the scene
def apply_overrides(doc: dict, overrides) -> dict:
    """A copy of the TOML document ``doc`` with dotted keys set: ``overrides`` is a mapping or
    ``(key, value)`` pairs, e.g. ``{"output.t_end": 0.5}`` (``--set``, sweeps, ladders)."""
    doc = copy.deepcopy(doc)
    items = overrides.items() if isinstance(overrides, dict) else overrides
    for dotted, value in items:
        keys = dotted.split(".")
        node = doc
        for k in keys[:-1]:
            nxt = node.setdefault(k, {})
            if not isinstance(nxt, dict):
                raise SceneError(f"--set {dotted}: '{k}' is a value, not a table")
            node = nxt
        node[keys[-1]] = copy.deepcopy(value)
    return doc


def parse_scene(doc: dict, path: str | Path = "<scene>", overrides: dict | None = None) -> Scene:
    """Validate a TOML document (as a dict) and return the :class:`Scene`.

    Parameters
    ----------
    doc : dict
        The parsed TOML.
    path : str or Path
        File name used in messages and to resolve relative CAD paths.
    overrides : dict, optional
        Dotted keys to set before validation, e.g. ``{"output.t_end": 0.5}``.

    Raises
    ------
    SceneError
        One line naming the file, table and key.
    """
    doc = apply_overrides(doc, overrides or {})
    parts = doc.get("parts")
    ctx = _Ctx(Path(path), tuple(parts) if isinstance(parts, dict) else ())
    valid = [*SCHEMA, *SYSTEM_TABLES]
    for key in doc:
        if key not in valid:
            raise ctx.error(
                "", f"unknown table [{key}]" + _suggest(key, valid).replace("keys", "tables")
            )
    element, dim, plate, (force, material, section, geometry) = _first_part(ctx, doc)
    head = _check_table(ctx, "scene", doc.get("scene", {}), SCHEMA["scene"])
    integrator = _integrator(ctx, doc.get("integrator", {}))
    output = _output(
        ctx,
        doc.get("output", {}),
        integrator.method == "static",
        integrator.option("load_steps", _DEFAULT_LOAD_STEPS),
    )
    gravity = None
    if "gravity" in doc:
        gravity = _check_table(ctx, "gravity", doc["gravity"], SCHEMA["gravity"])["g"]
        if len(gravity) != dim:
            what = f"the element is {dim}-D" if element else f"the bodies are {dim}-D"
            raise ctx.error("gravity", f"g has {len(gravity)} components, {what}")
    init = _check_table(ctx, "initial", doc.get("initial", {}), SCHEMA["initial"])
    if init and integrator.method == "static":
        raise ctx.error("initial", "initial velocities mean nothing to method 'static'")
    if "velocity" in init and len(init["velocity"]) != dim:
        raise ctx.error(
            "initial", f"velocity has {len(init['velocity'])} components, the element is {dim}-D"
        )
    if "angular_velocity" in init and isinstance(init["angular_velocity"], tuple) != (dim == 3):
        raise ctx.error("initial", "angular_velocity is a rate about z (rad/s) in 2-D, "
                        "[wx, wy, wz] (rad/s) in 3-D")
    if "prestretch" in init and not (init["prestretch"] < 1.0 and element.startswith("cable")):
        raise ctx.error("initial", "prestretch is a cable's initial stretch in [0, 1) (a beam's "
                        f"section gradients would stretch too), got {init['prestretch']:g} on "
                        f"{element}")
    functions = {
        name: _make_function(ctx, f"functions.{name}", body)
        for name, body in _named(ctx, doc, "functions").items()
    }
    if plate:
        if init:
            raise ctx.error("initial", "a plate scene starts at rest in its reference")
        if ctx.parts:
            raise ctx.error(f"parts.{ctx.parts[0]}", "a plate scene has one part")
        spec = parse_plate(
            ctx, doc, _check_table, _named,
            lambda c, table, key, v: _function(c, table, key, v, functions), SCHEMA,
        )
        geometry = Geometry(spec.geometry["type"], file=spec.geometry.get("file"))
        return Scene(path=ctx.path, name=head.get("name", ctx.path.stem),
                     description=head["description"], geometry=geometry, element=element,
                     dim=dim, material=material, section={"thickness": spec.thickness},
                     force=force, gravity=gravity, integrator=integrator, output=output,
                     raw=doc, plate=spec)
    raw_joints = _named(ctx, doc, "joints")
    between = {n: b for n, b in raw_joints.items() if b.get("type") in MARKER_JOINTS}
    joints = {
        n: _joint(ctx, n, b, functions, dim) for n, b in raw_joints.items() if n not in between
    }
    parts = _parts(ctx, doc, dim, functions)
    system = _system(ctx, doc, dim, functions, between)
    if (system or parts) and integrator.method == "static":
        raise ctx.error("integrator", "method 'static' does not take bodies, drivers, forces, "
                        "contacts or parts (use hht or genalpha)")
    _part_names(ctx, parts, system)
    loads = tuple(_load(ctx, n, b, functions, dim) for n, b in _named(ctx, doc, "loads").items())
    part_joints = {None: joints, **{p.name: {j.name: j for j in p.joints} for p in parts}}
    probes = tuple(
        _probe(ctx, n, b, part_joints, dim, system) for n, b in _named(ctx, doc, "probes").items()
    )
    return Scene(
        path=ctx.path,
        name=head.get("name", ctx.path.stem),
        description=head["description"],
        geometry=geometry,
        element=element,
        dim=dim,
        material=material,
        section=section,
        force=force,
        gravity=gravity,
        velocity=init.get("velocity"),
        angular_velocity=init.get("angular_velocity"),
        prestretch=init.get("prestretch", 0.0),
        integrator=integrator,
        output=output,
        joints=tuple(joints.values()),
        loads=loads,
        probes=probes,
        raw=doc,
        system=system if system else None,
        parts=parts,
    )


def _first_part(ctx: _Ctx, doc: dict):
    """``(element, dim, plate, (force, material, section, geometry))`` of the first part; a
    scene without ``[geometry]`` and ``[parts.*]`` is one of rigid bodies (element None, empty
    tables: icada.scenes.bodies_only)."""
    if "geometry" not in doc and not ctx.parts:
        ctx.meshless = True
        return None, body_only_dim(ctx, doc), False, ({}, {}, {}, None)
    # [integrator] is optional: without it the scene runs with method "auto" (docs/scenes.md)
    for key in ("geometry", "element", "material", "section", "force"):
        if key not in doc:
            raise ctx.error("", f"missing required table [{key}]")
    element = _check_table(ctx, "element", doc["element"], SCHEMA["element"])["type"]
    plate = element in PLATE_ELEMENTS
    return element, ELEMENT_DIMS[element], plate, _mesh_tables(ctx, doc, element, plate)


def _mesh_tables(ctx: _Ctx, doc: dict, element: str, plate: bool = False):
    """``(force, material, section, geometry)`` of one part: the top-level tables of the first,
    the sub-tables of a ``[parts.<name>]`` (its context names them)."""
    dim = ELEMENT_DIMS[element]
    force = _force(ctx, doc["force"], element)
    material = _material(ctx, doc["material"], force["model"])
    section = {} if plate else _section(ctx, doc["section"], element)
    geometry = None if plate else _geometry(ctx, doc["geometry"], dim, element)
    return force, material, section, geometry


def _parts(ctx: _Ctx, doc: dict, dim: int, functions: dict) -> tuple[Part, ...]:
    """The ``[parts.<name>]`` tables: each a flexible part validated as the first one is."""
    out = []
    for name, data in _named(ctx, doc, "parts").items():
        for key in PART_TABLES[:5]:
            if key not in data:
                raise ctx.error("", f"missing required table [parts.{name}.{key}]")
        _check_table(ctx, f"parts.{name}", data, SCHEMA["parts"])
        pctx = _PartCtx(ctx, name)
        element = _check_table(pctx, "element", data["element"], SCHEMA["element"])["type"]
        if element in PLATE_ELEMENTS:
            raise pctx.error("element", f"type '{element}': a part is a line mesh (a plate is a "
                             "scene of its own)")
        if ELEMENT_DIMS[element] != dim:
            raise pctx.error("element", f"type '{element}' is {ELEMENT_DIMS[element]}-D, the "
                             f"first part ([element]) is {dim}-D")
        force, material, section, geometry = _mesh_tables(pctx, data, element)
        joints = []
        for n, b in _named(pctx, data, "joints").items():
            if b.get("type") in MARKER_JOINTS:
                raise pctx.error(f"joints.{n}", f"type '{b['type']}' joins markers: write it "
                                 f"as a top-level [joints.{n}] with part = '{name}' in a marker")
            joints.append(_joint(pctx, n, b, functions, dim))
        out.append(Part(name, geometry, element, dim, material, section, force, tuple(joints)))
    return tuple(out)


def _part_names(ctx: _Ctx, parts, system) -> None:
    """A part's name is no body's, force element's or contact's (results name them all)."""
    taken = {t: getattr(system, t, None) or {} for t in ("bodies", "forces", "contacts")}
    for p in parts:
        for table, names in taken.items():
            if p.name in names:
                raise ctx.error(f"parts.{p.name}", f"the name '{p.name}' is also a "
                                f"[{table}.{p.name}] table: give the part its own name")


def _system(ctx: _Ctx, doc: dict, dim: int, functions: dict, joints: dict):
    """The multibody tables (icada.scenes.system) with this parser's checkers."""

    def location(table, key, v):
        if ctx.meshless:
            raise mesh_marker_error(ctx, table, key)
        vals = _check_table(ctx, f"{table}] [{key}", v, _MARKER_LOCATION)
        _part_of(ctx, f"{table}] [{key}", vals)
        return _location(ctx, table, vals, allow_point=True)

    def function(ctx_, table, key, v):
        return _function(ctx_, table, key, v, functions)

    return parse_system(ctx, doc, dim, _check_table, _named, function, location, joints)


#: Largest scene file read (scenes are a few kB; /dev/zero or a stray large file is refused).
MAX_SCENE_BYTES = 16 * 2**20


def load_scene(path: str | Path, overrides: dict | None = None) -> Scene:
    """Read and validate a scene file, bounded as ``icada simulate`` bounds it.

    Parameters
    ----------
    path : str or Path
        The ``.toml`` scene.
    overrides : dict, optional
        Dotted keys replacing values of the file, e.g. ``{"output.t_end": 0.5}`` (tests shorten runs
        this way).

    Raises
    ------
    SceneError
        File missing, larger than :data:`MAX_SCENE_BYTES`, not TOML, a count or step beyond the
        bounds of :func:`icada.commands._progress.check_document`, or not a valid scene (one line
        naming the file and key).
    """
    from icada.commands._progress import check_document  # the bounds the CLI applies
    from icada.errors import IcadaError

    path = Path(path)
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_SCENE_BYTES + 1)
        if len(raw) > MAX_SCENE_BYTES:
            raise SceneError(f"{path}: larger than {MAX_SCENE_BYTES // 2**20} MiB, not a scene "
                             "file")
        text = raw.decode("utf-8")
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: cannot read ({exc})") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    try:
        check_document(path, apply_overrides(doc, overrides or {}))
    except SceneError:
        raise
    except IcadaError as exc:
        raise SceneError(str(exc)) from None
    return parse_scene(doc, path, overrides)
