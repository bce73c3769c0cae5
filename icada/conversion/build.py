"""``convert(model, ...)``: a CAD model's curves -> one ANCF mesh with joints and the CAD->mesh map.

Pipeline per entity: lengths to metres, cubic Bézier chain (exact or within ``tol``), one global
scale ``c = length / parameter length``, nodes shared where the chain is C¹, C² joints (Eq. 2.10)
where it is C², and user-chosen joints at kinks. Junctions between entities come from
:func:`icada.analysis.junctions.find_junctions`; a branch end on another curve's interior splits
that curve there (knot insertion) and is joined to the new node.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from icada.conversion.curves import EntityMesh, entity_nodes, rows_matrix
from icada.conversion.frames import node_vectors
from icada.conversion.joints import JOINT_MODELS, joint_kind, needs_rigid
from icada.conversion.segments import segments
from icada.errors import ConversionError
from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel
from icada.tolerances import ANGLE_TOL_DEG, EXACT_TOL, JUNCTION_TOL, POINT_TOL
from solver.elements import CURVE_ELEMENTS, ELEMENTS

__all__ = ["CURVE_ELEMENTS", "Conversion", "ELEMENT_CHOICES", "convert"]

#: ``element=`` choices of :func:`convert`: "auto" and the solver's element registry.
ELEMENT_CHOICES = ("auto", *ELEMENTS)


@dataclass(frozen=True, eq=False)
class Conversion:
    """Result of :func:`convert`.

    Attributes
    ----------
    mesh : solver.mesh.Mesh
        Nodes in metres, connectivity, sizes, joints (eliminated to ``e = B q + b``).
    entities : tuple of EntityMesh
        Per-entity node data (local numbering), in model order.
    node_offset : tuple of int
        Global number of each entity's local node 0.
    element_offset : tuple of int
    map_e : scipy.sparse.csr_matrix or None
        ``e = map_e @ p`` with ``p`` the concatenated control points (model units, flattened
        ``(n_cp, dim)`` per entity; planar 3-D curves: x, y only). Exact cable conversions only.
    geometry_error : float
        Maximum distance mesh ↔ CAD curve at dense samples, metres.
    exact : bool
        ``geometry_error`` below ``EXACT_TOL`` times the model diagonal.
    """

    file: str
    element: str
    mesh: Any
    entities: tuple[EntityMesh, ...]
    node_offset: tuple[int, ...]
    element_offset: tuple[int, ...]
    map_e: sp.csr_matrix | None
    geometry_error: float
    error_bound: float
    exact: bool
    tolerance: float | None
    junctions: tuple[dict, ...] = ()
    flags: tuple[str, ...] = ()
    plane_z: float | None = None
    metres_per_unit: float = 1.0
    reduced: bool = False
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.element not in ELEMENTS:
            raise ConversionError(f"Conversion: unknown element {self.element!r}")
        if not (self.geometry_error >= 0 and self.error_bound >= 0):
            raise ConversionError("Conversion: geometry error and bound must be >= 0")
        if self.map_e is not None and self.map_e.shape[0] != self.mesh.n_coordinates:
            raise ConversionError(
                f"Conversion: map_e has {self.map_e.shape[0]} rows for "
                f"{self.mesh.n_coordinates} mesh coordinates"
            )

    @property
    def map_q(self) -> sp.csr_matrix | None:
        """``q = map_q @ p``: the independent coordinates from the control points (exact cables)."""
        if self.map_e is None:
            return None
        return self.map_e[self.mesh.constraints.masters].tocsr()

    def constraint_counts(self) -> dict[str, int]:
        """Joints by kind, plus ``"c1"``: interior nodes shared by two elements."""
        counts: dict[str, int] = {}
        for j in self.mesh.joints:
            counts[j.kind] = counts.get(j.kind, 0) + 1
        shared = sum(1 for m in self.entities for b in m.breaks if b.kind == "c1")
        if shared:
            counts["c1"] = shared
        return dict(sorted(counts.items()))

    def summary(self) -> dict[str, Any]:
        """The ``icada convert --json`` object (docs/conversion.md)."""
        m = self.mesh
        return {
            "file": self.file,
            "element": self.element,
            "n_elements": int(m.n_elements),
            "n_nodes": int(m.n_nodes),
            "n_coordinates": int(m.n_coordinates),
            "n_dof": int(m.n_dof),
            "geometry_error": float(self.geometry_error),
            "exact": bool(self.exact),
            "tolerance": self.tolerance,
            "constraints": self.constraint_counts(),
            "junctions": list(self.junctions),
            "flags": list(self.flags),
        }


# ------------------------------------------------------------------------------------ options
def _check_options(element: str, tol: float | None, kinks: str, junctions: str) -> None:
    if element not in ELEMENT_CHOICES:
        raise ConversionError(
            f"element {element!r} is unknown (expected one of {', '.join(ELEMENT_CHOICES)})"
        )
    if tol is not None and not (np.isfinite(tol) and tol > 0):
        raise ConversionError(f"tolerance must be a positive length in metres, got {tol!r}")
    for key, v in (("kinks", kinks), ("junctions", junctions)):
        if v not in JOINT_MODELS:
            raise ConversionError(
                f"{key} {v!r} is unknown (expected one of {', '.join(JOINT_MODELS)})"
            )


def _planar_z(curves: list[BSplineCurve], tol: float) -> float | None:
    """The common z of curves that all lie in one plane z = const (0 for 2-D data), else None."""
    zs = [c.control_points[:, 2] for c in curves if c.dim == 3]
    if not zs:
        return 0.0
    z = np.concatenate(zs)
    if np.ptp(z) > tol or (len(zs) < len(curves) and abs(z.mean()) > tol):
        return None
    return float(z.mean())


def _prepared(model, planar: bool) -> list[BSplineCurve]:
    """Curves in metres, in the mesh dimension, clamped."""
    out = []
    for ent in model.entities:
        c = ent.geometry
        pts = (
            c.control_points[:, :2]
            if planar
            else np.pad(c.control_points, ((0, 0), (0, 3 - c.dim)))
        )
        out.append(
            BSplineCurve(
                c.degree, c.knots, pts * model.metres_per_unit, c.weights, c.periodic, ent.id
            )
        )
    return out


# ------------------------------------------------------------------------------------ junctions
def _junction_groups(model) -> list:
    from icada.analysis.junctions import find_junctions

    diag = max(model.diagonal, 1e-300)
    return find_junctions(model, POINT_TOL * diag, JUNCTION_TOL * diag)


def _splits(groups) -> dict[str, list[float]]:
    out: dict[str, list[float]] = {}
    for g in groups:
        for m in g.members:
            if m.at == "interior":
                out.setdefault(m.entity, []).append(float(m.u))
    return out


def _member_node(mesh: EntityMesh, member) -> int:
    """Local node of a junction member: first/last node, or the node at an interior break."""
    if member.at == "start":
        return int(mesh.conn[0, 0])
    if member.at == "end":
        return int(mesh.conn[-1, 1])
    breaks = mesh.segments.breaks
    k = int(np.argmin(np.abs(breaks - member.u)))
    return int(mesh.conn[k, 0]) if k < mesh.conn.shape[0] else int(mesh.conn[-1, 1])


def _turn_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Angle between the directions a and b in degrees."""
    cos = np.dot(a, b) / max(float(np.linalg.norm(a) * np.linalg.norm(b)), 1e-300)
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _junction_angle(hub, member, model) -> float:
    """Tangent jump at a junction: 0 for a smooth pair of ends; for a branch on a through-curve
    the angle between the branch and the through tangent (0..90°)."""
    if hub.at != "interior":
        return 180.0 - _turn_deg(hub.away, member.away)  # away directions opposite = smooth
    curve = model.entity(hub.entity).geometry
    t = np.zeros(3)
    t[: curve.dim] = curve.derivatives(hub.u, 1)[1]
    ang = _turn_deg(t, member.away)
    return min(ang, 180.0 - ang)


