"""Parametric (C^k) and geometric (G1) continuity at the knots of B-spline curves and surfaces.

The nominal parametric continuity at a knot of multiplicity m is ``k = p - m``. Whether the tangent
is continuous there is a question about the geometry: after inserting the knot up to multiplicity p
the curve interpolates a control point, and the one-sided tangents point along the control polygon
towards the first *distinct* neighbour on each side. That is exact for rational curves too (positive
weights only scale the end derivative of a Bézier segment) and it picks the first non-vanishing
derivative when control points repeat.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.interpolate import BSpline

from icada.analysis._knots import (
    breakpoints,
    homogeneous,
    multiplicity,
    refined_window,
    refined_windows,
)
from icada.tolerances import ANGLE_TOL_DEG

if TYPE_CHECKING:
    from icada.geometry.curve import BSplineCurve
    from icada.geometry.surface import BSplineSurface

__all__ = [
    "KnotRecord",
    "angle_deg",
    "curve_knots",
    "curve_end_tangents",
    "surface_knot_lines",
]


@dataclass(frozen=True)
class KnotRecord:
    """Continuity at one interior breakpoint (a curve knot or a surface knot line).

    Parameters
    ----------
    u : float
        Knot value in the entity's own parameter domain.
    multiplicity : int
    continuity : int
        Nominal parametric continuity ``p - m`` (-1 for a gap).
    tangent_continuous : bool
        Tangent (curves) or tangent plane (surfaces, along the whole knot line) continuous.
    kink_angle_deg : float
        Angle between the left and right tangents (curves) or the largest angle between the left
        and right normals along the knot line (surfaces), in degrees.
    """

    u: float
    multiplicity: int
    continuity: int
    tangent_continuous: bool
    kink_angle_deg: float

    def __post_init__(self) -> None:
        if self.multiplicity < 1:
            raise ValueError(f"knot u={self.u}: multiplicity must be >= 1, got {self.multiplicity}")
        if not 0.0 <= self.kink_angle_deg <= 180.0 + 1e-9:
            raise ValueError(f"knot u={self.u}: kink angle {self.kink_angle_deg} outside [0, 180]")


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between vectors along the last axis, in degrees, shape ``a.shape[:-1]``.

    ``atan2(|a×b|, a·b)`` stays accurate for tiny angles, where ``acos`` loses half the digits.
    Zero vectors give 0.
    """
    a, b = _pad3(np.asarray(a, dtype=float)), _pad3(np.asarray(b, dtype=float))
    cross = np.linalg.norm(np.cross(a, b), axis=-1)
    return np.degrees(np.arctan2(cross, np.einsum("...i,...i->...", a, b)))


def _pad3(x: np.ndarray) -> np.ndarray:
    if x.shape[-1] == 3:
        return x
    return np.concatenate([x, np.zeros(x.shape[:-1] + (3 - x.shape[-1],))], axis=-1)


def _cartesian(Pw: np.ndarray) -> np.ndarray:
    return Pw[..., :-1] / Pw[..., -1:]


def _leg(P: np.ndarray, i: int, step: int, tol: float) -> np.ndarray:
    """Direction of increasing parameter from control point `i` to its first distinct neighbour.

    Parameters
    ----------
    P : ndarray, shape (n+1, ..., d)
        Cartesian control points; the trailing axes ``...`` (e.g. surface samples) are batched.
    i : int
        Index of the point the curve interpolates.
    step : int
        -1 for the left tangent, +1 for the right tangent.
    tol : float
        Distance below which two control points are the same point.

    Returns
    -------
    ndarray, shape (..., d)
        ``P[i] - P[i-j]`` (left) or ``P[i+j] - P[i]`` (right) for the smallest j with a distinct
        point; zeros where every point on that side coincides.
    """
    out = np.zeros(P.shape[1:])
    found = np.zeros(P.shape[1:-1], dtype=bool)
    j = i + step
    while 0 <= j < P.shape[0] and not np.all(found):
        leg = (P[j] - P[i]) * step
        new = ~found & (np.linalg.norm(leg, axis=-1) > tol)
        out[new] = leg[new]
        found |= new
        j += step
    return out


def curve_knots(curve: BSplineCurve, tol: float) -> list[KnotRecord]:
    """Continuity records of every interior breakpoint of a curve.

    Parameters
    ----------
    curve : BSplineCurve
    tol : float
        Distance (model length unit) below which two control points coincide.

    Returns
    -------
    list of KnotRecord
        In increasing u.
    """
    p, knots = int(curve.degree), np.asarray(curve.knots, dtype=float)
    Pw = homogeneous(curve.control_points, curve.weights)
    us, ms = breakpoints(knots, p)
    angles, gaps = np.zeros(us.size), np.zeros(us.size, dtype=bool)
    # All breakpoints at once (batched per window shape): one refinement per knot was most of
    # `icada inspect`'s time per curve (issue 15).
    for index, rows, il, ir in refined_windows(Pw, knots, p, us, ms):
        P = np.moveaxis(_cartesian(rows), 0, 1)  # (w, g, d): the batch as a trailing axis
        angles[index] = angle_deg(_leg(P, il, -1, tol), _leg(P, ir, +1, tol))
        gaps[index] = np.linalg.norm(P[il] - P[ir], axis=-1) > tol
    return [KnotRecord(float(u), int(m), p - int(m), bool(a <= ANGLE_TOL_DEG and not gap),
                       float(a)) for u, m, a, gap in zip(us, ms, angles, gaps, strict=True)]


