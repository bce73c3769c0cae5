"""Any B-spline/NURBS curve -> a chain of cubic Bézier segments, exactly or within a tolerance.

Polynomial curves of degree <= 3 are converted exactly: degree elevation, knot insertion and Bézier
decomposition are linear in the control points, so they are applied to the identity matrix and give
one constant matrix ``rows`` with ``Bézier points = rows @ control_points``. Rational curves and
degree > 3 are approximated by cubic Hermite interpolation of positions and parameter derivatives
at breakpoints; spans whose geometric error exceeds the tolerance are bisected (only those).
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from icada.errors import ConversionError
from icada.geometry import basis as bs
from icada.geometry.curve import BSplineCurve

__all__ = ["CubicSegments", "approximate_segments", "exact_segments", "segments"]

FloatArray = NDArray[np.float64]

#: Sample points per cubic element for the error measurement (interior, both ends excluded).
N_ERROR_SAMPLES = 24
#: Bisection levels before a tolerance counts as unreachable.
MAX_LEVELS = 30
#: Elements per curve before a tolerance counts as unreachable.
MAX_ELEMENTS = 20000


@dataclass(frozen=True, eq=False)
class CubicSegments:
    """A C⁰ chain of cubic Bézier segments approximating (or equal to) one curve.

    Attributes
    ----------
    breaks : (nseg+1,) float
        Parameter values of the segment ends (curve parameter u).
    bezier : (nseg, 4, d) float
        Bézier control points of each segment (metres).
    multiplicity : (nseg-1,) int
        Knot multiplicity of each interior break in the cubic B-spline (1: C², 2: C¹, 3: C⁰).
    rows : scipy.sparse.csr_matrix (nseg·4, n_cp) or None
        Exact conversions: ``bezier.reshape(-1, d) = rows @ control_points``; None otherwise.
    exact : bool
    error : float
        Maximum distance from the segments to the exact curve (metres; 0 for exact).
    bound : float
        Maximum parametric deviation ``|H(u) - C(u)|`` at the samples, an upper bound of ``error``.
    """

    breaks: FloatArray
    bezier: FloatArray
    multiplicity: NDArray[np.int_]
    rows: sp.csr_matrix | None
    exact: bool
    error: float = 0.0
    bound: float = 0.0

    def __post_init__(self) -> None:
        nseg = self.bezier.shape[0]
        if self.breaks.shape != (nseg + 1,) or self.multiplicity.shape != (max(nseg - 1, 0),):
            raise ConversionError("CubicSegments: inconsistent breaks/bezier/multiplicity shapes")
        if np.any(np.diff(self.breaks) <= 0):
            raise ConversionError("CubicSegments: breaks must increase strictly")

    def length(self) -> float:
        """Arc length of the chain (16-point Gauss–Legendre per segment), metres."""
        xg, wg = np.polynomial.legendre.leggauss(16)
        t = (xg + 1) / 2
        d = np.stack([3 * (1 - t) ** 2, 6 * t * (1 - t), 3 * t**2], axis=1)  # hodograph basis
        hod = np.einsum("mj,kjd->kmd", d, np.diff(self.bezier, axis=1))
        return float(np.sum(np.linalg.norm(hod, axis=-1) * wg) / 2)

    @property
    def n_segments(self) -> int:
        """Number of cubic segments."""
        return int(self.bezier.shape[0])

    def end_tangents(self) -> tuple[FloatArray, FloatArray]:
        """Parameter derivatives dC/du ``(nseg, d)`` at the start and the end of every segment."""
        du = np.diff(self.breaks)[:, None]
        b = self.bezier
        return 3.0 * (b[:, 1] - b[:, 0]) / du, 3.0 * (b[:, 3] - b[:, 2]) / du


# ------------------------------------------------------------------------------------ exact path
def local_extraction(
    knots: FloatArray, p: int, tol: float
) -> tuple[FloatArray, NDArray[np.intp], FloatArray]:
    """Bézier extraction of a clamped B-spline, span by span, from blossoms (vectorised over spans).

    The k-th Bézier point of span ``[t_s, t_{s+1})`` is the blossom ``b(t_s^(p−k), t_{s+1}^k)`` of
    the local control points ``P_{s−p..s}``: de Boor's triangle with the argument of level r taken
    from that list. Applied to the local identity it gives the extraction operator without
    touching the other control points (linear cost in the number of spans).

    Returns
    -------
    rows : (nseg, p+1, p+1) float
        ``bezier[e] = rows[e] @ P[first[e] : first[e] + p + 1]``.
    first : (nseg,) int
    breaks : (nseg+1,) float
    """
    n = knots.size - p - 2
    s = np.flatnonzero(np.diff(knots) > tol)
    s = s[(s >= p) & (s <= n)]
    breaks = np.append(knots[s], knots[s[-1] + 1])
    nseg = s.size
    rows = np.empty((nseg, p + 1, p + 1))
    for k in range(p + 1):
        args = [knots[s]] * (p - k) + [knots[s + 1]] * k
        d = np.broadcast_to(np.eye(p + 1), (nseg, p + 1, p + 1)).copy()  # d[:, i] = P_{s-p+i}
        for r in range(1, p + 1):
            x = args[r - 1][:, None]
            i = s[:, None] - p + np.arange(r, p + 1)[None, :]  # global indices of level r points
            lo, hi = knots[i], knots[i + p + 1 - r]
            alpha = ((x - lo) / (hi - lo))[..., None]
            d[:, r:] = (1 - alpha) * d[:, r - 1 : -1] + alpha * d[:, r:]
        rows[:, k] = d[:, p]
    return rows, s - p, breaks


def extraction_rows(
    knots: FloatArray, p: int, n_cp: int, tol: float, splits: FloatArray | None = None
) -> tuple[sp.csr_matrix, FloatArray, NDArray[np.int_]]:
    """Cubic Bézier rows of one parametric direction: ``bezier.reshape(nseg·4, ...) = rows @ P``.

    Clamps, elevates to degree 3 and inserts ``splits`` (to multiplicity 3) on the identity when
    needed; the extraction itself is span-local (:func:`local_extraction`).

    Returns
    -------
    rows : csr_matrix (nseg·4, n_cp)
    breaks : (nseg+1,) float
    multiplicity : (nseg-1,) int
        Of each interior break in the cubic knot vector.
    """
    a, b = float(knots[p]), float(knots[n_cp])
    wanted = np.unique(np.asarray([] if splits is None else splits, dtype=float))
    wanted = wanted[(wanted > a + tol) & (wanted < b - tol)]
    clamped = np.all(np.abs(knots[: p + 1] - a) <= tol) and np.all(
        np.abs(knots[-p - 1 :] - b) <= tol
    )
    if p == 3 and clamped and wanted.size == 0:
        pre = sp.identity(n_cp, format="csr")
    else:  # rare and small: clamping, elevation, insertion applied to the identity
        knots, dense = bs.clamp_array(knots, p, np.eye(n_cp), tol)
        if p < 3:
            knots, dense = bs.elevate_array(knots, p, dense, 3 - p, tol)
        for u in wanted:
            have = int(np.count_nonzero(np.abs(knots - u) <= tol))
            knots, dense = bs.insert_knot_array(knots, 3, dense, float(u), max(0, 3 - have))
        dense[np.abs(dense) < 1e-15] = 0.0
        pre = sp.csr_matrix(dense)
    _, mult = bs.distinct_knots(knots, 3, knots.size - 5, tol)
    local, first, breaks = local_extraction(knots, 3, tol)
    nseg = breaks.size - 1
    cols = np.broadcast_to(first[:, None, None] + np.arange(4)[None, None, :], local.shape)
    ext = sp.csr_matrix(
        (local.ravel(), (np.repeat(np.arange(nseg * 4), 4), cols.ravel())),
        shape=(nseg * 4, pre.shape[0]),
    )
    return (ext @ pre).tocsr(), breaks, mult.astype(int)


def exact_segments(curve: BSplineCurve, splits: FloatArray | None = None) -> CubicSegments:
    """Exact cubic Bézier chain of a polynomial curve of degree <= 3.

    Parameters
    ----------
    curve : BSplineCurve
        Non-rational, degree 1..3 (lengths already in metres).
    splits : (k,) float, optional
        Extra parameters where the chain must break (T-junctions); inserted to multiplicity 3.
    """
    if curve.rational or curve.degree > 3:
        raise ConversionError(
            f"{curve.label}: exact conversion needs a polynomial curve of degree <= 3"
        )
    rows, breaks, mult = extraction_rows(
        curve.knots, curve.degree, curve.n_control_points, curve._tol, splits
    )
    bez = (rows @ curve.control_points).reshape(breaks.size - 1, 4, -1)
    return CubicSegments(breaks, bez, mult, rows, True)


# ------------------------------------------------------------------------------ rational Bézier
class _RationalBezier:
    """Vectorised evaluation of the (rational) Bézier segments of a curve in its parameter u."""

    def __init__(self, curve: BSplineCurve) -> None:
        spans, hom = curve.bezier_segments()
        self.spans, self.hom, self.p, self.d = spans, hom, curve.degree, curve.dim

    def locate(self, u: FloatArray) -> NDArray[np.intp]:
        """Segment index of each parameter (right-continuous, last segment includes its end)."""
        s = np.searchsorted(self.spans[:, 0], u, side="right") - 1
        return np.clip(s, 0, self.spans.shape[0] - 1)

    def derivatives(self, seg: NDArray[np.intp], u: FloatArray, order: int = 2) -> FloatArray:
        """``d^m C/du^m`` for m = 0..order on the given segments: ``(order+1, k, d)``.

        ``u`` may lie on a segment end; the value is then the one-sided limit from inside ``seg``.
        """
        p = self.p
        ua, ub = self.spans[seg, 0], self.spans[seg, 1]
        du = ub - ua
        t = (u - ua) / du
        A = np.zeros((order + 1, u.size, self.d + 1))
        for m in range(order + 1):
            # m-th derivative of a degree-p Bernstein sum: p!/(p-m)! Σ Δ^m Q_i B_{i,p-m}(t)
            diff = self.hom[seg]
            for _ in range(m):
                diff = diff[:, 1:] - diff[:, :-1]
            q = p - m
            if q < 0:
                continue
            i = np.arange(q + 1)
            bern = (
                np.array([comb(q, k) for k in i])[None, :]
                * t[:, None] ** i
                * (1 - t[:, None]) ** (q - i)
            )
            fac = np.prod(np.arange(q + 1, p + 1, dtype=float))
            A[m] = fac * np.einsum("ki,kid->kd", bern, diff) / du[:, None] ** m
        return bs.quotient_rule(A[..., :-1], A[..., -1:])


# ------------------------------------------------------------------------------ approximation
def _hermite(
    ev: _RationalBezier, seg: NDArray[np.intp], ua: FloatArray, ub: FloatArray
) -> FloatArray:
    """Cubic Hermite Bézier points ``(k, 4, d)`` of the exact curve on ``[ua, ub]`` in ``seg``."""
    da = ev.derivatives(seg, ua, 1)
    db = ev.derivatives(seg, ub, 1)
    h = (ub - ua)[:, None] / 3.0
    return np.stack([da[0], da[0] + h * da[1], db[0] - h * db[1], db[0]], axis=1)


def _bezier_eval(bez: FloatArray, t: FloatArray) -> FloatArray:
    """Cubic Bézier points at local ``t (m,)`` for every segment: ``(k, m, d)``."""
    basis = np.stack([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3], axis=1)
    return np.einsum("mj,kjd->kmd", basis, bez)


def _distance(ev: _RationalBezier, seg, ua, ub, bez) -> tuple[FloatArray, FloatArray]:
    """Per element: (max closest-point distance, max parametric deviation) at dense samples.

    The closest point is found by Newton on ``C'(u)·(C(u) − x) = 0`` started at the sample's own
    parameter and clamped to the original segment (clamping can only overestimate the distance).
    """
    t = (np.arange(N_ERROR_SAMPLES) + 0.5) / N_ERROR_SAMPLES
    x = _bezier_eval(bez, t)  # (k, m, d)
    k, m, d = x.shape
    u = (ua[:, None] + (ub - ua)[:, None] * t[None, :]).ravel()
    s = np.repeat(seg, m)
    lo, hi = ev.spans[s, 0], ev.spans[s, 1]
    xf = x.reshape(-1, d)
    bound = np.linalg.norm(ev.derivatives(s, u, 0)[0] - xf, axis=1)
    for _ in range(12):
        c = ev.derivatives(s, u, 2)
        r = c[0] - xf
        f = np.einsum("kd,kd->k", c[1], r)
        df = np.einsum("kd,kd->k", c[2], r) + np.einsum("kd,kd->k", c[1], c[1])
        step = np.where(df > 0, f / np.where(df > 0, df, 1.0), 0.0)
        u = np.clip(u - step, lo, hi)
    dist = np.linalg.norm(ev.derivatives(s, u, 0)[0] - xf, axis=1)
    dist = np.minimum(dist, bound)
    return dist.reshape(k, m).max(axis=1), bound.reshape(k, m).max(axis=1)


def approximate_segments(
    curve: BSplineCurve, tol: float, splits: FloatArray | None = None
) -> CubicSegments:
    """Cubic Hermite approximation within ``tol`` of the exact curve (metres), refined adaptively.

    Starts from the curve's own Bézier spans (plus ``splits``) and bisects only the spans whose
    maximum distance exceeds ``tol``. Breaks where the exact curve is C¹ become C¹ (multiplicity 2);
    the original C⁰ breaks keep multiplicity 3.

    Raises
    ------
    ConversionError
        If ``tol`` is not positive or is not reached after :data:`MAX_LEVELS` bisections.
    """
    if not (np.isfinite(tol) and tol > 0):
        raise ConversionError(
            f"{curve.label}: tolerance must be a positive length in metres, got {tol!r}"
        )
    size = float(np.ptp(curve.control_points, axis=0).max())
    if tol < 1e-13 * size:
        raise ConversionError(
            f"{curve.label}: tolerance {tol:g} m is below the rounding floor "
            f"(1e-13 × the curve size {size:.3g} m)"
        )
    ev = _RationalBezier(curve)
    edges = [ev.spans[:, 0], ev.spans[:, 1]]
    seg = np.arange(ev.spans.shape[0])
    ua, ub = edges[0].copy(), edges[1].copy()
    if splits is not None and len(splits):
        ua, ub, seg = _split(ua, ub, seg, np.asarray(splits, dtype=float))
    done_a, done_b, done_s, done_bez = [], [], [], []
    err_all, bnd_all = [], []
    for _level in range(MAX_LEVELS + 1):
        bez = _hermite(ev, seg, ua, ub)
        err, bnd = _distance(ev, seg, ua, ub, bez)
        ok = err <= tol
        for store, v in zip(
            (done_a, done_b, done_s, done_bez, err_all, bnd_all),
            (ua, ub, seg, bez, err, bnd),
            strict=True,
        ):
            store.append(v[ok])
        if ok.all():
            break
        if sum(v.size for v in done_a) + 2 * int(np.count_nonzero(~ok)) > MAX_ELEMENTS:
            raise ConversionError(
                f"{curve.label}: tolerance {tol:g} m not reached with {MAX_ELEMENTS} elements "
                f"(remaining error {float(err.max()):.3g} m)"
            )
        mid = 0.5 * (ua[~ok] + ub[~ok])
        ua, ub, seg = (
            np.concatenate([ua[~ok], mid]),
            np.concatenate([mid, ub[~ok]]),
            np.concatenate([seg[~ok], seg[~ok]]),
        )
    else:
        raise ConversionError(
            f"{curve.label}: tolerance {tol:g} m not reached after {MAX_LEVELS} bisections "
            f"(remaining error {float(err.max()):.3g} m)"
        )
    ua, ub = np.concatenate(done_a), np.concatenate(done_b)
    order = np.argsort(ua)
    bez = np.concatenate(done_bez)[order]
    breaks = np.append(ua[order], ub[order][-1])
    mult = np.full(breaks.size - 2, 2)
    t_out = 3 * (bez[:-1, 3] - bez[:-1, 2]) / np.diff(breaks)[:-1, None]
    t_in = 3 * (bez[1:, 1] - bez[1:, 0]) / np.diff(breaks)[1:, None]
    scale = np.maximum(np.linalg.norm(t_out, axis=1), np.linalg.norm(t_in, axis=1))
    mult[np.linalg.norm(t_out - t_in, axis=1) > 1e-9 * scale] = 3
    return CubicSegments(
        breaks,
        bez,
        mult,
        None,
        False,
        float(np.concatenate(err_all).max()),
        float(np.concatenate(bnd_all).max()),
    )


def _split(ua, ub, seg, splits):
    """Cut the spans ``[ua, ub]`` at the parameters ``splits`` (T-junction projections)."""
    cuts = np.sort(np.concatenate([ua, splits[(splits > ua.min()) & (splits < ub.max())]]))
    cuts = np.unique(cuts)
    a, b = cuts, np.append(cuts[1:], ub.max())
    keep = b - a > 1e-12 * (ub.max() - ua.min())
    a, b = a[keep], b[keep]
    s = seg[np.clip(np.searchsorted(ua, a, side="right") - 1, 0, seg.size - 1)]
    return a, b, s


def segments(
    curve: BSplineCurve, tol: float | None, splits: FloatArray | None = None
) -> CubicSegments:
    """Exact chain when possible (polynomial, degree <= 3), else the Hermite approximation.

    ``tol`` (metres) is required for rational or degree > 3 curves.
    """
    if not curve.rational and curve.degree <= 3:
        return exact_segments(curve, splits)
    if tol is None:
        kind = "rational (NURBS)" if curve.rational else f"degree {curve.degree}"
        raise ConversionError(
            f"{curve.label}: a {kind} curve has no exact cubic ANCF mesh; "
            "give a tolerance (--tol METRES)"
        )
    return approximate_segments(curve, tol, splits)