def _junction_records(groups, meshes, index, model):
    """(entity_i, node_i, entity_j, node_j, kind, angle, where, group) for every junction pair."""
    out = []
    for g in groups:
        members = sorted(g.members, key=lambda m: m.at != "interior")  # a through-curve is the hub
        hub = members[0]
        for m in members[1:]:
            ang = _junction_angle(hub, m, model)
            kind = "smooth" if hub.at != "interior" and ang <= ANGLE_TOL_DEG else g.kind
            where = f"junction {hub.entity}:{hub.at} - {m.entity}:{m.at}"
            hub_node = _member_node(meshes[index[hub.entity]], hub)
            node = _member_node(meshes[index[m.entity]], m)
            out.append((index[hub.entity], hub_node, index[m.entity], node, kind, ang, where, g))
    return out


# ------------------------------------------------------------------------------------ main
def convert(
    model: CadModel,
    element: str = "auto",
    tol: float | None = None,
    kinks: str = "structural",
    junctions: str = "structural",
    relax_c2: bool = False,
    section: Any = None,
    axis: tuple[float, ...] = (),
    thickness: float = 1.0,
    links: int | None = None,
    link_joint: str | None = None,
) -> Conversion:
    """Convert the curves of a CAD model to one ANCF mesh.

    Parameters
    ----------
    model : CadModel
    element : str
        ``"auto"`` (fewest coordinates: cable2d for planar data, cable3d in space, beam3d when
        structural kinks/junctions in 3-D need it), ``"cable2d"``, ``"cable3d"``, ``"beam2d"``,
        ``"beam3d"``; for surfaces: ``"plate"`` (bicubic), ``"fullplate"`` (bicubic with r_z, picked
        by auto for structural creases), ``"cubiclinear"`` or the reduced
        ``"beam3d"`` (cubic×linear strips; auto picks beam3d when the strip condition holds, see
        :mod:`icada.conversion.surfaces`); NURBS / degree > 3 surfaces are approximated within
        ``tol`` (:mod:`icada.conversion.surface_approx`); several surfaces, or strips with
        curves, share one mesh when their elements agree (:mod:`icada.conversion.merge`).
    tol : float, optional
        Geometric tolerance in metres for curves and surfaces without an exact cubic mesh (NURBS,
        degree > 3).
    kinks, junctions : str
        Joint model at C⁰ kinks / at junctions between entities (:mod:`icada.conversion.joints`).
    relax_c2 : bool
        Convert C² knots to plain shared C¹ nodes (no Eq. 2.10 constraint; more DOF).
    section : solver.elements.Section, optional
        Cross section of the line elements (default 1 m × 1 m: mass per metre = ρ).
    axis : tuple
        Axis of ``spatial_pin`` (3 floats) or ``eb_pin`` (``(α,)``) joint models.
    thickness : float
        Plate thickness / strip thickness in metres (surfaces only).
    links : int, optional
        Cut one closed planar curve into this many links of equal arc length, one element each,
        joined by ``link_joint`` pins (:mod:`icada.conversion.links`; needs ``tol``).
    link_joint : str, optional
        ``pin``, ``eb_pin`` or ``spatial_pin`` (default: the element's thesis pin).

    Returns
    -------
    Conversion

    Raises
    ------
    ConversionError
        Malformed options, surfaces, a structural joint the element cannot express, or a
        tolerance that is missing or not reached.
    """
    _check_options(element, tol, kinks, junctions)
    if model.edges or any(e.trim is not None for e in model.entities):
        # trimmed faces: joined pairs become one surface first, trims inside a patch are flagged
        from icada.conversion.faces import convert_joined

        args = (element, tol, kinks, junctions, relax_c2, section, axis, thickness, links)
        return convert_joined(model, lambda joined: convert(joined, *args, link_joint))
    label = model.file or "model"
    if links is not None:
        from icada.conversion.links import convert_links

        return convert_links(model, links, element, link_joint, tol, section)
    if link_joint is not None:
        raise ConversionError(f"{label}: a link joint needs links (--links N)")
    if not model.entities:
        raise ConversionError(f"{label}: the model has no entities to convert")
    surf = [e.id for e in model.entities if e.kind != "curve"]
    if surf:
        if len(model.entities) > 1:
            from icada.conversion.merge import convert_mixed

            rest = {"tol": tol, "junctions": junctions, "relax_c2": relax_c2}
            rest.update(section=section, axis=axis)
            return convert_mixed(model, element, kinks, thickness, rest)
        from icada.conversion.surface_mesh import convert_surface

        return convert_surface(model, element, kinks, thickness, tol)
    if element in ("plate", "fullplate", "cubiclinear"):
        raise ConversionError(f"{label}: element {element} is for surfaces; the model holds curves")
    diag_m = max(model.diagonal_m, 1e-300)
    plane_z = _planar_z([e.geometry for e in model.entities], POINT_TOL * model.diagonal)
    dim = (
        2
        if element in ("cable2d", "beam2d")
        else 3
        if element != "auto"
        else (2 if plane_z is not None else 3)
    )
    if dim == 2 and plane_z is None:
        raise ConversionError(
            f"{label}: element {element} needs planar curves (z = const); use cable3d or beam3d"
        )
    curves = _prepared(model, dim == 2)
    groups = _junction_groups(model) if len(model.entities) > 1 else []
    splits = _splits(groups)
    meshes = []
    for ent, curve in zip(model.entities, curves, strict=True):
        seg = segments(curve, tol, np.array(splits.get(ent.id, []), dtype=float))
        _check_tangents(label, ent.id, seg, POINT_TOL * diag_m)
        a, b = curve.domain
        # exact chains: their own length (cheap, vectorised); approximations: the exact NURBS length
        scale = (seg.length() if seg.exact else curve.length()) / (b - a)
        closed = curve.is_closed(POINT_TOL * diag_m)
        meshes.append(entity_nodes(ent.id, seg, scale, closed, curve.periodic, relax_c2))
    index = {m.id: k for k, m in enumerate(meshes)}
    jrec = _junction_records(groups, meshes, index, model)
    el_name = _choose_element(element, dim, meshes, jrec, kinks, junctions)
    return _assemble(
        model,
        el_name,
        dim,
        curves,
        meshes,
        jrec,
        kinks,
        junctions,
        tol,
        section,
        axis,
        plane_z if dim == 2 else None,
        relax_c2,
    )


