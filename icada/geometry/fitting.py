"""Least-squares B-spline fitting of points, on given knots or within a tolerance.

With knots given, the control points minimise ``sum_k |C(u_k) - x_k|²`` (one linear least-squares
solve on the basis matrix; as many points as control points is interpolation, solved by sparse
LU). With a tolerance instead, the fit starts from one Bézier segment and adds knots where the
error is largest (a knot at the median parameter of the points in every span whose worst point
misses the tolerance) until every point is within it. The error is measured
at the given parameters, ``|C(u_k) - x_k|``, which bounds the distance of each point to the curve.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike, NDArray

from icada.errors import GeometryError
from icada.geometry.curve import BSplineCurve

__all__ = ["chord_parameters", "fit_points"]

FloatArray = NDArray[np.float64]


def chord_parameters(points: ArrayLike, centripetal: bool = False) -> FloatArray:
    """Chord-length (or centripetal) parameters of points, normalised to [0, 1].

    Parameters
    ----------
    points : (k, d) array_like
    centripetal : bool
        Use the square root of the chord lengths (Lee 1989), better for sharp turns.

    Returns
    -------
    (k,) float, non-decreasing, first 0 and last 1.
    """
    x = np.asarray(points, dtype=float)
    step = np.linalg.norm(np.diff(x, axis=0), axis=1)
    if centripetal:
        step = np.sqrt(step)
    total = float(step.sum())
    if not total > 0:
        raise GeometryError("fit: all points coincide, no chord-length parameters")
    t = np.concatenate([[0.0], np.cumsum(step)]) / total
    t[-1] = 1.0
    return t


def _solve(p: int, knots: FloatArray, u: FloatArray, x: FloatArray, name: str) -> BSplineCurve:
    n1 = knots.size - p - 1
    B = BSplineCurve(p, knots, np.zeros((n1, x.shape[1])), name=name).basis_matrix(u)
    why = (
        f"{name or 'fit'}: {n1} control points are not determined by the {u.size} points "
        "(too few parameters in some knot span; Schoenberg–Whitney fails)"
    )
    if u.size == n1:  # interpolation: banded, sparse LU keeps long chains fast
        try:
            cps = spla.splu(B.tocsc()).solve(x)
        except RuntimeError:  # exactly singular
            raise GeometryError(why) from None
    else:
        cps, _, rank, _ = np.linalg.lstsq(B.toarray(), x, rcond=None)
        if rank < n1:
            raise GeometryError(why)
    return BSplineCurve(p, knots, cps, name=name)


def fit_points(
    points: ArrayLike,
    degree: int = 3,
    *,
    tol: float | None = None,
    knots: ArrayLike | None = None,
    params: ArrayLike | None = None,
    name: str = "",
) -> BSplineCurve:
    """Least-squares polynomial B-spline through points, on given knots or within ``tol``.

    Parameters
    ----------
    points : (k, d) array_like
        Points to fit, d in {2, 3}, in [length].
    degree : int
        Degree p of the fit.
    tol : float, optional
        Largest allowed ``|C(u_k) - x_k|`` in [length]; knots are added until it holds.
        Exactly one of ``tol`` and ``knots`` must be given.
    knots : (n+p+2,) array_like, optional
        Knot vector of the fit; its domain must contain ``params``.
    params : (k,) array_like, optional
        Parameter of each point; default :func:`chord_parameters` mapped onto the knots' domain
        (or [0, 1]).
    name : str
        Name of the fitted curve.

    Returns
    -------
    BSplineCurve
        Clamped when fitted to ``tol``.

    Raises
    ------
    GeometryError
        Malformed input, too few points for the spline space, or ``tol`` not reachable before the
        fit interpolates.
    """
    label = name or "fit"
    x = np.asarray(points, dtype=float)
    if x.ndim != 2 or x.shape[1] not in (2, 3) or not np.all(np.isfinite(x)):
        raise GeometryError(f"{label}: points must be a finite (k, 2|3) array, got {x.shape}")
    if (tol is None) == (knots is None):
        raise GeometryError(f"{label}: give exactly one of tol and knots")
    if knots is not None:
        kv = np.asarray(knots, dtype=float)
        if kv.ndim != 1 or kv.size < 2 * degree + 2:
            raise GeometryError(f"{label}: knot vector too short for degree {degree}")
        a, b = float(kv[degree]), float(kv[kv.size - degree - 1])
    else:
        a, b = 0.0, 1.0
    u = a + (b - a) * chord_parameters(x) if params is None else np.asarray(params, dtype=float)
    if u.shape != (x.shape[0],) or np.any(np.diff(u) < 0):
        raise GeometryError(f"{label}: params must be a non-decreasing ({x.shape[0]},) array")
    if knots is not None:
        return _solve(degree, kv, u, x, name)
    if not (tol is not None and tol > 0):
        raise GeometryError(f"{label}: tol must be > 0, got {tol!r}")
    return _adaptive(x, u, degree, float(tol), name)


def _adaptive(x: FloatArray, u: FloatArray, p: int, tol: float, name: str) -> BSplineCurve:
    """Add knots at the median parameter of every failing span until the fit is within tol."""
    a, b = float(u[0]), float(u[-1])
    if not b > a:
        raise GeometryError(f"{name or 'fit'}: the parameters span an empty interval")
    inner = np.empty(0)
    while True:
        knots = np.concatenate([np.full(p + 1, a), inner, np.full(p + 1, b)])
        curve = _solve(p, knots, u, x, name)
        err = np.linalg.norm(curve.evaluate(u) - x, axis=1)
        if err.max() <= tol:
            return curve
        breaks = np.concatenate([[a], inner, [b]])
        span = np.clip(np.searchsorted(breaks, u, side="right") - 1, 0, breaks.size - 2)
        new = []
        for s in np.unique(span[err > tol]):
            inside = u[(span == s) & (u > breaks[s]) & (u < breaks[s + 1])]
            if inside.size >= 2:
                new.append(float(np.median(inside)))
        new_inner = np.unique(np.concatenate([inner, new]))
        if new_inner.size == inner.size or new_inner.size + p + 1 > np.unique(u).size:
            raise GeometryError(
                f"{name or 'fit'}: cannot fit {x.shape[0]} points within {tol:g}: worst error "
                f"{err.max():.3g} with {knots.size - p - 1} control points"
            )
        inner = new_inner
