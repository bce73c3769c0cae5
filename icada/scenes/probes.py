"""Probe callables ``(t, q, v) -> ndarray`` for the ``[probes.<name>]`` tables.

=====================  =====================================================  ==========
quantity               value                                                  shape
=====================  =====================================================  ==========
position               r at the location (m)                                  (dim,)
displacement           r − R (reference position) (m)                         (dim,)
velocity               ṙ (m/s)                                                (dim,)
strain                 Green–Lagrange component (beams) / axial strain        (1,)
                       (cables, ``xx``)
energy                 kinetic, elastic, potential, total (J); with bodies:    (4,)
                       of the whole system (springs elastic, gravity of the
                       bodies and fixed-direction loads potential)
reaction               force of the support on the structure, per eliminated  (k,)
                       coordinate of the joint, kind by kind, component by
                       component (N for r; N·m for the gradients)
relative_rotation      angle (rad) from element i's tangent at xi_i to         (1,)
                       element j's at xi_j, about +z
pin_force              force (N) of an eliminated two-node mesh joint          (2 dim,)
                       (``joint`` = its name in the mesh file) on the element
                       of its first node, then on that of its second
body                   x, y (m), θ (rad), ẋ, ẏ (m/s), θ̇ (rad/s) of a body      (6,)
force                  a force element's force: tension of a spring-damper    (1,) / (2,)
                       (N), moment of a rotational one (N·m), force of a
                       bushing on its second marker (N)
contact                belt: torque of the belt on each wheel (N·m);          (k,) / (2,)
                       ground: resultant force of the ground (N)
driver                 generalized force the driver applies (N or N·m)        (1,)
slip                   a belt contact's largest slip speed (m/s)              (1,)
tension                axial force at the node nearest a spatial point (N)    (1,)
tension_field          recovered axial force at the nearest material point    (1,)
                       (N; icada.scenes.belt_probes)
strain_profile         ε_xx, ε_yy, ε_zz, ε_xz, area ratio at 5 points of      (n_el, 5, 5)
                       every element
=====================  =====================================================  ==========

A ``body`` probe with ``coordinate`` gives that one coordinate ``(1,)``; a belt ``contact`` probe
with ``body`` the torque on that wheel ``(1,)``.

The potential energy is gravity plus the dead point/distributed loads at their current magnitude
(``−Qᵀe``); moments are not included.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from icada.errors import SceneError
from icada.scenes.belt_probes import slip_probe, strain_profile, tension_probe
from icada.scenes.builder import _err, resolve_location
from icada.scenes.scene import ProbeSpec, Scene

__all__ = ["make_probes", "system_probes"]

#: A body probe's ``coordinate``: position, angle and their rates, in the probe's order.
_BODY_COORDINATES = ("x", "y", "theta", "vx", "vy", "omega")
_COMPONENT = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def _point_rows(mesh, el: int, x: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Shape row (value or ∂/∂x) at one point and the element's global indices (n_shape, d)."""
    e_ = mesh.element
    pt = np.array([[x, 0.0, 0.0]])
    size = mesh.sizes[el : el + 1]
    row = e_.shape(pt, size)[0, 0] if order == 0 else e_.shape_derivatives(pt, size, 1)[0, 0, 0]
    return row, mesh.dof_map[el].reshape(e_.n_shape, e_.dim)


def _kinematic(spec: ProbeSpec, scene: Scene, mesh, model) -> Callable:
    el, x = resolve_location(scene, mesh, spec.location, f"probes.{spec.name}")
    row, idx = _point_rows(mesh, el, x, 0)
    ref = row @ mesh.e0[idx]
    if spec.quantity == "velocity":
        return lambda t, q, v: row @ model.coordinates(t, q, v)[1][idx]
    if spec.quantity == "displacement":
        return lambda t, q, v: row @ model.coordinates(t, q)[0][idx] - ref
    return lambda t, q, v: row @ model.coordinates(t, q)[0][idx]


def gradient_axes(element) -> tuple[int, ...]:
    """The material directions (0 = x along the axis, 1 = y, 2 = z) whose gradients the
    element carries as nodal vectors: what a ``gradients`` probe records."""
    return tuple(k for k, name in enumerate(("r_x", "r_y", "r_z")) if name in element.node_kinds)


def _gradients(spec: ProbeSpec, scene: Scene, mesh, model) -> Callable:
    """The section's gradient vectors ``[r_x, r_y, r_z]`` at a material point, flattened (those
    the element has): a section's orientation and stretch, e.g. a beam3d's twist about r_x."""
    el, x = resolve_location(scene, mesh, spec.location, f"probes.{spec.name}")
    element = mesh.element
    pt = np.array([[x, 0.0, 0.0]])
    dS = element.shape_derivatives(pt, mesh.sizes[el : el + 1], 1)[0, 0]  # (3, n_shape)
    rows = dS[list(gradient_axes(element))]
    idx = mesh.dof_map[el].reshape(element.n_shape, element.dim)
    return lambda t, q, v: (rows @ model.coordinates(t, q)[0][idx]).ravel()


