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
    "periodic_knots",
    "remove_periodic_array",
    "deviation_bound",
    "simplify_array",
    "simplify_periodic_array",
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
    knots: FloatArray,
    p: int,
    rows: FloatArray,
    target: FloatArray,
    tol: float,
    periodic: bool = False,
) -> FloatArray:
    """Rows of the same spline on the finer knot vector ``target`` (a superset of ``knots``).

    A periodic spline (stored unwrapped) gets the missing knots of one period inserted with their
    periodic images (:func:`icada.geometry.basis.insert_periodic_array`).

    Returns
    -------
    (target.size - p - 1, m) float
    """
    if periodic:  # the knots over one period decide; the rest follows from them
        a, b = target[p], target[target.size - p - 1]
        target = target[(target > a + tol) & (target < b - tol)]
    values, counts = np.unique(target, return_counts=True)
    for u, c in zip(values, counts, strict=True):
        missing = int(c) - int(np.count_nonzero(np.abs(knots - u) <= tol))
        if missing > 0 and periodic:
            knots, rows = bs.insert_periodic_array(knots, p, rows, float(u), missing, tol)
        elif missing > 0:
            knots, rows = bs.insert_knot_array(knots, p, rows, float(u), missing)
    return rows


def periodic_knots(period_knots: FloatArray, p: int) -> FloatArray:
    """Unwrapped knot vector of a periodic spline from its knots over one period.

    Parameters
    ----------
    period_knots : (m+1,) float
        Knots from the domain start a to its end b = a + T, both included; m >= p.

    Returns
    -------
    (m + 2p + 1,) float
        ``p`` knots continued periodically on each side.
    """
    m, T = period_knots.size - 1, period_knots[-1] - period_knots[0]
    return np.concatenate(
        [period_knots[m - p : m] - T, period_knots, period_knots[1 : p + 1] + T]
    )


def remove_periodic_array(
    knots: FloatArray, p: int, rows: FloatArray, u: float, tol: float
) -> tuple[FloatArray, FloatArray] | None:
    """Remove one copy of the interior knot ``u`` (and its images) from a periodic spline.

    Periodic insertion is linear in the rows, ``P = A Q`` with A (m, m-1) found by inserting ``u``
    into the identity; the new distinct rows solve it in the least-squares sense (global, O(m³):
    meant for the closed curves CAD writes, with tens of control points).

    Returns
    -------
    (knots (n+p+1,), rows (n, m)) or None when ``u`` is not a knot strictly inside the domain (the
    seam stays: the domain starts there) or fewer than p distinct rows would be left.
    """
    n1 = rows.shape[0]
    m = n1 - p
    a, b = knots[p], knots[n1]
    period = knots[p : n1 + 1]
    hit = np.flatnonzero(np.abs(period - u) <= tol)
    if hit.size == 0 or not (a + tol < u < b - tol) or m - 1 < p:
        return None
    new_k = periodic_knots(np.delete(period, hit[-1]), p)
    m2 = m - 1
    eye = np.eye(m2)
    ident = np.vstack([eye, eye[:p]])  # the periodic rows of the identity
    _, A = bs.insert_periodic_array(new_k, p, ident, float(period[hit[-1]]), 1, tol)
    Q = np.linalg.lstsq(A[:m], rows[:m], rcond=None)[0]
    return new_k, np.vstack([Q, Q[:p]])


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
                mix = a_ * new_r[lo : hi + 1] + (1 - a_) * new_r[lo - 1 : hi]
                back[lo - w0 : hi + 1 - w0] = mix
                err = bound(cur_r[w0:w1], back)
                touched = (breaks[:-1] < cur_k[hi + p + 1]) & (breaks[1:] > cur_k[lo])
                if not spent[touched].max(initial=0.0) + err <= tol:
                    break
                spent[touched] += err
                cur_k, cur_r = new_k, new_r
                changed = True
    return cur_k, cur_r


def simplify_periodic_array(
    knots: FloatArray, p: int, rows: FloatArray, tol: float, knot_tol: float, bound: Bound
) -> tuple[FloatArray, FloatArray]:
    """:func:`simplify_array` for an unwrapped periodic spline.

    Every try is bounded exactly against the original (the candidate refined back with all its
    periodic images), so the work per try is global; periodic CAD curves are small.
    """
    cur_k, cur_r = knots, rows
    changed = True
    while changed:
        changed = False
        for u in bs.distinct_knots(cur_k, p, cur_r.shape[0] - 1, knot_tol)[0]:
            while (cand := remove_periodic_array(cur_k, p, cur_r, float(u), knot_tol)) is not None:
                back = refine_to_array(cand[0], p, cand[1], knots, knot_tol, periodic=True)
                if back.shape != rows.shape or not bound(rows, back) <= tol:
                    break
                cur_k, cur_r = cand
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
