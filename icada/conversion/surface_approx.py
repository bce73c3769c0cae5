"""NURBS and degree > 3 surfaces -> bicubic ANCF plates within a tolerance.

Bicubic Hermite interpolation: at every grid node (u_i, v_j) the plate node takes the exact
surface's ``S, S_u/c_u, S_v/c_v, S_uv/(c_u c_v)`` (one global scale per direction, as for exact
plates), so neighbouring elements share nodes and the mesh is C¹ across element lines. Per element
the parametric deviation ``|H(u, v) − S(u, v)|`` at 7×7 samples is the reported bound and the
closest-point distance to the exact surface (Newton on ``|S(u, v) − p|²``) the geometric error.
Elements whose distance exceeds ``tol`` are bisected in the direction(s) that carry their error
(the deviation of Hermite interpolation along u alone, resp. v alone), and only those spans. The
error is O(h⁴) (×16 per halving; tests/test_conversion_surfaces.py on a NURBS cylinder patch).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from icada.errors import ConversionError

__all__ = ["PlateApproximation", "approximate_plate"]

FloatArray = NDArray[np.float64]
#: Bisection rounds before giving up on a tolerance.
MAX_ROUNDS = 16
_S = np.linspace(0.0, 1.0, 7)


@dataclass(frozen=True, eq=False)
class PlateApproximation:
    """Bicubic Hermite plate data of an approximated surface.

    Attributes
    ----------
    nodes : (n_u·n_v, 4, 3) float
        Kinds (r, r_x, r_y, r_xy) in metres; node (i, j) is number ``i·n_v + j``.
    conn : (n_el, 4) int
        Corners A B C D; element ``(iu, iv)`` is number ``iu·(n_v − 1) + iv``.
    sizes : (n_el, 2) float
        (a, b) = (c_u Δu, c_v Δv), metres.
    breaks : (u breaks, v breaks)
    scales : (c_u, c_v)
        Metres per parameter unit.
    error : float
        Maximum closest-point distance of the mesh samples to the exact surface, metres.
    bound : float
        Maximum parametric deviation ``|H − S|`` at the samples, metres (>= error).
    """

    nodes: FloatArray
    conn: NDArray[np.int_]
    sizes: FloatArray
    breaks: tuple
    scales: tuple
    error: float
    bound: float

    def __post_init__(self) -> None:
        if self.nodes.ndim != 3 or self.nodes.shape[1:] != (4, 3):
            raise ConversionError(
                f"PlateApproximation: nodes must be (n, 4, 3), got {self.nodes.shape}"
            )
        if not (0 <= self.error <= self.bound + 1e-300 or self.bound == 0):
            raise ConversionError("PlateApproximation: error must lie in [0, bound]")


def _hermite(s: FloatArray) -> FloatArray:
    """Cubic Hermite basis (4, k): value 0, slope 0 (per unit span), value 1, slope 1."""
    return np.stack(
        [1 - 3 * s**2 + 2 * s**3, s - 2 * s**2 + s**3, 3 * s**2 - 2 * s**3, s**3 - s**2]
    )


def _derivs(surface, u: FloatArray, v: FloatArray, metres: float, order: int) -> FloatArray:
    """``d^(a+b)S/du^a dv^b`` (order+1, order+1, k, 3) in metres."""
    d = surface.derivatives(np.ravel(u), np.ravel(v), order) * metres
    return np.pad(d, [(0, 0)] * 3 + [(0, 3 - d.shape[-1])])


def _grid_data(surface, bu: FloatArray, bv: FloatArray, metres: float) -> FloatArray:
    """(n_u, n_v, 2, 2, 3): ∂^(a+b)S/∂u^a∂v^b, a, b in {0, 1}, at the grid nodes (metres)."""
    uu, vv = np.meshgrid(bu, bv, indexing="ij")
    d = _derivs(surface, uu, vv, metres, 1)  # (2, 2, k, 3)
    return np.moveaxis(d, 2, 0).reshape(bu.size, bv.size, 2, 2, 3)


def _element_samples(bu: FloatArray, bv: FloatArray):
    """Sample parameters (n_el, m) of every element and the element span indices."""
    eu, ev = np.divmod(np.arange((bu.size - 1) * (bv.size - 1)), bv.size - 1)
    s, t = [g.ravel() for g in np.meshgrid(_S, _S, indexing="ij")]
    du, dv = np.diff(bu)[eu][:, None], np.diff(bv)[ev][:, None]
    return eu, ev, s, t, bu[eu][:, None] + du * s, bv[ev][:, None] + dv * t, du, dv


def _deviations(surface, bu, bv, metres):
    """Per element: mesh samples (n_el, m, 3), max |H − S|, and the u-only / v-only deviations."""
    g = _grid_data(surface, bu, bv, metres)
    eu, ev, s, t, u, v, du, dv = _element_samples(bu, bv)
    hs, ht = _hermite(s), _hermite(t)  # (4, m)
    # corner data D[e, α, β] on the (value A, slope A, value B, slope B) Hermite basis
    corner = np.stack(
        [
            np.stack([g[eu + i, ev + j, a, b] for j in (0, 1) for b in (0, 1)], axis=1)
            for i in (0, 1)
            for a in (0, 1)
        ],
        axis=1,
    )  # (n_el, 4, 4, 3)
    scale_u = np.array([1.0, 0.0, 1.0, 0.0])[None, :] + np.array([0.0, 1, 0, 1])[None, :] * du
    scale_v = np.array([1.0, 0.0, 1.0, 0.0])[None, :] + np.array([0.0, 1, 0, 1])[None, :] * dv
    corner = corner * scale_u[:, :, None, None] * scale_v[:, None, :, None]
    h = np.einsum("am,bm,eabd->emd", hs, ht, corner)
    exact = _derivs(surface, u, v, metres, 0)[0, 0].reshape(h.shape)
    dev = np.linalg.norm(h - exact, axis=-1).max(axis=1)
    # along u alone (exact in v): Hermite of S, S_u at (u_A, v), (u_B, v)

    def one_way(k):
        if k == 0:
            a = _derivs(surface, np.broadcast_to(bu[eu][:, None], u.shape), v, metres, 1)
            b = _derivs(surface, np.broadcast_to(bu[eu + 1][:, None], u.shape), v, metres, 1)
            w, span, slope = hs, du, (1, 0)
        else:
            a = _derivs(surface, u, np.broadcast_to(bv[ev][:, None], v.shape), metres, 1)
            b = _derivs(surface, u, np.broadcast_to(bv[ev + 1][:, None], v.shape), metres, 1)
            w, span, slope = ht, dv, (0, 1)
        f = [x.reshape((2, 2) + h.shape) for x in (a, b)]
        val = (
            w[0][:, None] * f[0][0, 0]
            + w[1][:, None] * span[..., None] * f[0][slope]
            + w[2][:, None] * f[1][0, 0]
            + w[3][:, None] * span[..., None] * f[1][slope]
        )
        return np.linalg.norm(val - exact, axis=-1).max(axis=1)

    return h, u, v, dev, one_way(0), one_way(1)


def _distance(surface, p: FloatArray, u: FloatArray, v: FloatArray, metres: float) -> FloatArray:
    """Closest-point distance (metres) of points p (n, m, 3) to the exact surface, Newton from
    the points' own parameters (the mesh point lies within the bound of S(u, v))."""
    (u0, u1), (v0, v1) = surface.domain
    x, y = u.ravel().copy(), v.ravel().copy()
    q = p.reshape(-1, 3)
    for _ in range(8):
        d = _derivs(surface, x, y, metres, 2)
        r = d[0, 0] - q
        su, sv = d[1, 0], d[0, 1]
        g = np.stack([np.sum(su * r, 1), np.sum(sv * r, 1)], 1)
        a11 = np.sum(su * su, 1) + np.sum(d[2, 0] * r, 1)
        a12 = np.sum(su * sv, 1) + np.sum(d[1, 1] * r, 1)
        a22 = np.sum(sv * sv, 1) + np.sum(d[0, 2] * r, 1)
        det = a11 * a22 - a12**2
        x = np.clip(x - (a22 * g[:, 0] - a12 * g[:, 1]) / det, u0, u1)
        y = np.clip(y - (a11 * g[:, 1] - a12 * g[:, 0]) / det, v0, v1)
    dist = np.linalg.norm(_derivs(surface, x, y, metres, 0)[0, 0] - q, axis=1)
    return dist.reshape(p.shape[:2]).max(axis=1)


