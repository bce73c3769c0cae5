"""B-spline and NURBS curves of any degree, clamped, unclamped or periodic (stored unwrapped).

Rational curves are handled in homogeneous coordinates ``[w·P, w]``: the (d+1)-dimensional
polynomial curve is evaluated and divided, derivatives follow the quotient-rule recursion
(Piegl & Tiller A4.2). Geometry is in the CAD file's own length unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from icada.errors import GeometryError
from icada.geometry import basis as bs
from icada.geometry import bernstein as bz
from icada.geometry import knots as kt
from icada.tolerances import EXACT_TOL, KNOT_TOL, POINT_TOL

__all__ = ["BSplineCurve", "validate_knots", "readonly", "affine", "check_order", "removal_tol"]

FloatArray = NDArray[np.float64]


def readonly(a: ArrayLike) -> FloatArray:
    """A read-only float64 copy of ``a``."""
    out = np.array(a, dtype=np.float64, copy=True)
    out.setflags(write=False)
    return out


def affine(
    label: str,
    points: FloatArray,
    matrix: ArrayLike | None,
    translation: ArrayLike | None,
    scale: float | None,
) -> FloatArray:
    """``scale * (matrix @ x) + translation`` for every point ``x`` of ``points (..., d)``."""
    d = points.shape[-1]
    P = np.array(points, dtype=float)
    if matrix is not None:
        M = np.asarray(matrix, dtype=float)
        if M.shape != (d, d):
            raise GeometryError(f"{label}: transform matrix must be ({d}, {d}), got {M.shape}")
        P = P @ M.T
    if scale is not None:
        P = P * float(scale)
    if translation is not None:
        T = np.asarray(translation, dtype=float)
        if T.shape != (d,):
            raise GeometryError(f"{label}: translation must have shape ({d},), got {T.shape}")
        P = P + T
    return P


def check_order(label: str, order: int) -> None:
    """Raise GeometryError unless ``order`` is an integer >= 0."""
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise GeometryError(f"{label}: derivative order must be an integer >= 0, got {order!r}")


def removal_tol(label: str, tol: float | None, points: FloatArray) -> float:
    """Knot-removal tolerance: ``tol`` checked, or ``EXACT_TOL`` times the size of ``points``.

    Parameters
    ----------
    points : (..., d) float
        Control points; the default scales with the larger of their bounding-box diagonal and
        their largest coordinate (rounding grows with the coordinates), in [length].
    """
    if tol is None:  # "exact": a removal may change the geometry by rounding only
        P = points.reshape(-1, points.shape[-1])
        size = max(float(np.linalg.norm(np.ptp(P, axis=0))), float(np.abs(P).max()))
        return EXACT_TOL * size
    if not tol >= 0:
        raise GeometryError(f"{label}: removal tolerance must be >= 0, got {tol!r}")
    return float(tol)


def validate_knots(label: str, knots: FloatArray, p: int, n_cp: int, what: str = "knots") -> None:
    """Check degree, knot vector and control-point count of one parametric direction.

    Raises
    ------
    GeometryError
        One line starting with ``label``.
    """
    if isinstance(p, bool) or not isinstance(p, (int, np.integer)) or p < 1:
        raise GeometryError(f"{label}: degree must be an integer >= 1, got {p!r}")
    # Method calls and slices, not np.all/np.diff: this runs once per curve read (10⁵ in a
    # large STEP file, issue 15), where the wrappers' overhead was most of its cost.
    if knots.ndim != 1 or not np.isfinite(knots).all():
        raise GeometryError(f"{label}: {what} must be a 1-D array of finite numbers")
    if (knots[1:] < knots[:-1]).any():
        raise GeometryError(f"{label}: {what} must be non-decreasing")
    if n_cp < p + 1:
        raise GeometryError(
            f"{label}: degree {p} needs at least {p + 1} control points, got {n_cp}"
        )
    if knots.size != n_cp + p + 1:
        raise GeometryError(
            f"{label}: {what} has {knots.size} entries, expected {n_cp + p + 1} "
            f"(control points {n_cp} + degree {p} + 1)"
        )
    a, b = knots[p], knots[n_cp]
    if not b > a:
        raise GeometryError(f"{label}: empty parameter domain [{a}, {b}]")
    tol = KNOT_TOL * (b - a)
    inside = knots[p + 1 : n_cp]
    if inside.size:
        jump = np.ones(knots.size + 1, dtype=bool)
        jump[1:-1] = (knots[1:] - knots[:-1]) > tol
        breaks = np.flatnonzero(jump)
        mult = breaks[1:] - breaks[:-1]
        starts = knots[breaks[:-1]]
        interior = (starts > a + tol) & (starts < b - tol)
        if (mult[interior] > p).any():
            u = starts[interior][np.argmax(mult[interior])]
            raise GeometryError(
                f"{label}: interior knot {u:g} has multiplicity {mult[interior].max()} > degree {p}"
            )
        if (mult > p + 1).any():
            raise GeometryError(f"{label}: an end knot has multiplicity > degree + 1 = {p + 1}")


@dataclass(frozen=True, eq=False)
class BSplineCurve:
    """A (rational) B-spline curve in 2D or 3D.

    Parameters
    ----------
    degree : int
        Polynomial degree p >= 1.
    knots : (n+p+2,) array_like
        Non-decreasing knot vector; the domain is ``(knots[p], knots[n+1])``.
    control_points : (n+1, d) array_like
        Cartesian control points, d in {2, 3}.
    weights : (n+1,) array_like or None
        Positive weights (NURBS) or None (polynomial).
    periodic : bool
        The curve is stored unwrapped: the last p control points and weights repeat the first p and
        the knot vector continues periodically.
    name : str
        Entity name used in error messages.
    """

    degree: int
    knots: Any
    control_points: Any
    weights: Any = None
    periodic: bool = False
    name: str = ""

    def __post_init__(self) -> None:
        label = self.label
        set_ = object.__setattr__
        try:
            knots = readonly(self.knots)
            cps = readonly(self.control_points)
        except (TypeError, ValueError) as exc:
            raise GeometryError(
                f"{label}: knots/control points are not numeric arrays ({exc})"
            ) from None
        if cps.ndim != 2 or cps.shape[1] not in (2, 3):
            raise GeometryError(
                f"{label}: control points must have shape (n+1, 2|3), got {cps.shape}"
            )
        if not np.isfinite(cps).all():
            raise GeometryError(f"{label}: control points must be finite")
        validate_knots(label, knots, self.degree, cps.shape[0])
        set_(self, "degree", int(self.degree))
        set_(self, "knots", knots)
        set_(self, "control_points", cps)
        if self.weights is not None:
            w = readonly(self.weights)
            if w.shape != (cps.shape[0],):
                raise GeometryError(
                    f"{label}: weights must have shape ({cps.shape[0]},), got {w.shape}"
                )
            if not np.isfinite(w).all() or (w <= 0).any():
                raise GeometryError(f"{label}: weights must be finite and > 0")
            set_(self, "weights", w)
        set_(self, "periodic", bool(self.periodic))
        if self.periodic:
            self._check_periodic()
        hom = np.hstack([cps * self._w[:, None], self._w[:, None]])
        set_(self, "_hom", readonly(hom))

    def _check_periodic(self) -> None:
        p, cps, knots = self.degree, self.control_points, self.knots
        m = cps.shape[0] - p  # distinct control points
        scale = float(np.linalg.norm(np.ptp(cps, axis=0)))  # bounding-box diagonal
        if not np.allclose(cps[:p], cps[m:], rtol=0.0, atol=POINT_TOL * scale):
            raise GeometryError(
                f"{self.label}: periodic curve: last {p} control points must repeat the first {p}"
            )
        if not np.allclose(self._w[:p], self._w[m:], rtol=1e-12, atol=0.0):
            raise GeometryError(
                f"{self.label}: periodic curve: last {p} weights must repeat the first {p}"
            )
        a, b = self.domain
        if not np.allclose(knots[m:] - knots[:-m], b - a, rtol=0.0, atol=KNOT_TOL * (b - a)):
            raise GeometryError(f"{self.label}: periodic curve: knot spacing is not periodic")

    # ------------------------------------------------------------------ properties
    @property
    def label(self) -> str:
        """Name used in messages (``name`` or ``"curve"``)."""
        return self.name or "curve"

    @property
    def _w(self) -> FloatArray:
        w = self.weights
        return np.ones(self.control_points.shape[0]) if w is None else w

    @property
    def homogeneous(self) -> FloatArray:
        """(n+1, d+1) homogeneous control points ``[w·P, w]``."""
        return self._hom  # type: ignore[attr-defined, no-any-return]

    @property
    def dim(self) -> int:
        """Spatial dimension d."""
        return int(self.control_points.shape[1])

    @property
    def rational(self) -> bool:
        """True when weights are given."""
        return self.weights is not None

    @property
    def n_control_points(self) -> int:
        """Number of stored control points n+1 (periodic repeats included)."""
        return int(self.control_points.shape[0])

    @property
    def domain(self) -> tuple[float, float]:
        """Parameter domain ``(knots[p], knots[n+1])``."""
        return float(self.knots[self.degree]), float(self.knots[self.n_control_points])

    @property
    def knot_tol(self) -> float:
        """Absolute knot tolerance: ``KNOT_TOL`` times the domain length."""
        a, b = self.domain
        return KNOT_TOL * (b - a)

    @property
    def _tol(self) -> float:
        return self.knot_tol

    # ------------------------------------------------------------------ evaluation
    def _params(self, u: ArrayLike) -> tuple[FloatArray, bool, tuple[int, ...]]:
        arr = np.asarray(u, dtype=np.float64)
        a, b = self.domain
        flat = arr.ravel()
        tol = self._tol
        if flat.size == 0:
            return flat, arr.ndim == 0, arr.shape
        lo, hi = flat.min(), flat.max()
        if self.periodic and not (lo >= a - tol and hi <= b + tol):
            flat = bs.wrap(flat, a, b, tol)
            lo, hi = flat.min(), flat.max()
        # Written so that NaN (all comparisons False) is rejected too.
        if not (lo >= a - tol and hi <= b + tol):
            bad = flat[~((flat >= a - tol) & (flat <= b + tol))][0]
            raise GeometryError(
                f"{self.label}: parameter {float(bad):g} outside the domain [{a:g}, {b:g}]"
            )
        if lo < a or hi > b:
            flat = np.clip(flat, a, b)
        return flat, arr.ndim == 0, arr.shape

    def _spans(self, u: FloatArray) -> NDArray[np.intp]:
        return bs.find_spans(self.knots, self.degree, self.n_control_points - 1, u)

    def evaluate(self, u: ArrayLike) -> FloatArray:
        """Points on the curve.

        Parameters
        ----------
        u : float or (k,) array_like
            Parameters in the domain; a periodic curve takes any finite u (wrapped onto the domain).

        Returns
        -------
        (k, d) float, or (d,) for scalar u
        """
        flat, scalar, _ = self._params(u)
        pts = self.homogeneous if self.rational else self.control_points
        out = bs.evaluate_points(self.knots, self.degree, pts, flat)
        if self.rational:
            out = out[:, :-1] / out[:, -1:]
        return out[0] if scalar else out

    def derivatives(self, u: ArrayLike, order: int = 1) -> FloatArray:
        """Curve point and derivatives ``d^m C / du^m`` for m = 0..order.

        Returns
        -------
        (order+1, k, d) float, or (order+1, d) for scalar u
            Units [length]/[u]^m; of the rational curve when weighted.
        """
        flat, scalar, _ = self._params(u)
        check_order(self.label, order)
        pts = self.homogeneous if self.rational else self.control_points
        A = np.empty((order + 1, flat.size, pts.shape[1]))
        # Blocks keep the (p+1)^2 work arrays of A2.3 in cache.
        for start in range(0, flat.size, bs.CHUNK):
            A[:, start : start + bs.CHUNK] = self._block_derivatives(
                pts, flat[start : start + bs.CHUNK], order
            )
        if self.rational:
            A = bs.quotient_rule(A[..., :-1], A[..., -1:])
        return A[:, 0] if scalar else A

    def _block_derivatives(self, pts: FloatArray, u: FloatArray, order: int) -> FloatArray:
        p = self.degree
        spans = self._spans(u)
        D = bs.basis_derivatives(self.knots, p, spans, u, order)
        out = np.zeros((order + 1, u.size, pts.shape[1]))
        for j in range(p + 1):  # gather-multiply per local function, as in evaluation
            out += D[:, j, :, None] * pts[spans - p + j][None]
        return out

    def basis_matrix(self, u: ArrayLike, order: int = 0) -> sp.csr_matrix:
        """Sparse matrix B with ``B @ control_points`` = the order-th derivative at ``u``.

        For NURBS these are the rational basis functions (and their derivatives).

        Returns
        -------
        scipy.sparse.csr_matrix (k, n+1)
        """
        flat, _, _ = self._params(u)
        check_order(self.label, order)
        p = self.degree
        spans = self._spans(flat)
        D = bs.basis_derivatives(self.knots, p, spans, flat, order)
        idx = spans[None, :] + np.arange(-p, 1)[:, None]
        if self.rational:
            D = bs.rational_basis_derivatives(D, self.weights[idx])
        rows = np.broadcast_to(np.arange(flat.size), idx.shape)
        return sp.csr_matrix(
            (D[order].ravel(), (rows.ravel(), idx.ravel())),
            shape=(flat.size, self.n_control_points),
        )

    # ------------------------------------------------------------------ knots
    def breakpoints(self) -> tuple[FloatArray, NDArray[np.int_]]:
        """Interior distinct knots (strictly inside the domain) and their multiplicities.

        Knots closer than ``KNOT_TOL`` times the domain length are merged. The continuity at a
        breakpoint of multiplicity m is C^(p-m).
        """
        u, m = bs.distinct_knots(self.knots, self.degree, self.n_control_points - 1, self._tol)
        return u, m.astype(int)

    def _from_homogeneous(
        self, knots: FloatArray, hom: FloatArray, periodic: bool = False, degree: int | None = None
    ) -> BSplineCurve:
        w = hom[:, -1]
        cps = hom[:, :-1] / w[:, None]
        return BSplineCurve(
            self.degree if degree is None else degree,
            knots,
            cps,
            w if self.rational else None,
            periodic,
            self.name,
        )

    def insert_knot(self, u: float, times: int = 1) -> BSplineCurve:
        """Equal curve with ``u`` inserted ``times`` times (Boehm).

        A periodic curve stays periodic: ``u`` is inserted together with its periodic images, so the
        number of stored control points still rises by ``times``.
        """
        a, b = self.domain
        u = float(u)
        if not (a <= u <= b):
            raise GeometryError(
                f"{self.label}: cannot insert knot {u:g} outside the domain [{a:g}, {b:g}]"
            )
        if times < 0:
            raise GeometryError(f"{self.label}: insertion count must be >= 0, got {times}")
        m = int(np.count_nonzero(np.abs(self.knots - u) <= self._tol))
        # The seam of a periodic curve is an interior knot of the closed curve.
        limit = self.degree + 1 if u in (a, b) and not self.periodic else self.degree
        if m + times > limit:
            raise GeometryError(
                f"{self.label}: knot {u:g} would reach multiplicity {m + times} > {limit}"
            )
        if self.periodic:
            knots, hom = bs.insert_periodic_array(
                self.knots, self.degree, self.homogeneous, u, times, self._tol
            )
            return self._from_homogeneous(knots, hom, periodic=True)
        knots, hom = bs.insert_knot_array(self.knots, self.degree, self.homogeneous, u, times)
        return self._from_homogeneous(knots, hom)

    def refine(self, knots: ArrayLike) -> BSplineCurve:
        """Equal curve with each value of ``knots`` inserted once (repeat it to insert twice)."""
        out = self
        for u in np.sort(np.asarray(knots, dtype=float).ravel()):
            out = out.insert_knot(float(u))
        return out

    def clamped(self) -> BSplineCurve:
        """Equal curve with end knots of multiplicity p+1 (periodic/unclamped -> clamped)."""
        knots, hom = bs.clamp_array(self.knots, self.degree, self.homogeneous, self._tol)
        return self._from_homogeneous(knots, hom)

    def bezier_segments(self) -> tuple[FloatArray, FloatArray]:
        """Bézier form of every knot span.

        Returns
        -------
        spans : (nseg, 2) float
            Parameter interval of each segment.
        points : (nseg, p+1, d+1) float
            Homogeneous Bézier control points ``[w·P, w]`` of each segment.
        """
        breaks, _, hom = bs.bezier_decompose_array(
            self.knots, self.degree, self.homogeneous, self._tol
        )
        return self._segments(breaks, hom)

    def _segments(self, breaks: FloatArray, rows: FloatArray) -> tuple[FloatArray, FloatArray]:
        p = self.degree
        nseg = breaks.size - 1
        idx = np.arange(nseg)[:, None] * p + np.arange(p + 1)[None, :]
        return np.column_stack([breaks[:-1], breaks[1:]]), rows[idx]

    def bezier_extraction(self) -> FloatArray:
        """Bézier extraction operators (Borden et al. 2011).

        Returns
        -------
        (nseg, p+1, p+1) float
            ``C[e]`` with rows = the p+1 B-spline functions non-zero on span e (global
            control points ``s-p .. s`` for span index s), columns = Bernstein polynomials;
            the homogeneous Bézier points of span e are ``C[e].T @ homogeneous[s-p : s+1]``.
        """
        p, n1 = self.degree, self.n_control_points
        breaks, _, R = bs.bezier_decompose_array(self.knots, p, np.eye(n1), self._tol)
        spans_uv, blocks = self._segments(breaks, R)
        s = self._spans(spans_uv.mean(axis=1))
        cols = s[:, None] + np.arange(-p, 1)[None, :]
        local = np.take_along_axis(blocks, cols[:, None, :], axis=2)  # (nseg, p+1 bez, p+1 local)
        return np.transpose(local, (0, 2, 1)).copy()

    def elevate_degree(self, times: int = 1) -> BSplineCurve:
        """Equal curve of degree p+times; every multiplicity rises by ``times``.

        Unclamped and periodic curves are clamped first. The control points are the unique solution
        of collocation in the elevated space (which contains the curve), so the result is exact up
        to rounding.
        """
        if times < 0:
            raise GeometryError(f"{self.label}: elevation count must be >= 0, got {times}")
        if times == 0:
            return self
        knots, hom = bs.elevate_array(self.knots, self.degree, self.homogeneous, times, self._tol)
        return self._from_homogeneous(knots, hom, degree=self.degree + times)

    # ------------------------------------------------------------------ metric
    def length(self, a: float | None = None, b: float | None = None) -> float:
        """Arc length between parameters a and b (default: the whole domain), in [length].

        Gauss–Legendre per knot span, the spans halved until two results agree to 1e-13 relative.
        """
        lo, hi = self.domain
        a = lo if a is None else float(a)
        b = hi if b is None else float(b)
        self._params(np.array([a, b]))
        if b < a:
            return -self.length(b, a)
        if b == a:
            return 0.0
        u_in, _ = self.breakpoints()
        edges = np.unique(np.concatenate([[a], u_in[(u_in > a) & (u_in < b)], [b]]))
        from solver.quadrature import gauss_legendre  # cached: leggauss was 1 ms per call

        x, w = gauss_legendre(2 * self.degree + 8)  # on [0, 1]
        prev = np.inf
        for level in range(14):
            t = np.linspace(0.0, 1.0, 2**level + 1)
            cuts = (edges[:-1, None] + np.diff(edges)[:, None] * t[None, :]).ravel()
            cuts = np.unique(cuts)
            span = np.diff(cuts)[:, None]
            uq = (cuts[:-1, None] + span * x[None, :]).ravel()
            speed = np.linalg.norm(self.derivatives(uq, 1)[1], axis=1).reshape(span.shape[0], -1)
            total = float(np.sum(speed * w[None, :] * span))
            if abs(total - prev) <= 1e-13 * total:
                return total
            prev = total
        return total

    def closest_point(self, x: ArrayLike) -> tuple[float, FloatArray, float]:
        """Nearest point of the curve to ``x (d,)``: ``(u, point (d,), distance)``.

        Dense sampling of every knot span gives the start, Newton on ``C'(u)·(C(u)-x) = 0``
        (clamped to the domain) refines it.
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.dim,) or not np.all(np.isfinite(x)):
            raise GeometryError(
                f"{self.label}: closest_point needs a finite point of shape ({self.dim},)"
            )
        a, b = self.domain
        edges = np.unique(np.concatenate([[a], self.breakpoints()[0], [b]]))
        t = np.linspace(0.0, 1.0, 8 * (self.degree + 1) + 1)
        samples = np.unique((edges[:-1, None] + np.diff(edges)[:, None] * t).ravel())
        d2 = np.sum((self.evaluate(samples) - x) ** 2, axis=1)
        u = float(samples[np.argmin(d2)])
        for _ in range(50):
            c = self.derivatives(u, 2)
            r = c[0] - x
            f = c[1] @ r
            df = c[2] @ r + c[1] @ c[1]
            if df <= 0:
                break
            u_new = u - f / df
            # A periodic curve has no ends: step across the seam instead of stopping at it.
            u_new = a + (u_new - a) % (b - a) if self.periodic else min(max(u_new, a), b)
            if abs(u_new - u) <= 1e-15 * (b - a):
                u = u_new
                break
            u = u_new
        point = self.evaluate(u)
        return u, point, float(np.linalg.norm(point - x))

    def transformed(
        self,
        matrix: ArrayLike | None = None,
        translation: ArrayLike | None = None,
        scale: float | None = None,
    ) -> BSplineCurve:
        """New curve with control points ``scale * (matrix @ P) + translation`` (weights unchanged).

        Parameters
        ----------
        matrix : (d, d) array_like, optional
        translation : (d,) array_like, optional
        scale : float, optional
        """
        P = affine(self.label, self.control_points, matrix, translation, scale)
        return BSplineCurve(self.degree, self.knots, P, self.weights, self.periodic, self.name)

    def is_closed(self, tol: float | None = None) -> bool:
        """True when the end points coincide within ``tol`` (absolute length).

        The default is ``POINT_TOL`` times the control-polygon bounding-box diagonal.
        """
        if tol is None:
            tol = POINT_TOL * float(np.linalg.norm(np.ptp(self.control_points, axis=0)))
        ends = self.evaluate(np.array(self.domain))
        return bool(np.linalg.norm(ends[1] - ends[0]) <= tol)

    # ------------------------------------------------------------------ tools
    def _bound(self, original: FloatArray, candidate: FloatArray) -> float:
        return kt.deviation_bound(original, candidate, self.rational)

    def remove_knot(self, u: float, times: int = 1, tol: float | None = None) -> BSplineCurve:
        """Curve with ``times`` copies of the interior knot ``u`` removed, within ``tol``.

        The new control points solve the inverse of knot insertion in the least-squares sense
        (homogeneous coordinates for NURBS); the error is bounded over the whole curve by comparing
        control points on the original knot vector (:func:`icada.geometry.knots.deviation_bound`).

        Parameters
        ----------
        u : float
            An interior knot.
        times : int
            Copies to remove (at most its multiplicity).
        tol : float, optional
            Largest allowed distance between the curves, in [length]; default ``EXACT_TOL`` times
            the control polygon's size (:func:`removal_tol`: only where the knot is not needed).

        Raises
        ------
        GeometryError
            ``u`` is not a knot of that multiplicity strictly inside the domain (the seam of a
            periodic curve stays), or the removal would move the curve by more than ``tol`` (the
            curve is then kept as it is).

        Notes
        -----
        A periodic curve stays periodic: ``u`` goes with its periodic images, the new distinct
        control points solve the periodic insertion equations in the least-squares sense.
        """
        tol = removal_tol(self.label, tol, self.control_points)
        remove = kt.remove_periodic_array if self.periodic else kt.remove_knot_array
        knots, hom = self.knots, self.homogeneous
        for _ in range(times):
            cand = remove(knots, self.degree, hom, float(u), self._tol)
            if cand is None:
                raise GeometryError(
                    f"{self.label}: {u:g} is not an interior knot of multiplicity >= {times}"
                    + (" (or fewer than p spans per period would be left)" if self.periodic else "")
                )
            knots, hom = cand
        back = kt.refine_to_array(knots, self.degree, hom, self.knots, self._tol, self.periodic)
        err = self._bound(self.homogeneous, back)
        if not err <= tol:
            raise GeometryError(
                f"{self.label}: knot {u:g} cannot be removed {times} time(s) within {tol:g} "
                f"(the curve would move by up to {err:.3g})"
            )
        return self._from_homogeneous(knots, hom, periodic=self.periodic)

    def simplified(self, tol: float | None = None) -> BSplineCurve:
        """Curve with every interior knot copy removed that the curve does not need within ``tol``.

        Greedy passes over the interior knots (:func:`icada.geometry.knots.simplify_array`); the
        distance to the original curve stays within ``tol`` [length] for all removals together.
        The default ``tol`` removes only knots that are not needed at all (``EXACT_TOL``). A
        periodic curve stays periodic (its seam knot stays).
        """
        simplify = kt.simplify_periodic_array if self.periodic else kt.simplify_array
        tol = removal_tol(self.label, tol, self.control_points)
        knots, hom = simplify(
            self.knots, self.degree, self.homogeneous, tol, self._tol, self._bound
        )
        return self._from_homogeneous(knots, hom, periodic=self.periodic)

    def split(self, u: float) -> tuple[BSplineCurve, BSplineCurve]:
        """The two clamped pieces on ``[a, u]`` and ``[u, b]`` (same parameter, same geometry).

        A periodic curve is split like its clamped twin on the stored domain.
        """
        a, b = self.domain
        u = float(u)
        if not (a + self._tol < u < b - self._tol):
            raise GeometryError(
                f"{self.label}: split parameter {u:g} must lie inside the domain ({a:g}, {b:g})"
            )
        left, right = kt.split_array(self.knots, self.degree, self.homogeneous, u, self._tol)
        return self._from_homogeneous(*left), self._from_homogeneous(*right)

    def reversed(self) -> BSplineCurve:
        """The same curve run backwards on the same domain: ``reversed()(a + b - u) == self(u)``.

        A periodic curve stays periodic.
        """
        knots, hom = kt.reverse_array(self.knots, self.degree, self.homogeneous)
        return self._from_homogeneous(knots, hom, periodic=self.periodic)

    def reparametrized(self, a: float = 0.0, b: float = 1.0) -> BSplineCurve:
        """The same curve on the domain ``[a, b]`` by the affine map of the parameter.

        Derivatives scale by ``(b0 - a0) / (b - a)`` per order; a periodic curve stays periodic.
        """
        a, b = float(a), float(b)
        if not (np.isfinite(a) and np.isfinite(b) and b > a):
            raise GeometryError(f"{self.label}: new domain [{a:g}, {b:g}] must have b > a")
        a0, b0 = self.domain
        knots = a + (self.knots - a0) * ((b - a) / (b0 - a0))
        knots[self.degree], knots[self.n_control_points] = a, b
        knots = np.maximum.accumulate(knots)  # rounding must not unsort coincident knots
        return self._from_homogeneous(knots, self.homogeneous, periodic=self.periodic)

    def hodograph(self) -> BSplineCurve:
        """The derivative curve ``u -> dC/du`` as a B-spline on the same domain, in [length]/[u].

        Polynomial: degree p-1 (Piegl & Tiller Eq. 3.8), periodic stays periodic. Rational: the
        quotient ``(A' w - A w') / w²`` is a NURBS of degree 2p with weights ``w²``, assembled
        from exact Bézier products (clamped, knots of multiplicity 2p at the breakpoints).

        Raises
        ------
        GeometryError
            Degree 1 (a piecewise-constant derivative is no B-spline here) or a derivative that
            jumps at a knot (split the curve there first).
        """
        if self.degree == 1:
            raise GeometryError(
                f"{self.label}: hodograph of a degree-1 curve is piecewise constant; "
                "elevate_degree() first"
            )
        if self.rational:
            return self._rational_hodograph()
        p = self.degree
        knots, Q = kt.hodograph_array(self.knots, p, self.control_points)
        u_in, mult = self.breakpoints()
        scale = max(float(np.abs(Q).max()), 1e-300)
        remove = kt.remove_periodic_array if self.periodic else kt.remove_knot_array
        for u in u_in[mult >= p]:  # degree p-1 allows multiplicity p-1: the copy must go exactly
            cand = remove(knots, p - 1, Q, float(u), self._tol)
            if cand is None:  # a periodic hodograph with too few spans left
                self._jump(float(u))
            back = kt.refine_to_array(cand[0], p - 1, cand[1], knots, self._tol, self.periodic)
            if np.abs(back - Q).max() > POINT_TOL * scale:
                self._jump(float(u))
            knots, Q = cand
        return BSplineCurve(p - 1, knots, Q, None, self.periodic, self.name)

    def _jump(self, u: float) -> None:
        raise GeometryError(
            f"{self.label}: hodograph is discontinuous at the knot {u:g}; split the curve there"
        )

    def _rational_hodograph(self) -> BSplineCurve:
        spans, H = self.bezier_segments()
        pts, w = bz.rational_hodograph(spans, H)
        jump = np.linalg.norm(pts[1:, 0] - pts[:-1, -1], axis=1)
        scale = max(float(np.abs(pts).max()), 1e-300)
        if np.any(jump > POINT_TOL * scale):
            self._jump(float(spans[1 + int(np.argmax(jump)), 0]))
        q = 2 * self.degree
        cps = np.concatenate([pts[:, :-1].reshape(-1, self.dim), pts[-1, -1:]])
        ws = np.concatenate([w[:, :-1].ravel(), w[-1, -1:]])
        knots = np.concatenate(
            [np.full(q + 1, spans[0, 0]), np.repeat(spans[1:, 0], q), np.full(q + 1, spans[-1, 1])]
        )
        return BSplineCurve(q, knots, cps, ws, False, self.name)

    def bounding_box(self) -> FloatArray:
        """The exact axis-aligned box of the curve on its domain.

        Every coordinate is extreme at a segment end or at a root of its derivative numerator
        (``A'`` for polynomial, ``A' w - A w'`` for rational segments), found per Bézier segment.

        Returns
        -------
        (2, d) float
            Row 0 the minimum, row 1 the maximum corner, in [length].
        """
        spans, H = self.bezier_segments()
        num, _ = bz.derivative_numerator(H, self.rational)
        ts = bz.extreme_parameters(num)
        u = np.concatenate([s0 + t * (s1 - s0) for (s0, s1), t in zip(spans, ts, strict=True)])
        pts = self.evaluate(np.clip(u, *self.domain))
        return np.stack([pts.min(axis=0), pts.max(axis=0)])
