"""Scenes of plates: ``[element] type = "plate"`` (thin, Kirchhoff–Love) or ``"fullplate"``
(fully parameterised, for rigid creases), their geometry, supports, pressure and probes.

The tables are the scene language's (docs/scenes.md, "Plates"): ``[geometry]`` a ``rectangle``
(``lengths``, ``divisions``, ``origin``), a CAD surface (``cad``) or a mesh file (``mesh``);
``[section] thickness``; ``[force] model`` one of the plate models of the registry;
``[joints.NAME] type = "edge"`` with ``x = VALUE`` or ``y = VALUE`` (the edge of reference nodes on
that line) and ``support`` (``pinned``, ``simply``, ``clamped``, ``fixed``: solver/plate_edges.py);
``[loads.NAME] type = "pressure"`` (Pa along the reference normal), ``"distributed"`` (N/m² of
fixed direction) or ``"force"`` at a ``point``;
``[probes.NAME]`` ``position``, ``displacement``, ``velocity`` at a reference ``point`` and
``energy``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from icada.scenes.builder import _err

__all__ = ["PLATE_ELEMENTS", "PlateSpec", "build_plate", "parse_plate"]

PLATE_ELEMENTS = ("plate", "fullplate")
_EDGE_SUPPORTS = ("pinned", "simply", "clamped", "fixed")
_PROBES = ("position", "displacement", "velocity", "energy")


@dataclass(frozen=True)
class PlateSpec:
    """The plate tables of a scene (validated)."""

    thickness: float
    geometry: dict
    edges: tuple = ()  # (name, axis 0/1, value, support)
    pressures: tuple = ()  # (name, p or (qx, qy, qz), elements, function)
    forces: tuple = ()  # (name, point (3,), value (3,), function)
    probes: tuple = ()  # (name, quantity, point (3,) or None)


def _vec3(ctx, table: str, key: str, v) -> tuple[float, float, float]:
    if len(v) not in (2, 3):
        raise ctx.error(table, f"{key} must have 2 or 3 components, got {len(v)}")
    return tuple(float(x) for x in v) + (0.0,) * (3 - len(v))


def parse_plate(ctx, doc: dict, check, named, function, schema) -> PlateSpec:
    """Validate the plate tables of ``doc`` (after ``[element]`` named a plate)."""
    sec = check(ctx, "section", doc["section"], schema["section"])
    if set(doc["section"]) != {"thickness"}:
        raise ctx.error("section", "a plate's section is its thickness: give only 'thickness'")
    geo = dict(doc["geometry"])
    kind = geo.get("type")
    allowed = {"rectangle": {"type", "lengths", "divisions", "origin"},
               "cad": {"type", "file", "tolerance", "kinks", "junctions"},
               "mesh": {"type", "file"}}
    if kind not in allowed:
        raise ctx.error("geometry", f"type '{kind}' does not make a plate: use rectangle, cad or "
                        "mesh")
    vals = check(ctx, "geometry", geo, schema["geometry"])
    extra = sorted(set(geo) - allowed[kind])
    if extra:
        raise ctx.error("geometry", f"key '{extra[0]}' does not apply to type '{kind}'")
    if kind == "rectangle":
        for key, n in (("lengths", 2), ("divisions", 2)):
            if key not in vals or len(vals[key]) != n:
                raise ctx.error("geometry", f"type 'rectangle' needs {key} = [a, b]")
        if min(vals["lengths"]) <= 0 or min(vals["divisions"]) < 1:
            raise ctx.error("geometry", "lengths must be > 0 and divisions >= 1")
        vals["origin"] = _vec3(ctx, "geometry", "origin", vals.get("origin", (0.0, 0.0)))
    else:
        if "file" not in vals:
            raise ctx.error("geometry", f"type '{kind}' needs key 'file'")
        path = (ctx.path.parent / vals["file"]).resolve()
        if not path.exists():
            raise ctx.error("geometry", f"file '{vals['file']}' not found (looked for {path})")
        vals["file"] = path
    edges, pressures, forces = [], [], []
    for name, body in named(ctx, doc, "joints").items():
        table = f"joints.{name}"
        if body.get("type") != "edge":
            raise ctx.error(table, "a plate's supports are type = \"edge\" (with x = or y = and "
                            "support)")
        extra = sorted(set(body) - {"type", "x", "y", "support"})
        if extra:
            raise ctx.error(table, f"key '{extra[0]}' does not apply to an edge support")
        lines = [k for k in ("x", "y") if k in body]
        if len(lines) != 1 or not isinstance(body[lines[0]], (int, float)):
            raise ctx.error(table, "give the edge as one of x = VALUE or y = VALUE (m)")
        support = body.get("support")
        if support not in _EDGE_SUPPORTS:
            raise ctx.error(table, f"support = {support!r} is not one of "
                            f"{', '.join(_EDGE_SUPPORTS)}")
        edges.append((name, "xy".index(lines[0]), float(body[lines[0]]), support))
    for name, body in named(ctx, doc, "loads").items():
        table = f"loads.{name}"
        vals_l = check(ctx, table, body, schema["loads"])
        fn = function(ctx, table, "function", vals_l["function"]) if "function" in vals_l else None
        if vals_l["type"] in ("pressure", "distributed"):
            n = 1 if vals_l["type"] == "pressure" else 3
            extra = sorted(set(body) - {"type", "value", "elements", "function"})
            if extra or len(vals_l["value"]) != n:
                what = "[p] (Pa)" if n == 1 else "[qx, qy, qz] (N/m²)"
                raise ctx.error(table, f"a {vals_l['type']} load is value = {what}, optionally "
                                "elements and function")
            value = vals_l["value"][0] if n == 1 else tuple(vals_l["value"])
            pressures.append((name, value, tuple(vals_l.get("elements", ())), fn))
        elif vals_l["type"] == "force":
            extra = sorted(set(body) - {"type", "value", "point", "function"})
            if extra or "point" not in vals_l:
                raise ctx.error(table, "a force on a plate is value = [Fx, Fy, Fz] at point = "
                                "[x, y, z]")
            forces.append((name, _vec3(ctx, table, "point", vals_l["point"]),
                           _vec3(ctx, table, "value", vals_l["value"]), fn))
        else:
            raise ctx.error(table, f"type '{vals_l['type']}' does not apply to a plate "
                            "(pressure, distributed or force)")
    probes = []
    for name, body in named(ctx, doc, "probes").items():
        table = f"probes.{name}"
        vals_p = check(ctx, table, body, schema["probes"])
        q = vals_p["quantity"]
        if q not in _PROBES:
            raise ctx.error(table, f"quantity '{q}' is not a plate probe ({', '.join(_PROBES)}; "
                            "strain fields are drawn by icada plot)")
        extra = sorted(set(body) - {"quantity", "point"})
        if extra:
            raise ctx.error(table, f"key '{extra[0]}' does not apply to a plate probe")
        if q != "energy" and "point" not in vals_p:
            raise ctx.error(table, f"quantity '{q}' needs point = [x, y, z] (reference, m)")
        pt = _vec3(ctx, table, "point", vals_p["point"]) if "point" in vals_p else None
        probes.append((name, q, pt))
    return PlateSpec(sec["thickness"], vals, tuple(edges), tuple(pressures), tuple(forces),
                     tuple(probes))


# ------------------------------------------------------------------------------------ building
def plate_mesh(scene, element):
    """The plate mesh of the scene's geometry, with its edge supports eliminated."""
    from solver.errors import SolverError
    from solver.mesh import Mesh
    from solver.plate_edges import edge_nodes, edge_supports

    spec, g = scene.plate, scene.plate.geometry
    try:
        if g["type"] == "rectangle":
            (a, b), (na, nb) = g["lengths"], g["divisions"]
            mesh = Mesh.rectangle(element, a, b, na, nb, origin=np.asarray(g["origin"]))
        elif g["type"] == "mesh":
            mesh = Mesh.load(g["file"])
            if mesh.element != element:
                raise _err(scene, "element", f"{element.name} of thickness {element.thickness} "
                           f"but the mesh file holds {mesh.element.name} of thickness "
                           f"{getattr(mesh.element, 'thickness', None)}")
        else:
            from icada.conversion import convert
            from icada.io import read

            mesh = convert(read(g["file"]), element=scene.element, tol=g.get("tolerance"),
                           kinks=g.get("kinks", "structural"),
                           junctions=g.get("junctions", "structural"),
                           thickness=spec.thickness).mesh
        edges = []
        for name, axis, value, support in spec.edges:
            try:
                nodes = edge_nodes(mesh, axis, value)
            except SolverError:
                nodes = np.zeros(0, dtype=int)
            if nodes.size == 0:
                raise _err(scene, f"joints.{name}", f"no reference node lies on {'xy'[axis]} = "
                           f"{value:g} m")
            edges.append((nodes, "r_y" if axis == 0 else "r_x", support))
        joints = edge_supports(mesh, edges) if edges else ()
        return mesh.with_joints(joints) if joints else mesh
    except SolverError as exc:
        raise _err(scene, "joints" if spec.edges else "geometry", str(exc)) from None


