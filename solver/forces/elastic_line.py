"""Elastic-line forces of fully parameterised ANCF beams (thesis Eq. 5.4–5.12).

All strains are evaluated on the centre line (y = z = 0) from the point vectors
``v = (r0_x, r_y, r_z, r_yx, r_zx, r0_xx)`` (3-D) or ``(r0_x, r_y, r0_xx)`` (planar) and are
bilinear in them, ``σ_s = ½ vᵀ P_s v``, so their Hessians are the constant ``P_s ⊗ I``:

    ε011, ε22, ε33 = ½(v·v − 1);  γ012, γ013, γ23 = dot products;
    θ = ½(r_yx·r_z − r_y·r_zx),  κ̄0y = −r_z·r0_xx,  κ̄0z = r_y·r0_xx,
    U = ½ ∫ Δσᵀ C Δσ dx  with C = blockdiag(A·E(5.9), GA I₃, G I_p, E I_y, E I_z)

(planar: ε11, ε22 with the plane-stress matrix, γ12 with GA, κ = r_y·r0_xx with E I_z). Strains are
measured from the reference, Δσ = σ(e) − σ(e0), so curved stress-free references are allowed.
The kernels are compiled (numba, :mod:`solver._jit`): one loop over elements and Gauss points.
"""

from __future__ import annotations

import numpy as np

from solver._jit import njit
from solver.forces._contract import add_force, add_tangent, point_vectors, store_tangent
from solver.forces.base import ElasticForce, Material
from solver.quadrature import gauss_legendre

__all__ = ["ElasticLine"]


def _selectors(pairs: list[list[tuple[int, int, float]]], nv: int) -> np.ndarray:
    """P_s (n_s, n_v, n_v) with σ_s = ½ vᵀ P_s v from lists of (α, β, coefficient of v_α·v_β)."""
    P = np.zeros((len(pairs), nv, nv))
    for s, terms in enumerate(pairs):
        for a, b, c in terms:
            if a == b:
                P[s, a, a] += 2 * c
            else:
                P[s, a, b] += c
                P[s, b, a] += c
    return P


# v index: 0 r0x, 1 r_y, 2 r_z, 3 r_yx, 4 r_zx, 5 r0xx (3-D);  0 r0x, 1 r_y, 2 r0xx (planar)
_P3 = _selectors(
    [[(0, 0, 0.5)], [(1, 1, 0.5)], [(2, 2, 0.5)], [(0, 1, 1.0)], [(0, 2, 1.0)], [(1, 2, 1.0)],
     [(3, 2, 0.5), (1, 4, -0.5)], [(2, 5, -1.0)], [(1, 5, 1.0)]], 6)
_P2 = _selectors([[(0, 0, 0.5)], [(1, 1, 0.5)], [(0, 1, 1.0)], [(1, 2, 1.0)]], 3)


def _stiffness(material: Material, section, d: int) -> np.ndarray:
    """Constant strain-energy matrix C (n_s, n_s) per unit length (N, N·m²)."""
    E, nu, G, A = material.E, material.nu, material.G, section.area
    if d == 2:
        C = np.zeros((4, 4))
        C[:2, :2] = A * E / (1 - nu**2) * np.array([[1, nu], [nu, 1]])
        C[2, 2], C[3, 3] = G * A, E * section.iz
        return C
    C = np.zeros((9, 9))
    C[:3, :3] = A * 2 * G / (1 - 2 * nu) * (np.full((3, 3), nu) + (1 - 2 * nu) * np.eye(3))
    C[3:6, 3:6] = G * A * np.eye(3)
    C[6, 6] = G * (section.iy + section.iz)
    C[7, 7], C[8, 8] = E * section.iy, E * section.iz
    return C


# -- compiled kernels ---------------------------------------------------------------------------
@njit(inline="always")
def _strains(P, v, Pv, sig):
    """``Pv[s, a] = Σ_b P_s[a, b] v_b`` (= ∂σ_s/∂v_a) and ``σ_s = ½ Σ_a v_a·Pv[s, a]``."""
    n_s, nv, _ = P.shape
    d = v.shape[1]
    for s in range(n_s):
        t = 0.0
        for a in range(nv):
            for i in range(d):
                u = 0.0
                for b in range(nv):
                    u += P[s, a, b] * v[b, i]
                Pv[s, a, i] = u
                t += v[a, i] * u
        sig[s] = 0.5 * t


@njit(inline="always")
def _times_C(x, C, out, scale):
    """``out_t = scale Σ_s x_s C[s, t]``."""
    n_s = C.shape[0]
    for t in range(n_s):
        u = 0.0
        for s in range(n_s):
            u += x[s] * C[s, t]
        out[t] = scale * u


@njit(inline="always")
def _grad(Pv, tau, g):
    """``g[a·d + i] = Σ_s τ_s Pv[s, a, i]``."""
    n_s, nv, d = Pv.shape
    for a in range(nv):
        for i in range(d):
            u = 0.0
            for s in range(n_s):
                u += tau[s] * Pv[s, a, i]
            g[a * d + i] = u


