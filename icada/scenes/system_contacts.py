"""The ``[contacts.*]`` tables of a scene built into solver contacts (docs/scenes.md): belts on
wheels, the mesh or rigid-link pins on a ground plane, chain pins on a sprocket's teeth or on
rollers; and the belt geometry checks. Used by :func:`icada.scenes.system.build_system`."""

from __future__ import annotations

import math

import numpy as np

from icada.errors import SceneError

__all__ = ["body_point", "build_contacts", "check_wheels"]


def body_point(b: dict, point) -> np.ndarray:
    """Initial position ``(2,)`` (a spatial body's ``(3,)``, in the world axes) [m] of the
    point ``point`` of body table ``b``'s frame."""
    if b["type"] == "spatial":
        return np.asarray(b["position"]) + np.asarray(point)
    c, s_ = math.cos(b["angle"]), math.sin(b["angle"])
    x, y = point
    return np.asarray(b["position"]) + np.array([c * x - s_ * y, s_ * x + c * y])


def build_contacts(scene, spec, models: dict, parts: dict) -> list:
    """The contacts of ``spec`` (a :class:`~icada.scenes.system.SystemSpec`) on ``models``
    (part name, None the first → AncfModel), ``parts`` the parts' indices in the system."""
    from solver.contact import BeltContact, ContactLaw, GroundContact, Wheel

    contacts = []
    for n, c in spec.contacts.items():
        law = ContactLaw(c["stiffness"], c["damping"], c["mu"], c["slope"])
        # the mesh the contact acts on (none for rigid-link pins: a body-only scene has none)
        mesh = models[c.get("part")].mesh if "links" not in c else None
        if c["type"] == "belt":
            wheels = [Wheel(w, spec.bodies[w]["radius"], spec.bodies[w].get("width", math.inf))
                      for w in c["wheels"]]
            # the initial belt: the reference stretched by 1 + prestretch ([initial], the first
            # part's)
            e = (1.0 + (0.0 if "part" in c else scene.prestretch)) * mesh.e0
            nodes = e.reshape(mesh.n_nodes, -1, mesh.element.dim)[:, 0, :2]
            centres = [spec.bodies[w.body]["position"][:2] for w in wheels]  # x–y planes
            check_wheels(scene.path, f"contacts.{n}", wheels, centres, nodes, c["surface"])
            contacts.append(BeltContact(mesh, wheels, law, surface=c["surface"],
                                        n_points=c["points_per_element"],
                                        n_width=c["points_across"],
                                        thickness_axis=_thickness_axis(mesh), name=n))
        elif c["type"] in ("sprocket", "roller"):
            contacts.append(_pin_contact(scene, n, c, spec.bodies, mesh, law,
                                         parts.get(c.get("part"), 0)))
        elif "links" in c:  # rigid-link pins on the ground plane, point law
            contacts.append(_pin_ground(n, c, law))
        else:
            contacts.append(GroundContact(mesh, law, c.get("normal"), c.get("point"),
                                          c["offset"], c.get("width"),
                                          c["points_per_element"], name=n))
    return contacts


def _thickness_axis(mesh) -> int:
    """The local axis (1 = y, 2 = z) of a belt's thickness, along which ``surface`` runs: y of
    a planar element; of a beam3d the section axis whose reference gradients lie less along
    the wheels' axis z (z of a belt framed along that axis by ``[geometry] axis``, y of links
    converted in their plane, whose r_z is the pin axis); z of a cable3d (surface 0)."""
    kinds = mesh.element.node_kinds
    if mesh.element.dim == 2 or "r_z" not in kinds:
        return 1 if mesh.element.dim == 2 else 2
    e0 = mesh.e0.reshape(mesh.n_nodes, len(kinds), 3)
    along = [np.abs(e0[:, kinds.index(g), 2]).sum() for g in ("r_y", "r_z")]
    return 1 if along[1] > along[0] else 2


