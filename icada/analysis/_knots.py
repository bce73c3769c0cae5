"""Knot-vector tools used by the continuity analysis.

The analysis works on homogeneous control data ``[w·P, w]`` as a linear operand: knot insertion is a
matrix independent of the control points, so one matrix serves every isocurve of a surface at once.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from icada.tolerances import KNOT_TOL

__all__ = [
    "breakpoints",
    "full_index",
    "homogeneous",
    "insertion_matrix",
    "multiplicity",
    "n_spans",
    "refined_window",
    "refined_windows",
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
    knots: np.ndarray, p: int, u: float | np.ndarray, times: int
) -> tuple[np.ndarray, np.ndarray]:
    """Boehm knot insertion as a matrix acting on (homogeneous) control points.

    Parameters
    ----------
    knots : ndarray, shape (..., n+p+2)
        Leading axes are a batch: one knot vector (window) per knot to insert.
    p : int
        Degree.
    u : float or ndarray, shape (...)
        Knot to insert, inside the domain (one per knot vector).
    times : int
        How many times (>= 0).

    Returns
    -------
    A : ndarray, shape (..., n+1+times, n+1)
        New control points ``A @ P`` for the refined knot vector; each insertion is bidiagonal, so
        A has at most ``times + 1`` entries per row. Dense: the callers pass the few control
        points next to one knot (:func:`refined_windows`), where building a scipy.sparse matrix
        cost more than all the arithmetic (issue 15: half of ``icada inspect`` per curve).
    new_knots : ndarray, shape (..., n+p+2+times)
    """
    t0 = np.asarray(knots, dtype=float)
    batch = t0.shape[:-1]
    t = t0.reshape(-1, t0.shape[-1])
    uu = np.broadcast_to(np.asarray(u, dtype=float), batch).reshape(-1, 1)
    r = np.arange(t.shape[0])[:, None]
    A = np.broadcast_to(np.eye(t.shape[1] - p - 1), (t.shape[0], t.shape[1] - p - 1,
                                                     t.shape[1] - p - 1))
    for _ in range(times):
        k = np.count_nonzero(t <= uu, axis=1)[:, None] - 1  # span t[k] <= u < t[k+1]
        n_old = A.shape[1]
        i = np.arange(n_old + 1)[None, :]
        mid = (i > k - p) & (i <= k)
        lo, hi = t[r, np.minimum(i, t.shape[1] - 1)], t[r, np.minimum(i + p, t.shape[1] - 1)]
        alpha = np.where(i <= k - p, 1.0, 0.0)
        np.divide(uu - lo, hi - lo, out=alpha, where=mid)
        # Row i of the new polygon mixes old rows i-1 and i with weights (1-alpha, alpha).
        M = np.zeros((t.shape[0], n_old + 1, n_old))
        j = np.arange(n_old)
        M[:, j, j] = alpha[:, :-1]
        M[:, j + 1, j] = 1.0 - alpha[:, 1:]
        A = M @ A
        pos = np.arange(t.shape[1] + 1)[None, :]
        t = np.where(pos <= k, t[r, np.minimum(pos, t.shape[1] - 1)],
                     np.where(pos == k + 1, uu, t[r, np.maximum(pos - 1, 0)]))
    return A.reshape(batch + A.shape[1:]), t.reshape(batch + t.shape[1:])


def refined_windows(
    Pw: np.ndarray, knots: np.ndarray, p: int, us: np.ndarray, ms: np.ndarray
) -> Iterator[tuple[np.ndarray, np.ndarray, int, int]]:
    """Control rows around each knot ``us[j]`` after raising its multiplicity ``ms[j]`` to (at
    least) p, for many knots of one knot vector at once.

    Knots whose windows have the same shape (the same multiplicity, not cut by an end) are
    refined together in one batched insertion.

    Parameters
    ----------
    Pw : ndarray, shape (n+1, ...)
        Homogeneous control data; the first axis is the parameter direction of `knots`.
    knots : ndarray, shape (n+p+2,)
    p : int
        Degree.
    us : ndarray, shape (r,)
        Knots (or domain ends).
    ms : ndarray of int, shape (r,)
        Their current multiplicities.

    Yields
    ------
    index : ndarray of int, shape (g,)
        Which of `us` this group holds.
    rows : ndarray, shape (g, w, ...)
        Refined homogeneous rows of the two Bezier segments next to each knot (only these are
        formed, so the cost does not grow with the number of control points).
    i_left, i_right : int
        Indices in `rows` of the left and right limit points (equal unless the knot is a gap).
    """
    t = np.asarray(knots, dtype=float)
    us, ms = np.asarray(us, dtype=float).reshape(-1), np.asarray(ms, dtype=int).reshape(-1)
    n = len(t) - p - 2
    tol = KNOT_TOL * max(float(t[-1] - t[0]), 1.0)
    s = np.argmax(np.abs(t[None, :] - us[:, None]) <= tol, axis=1)
    # Only P[s-1-p .. s+m-1] act on the two spans next to u; cut that sub-spline out first so the
    # cost per knot does not grow with the number of control points.
    lo, hi = np.maximum(s - 1 - p, 0), np.minimum(s + ms - 1, n)
    Pw = np.asarray(Pw, dtype=float)
    flat = Pw.reshape(Pw.shape[0], -1)
    groups: dict[tuple[int, int, int], list[int]] = {}
    for j, shape in enumerate(zip(ms.tolist(), (s - lo).tolist(), (hi - lo).tolist(),
                                  strict=True)):
        groups.setdefault(shape, []).append(j)
    for (m, _, span), members in groups.items():
        index, width = np.array(members), span + 1
        g = lo[index][:, None]
        A, t_new = insertion_matrix(t[g + np.arange(width + p + 1)], p, us[index],
                                    max(p - m, 0))
        il, ir = full_index(t_new[0], p, float(us[index[0]]))
        rows = A @ flat[g + np.arange(width)]
        yield index, rows.reshape(rows.shape[:2] + Pw.shape[1:]), il, ir


def refined_window(
    Pw: np.ndarray, knots: np.ndarray, p: int, u: float, m: int
) -> tuple[np.ndarray, int, int]:
    """:func:`refined_windows` of the one knot `u` (multiplicity `m`): ``rows (w, ...)`` and
    the left and right limit indices in it."""
    ((_, rows, il, ir),) = refined_windows(Pw, knots, p, np.array([u]), np.array([m]))
    return rows[0], il, ir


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
