"""Polynomial B-spline surfaces -> ANCF plates (bicubic), cubic×linear strips (cubiclinear/beam3d).

Each parametric direction gets the curve treatment (extraction rows, one global scale, nodes shared
where C¹) and the node maps are tensor products: a plate node (r, r_x, r_y, r_xy) is
``H_u[kind_u] ⊗ H_v[kind_v]`` applied to the control net (reference §1.4, ``P = T_a E T_bᵀ``).
A strip ``S(u, t) = (1−t) A(u) + t B(u)`` becomes a line element on its centre line
``M = (A + B)/2`` with ``r_y = (B − A)/w`` (w the mean width, y ∈ [−w/2, w/2]); when ``r_y`` is
linear along each element (reference §1.4 strip condition) the reduced beam3d represents it exactly.
C² knot lines become shared C¹ nodes (no surface C² constraint exists); a crease (C⁰ line with a
tangent-plane jump) along constant u keeps r and r_y continuous (the belt joint of §3.4) with
``kinks="pin"``; structural creases need a fully parameterised element (refused for plates).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from icada.conversion.curves import _node_rows, _renumber
from icada.conversion.segments import extraction_rows
from icada.errors import ConversionError

__all__ = ["SurfaceParts", "creases", "strip_condition", "surface_parts", "transposed"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class SurfaceParts:
    """ANCF data of one surface entity.

    Attributes
    ----------
    nodes : (n_nodes, 4, 3) float
        Kinds (r, r_x, r_y, r_xy) in metres (strips: centre line and cross vector).
    conn : (n_el, 4) int (plates, corners A B C D) or (n_el, 2) int (strips)
    sizes : (n_el, 2) float (a, b) or (n_el,) float (l), metres
    pairs : list of (node_i, node_j, u)
        Node copies across creases at constant u.
    scalar : csr_matrix (n_nodes·4, n_cp)
        Control points (model order, flattened net) -> nodal vectors, per component.
    flags : list of str
    breaks : (u breaks, v breaks)
    scales : (c_u, c_v or the strip width)
    width : float or None
        Strip width w (metres).
    reduced : bool
        The strip condition holds (beam3d represents the strip exactly).
    d_bez : (nseg, 4, 3) float or None
        Bézier points of the strip's cross vector r_y(u).
    """

    nodes: FloatArray
    conn: NDArray[np.int_]
    sizes: FloatArray
    pairs: list
    scalar: sp.csr_matrix
    flags: list
    breaks: tuple
    scales: tuple
    width: float | None = None
    reduced: bool = False
    d_bez: FloatArray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.nodes.ndim != 3 or self.nodes.shape[1:] != (4, 3):
            raise ConversionError(f"SurfaceParts: nodes must be (n, 4, 3), got {self.nodes.shape}")
        if self.conn.shape[0] != np.asarray(self.sizes).shape[0]:
            raise ConversionError("SurfaceParts: one size per element expected")


def _direction(surface, k: int, net_axis_first: FloatArray):
    """Extraction rows, breaks, crease mask and 1-D Hermite node rows of direction k."""
    rows, breaks, mult = extraction_rows(
        surface.knots[k], surface.degree[k], surface.control_points.shape[k], surface._tol(k)
    )
    du = np.diff(breaks)
    flat = net_axis_first.reshape(net_axis_first.shape[0], -1)
    left = 3 * (rows[np.arange(du.size - 1) * 4 + 3] - rows[np.arange(du.size - 1) * 4 + 2]) @ flat
    right = 3 * (rows[np.arange(1, du.size) * 4 + 1] - rows[np.arange(1, du.size) * 4]) @ flat
    left, right = left / du[:-1, None], right / du[1:, None]
    scale = np.maximum(np.abs(left).max(axis=1, initial=0), np.abs(right).max(axis=1, initial=0))
    equal = np.abs(left - right).max(axis=1, initial=0) <= 1e-9 * np.maximum(scale, 1e-300)
    crease = (mult >= 3) & ~equal
    return rows, breaks, crease, mult


def creases(surface) -> tuple[bool, bool]:
    """Whether the surface has creases (C⁰ knot lines, tangent-plane jump) at constant u / v."""
    net = np.asarray(surface.control_points, dtype=float)
    return (
        bool(_direction(surface, 0, net)[2].any()),
        bool(_direction(surface, 1, np.moveaxis(net, 1, 0))[2].any()),
    )


def transposed(surface):
    """The same surface with u and v exchanged: ``S'(v, u) = S(u, v)``."""
    from icada.geometry.surface import BSplineSurface

    w = None if surface.weights is None else np.asarray(surface.weights).T
    return BSplineSurface(
        surface.degree[::-1],
        surface.knots[::-1],
        np.swapaxes(surface.control_points, 0, 1),
        w,
        surface.periodic[::-1],
        surface.name,
    )