def _strain(spec: ProbeSpec, scene: Scene, mesh, model) -> Callable:
    from solver.kinematics import axial_strain, green_lagrange

    table = f"probes.{spec.name}"
    el, x = resolve_location(scene, mesh, spec.location, table)
    element = mesh.element
    full = element.fully_parameterised
    if not full and spec.component != "xx":
        raise _err(
            scene,
            table,
            f"component '{spec.component}' needs a fully parameterised "
            f"element; {element.name} has the axial strain 'xx' only",
        )
    pt = np.array([[x, 0.0, 0.0]])
    size = mesh.sizes[el : el + 1]
    e0 = mesh.element_coordinates()[el : el + 1]
    i, j = _COMPONENT[spec.component]

    def probe(t, q, v):
        e = model.coordinates(t, q)[0][mesh.dof_map[el]][None]
        if full:
            return green_lagrange(element, e, e0, size, pt)[0, 0, i, j].reshape(1)
        return axial_strain(element, e, e0, size, pt)[0].reshape(1)

    return probe


def _energy(model) -> Callable:
    def probe(t, q, v):
        kinetic, elastic, potential = model.energies(t, q, v)
        return np.array([kinetic, elastic, potential, kinetic + elastic + potential])

    return probe


def _reaction(spec: ProbeSpec, scene: Scene, mesh, model) -> Callable:
    mine = [i for i, j in enumerate(mesh.joints) if j.name == spec.joint]
    coords = np.flatnonzero(np.isin(mesh.constraints.slave_joint, mine))
    static = scene.static
    where = {}  # the joint's rows in the (constant) reaction indices, found once

    def probe(t, q, v):
        a = None
        if not static:
            a = model.mass_factor.solve(model.forces(t, q, v))
        idx, r = model.reactions(t, q, None if static else v, a)
        if where.get("idx") is not idx:
            where["idx"], where["pos"] = idx, np.searchsorted(idx, coords)
        return -r[where["pos"]]  # the support's force on the structure

    return probe


def _relative_rotation(spec: ProbeSpec, scene: Scene, mesh, model) -> Callable:
    table = f"probes.{spec.name}"
    rows = []
    for el, xi in zip(spec.elements, spec.xis, strict=True):
        if not 0 <= el < mesh.n_elements:
            raise _err(scene, table, f"element {el} is not in the mesh (0..{mesh.n_elements - 1})")
        rows.append(_point_rows(mesh, el, xi * float(mesh.sizes[el]), 1))

    def probe(t, q, v):
        e = model.coordinates(t, q)[0]
        (ga, ia), (gb, ib) = rows
        a, b = ga @ e[ia], gb @ e[ib]
        return np.array([np.arctan2(a[0] * b[1] - a[1] * b[0], a @ b)])

    return probe


def _pin_force(spec: ProbeSpec, scene: Scene, mesh, model) -> Callable:
    """The force of a pin on each of its two elements, from the element's side.

    An eliminated joint has no multiplier. The node of element k obeys M ë = Q_k + f_k + λ_k
    (Q_k its elastic + viscous generalized force on the node's r, f_k the consistent share of
    the loads on element k, λ_k the joint's force), so the joint's force from the element's side
    is −Q_k: exact in statics for elements without loads of their own; otherwise it differs by
    f_k and the node's inertia. The two sides are equal and opposite up to those terms.
    """
    table = f"probes.{spec.name}"
    joint = next((j for j in mesh.joints if j.name == spec.joint), None)
    if joint is None or len(joint.nodes) != 2:
        names = [j.name for j in mesh.joints if j.name and len(j.nodes) == 2]
        raise _err(scene, table, f"joint = '{spec.joint}' names no two-node joint of the mesh"
                   + (f" (e.g. '{names[0]}' .. '{names[-1]}')" if names else ""))
    d, nk = mesh.element.dim, len(mesh.element.node_kinds)
    sides = []
    for node in joint.nodes:
        el, slot = (int(a[0]) for a in np.nonzero(mesh.connectivity == node))
        sides.append((el, slice(slot * nk * d, slot * nk * d + d)))

    def probe(t, q, v):
        e, ed = model.coordinates(t, q, v)
        Q = model.element_forces(mesh.element_coordinates(e),
                                 None if ed is None else mesh.element_coordinates(ed))
        return -np.concatenate([Q[el, sl] for el, sl in sides])

    return probe


