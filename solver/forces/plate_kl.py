"""Kirchhoff–Love forces of the thin ANCF plate (r, r_x, r_y, r_xy per node): the exact nonlinear
model and the simplified constant-matrix model (the plate analogue of thesis §4.6).

Exact model (``PlateKL``). The mid-surface ``r(x, y)`` of an element has the covariant base
vectors ``a_1 = r_x``, ``a_2 = r_y`` and the unit normal ``n = a_1×a_2/|a_1×a_2|``. With capitals
for the reference configuration (which may be curved and need not be parameterised by arc length):

    ε_ab = ½ (a_a·a_b − A_ab)                 (membrane Green–Lagrange strain, covariant)
    κ_ab = r_,ab·n − R_,ab·N                  (change of curvature)
    U = ½ ∫ [h ε:ℍ:ε + h³/12 κ:ℍ:κ] dA,   dA = √det A dx dy,
    ℍ^abcd = E/(1−ν²) [ν A^ab A^cd + ½(1−ν)(A^ac A^bd + A^ad A^bc)]

(``A^ab`` the inverse of the reference metric: the plane-stress isotropic law written in the
reference's convected coordinates, Kiendl et al. 2009, CMAME 198:3902, Eq. 9–15; Ciarlet,
*Mathematical Elasticity III*, ch. 4). The reference is stress free by construction. The energy is
integrated with an n×n Gauss rule per element (default 4×4, exact for the linearised stiffness of
a flat affine element), vectorised over (elements, points); forces and the analytic tangent come
from the point gradients/Hessians with respect to ``y = (r_x, r_y, r_xx, r_yy, r_xy)``.

Simplified model (``SimplifiedPlate``). For a *flat*, affinely parameterised reference (R_,ab = 0)
and small strain, the curvature is replaced by the second derivatives themselves (``|r_xx|`` in
thesis Eq. 4.14) and the membrane strain by its element average (Eq. 4.12):

    Q = −(K_m(ε̄) + K_b) e,   K_b = h³/12 ∫ Σ_IJ C_IJ S_,I S_,Jᵀ dA ⊗ I₃   (constant),
    ε̄_ab = (eᵀ S_ab e − e0ᵀ S_ab e0) / (2 A_el),   S_ab = ∫ sym(S_,a S_,bᵀ) dA ⊗ I₃   (constant),

with I, J over (xx, yy, xy) and ``C`` the Voigt form of ℍ. Both parts are invariant under rigid
motions (constant matrices ⊗ I₃ and ``K_b e0 = 0`` for a flat reference), so rigid motion gives zero
force. Validity: flat reference, strains small (|ε| ≪ 1) and nearly constant over an element (the
membrane force uses the element-average strain), curvature radii large against the thickness;
rotations may be large. The bending energy penalises the whole vector r_,ab (also its tangential
part, a second-order strain gradient), which is why the strain must stay small.
"""

from __future__ import annotations

import numpy as np

from solver.errors import SolverError
from solver.forces.base import ElasticForce, Material, PointContraction, ein
from solver.kinematics import skew
from solver.quadrature import tensor_rule

__all__ = ["PlateKL", "SimplifiedPlate", "plane_stress_voigt", "plate_points"]

# Voigt index pairs (11, 22, 12) and the multiplicity of each in the symmetric double sum
_PAIRS = ((0, 0), (1, 1), (0, 1))
_MULT = np.array([1.0, 1.0, 2.0])
_IDX = (np.array([0, 1, 0]), np.array([0, 1, 1]))  # (11, 22, 12) entries of a 2×2 metric
#: Relative size of |R_,ab|·size/|R_,a| above which SimplifiedPlate counts a reference as curved.
FLAT_TOL = 1e-8


