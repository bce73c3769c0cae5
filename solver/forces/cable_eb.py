"""Euler–Bernoulli elastic forces of gradient-deficient ANCF cables with the exact axial strain and
curvature (thesis Eq. 4.8–4.10), planar (``cable2d``) and spatial (``cable3d``).

At each axial Gauss point the energy density is a function of the point vectors ``a = r_x`` and
``b = r_xx`` through the invariants ``m = a·a`` and either ``n = a×b`` (planar, signed curvature) or
``p = a·b``, ``s = b·b`` (spatial). Strains are measured from the reference configuration, which
may be curved and need not be parameterised by arc length (``c0 = |X_x| ≠ 1``):

    ε = ½ (|r_x|² − c0²) / c0²   (Green strain per reference length),
    κ = n / m^{3/2} (planar),   κ = |a×b| / m^{3/2} = √((ms − p²)/m³) (spatial),
    U = ½ ∫ [EA ε² + EI (κ − κ0)²] c0 dx.

Gradients and Hessians with respect to ``(a, b)`` are assembled from the scalar derivatives of the
density with respect to the invariants (their own Hessians with respect to (a, b) are constant).
The kernels are compiled (numba, :mod:`solver._jit`): one loop over elements and Gauss points per
call; the numpy kernels they replaced are kept as test oracles in ``tests/solver/forces_oracle``.
"""

from __future__ import annotations

import numpy as np

from solver._jit import njit
from solver.errors import SolverError
from solver.forces._contract import add_force, add_tangent, point_vectors, store_tangent
from solver.forces.base import ElasticForce, Material
from solver.quadrature import gauss_legendre
from solver.tolerances import STRAIGHT_TOL

__all__ = ["CableEB"]

_TINY_T = 1e-100  # smallest curvature (1/m) divided by where the reference is curved
_WANT_C, _WANT_KD = 1, 2  # outputs of _cable_damping_tangents


def _invariant_hessians(d: int) -> np.ndarray:
    """Constant Hessians of the invariants w.r.t. y = (a, b), shape (k, 2d, 2d)."""
    I = np.eye(d)
    Z = np.zeros((d, d))
    blocks = lambda aa, ab, ba, bb: np.block([[aa, ab], [ba, bb]])  # noqa: E731
    m = blocks(2 * I, Z, Z, Z)
    if d == 2:
        N = np.array([[0.0, 1.0], [-1.0, 0.0]])  # ∂²(a0 b1 − a1 b0)/∂a_i ∂b_j
        return np.stack([m, blocks(Z, N, N.T, Z)])
    return np.stack([m, blocks(Z, I, I, Z), blocks(Z, Z, Z, 2 * I)])


def _reference_curvature(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """κ0 of the reference from r_x, r_xx ``(..., d)``: signed (planar) or |a×b|/|a|³.

    The spatial |a×b| is taken from the cross product itself, not from ``√(m s − p²)``: for a
    straight reference that difference is round-off (e.g. 1e-23 1/m) of either sign, which the
    density would treat as a curved reference (κ0 > 0, where its ``κ0/t³`` term is singular at
    the straight state) and the tangent would be off by percents there.
    """
    m = (a * a).sum(-1)
    if a.shape[-1] == 2:
        return (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]) * m**-1.5
    return np.linalg.norm(np.cross(a, b), axis=-1) * m**-1.5


