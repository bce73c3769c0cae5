"""The way back: a converted cubic cable/beam mesh (reference or deformed) -> exact B-spline curves.

Each element is a cubic Bézier segment (``P0 = r_A``, ``P1 = r_A + l r_xA/3``,
``P2 = r_B − l r_xB/3``,
``P3 = r_B``); the parameter is ``u = u_a + x/c``, so the breaks come back as the original knots.
Knot multiplicities follow the joints: C² joint -> 1, shared (C¹) node -> 2, any other joint -> 3.
The control points solve collocation at the Greville abscissae of that knot vector, which is exact
because the chain lies in the spline space whenever ``e`` satisfies the mesh constraints.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from icada.errors import ConversionError
from icada.geometry.curve import BSplineCurve
from icada.geometry.fitting import fit_points
from icada.geometry.model import CadModel, Entity
from icada.geometry.surface import BSplineSurface

if TYPE_CHECKING:
    from icada.conversion.build import Conversion

__all__ = ["to_bspline_surface", "to_bsplines", "to_cad_model"]

FloatArray = NDArray[np.float64]
_MULT = {"c2": 1, "c1": 2, "g1": 3, "kink": 3}
#: Plate elements and the node kinds of their bicubic mid-surface, in the Bézier form's order.
_PLATES = ("plate", "fullplate")
_MID_SURFACE_KINDS = ("r", "r_x", "r_y", "r_xy")


def _check_invertible(conv) -> None:
    for j in conv.junctions:
        if j["kind"] == "T" and j["joint"] == "rigid":
            raise ConversionError(
                f"{conv.file}: structural T-junction {' / '.join(j['entities'])}: a gradient "
                "transformation across entities has no B-spline equivalent"
            )


def _chain(conv, k: int, nodes: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Breaks (curve parameter) ``(nseg+1,)`` and Bézier points ``(nseg, 4, d)`` of entity k."""
    m = conv.entities[k]
    off, el = conv.node_offset[k], conv.mesh.element
    ir, ix = el.node_kinds.index("r"), el.node_kinds.index("r_x")
    a, b = m.conn[:, 0] + off, m.conn[:, 1] + off
    l = m.sizes[:, None]
    ra, rb, xa, xb = nodes[a, ir], nodes[b, ir], nodes[a, ix], nodes[b, ix]
    bez = np.stack([ra, ra + l * xa / 3, rb - l * xb / 3, rb], axis=1)
    u0 = m.segments.breaks[0]
    breaks = u0 + np.concatenate([[0.0], np.cumsum(m.sizes)]) / m.scale
    return breaks, bez


def _knots(conv, k: int, breaks: FloatArray) -> FloatArray:
    m = conv.entities[k]
    kinds = [b.kind for b in m.breaks[: breaks.size - 2]]
    has_c2 = bool(m.c2_pairs)
    mult = [_MULT["c1"] if (kd == "c2" and not has_c2) else _MULT[kd] for kd in kinds]
    return np.concatenate(
        [np.full(4, breaks[0]), np.repeat(breaks[1:-1], mult), np.full(4, breaks[-1])]
    )


def _bezier_at(breaks: FloatArray, bez: FloatArray, u: FloatArray) -> FloatArray:
    s = np.clip(np.searchsorted(breaks, u, side="right") - 1, 0, bez.shape[0] - 1)
    t = (u - breaks[s]) / (breaks[s + 1] - breaks[s])
    basis = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3], axis=1)
    return np.einsum("kj,kjd->kd", basis, bez[s])


def _fit(knots: FloatArray, breaks: FloatArray, bez: FloatArray, label: str) -> FloatArray:
    """Control points of the cubic spline on ``knots`` equal to the Bézier chain."""
    grev = np.convolve(knots[1:-1], np.ones(3) / 3, mode="valid")
    fitted = fit_points(_bezier_at(breaks, bez, grev), 3, knots=knots, params=grev, name=label)
    # the chain must lie in the spline space: compare at points between the Greville abscissae
    mid = 0.5 * (breaks[:-1, None] + breaks[1:, None]) + np.diff(breaks)[:, None] * np.array(
        [-0.3, 0.1, 0.35]
    )
    got = fitted.evaluate(mid.ravel())
    want = _bezier_at(breaks, bez, mid.ravel())
    scale = max(float(np.abs(bez).max()), 1e-300)
    if np.abs(got - want).max() > 1e-9 * scale:
        raise ConversionError(
            f"{label}: the configuration is not continuous enough for the knot "
            "multiplicities of its joints (does e satisfy the mesh constraints?)"
        )
    return np.array(fitted.control_points)


