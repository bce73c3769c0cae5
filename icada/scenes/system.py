"""The multibody tables of a scene, built into one :class:`solver.multibody.MultibodySystem`.

Around the flexible part (``[geometry]``, ``[element]``, ... of docs/scenes.md), or without one
(a scene of rigid bodies only: :mod:`icada.scenes.bodies_only`), a scene may hold rigid bodies and
what acts between items, each a named table:

* ``[bodies.NAME]`` — a planar rigid body (mass, inertia, position, angle, velocities; a
  ``radius`` makes it a wheel that contacts can use) or, in 3-D, a spatial one;
* ``[drivers.NAME]`` — a prescribed coordinate of a body (eliminated, not a multiplier);
* ``[forces.NAME]`` — spring-dampers, bushings, rotational spring-dampers, forces and torques
  between markers;
* ``[contacts.NAME]`` — a belt on wheels, the mesh on a ground plane, or chain pins on a
  sprocket's teeth or on rollers;
* ``[joints.NAME]`` of type ``revolute``, ``prismatic``, ``fixed`` (or, in 3-D, ``spherical``)
  between two markers.

A 3-D scene may hold planar bodies turning in the x–y plane, their drivers, torques and belt
contacts (a spatial belt on its pulleys), and spatial bodies joined by spatial joints about a
world ``axis`` (:mod:`solver.spatial_joints`) and spring-dampers; a spatial body with a
``radius`` is a wheel of belt, sprocket and roller contacts about its third axis
(:mod:`solver.contact.wheels`); the other force elements are planar.

A marker is ``"BODY"`` (the body's origin), ``{body = "BODY", point = [x, y]}`` (a point of its
frame; ``[x, y, z]`` of a spatial body), ``{ground = [x, y]}`` (``[x, y, z]`` in 3-D), or a point
of a mesh: ``{at = "end"}``, ``{node = 3}``, ``{element = 2, xi = 0.5}``, with ``part = "NAME"``
on a ``[parts.NAME]``. Every problem is one line naming the file, the table and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from icada.errors import SceneError
from icada.scenes.schema import Field
from icada.scenes.system_contacts import body_point, build_contacts

__all__ = ["SYSTEM_SCHEMA", "SYSTEM_TABLES", "SystemSpec", "build_system", "parse_system"]

#: Named tables of the multibody system.
SYSTEM_TABLES = ("bodies", "drivers", "forces", "contacts")
#: Joint types between markers (the others in [joints.*] act on mesh nodes).
MARKER_JOINTS = ("revolute", "prismatic", "fixed", "spherical")
FORCE_TYPES = ("spring_damper", "bushing", "rotational", "force", "torque", "axial_torque",
               "axle_drive")
CONTACT_TYPES = ("belt", "ground", "sprocket", "roller")

SYSTEM_SCHEMA: dict[str, dict[str, Field]] = {
    "bodies": {
        "type": Field("str", default="planar", choices=("planar", "spatial")),
        "mass": Field("positive", required=True),
        "inertia": Field("inertia", required=True),
        "position": Field("vector", default=(0.0, 0.0)),
        "angle": Field("number", default=0.0),
        "velocity": Field("vector", default=(0.0, 0.0)),
        "omega": Field("rate", default=0.0),
        "gravity": Field("bool", default=True),
        "radius": Field("positive"),
        "width": Field("positive"),
    },
    "drivers": {
        "body": Field("str", required=True),
        "coordinate": Field("str", required=True, choices=("x", "y", "z", "theta")),
        "position": Field("function"),
        "velocity": Field("function"),
        "relative_to": Field("str"),
    },
    "forces": {
        "type": Field("str", required=True, choices=FORCE_TYPES),
        "first": Field("marker"),
        "second": Field("marker"),
        "body": Field("str"),
        "stiffness": Field("numbers"),
        "damping": Field("numbers"),
        "free_length": Field("nonnegative"),
        "free_angle": Field("number", default=0.0),
        "preload": Field("number", default=0.0),
        "value": Field("numbers"),
        "function": Field("function"),
    },
    "contacts": {
        "type": Field("str", required=True, choices=CONTACT_TYPES),
        "wheels": Field("strs"),
        "stiffness": Field("positive", required=True),
        "damping": Field("nonnegative", default=0.0),
        "mu": Field("nonnegative", default=0.0),
        "slope": Field("positive", default=1.0e6),
        "points_per_element": Field("posint", default=4),
        "points_across": Field("posint", default=1),
        "surface": Field("number", default=0.0),
        "normal": Field("vector"),
        "point": Field("vector"),
        "offset": Field("nonnegative", default=0.0),
        "width": Field("positive"),
        "teeth": Field("posint"),
        "pin_radius": Field("positive"),
        "tip_radius": Field("positive"),
        "arc_radius": Field("positive"),
        "phase": Field("number"),
        "links": Field("strs"),
        "pin": Field("vector"),
        "pins": Field("points"),
        "weights": Field("numbers"),
        "part": Field("str"),
    },
}

#: Keys each force type needs and allows (beyond ``type``).
_FORCE_KEYS = {
    "spring_damper": (("first", "second", "stiffness"), ("damping", "free_length", "preload")),
    "bushing": (("first", "second", "stiffness"), ("damping",)),
    "rotational": (("body", "stiffness"), ("damping", "free_angle", "preload", "first")),
    "force": (("first", "value"), ("function",)),
    "torque": (("body", "value"), ("function",)),
    "axial_torque": (("first", "value"), ("function",)),
    "axle_drive": (("first", "body", "damping", "value"), ("function",)),
}
_CONTACT_KEYS = {
    "belt": (("wheels",), ("damping", "mu", "slope", "points_per_element", "points_across",
                           "surface")),
    "ground": ((), ("damping", "mu", "slope", "points_per_element", "normal", "point",
                    "offset", "width", "links", "pin", "pins", "weights")),
    "sprocket": (("wheels", "teeth", "pin_radius", "tip_radius", "arc_radius"),
                 ("damping", "mu", "slope", "points_per_element", "phase", "links", "pin",
                  "pins", "weights")),
    "roller": (("wheels",), ("damping", "mu", "slope", "points_per_element", "links", "pin",
                             "pins", "weights")),
}


@dataclass(frozen=True)
class Marker:
    """A parsed marker: ``kind`` ``"body"``, ``"ground"`` or ``"mesh"``."""

    kind: str
    body: str | None = None
    point: tuple[float, ...] = (0.0, 0.0)
    location: object = None


@dataclass(frozen=True)
class SystemSpec:
    """The validated multibody tables: dicts name -> values (markers parsed)."""

    bodies: dict = field(default_factory=dict)
    drivers: dict = field(default_factory=dict)
    forces: dict = field(default_factory=dict)
    contacts: dict = field(default_factory=dict)
    joints: dict = field(default_factory=dict)

    def __bool__(self) -> bool:
        return any((self.bodies, self.drivers, self.forces, self.contacts, self.joints))


# ------------------------------------------------------------------------------------- parsing
def _marker(ctx, table: str, key: str, v, bodies: dict, location, dim: int = 2) -> Marker:
    """A marker value (see the module docstring); points have the components of the body's
    frame (a spatial body's 3) or, for the ground, the scene's ``dim``."""
    if isinstance(v, str):
        if v not in bodies:
            raise ctx.error(table, f"{key} = '{v}' names no [bodies.{v}] table"
                            + (f" (bodies: {', '.join(bodies)})" if bodies else ""))
        # the body's origin: a point of its frame's dimension (a spatial body's 3)
        return Marker("body", v, (0.0,) * (3 if bodies[v]["type"] == "spatial" else 2))
    if not isinstance(v, dict) or not v:
        raise ctx.error(table, f"{key} must be a body name or a marker table, got {v!r}")
    if "ground" in v:
        if set(v) != {"ground"}:
            raise ctx.error(table, f"{key}: a ground marker has only 'ground = [x, y]'")
        return Marker("ground", point=_point(ctx, table, key, v["ground"], dim))
    if "body" in v:
        extra = set(v) - {"body", "point"}
        if extra:
            raise ctx.error(table, f"{key}: unknown marker key '{sorted(extra)[0]}' "
                            "(a body marker has 'body' and 'point')")
        if v["body"] not in bodies:
            raise ctx.error(table, f"{key}: body '{v['body']}' names no [bodies.*] table")
        n = 3 if bodies[v["body"]]["type"] == "spatial" else 2
        return Marker("body", v["body"], _point(ctx, table, key, v.get("point", [0.0] * n), n))
    return Marker("mesh", location=location(table, key, v))


def _point(ctx, table: str, key: str, v, n: int = 2) -> tuple[float, ...]:
    if not (isinstance(v, list) and len(v) == n and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            for x in v)):
        what = "[x, y] (2" if n == 2 else "[x, y, z] (3"
        raise ctx.error(table, f"{key}: a point is {what} finite numbers), got {v!r}")
    return tuple(float(x) for x in v)


def _keys(ctx, table: str, data: dict, need, allow, kind: str) -> None:
    for k in need:
        if k not in data:
            raise ctx.error(table, f"type '{kind}' needs key '{k}'")
    extra = sorted(set(data) - {"type"} - set(need) - set(allow))
    if extra:
        raise ctx.error(table, f"key '{extra[0]}' does not apply to type '{kind}'")


def parse_system(ctx, doc: dict, dim: int, check, named, function, location,
                 joints: dict) -> SystemSpec:
    """Validate the multibody tables of ``doc``.

    Parameters
    ----------
    ctx
        The parser's error context (``ctx.error(table, message)``).
    dim : int
        The scene's dimension (bodies are planar: 2-D scenes only).
    check, named, function, location : callables
        The parser's table checker, named-table reader, function and location parsers.
    joints : dict name -> raw table
        The ``[joints.*]`` tables of a marker type (``revolute``, ``prismatic``, ``fixed``).
    """
    raw = {t: named(ctx, doc, t) for t in SYSTEM_TABLES}
    if not any(raw.values()) and not joints:
        return SystemSpec()
    if dim != 2:
        _spatial_scene(ctx, raw)
    bodies = {n: _body(ctx, n, b, check, dim) for n, b in raw["bodies"].items()}
    drivers = {n: _driver(ctx, n, d, bodies, check, function) for n, d in raw["drivers"].items()}
    forces = {n: _force(ctx, n, f, bodies, check, function, location, dim)
              for n, f in raw["forces"].items()}
    contacts = {n: _contact(ctx, n, c, bodies, check, dim) for n, c in raw["contacts"].items()}
    mj = {n: _marker_joint(ctx, n, j, bodies, location, dim) for n, j in joints.items()}
    names = [*bodies, *forces, *contacts]
    dup = {x for x in names if names.count(x) > 1}
    if dup:
        raise ctx.error("", f"the name '{sorted(dup)[0]}' is used by two tables of bodies, "
                        "forces or contacts")
    return SystemSpec(bodies, drivers, forces, contacts, mj)


def _body(ctx, name: str, data, check, dim: int) -> dict:
    """A planar body (x, y, θ) or, in a 3-D scene, a spatial one (natural coordinates, starting
    in the world axes: ``inertia`` its principal moments along them, ``omega`` a vector)."""
    table = f"bodies.{name}"
    b = check(ctx, table, data, SYSTEM_SCHEMA["bodies"])
    spatial = b["type"] == "spatial"
    n = 3 if spatial else 2
    if spatial:
        if dim != 3:
            raise ctx.error(table, "a spatial body moves in a 3-D scene (a 3-D element)")
        if "angle" in data:
            raise ctx.error(table, "key 'angle' applies to planar bodies (a spatial body "
                            "starts in the world axes)")
        if not isinstance(b["omega"], tuple):
            if "omega" in data:
                raise ctx.error(table, "omega of a spatial body is [wx, wy, wz] (rad/s, world "
                                "axes)")
            b["omega"] = (0.0, 0.0, 0.0)
        for key in ("position", "velocity"):
            if key not in data:
                b[key] = (0.0, 0.0, 0.0)
    if not spatial and isinstance(b["omega"], tuple):
        raise ctx.error(table, "omega of a planar body is one rate about z (rad/s)")
    if isinstance(b["inertia"], tuple) != spatial:
        raise ctx.error(table, "inertia is one moment about z (kg·m²) for a planar body, "
                        "[Jx, Jy, Jz] about the world axes for a spatial one")
    for key in ("position", "velocity"):
        if len(b[key]) != n:
            raise ctx.error(table, f"{key} must have {n} components ({b['type']} body)")
    return b


_SPATIAL_FORCES = ("in a 3-D scene the force elements are torques and rotational "
                   "spring-dampers on the planar bodies, spring-dampers between two planar "
                   "bodies, torques about the beam's axis, and spring-dampers and axle drives "
                   "between spatial bodies, the ground and points of the mesh")


def _spatial_scene(ctx, raw: dict) -> None:
    """A 3-D mesh with planar bodies (wheels turning in the x–y plane: a belt's pulleys, with
    their drivers, torques and belt contacts) and spatial bodies joined by spatial joints."""
    for name, f in raw["forces"].items():
        if f.get("type") not in ("torque", "rotational", "axial_torque", "spring_damper",
                                 "axle_drive"):
            raise ctx.error(f"forces.{name}", _SPATIAL_FORCES)
    for name, c in raw["contacts"].items():
        if c.get("type") not in ("belt", "ground", "sprocket", "roller") or "links" in c:
            raise ctx.error(f"contacts.{name}", "in a 3-D scene a contact is a belt, sprocket "
                            "or roller of the mesh on wheels (planar bodies turning in the x–y "
                            "plane, or spatial ones), or the mesh on the ground")


def _driver(ctx, name, data, bodies, check, function) -> dict:
    table = f"drivers.{name}"
    d = check(ctx, table, data, SYSTEM_SCHEMA["drivers"])
    for key in ("body", "relative_to"):
        if key in d and d[key] not in bodies:
            raise ctx.error(table, f"{key} = '{d[key]}' names no [bodies.{d[key]}] table")
    kinds = {bodies[d[k]]["type"] for k in ("body", "relative_to") if k in d}
    if len(kinds) > 1:
        raise ctx.error(table, "body and relative_to are a planar and a spatial body: a driver "
                        "relates the same coordinate of two bodies of one kind")
    spatial = "spatial" in kinds
    if spatial and d["coordinate"] == "theta":
        raise ctx.error(table, f"body = '{d['body']}' is a spatial body: drivers prescribe its "
                        "centre of mass x, y or z (its rotation is held by joints)")
    if not spatial and d["coordinate"] == "z":
        raise ctx.error(table, f"body = '{d['body']}' is a planar body: its coordinates are "
                        "x, y and theta")
    if "position" in d and "velocity" in d:
        raise ctx.error(table, "give position or velocity, not both")
    for key in ("position", "velocity"):
        if key in d:
            d[key] = function(ctx, table, key, d[key])
    return d


def _force(ctx, name, data, bodies, check, function, location, dim: int = 2) -> dict:
    table = f"forces.{name}"
    f = check(ctx, table, data, SYSTEM_SCHEMA["forces"])
    need, allow = _FORCE_KEYS[f["type"]]
    _keys(ctx, table, data, need, allow, f["type"])
    for key in ("first", "second"):
        if key in f:
            f[key] = _marker(ctx, table, key, f[key], bodies, location, dim)
    if dim == 3 and f["type"] == "spring_damper":  # in space, or both ends on planar bodies
        planar = [f[k].kind == "body" and bodies[f[k].body]["type"] == "planar"
                  for k in ("first", "second")]
        if any(planar) and not all(planar):
            raise ctx.error(table, _SPATIAL_FORCES)
    for key in ("body",):
        if key in f and f[key] not in bodies:
            raise ctx.error(table, f"body = '{f[key]}' names no [bodies.{f[key]}] table")
    if f["type"] == "rotational" and "first" in f and f["first"].kind != "body":
        raise ctx.error(table, "first of a rotational spring-damper is a body (or absent: ground)")
    if f["type"] == "axle_drive" and not all(  # solver.spatial_forces.AxleDrive
            m.kind == "body" and bodies[m.body]["type"] == "spatial"
            for m in (f["first"], Marker("body", f["body"]))):
        raise ctx.error(table, "an axle drive turns spatial body 'body' relative to spatial "
                        "body 'first' about body's third axis")
    if f["type"] == "axial_torque" and f["first"].kind != "mesh":
        raise ctx.error(table, "first of an axial torque is a point of the mesh (a beam3d's "
                        "section: at, node, element + xi)")
    if "function" in f:
        f["function"] = function(ctx, table, "function", f["function"])
    for key, n in (("stiffness", (1, 2)), ("damping", (1, 2)), ("value", (1, 2))):
        if key in f and len(f[key]) not in n:
            raise ctx.error(table, f"{key} has {len(f[key])} values (1, or 2 per axis)")
    if f["type"] in ("spring_damper", "rotational", "torque", "axial_torque",
                     "axle_drive") and any(
            len(f.get(k, (0,))) != 1 for k in ("stiffness", "damping", "value")):
        raise ctx.error(table, f"type '{f['type']}' takes one stiffness, damping and value")
    if f["type"] == "force" and len(f["value"]) != 2:
        raise ctx.error(table, "value of a force is [Fx, Fy] [N]")
    return f


def _contact(ctx, name, data, bodies, check, dim: int = 2) -> dict:
    table = f"contacts.{name}"
    c = check(ctx, table, data, SYSTEM_SCHEMA["contacts"])
    need, allow = _CONTACT_KEYS[c["type"]]
    # every contact on the mesh acts on any part (rigid-link pins have no mesh: checked below)
    _keys(ctx, table, data, need, allow + ("stiffness", "part"), c["type"])
    parts = getattr(ctx, "parts", ())
    if "part" in c and c["part"] not in parts:  # the mesh the contact acts on (first: none)
        raise ctx.error(table, f"part = '{c['part']}' names no [parts.{c['part']}] table"
                        + (f" (parts: {', '.join(parts)})" if parts else " (the scene has none)"))
    for w in c.get("wheels", ()):
        if w not in bodies:
            raise ctx.error(table, f"wheel '{w}' names no [bodies.{w}] table")
        if "radius" not in bodies[w]:
            raise ctx.error(f"bodies.{w}", f"is a wheel of [contacts.{name}]: it needs a radius")
    if c["type"] == "belt" and not c.get("wheels"):
        raise ctx.error(table, "a belt needs at least one wheel")
    if c["type"] in ("sprocket", "roller") or "links" in c:
        if "links" in c and ("width" in data or "part" in data):
            raise ctx.error(table, "keys width and part do not apply with links "
                            "(rigid-link pins on the ground)")
        _pin_keys(ctx, table, data, c, bodies)
    for key in ("normal", "point"):
        if key in c and len(c[key]) != dim:
            raise ctx.error(table, f"{key} must have {dim} components ({dim}-D scene)")
    return c


def _pin_keys(ctx, table: str, data: dict, c: dict, bodies: dict) -> None:
    """Pins of a sprocket or roller contact: the mesh's (``points_per_element``, default 1:
    the link ends) or a rigid-link chain's (``links`` and the ``pin`` in each link's frame, or
    ``pins`` one per link, with optional ``weights`` scaling the law at each)."""
    c["points_per_element"] = data.get("points_per_element", 1)
    if "links" in c:
        if "points_per_element" in data:
            raise ctx.error(table, "give links (a rigid-link chain) or points_per_element "
                            "(the mesh), not both")
        for b in c["links"]:
            if b not in bodies:
                raise ctx.error(table, f"link '{b}' names no [bodies.{b}] table")
        if len(c.get("pin", (0.0, 0.0))) != 2:
            raise ctx.error(table, "pin must have 2 components (a point of each link's frame)")
        if "pins" in c:
            if "pin" in c:
                raise ctx.error(table, "give pin (one point for every link) or pins (one per "
                                "link), not both")
            if len(c["pins"]) != len(c["links"]) or len(c["pins"][0]) != 2:
                raise ctx.error(table, f"pins must be {len(c['links'])} [x, y] points, one in "
                                f"each link's frame, got {len(c['pins'])} of "
                                f"{len(c['pins'][0])} components")
        w = c.get("weights")
        if w is not None and (len(w) != len(c["links"]) or min(w) <= 0):
            raise ctx.error(table, f"weights must be {len(c['links'])} positive numbers, one "
                            f"per link (the law's scale at its pin), got {len(w)}")
    else:
        for key in ("pin", "pins", "weights"):
            if key in c:
                raise ctx.error(table, f"key '{key}' applies with links (a rigid-link chain)")


def _marker_joint(ctx, name, data, bodies, location, dim: int = 2) -> dict:
    table = f"joints.{name}"
    allowed = {"type", "first", "second", "axis", "angle"}
    extra = sorted(set(data) - allowed)
    if extra:
        raise ctx.error(table, f"key '{extra[0]}' does not apply to type '{data['type']}'")
    for key in ("first", "second"):
        if key not in data:
            raise ctx.error(table, f"type '{data['type']}' needs key '{key}'")
    j = {"type": data["type"], "name": name}
    for key in ("first", "second"):
        j[key] = _marker(ctx, table, key, data[key], bodies, location, dim)
    if dim == 3 and not all(j[k].kind == "body" and bodies[j[k].body]["type"] == "planar"
                            for k in ("first", "second")):
        return _spatial_joint(ctx, table, data, j, bodies)
    if data["type"] == "spherical":
        raise ctx.error(table, "a spherical joint joins points in space; in the plane it is "
                        "type 'revolute'")
    on_mesh = sum(j[k].kind == "mesh" for k in ("first", "second"))
    if data["type"] == "prismatic" and on_mesh:
        raise ctx.error(table, "a prismatic joint is between bodies or a body and ground")
    if data["type"] == "fixed" and on_mesh == 2:
        raise ctx.error(table, "two points of the mesh are joined by the mesh's own joints "
                        "(a rigid junction), not a fixed joint between markers")
    if data["type"] == "fixed" and on_mesh and data.get("angle", 0.0) != 0.0:
        raise ctx.error(table, "a fixed joint to a point of the mesh holds its initial "
                        "orientation: angle must be 0")
    if "axis" in data:
        if data["type"] != "prismatic":
            raise ctx.error(table, "key 'axis' applies to prismatic joints only")
        j["axis"] = _point(ctx, table, "axis", data["axis"])
    angle = data.get("angle", 0.0)
    if not (isinstance(angle, (int, float)) and math.isfinite(angle)):
        raise ctx.error(table, f"angle must be a finite number [rad], got {angle!r}")
    j["angle"] = float(angle)
    return j


def _spatial_joint(ctx, table: str, data: dict, j: dict, bodies: dict) -> dict:
    """A joint of a 3-D scene: between spatial bodies, the ground and points of the mesh (a
    revolute, prismatic or fixed joint on the mesh needs a beam3d's section frame); revolute and
    prismatic about ``axis`` (world), ``spherical`` with none."""
    for key in ("first", "second"):
        m = j[key]
        if m.kind == "body" and bodies[m.body]["type"] != "spatial":
            raise ctx.error(table, f"{key}: body '{m.body}' is planar; joints in a 3-D scene "
                            "join two planar bodies (in the x–y plane) or spatial bodies, the "
                            "ground and points of the mesh")
    if "angle" in data:
        raise ctx.error(table, "key 'angle' applies to planar joints (a spatial joint keeps "
                        "the initial relative orientation)")
    kind = data["type"]
    if kind in ("revolute", "prismatic") and "axis" not in data:
        hint = " (type 'spherical' for a ball joint)" if kind == "revolute" else ""
        raise ctx.error(table, f"a {kind} joint in space needs axis = [x, y, z]{hint}")
    if "axis" in data:
        if kind == "spherical":
            raise ctx.error(table, "a spherical joint has no axis")
        axis = np.asarray(_point(ctx, table, "axis", data["axis"], 3))
        if not np.linalg.norm(axis) > 0:
            raise ctx.error(table, "axis must not be the zero vector")
        j["axis"] = tuple(axis / np.linalg.norm(axis))
    j["spatial"], j["angle"] = True, 0.0
    return j


# ------------------------------------------------------------------------------------ building
def build_system(scene, spec: SystemSpec, model, resolve, profile, parts: dict | None = None):
    """The :class:`~solver.multibody.MultibodySystem` of ``spec`` around ``model``.

    Parameters
    ----------
    scene : Scene
    spec : SystemSpec
    model : AncfModel or None
        The first part (None: a scene of rigid bodies only).
    resolve : callable ``(Location, table) -> (element, x)``
        Mesh locations (on the part ``Location.part``) to element-local points.
    profile : callable ``(TimeFunction, table, velocity: bool) -> solver profile``
    parts : dict name -> AncfModel, optional
        The ``[parts.<name>]`` after the first, in the system's order.
    """
    from solver.bodies import PlanarBody, SpatialBody
    from solver.drivers import Driver
    from solver.errors import SolverError
    from solver.multibody import MultibodySystem

    # planar bodies (also in a 3-D scene: wheels in the x–y plane) take gravity's x, y
    g = tuple(scene.gravity) if scene.gravity is not None else None
    bodies = [
        SpatialBody(n, b["mass"], np.diag(b["inertia"]), tuple(b["position"]),
                    velocity=tuple(b["velocity"]), omega=tuple(b["omega"]),
                    gravity=g if b["gravity"] else None)
        if b["type"] == "spatial" else
        PlanarBody(n, b["mass"], b["inertia"], tuple(b["position"]), b["angle"],
                   tuple(b["velocity"]), b["omega"], g[:2] if b["gravity"] and g else None)
        for n, b in spec.bodies.items()
    ]
    drivers = []
    for n, d in spec.drivers.items():
        kw = {}
        if "position" in d:
            kw["position"] = profile(d["position"], f"drivers.{n}", False)
        if "velocity" in d:
            kw["velocity"] = profile(d["velocity"], f"drivers.{n}", True)
        drivers.append(Driver(d["body"], d["coordinate"], relative_to=d.get("relative_to"),
                              name=n, **kw))
    models = {None: model, **(parts or {})} if model is not None else {}
    markers = _Markers(scene, resolve, spec.bodies, {k: m.mesh for k, m in models.items()})
    forces = [_force_item(n, f, markers, profile) for n, f in spec.forces.items()]
    joints = [_joint_item(j, markers) for j in spec.joints.values()]
    contacts = build_contacts(scene, spec, models, markers.index)
    try:
        return MultibodySystem(list(models.values()), bodies, contacts=contacts, joints=joints,
                               forces=forces, drivers=drivers)
    except SolverError as exc:
        raise SceneError(f"{scene.path}: {exc}") from None


class _Markers:
    """Scene markers → solver markers, and their initial positions; ``meshes`` maps a part's
    name (None: the first) to its mesh, in the system's order of parts."""

    def __init__(self, scene, resolve, bodies: dict, meshes: dict) -> None:
        self.scene, self.resolve, self.bodies, self.meshes = scene, resolve, bodies, meshes
        self.index = {name: k for k, name in enumerate(meshes)}

    def initial(self, m: Marker, table: str) -> np.ndarray:
        """Position ``(2,)`` [m] of marker ``m`` in the initial configuration."""
        if m.kind == "ground":
            return np.asarray(m.point)
        if m.kind == "body":
            return body_point(self.bodies[m.body], m.point)
        el, x = self.resolve(m.location, table)
        mesh = self.meshes[m.location.part]
        S = mesh.element.shape(np.array([[x, 0.0, 0.0]]), mesh.sizes[el : el + 1])[0, 0]
        e = mesh.e0[mesh.dof_map[el]].reshape(mesh.element.n_shape, mesh.element.dim)
        return S @ e

    def __call__(self, m: Marker, table: str):
        from solver.markers import BodyPoint, GroundPoint, MeshPoint, SpatialBodyPoint

        if m.kind == "body":
            spatial = self.bodies[m.body]["type"] == "spatial"
            return (SpatialBodyPoint if spatial else BodyPoint)(m.body, m.point)
        if m.kind == "ground":
            return GroundPoint(m.point)
        el, x = self.resolve(m.location, table)
        return MeshPoint(el, (x, 0.0, 0.0), part=self.index[m.location.part])


def _force_item(name: str, f: dict, markers: _Markers, profile):
    from solver.force_elements import (
        AxialTorque,
        BodyTorque,
        Bushing,
        PointForce,
        RotationalSpringDamper,
        SpringDamper,
    )

    table = f"forces.{name}"
    t = f["type"]
    scale = profile(f["function"], table, False) if "function" in f else None
    if isinstance(scale, tuple):  # a driver's exact profile of a smooth function: the function
        scale = f["function"]
    if t == "spring_damper":
        free = f.get("free_length")
        if free is None:  # the spring-damper is unstretched in the initial configuration
            free = float(np.linalg.norm(markers.initial(f["second"], table)
                                        - markers.initial(f["first"], table)))
        return SpringDamper(markers(f["first"], table), markers(f["second"], table),
                            f["stiffness"][0], f.get("damping", (0.0,))[0], free, f["preload"],
                            name=name)
    if t == "bushing":
        return Bushing(markers(f["first"], table), markers(f["second"], table), f["stiffness"],
                       f.get("damping", (0.0,)), name=name)
    if t == "rotational":
        first = f["first"].body if "first" in f else None
        return RotationalSpringDamper(first, f["body"], f["stiffness"][0],
                                      f.get("damping", (0.0,))[0], f["free_angle"], f["preload"],
                                      name=name)
    if t == "force":
        return PointForce(markers(f["first"], table), f["value"], scale=scale, name=name)
    if t == "axial_torque":
        return AxialTorque(markers(f["first"], table), f["value"][0], scale=scale, name=name)
    if t == "axle_drive":
        from solver.spatial_forces import AxleDrive

        return AxleDrive(f["first"].body, f["body"], f["damping"][0], f["value"][0],
                         scale=scale, name=name)
    return BodyTorque(f["body"], f["value"][0], scale=scale, name=name)


def _joint_item(j: dict, markers: _Markers):
    from solver.joints import FixedJoint, PinJoint, PrismaticJoint
    from solver.spatial_joints import (
        SpatialFixedJoint,
        SpatialPrismaticJoint,
        SpatialRevoluteJoint,
    )

    table = f"joints.{j['name']}"
    a, b = markers(j["first"], table), markers(j["second"], table)
    if j["type"] == "spherical":  # a pin of two points in space
        return PinJoint(a, b, j["name"])
    if j.get("spatial"):
        cls = {"revolute": SpatialRevoluteJoint, "prismatic": SpatialPrismaticJoint,
               "fixed": SpatialFixedJoint}[j["type"]]
        return cls(a, b, j.get("axis", (0.0, 0.0, 1.0)), j["name"])
    if j["type"] == "revolute":
        return PinJoint(a, b, j["name"])
    if j["type"] == "prismatic":
        return PrismaticJoint(a, b, j.get("axis", (1.0, 0.0)), j["angle"], j["name"])
    return FixedJoint(a, b, j["angle"], j["name"])
