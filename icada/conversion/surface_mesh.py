"""``convert`` for one polynomial B-spline surface: plate, fullplate (rigid creases), cubiclinear or
the reduced beam3d."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from icada.conversion.surfaces import creases, surface_parts, transpose_columns, transposed
from icada.errors import ConversionError
from icada.geometry.model import CadModel
from icada.geometry.surface import BSplineSurface
from icada.tolerances import EXACT_TOL

if TYPE_CHECKING:
    from icada.conversion.build import Conversion

__all__ = ["convert_surface", "surface_kind"]


def surface_kind(surface: BSplineSurface) -> str:
    """``"strip"`` for degree (p, 1) with one span in v, else ``"plate"``."""
    return "strip" if surface.degree[1] == 1 and surface.control_points.shape[1] == 2 else "plate"


def _oriented(surface: BSplineSurface, kind: str, where: str) -> tuple[BSplineSurface, bool]:
    """The surface with its creases along constant u (u and v exchanged if needed), and whether
    it was exchanged. Node copies run along one direction only, so creases in both are refused."""
    if kind != "plate":
        return surface, False  # a strip has one linear span in v: no crease there
    in_u, in_v = creases(surface)
    if in_u and in_v:
        raise ConversionError(
            f"{where}: creases along both constant u and constant v are not supported; "
            "split the surface at the creases of one direction"
        )
    return (transposed(surface), True) if in_v else (surface, False)


def _element_for(surface, element: str, parts, kinks: str = "pin") -> str:
    kind = surface_kind(surface)
    if element == "auto":
        if kind == "plate":
            # a structural crease needs r_z (Eq. 3.7): the fully parameterised plate carries it
            return "fullplate" if parts.pairs and kinks == "structural" else "plate"
        return "beam3d" if parts.reduced else "cubiclinear"
    if element in ("plate", "fullplate"):
        return element
    if kind != "strip":
        raise ConversionError(
            f"{surface.label}: element {element} needs a cubic×linear strip (degree "
            "(p, 1), one span in v); use plate"
        )
    if element == "beam3d" and not parts.reduced:
        raise ConversionError(
            f"{surface.label}: beam3d (reduced, no x²y/x³y terms) cannot represent this "
            "strip: r_y is not linear along its elements; use cubiclinear"
        )
    if element not in ("beam3d", "cubiclinear"):
        raise ConversionError(
            f"{surface.label}: element {element} cannot represent a surface; use "
            "plate, fullplate, cubiclinear or beam3d"
        )
    return element


def _joint_kind(option: str, el_name: str, where: str, reduced: bool = False) -> str:
    if option == "error":
        raise ConversionError(
            f"{where}: crease (C0 knot line with a tangent-plane jump) and the joint "
            "model is 'error'; choose pin or structural"
        )
    if option == "structural":
        if el_name not in ("beam3d", "fullplate"):
            raise ConversionError(f"{where}: {_no_rigid_crease(el_name, reduced)}")
        return "rigid"
    if option in ("pin", "belt"):
        return "belt"  # r and r_y (the direction along the crease) stay continuous
    raise ConversionError(f"{where}: joint model {option!r} is not available for surface creases")


def _no_rigid_crease(el_name: str, reduced: bool) -> str:
    """Why a gradient-deficient surface element cannot carry a rigid crease, and what can.

    A joint relation invariant under every rotation R has coefficients that commute with R, i.e.
    scalars (the commutant of SO(3)); the plate/strip node carries r_x, r_y (tangent plane) and
    r_xy (a twist, not a direction of the section), so no such relation maps patch i's tangent
    plane to patch j's different one. beam3d and fullplate carry r_z and use Eq. 3.7.
    """
    better = (
        "use --element beam3d (the strip condition holds), --element fullplate or --kinks pin"
        if reduced
        else "use --element fullplate (the fully parameterised plate, with r_z) or --kinks pin"
    )
    return (
        f"{el_name} cannot express a structural crease linearly and invariantly (its gradients "
        f"r_x, r_y span only the tangent plane, no r_z); {better}"
    )


def _nodes_for(el_name: str, nodes: np.ndarray) -> np.ndarray:
    """Nodal vectors for the element: beam3d and fullplate add r_z = the unit surface normal."""
    if el_name not in ("beam3d", "fullplate"):
        return nodes
    rx, ry = nodes[:, 1], nodes[:, 2]
    rz = np.cross(rx, ry)
    rz /= np.linalg.norm(rz, axis=1, keepdims=True)
    if el_name == "fullplate":  # (r, r_x, r_y, r_xy) of the plate, then r_z
        return np.concatenate([nodes, rz[:, None]], axis=1)
    return np.stack([nodes[:, 0], rx, ry, rz], axis=1)


def convert_surface(
    model: CadModel, element: str, kinks: str, thickness: float, tol: float | None = None
) -> Conversion:
    """Convert the single surface entity of ``model`` (see :func:`icada.conversion.convert`).

    NURBS and degree > 3 surfaces become bicubic plates within ``tol`` metres
    (:mod:`icada.conversion.surface_approx`).
    """
    from icada.conversion.build import Conversion
    from solver.constraints import Joint
    from solver.elements import ELEMENTS, Section
    from solver.errors import SolverError
    from solver.mesh import Mesh

    ent = model.entities[0]
    surface = ent.geometry
    if surface.rational or max(surface.degree) > 3:
        return _approximated(model, element, thickness, tol)
    kind = "plate" if element in ("plate", "fullplate") else surface_kind(surface)
    surface, swap = _oriented(surface, kind, f"entity {ent.id}")
    parts = surface_parts(surface, model.metres_per_unit, kind)
    el_name = _element_for(surface, element, parts, kinks)
    if el_name in ("plate", "fullplate"):
        el = ELEMENTS[el_name](thickness=thickness)
    elif el_name == "cubiclinear":
        el = ELEMENTS["cubiclinear"](section=Section.rectangle(thickness, parts.width), dim=3)
    else:
        el = ELEMENTS["beam3d"](section=Section.rectangle(thickness, parts.width))
    nodes = _nodes_for(el_name, parts.nodes)
    joints, modelled = [], []
    for ni, nj, u in parts.pairs:
        where = f"entity {ent.id}: crease at u={u:g}"
        kind = _joint_kind(kinks, el_name, where, parts.reduced)
        joints.append(Joint(kind, nodes=(int(ni), int(nj)), name=where))
        if kind == "rigid" and f"u={u:g}" not in modelled:
            modelled.append(f"u={u:g}")
    try:
        mesh = Mesh(el, nodes, parts.conn, parts.sizes, tuple(joints))
    except SolverError as exc:
        raise ConversionError(f"{model.file or 'model'}: {exc}") from None
    err = _surface_error(mesh, surface, parts, model.metres_per_unit)
    flags = list(parts.flags)
    if swap:
        flags.append(
            f"{ent.id}: creases along constant v: u and v exchanged (mesh x runs along the "
            "CAD v direction)"
        )
    if el_name == "beam3d":
        flags.append(
            f"{ent.id}: reduced element: beam3d represents the strip exactly (r_y linear along "
            "each element; no x²y, x³y terms)"
        )
    if modelled:
        flags.append(
            f"{ent.id}: structural discontinuity modelled: crease at {', '.join(modelled)} is a "
            f"rigid junction of {el_name} elements (constant gradient transformation, Eq. 3.7)"
        )
    map_e = None
    if el_name not in ("beam3d", "fullplate"):  # r_z (the unit normal) is not linear in P
        scalar = parts.scalar
        if swap:  # columns in the CAD file's control-point order
            scalar = scalar[:, transpose_columns(*surface.control_points.shape[1::-1])]
        map_e = sp.kron(scalar, sp.identity(3), format="csr") * model.metres_per_unit
        if surface.dim == 2:  # the control vector holds x, y only
            keep = np.flatnonzero(np.arange(map_e.shape[1]) % 3 < 2)
            map_e = map_e[:, keep].tocsr()
    exact = err <= EXACT_TOL * max(model.diagonal_m, 1e-300)
    return Conversion(
        model.file,
        el_name,
        mesh,
        (),
        (0,),
        (0,),
        map_e,
        err,
        err,
        exact,
        None,
        (),
        tuple(flags),
        None,
        model.metres_per_unit,
        reduced=el_name == "beam3d",
        info={
            "dims": [surface.dim],
            "length_unit": model.length_unit,
            "surface": parts,
            "transposed": swap,
        },
    )


def _surface_error(mesh, surface, parts, metres: float) -> float:
    """Max |mesh(x, y) − S(u, v)| at a 5×5 grid of every element (metres)."""
    from solver.kinematics import position

    t = np.linspace(0.0, 1.0, 5)
    s_, t_ = [g.ravel() for g in np.meshgrid(t, t, indexing="ij")]
    bu, bv = parts.breaks
    n_el = mesh.n_elements
    x = np.zeros((n_el, s_.size, 3))
    if mesh.element.name in ("plate", "fullplate"):
        nsv = bv.size - 1
        eu, ev = np.divmod(np.arange(n_el), nsv)
        x[..., 0] = mesh.sizes[:, 0:1] * s_
        x[..., 1] = mesh.sizes[:, 1:2] * t_
        u = bu[eu][:, None] + np.diff(bu)[eu][:, None] * s_
        v = bv[ev][:, None] + np.diff(bv)[ev][:, None] * t_
    else:
        eu = np.arange(n_el)
        x[..., 0] = mesh.sizes[:, None] * s_
        x[..., 1] = parts.width * (t_ - 0.5)
        u = bu[eu][:, None] + np.diff(bu)[eu][:, None] * s_
        v = np.broadcast_to(bv[0] + (bv[1] - bv[0]) * t_, u.shape)
    r = position(mesh.element, mesh.element_coordinates(), mesh.sizes, x)
    ref = surface.evaluate(u.ravel(), v.ravel()).reshape(n_el, s_.size, -1) * metres
    if ref.shape[-1] == 2:
        ref = np.concatenate([ref, np.zeros(ref.shape[:-1] + (1,))], axis=-1)
    return float(np.abs(r - ref).max())


def _linear_in_v(surface) -> bool:
    """A (p, 1) surface with one v span whose weights do not vary across v is a ruled strip
    ``(1 − t) A(u) + t B(u)`` (rational A, B): exact in t for a cubic×linear element."""
    if surface_kind(surface) != "strip":
        return False
    w = surface.weights
    return w is None or bool(np.allclose(w[:, 0], w[:, 1], rtol=1e-14, atol=0))


def _approximated(model: CadModel, element: str, thickness: float, tol: float | None) -> Conversion:
    """Within ``tol`` of a NURBS / degree > 3 surface: bicubic plates, or cubic×linear strips
    (cubiclinear, or the reduced beam3d) when the surface is linear in v. No exact map, no
    joints (C⁰ knot lines are refused by the approximation)."""
    from icada.conversion.surface_approx import approximate_plate
    from icada.conversion.surfaces import _scale

    ent = model.entities[0]
    surface = ent.geometry
    what = "rational (NURBS)" if surface.rational else f"degree {surface.degree}"
    if tol is None:
        raise ConversionError(
            f"entity {ent.id}: a {what} surface has no exact ANCF mesh; give a tolerance "
            "(--tol METRES) for a bicubic or cubic×linear approximation"
        )
    strip = _linear_in_v(surface) and element != "plate"
    allowed = ("auto", "plate", "cubiclinear", "beam3d") if strip else ("auto", "plate")
    if element not in allowed:
        raise ConversionError(
            f"entity {ent.id}: a {what} surface is approximated by "
            f"{'cubic×linear strips or ' if strip else ''}bicubic plates, not {element}; use "
            f"--element {' or '.join(allowed[1:])} (or auto)"
        )
    metres = model.metres_per_unit
    scales = (_scale(surface, 0, metres), _scale(surface, 1, metres))
    approx = approximate_plate(surface, metres, tol, scales, refine=(True, not strip))
    if strip:
        return _approximated_strip(model, element, thickness, approx, what, tol)
    return _approximated_plate(model, thickness, approx, what, tol)


def _approximated_strip(model, element, thickness, approx, what, tol) -> Conversion:
    """Strip nodes from the two rows (v = v0, v1) of a plate approximation with one v span.

    With ``A, B`` the Hermite rows: ``r = (A + B)/2``, ``r_y = (B − A)/w``, likewise their x
    derivatives; the strip's position ``M + y r_y`` equals the plate's, so the error carries over.
    """
    from solver.elements import ELEMENTS, Section

    n = approx.nodes.reshape(-1, 2, 4, 3)  # (u node, v side, kind, 3)
    a, b = n[:, 0], n[:, 1]
    width = float(np.mean(np.linalg.norm(b[:, 0] - a[:, 0], axis=1)))
    mid, cross = (a + b) / 2, (b - a) / width
    nodes = np.stack([mid[:, 0], mid[:, 1], cross[:, 0], cross[:, 1]], axis=1)
    sizes = approx.sizes[:, 0]
    conn = np.column_stack([np.arange(sizes.size), np.arange(1, sizes.size + 1)])
    # strip condition: r_y linear along every element (Hermite slopes = chord slope)
    chord = (nodes[1:, 2] - nodes[:-1, 2]) / sizes[:, None]
    dev = max(np.abs(nodes[:-1, 3] - chord).max(), np.abs(nodes[1:, 3] - chord).max())
    scale = max(float(np.abs(nodes[:, 2]).max()) / max(float(sizes.min()), 1e-300), 1e-300)
    reduced = dev <= 1e-12 * scale
    if element == "beam3d" and not reduced:
        raise ConversionError(
            f"entity {model.entities[0].id}: beam3d (reduced, no x²y/x³y terms) cannot represent "
            "this strip: r_y is not linear along its elements; use cubiclinear"
        )
    name = "beam3d" if (reduced and element != "cubiclinear") else "cubiclinear"
    section = Section.rectangle(thickness, width)
    if name == "beam3d":
        el = ELEMENTS["beam3d"](section=section)
        nodes = _nodes_for("beam3d", nodes)
    else:
        el = ELEMENTS["cubiclinear"](section=section, dim=3)
    flag = (
        f"{model.entities[0].id}: {what} surface approximated by {sizes.size} cubic×linear "
        f"elements (error {approx.error:.3g} m, deviation bound {approx.bound:.3g} m)"
    )
    flags = [flag]
    if name == "beam3d":
        flags.append(
            f"{model.entities[0].id}: reduced element: beam3d represents the approximated strip "
            "(r_y linear along each element; no x²y, x³y terms)"
        )
    return _approx_conversion(model, el, nodes, conn, sizes, approx, flags, width, tol)


def _approximated_plate(model, thickness, approx, what, tol) -> Conversion:
    from solver.elements import ELEMENTS

    nu, nv = (b.size - 1 for b in approx.breaks)
    flag = (
        f"{model.entities[0].id}: {what} surface approximated by {nu}×{nv} bicubic elements "
        f"(error {approx.error:.3g} m, deviation bound {approx.bound:.3g} m)"
    )
    el = ELEMENTS["plate"](thickness=thickness)
    return _approx_conversion(
        model, el, approx.nodes, approx.conn, approx.sizes, approx, [flag], None, tol
    )


def _approx_conversion(model, el, nodes, conn, sizes, approx, flags, width, tol) -> Conversion:
    """The Conversion of an approximated surface (``width`` None for plates)."""
    from icada.conversion.build import Conversion
    from icada.conversion.surfaces import SurfaceParts
    from solver.mesh import Mesh

    name = el.name
    mesh = Mesh(el, nodes, conn, sizes)
    parts = SurfaceParts(
        nodes=nodes,
        conn=conn,
        sizes=sizes,
        pairs=[],
        scalar=sp.csr_matrix((nodes.shape[0] * 4, 0)),  # no linear map from the net
        flags=[],
        breaks=approx.breaks,
        scales=approx.scales if width is None else (approx.scales[0], width),
        width=width,
        reduced=name == "beam3d",
    )
    return Conversion(
        model.file,
        name,
        mesh,
        (),
        (0,),
        (0,),
        None,
        approx.error,
        approx.bound,
        False,
        tol,
        (),
        tuple(flags),
        None,
        model.metres_per_unit,
        reduced=name == "beam3d",
        info={
            "dims": [model.entities[0].geometry.dim],
            "length_unit": model.length_unit,
            "surface": parts,
            "transposed": False,
        },
    )