def transpose_columns(n_u: int, n_v: int) -> NDArray[np.int_]:
    """Column order that makes a map of the transposed net act on the original net.

    ``M_T[:, idx]`` with ``idx[i·n_v + j] = j·n_u + i`` (original control point (i, j) is point
    (j, i) of the transposed net).
    """
    i, j = np.meshgrid(np.arange(n_u), np.arange(n_v), indexing="ij")
    return (j * n_u + i).ravel()


def _scale(surface, k: int, metres: float) -> float:
    """Mean length of three isocurves along direction k per parameter unit (metres)."""
    (a0, a1), (b0, b1) = surface.domain[k], surface.domain[1 - k]
    lengths = [surface.isocurve(k, v).length() for v in (b0, 0.5 * (b0 + b1), b1)]
    return metres * float(np.mean(lengths)) / (a1 - a0)


def strip_condition(d_bez: FloatArray, tol: float = 1e-12) -> bool:
    """True when each element's cross vector is linear: ``d1 = (2d0+d3)/3, d2 = (d0+2d3)/3``.

    ``d_bez`` is ``(nseg, 4, 3)`` Bézier points of r_y(u).
    """
    scale = max(float(np.abs(d_bez).max()), 1e-300)
    lin1 = d_bez[:, 1] - (2 * d_bez[:, 0] + d_bez[:, 3]) / 3
    lin2 = d_bez[:, 2] - (d_bez[:, 0] + 2 * d_bez[:, 3]) / 3
    return bool(max(np.abs(lin1).max(), np.abs(lin2).max()) <= tol * scale)


def _hermite_nodes(rows, breaks, crease, scale):
    """1-D node rows (n_nodes·2, n_cp) [value, d/dx], start/end nodes, sizes, split pairs."""
    l = scale * np.diff(breaks)
    start, end = _renumber(~crease)
    n_nodes = int(end[-1]) + 1
    node_rows = _node_rows(rows, start, end, l, n_nodes)
    pairs = [(int(end[k]), int(start[k + 1]), float(breaks[k + 1])) for k in np.flatnonzero(crease)]
    return node_rows, start, end, l, n_nodes, pairs


def surface_parts(surface, metres: float, kind: str) -> SurfaceParts:
    """ANCF data of one polynomial surface (``kind`` = ``"plate"`` or ``"strip"``).

    Parameters
    ----------
    surface : BSplineSurface
        Degrees <= 3 (plates) or (<= 3, 1) with one span in v (strips); model units.
    metres : float
        Metres per model unit.
    """
    label = surface.label
    if surface.rational:
        raise ConversionError(
            f"{label}: rational (NURBS) surfaces have no exact ANCF mesh; "
            "surface approximation is not available"
        )
    net = np.asarray(surface.control_points, dtype=float) * metres
    if net.shape[2] == 2:
        net = np.concatenate([net, np.zeros(net.shape[:2] + (1,))], axis=2)
    if kind == "plate":
        return _plate(surface, net, metres)
    return _strip(surface, net, metres)