def plane_stress_voigt(A: np.ndarray, nu: float) -> np.ndarray:
    """Voigt matrix ``C (..., 3, 3)`` with ``ε:ℍ:ε = vᵀ C v`` for ``v = (ε11, ε22, ε12)``.

    Parameters
    ----------
    A : ndarray, shape (..., 2, 2)
        Covariant reference metric (dimensionless for gradients of unit size).
    nu : float
        Poisson ratio.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``m_I m_J ℍ^{P_I P_J}`` of the law without its factor E/(1−ν²).
    """
    det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    Ai = np.empty_like(A)
    Ai[..., 0, 0], Ai[..., 1, 1] = A[..., 1, 1] / det, A[..., 0, 0] / det
    Ai[..., 0, 1] = Ai[..., 1, 0] = -A[..., 0, 1] / det
    C = np.empty(A.shape[:-2] + (3, 3))
    for I, (a, b) in enumerate(_PAIRS):
        for J, (c, d) in enumerate(_PAIRS):
            H = nu * Ai[..., a, b] * Ai[..., c, d] + 0.5 * (1 - nu) * (
                Ai[..., a, c] * Ai[..., b, d] + Ai[..., a, d] * Ai[..., b, c])
            C[..., I, J] = _MULT[I] * _MULT[J] * H
    return C