def to_bsplines(
    conv: Conversion, e: FloatArray | None = None, tol: float | None = None
) -> tuple[BSplineCurve, ...]:
    """Exact cubic B-spline of every entity of a converted mesh, in the model's length unit.

    Parameters
    ----------
    conv : Conversion
    e : (n_coordinates,) float, optional
        Nodal coordinates (metres); default the reference configuration.
    tol : float, optional
        Simplify within this distance (metres): every knot copy the curve does not need within
        ``tol`` is removed (:meth:`BSplineCurve.simplified`), so a mesh from a C² cubic converted
        with ``relax_c2`` and moved rigidly comes back with its original knots. Default: the knots
        of the joints, exact.

    Returns
    -------
    tuple of BSplineCurve
        Clamped, knots in the original curve parameter (``u_a + x/c``); planar meshes of 3-D files
        get their plane's z back.

    Raises
    ------
    ConversionError
        Structural T-junctions across entities, or ``e`` of the wrong size / not satisfying the
        continuity of the joints.
    """
    _check_invertible(conv)
    mesh = conv.mesh
    e = mesh.e0 if e is None else np.asarray(e, dtype=float)
    if e.shape != (mesh.n_coordinates,):
        raise ConversionError(
            f"{conv.file}: configuration must have {mesh.n_coordinates} coordinates, got {e.shape}"
        )
    nodes = e.reshape(mesh.nodes.shape)
    out = []
    for k, m in enumerate(conv.entities):
        breaks, bez = _chain(conv, k, nodes)
        knots = _knots(conv, k, breaks)
        cps = _fit(knots, breaks, bez, f"entity {m.id}") / conv.metres_per_unit
        dims = conv.info.get("dims", ())
        if conv.plane_z is not None and k < len(dims) and dims[k] == 3:
            cps = np.column_stack([cps, np.full(cps.shape[0], conv.plane_z)])
        c = BSplineCurve(3, knots, cps, name=m.id)
        out.append(c if tol is None else c.simplified(tol / conv.metres_per_unit))
    return tuple(out)


def to_cad_model(conv: Conversion, e: FloatArray | None = None) -> CadModel:
    """A :class:`CadModel` of :func:`to_bsplines` in the source model's length unit, ready for
    ``icada.io.write_json`` / ``write_step`` / ``write_3dm``."""
    curves = to_bsplines(conv, e)
    ents = tuple(Entity(c.name, c) for c in curves)
    unit = conv.info.get("length_unit", "m")
    return CadModel(conv.file, "json", unit, conv.metres_per_unit, ents)


# ------------------------------------------------------------------------------------ surfaces
def _basis(knots: FloatArray, u: FloatArray) -> FloatArray:
    return BSplineCurve(3, knots, np.zeros((knots.size - 4, 2))).basis_matrix(u).toarray()


def _reduction(bez_knots: FloatArray, knots: FloatArray) -> FloatArray:
    """``(n_target, n_bezier)`` coefficients map by collocation at the target's Greville points."""
    grev = np.convolve(knots[1:-1], np.ones(3) / 3, mode="valid")
    return np.linalg.solve(_basis(knots, grev), _basis(bez_knots, grev))


