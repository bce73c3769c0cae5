"""Elastic-line forces of fully parameterised ANCF beams (thesis Eq. 5.4–5.12).

All strains are evaluated on the centre line (y = z = 0) from the point vectors
``v = (r0_x, r_y, r_z, r_yx, r_zx, r0_xx)`` (3-D) or ``(r0_x, r_y, r0_xx)`` (planar) and are
bilinear in them, ``σ_s = ½ vᵀ P_s v``, so their Hessians are the constant ``P_s ⊗ I``:

    ε011, ε22, ε33 = ½(v·v − 1);  γ012, γ013, γ23 = dot products;
    θ = ½(r_yx·r_z − r_y·r_zx),  κ̄0y = −r_z·r0_xx,  κ̄0z = r_y·r0_xx,
    U = ½ ∫ Δσᵀ C Δσ dx  with C = blockdiag(A·E(5.9), GA I₃, G I_p, E I_y, E I_z)

(planar: ε11, ε22 with the plane-stress matrix, γ12 with GA, κ = r_y·r0_xx with E I_z). Strains are
measured from the reference, Δσ = σ(e) − σ(e0), so curved stress-free references are allowed.
"""

from __future__ import annotations

import numpy as np

from solver.forces.base import ElasticForce, Material, PointContraction, ein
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
        self._pc = PointContraction(self.G, self.w, self.d)
        self.sigma0 = self._strains(e0)[0]

    def _apply_P(self, v):
        """``(P_s v)_a = Σ_b P_s[a, b] v_b``, ``(n_el, n_qp, n_s, n_v, d)`` (one batched matmul)."""
        ns, nv, _ = self.P.shape
        out = np.matmul(self.P.reshape(ns * nv, nv), v)
        return out.reshape(v.shape[:2] + (ns, nv, v.shape[-1]))

    def _strains(self, e):
        v = self._pc.points(self._nodal(e))
        Pv = self._apply_P(v)  # ∂σ_s/∂v_a
        sigma = 0.5 * ein("eqai,eqsai->eqs", v, Pv)
        return sigma, Pv, v

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy ``(n_el,)`` (J)."""
        ds = self._strains(e)[0] - self.sigma0
        return 0.5 * ein("eq,eqs,st,eqt->e", self.w, ds, self.C, ds)

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∫ (∂σ/∂e)ᵀ C Δσ dx``, ``(n_el, n_coords)`` (N)."""
        sigma, Pv, _ = self._strains(e)
        tau = (sigma - self.sigma0) @ self.C
        return self._pc.force(ein("eqs,eqsai->eqai", tau, Pv))

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = ∫ [∂σᵀ C ∂σ + Σ τ_s P_s ⊗ I] dx`` (N/m)."""
        sigma, Pv, _ = self._strains(e)
        tau = (sigma - self.sigma0) @ self.C
        return self._pc.tangent(self._hessian(Pv, self.C, tau))

    def _hessian(self, Pv, C, tau, Pv2=None):
        """``H = Pvᵀ C Pv₂ + Σ_s τ_s P_s ⊗ I``, ``(n_el, n_qp, n_v, d, n_v, d)``, as two batched
        matmuls and one strided add (the 3-operand einsum it replaces cost ≈2× more)."""
        ne, nq, ns, nv, d = Pv.shape
        A = Pv.reshape(ne, nq, ns, nv * d)
        B = A if Pv2 is None else Pv2.reshape(ne, nq, ns, nv * d)
        H = np.matmul(np.swapaxes(A, -1, -2), np.matmul(C, B))
        lin = (tau @ self.P.reshape(ns, nv * nv)).reshape(ne, nq, nv, nv)
        idx = np.arange(d)
        H.reshape(ne, nq, nv, d, nv, d)[:, :, :, idx, :, idx] += lin
        return H.reshape(ne, nq, nv, d, nv, d)

    def damping_forces(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """Kelvin–Voigt force ``−∫ ∂σᵀ (ηC) σ̇ dx``, ``σ̇ = ∂σ/∂e ė`` (N)."""
        _, Pv, _ = self._strains(e)
        vdot = self._pc.points(self._nodal(edot))
        rate = ein("eqsai,eqai->eqs", Pv, vdot)
        g = ein("eqs,eqsai->eqai", self.eta * rate @ self.C, Pv)
        return self._pc.force(g)

    def damping_matrix(self, e: np.ndarray) -> np.ndarray:
        """``C_d = −∂Q_d/∂ė`` (N·s/m)."""
        _, Pv, _ = self._strains(e)
        return self._pc.tangent(self._hessian(Pv, self.eta * self.C, np.zeros(Pv.shape[:3])))

    def damping_stiffness(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``−∂Q_d/∂e`` at fixed ė (N/m): the damping force's dependence on the configuration."""
        _, Pv, _ = self._strains(e)
        vdot = self._pc.points(self._nodal(edot))
        rate = ein("eqsai,eqai->eqs", Pv, vdot)
        Pvdot = self._apply_P(vdot)
        H = self._hessian(Pv, self.eta * self.C, self.eta * rate @ self.C, Pvdot)
        return self._pc.tangent(H)
