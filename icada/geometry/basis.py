"""Vectorised B-spline basis kernels shared by curves and surfaces.

Everything here works on plain arrays (no validation): the knot vector ``knots (n+p+2,)``, the
degree ``p`` and parameter arrays ``u (k,)``. Loops run over the degree only, never over parameters.
Algorithms follow Piegl & Tiller, *The NURBS Book* (2nd ed.): A2.1 (span), A2.2 (basis), A2.3
(derivatives), A5.1 (Boehm insertion).
"""

from __future__ import annotations

from math import comb

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "find_spans",
    "basis_functions",
    "evaluate_points",
    "basis_derivatives",
    "rational_basis_derivatives",
    "quotient_rule",
    "quotient_rule_2d",
    "insert_knot_array",
    "insert_periodic_array",
    "clamp_array",
    "bezier_decompose_array",
    "elevate_array",
    "distinct_knots",
    "wrap",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]


def find_spans(knots: FloatArray, p: int, n: int, u: FloatArray) -> IntArray:
    """Knot-span index of every parameter.

    Parameters
    ----------
    knots : (n+p+2,) float
        Knot vector.
    p, n : int
        Degree and index of the last control point.
    u : (k,) float
        Parameters inside the domain ``[knots[p], knots[n+1]]``.

    Returns
    -------
    (k,) intp
        ``s`` with ``knots[s] <= u < knots[s+1]`` and ``p <= s <= n``; the domain end belongs to the
        last non-empty span.
    """
    # The last non-empty span ends at knots[n+1]; clipping to it puts u == b in that span.
    last = int(np.searchsorted(knots, knots[n + 1], side="left")) - 1
    spans = np.searchsorted(knots, u, side="right") - 1
    return np.clip(spans, p, last)


def basis_functions(knots: FloatArray, p: int, spans: IntArray, u: FloatArray) -> FloatArray:
    """The p+1 non-zero basis functions at every parameter (Cox–de Boor, A2.2).

    Returns
    -------
    (p+1, k) float
        ``N[j, i]`` is basis function ``spans[i]-p+j`` at ``u[i]``.
    """
    k = u.shape[0]
    N = np.empty((p + 1, k))
    N[0] = 1.0
    left = np.empty((p + 1, k))
    right = np.empty((p + 1, k))
    tmp = np.empty(k)
    saved = np.empty(k)
    # In-place ufuncs: this is the hot path of evaluation, and temporaries dominate its cost.
    for j in range(1, p + 1):
        np.subtract(u, knots[spans + (1 - j)], out=left[j])
        np.subtract(knots[spans + j], u, out=right[j])
        saved[:] = 0.0
        for r in range(j):
            # Denominators are knot differences that straddle a non-empty span: always > 0.
            np.add(right[r + 1], left[j - r], out=tmp)
            np.divide(N[r], tmp, out=tmp)
            np.multiply(right[r + 1], tmp, out=N[r])
            N[r] += saved
            np.multiply(left[j - r], tmp, out=saved)
        N[j] = saved
    return N


#: Parameters per block in :func:`evaluate_points`: blocks this size keep work arrays in cache.
CHUNK = 1 << 14


def evaluate_points(knots: FloatArray, p: int, pts: FloatArray, u: FloatArray) -> FloatArray:
    """Sum of basis functions times coefficients, ``sum_j N_j(u) pts[j]``, blockwise.

    Parameters
    ----------
    knots : (n+p+2,) float
    pts : (n+1, m) float
        Control points (Cartesian or homogeneous).
    u : (k,) float
        Parameters inside the domain.

    Returns
    -------
    (k, m) float
    """
    n = pts.shape[0] - 1
    out = np.empty((u.shape[0], pts.shape[1]))
    cols = np.ascontiguousarray(pts.T)  # 1-D gathers per coordinate are cheaper than row gathers
    for start in range(0, u.shape[0], CHUNK):
        uc = u[start : start + CHUNK]
        spans = find_spans(knots, p, n, uc)
        N = basis_functions(knots, p, spans, uc)
        idx = [spans - (p - j) for j in range(p + 1)]
        acc = np.empty(uc.shape[0])
        tmp = np.empty(uc.shape[0])
        for c in range(cols.shape[0]):
            col = cols[c]
            np.multiply(N[0], np.take(col, idx[0]), out=acc)
            for j in range(1, p + 1):
                np.multiply(N[j], np.take(col, idx[j]), out=tmp)
                acc += tmp
            out[start : start + CHUNK, c] = acc
    return out