def _locate(scene, mesh, point, table: str) -> tuple[int, np.ndarray]:
    """The element and local point ``(x, y, 0)`` [m] of the mesh's reference surface nearest to
    ``point`` (samples on an 11 × 11 grid of each element: exact at corners and midpoints)."""
    from solver import kinematics as kin

    el, size = mesh.element, mesh.sizes
    s = np.linspace(0.0, 1.0, 11)
    gx, gy = np.meshgrid(s, s, indexing="ij")
    x = np.zeros((mesh.n_elements, s.size**2, 3))
    x[..., 0] = size[:, :1] * gx.ravel()[None]
    x[..., 1] = size[:, 1:2] * gy.ravel()[None]
    r = kin.position(el, mesh.element_coordinates(), size, x)
    d = np.linalg.norm(r - np.asarray(point), axis=-1)
    k, j = np.unravel_index(np.argmin(d), d.shape)
    if d[k, j] > 1e-6 * (1.0 + float(np.abs(r).max())):
        raise _err(scene, table, f"point {tuple(point)} is {d[k, j]:.3g} m off the plate")
    return int(k), x[k, j]


def plate_probes(scene, mesh, model) -> dict:
    """Probe callables ``(t, q, v) -> array`` of the plate scene."""
    from icada.scenes.probes import _energy
    from solver import kinematics as kin

    out = {}
    for name, q, point in scene.plate.probes:
        if q == "energy":
            out[name] = _energy(model)
            continue
        k, x = _locate(scene, mesh, point, f"probes.{name}")
        S = mesh.element.shape(x[None], mesh.sizes[k : k + 1])[0, 0]
        idx = mesh.dof_map[k].reshape(mesh.element.n_shape, 3)
        ref = kin.position(mesh.element, mesh.element_coordinates()[k : k + 1],
                           mesh.sizes[k : k + 1], x[None, None])[0, 0]
        if q == "velocity":
            out[name] = lambda t, q_, v, S=S, idx=idx: S @ model.coordinates(t, q_, v)[1][idx]
        elif q == "displacement":
            out[name] = lambda t, q_, v, S=S, idx=idx, ref=ref: (
                S @ model.coordinates(t, q_)[0][idx] - ref)
        else:
            out[name] = lambda t, q_, v, S=S, idx=idx: S @ model.coordinates(t, q_)[0][idx]
    return out


