"""Knot-vector tools used by the continuity analysis.

The analysis works on homogeneous control data ``[w·P, w]`` as a linear operand: knot insertion is a
matrix independent of the control points, so one matrix serves every isocurve of a surface at once.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from icada.tolerances import KNOT_TOL

__all__ = [
    "breakpoints",
    "full_index",
    "homogeneous",
    "insertion_matrix",
    "multiplicity",
    "n_spans",
    "refined_window",
]


def _domain(knots: np.ndarray, p: int) -> tuple[float, float]:
    return float(knots[p]), float(knots[len(knots) - p - 1])


def breakpoints(knots: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Distinct interior knots of the domain and their multiplicities.

    Parameters
    ----------
    knots : ndarray, shape (n+p+2,)
    p : int
        Degree.

    Returns
    -------
    u : ndarray, shape (r,)
        Interior breakpoints, strictly inside ``(knots[p], knots[n+1])``.
    multiplicity : ndarray of int, shape (r,)
    """
    knots = np.asarray(knots, dtype=float)
    a, b = _domain(knots, p)
    tol = KNOT_TOL * max(b - a, 1.0)
    inner = knots[(knots > a + tol) & (knots < b - tol)]
    if inner.size == 0:
        return np.zeros(0), np.zeros(0, dtype=int)
    # A new breakpoint starts wherever the gap to the previous knot exceeds the tolerance.
    starts = np.concatenate([[True], np.diff(inner) > tol])
    group = np.cumsum(starts) - 1
    mult = np.bincount(group)
    return inner[starts], mult.astype(int)


def n_spans(knots: np.ndarray, p: int) -> int:
    """Number of non-empty knot spans (Bézier segments) in the domain."""
    return int(breakpoints(knots, p)[0].size + 1)


def insertion_matrix(
    knots: np.ndarray, p: int, u: float, times: int
) -> tuple[sp.csr_matrix, np.ndarray]:
    """Boehm knot insertion as a sparse matrix acting on (homogeneous) control points.

    Parameters
    ----------
    knots : ndarray, shape (n+p+2,)
    p : int
        Degree.
    u : float
        Knot to insert, inside the domain.
    times : int
        How many times (>= 0).

    Returns
    -------
    A : scipy.sparse.csr_matrix, shape (n+1+times, n+1)
        New control points ``A @ P`` for the refined knot vector; each insertion is bidiagonal, so
        A has at most ``times + 1`` entries per row.
    new_knots : ndarray, shape (n+p+2+times,)
    """
    t = np.asarray(knots, dtype=float)
    # Built dense and converted once: the callers pass the few control points next to one knot
    # (refined_window), where scipy.sparse construction per insertion cost more than the
    # arithmetic (issue 15: it dominated `icada inspect` on many curves).
    A = np.eye(len(t) - p - 1)
    for _ in range(times):
        k = int(np.searchsorted(t, u, side="right")) - 1  # span t[k] <= u < t[k+1]
        n_old = A.shape[0]
        i = np.arange(n_old + 1)
        alpha = np.where(i <= k - p, 1.0, 0.0)
        mid = (i > k - p) & (i <= k)
        alpha[mid] = (u - t[i[mid]]) / (t[i[mid] + p] - t[i[mid]])
        # Row i of the new polygon mixes old rows i-1 and i with weights (1-alpha, alpha).
        M = np.zeros((n_old + 1, n_old))
        M[i[:-1], i[:-1]] = alpha[:-1]
        M[i[1:], i[1:] - 1] = 1.0 - alpha[1:]
        A = M @ A
        t = np.insert(t, k + 1, u)
    return sp.csr_matrix(A), t


def refined_window(
    Pw: np.ndarray, knots: np.ndarray, p: int, u: float, m: int
) -> tuple[np.ndarray, int, int]:
    """Control rows around `u` after raising its multiplicity from `m` to (at least) p.

    Parameters
    ----------
    Pw : ndarray, shape (n+1, ...)
        Homogeneous control data; the first axis is the parameter direction of `knots`.
    knots : ndarray, shape (n+p+2,)
    p : int
        Degree.
    u : float
        The knot (or a domain end).
    m : int
        Its current multiplicity.

    Returns
    -------
    rows : ndarray, shape (w, ...)
        Refined homogeneous rows of the two Bezier segments next to `u` (only these are formed,
        so the cost does not grow with the number of control points).
    i_left, i_right : int
        Indices in `rows` of the left and right limit points (equal unless `u` is a gap).
    """
    t = np.asarray(knots, dtype=float)
    n = len(t) - p - 2
    tol = KNOT_TOL * max(float(t[-1] - t[0]), 1.0)
    s = int(np.flatnonzero(np.abs(t - u) <= tol)[0])
    # Only P[s-1-p .. s+m-1] act on the two spans next to u; cut that sub-spline out first so the
    # cost per knot does not grow with the number of control points.
    lo, hi = max(s - 1 - p, 0), min(s + m - 1, n)
    A, t_new = insertion_matrix(t[lo : hi + p + 2], p, u, max(p - m, 0))
    il, ir = full_index(t_new, p, u)
    flat = np.asarray(Pw, dtype=float)[lo : hi + 1].reshape(hi + 1 - lo, -1)
    rows = (A @ flat).reshape((A.shape[0],) + Pw.shape[1:])
    return rows, il, ir


def multiplicity(knots: np.ndarray, u: float) -> int:
    """How many knots equal `u` (within :data:`~icada.tolerances.KNOT_TOL` of the knot span)."""
    t = np.asarray(knots, dtype=float)
    tol = KNOT_TOL * max(float(t[-1] - t[0]), 1.0)
    return int(np.count_nonzero(np.abs(t - u) <= tol))


def full_index(knots: np.ndarray, p: int, u: float) -> tuple[int, int]:
    """Control-point indices of the left and right limits at a knot of multiplicity >= p.

    Returns ``(i_left, i_right)``: with multiplicity exactly p both are the index of the control
    point the curve interpolates; with p+1 (a gap) they differ by one.
    """
    t = np.asarray(knots, dtype=float)
    tol = KNOT_TOL * max(float(t[-1] - t[0]), 1.0)
    hits = np.flatnonzero(np.abs(t - u) <= tol)
    s, m = int(hits[0]), int(hits.size)
    return s - 1, s + m - p - 1


def homogeneous(control_points: np.ndarray, weights: np.ndarray | None) -> np.ndarray:
    """``[w·P, w]`` with the last axis extended by one; weights of 1 when None."""
    P = np.asarray(control_points, dtype=float)
    w = np.ones(P.shape[:-1]) if weights is None else np.asarray(weights, dtype=float)
    return np.concatenate([P * w[..., None], w[..., None]], axis=-1)