# -- compiled point functions -------------------------------------------------------------------
@njit(inline="always")
def _invariants(y, inv, dinv):
    """Invariants of ``y = (a, b) (2, d)``: (m, n) planar or (m, p, s) spatial, and their
    gradients ``dinv (k, 2d)`` w.r.t. y (index α·d + i)."""
    d = y.shape[1]
    dinv[:] = 0.0
    m = 0.0
    for i in range(d):
        m += y[0, i] * y[0, i]
        dinv[0, i] = 2.0 * y[0, i]
    inv[0] = m
    if d == 2:
        a0, a1, b0, b1 = y[0, 0], y[0, 1], y[1, 0], y[1, 1]
        inv[1] = a0 * b1 - a1 * b0
        dinv[1, 0], dinv[1, 1], dinv[1, 2], dinv[1, 3] = b1, -b0, -a1, a0
        return 2
    p = 0.0
    s = 0.0
    for i in range(3):
        p += y[0, i] * y[1, i]
        s += y[1, i] * y[1, i]
        dinv[1, i], dinv[1, 3 + i] = y[1, i], y[0, i]
        dinv[2, 3 + i] = 2.0 * y[1, i]
    inv[1], inv[2] = p, s
    return 3


@njit(inline="always")
def _curvature2d(m, n, dk, hk):
    """κ = n m^{-3/2} with its first and second derivatives w.r.t. (m, n) into dk, hk."""
    mi = 1.0 / m
    m15 = mi * np.sqrt(mi)  # m^{-3/2} without pow (a pow costs as much as the rest of a point)
    m25 = m15 * mi
    dk[0], dk[1] = -1.5 * n * m25, m15
    hk[0, 0], hk[0, 1], hk[1, 0], hk[1, 1] = 3.75 * n * m25 * mi, -1.5 * m25, -1.5 * m25, 0.0
    return n * m15


@njit(inline="always")
def _curvature2_3d(m, p, s, dq, hq):
    """q = κ² = (ms − p²)/m³ with its derivatives w.r.t. (m, p, s) into dq, hq."""
    q = max(m * s - p * p, 0.0) / m**3
    dq[0], dq[1], dq[2] = (3 * p * p - 2 * m * s) / m**4, -2 * p / m**3, 1 / m**2
    hq[0, 0], hq[0, 1], hq[0, 2] = (6 * m * s - 12 * p * p) / m**5, 6 * p / m**4, -2 / m**3
    hq[1, 0], hq[1, 1], hq[1, 2] = 6 * p / m**4, -2 / m**3, 0.0
    hq[2, 0], hq[2, 1], hq[2, 2] = -2 / m**3, 0.0, 0.0
    return q


@njit(inline="always")
def _density(k, inv, c0, kap0, EA, EI, Wi, Wij, dk, hk):
    """Derivatives ``Wi (k,)``, ``Wij (k, k)`` of the density (per dx) w.r.t. the invariants."""
    m = inv[0]
    Wi[:] = 0.0
    Wij[:] = 0.0
    Wi[0] = EA * 0.5 * (m / (c0 * c0) - 1.0) / (2 * c0)
    Wij[0, 0] = EA / (4 * c0**3)
    if k == 2:
        dev = _curvature2d(m, inv[1], dk, hk) - kap0
        t = EI * c0
        for r in range(2):
            Wi[r] += t * dev * dk[r]
            for c in range(2):
                Wij[r, c] += t * (dk[r] * dk[c] + dev * hk[r, c])
        return
    tq = np.sqrt(_curvature2_3d(m, inv[1], inv[2], dk, hk))
    # κ0/t and κ0/t³ vanish where the reference is straight, which keeps ½EI q smooth there.
    ts = max(tq, _TINY_T) if kap0 > 0 else 1.0
    r1, r3 = kap0 / ts, kap0 / ts**3
    t = EI * c0
    for r in range(3):
        Wi[r] += 0.5 * t * (1 - r1) * dk[r]
        for c in range(3):
            Wij[r, c] += t * (0.5 * (1 - r1) * hk[r, c] + 0.25 * r3 * dk[r] * dk[c])


