"""Scenes of rigid bodies only: no ``[geometry]`` and no ``[parts.*]`` (docs/scenes.md).

Such a scene holds ``[bodies.*]`` and what acts between them (drivers, force elements,
joints between markers, rigid-link contacts), gravity, the integrator, the output and the
probes of the multibody items; the builder makes a :class:`solver.multibody.MultibodySystem`
without a flexible part. Everything that needs a mesh is refused here in one line naming the
table (and key) and saying a mesh is needed, before the tables themselves are validated.
"""

from __future__ import annotations

__all__ = ["MESH_PROBES", "body_only_dim", "mesh_marker_error"]

#: Probe quantities of the mesh (the others are of bodies, force elements, contacts, drivers,
#: joints between markers, or the whole system).
MESH_PROBES = ("position", "displacement", "velocity", "strain", "gradients", "reaction",
               "pin_force", "relative_rotation", "strain_profile", "tension", "tension_field",
               "slip")
#: Joint types that act on the nodes of the mesh.
_MESH_JOINTS = ("clamp", "pin", "prescribed", "rigid")
_NO_MESH = "needs a mesh (the scene has no [geometry])"
#: The top-level tables of the flexible part, and what a body-only scene uses instead.
_MESH_TABLES = {
    "element": "",
    "material": "",
    "section": "",
    "force": "; a force on a body is a [forces.*] table",
    "initial": "; a body's initial state is its velocity and omega",
}


def body_only_dim(ctx, doc: dict) -> int:
    """Check that ``doc`` (without ``[geometry]`` and ``[parts.*]``) is a scene of rigid bodies.

    Parameters
    ----------
    ctx : icada.scenes.checks.Ctx
        The parser's error context.
    doc : dict
        The TOML document (after overrides).

    Returns
    -------
    int
        The scene's dimension: 3 when a body is ``type = "spatial"``, else 2.

    Raises
    ------
    SceneError
        No bodies (a scene of nothing), or a table or key that needs a mesh.
    """
    bodies = doc.get("bodies")
    if not isinstance(bodies, dict) or not bodies:
        raise ctx.error("", "a scene needs [geometry] (a flexible part) or [bodies.*] (rigid "
                        "bodies); it has neither")
    for table, instead in _MESH_TABLES.items():
        if table in doc:
            raise ctx.error(table, f"{_NO_MESH}{instead}")
    _check_named(ctx, doc)
    method = doc.get("integrator", {}).get("method", "auto") if isinstance(
        doc.get("integrator"), dict) else "auto"
    if method == "auto":
        raise ctx.error("integrator", "method 'auto' (the default) chooses the step from the "
                        f"mesh's position error and {_NO_MESH}: give a method and its step, "
                        "e.g. method = \"hht\" and step = 1e-3")
    spatial = any(isinstance(b, dict) and b.get("type") == "spatial" for b in bodies.values())
    return 3 if spatial else 2


def _items(doc: dict, table: str):
    """``(name, table)`` of the named sub-tables of ``[table.*]`` (malformed ones are left to
    the validators)."""
    named = doc.get(table)
    if not isinstance(named, dict):
        return ()
    return ((n, t) for n, t in named.items() if isinstance(t, dict))


def _check_named(ctx, doc: dict) -> None:
    """Loads, mesh joints, mesh probes and mesh contacts refused (one line each)."""
    for name, _ in _items(doc, "loads"):
        raise ctx.error(f"loads.{name}", f"a load acts on the mesh and {_NO_MESH}; a force on "
                        "a body is a [forces.*] table of type 'force' or 'torque'")
    for name, j in _items(doc, "joints"):
        if j.get("type") in _MESH_JOINTS:
            raise ctx.error(f"joints.{name}", f"type '{j['type']}' holds a node of the mesh and "
                            f"{_NO_MESH}; between bodies: revolute, prismatic, fixed")
    for name, p in _items(doc, "probes"):
        if p.get("quantity") in MESH_PROBES:
            raise ctx.error(f"probes.{name}", f"quantity '{p['quantity']}' {_NO_MESH}; a "
                            "body's coordinates are quantity 'body'")
    for name, c in _items(doc, "contacts"):
        kind = c.get("type")
        if kind == "belt" or (kind in ("ground", "sprocket", "roller") and "links" not in c):
            raise ctx.error(f"contacts.{name}", f"type '{kind}' on the mesh {_NO_MESH}; a "
                            "rigid-link chain gives links = [BODY, ...] and pin = [x, y]"
                            if kind != "belt" else f"type 'belt' {_NO_MESH}")


def mesh_marker_error(ctx, table: str, key: str):
    """The one-line error of a mesh marker (``{at = ...}``, ``{node = ...}``, ``{element =
    ...}``, ...) in a scene without a mesh."""
    return ctx.error(table, f"{key}: a point of the mesh {_NO_MESH}; a marker of a body-only "
                     "scene is \"BODY\", {body = \"BODY\", point = [x, y]} or {ground = [x, y]}")