def _pin_contact(scene, name: str, c: dict, bodies: dict, mesh, law, part: int = 0):
    """A :class:`solver.contact.PinContact` of a ``sprocket`` or ``roller`` table: the pins
    (of the system's flexible part ``part``),
    their chain pitch (median pin-to-pin distance, checked against the teeth) and, unless given,
    the gap phase that seats the pins starting on each sprocket."""
    from solver.contact import PinContact, Roller, Sprocket, seat_phase
    from solver.errors import SolverError

    if "links" in c:
        points = _link_pins(c)
        xy = np.array([body_point(bodies[p.body], p.s) for p in points])
    else:
        points, xy = _mesh_pins(mesh, c["points_per_element"], part)
    pitch = None
    if len(xy) > 1 and ("links" in c or c["points_per_element"] == 1):
        pitch = float(np.median(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    wheels = []
    for w in c["wheels"]:
        b = bodies[w]
        if c["type"] == "roller":
            wheels.append(Roller(w, b["radius"]))
            continue
        phase = c.get("phase")
        if phase is None:  # the gaps centred on the pins that start on the sprocket
            d = xy - np.asarray(b["position"][:2])  # a spatial body starts in the world axes
            near = np.linalg.norm(d, axis=1) < c["tip_radius"] + c["pin_radius"]
            phase = seat_phase(c["teeth"], np.arctan2(d[near, 1], d[near, 0]) - b["angle"])
        wheels.append((w, b["radius"], c["teeth"], c["pin_radius"], c["tip_radius"],
                       c["arc_radius"], phase))
    try:
        wheels = [Sprocket(*w) if isinstance(w, tuple) else w for w in wheels]
        return PinContact(points, wheels, law, pitch=pitch, name=name, weights=c.get("weights"))
    except SolverError as exc:  # the table names the contact
        why = str(exc).removeprefix(f"contact {name!r}: ")
        raise SceneError(f"{scene.path}: [contacts.{name}] {why}") from None


def _pin_ground(name: str, c: dict, law):
    """A :class:`solver.contact.PinGround` of a ``ground`` table with ``links``: the links' pin
    on the plane (``normal``, ``point`` shifted by ``offset`` along the normal)."""
    from solver.contact import PinGround

    n = np.asarray(c.get("normal", (0.0, 1.0)), dtype=float)
    n = n / np.linalg.norm(n)
    p0 = np.asarray(c.get("point", (0.0, 0.0)), dtype=float) + c["offset"] * n
    return PinGround(_link_pins(c), law, n, p0, name=name, weights=c.get("weights"))


def _link_pins(c: dict) -> list:
    """The pin markers of a table with ``links``: ``pin`` in every link's frame, or ``pins``
    (one point per link, e.g. a material point of a curved link)."""
    from solver.markers import BodyPoint

    pins = c.get("pins") or [tuple(c.get("pin", (0.0, 0.0)))] * len(c["links"])
    return [BodyPoint(b, tuple(p)) for b, p in zip(c["links"], pins, strict=True)]


def _mesh_pins(mesh, per_element: int, part: int = 0):
    """``per_element`` equally spaced points of every element from its start, and the ends of
    open chains (an element end that starts no element): markers (on the system's flexible part
    ``part``) and initial positions in the wheels' x–y plane."""
    from solver.markers import MeshPoint

    el, l = mesh.element, mesh.sizes
    e = mesh.e0[mesh.dof_map].reshape(mesh.n_elements, el.n_shape, el.dim)
    xi = np.arange(per_element + 1) / per_element
    x = np.zeros((l.size, xi.size, 3))
    x[..., 0] = l[:, None] * xi[None]
    r = np.einsum("eps,esi->epi", el.shape(x, l), e)[..., :2]
    starts = r[:, 0]
    scale = float(np.ptp(r.reshape(-1, 2), axis=0).max()) or 1.0
    points, xy = [], []
    for k in range(l.size):
        for j in range(per_element):
            points.append(MeshPoint(k, (float(x[k, j, 0]), 0.0, 0.0), part))
            xy.append(r[k, j])
        if np.linalg.norm(starts - r[k, -1], axis=1).min() > 1e-9 * scale:
            points.append(MeshPoint(k, (float(l[k]), 0.0, 0.0), part))
            xy.append(r[k, -1])
    return points, np.array(xy)


def check_wheels(path, table: str, wheels, centres, points, surface: float) -> None:
    """Impossible belt geometry, refused in one line: a wheel whose centre lies inside another
    wheel, or a belt that does not wrap its wheels (a wheel's rim more than 5 % of its radius
    inside or off the belt).

    Parameters
    ----------
    path : Path
        The scene (named in the message).
    table : str
        The scene table of the contact.
    wheels : sequence of solver.contact.Wheel
    centres : ndarray (n_wheels, 2)
        Wheel centres [m].
    points : ndarray (n, 2)
        The belt's nodes in the initial configuration [m].
    surface : float
        Offset of the contact surface from the centre line [m].
    """
    c, pts = np.asarray(centres, dtype=float), np.asarray(points, dtype=float)
    r = np.array([w.radius for w in wheels])
    for i in range(len(wheels)):
        for k in range(i + 1, len(wheels)):
            # contact radii include the belt's offset (a chain's pin line), so the circles of
            # neighbouring road wheels may overlap; a wheel's centre inside another may not
            dist = float(np.linalg.norm(c[i] - c[k]))
            if dist < max(r[i], r[k]):
                raise SceneError(
                    f"{path}: [{table}] wheels '{wheels[i].body}' and '{wheels[k].body}' "
                    f"overlap: their centres are {dist:.4g} m apart, inside the radius "
                    f"{max(r[i], r[k]):g} m"
                )
    for w, ci, ri in zip(wheels, c, r, strict=True):
        d = np.linalg.norm(pts - ci, axis=1)
        inside = ri - d.min() - abs(surface)
        if inside > 0.05 * ri:
            raise SceneError(
                f"{path}: [{table}] the belt runs {inside:.4g} m inside wheel "
                f"'{w.body}' (radius {ri:g} m): the geometry does not wrap the wheels"
            )
        if d.min() - ri > 0.05 * ri + abs(surface):
            raise SceneError(
                f"{path}: [{table}] the belt passes {d.min() - ri:.4g} m off "
                f"wheel '{w.body}' (radius {ri:g} m): it does not touch it"
            )