def _choose_element(element, dim, meshes, jrec, kinks, junctions) -> str:
    if element != "auto":
        return element
    if dim == 2:
        return "cable2d"
    rigid = any(needs_rigid(b.kind, kinks) for m in meshes for _, _, b in m.split_pairs)
    rigid |= any(needs_rigid(r[4], junctions) for r in jrec)
    return "beam3d" if rigid else "cable3d"


def _assemble(
    model,
    el_name,
    dim,
    curves,
    meshes,
    jrec,
    kinks,
    junctions,
    tol,
    section,
    axis,
    plane_z,
    relax_c2,
) -> Conversion:
    from solver.elements import ELEMENTS, Section
    from solver.errors import SolverError
    from solver.mesh import Mesh

    sec = section if section is not None else Section.rectangle(1.0, 1.0)
    el = ELEMENTS[el_name](section=sec)
    node_off = np.concatenate([[0], np.cumsum([m.n_nodes for m in meshes])]).astype(int)
    el_off = np.concatenate([[0], np.cumsum([m.conn.shape[0] for m in meshes])]).astype(int)
    nodes = np.concatenate([node_vectors(el_name, m) for m in meshes])
    conn = np.concatenate([m.conn + node_off[k] for k, m in enumerate(meshes)])
    sizes = np.concatenate([m.sizes for m in meshes])
    joints = _break_joints(meshes, el, dim, nodes, node_off, el_off, kinks, axis)
    more, records, snap = _junction_joints(meshes, jrec, el, dim, nodes, node_off, junctions, axis)
    joints += more
    try:
        mesh = Mesh(el, nodes, conn, sizes, tuple(joints))
    except SolverError as exc:
        raise ConversionError(f"{model.file or 'model'}: {exc}") from None
    _check_elimination(mesh, model.file or "model")
    err, bound = _geometry_error(mesh, curves, meshes, node_off, el_off, plane_z)
    err = max(err, snap)
    diag_m = max(model.diagonal_m, 1e-300)
    exact = all(m.segments.exact for m in meshes) and err <= EXACT_TOL * diag_m
    map_e = (
        rows_matrix(meshes, dim, model.metres_per_unit, len(el.node_kinds)) if snap == 0 else None
    )
    flags = _flags(meshes, el_name, relax_c2)
    return Conversion(
        model.file,
        el_name,
        mesh,
        tuple(meshes),
        tuple(int(v) for v in node_off[:-1]),
        tuple(int(v) for v in el_off[:-1]),
        map_e,
        err,
        max(bound, err),
        exact,
        tol,
        tuple(records),
        flags,
        plane_z,
        model.metres_per_unit,
        info={"dims": [e.geometry.dim for e in model.entities], "length_unit": model.length_unit},
    )