def _plate(surface, net, metres) -> SurfaceParts:
    nu, nv = net.shape[:2]
    ru, bu, cu, mu = _direction(surface, 0, net)
    rv, bv, cv, mv = _direction(surface, 1, np.moveaxis(net, 1, 0))
    if cv.any():
        raise ConversionError(
            f"{surface.label}: creases along constant v are not supported for "
            "plates (exchange u and v in the CAD file)"
        )
    hu, su, eu, lu, nnu, pu = _hermite_nodes(ru, bu, cu, _scale(surface, 0, metres))
    hv, sv, ev, lv, nnv, _ = _hermite_nodes(rv, bv, cv, _scale(surface, 1, metres))
    big = sp.kron(hu, hv, format="csr")  # rows (iu·2 + ku)·(2 nnv) + iv·2 + kv
    iu, ku, iv, kv = np.meshgrid(
        np.arange(nnu), np.arange(2), np.arange(nnv), np.arange(2), indexing="ij"
    )
    target = ((iu * nnv + iv) * 4 + ku + 2 * kv).ravel()  # kinds (r, r_x, r_y, r_xy)
    perm = sp.csr_matrix(
        (np.ones(target.size), (target, np.arange(target.size))), shape=(target.size,) * 2
    )
    scalar = (perm @ big).tocsr()
    nodes = (scalar @ net.reshape(nu * nv, 3)).reshape(nnu * nnv, 4, 3)
    gu, gv = np.meshgrid(np.arange(su.size), np.arange(sv.size), indexing="ij")
    a, b, c_, d = (
        su[gu] * nnv + sv[gv],
        eu[gu] * nnv + sv[gv],
        eu[gu] * nnv + ev[gv],
        su[gu] * nnv + ev[gv],
    )
    conn = np.stack([a.ravel(), b.ravel(), c_.ravel(), d.ravel()], axis=1)
    sizes = np.column_stack([np.repeat(lu, sv.size), np.tile(lv, su.size)])
    pairs = [(i * nnv + j, k * nnv + j, u) for i, k, u in pu for j in range(nnv)]
    flags = []
    if (mu == 1).any() or (mv == 1).any():
        flags.append(
            f"{surface.label}: C2 knot lines relaxed to C1 nodes (no surface C2 constraint)"
        )
    return SurfaceParts(
        nodes=nodes,
        conn=conn,
        sizes=sizes,
        pairs=pairs,
        scalar=scalar,
        flags=flags,
        breaks=(bu, bv),
        scales=(lu.sum() / (bu[-1] - bu[0]), lv.sum() / (bv[-1] - bv[0])),
        width=None,
        reduced=False,
        d_bez=None,
    )


def _strip(surface, net, metres) -> SurfaceParts:
    q, (nu, nv) = surface.degree[1], net.shape[:2]
    if q != 1 or nv != 2:
        raise ConversionError(
            f"{surface.label}: a cubic×linear strip needs degree 1 with one span in v, "
            f"got degree {q} with {nv} control points; use --element plate"
        )
    ru, bu, cu, mu = _direction(surface, 0, net)
    a_pts, b_pts = net[:, 0], net[:, 1]
    width = float(np.mean(np.linalg.norm((ru @ (b_pts - a_pts)), axis=1)))
    comb = np.array([[0.5, 0.5], [-1.0 / width, 1.0 / width]])  # (A, B) -> (M, D)
    centre = _centre_scale(ru, bu, 0.5 * (a_pts + b_pts))
    hu, su, eu, lu, nnu, pu = _hermite_nodes(ru, bu, cu, centre)
    # node kinds (r, r_x, r_y, r_xy) = (M, M_x, D, D_x): rows (iu·2 + ku) of hu, combination kv
    big = sp.kron(hu, sp.csr_matrix(comb), format="csr")  # rows (iu·2+ku)·2 + kv, cols i·2 + side
    iu, ku, kv = np.meshgrid(np.arange(nnu), np.arange(2), np.arange(2), indexing="ij")
    target = (iu * 4 + ku + 2 * kv).ravel()
    perm = sp.csr_matrix(
        (np.ones(target.size), (target, np.arange(target.size))), shape=(target.size,) * 2
    )
    scalar = (perm @ big).tocsr()
    nodes = (scalar @ net.reshape(nu * 2, 3)).reshape(nnu, 4, 3)
    d_bez = (ru @ ((b_pts - a_pts) / width)).reshape(-1, 4, 3)
    flags = [f"{surface.label}: C2 knots relaxed to C1 nodes"] if (mu == 1).any() else []
    return SurfaceParts(
        nodes=nodes,
        conn=np.column_stack([su, eu]),
        sizes=lu,
        pairs=pu,
        scalar=scalar,
        flags=flags,
        breaks=(bu, surface.knots[1][[1, 2]]),
        scales=(lu.sum() / (bu[-1] - bu[0]), width),
        width=width,
        reduced=strip_condition(d_bez),
        d_bez=d_bez,
    )


def _centre_scale(rows, breaks, centre_cps) -> float:
    """Arc length of the centre line per parameter unit (16-point Gauss per segment)."""
    bez = (rows @ centre_cps).reshape(-1, 4, 3)
    xg, wg = np.polynomial.legendre.leggauss(16)
    t = (xg + 1) / 2
    d = np.stack([3 * (1 - t) ** 2, 6 * t * (1 - t), 3 * t**2], axis=1)
    hod = np.einsum("mj,kjd->kmd", d, np.diff(bez, axis=1))
    return float(np.sum(np.linalg.norm(hod, axis=-1) * wg) / 2) / (breaks[-1] - breaks[0])