@njit(inline="always")
def _hessian(Pv, C, Pv2, tau, P, scale, CPv, H):
    """``H = scale Pvᵀ C Pv₂ + Σ_s τ_s P_s ⊗ I`` (n_v·d, n_v·d); ``CPv`` is scratch.

    Every strain involves one or two of the n_v point vectors and C couples few strains, so the
    zero entries of C, Pv and P are skipped (3-D: ≈5× fewer multiply-adds than dense loops).
    """
    n_s, nv, d = Pv.shape
    CPv[:] = 0.0
    for s in range(n_s):
        for t in range(n_s):
            c = scale * C[s, t]
            if c == 0.0:
                continue
            for b in range(nv):
                for j in range(d):
                    CPv[s, b, j] += c * Pv2[t, b, j]
    H[:] = 0.0
    for s in range(n_s):
        for a in range(nv):
            for i in range(d):
                p = Pv[s, a, i]
                if p == 0.0:
                    continue
                r = a * d + i
                for b in range(nv):
                    for j in range(d):
                        H[r, b * d + j] += p * CPv[s, b, j]
        t = tau[s]
        if t == 0.0:
            continue
        for a in range(nv):
            for b in range(nv):
                c = t * P[s, a, b]
                if c == 0.0:
                    continue
                for i in range(d):
                    H[a * d + i, b * d + i] += c


@njit
def _line_forces(G, w, E, Ed, P, C, sigma0, eta, damping):
    """Elastic (``damping`` False) or Kelvin–Voigt damping forces ``(n_el, n_shape·d)``."""
    ne, nq, nv, ns = G.shape
    d = E.shape[2]
    n_s = P.shape[0]
    Q = np.zeros((ne, ns * d))
    v, vd, g = np.empty((nv, d)), np.empty((nv, d)), np.empty(nv * d)
    Pv, sig, tau = np.empty((n_s, nv, d)), np.empty(n_s), np.empty(n_s)
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, v)
            _strains(P, v, Pv, sig)
            if damping:  # σ̇_s = Σ_a Pv[s, a]·v̇_a, stresses η C σ̇
                point_vectors(G, Ed, e, q, vd)
                for s in range(n_s):
                    u = 0.0
                    for a in range(nv):
                        for i in range(d):
                            u += Pv[s, a, i] * vd[a, i]
                    sig[s] = u
                _times_C(sig, C, tau, eta)
            else:
                for s in range(n_s):
                    sig[s] -= sigma0[e, q, s]
                _times_C(sig, C, tau, 1.0)
            _grad(Pv, tau, g)
            add_force(Q, e, G, q, w[e, q], g)
    return Q


@njit
def _line_tangents(G, w, E, Ed, P, C, sigma0, eta, want):
    """Elastic tangent K (``want`` bit 1), damping matrix C_d (bit 2) and damping stiffness
    K_d (bit 4), each ``(n_el, n, n)`` or ``(0, n, n)`` when not wanted."""
    ne, nq, nv, ns = G.shape
    d = E.shape[2]
    n_s, n, m = P.shape[0], ns * d, nv * d
    K = np.zeros((ne if want & 1 else 0, n, n))
    Cd = np.zeros((ne if want & 2 else 0, n, n))
    Kd = np.zeros((ne if want & 4 else 0, n, n))
    v, vd, H, X = np.empty((nv, d)), np.empty((nv, d)), np.empty((m, m)), np.empty((m, n))
    Pv, Pvd, CPv = np.empty((n_s, nv, d)), np.empty((n_s, nv, d)), np.empty((n_s, nv, d))
    sig, tau, zero = np.empty(n_s), np.empty(n_s), np.zeros(n_s)
    PK, PCd, PKd = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))  # element scratch
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, v)
            _strains(P, v, Pv, sig)
            wq = w[e, q]
            if want & 1:
                for s in range(n_s):
                    sig[s] -= sigma0[e, q, s]
                _times_C(sig, C, tau, 1.0)
                _hessian(Pv, C, Pv, tau, P, 1.0, CPv, H)
                add_tangent(PK, G, e, q, wq, H, X)
            if want & 2:
                _hessian(Pv, C, Pv, zero, P, eta, CPv, H)
                add_tangent(PCd, G, e, q, wq, H, X)
            if want & 4:
                point_vectors(G, Ed, e, q, vd)
                _strains(P, vd, Pvd, sig)
                for s in range(n_s):
                    u = 0.0
                    for a in range(nv):
                        for i in range(d):
                            u += Pv[s, a, i] * vd[a, i]
                    sig[s] = u
                _times_C(sig, C, tau, eta)
                _hessian(Pv, C, Pvd, tau, P, eta, CPv, H)
                add_tangent(PKd, G, e, q, wq, H, X)
        if want & 1:
            store_tangent(K, e, PK, d)
        if want & 2:
            store_tangent(Cd, e, PCd, d)
        if want & 4:
            store_tangent(Kd, e, PKd, d)
    return K, Cd, Kd