def _break_joints(meshes, el, dim, nodes, node_off, el_off, kinks, axis) -> list:
    """C² joints and the joints at node copies inside every entity (``nodes`` may be edited)."""
    from solver.constraints import Joint

    joints = []
    for k, m in enumerate(meshes):
        for ei, ej in m.c2_pairs:
            pair = (int(ei + el_off[k]), int(ej + el_off[k]))
            joints.append(Joint("c2", elements=pair, name=f"{m.id} C2"))
        for ni, nj, br in m.split_pairs:
            where = f"entity {m.id} at u={br.u:g}"
            kind, ax = joint_kind(br.kind, kinks, el.name, dim, where, br.angle_deg, axis)
            gi, gj = int(ni + node_off[k]), int(nj + node_off[k])
            if (
                kind == "belt"
            ):  # the joint shares r_y: both copies start with the same section vector
                iy = el.node_kinds.index("r_y")
                nodes[gj, iy] = nodes[gi, iy]
            joints.append(_joint(Joint, kind, ax, nodes, el, gi, gj, where))
    return joints


def _junction_joints(meshes, jrec, el, dim, nodes, node_off, junctions, axis):
    """Joints and JSON records of the junctions between entities, and the largest snap distance."""
    from solver.constraints import Joint

    joints, records, snap = [], [], 0.0
    for ki, ni, kj, nj, kind, ang, where, _group in jrec:
        gi, gj = int(ni + node_off[ki]), int(nj + node_off[kj])
        jk, ax = joint_kind(kind, junctions, el.name, dim, where, ang, axis)
        gap = float(np.linalg.norm(nodes[gi, 0] - nodes[gj, 0]))
        if gap > 0:
            nodes[gj, 0] = nodes[gi, 0]  # snap the member onto the hub (gap <= JUNCTION_TOL · diag)
            snap = max(snap, gap)
        joints.append(_joint(Joint, jk, ax, nodes, el, gi, gj, where))
        ids = [meshes[ki].id, meshes[kj].id]
        records.append(
            {
                "kind": kind,
                "joint": jk,
                "entities": ids,
                "nodes": [gi, gj],
                "angle_deg": round(float(ang), 9),
            }
        )
    return joints, records, snap