def _ndu_table(knots: FloatArray, p: int, spans: IntArray, u: FloatArray) -> FloatArray:
    """A2.3 table: upper triangle basis functions of rising degree, lower one knot differences."""
    k = u.shape[0]
    ndu = np.empty((p + 1, p + 1, k))
    ndu[0, 0] = 1.0
    left = np.empty((p + 1, k))
    right = np.empty((p + 1, k))
    for j in range(1, p + 1):
        left[j] = u - knots[spans + 1 - j]
        right[j] = knots[spans + j] - u
        saved = np.zeros(k)
        for r in range(j):
            ndu[j, r] = right[r + 1] + left[j - r]
            temp = ndu[r, j - 1] / ndu[j, r]
            ndu[r, j] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        ndu[j, j] = saved
    return ndu


def basis_derivatives(
    knots: FloatArray, p: int, spans: IntArray, u: FloatArray, order: int
) -> FloatArray:
    """Basis functions and their derivatives up to ``order`` (A2.3, vectorised over parameters).

    Returns
    -------
    (order+1, p+1, k) float
        ``D[m, j, i]`` = m-th derivative of basis function ``spans[i]-p+j`` at ``u[i]``
        (units 1/[u]^m); orders above p are zero.
    """
    k = u.shape[0]
    ndu = _ndu_table(knots, p, spans, u)
    ders = np.zeros((order + 1, p + 1, k))
    ders[0] = ndu[:, p]
    top = min(order, p)
    a = np.empty((2, p + 1, k))
    for r in range(p + 1):
        s1, s2 = 0, 1
        a[0, 0] = 1.0
        for m in range(1, top + 1):
            d = np.zeros(k)
            rk, pk = r - m, p - m
            if r >= m:
                a[s2, 0] = a[s1, 0] / ndu[pk + 1, rk]
                d += a[s2, 0] * ndu[rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = m - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                a[s2, j] = (a[s1, j] - a[s1, j - 1]) / ndu[pk + 1, rk + j]
                d += a[s2, j] * ndu[rk + j, pk]
            if r <= pk:
                a[s2, m] = -a[s1, m - 1] / ndu[pk + 1, r]
                d += a[s2, m] * ndu[r, pk]
            ders[m, r] = d
            s1, s2 = s2, s1
    factor = float(p)
    for m in range(1, top + 1):
        ders[m] *= factor
        factor *= p - m
    return ders


def rational_basis_derivatives(ders: FloatArray, w_local: FloatArray) -> FloatArray:
    """Derivatives of the rational basis ``R_j = N_j w_j / W`` by the quotient-rule recursion.

    Parameters
    ----------
    ders : (order+1, p+1, k) float
        Polynomial basis derivatives from :func:`basis_derivatives`.
    w_local : (p+1, k) float
        Weights of the local control points.

    Returns
    -------
    (order+1, p+1, k) float
    """
    nw = ders * w_local[None]
    return quotient_rule(nw, nw.sum(axis=1)[:, None])  # W: derivatives of the weight function


def quotient_rule(num: FloatArray, w: FloatArray) -> FloatArray:
    """Derivatives of ``num / w`` from the derivatives of both (Piegl & Tiller Eq. 4.8, A4.2).

    The one quotient rule of icada: rational curves, rational basis functions and rational Bézier
    segments all divide through it.

    Parameters
    ----------
    num : (m+1, ...) float
        ``d^i num / du^i`` for i = 0..m (e.g. the homogeneous ``w·P`` part, shape (m+1, k, d)).
    w : (m+1, ...) float
        ``d^i w / du^i``, broadcastable against ``num`` (e.g. shape (m+1, k, 1)).

    Returns
    -------
    (m+1, ...) float
        ``d^i (num/w) / du^i``; units those of ``num/w`` per [u]^i.
    """
    C = np.empty(np.broadcast_shapes(num.shape, w.shape))
    for m in range(num.shape[0]):
        acc = np.array(num[m], dtype=float, copy=True)
        for i in range(1, m + 1):
            acc -= comb(m, i) * w[i] * C[m - i]
        C[m] = acc / w[0]
    return C


def quotient_rule_2d(num: FloatArray, w: FloatArray) -> FloatArray:
    """Mixed partials of ``num / w`` from those of both (Piegl & Tiller Eq. 4.20, A4.4).

    Parameters
    ----------
    num : (o+1, o+1, ...) float
        ``d^(a+b) num / du^a dv^b``.
    w : (o+1, o+1, ...) float
        The same of the weight function, broadcastable against ``num``.

    Returns
    -------
    (o+1, o+1, ...) float
    """
    S = np.empty(np.broadcast_shapes(num.shape, w.shape))
    n = num.shape[0]
    for a in range(n):
        for b in range(n):
            acc = np.array(num[a, b], dtype=float, copy=True)
            for i in range(a + 1):
                for j in range(b + 1):
                    if i or j:
                        acc -= comb(a, i) * comb(b, j) * w[i, j] * S[a - i, b - j]
            S[a, b] = acc / w[0, 0]
    return S


def insert_knot_array(
    knots: FloatArray, p: int, pts: FloatArray, u: float, times: int
) -> tuple[FloatArray, FloatArray]:
    """Boehm insertion of ``u`` ``times`` times into a B-spline with coefficient rows ``pts``.

    Parameters
    ----------
    knots : (n+p+2,) float
    pts : (n+1, m) float
        Any coefficients that transform linearly (homogeneous points, identity columns, rows of a
        surface net flattened).
    u : float
        Parameter inside ``[knots[p], knots[n+1]]``.

    Returns
    -------
    knots : (n+p+2+times,) float
    pts : (n+1+times, m) float
    """
    for _ in range(times):
        n = pts.shape[0] - 1
        # Take the span left of u at the domain end, where no span on the right exists.
        side = "left" if u >= knots[n + 1] else "right"
        s = int(np.searchsorted(knots, u, side=side)) - 1
        i = np.arange(s - p + 1, s + 1)
        alpha = ((u - knots[i]) / (knots[i + p] - knots[i]))[:, None]
        new = np.empty((n + 2, pts.shape[1]))
        new[: s - p + 1] = pts[: s - p + 1]
        new[s + 1 :] = pts[s:]
        new[i] = alpha * pts[i] + (1.0 - alpha) * pts[i - 1]
        knots = np.insert(knots, s + 1, u)
        pts = new
    return knots, pts


def insert_periodic_array(
    knots: FloatArray, p: int, pts: FloatArray, u: float, times: int, tol: float
) -> tuple[FloatArray, FloatArray]:
    """Insert ``u`` and all its periodic images into an unwrapped periodic B-spline.

    The stored form (m distinct coefficient rows followed by p repeats, knots continuing with
    period T) is extended by enough periods on both sides, every image ``u + kT`` is inserted
    there, and the window of the new period is cut out again, so the result is again an unwrapped
    periodic spline with m + times distinct rows and the same domain.
    """
    n1 = pts.shape[0]
    m = n1 - p
    a, b = float(knots[p]), float(knots[n1])
    T = b - a
    if u >= b - tol:  # the seam: b and a are the same point of the period
        u = a
    reps = -(-p // m) + 1
    ext_k = np.concatenate(
        [knots[:m] - k * T for k in range(reps, 0, -1)]
        + [knots]
        + [knots[-m:] + k * T for k in range(1, reps + 1)]
    )
    ext_p = np.concatenate([pts[:m]] * reps + [pts] + [pts[p : p + m]] * reps)
    for k in range(-reps, reps + 1):
        ext_k, ext_p = insert_knot_array(ext_k, p, ext_p, u + k * T, times)
    first = int(np.searchsorted(ext_k, a + tol, side="right")) - 1 - p
    mm = m + times
    new_k = ext_k[first : first + mm + 2 * p + 1].copy()
    # Snap onto the exact domain ends: rounding in u + kT must not move them or unsort the copies.
    new_k[np.abs(new_k - a) <= tol] = a
    new_k[np.abs(new_k - b) <= tol] = b
    return new_k, ext_p[first : first + mm + p]


def _multiplicity(knots: FloatArray, u: float, tol: float) -> int:
    return int(np.count_nonzero(np.abs(knots - u) <= tol))


def clamp_array(
    knots: FloatArray, p: int, pts: FloatArray, tol: float
) -> tuple[FloatArray, FloatArray]:
    """Equal clamped representation: end knots raised to multiplicity p+1, outside part dropped.

    ``tol`` is the absolute knot tolerance. Returns ``(knots, pts)`` like :func:`insert_knot_array`.
    """
    n = pts.shape[0] - 1
    a, b = float(knots[p]), float(knots[n + 1])
    knots, pts = insert_knot_array(knots, p, pts, a, max(0, p - _multiplicity(knots, a, tol)))
    s = int(np.searchsorted(knots, a + tol, side="right")) - 1
    knots = np.concatenate([np.full(p + 1, a), knots[s + 1 :]])
    pts = pts[s - p :]
    knots, pts = insert_knot_array(knots, p, pts, b, max(0, p - _multiplicity(knots, b, tol)))
    s = int(np.searchsorted(knots, b - tol, side="left")) - 1
    knots = np.concatenate([knots[: s + 1], np.full(p + 1, b)])
    pts = pts[: s + 1]
    return knots, pts


def bezier_decompose_array(
    knots: FloatArray, p: int, pts: FloatArray, tol: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Split into Bézier segments by clamping and inserting every interior knot to multiplicity p.

    Returns
    -------
    breaks : (nseg+1,) float
        Distinct knots bounding the segments.
    knots : (p+1 + nseg*p,) float
        The Bézier knot vector.
    pts : (nseg*p+1, m) float
        Segment e uses rows ``e*p .. e*p+p``.
    """
    knots, pts = clamp_array(knots, p, pts, tol)
    a, b = knots[0], knots[-1]
    inner = knots[(knots > a + tol) & (knots < b - tol)]
    distinct = _distinct(inner, tol)
    for u in distinct:
        knots, pts = insert_knot_array(knots, p, pts, u, max(0, p - _multiplicity(knots, u, tol)))
    return np.concatenate([[a], distinct, [b]]), knots, pts


def distinct_knots(knots: FloatArray, p: int, n: int, tol: float) -> tuple[FloatArray, IntArray]:
    """Distinct knots strictly inside the domain and their multiplicities (clusters within tol)."""
    a, b = knots[p], knots[n + 1]
    inner = knots[(knots > a + tol) & (knots < b - tol)]
    if inner.size == 0:
        return np.empty(0), np.empty(0, dtype=np.intp)
    starts = np.flatnonzero(np.concatenate([[True], np.diff(inner) > tol]))
    mult = np.diff(np.append(starts, inner.size))
    return inner[starts].copy(), mult


def elevate_array(
    knots: FloatArray, p: int, pts: FloatArray, times: int, tol: float
) -> tuple[FloatArray, FloatArray]:
    """Degree elevation p -> p+times of a B-spline with coefficient rows ``pts`` (clamped first).

    Every multiplicity rises by ``times``. The new coefficients solve collocation at the Greville
    abscissae of the elevated space, which contains the old spline (Schoenberg–Whitney makes the
    system non-singular), so the result is exact up to rounding.
    """
    knots, pts = clamp_array(knots, p, pts, tol)
    n = pts.shape[0] - 1
    q = p + times
    a, b = knots[0], knots[-1]
    u_in, mult = distinct_knots(knots, p, n, tol)
    new = np.concatenate([np.full(q + 1, a), np.repeat(u_in, mult + times), np.full(q + 1, b)])
    n1 = new.size - q - 1
    grev = np.convolve(new[1:-1], np.ones(q) / q, mode="valid")
    spans = find_spans(new, q, n1 - 1, grev)
    M = np.zeros((n1, n1))
    M[np.arange(n1)[None, :], spans[None, :] + np.arange(-q, 1)[:, None]] = basis_functions(
        new, q, spans, grev
    )
    return new, np.linalg.solve(M, evaluate_points(knots, p, pts, grev))


def wrap(u: FloatArray, a: float, b: float, tol: float) -> FloatArray:
    """Parameters of a periodic spline mapped onto its base interval ``[a, b]``.

    Values within ``tol`` of the interval (and NaN, left for the caller's domain check) stay as
    they are; every other finite value moves by whole periods ``b - a``.
    """
    out = np.isfinite(u) & ((u < a - tol) | (u > b + tol))
    return np.where(out, a + np.mod(u - a, b - a), u)


def _distinct(sorted_knots: FloatArray, tol: float) -> FloatArray:
    """First member of every cluster of knots closer than tol."""
    if sorted_knots.size == 0:
        return sorted_knots
    keep = np.concatenate([[True], np.diff(sorted_knots) > tol])
    return sorted_knots[keep]