def make_probes(scene: Scene, mesh, model) -> dict[str, Callable]:
    """Callables for the mesh probes of ``scene``'s part (``scene.part``: a part's view, None:
    the first part) in file order, of that part's coordinates."""
    out: dict[str, Callable] = {}
    for spec in scene.probes:
        if spec.part != scene.part:
            continue  # another part's
        q = spec.quantity
        if q in ("position", "displacement", "velocity"):
            out[spec.name] = _kinematic(spec, scene, mesh, model)
        elif q == "strain":
            out[spec.name] = _strain(spec, scene, mesh, model)
        elif q == "gradients":
            out[spec.name] = _gradients(spec, scene, mesh, model)
        elif q == "energy":
            out[spec.name] = _energy(model)
        elif q == "reaction":
            out[spec.name] = _reaction(spec, scene, mesh, model)
        elif q == "pin_force":
            out[spec.name] = _pin_force(spec, scene, mesh, model)
        elif q == "relative_rotation":
            out[spec.name] = _relative_rotation(spec, scene, mesh, model)
        elif q == "strain_profile":
            out[spec.name] = lambda t, q, v: strain_profile(model, t, q)
        elif q == "momentum":
            out[spec.name] = _mesh_momentum(model)
        elif q in ("tension", "tension_field") and not spec.between:
            out[spec.name] = tension_probe(spec, model)
    return out


def system_probes(scene: Scene, system) -> dict:
    """Probes of the multibody tables (``body``, ``force``, ``contact``, ``driver``), and the
    ``energy`` of the whole system (bodies and force elements included)."""
    out = {}
    for spec in scene.probes:
        if spec.quantity in ("body", "force", "contact", "driver"):
            out[spec.name] = _system_probe(spec, system, scene.path)
        elif spec.quantity == "energy":
            out[spec.name] = _system_energy(system)
        elif spec.quantity == "slip":
            out[spec.name] = slip_probe(system, spec.target)
        elif spec.quantity == "momentum":
            out[spec.name] = lambda t, q, v: np.concatenate(system.momentum(t, q, v))
        elif spec.quantity == "joint_force":
            out[spec.name] = _joint_force(system, spec.target)
        elif spec.quantity in ("tension", "tension_field") and spec.between:
            out[spec.name] = tension_probe(spec, system.model, system)
    return out


def _mesh_momentum(model) -> Callable:
    """``[p, L]``: linear and angular momentum of the mesh about the origin (exact, from its
    mass matrix: :mod:`solver.momentum`)."""
    from solver.momentum import mesh_momentum

    return lambda t, q, v: np.concatenate(mesh_momentum(model, t, q, v))


def _joint_force(system, name: str) -> Callable:
    """The multipliers of a joint between markers at the output time: the force [N] the joint
    applies to its second marker, then (fixed joints) the moment or alignment multiplier."""
    return lambda t, q, v: system.joint_multipliers(name)


def _system_energy(system) -> Callable:
    parts = tuple(zip(system.models, system.mesh_slices, strict=True))

    def probe(t, q, v):
        kinetic, elastic, potential = system.energies(t, q, v)
        # the parts' dead loads (the driven coordinates are the bodies': q holds the meshes')
        potential += sum(m.load_potential(t, q[ms]) for m, ms in parts)
        return np.array([kinetic, elastic, potential, kinetic + elastic + potential])

    return probe


def _system_probe(spec: ProbeSpec, system, scene_path) -> Callable:
    name = spec.target
    if spec.quantity == "body":
        if spec.coordinate is not None:
            k = _BODY_COORDINATES.index(spec.coordinate)
            return lambda t, q, v: np.concatenate(system.body_coordinates(name, t, q, v))[k : k + 1]
        return lambda t, q, v: np.concatenate(system.body_coordinates(name, t, q, v))
    if spec.quantity == "driver":
        d = next(d for d in system.drivers if d.name == name)
        return lambda t, q, v: np.array([system.driver_reaction(d.body, d.coordinate, t, q, v)])
    item = system.item(name)
    if spec.quantity == "contact":
        if spec.body is not None:
            w = [wh.body for wh in item.wheels].index(spec.body)
            return lambda t, q, v: system.contact_state(t, q, v, name=name).torque[w : w + 1]
        if getattr(item, "wheels", None):  # wheels: their torques; a ground: its force
            return lambda t, q, v: system.contact_state(t, q, v, name=name).torque
        return lambda t, q, v: system.contact_state(t, q, v, name=name).total

    def force(t, q, v):
        x, xd = system.expand(t, q, v)
        for method in ("tension", "moment", "force"):
            if hasattr(item, method):
                return np.atleast_1d(getattr(item, method)(system.view, t, x, xd))
        raise SceneError(f"{scene_path}: [probes.{spec.name}] force element '{name}' has no "
                         "force to probe (a load is its own value)")

    return force