def build_plate(scene, scale):
    """``(mesh, model, q0, v0, probes)`` of a plate scene; ``scale(fn)`` is the builder's load
    scale (time function, or the load factor in statics)."""
    from icada.scenes.model import SceneModel
    from solver.elements import ELEMENTS
    from solver.errors import SolverError
    from solver.forces import Material
    from solver.forces.plate_loads import Pressure, SurfaceLoad
    from solver.model import PointLoad

    spec = scene.plate
    element = ELEMENTS[scene.element](thickness=spec.thickness)
    mesh = plate_mesh(scene, element)
    loads = []
    for name, p, elements, fn in spec.pressures:
        bad = [e for e in elements if not 0 <= e < mesh.n_elements]
        if bad:
            raise _err(scene, f"loads.{name}", f"element {bad[0]} is not in the mesh "
                       f"(0..{mesh.n_elements - 1})")
        if isinstance(p, tuple):  # a distributed load of fixed direction, per reference area
            loads.append(SurfaceLoad(p, elements, scale(fn)))
        else:
            loads.append(Pressure(p, elements, scale(fn)))
    for name, point, value, fn in spec.forces:
        k, x = _locate(scene, mesh, point, f"loads.{name}")
        loads.append(PointLoad(k, tuple(x), value, scale(fn)))
    m = scene.material
    gravity_scale = (lambda t: float(t)) if (scene.static and scene.gravity is not None) else None
    try:
        model = SceneModel(mesh, scene.force["model"],
                           Material(m["E"], m["nu"], m["rho"], m.get("mu"), m.get("k")),
                           gravity=scene.gravity, loads=loads, gravity_scale=gravity_scale)
    except SolverError as exc:
        raise _err(scene, "force", str(exc)) from None
    q0 = mesh.q0
    return mesh, model, q0, np.zeros_like(q0), plate_probes(scene, mesh, model)