@njit(inline="always")
def _chain(k, Wi, Wij, dinv, Hinv, g, H, hessian):
    """``g = Σ_k Wi_k ∂inv_k`` and, on request, ``H = Σ_kl Wij ∂inv_k ∂inv_lᵀ + Σ_k Wi_k ∂²inv_k``
    (the chain rule through the invariants; also used for κ by :func:`_rates`)."""
    n = dinv.shape[1]
    for r in range(n):
        s = 0.0
        for a in range(k):
            s += Wi[a] * dinv[a, r]
        g[r] = s
    if not hessian:
        return
    for r in range(n):
        for c in range(n):
            s = 0.0
            for a in range(k):
                s += Wi[a] * Hinv[a, r, c]
                u = 0.0
                for b in range(k):
                    u += Wij[a, b] * dinv[b, c]
                s += dinv[a, r] * u
            H[r, c] = s


@njit(inline="always")
def _rates(k, inv, dinv, Hinv, c0, eta0, eta1, visco, J, coef, Hs, dcoef, hessian, dk, hk,
           kd, kh):
    """Strain-rate gradients ``J (2, 2d)`` of (ε, κ) w.r.t. y, damping coefficients ``coef (2,)``
    and, on request, their Hessians ``Hs (2, 2d, 2d)`` and coefficient gradients ``dcoef``."""
    m = inv[0]
    n = dinv.shape[1]
    coef[0], coef[1] = eta0 * c0, eta1 * c0
    if visco:  # 1/(1 + 2ε) = c0²/|r_x|²
        coef[0] *= c0 * c0 / m
    if k == 2:
        _curvature2d(m, inv[1], kd, kh)
    else:
        q = _curvature2_3d(m, inv[1], inv[2], dk, hk)
        # κ = √q: ∂κ = ∂q/(2κ) is bounded but undefined exactly at κ = 0 (set to 0 there).
        ok = q > 1e-30 * m**-2
        t = np.sqrt(q) if ok else 1.0
        for r in range(3):
            kd[r] = dk[r] / (2 * t) if ok else 0.0
            for c in range(3):
                kh[r, c] = (hk[r, c] / (2 * t) - dk[r] * dk[c] / (4 * t**3)) if ok else 0.0
    for r in range(n):
        J[0, r] = 0.5 / (c0 * c0) * dinv[0, r]
    _chain(k, kd, kh, dinv, Hinv, J[1], Hs[1], hessian)
    if not hessian:
        return
    for r in range(n):
        for c in range(n):
            Hs[0, r, c] = 0.5 / (c0 * c0) * Hinv[0, r, c]
        dcoef[0, r] = -(coef[0] / m) * dinv[0, r] if visco else 0.0
        dcoef[1, r] = 0.0


# -- compiled element kernels -------------------------------------------------------------------
@njit
def _cable_forces(G, w, E, c0, kap0, Hinv, EA, EI):
    """Elastic forces ``Q (n_el, n_shape·d)`` of nodal vectors ``E (n_el, n_shape, d)``."""
    ne, nq, _, ns = G.shape
    d = E.shape[2]
    Q = np.zeros((ne, ns * d))
    y, g = np.empty((2, d)), np.empty(2 * d)
    inv, dinv = np.empty(3), np.empty((3, 2 * d))
    Wi, Wij, dk, hk = np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((3, 3))
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, y)
            k = _invariants(y, inv, dinv)
            _density(k, inv, c0[e, q], kap0[e, q], EA, EI, Wi, Wij, dk, hk)
            _chain(k, Wi, Wij, dinv, Hinv, g, Hinv[0], False)
            add_force(Q, e, G, q, w[e, q], g)
    return Q


