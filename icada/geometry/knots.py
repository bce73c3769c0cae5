"""Knot-vector operations on coefficient rows: removal within a tolerance, splitting, reversal.

Like :mod:`icada.geometry.basis`, everything works on plain arrays: ``knots (n+p+2,)``, degree
``p`` and coefficient rows ``rows (n+1, m)`` that transform linearly (homogeneous points of a
curve, or the rows of a surface net flattened across the other direction). Curves and surfaces
wrap these kernels; the kernels do not validate.

Knot removal is the inverse of Boehm insertion solved in the least-squares sense: removing one copy
of ``u`` changes only ``p - s`` control rows (``s`` the multiplicity of ``u``), which must reproduce
``p - s + 1`` old rows. The error of removals from one knot (``remove_knot``) is measured in the
coefficient space of the original knot vector: the candidate is refined back by Boehm insertion and
its rows are compared with the original ones; by the convex-hull property this bounds the distance
between the two curves (or surfaces) everywhere (:func:`deviation_bound`). Many removals
(:func:`simplify_array`) bound each step the same way near its knot and add the bounds per knot
interval, which keeps the work local.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from icada.geometry import basis as bs

__all__ = [
    "remove_knot_array",
    "refine_to_array",
    "deviation_bound",
    "simplify_array",
    "split_array",
    "reverse_array",
    "hodograph_array",
]

FloatArray = NDArray[np.float64]
Bound = Callable[[FloatArray, FloatArray], float]


def remove_knot_array(
    knots: FloatArray, p: int, rows: FloatArray, u: float, tol: float
) -> tuple[FloatArray, FloatArray] | None:
    """Remove one copy of the interior knot ``u``, least squares on the rows it changes.

    Parameters
    ----------
    knots : (n+p+2,) float
    p : int
    rows : (n+1, m) float
    u : float
        An interior knot (within ``tol`` of one).
    tol : float
        Absolute knot tolerance.

    Returns
    -------
    (knots (n+p+1,), rows (n, m)) or None when ``u`` is not an interior knot.
        Exact (to rounding) when the spline lies in the smaller space; otherwise the least-squares
        best rows with the neighbours kept.
    """
    step = _removal(knots, p, rows, u, tol)
    return None if step is None else (step[0], step[1])


def _removal(
    knots: FloatArray, p: int, rows: FloatArray, u: float, tol: float
) -> tuple[FloatArray, FloatArray, int, int, FloatArray] | None:
    """:func:`remove_knot_array` plus ``lo, hi, alpha``: old rows ``lo..hi`` are
    ``alpha_i Q_i + (1 - alpha_i) Q_{i-1}`` of the new rows Q; all others are copies."""
    n1 = rows.shape[0]
    a, b = knots[p], knots[n1]
    hit = np.flatnonzero(np.abs(knots - u) <= tol)
    if hit.size == 0 or not (a + tol < u < b - tol):
        return None
    r, s = int(hit[-1]), int(hit.size)
    new_k = np.delete(knots, r)
    k = r - 1  # span of u in the new knot vector
    lo, hi = k - p + 1, k - (s - 1)  # rows lo..hi of the old net depend on unknown new rows
    i = np.arange(lo, hi + 1)
    alpha = (u - new_k[i]) / (new_k[i + p] - new_k[i])
    new = np.empty((n1 - 1, rows.shape[1]))
    new[:lo] = rows[:lo]
    new[hi:] = rows[hi + 1 :]
    nu = hi - lo  # = p - s unknown rows lo..hi-1 (-1 at a jump, s = p+1: the right row stays)
    if nu > 0:
        M = np.zeros((nu + 1, nu))
        M[np.arange(nu), np.arange(nu)] = alpha[:nu]
        M[np.arange(1, nu + 1), np.arange(nu)] = 1.0 - alpha[1:]
        rhs = rows[lo : hi + 1].copy()
        rhs[0] -= (1.0 - alpha[0]) * rows[lo - 1]
        rhs[-1] -= alpha[-1] * new[hi]
        new[lo:hi] = np.linalg.lstsq(M, rhs, rcond=None)[0]
    return new_k, new, lo, hi, alpha


def refine_to_array(
    knots: FloatArray, p: int, rows: FloatArray, target: FloatArray, tol: float
) -> FloatArray:
    """Rows of the same spline on the finer knot vector ``target`` (a superset of ``knots``).

    Returns
    -------
    (target.size - p - 1, m) float
    """
    values, counts = np.unique(target, return_counts=True)
    for u, c in zip(values, counts, strict=True):
        missing = int(c) - int(np.count_nonzero(np.abs(knots - u) <= tol))
        if missing > 0:
            knots, rows = bs.insert_knot_array(knots, p, rows, float(u), missing)
    return rows


def deviation_bound(original: FloatArray, candidate: FloatArray, rational: bool) -> float:
    """Upper bound of the distance between two splines with rows on the same knot vector.

    Parameters
    ----------
    original, candidate : (..., d+1) float
        Homogeneous rows ``[w·P, w]``.
    rational : bool
        Polynomial rows have ``w = 1`` and the bound is the largest control-point distance. For
        rational rows ``C - C' = ((A - A') - C' (w - w')) / w`` with ``A = w·P`` gives
        ``max(|ΔA| + R |Δw|) / min w``, R the largest distance of the candidate's control points
        from the centre of the original's box (the origin is moved there first); a candidate with a
        weight <= 0 has no bound (inf).

    Returns
    -------
    float, in the rows' length unit
    """
    d1 = original.shape[-1]
    P0 = original.reshape(-1, d1)
    P1 = candidate.reshape(-1, d1)
    if not rational:
        return float(np.linalg.norm(P0[:, :-1] - P1[:, :-1], axis=1).max())
    w0, w1 = P0[:, -1], P1[:, -1]
    if np.any(w1 <= 0):
        return float("inf")
    X0 = P0[:, :-1] / w0[:, None]
    c = 0.5 * (X0.min(axis=0) + X0.max(axis=0))
    dA = (P0[:, :-1] - c * w0[:, None]) - (P1[:, :-1] - c * w1[:, None])
    R = float(np.linalg.norm(P1[:, :-1] / w1[:, None] - c, axis=1).max())
    return float((np.linalg.norm(dA, axis=1) + R * np.abs(w0 - w1)).max() / w0.min())


def simplify_array(
    knots: FloatArray, p: int, rows: FloatArray, tol: float, knot_tol: float, bound: Bound
) -> tuple[FloatArray, FloatArray]:
    """Remove every interior knot copy that can go with the result within ``tol`` of the original.

    Greedy passes over the distinct interior knots, each copy tried in turn. A removal changes the
    spline only where the rows it recomputes act, ``[t_lo, t_{hi+p+1}]``; its own error there is
    bounded exactly (``bound`` of the rows refined back, which differ only in rows ``lo..hi``).
    Every interval of the original knot vector keeps the sum of the bounds of the removals that
    touched it, and a removal is kept only while that sum stays within ``tol`` (as Piegl & Tiller
    do), so the final spline is within ``tol`` of the original everywhere. Local work only: the
    cost per try is O(p + n) (one copy of the rows).

    Returns
    -------
    (knots, rows) of the simplified spline.
    """
    breaks = np.unique(knots[p : rows.shape[0] + 1])
    spent = np.zeros(breaks.size - 1)  # error bound already used on each original interval
    cur_k, cur_r = knots, rows
    changed = True
    while changed:
        changed = False
        for u in bs.distinct_knots(cur_k, p, cur_r.shape[0] - 1, knot_tol)[0]:
            while (step := _removal(cur_k, p, cur_r, float(u), knot_tol)) is not None:
                new_k, new_r, lo, hi, alpha = step
                w0, w1 = max(lo - p, 0), min(hi + p + 1, cur_r.shape[0])
                back = cur_r[w0:w1].copy()  # the candidate on the current knots, near u
                a_ = alpha[:, None]
                back[lo - w0 : hi + 1 - w0] = a_ * new_r[lo : hi + 1] + (1 - a_) * new_r[lo - 1 : hi]
                err = bound(cur_r[w0:w1], back)
                touched = (breaks[:-1] < cur_k[hi + p + 1]) & (breaks[1:] > cur_k[lo])
                if not spent[touched].max(initial=0.0) + err <= tol:
                    break
                spent[touched] += err
                cur_k, cur_r = new_k, new_r
                changed = True
    return cur_k, cur_r


def split_array(
    knots: FloatArray, p: int, rows: FloatArray, u: float, tol: float
) -> tuple[tuple[FloatArray, FloatArray], tuple[FloatArray, FloatArray]]:
    """Split a spline at the interior parameter ``u`` into two clamped pieces.

    The spline is clamped, ``u`` is raised to multiplicity p and the net is cut there; both pieces
    share the row at ``u``.

    Returns
    -------
    ((knots_left, rows_left), (knots_right, rows_right))
    """
    knots, rows = bs.clamp_array(knots, p, rows, tol)
    near = np.flatnonzero(np.abs(knots - u) <= tol)
    if near.size:
        u = float(knots[near[0]])  # snap onto the existing knot
    have = near.size
    knots, rows = bs.insert_knot_array(knots, p, rows, u, max(0, p - have))
    j0 = int(np.flatnonzero(knots == u)[0])
    left = (np.concatenate([knots[: j0 + p], [u]]), rows[:j0].copy())
    right_k = np.concatenate([[u], knots[j0:]])
    right = (right_k, rows[rows.shape[0] - (right_k.size - p - 1) :].copy())
    return left, right


def reverse_array(
    knots: FloatArray, p: int, rows: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """The same spline run backwards on the same domain: ``u -> a + b - u``."""
    a, b = knots[p], knots[rows.shape[0]]
    new = (a + b) - knots[::-1]
    # The domain ends map onto each other exactly; rounding must not move them.
    new[p], new[rows.shape[0]] = a, b
    return new, rows[::-1].copy()


def hodograph_array(
    knots: FloatArray, p: int, rows: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Derivative of a polynomial spline as a spline of degree p-1 (Piegl & Tiller Eq. 3.8).

    ``Q_i = p (P_{i+1} - P_i) / (t_{i+p+1} - t_{i+1})`` on the knot vector without its first and
    last entries; a zero denominator belongs to a basis function that vanishes (its row is 0).

    Returns
    -------
    (knots (n+p,), rows (n, m)) of degree p-1; rows in [rows]/[u].
    """
    den = knots[p + 1 : p + rows.shape[0]] - knots[1 : rows.shape[0]]
    diff = rows[1:] - rows[:-1]
    safe = np.where(den > 0, den, 1.0)
    Q = np.where((den > 0)[:, None], p * diff / safe[:, None], 0.0)
    return knots[1:-1].copy(), Q