def curve_end_tangents(
    curve: BSplineCurve, tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """End points and tangent directions at the start (right limit) and end (left limit).

    Returns
    -------
    start, start_tangent, end, end_tangent : ndarray, shape (d,)
        Points in the model's length unit; tangents point in the direction of increasing
        parameter (zeros for a curve that is a single point).
    """
    p, knots = int(curve.degree), np.asarray(curve.knots, dtype=float)
    Pw = homogeneous(curve.control_points, curve.weights)
    a, b = float(knots[p]), float(knots[len(knots) - p - 1])
    # Clamp both ends by insertion (a no-op for clamped curves) so the polygon ends on the curve.
    ends = {}
    for index, rows, il, ir in refined_windows(Pw, knots, p, np.array([a, b]),
                                               np.array([multiplicity(knots, a),
                                                         multiplicity(knots, b)])):
        for j, r in zip(index.tolist(), _cartesian(rows), strict=True):
            ends[j] = (r, ir) if j == 0 else (r, il)
    (P0, i0), (P1, i1) = ends[0], ends[1]
    return P0[i0], _leg(P0, i0, +1, tol), P1[i1], _leg(P1, i1, -1, tol)


def _samples(knots: np.ndarray, q: int, per_span: int = 4) -> np.ndarray:
    """Parameters along a knot line: every breakpoint, the domain ends and points in each span."""
    a, b = float(knots[q]), float(knots[len(knots) - q - 1])
    brk = np.concatenate([[a], breakpoints(knots, q)[0], [b]])
    s = np.linspace(0.0, 1.0, per_span + 1)
    return np.unique((brk[:-1, None] + np.diff(brk)[:, None] * s[None, :]).ravel())


def surface_knot_lines(surface: BSplineSurface, direction: int, tol: float) -> list[KnotRecord]:
    """Tangent-plane continuity along every interior knot line of one parameter direction.

    Parameters
    ----------
    surface : BSplineSurface
    direction : int
        0 for the lines ``u = const`` (knots in u), 1 for ``v = const``.
    tol : float
        Distance below which two control points coincide (model length unit).

    Returns
    -------
    list of KnotRecord
        ``kink_angle_deg`` is the largest normal jump along the line (a crease when > tolerance).
    """
    p, q = (int(x) for x in surface.degree)
    ku, kv = (np.asarray(k, dtype=float) for k in surface.knots)
    Pw = homogeneous(surface.control_points, surface.weights)
    if direction == 1:  # treat v as the knot direction by transposing the net
        p, q, ku, kv, Pw = q, p, kv, ku, np.swapaxes(Pw, 0, 1)
    vs = _samples(kv, q)
    records = []
    for u, m in zip(*breakpoints(ku, p), strict=True):
        angle, gap = _crease(Pw, ku, kv, p, q, float(u), int(m), vs, tol)
        ok = angle <= ANGLE_TOL_DEG and not gap
        records.append(KnotRecord(float(u), int(m), p - int(m), bool(ok), angle))
    return records


def _crease(
    Pw: np.ndarray,
    ku: np.ndarray,
    kv: np.ndarray,
    p: int,
    q: int,
    u: float,
    m: int,
    vs: np.ndarray,
    tol: float,
) -> tuple[float, bool]:
    """Largest angle between the left and right normals along the line ``u``; whether it gaps."""
    rows, il, ir = refined_window(Pw, ku, p, u, m)  # (n_rows, nv+1, d+1), homogeneous
    n_rows, n_v, c = rows.shape
    # Every refined row is a v-curve: evaluate them all at the samples in one call.
    spline = BSpline(kv, rows.transpose(1, 0, 2).reshape(n_v, n_rows * c), q)
    H = spline(vs).reshape(len(vs), n_rows, c).transpose(1, 0, 2)  # (n_rows, k, d+1)
    dH = spline.derivative()(vs).reshape(len(vs), n_rows, c).transpose(1, 0, 2)
    R = _pad3(_cartesian(H))
    # d(A/w)/dv has the direction of A' w - A w' (w > 0), which is all a normal needs.
    Tv_l = _pad3(dH[il, :, :-1] * H[il, :, -1:] - H[il, :, :-1] * dH[il, :, -1:])
    Tv_r = _pad3(dH[ir, :, :-1] * H[ir, :, -1:] - H[ir, :, :-1] * dH[ir, :, -1:])
    lu, ru = _leg(R, il, -1, tol), _leg(R, ir, +1, tol)
    n_l, n_r = np.cross(lu, Tv_l), np.cross(ru, Tv_r)
    # Samples at a degenerate edge (a pole, a collapsed row) have no normal: skip them.
    valid = (_sine(n_l, lu, Tv_l) > 1e-9) & (_sine(n_r, ru, Tv_r) > 1e-9)
    angles = angle_deg(n_l[valid], n_r[valid])
    gap = bool(np.any(np.linalg.norm(R[il] - R[ir], axis=-1) > tol))
    return (float(angles.max()) if angles.size else 0.0), gap


def _sine(n: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``|a×b| / (|a||b|)`` with 0 where a factor vanishes."""
    den = np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)
    return np.divide(np.linalg.norm(n, axis=-1), den, out=np.zeros_like(den), where=den > 0)