def plate_points(element, size: np.ndarray, n_gauss: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``G (n_el, n², 5, n_shape)`` mapping nodal vectors to (r_x, r_y, r_xx, r_yy, r_xy) at
    an n×n Gauss rule, and the parameter-area weights ``w (n_el, n²)`` in m²."""
    p, wq = tensor_rule(n_gauss, n_gauss)
    x = np.zeros((size.shape[0], p.shape[0], 3))
    x[..., :2] = p[None] * size[:, None, :]
    d1 = element.shape_derivatives(x, size, 1)
    d2 = element.shape_derivatives(x, size, 2)
    G = np.stack([d1[:, :, 0], d1[:, :, 1], d2[:, :, 0, 0], d2[:, :, 1, 1], d2[:, :, 0, 1]], 2)
    return G, np.prod(size, axis=1)[:, None] * wq[None]


def _membrane_constants() -> np.ndarray:
    """Constant Hessians of (ε11, ε22, ε12) w.r.t. y, shape (3, 5, 3, 5, 3)."""
    I3 = np.eye(3)
    H = np.zeros((3, 5, 3, 5, 3))
    H[0, 0, :, 0, :] = I3
    H[1, 1, :, 1, :] = I3
    H[2, 0, :, 1, :] = H[2, 1, :, 0, :] = 0.5 * I3
    return H


class PlateKL(ElasticForce):
    """Exact nonlinear Kirchhoff–Love forces of the thin ANCF plate (see the module docstring).

    Parameters
    ----------
    element : Plate
        The ``plate`` element type; its ``thickness`` h (m) is the plate thickness.
    size : ndarray, shape (n_el, 2)
        Element sides (a, b) in m.
    e0 : ndarray, shape (n_el, 48)
        Reference (stress-free) coordinates, possibly curved.
    material : Material
        E (Pa), ν.
    section : None
        Accepted for the common force-model signature; plates carry their thickness.
    n_gauss : int
        Gauss points per direction (default 4).
    """

    accepts = ("plate",)

    def __init__(self, element, size, e0, material: Material, section=None,
                 n_gauss: int = 4) -> None:
        super().__init__(element, size, e0)
        h = float(element.thickness)
        k = material.E / (1.0 - material.nu**2)
        self.k_m, self.k_b = k * h, k * h**3 / 12.0
        G, w = plate_points(element, self.size, n_gauss)
        pc = PointContraction(G, w, 3)
        y0 = pc.points(self._nodal(e0))
        A = ein("eqai,eqbi->eqab", y0[:, :, :2], y0[:, :, :2])
        det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] ** 2
        if np.any(~(det > 0)):
            bad = int(np.argwhere(~(det > 0))[0, 0])
            raise SolverError(f"PlateKL: element {bad} has a degenerate reference (r_x ∥ r_y)")
        self.w = w * np.sqrt(det)  # reference area weights dA (m²)
        self._pc = PointContraction(G, self.w, 3)
        self._G = np.ascontiguousarray(G)
        ne, nq, na, ns = G.shape
        self._GwT = np.ascontiguousarray(
            (G * self.w[:, :, None, None]).reshape(ne, nq * na, ns).transpose(0, 2, 1))
        self.A = A[..., _IDX[0], _IDX[1]]  # reference (A11, A22, A12)
        self.C = plane_stress_voigt(A, material.nu)
        self.B = self._curvature(y0)[0]
        self._Hm = _membrane_constants()

    # -- point quantities --------------------------------------------------------------------------
    def _strains(self, y):
        a1, a2 = y[:, :, 0], y[:, :, 1]
        v = np.stack([(a1 * a1).sum(-1), (a2 * a2).sum(-1), (a1 * a2).sum(-1)], -1)
        return 0.5 * (v - self.A)

    @staticmethod
    def _curvature(y):
        """``b_I = r_,I·n`` (n_el, n_qp, 3) and (m = a1×a2, |m|, n)."""
        m = np.cross(y[:, :, 0], y[:, :, 1])
        s = np.sqrt((m * m).sum(-1))
        n = m / s[..., None]
        return ein("eqIi,eqi->eqI", y[:, :, 2:], n), (m, s, n)

    def _derivatives(self, y, hessian: bool):
        """``(W, g, H)`` per point: energy density per dA, ∂W/∂y (n_el, n_qp, 5, 3) and
        ∂²W/∂y² (n_el, n_qp, 5, 3, 5, 3) or None."""
        a1, a2, c = y[:, :, 0], y[:, :, 1], y[:, :, 2:]
        eps = self._strains(y)
        b, (m, s, n) = self._curvature(y)
        kap = b - self.B
        sm = self.k_m * ein("eqIJ,eqJ->eqI", self.C, eps)
        sb = self.k_b * ein("eqIJ,eqJ->eqI", self.C, kap)
        W = 0.5 * ((sm * eps).sum(-1) + (sb * kap).sum(-1))
        ne, nq = eps.shape[:2]
        # ∂ε_I/∂y and ∂b_I/∂y as rows (n_el, n_qp, 3, 5, 3)
        De = np.zeros((ne, nq, 3, 5, 3))
        De[:, :, 0, 0], De[:, :, 1, 1] = a1, a2
        De[:, :, 2, 0], De[:, :, 2, 1] = 0.5 * a2, 0.5 * a1
        p = (c - b[..., None] * n[:, :, None]) / s[..., None, None]  # ∂b_I/∂m
        Db = np.zeros((ne, nq, 3, 5, 3))
        Db[:, :, :, 0] = np.cross(a2[:, :, None], p)
        Db[:, :, :, 1] = np.cross(p, a1[:, :, None])
        for I in range(3):
            Db[:, :, I, 2 + I] = n
        g = ein("eqI,eqIai->eqai", sm, De) + ein("eqI,eqIai->eqai", sb, Db)
        if not hessian:
            return W, g, None
        De2, Db2 = De.reshape(ne, nq, 3, 15), Db.reshape(ne, nq, 3, 15)
        H = ein("eqIa,eqIJ,eqJb->eqab", De2, self.k_m * self.C, De2)
        H += ein("eqIa,eqIJ,eqJb->eqab", Db2, self.k_b * self.C, Db2)
        H += ein("eqI,Iab->eqab", sm, self._Hm.reshape(3, 15, 15))
        H += self._bending_second(a1, a2, c, b, s, n, sb).reshape(ne, nq, 15, 15)
        return W, g, H.reshape(ne, nq, 5, 3, 5, 3)

    @staticmethod
    def _bending_second(a1, a2, c, b, s, n, t):
        """``Σ_I t_I ∂²b_I/∂y²`` (n_el, n_qp, 5, 3, 5, 3) for ``b_I = c_I·m/|m|``, m = a1×a2.

        With ``ĉ = Σ t_I c_I``, ``β = Σ t_I b_I``, ``p̂ = (ĉ − β n)/|m|``:
        ``∂²/∂m² = −(ĉ nᵀ + n ĉᵀ + β I − 3β n nᵀ)/|m|²``, ``∂²/∂c_I∂m = t_I (I − n nᵀ)/|m|`` and
        the bilinear ``m(a1, a2)`` adds ``p̂·(δa1×Δa2 + Δa1×δa2)``.
        """
        ne, nq = s.shape
        ch = ein("eqI,eqIi->eqi", t, c)
        beta = (t * b).sum(-1)
        s2 = (s * s)[..., None, None]
        nn = n[..., :, None] * n[..., None, :]
        Hmm = -(ch[..., :, None] * n[..., None, :] + n[..., :, None] * ch[..., None, :]
                + beta[..., None, None] * (np.eye(3) - 3.0 * nn)) / s2
        Jm = np.concatenate([-skew(a2), skew(a1)], axis=-1)  # ∂m/∂(a1, a2), (.., 3, 6)
        out = np.zeros((ne, nq, 5, 3, 5, 3))
        aa = np.matmul(np.swapaxes(Jm, -1, -2), np.matmul(Hmm, Jm))
        ph = (ch - beta[..., None] * n) / s[..., None]
        Sp = skew(ph)
        aa[..., :3, 3:] -= Sp
        aa[..., 3:, :3] += Sp
        out[:, :, :2, :, :2, :] = aa.reshape(ne, nq, 2, 3, 2, 3)
        P = (np.eye(3) - nn) / s[..., None, None]
        PJ = np.matmul(P, Jm).reshape(ne, nq, 3, 2, 3)  # (c comp, a index, a comp)
        cross = t[..., :, None, None, None] * PJ[:, :, None]  # (.., I, i, a, j)
        out[:, :, 2:, :, :2, :] = cross
        out[:, :, :2, :, 2:, :] = cross.transpose(0, 1, 4, 5, 2, 3)
        return out

    # -- ElasticForce interface --------------------------------------------------------------------
    def strains(self, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Membrane strains ``ε`` and curvature changes ``κ`` (11, 22, 12) at the Gauss points,
        each ``(n_el, n_qp, 3)`` (dimensionless, 1/m), in the element's convected coordinates."""
        y = self._pc.points(self._nodal(e))
        return self._strains(y), self._curvature(y)[0] - self.B

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy per element ``(n_el,)`` (J)."""
        W = self._derivatives(self._pc.points(self._nodal(e)), False)[0]
        return (self.w * W).sum(-1)

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∂U/∂e``, ``(n_el, 48)`` (N)."""
        return self._pc.force(self._derivatives(self._pc.points(self._nodal(e)), False)[1])

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = ∂²U/∂e²``, ``(n_el, 48, 48)`` (N/m)."""
        H = self._derivatives(self._pc.points(self._nodal(e)), True)[2]
        return self._contract(H)

    def _contract(self, H: np.ndarray) -> np.ndarray:
        """``K = Σ_q w (G⊗I)ᵀ H (G⊗I)`` in two small products instead of one Kronecker product.

        ``Y = H G`` over the second point-vector index (per point: 45×5 @ 5×16), then
        ``K = (wG)ᵀ Y`` over (point, first index): the Kronecker form's one 48×(16·15)×48 product
        per element starts OpenBLAS threads, which on a loaded 2-core machine cost 25–40 ms per
        call against ≈1–3 ms here (measured, 1–16 elements).
        """
        ne, nq, na, ns = self._G.shape
        Y = np.matmul(H.transpose(0, 1, 2, 3, 5, 4).reshape(ne, nq, na * 9, na), self._G)
        K = np.matmul(self._GwT, Y.reshape(ne, nq * na, 9 * ns))
        return K.reshape(ne, ns, 3, 3, ns).transpose(0, 1, 2, 4, 3).reshape(ne, 3 * ns, 3 * ns)



class SimplifiedPlate(ElasticForce):
    """Constant-matrix plate forces for small strain (the plate analogue of thesis §4.6).

    ``Q = −(K_m(ε̄) + K_b) e`` with the constant bending matrix ``K_b`` and the constant membrane
    matrices ``S_ab`` (see the module docstring); valid for a flat, affinely parameterised
    reference, small and nearly element-wise constant strain, large rotations allowed.

    Parameters
    ----------
    element, size, e0, material, section, n_gauss
        As :class:`PlateKL`; curved references are refused.
    """

    accepts = ("plate",)

    def __init__(self, element, size, e0, material: Material, section=None,
                 n_gauss: int = 4) -> None:
        super().__init__(element, size, e0)
        h = float(element.thickness)
        k = material.E / (1.0 - material.nu**2)
        self.k_m, self.k_b = k * h, k * h**3 / 12.0
        G, w = plate_points(element, self.size, n_gauss)
        y0 = ein("eqak,eki->eqai", G, self._nodal(e0))
        A = ein("eqai,eqbi->eqab", y0[:, :, :2], y0[:, :, :2])
        curv = np.linalg.norm(y0[:, :, 2:], axis=-1).max(axis=(1, 2))
        scale = np.linalg.norm(y0[:, :, :2], axis=-1).max(axis=(1, 2)) / self.size.max(axis=1)
        bad = np.flatnonzero(curv > FLAT_TOL * scale)
        if bad.size:
            raise SolverError(
                f"SimplifiedPlate: element {int(bad[0])} has a curved (or not affinely "
                "parameterised) reference; use PlateKL ('plate-kl') for curved plates")
        C = plane_stress_voigt(A[:, 0], material.nu)  # constant over a flat affine element
        self.C = C
        wa = w * np.sqrt(A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] ** 2)
        self.area = wa.sum(-1)
        S1, S2 = G[:, :, 0], G[:, :, 1]
        Sab = [ein("eq,eqk,eql->ekl", wa, S1, S1), ein("eq,eqk,eql->ekl", wa, S2, S2)]
        s12 = ein("eq,eqk,eql->ekl", wa, S1, S2)
        Sab.append(0.5 * (s12 + np.swapaxes(s12, 1, 2)))
        self.S = np.stack(Sab, 1)  # (n_el, 3, n_shape, n_shape)
        Gb = G[:, :, 2:]
        self.Kb = self.k_b * ein("eq,eqIk,eIJ,eqJl->ekl", wa, Gb, C, Gb)
        E0 = self._nodal(e0)
        self.ref = ein("eki,eIkl,eli->eI", E0, self.S, E0)

    def _mean_strain(self, E):
        SE = np.matmul(self.S, E[:, None])  # (n_el, 3, n_shape, 3)
        eps = ((E[:, None] * SE).sum(axis=(2, 3)) - self.ref) / (2 * self.area[:, None])
        return eps, SE

    def energy(self, e: np.ndarray) -> np.ndarray:
        """``U = ½ k_m A_el ε̄ᵀCε̄ + ½ eᵀ K_b e`` per element (J)."""
        E = self._nodal(e)
        eps, _ = self._mean_strain(E)
        Um = 0.5 * self.k_m * self.area * ein("eI,eIJ,eJ->e", eps, self.C, eps)
        return Um + 0.5 * ein("eki,ekl,eli->e", E, self.Kb, E)

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −(k_m Σ_I (Cε̄)_I S_I + K_b) e``, ``(n_el, 48)`` (N)."""
        E = self._nodal(e)
        eps, SE = self._mean_strain(E)
        s = self.k_m * ein("eIJ,eJ->eI", self.C, eps)
        Q = ein("eI,eIki->eki", s, SE) + np.matmul(self.Kb, E)
        return -Q.reshape(self.n_el, -1)

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = (k_m Σ (Cε̄)_I S_I + K_b) ⊗ I + (k_m/A) Σ C_IJ (S_I e)(S_J e)ᵀ`` (N/m)."""
        E = self._nodal(e)
        eps, SE = self._mean_strain(E)
        s = self.k_m * ein("eIJ,eJ->eI", self.C, eps)
        scalar = ein("eI,eIkl->ekl", s, self.S) + self.Kb
        v = SE.reshape(self.n_el, 3, -1)
        K = ein("eIa,eIJ,eJb->eab", v, (self.k_m / self.area)[:, None, None] * self.C, v)
        ns, idx = E.shape[1], np.arange(3)
        K.reshape(self.n_el, ns, 3, ns, 3)[:, :, idx, :, idx] += scalar
        return K