def _check_elimination(mesh, label: str) -> None:
    """Refuse a mesh whose eliminated constraints no longer reproduce its own reference.

    The master–slave elimination of long C² chains can lose all accuracy (see docs/conversion.md,
    known limits); a simulation on such a B would be meaningless.
    """
    res = mesh.constraints.residual(mesh.e0)
    scale = max(float(np.abs(mesh.e0).max()), 1e-300)
    if not res <= 1e-9 * scale:
        raise ConversionError(
            f"{label}: eliminating the {sum(j.kind == 'c2' for j in mesh.joints)} C2 joints lost "
            f"accuracy (reference residual {res:.3g} m); use --relax-c2"
        )


def _joint(Joint, kind, ax, nodes, el, gi, gj, where):
    if ax == ("tangent",):  # G¹ of a 3-D cable: pin axis along the common tangent
        t = nodes[gi, el.node_kinds.index("r_x")]
        ax = tuple(float(v) for v in t / np.linalg.norm(t))
    return Joint(kind, nodes=(gi, gj), axis=ax, name=where)


def _flags(meshes, el_name, relax_c2) -> tuple[str, ...]:
    out = []
    for m in meshes:
        if not m.segments.exact:
            out.append(
                f"{m.id}: approximated by {m.segments.n_segments} cubic elements "
                f"(error {m.segments.error:.3g} m)"
            )
        if relax_c2 and any(b.kind == "c1" for b in m.breaks):
            out.append(f"{m.id}: C2 knots relaxed to C1 nodes")
    if el_name in ("beam2d", "beam3d"):
        out.append(f"{el_name}: cross-section gradients from the curve normals (unit length)")
    return tuple(out)