def _direction_knots(breaks: FloatArray, crease: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Bézier-form and target knot vectors (crease breaks multiplicity 3, others 2)."""
    inner = breaks[1:-1]
    mult = np.where(np.isin(np.arange(inner.size), crease), 3, 2)
    end = (np.full(4, breaks[0]), np.full(4, breaks[-1]))
    return (
        np.concatenate([end[0], np.repeat(inner, 3), end[1]]),
        np.concatenate([end[0], np.repeat(inner, mult), end[1]]),
    )


def to_bspline_surface(
    conv: Conversion, e: FloatArray | None = None, tol: float | None = None
) -> BSplineSurface:
    """Exact bicubic B-spline surface of a converted plate mesh (model units).

    Interior knot lines come back with multiplicity 2 (shared nodes) or 3 (creases). A
    ``fullplate`` mesh (a crease converted as a rigid junction) gives its mid-surface, the
    ``plate`` part (r, r_x, r_y, r_xy) of every node; the director r_z is not geometry of the
    mid-surface. The crease stays a C⁰ knot line (multiplicity 3) whether it was a hinge or rigid.

    Parameters
    ----------
    conv : Conversion
    e : (n_coordinates,) float, optional
        Nodal coordinates (metres); default the reference configuration.
    tol : float, optional
        Simplify within this distance (metres, :meth:`BSplineSurface.simplified`): knot lines the
        surface does not need within ``tol`` go, so a rigidly moved plate of a C² surface comes
        back with the original knots. Default: the exact knots of the joints.

    Raises
    ------
    ConversionError
        The mesh is not a plate or fullplate (the reduced beam3d strip of thesis §3.2 lacks
        x²y, x³y and cubiclinear strips are not handled), or ``e`` has the wrong size.
    """
    out = _exact_surface(conv, e)
    return out if tol is None else out.simplified(tol / conv.metres_per_unit)


def _exact_surface(conv: Conversion, e: FloatArray | None) -> BSplineSurface:
    """:func:`to_bspline_surface` with the knots of the joints."""
    mesh = conv.mesh
    parts = conv.info.get("surface")
    if parts is None or mesh.element.name not in _PLATES:
        why = (
            "the reduced beam3d strip (thesis §3.2) lacks the x²y, x³y terms of a B-spline surface"
            if conv.reduced
            else f"element {mesh.element.name} is not a plate"
        )
        raise ConversionError(f"{conv.file}: no B-spline surface for this mesh: {why}")
    e = mesh.e0 if e is None else np.asarray(e, dtype=float)
    if e.shape != (mesh.n_coordinates,):
        raise ConversionError(
            f"{conv.file}: configuration must have {mesh.n_coordinates} coordinates, got {e.shape}"
        )
    # (n_el, 4 corners, 4 kinds, 3): the bicubic mid-surface, r_z of a fullplate left out
    kinds = [mesh.element.node_kinds.index(k) for k in _MID_SURFACE_KINDS]
    nodes = e.reshape(mesh.nodes.shape)[mesh.connectivity][:, :, kinds]
    bu, bv = parts.breaks
    nsu, nsv = bu.size - 1, bv.size - 1
    a, b = mesh.sizes[:, 0, None], mesh.sizes[:, 1, None]
    # E[α, β]: α over (value A, slope A, value B, slope B) in x, β likewise in y; corners A B C D
    corner = {(0, 0): 0, (1, 0): 1, (1, 1): 2, (0, 1): 3}
    E = np.zeros((mesh.n_elements, 4, 4, 3))
    for (sx, sy), c in corner.items():
        for kind, (dx, dy) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
            E[:, 2 * sx + dx, 2 * sy + dy] = nodes[:, c, kind]
    ta = _bezier_T(a)
    tb = _bezier_T(b)
    patch = np.einsum("eai,eijd,ebj->eabd", ta, E, tb)  # P = T_a E T_bᵀ
    net = np.zeros((3 * nsu + 1, 3 * nsv + 1, 3))
    eu, ev = np.divmod(np.arange(mesh.n_elements), nsv)
    iu = 3 * eu[:, None] + np.arange(4)
    iv = 3 * ev[:, None] + np.arange(4)
    net[iu[:, :, None], iv[:, None, :]] = patch
    crease_u = [
        k for k in range(nsu - 1) if any(abs(p[2] - bu[k + 1]) < 1e-12 for p in parts.pairs)
    ]
    ku_bez, ku = _direction_knots(bu, np.array(crease_u, dtype=int))
    kv_bez, kv = _direction_knots(bv, np.array([], dtype=int))
    qu, qv = _reduction(ku_bez, ku), _reduction(kv_bez, kv)
    cps = np.einsum("ia,abd,jb->ijd", qu, net, qv) / conv.metres_per_unit
    if conv.info.get("dims", [3])[0] == 2:
        cps = cps[..., :2]
    out = BSplineSurface((3, 3), (ku, kv), cps)
    bez = BSplineSurface((3, 3), (ku_bez, kv_bez), net[..., : cps.shape[2]] / conv.metres_per_unit)
    uu, vv = [
        g.ravel()
        for g in np.meshgrid(np.linspace(bu[0], bu[-1], 23), np.linspace(bv[0], bv[-1], 19))
    ]
    if np.abs(out.evaluate(uu, vv) - bez.evaluate(uu, vv)).max() > 1e-9 * max(
        np.abs(cps).max(), 1e-300
    ):
        raise ConversionError(
            f"{conv.file}: the configuration is not C1 across the shared knot lines"
        )
    if conv.info.get("transposed"):  # the mesh was built with u and v exchanged
        from icada.conversion.surfaces import transposed

        return transposed(out)
    return out


def _bezier_T(size: FloatArray) -> FloatArray:
    """Per element ``(n_el, 4, 4)``: Bézier points from [f(0), f_x(0), f(1), f_x(1)] (ref. §1.1)."""
    t = np.zeros((size.shape[0], 4, 4))
    s = size[:, 0] / 3
    t[:, 0, 0] = 1
    t[:, 1, 0], t[:, 1, 1] = 1, s
    t[:, 2, 2], t[:, 2, 3] = 1, -s
    t[:, 3, 2] = 1
    return t