def _bisect(breaks: FloatArray, spans: NDArray[np.int_]) -> FloatArray:
    return np.sort(np.concatenate([breaks, 0.5 * (breaks[spans] + breaks[spans + 1])]))


def _initial_breaks(surface, k: int, where: str) -> FloatArray:
    inner, mult = surface.breakpoints(k)
    if np.any(mult >= surface.degree[k]):
        raise ConversionError(
            f"{where}: C0 knot lines (direction {'uv'[k]}) in a surface that must be "
            "approximated are not supported; split the surface there"
        )
    a, b = surface.domain[k]
    return np.concatenate([[a], inner, [b]])


def approximate_plate(
    surface,
    metres: float,
    tol: float | None,
    scales: tuple[float, float],
    breaks: tuple[FloatArray, FloatArray] | None = None,
    refine: tuple[bool, bool] = (True, True),
) -> PlateApproximation:
    """Bicubic plate within ``tol`` (metres) of a NURBS or degree > 3 surface.

    Parameters
    ----------
    surface : BSplineSurface
        Model units.
    metres : float
        Metres per model unit.
    tol : float or None
        Maximum closest-point distance (metres). None with ``breaks``: no refinement.
    scales : (c_u, c_v)
        Metres per parameter unit of the global reparameterisation.
    breaks : (u breaks, v breaks), optional
        Start grid (default: the surface's own distinct knots).
    refine : (bool, bool)
        Directions that may be bisected (a strip linear in v keeps its single v span).

    Raises
    ------
    ConversionError
        C⁰ knot lines, or ``tol`` not reached after :data:`MAX_ROUNDS` bisections.
    """
    where = f"entity {surface.label}"
    if breaks is None:
        bu, bv = (_initial_breaks(surface, k, where) for k in range(2))
    else:
        bu, bv = (np.asarray(b, dtype=float) for b in breaks)
    for _ in range(MAX_ROUNDS + 1):
        h, u, v, dev, dev_u, dev_v = _deviations(surface, bu, bv, metres)
        dist = _distance(surface, h, u, v, metres)
        bad = np.flatnonzero(dist > tol) if tol is not None else np.array([], dtype=int)
        if bad.size == 0:
            return _plate_data(surface, bu, bv, metres, scales, float(dist.max()), float(dev.max()))
        eu, ev = np.divmod(bad, bv.size - 1)
        top = np.maximum(dev_u[bad], dev_v[bad])
        # split the direction(s) that carry the error; both when neither dominates
        su = np.unique(eu[dev_u[bad] >= 0.25 * top]) if refine[0] else eu[:0]
        sv = np.unique(ev[dev_v[bad] >= 0.25 * top]) if refine[1] else ev[:0]
        if su.size + sv.size == 0:
            break
        bu, bv = _bisect(bu, su), _bisect(bv, sv)
    raise ConversionError(
        f"{where}: tolerance {tol:g} m not reached by bisection within {MAX_ROUNDS} rounds "
        f"(error {dist.max():.3g} m); use a larger --tol"
    )


def _plate_data(surface, bu, bv, metres, scales, error, bound) -> PlateApproximation:
    cu, cv = scales
    g = _grid_data(surface, bu, bv, metres)
    nodes = np.stack(
        [g[:, :, 0, 0], g[:, :, 1, 0] / cu, g[:, :, 0, 1] / cv, g[:, :, 1, 1] / (cu * cv)], axis=2
    ).reshape(bu.size * bv.size, 4, 3)
    iu, iv = [
        x.ravel()
        for x in np.meshgrid(np.arange(bu.size - 1), np.arange(bv.size - 1), indexing="ij")
    ]
    nv = bv.size
    conn = np.stack([iu * nv + iv, (iu + 1) * nv + iv, (iu + 1) * nv + iv + 1, iu * nv + iv + 1], 1)
    sizes = np.column_stack([cu * np.diff(bu)[iu], cv * np.diff(bv)[iv]])
    return PlateApproximation(nodes, conn, sizes, (bu, bv), (cu, cv), error, max(bound, error))