def _geometry_error(mesh, curves, meshes, node_off, el_off, plane_z) -> tuple[float, float]:
    """Max distance between mesh points and the CAD curve at the same parameter (x = c(u − u_a)).

    For exact conversions this is the reproduction error; for approximations the segment
    chain's own closest-point error is larger and is taken from it.
    """
    from solver.kinematics import position

    t = np.linspace(0.0, 1.0, 9)
    err, bound = 0.0, 0.0
    e = mesh.element_coordinates()
    for k, (curve, m) in enumerate(zip(curves, meshes, strict=True)):
        sl = slice(el_off[k], el_off[k] + m.conn.shape[0])
        x = np.zeros((m.sizes.size, t.size, 3))
        x[..., 0] = m.sizes[:, None] * t[None, :]
        r = position(mesh.element, e[sl], m.sizes, x)
        br = m.segments.breaks
        u = br[:-1, None] + np.diff(br)[:, None] * t[None, :]
        dev = float(np.abs(r - curve.evaluate(u.ravel()).reshape(r.shape)).max())
        if m.segments.exact:
            err = max(err, dev)
            bound = max(bound, dev)
        else:
            err = max(err, m.segments.error)
            bound = max(bound, m.segments.bound, dev)
    return err, bound


def _check_tangents(label: str, entity: str, seg, tol_m: float) -> None:
    """Refuse a chain whose tangent vanishes at a span end (repeated control points).

    The element's nodal gradient there would be zero: the reference configuration has a singular
    Jacobian and no strain can be measured from it, so this is a geometry error, not a mesh.
    """
    b = seg.bezier
    handles = np.stack([b[:, 1] - b[:, 0], b[:, 3] - b[:, 2]], axis=1)  # (nseg, 2, d)
    short = np.linalg.norm(handles, axis=-1) <= tol_m
    if short.any():
        k, side = (int(i) for i in np.argwhere(short)[0])
        u = float(seg.breaks[k + side])
        raise ConversionError(
            f"{label}: entity {entity}: the curve has no tangent at u = {u:.6g} (coincident "
            "control points); an ANCF element needs a nonzero gradient there, remove the "
            "repeated control point"
        )