@njit
def _line_energy(G, w, E, P, C, sigma0):
    """``U = ½ ∫ Δσᵀ C Δσ dx`` per element ``(n_el,)``."""
    ne, nq, nv, _ = G.shape
    d = E.shape[2]
    n_s = P.shape[0]
    U = np.zeros(ne)
    v, Pv, sig, tau = np.empty((nv, d)), np.empty((n_s, nv, d)), np.empty(n_s), np.empty(n_s)
    for e in range(ne):
        for q in range(nq):
            point_vectors(G, E, e, q, v)
            _strains(P, v, Pv, sig)
            for s in range(n_s):
                sig[s] -= sigma0[e, q, s]
            _times_C(sig, C, tau, 1.0)
            u = 0.0
            for s in range(n_s):
                u += sig[s] * tau[s]
            U[e] += 0.5 * w[e, q] * u
    return U


class ElasticLine(ElasticForce):
    """Elastic-line (centre-line strain) forces for ``beam2d`` / ``beam3d``.

    Parameters
    ----------
    element, size, e0
        Element type, lengths ``(n_el,)`` (m), reference ``(n_el, n_coords)``.
    material : Material
        E, ν.
    section : Section or None
        A, I_y, I_z (defaults to the element's section).
    n_gauss : int
        Axial Gauss points.
    damping : float
        Kelvin–Voigt retardation time η (s): damping stresses ``η C σ̇``.
    """

    accepts = ("beam2d", "beam3d")

    def __init__(self, element, size, e0, material: Material, section=None, n_gauss: int = 5,
                 damping: float = 0.0) -> None:
        super().__init__(element, size, e0)
        section = element.section if section is None else section
        self.C = _stiffness(material, section, self.d)
        self.P = _P2 if self.d == 2 else _P3
        self.eta = float(damping)
        xi, wq = gauss_legendre(n_gauss)
        x = np.zeros((self.n_el, n_gauss, 3))
        x[..., 0] = self.size[:, None] * xi[None]
        d1 = element.shape_derivatives(x, self.size, 1)
        d2 = element.shape_derivatives(x, self.size, 2)
        if self.d == 2:
            rows = [d1[:, :, 0], d1[:, :, 1], d2[:, :, 0, 0]]
        else:
            rows = [d1[:, :, 0], d1[:, :, 1], d1[:, :, 2], d2[:, :, 0, 1], d2[:, :, 0, 2],
                    d2[:, :, 0, 0]]
        self.G = np.stack(rows, axis=2)  # (n_el, n_qp, n_v, n_shape)
        self.w = self.size[:, None] * wq[None]
        v0 = np.einsum("eqak,eki->eqai", self.G, self._nodal(e0))
        self.sigma0 = np.ascontiguousarray(0.5 * np.einsum("eqai,sab,eqbi->eqs", v0, self.P, v0))

    def _tangents(self, e, edot, want):
        E = self._nodal(e)
        Ed = E if edot is None else self._nodal(edot)
        return _line_tangents(self.G, self.w, E, Ed, self.P, self.C, self.sigma0, self.eta, want)

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy ``(n_el,)`` (J)."""
        return _line_energy(self.G, self.w, self._nodal(e), self.P, self.C, self.sigma0)

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∫ (∂σ/∂e)ᵀ C Δσ dx``, ``(n_el, n_coords)`` (N)."""
        E = self._nodal(e)
        return _line_forces(self.G, self.w, E, E, self.P, self.C, self.sigma0, self.eta, False)

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = ∫ [∂σᵀ C ∂σ + Σ τ_s P_s ⊗ I] dx`` (N/m)."""
        return self._tangents(e, None, 1)[0]

    def damping_forces(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """Kelvin–Voigt force ``−∫ ∂σᵀ (ηC) σ̇ dx``, ``σ̇ = ∂σ/∂e ė`` (N)."""
        return _line_forces(self.G, self.w, self._nodal(e), self._nodal(edot), self.P, self.C,
                            self.sigma0, self.eta, True)

    def damping_matrix(self, e: np.ndarray) -> np.ndarray:
        """``C_d = −∂Q_d/∂ė`` (N·s/m)."""
        return self._tangents(e, None, 2)[1]

    def damping_stiffness(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``−∂Q_d/∂e`` at fixed ė (N/m): the damping force's dependence on the configuration."""
        return self._tangents(e, edot, 4)[2]

    def tangents(self, e: np.ndarray, edot: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(tangent(e), damping_matrix(e), damping_stiffness(e, edot))`` in one pass over the
        points, each ``(n_el, n_coords, n_coords)`` (N/m, N·s/m, N/m)."""
        return self._tangents(e, edot, 7)
