"""Tensor-product B-spline and NURBS surfaces, each direction clamped, unclamped or periodic.

Direction 0 is u (first index of the control net), direction 1 is v. Rational surfaces work in
homogeneous coordinates ``[w·P, w]``; derivatives follow Piegl & Tiller A4.4. Per-direction
operations (insertion, elevation, clamping) reuse the 1-D kernels of :mod:`icada.geometry.basis` on
the control net flattened across the other direction.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from icada.errors import GeometryError
from icada.geometry import basis as bs
from icada.geometry import knots as kt
from icada.geometry.curve import (
    BSplineCurve,
    affine,
    check_order,
    readonly,
    removal_tol,
    validate_knots,
)
from icada.tolerances import KNOT_TOL, POINT_TOL

__all__ = ["BSplineSurface"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class BSplineSurface:
    """A (rational) tensor-product B-spline surface in 2D or 3D.

    Parameters
    ----------
    degree : (int, int)
        Degrees (p, q) in u and v.
    knots : ((nu+p+2,), (nv+q+2,)) array_like pair
        Knot vectors; the domain is ``[ku[p], ku[nu+1]] x [kv[q], kv[nv+1]]``.
    control_points : (nu+1, nv+1, d) array_like
        Cartesian control net, d in {2, 3}.
    weights : (nu+1, nv+1) array_like or None
    periodic : (bool, bool)
        Per direction, stored unwrapped as for :class:`BSplineCurve`.
    name : str
    """

    degree: Any
    knots: Any
    control_points: Any
    weights: Any = None
    periodic: Any = (False, False)
    name: str = ""

    def __post_init__(self) -> None:
        label, set_ = self.label, object.__setattr__
        try:
            degree = tuple(self.degree)
            knots = tuple(readonly(k) for k in self.knots)
            cps = readonly(self.control_points)
            periodic = tuple(bool(x) for x in self.periodic)
        except (TypeError, ValueError) as exc:
            raise GeometryError(
                f"{label}: degree/knots/control points/periodic malformed ({exc})"
            ) from None
        if len(degree) != 2 or len(knots) != 2 or len(periodic) != 2:
            raise GeometryError(f"{label}: degree, knots and periodic must each be a pair (u, v)")
        if cps.ndim != 3 or cps.shape[2] not in (2, 3):
            raise GeometryError(
                f"{label}: control points must have shape (nu+1, nv+1, 2|3), got {cps.shape}"
            )
        if not np.all(np.isfinite(cps)):
            raise GeometryError(f"{label}: control points must be finite")
        for k in range(2):
            validate_knots(label, knots[k], degree[k], cps.shape[k], what=f"knots[{k}]")
        set_(self, "degree", (int(degree[0]), int(degree[1])))
        set_(self, "knots", knots)
        set_(self, "control_points", cps)
        set_(self, "periodic", periodic)
        if self.weights is not None:
            w = readonly(self.weights)
            if w.shape != cps.shape[:2]:
                raise GeometryError(
                    f"{label}: weights must have shape {cps.shape[:2]}, got {w.shape}"
                )
            if not np.all(np.isfinite(w)) or np.any(w <= 0):
                raise GeometryError(f"{label}: weights must be finite and > 0")
            set_(self, "weights", w)
        w = np.ones(cps.shape[:2]) if self.weights is None else self.weights
        set_(self, "_hom", readonly(np.concatenate([cps * w[..., None], w[..., None]], axis=2)))
        for k in range(2):
            if periodic[k]:
                self._check_periodic(k)

    def _check_periodic(self, k: int) -> None:
        p, knots = self.degree[k], self.knots[k]
        net = np.moveaxis(self.homogeneous, k, 0)
        m = net.shape[0] - p
        scale = float(np.linalg.norm(np.ptp(self.control_points.reshape(-1, self.dim), axis=0)))
        if not np.allclose(net[:p], net[m:], rtol=1e-12, atol=POINT_TOL * scale):
            raise GeometryError(
                f"{self.label}: periodic in direction {k}: "
                f"last {p} control rows must repeat the first {p}"
            )
        a, b = self.domain[k]
        if not np.allclose(knots[m:] - knots[:-m], b - a, rtol=0.0, atol=KNOT_TOL * (b - a)):
            raise GeometryError(
                f"{self.label}: periodic in direction {k}: knot spacing is not periodic"
            )

    # ------------------------------------------------------------------ properties
    @property
    def label(self) -> str:
        """Name used in messages (``name`` or ``"surface"``)."""
        return self.name or "surface"

    @property
    def homogeneous(self) -> FloatArray:
        """(nu+1, nv+1, d+1) homogeneous control net ``[w·P, w]``."""
        return self._hom  # type: ignore[attr-defined, no-any-return]

    @property
    def dim(self) -> int:
        """Spatial dimension d."""
        return int(self.control_points.shape[2])

    @property
    def rational(self) -> bool:
        """True when weights are given."""
        return self.weights is not None

    @property
    def n_control_points(self) -> tuple[int, int]:
        """Control net size (nu+1, nv+1), periodic repeats included."""
        return int(self.control_points.shape[0]), int(self.control_points.shape[1])

    @property
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """``((u0, u1), (v0, v1))``."""
        return tuple(  # type: ignore[return-value]
            (float(k[p]), float(k[n]))
            for k, p, n in zip(self.knots, self.degree, self.n_control_points, strict=True)
        )

    def _tol(self, k: int) -> float:
        a, b = self.domain[k]
        return KNOT_TOL * (b - a)

    # ------------------------------------------------------------------ evaluation
    def _params(self, k: int, t: ArrayLike) -> FloatArray:
        flat = np.asarray(t, dtype=np.float64).ravel()
        a, b = self.domain[k]
        tol = self._tol(k)
        if self.periodic[k]:
            flat = bs.wrap(flat, a, b, tol)
        ok = np.isfinite(flat) & (flat >= a - tol) & (flat <= b + tol)
        if not ok.all():
            bad = float(flat[~ok][0])
            raise GeometryError(
                f"{self.label}: {'uv'[k]} = {bad:g} outside the domain [{a:g}, {b:g}]"
            )
        return np.clip(flat, a, b)

    def _local(self, k: int, t: FloatArray, order: int) -> tuple[FloatArray, NDArray[np.intp]]:
        p = self.degree[k]
        spans = bs.find_spans(self.knots[k], p, self.n_control_points[k] - 1, t)
        D = bs.basis_derivatives(self.knots[k], p, spans, t, order)
        return D, spans[None, :] + np.arange(-p, 1)[:, None]

    def _hom_derivatives(self, u: ArrayLike, v: ArrayLike, order: int) -> tuple[FloatArray, bool]:
        uu, vv = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
        if uu.shape != vv.shape:
            raise GeometryError(
                f"{self.label}: u and v must have equal shapes, got {uu.shape} and {vv.shape}"
            )
        fu, fv = self._params(0, uu), self._params(1, vv)
        Du, iu = self._local(0, fu, order)
        Dv, iv = self._local(1, fv, order)
        net = self.homogeneous if self.rational else self.control_points
        local = net[iu[:, None, :], iv[None, :, :]]  # (p+1, q+1, k, m)
        A = np.einsum("aik,bjk,ijkm->abkm", Du, Dv, local, optimize=True)
        return A, uu.ndim == 0

    def evaluate(self, u: ArrayLike, v: ArrayLike) -> FloatArray:
        """Surface points at parameter pairs.

        Parameters
        ----------
        u, v : float or array_like of equal shape (k,)
            A periodic direction takes any finite value (wrapped onto its domain).

        Returns
        -------
        (k, d) float, or (d,) for scalars
        """
        return self.derivatives(u, v, 0)[0, 0]

    def derivatives(self, u: ArrayLike, v: ArrayLike, order: int = 1) -> FloatArray:
        """Mixed partial derivatives ``d^(a+b) S / du^a dv^b`` for a, b = 0..order.

        Returns
        -------
        (order+1, order+1, k, d) float, or (order+1, order+1, d) for scalars
            Of the rational surface when weighted (A4.4); units [length]/([u]^a [v]^b).
        """
        check_order(self.label, order)
        A, scalar = self._hom_derivatives(u, v, order)
        if self.rational:
            A = bs.quotient_rule_2d(A[..., :-1], A[..., -1:])
        return A[:, :, 0] if scalar else A

    def normals(self, u: ArrayLike, v: ArrayLike) -> FloatArray:
        """Unit normals ``S_u x S_v / |S_u x S_v|`` (3D surfaces only).

        Returns
        -------
        (k, 3) float, or (3,) for scalars
        """
        if self.dim != 3:
            raise GeometryError(f"{self.label}: normals need a 3D surface, this one is {self.dim}D")
        D = self.derivatives(u, v, 1)
        n = np.cross(D[1, 0], D[0, 1])
        size = np.linalg.norm(n, axis=-1, keepdims=True)
        if np.any(size == 0):
            raise GeometryError(f"{self.label}: degenerate point (S_u x S_v = 0), normal undefined")
        return n / size

    # ------------------------------------------------------------------ per-direction operations
    def breakpoints(self, direction: int) -> tuple[FloatArray, NDArray[np.int_]]:
        """Interior distinct knots of one direction and their multiplicities (see BSplineCurve)."""
        k = self._direction(direction)
        u, m = bs.distinct_knots(
            self.knots[k], self.degree[k], self.n_control_points[k] - 1, self._tol(k)
        )
        return u, m.astype(int)

    def _direction(self, direction: int) -> int:
        if direction not in (0, 1):
            raise GeometryError(
                f"{self.label}: direction must be 0 (u) or 1 (v), got {direction!r}"
            )
        return int(direction)

    def _apply(
        self,
        k: int,
        op: Callable[[FloatArray, int, FloatArray], tuple[FloatArray, FloatArray]],
        degree: int | None = None,
        keep_periodic: bool = False,
    ) -> BSplineSurface:
        """Run a 1-D operation ``op(knots, p, rows) -> (knots, rows)`` along direction k."""
        net = np.moveaxis(self.homogeneous, k, 0)
        shape = net.shape
        knots, rows = op(self.knots[k], self.degree[k], net.reshape(shape[0], -1))
        net = np.moveaxis(rows.reshape((rows.shape[0],) + shape[1:]), 0, k)
        all_knots = list(self.knots)
        all_knots[k] = knots
        degrees = list(self.degree)
        degrees[k] = degrees[k] if degree is None else degree
        periodic = list(self.periodic)
        periodic[k] = periodic[k] and keep_periodic
        w = net[..., -1]
        return BSplineSurface(
            tuple(degrees),
            tuple(all_knots),
            net[..., :-1] / w[..., None],
            w if self.rational else None,
            tuple(periodic),
            self.name,
        )

    def insert_knot(self, direction: int, u: float, times: int = 1) -> BSplineSurface:
        """Equal surface with knot ``u`` inserted ``times`` times in ``direction`` (Boehm).

        A periodic direction stays periodic (the periodic images are inserted too).
        """
        k = self._direction(direction)
        self._direction_curve(k).insert_knot(
            u, times
        )  # checks value and multiplicity, same messages
        if self.periodic[k]:
            tol = self._tol(k)
            return self._apply(
                k,
                lambda kn, p, rows: bs.insert_periodic_array(kn, p, rows, float(u), times, tol),
                keep_periodic=True,
            )
        return self._apply(
            k, lambda kn, p, rows: bs.insert_knot_array(kn, p, rows, float(u), times)
        )

    def _direction_curve(self, k: int) -> BSplineCurve:
        """A stand-in curve carrying direction k's knots (for validation messages and checks)."""
        n = self.n_control_points[k]
        return BSplineCurve(
            self.degree[k],
            self.knots[k],
            np.zeros((n, 2)),
            periodic=self.periodic[k],
            name=self.label,
        )

    def clamped(self) -> BSplineSurface:
        """Equal surface clamped in both directions."""
        out = self
        for k in range(2):
            tol = self._tol(k)
            out = out._apply(k, lambda kn, p, rows, tol=tol: bs.clamp_array(kn, p, rows, tol))
        return out

    def elevate_degree(self, direction: int, times: int = 1) -> BSplineSurface:
        """Equal surface with degree raised by ``times`` in ``direction`` (which gets clamped)."""
        k = self._direction(direction)
        if times < 0:
            raise GeometryError(f"{self.label}: elevation count must be >= 0, got {times}")
        if times == 0:
            return self
        tol = self._tol(k)
        return self._apply(
            k,
            lambda kn, p, rows: bs.elevate_array(kn, p, rows, times, tol),
            degree=self.degree[k] + times,
        )

    def bezier_patches(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Bézier form of every knot-span patch.

        Returns
        -------
        spans_u : (nsu, 2) float
        spans_v : (nsv, 2) float
        points : (nsu, nsv, p+1, q+1, d+1) float
            Homogeneous Bézier control nets ``[w·P, w]``.
        """
        breaks: list[FloatArray] = []

        def split(
            kn: FloatArray, p: int, rows: FloatArray, tol: float
        ) -> tuple[FloatArray, FloatArray]:
            br, kn2, rows2 = bs.bezier_decompose_array(kn, p, rows, tol)
            breaks.append(br)
            return kn2, rows2

        out = self
        for k in range(2):
            tol = self._tol(k)
            out = out._apply(k, lambda kn, p, rows, tol=tol: split(kn, p, rows, tol))
        (p, q), net = self.degree, out.homogeneous
        bu, bv = breaks
        iu = np.arange(bu.size - 1)[:, None] * p + np.arange(p + 1)
        iv = np.arange(bv.size - 1)[:, None] * q + np.arange(q + 1)
        pts = net[iu[:, None, :, None], iv[None, :, None, :]]
        return (np.column_stack([bu[:-1], bu[1:]]), np.column_stack([bv[:-1], bv[1:]]), pts)

    def isocurve(self, direction: int, value: float) -> BSplineCurve:
        """The curve running along ``direction`` with the other parameter fixed at ``value``.

        ``isocurve(0, v0)`` is ``u -> S(u, v0)``; ``isocurve(1, u0)`` is ``v -> S(u0, v)``.
        """
        k = self._direction(direction)
        other = 1 - k
        t = self._params(other, [value])
        D, idx = self._local(other, t, 0)
        net = np.moveaxis(self.homogeneous, other, 0)  # (n_other, n_k, d+1)
        hom = np.einsum("j,jnm->nm", D[0, :, 0], net[idx[:, 0]])
        w = hom[:, -1]
        return BSplineCurve(
            self.degree[k],
            self.knots[k],
            hom[:, :-1] / w[:, None],
            w if self.rational else None,
            self.periodic[k],
            self.name,
        )

    def transformed(
        self,
        matrix: ArrayLike | None = None,
        translation: ArrayLike | None = None,
        scale: float | None = None,
    ) -> BSplineSurface:
        """New surface with control points ``scale * (matrix @ P) + translation`` (same weights)."""
        P = affine(self.label, self.control_points, matrix, translation, scale)
        return BSplineSurface(self.degree, self.knots, P, self.weights, self.periodic, self.name)

    # ------------------------------------------------------------------ tools
    def _bound(self, original: FloatArray, candidate: FloatArray) -> float:
        d1 = self.dim + 1
        return kt.deviation_bound(
            original.reshape(-1, d1), candidate.reshape(-1, d1), self.rational
        )

    def remove_knot(
        self, direction: int, u: float, times: int = 1, tol: float | None = None
    ) -> BSplineSurface:
        """Surface with ``times`` copies of the interior knot ``u`` of ``direction`` removed.

        As :meth:`BSplineCurve.remove_knot`, for all control rows across the other direction at
        once; ``tol`` [length] bounds the distance between the surfaces everywhere.

        Raises
        ------
        GeometryError
            Not a knot of that multiplicity strictly inside the domain (a periodic direction keeps
            its seam), or not removable within ``tol`` (the surface is then kept as it is).
        """
        k = self._direction(direction)
        tol = removal_tol(self.label, tol, self.control_points)
        ktol, label, per = self._tol(k), self.label, self.periodic[k]
        remove = kt.remove_periodic_array if per else kt.remove_knot_array

        def op(kn: FloatArray, p: int, rows: FloatArray) -> tuple[FloatArray, FloatArray]:
            knots, cur = kn, rows
            for _ in range(times):
                cand = remove(knots, p, cur, float(u), ktol)
                if cand is None:
                    raise GeometryError(
                        f"{label}: {u:g} is not an interior knot of multiplicity >= {times} "
                        f"in direction {k}"
                    )
                knots, cur = cand
            err = self._bound(rows, kt.refine_to_array(knots, p, cur, kn, ktol, per))
            if not err <= tol:
                raise GeometryError(
                    f"{label}: knot {u:g} of direction {k} cannot be removed {times} time(s) "
                    f"within {tol:g} (the surface would move by up to {err:.3g})"
                )
            return knots, cur

        return self._apply(k, op, keep_periodic=True)

    def simplified(self, tol: float | None = None) -> BSplineSurface:
        """Surface with every knot copy removed (u, then v) that it does not need within ``tol``.

        ``tol`` [length] bounds the distance to the original for all removals of both directions
        together (the u pass and the v pass share it: each gets half).
        """
        out, t = self, removal_tol(self.label, tol, self.control_points) / 2
        for k in range(2):
            simplify = kt.simplify_periodic_array if self.periodic[k] else kt.simplify_array
            ktol = self._tol(k)
            out = out._apply(
                k,
                lambda kn, p, rows, f=simplify, ktol=ktol: f(kn, p, rows, t, ktol, self._bound),
                keep_periodic=True,
            )
        return out

    def split(self, direction: int, u: float) -> tuple[BSplineSurface, BSplineSurface]:
        """The two pieces of the surface on either side of the knot line ``u`` of ``direction``.

        Both are clamped in ``direction``; a periodic direction is split like its clamped twin.
        """
        k = self._direction(direction)
        (a, b), tol = self.domain[k], self._tol(k)
        if not (a + tol < float(u) < b - tol):
            raise GeometryError(
                f"{self.label}: split parameter {u:g} must lie inside ({a:g}, {b:g}) "
                f"of direction {k}"
            )
        parts = []
        for side in range(2):
            parts.append(
                self._apply(
                    k,
                    lambda kn, p, rows, side=side: kt.split_array(kn, p, rows, float(u), tol)[side],
                )
            )
        return parts[0], parts[1]

    def reversed(self, direction: int) -> BSplineSurface:
        """The same surface with ``direction`` run backwards: ``S'(a + b - u, v) == S(u, v)``."""
        k = self._direction(direction)
        return self._apply(k, kt.reverse_array, keep_periodic=True)

    def bounding_box(self) -> FloatArray:
        """An axis-aligned box containing the surface: the box of its Bézier patch nets.

        By the convex-hull property of each patch it contains the surface; it is exact at the patch
        corners and never larger than the box of the control net.

        Returns
        -------
        (2, d) float
            Minimum and maximum corners, in [length].
        """
        pts = self.bezier_patches()[2]
        X = (pts[..., :-1] / pts[..., -1:]).reshape(-1, self.dim)
        return np.stack([X.min(axis=0), X.max(axis=0)])