@njit
def _cable_damping_forces(G, w, E, Ed, c0, Hinv, eta0, eta1, visco):
    """Damping forces ``−∫ Σ_s coef_s σ̇_s ∂σ_s/∂y`` ``(n_el, n_shape·d)``."""
    ne, nq, _, ns = G.shape
    d = E.shape[2]
    Q = np.zeros((ne, ns * d))
    y, yd, g = np.empty((2, d)), np.empty((2, d)), np.empty(2 * d)
    inv, dinv = np.empty(3), np.empty((3, 2 * d))
    J, coef, dk, hk = np.empty((2, 2 * d)), np.empty(2), np.empty(3), np.empty((3, 3))
    kd, kh = np.empty(3), np.empty((3, 3))
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, y)
            point_vectors(G, Ed, e, q, yd)
            k = _invariants(y, inv, dinv)
            _rates(k, inv, dinv, Hinv, c0[e, q], eta0, eta1, visco, J, coef, Hinv, J, False,
                   dk, hk, kd, kh)
            g[:] = 0.0
            for s in range(2):
                rate = 0.0
                for r in range(2 * d):
                    rate += J[s, r] * yd[r // d, r % d]
                for r in range(2 * d):
                    g[r] += coef[s] * rate * J[s, r]
            add_force(Q, e, G, q, w[e, q], g)
    return Q


@njit
def _cable_tangent(G, w, E, c0, kap0, Hinv, EA, EI):
    """Elastic tangent ``K (n_el, n_shape·d, n_shape·d)`` of nodal vectors ``E``."""
    ne, nq, _, ns = G.shape
    d = E.shape[2]
    n, nv = ns * d, 2 * d
    K = np.zeros((ne, n, n))
    y, g = np.empty((2, d)), np.empty(nv)
    inv, dinv, H, X = np.empty(3), np.empty((3, nv)), np.empty((nv, nv)), np.empty((nv, n))
    Wi, Wij, dk, hk = np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((3, 3))
    PK = np.zeros((n, n))  # element scratch
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, y)
            k = _invariants(y, inv, dinv)
            _density(k, inv, c0[e, q], kap0[e, q], EA, EI, Wi, Wij, dk, hk)
            _chain(k, Wi, Wij, dinv, Hinv, g, H, True)
            add_tangent(PK, G, e, q, w[e, q], H, X)
        store_tangent(K, e, PK, d)
    return K


@njit
def _cable_damping_tangents(G, w, E, Ed, c0, Hinv, eta0, eta1, visco, want):
    """Damping matrix ``C = −∂Q_d/∂ė`` and damping stiffness ``K_d = −∂Q_d/∂e`` (each
    ``(n_el, n, n)``, or ``(0, n, n)`` when its bit of ``want`` is unset)."""
    ne, nq, _, ns = G.shape
    d = E.shape[2]
    n, nv = ns * d, 2 * d
    C = np.zeros((ne if want & _WANT_C else 0, n, n))
    Kd = np.zeros((ne if want & _WANT_KD else 0, n, n))
    y, yd = np.empty((2, d)), np.empty((2, d))
    inv, dinv, H, X = np.empty(3), np.empty((3, nv)), np.empty((nv, nv)), np.empty((nv, n))
    dk, hk, kd, kh = np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((3, 3))
    J, coef, Hs, dcoef = np.empty((2, nv)), np.empty(2), np.empty((2, nv, nv)), np.empty((2, nv))
    rate, Hyd = np.empty(2), np.empty((2, nv))
    PC, PKd = np.zeros((n, n)), np.zeros((n, n))  # element scratch
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, y)
            k = _invariants(y, inv, dinv)
            wq = w[e, q]
            _rates(k, inv, dinv, Hinv, c0[e, q], eta0, eta1, visco, J, coef, Hs, dcoef,
                   want & _WANT_KD != 0, dk, hk, kd, kh)
            if want & _WANT_C:
                for r in range(nv):
                    for c in range(nv):
                        H[r, c] = coef[0] * J[0, r] * J[0, c] + coef[1] * J[1, r] * J[1, c]
                add_tangent(PC, G, e, q, wq, H, X)
            if not want & _WANT_KD:
                continue
            point_vectors(G, Ed, e, q, yd)
            for s in range(2):
                rate[s] = 0.0
                for r in range(nv):
                    rate[s] += J[s, r] * yd[r // d, r % d]
                    u = 0.0
                    for c in range(nv):
                        u += Hs[s, r, c] * yd[c // d, c % d]
                    Hyd[s, r] = u
            for r in range(nv):
                for c in range(nv):
                    h = 0.0
                    for s in range(2):
                        h += (coef[s] * (J[s, r] * Hyd[s, c] + rate[s] * Hs[s, r, c])
                              + rate[s] * J[s, r] * dcoef[s, c])
                    H[r, c] = h
            add_tangent(PKd, G, e, q, wq, H, X)
        if want & _WANT_C:
            store_tangent(C, e, PC, d)
        if want & _WANT_KD:
            store_tangent(Kd, e, PKd, d)
    return C, Kd


@njit
def _cable_energy(G, w, E, c0, kap0, EA, EI):
    """Strain energy per element ``(n_el,)``: ``½ ∫ [EA ε² + EI (κ − κ0)²] c0 dx``."""
    ne, nq, _, _ = G.shape
    d = E.shape[2]
    U = np.zeros(ne)
    y = np.empty((2, d))
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, y)
            m = p = s = 0.0
            for i in range(d):
                m += y[0, i] * y[0, i]
                p += y[0, i] * y[1, i]
                s += y[1, i] * y[1, i]
            if d == 2:
                kap = (y[0, 0] * y[1, 1] - y[0, 1] * y[1, 0]) / (m * np.sqrt(m))
            else:
                kap = np.sqrt(max(m * s - p * p, 0.0) / m**3)
            eps = 0.5 * (m / c0[e, q] ** 2 - 1.0)
            dev = kap - kap0[e, q]
            U[e] += w[e, q] * 0.5 * c0[e, q] * (EA * eps * eps + EI * dev * dev)
    return U


class CableEB(ElasticForce):
    """Exact-strain Euler–Bernoulli cable forces (thesis Eq. 4.8–4.10).

    Parameters
    ----------
    element : Element
        A ``cable2d`` or ``cable3d`` element type.
    size : ndarray, shape (n_el,)
        Element lengths l (m).
    e0 : ndarray, shape (n_el, n_coords)
        Reference (stress-free) nodal coordinates; may be curved.
    material : Material
        E (Pa).
    section : Section
        ``area`` (m²) and ``iz`` (m⁴, bending stiffness EI = E·iz).
    n_gauss : int
        Axial Gauss points (default 5, as Chrono/Exudyn for the axial term).
    damping : (float, float)
        Dissipation factors (ν₁, ν₂) in Pa·s: damping force
        ``Q_d = −∫ (A ν₁ f(ε) ε̇ ∂ε/∂e + I ν₂ κ̇ ∂κ/∂e) c0 dx``.
    damping_model : {"kelvin-voigt", "viscoelastic"}
        ``f = 1`` (Kelvin–Voigt, force ∝ strain rate) or ``f = 1/(1 + 2ε)`` (the viscoelastic
        model of thesis Eq. 4.16–4.21, which damps the rate of stretch rather than of Green strain).
    """

    accepts = ("cable2d", "cable3d")

    def __init__(
        self,
        element,
        size,
        e0,
        material: Material,
        section,
        n_gauss: int = 5,
        damping: tuple[float, float] = (0.0, 0.0),
        damping_model: str = "kelvin-voigt",
    ) -> None:
        super().__init__(element, size, e0)
        self.EA = material.E * section.area
        self.EI = material.E * section.iz
        if len(damping) != 2 or min(damping) < 0:
            raise SolverError(f"CableEB: damping must be two factors (ν1, ν2) >= 0, got {damping}")
        if damping_model not in ("kelvin-voigt", "viscoelastic"):
            raise SolverError(
                f"CableEB: unknown damping_model {damping_model!r} "
                "(use 'kelvin-voigt' or 'viscoelastic')"
            )
        self.eta = (float(damping[0]) * section.area, float(damping[1]) * section.iz)
        self.viscoelastic = damping_model == "viscoelastic"
        xi, wq = gauss_legendre(n_gauss)
        x = np.zeros((self.n_el, n_gauss, 3))
        x[..., 0] = self.size[:, None] * xi[None]
        d1 = element.shape_derivatives(x, self.size, 1)[:, :, 0]
        d2 = element.shape_derivatives(x, self.size, 2)[:, :, 0, 0]
        self.G = np.stack([d1, d2], axis=2)  # (n_el, n_qp, 2, n_shape)
        self.w = self.size[:, None] * wq[None]  # dx weights (m)
        self.H_inv = _invariant_hessians(self.d)
        y0 = np.einsum("eqak,eki->eqai", self.G, self._nodal(e0))
        self.c0 = np.sqrt((y0[:, :, 0] ** 2).sum(-1))
        if np.any(self.c0 <= 0):
            bad = int(np.argwhere(self.c0 <= 0)[0, 0])
            raise SolverError(f"CableEB: element {bad} has a zero reference gradient r_x")
        self.kappa0 = _reference_curvature(y0[:, :, 0], y0[:, :, 1])
        if self.d == 3:  # a round-off curvature of a straight link is a straight link
            self.kappa0[self.kappa0 * self.size[:, None] < STRAIGHT_TOL] = 0.0

    def _damping_tangents(self, e, edot, want):
        E = self._nodal(e)
        Ed = E if edot is None else self._nodal(edot)
        return _cable_damping_tangents(self.G, self.w, E, Ed, self.c0, self.H_inv, self.eta[0],
                                       self.eta[1], self.viscoelastic, want)

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy per element ``(n_el,)`` (J)."""
        return _cable_energy(self.G, self.w, self._nodal(e), self.c0, self.kappa0, self.EA,
                             self.EI)

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∂U/∂e``, ``(n_el, n_coords)`` (N)."""
        return _cable_forces(self.G, self.w, self._nodal(e), self.c0, self.kappa0, self.H_inv,
                             self.EA, self.EI)

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = ∂²U/∂e²``, ``(n_el, n_coords, n_coords)`` (N/m)."""
        return _cable_tangent(self.G, self.w, self._nodal(e), self.c0, self.kappa0, self.H_inv,
                              self.EA, self.EI)

    # -- Kelvin–Voigt / viscoelastic damping -------------------------------------------------------
    def damping_forces(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """Damping force ``Q_d = −∫ Σ η_s σ̇_s ∂σ_s/∂e c0 dx``, ``(n_el, n_coords)`` (N)."""
        return _cable_damping_forces(self.G, self.w, self._nodal(e), self._nodal(edot), self.c0,
                                     self.H_inv, self.eta[0], self.eta[1], self.viscoelastic)

    def damping_matrix(self, e: np.ndarray) -> np.ndarray:
        """``C = −∂Q_d/∂ė``, ``(n_el, n_coords, n_coords)`` (N·s/m)."""
        return self._damping_tangents(e, None, _WANT_C)[0]

    def damping_stiffness(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``−∂Q_d/∂e`` at fixed ė, ``(n_el, n_coords, n_coords)`` (N/m)."""
        return self._damping_tangents(e, edot, _WANT_KD)[1]

    def tangents(self, e: np.ndarray, edot: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Elastic tangent, damping matrix and damping stiffness.

        Equal to ``(tangent(e), damping_matrix(e), damping_stiffness(e, edot))``; the damping
        rates and their Hessians are evaluated once for both damping matrices.

        Parameters
        ----------
        e, edot : ndarray, shape (n_el, n_coords)
            Element coordinates (m) and their rates (m/s).

        Returns
        -------
        K, C, K_d : ndarray, shape (n_el, n_coords, n_coords)
            ``−∂Q/∂e`` (N/m), ``−∂Q_d/∂ė`` (N·s/m) and ``−∂Q_d/∂e`` at fixed ė (N/m).
        """
        return (self.tangent(e), *self._damping_tangents(e, edot, _WANT_C | _WANT_KD))
