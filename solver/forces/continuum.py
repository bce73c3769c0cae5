"""Continuum-mechanics elastic forces of fully parameterised ANCF beams (thesis Eq. 5.1–5.3).

Deformation gradient ``F = J J0⁻¹`` (``J = ∂r/∂x``, ``J0 = ∂X/∂x`` of the reference, so curved,
non-arc-length references are stress free), Green–Lagrange strain ``E = ½(FᵀF − I)``, second
Piola–Kirchhoff stress ``S`` from a hyperelastic law, and

    Q_k = −∫_V F S ∇_X S_k dV,
    K_{ki,lj} = ∫_V [δ_ij ∇S_k·S·∇S_l + (F_iI ∂_J S_k) 𝒞_IJKL (F_jK ∂_L S_l)] dV.

Laws: St Venant–Kirchhoff (``S = λ tr E I + 2μE + γ diag E``, the γ term carries the Poisson-locking
split) and the penalised incompressible Neo-Hookean law of thesis §3.4 (``W = μ/2(J^{-2/d} tr C − d)
+ k/2 (J − 1)²``). The Poisson-locking remedy splits D = D₀ + D_ν and integrates D_ν (the λ part) on
the centre line only (Chrono 3243 / Nachbagauer's enhanced continuum mechanics).

The kernels are compiled (numba, :mod:`solver._jit`), one loop over elements and points per point
set; at each point the Hessian of the density w.r.t. the point vectors (the rows of Fᵗ,
``Fᵗ[I, i] = F_iI``) is ``H[(J,i),(L,j)] = δ_ij S_JL + Σ_IK F_iI 𝒞_IJKL F_jK``, written in closed
form for both laws (St VK: λ, μ, γ products of F; Neo-Hookean: the low-rank form of 𝒞 in C⁻¹).
"""

from __future__ import annotations

import numpy as np

from solver._jit import njit
from solver.errors import DivergenceError, SolverError
from solver.forces._contract import add_force, add_tangent, point_vectors, store_tangent
from solver.forces.base import ElasticForce, Material
from solver.quadrature import gauss_legendre, tensor_rule

__all__ = ["Continuum", "RULES"]

#: Named Gauss rules (axial × section points per direction) for 3-D and planar beams.
RULES = {
    "full": {3: (5, 3, 3), 2: (5, 3)},
    "522": {3: (5, 2, 2), 2: (5, 2)},
    "422": {3: (4, 2, 2), 2: (4, 2)},
}


#: Law codes of the compiled kernels; parameters ``(λ, μ, γ)`` or ``(μ, k, 0)`` (Pa).
STVK, NEO_HOOKEAN = 0, 1
_INVERTED = "NeoHookean: inverted element (det F <= 0) at a Gauss point"


# -- compiled point functions (Fᵗ[I, i] = F_iI: the point vectors are the rows of Fᵗ) ---------
@njit(inline="always")
def _gram(A, B, out):
    """``out[I, J] = Σ_i A[I, i] B[J, i]`` (``C = FᵀF`` for A = B = Fᵗ, ``FᵀḞ`` for B = Ḟᵗ)."""
    d = A.shape[0]
    for I in range(d):
        for J in range(d):
            s = 0.0
            for i in range(d):
                s += A[I, i] * B[J, i]
            out[I, J] = s


@njit(inline="always")
def _det_inv(A, inv):
    """``det A`` and, by the adjugate, ``A⁻¹`` into ``inv`` (d = 2, 3; the caller checks
    det > 0 before using the inverse)."""
    if A.shape[0] == 2:
        det = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
        inv[0, 0], inv[1, 1] = A[1, 1] / det, A[0, 0] / det
        inv[0, 1], inv[1, 0] = -A[0, 1] / det, -A[1, 0] / det
        return det
    for i in range(3):  # cofactors: adj[j, i] = A[i1, j1] A[i2, j2] − A[i1, j2] A[i2, j1]
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            inv[j, i] = A[i1, j1] * A[i2, j2] - A[i1, j2] * A[i2, j1]
    det = A[0, 0] * inv[0, 0] + A[0, 1] * inv[1, 0] + A[0, 2] * inv[2, 0]
    for i in range(3):
        for j in range(3):
            inv[i, j] /= det
    return det


@njit(inline="always")
def _det(A):
    """Determinant of a 2×2 or 3×3 matrix (cofactor expansion)."""
    if A.shape[0] == 2:
        return A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return (A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1])
            - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
            + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]))


@njit(inline="always")
def _stress(law, par, Cg, S, Ci, low):
    """Second Piola–Kirchhoff stress ``S`` of ``C = Cg`` and the energy density W; Neo-Hookean:
    also ``C⁻¹`` and the low-rank tangent scalars ``low = (α, β, γ)``. Returns (W, ok)."""
    d = Cg.shape[0]
    tr = 0.0
    for I in range(d):
        tr += Cg[I, I]
    if law == STVK:
        lam, mu, gam = par[0], par[1], par[2]
        trE = 0.5 * (tr - d)
        W = 0.5 * lam * trE * trE
        for I in range(d):
            for J in range(d):
                EIJ = 0.5 * (Cg[I, J] - (1.0 if I == J else 0.0))
                S[I, J] = 2 * mu * EIJ
                W += mu * EIJ * EIJ
            EII = 0.5 * (Cg[I, I] - 1.0)
            S[I, I] += lam * trE + gam * EII
            W += 0.5 * gam * EII * EII
        return W, True
    mu, k = par[0], par[1]
    detC = _det_inv(Cg, Ci)
    if not detC > 0:
        return 0.0, False
    J = np.sqrt(detC)
    a = J ** (-2.0 / d)
    for I in range(d):
        for K in range(d):
            S[I, K] = (mu * a * ((1.0 if I == K else 0.0) - tr / d * Ci[I, K])
                       + k * J * (J - 1) * Ci[I, K])
    low[0] = -2 * mu * a / d
    low[1] = 2 * mu * a * tr / d**2 + k * (2 * J - 1) * J
    low[2] = 2 * mu * a * tr / d - 2 * k * J * (J - 1)
    return 0.5 * mu * (a * tr - d) + 0.5 * k * (J - 1) ** 2, True


@njit(inline="always")
def _viscous_stress(Ft, Fdt, eta_v, eta_d, L, Sv):
    """``S_v = η_vol tr Ė I + 2 η_dev Ė``, ``Ė = sym(FᵀḞ)``; ``L`` is scratch."""
    d = Ft.shape[0]
    _gram(Ft, Fdt, L)
    tr = 0.0
    for I in range(d):
        tr += L[I, I]
    for I in range(d):
        for J in range(d):
            Sv[I, J] = eta_d * (L[I, J] + L[J, I])
        Sv[I, I] += eta_v * tr


@njit(inline="always")
def _stress_grad(S, Ft, g):
    """``g[J·d + i] = (F S)_iJ = Σ_I S[J, I] Fᵗ[I, i]``."""
    d = Ft.shape[0]
    for J in range(d):
        for i in range(d):
            s = 0.0
            for I in range(d):
                s += S[J, I] * Ft[I, i]
            g[J * d + i] = s


@njit(inline="always")
def _stvk_pair(A, B, lam, mu, gam, H):
    """``H[(J,i),(L,j)] += λ A_Ji B_Lj + μ(A_Li B_Jj + δ_JL Σ_I A_Ii B_Ij) + γ δ_JL A_Ji B_Jj``
    (the St VK material term for A = B = Fᵗ; the mixed (F, Ḟ) pair of the damping stiffness)."""
    d = A.shape[0]
    for J in range(d):
        for i in range(d):
            for L in range(d):
                for j in range(d):
                    h = lam * A[J, i] * B[L, j] + mu * A[L, i] * B[J, j]
                    if J == L:
                        s = 0.0
                        for I in range(d):
                            s += A[I, i] * B[I, j]
                        h += mu * s + gam * A[J, i] * B[J, j]
                    H[J * d + i, L * d + j] += h


@njit(inline="always")
def _neo_hookean_material(Ft, Ci, low, Bt, H):
    """``H += A:𝒞:A`` for ``𝒞 = α(I⊗C⁻¹ + C⁻¹⊗I) + β C⁻¹⊗C⁻¹ + γ 𝕀_{C⁻¹}`` without forming 𝒞;
    ``Bt[J, i] = (F C⁻¹)_iJ`` is scratch."""
    d = Ft.shape[0]
    al, be, ga = low[0], low[1], 0.5 * low[2]
    for J in range(d):
        for i in range(d):
            s = 0.0
            for I in range(d):
                s += Ci[J, I] * Ft[I, i]
            Bt[J, i] = s
    for i in range(d):
        for j in range(d):
            X = 0.0  # (F C⁻¹ Fᵀ)_ij
            for J in range(d):
                X += Ft[J, i] * Bt[J, j]
            for J in range(d):
                for L in range(d):
                    H[J * d + i, L * d + j] += (
                        al * (Ft[J, i] * Bt[L, j] + Bt[J, i] * Ft[L, j])
                        + be * Bt[J, i] * Bt[L, j]
                        + ga * (X * Ci[J, L] + Bt[L, i] * Bt[J, j]))


@njit(inline="always")
def _add_geometric(S, H):
    """``H[(J,i),(L,i)] += S[J, L]`` (the δ_ij ∇S_k·S·∇S_l term)."""
    d = S.shape[0]
    for J in range(d):
        for L in range(d):
            for i in range(d):
                H[J * d + i, L * d + i] += S[J, L]


# -- compiled element kernels (one point set per call; results are added to the outputs) -------
@njit
def _cm_forces(D, wt, E, Ed, law, par, eta_v, eta_d, damping, Q):
    """Add ``−∫ F S ∇S dV`` (``damping`` False) or ``−∫ F S_v ∇S dV`` to ``Q``; False when a
    Neo-Hookean point is inverted."""
    ne, nq, d, _ = D.shape
    Ft, Fdt, Cg = np.empty((d, d)), np.empty((d, d)), np.empty((d, d))
    S, Ci, low, g = np.empty((d, d)), np.empty((d, d)), np.empty(3), np.empty(d * d)
    for e in range(ne):
        for q in range(nq):
            point_vectors(D, E, e, q, Ft)
            if damping:
                point_vectors(D, Ed, e, q, Fdt)
                _viscous_stress(Ft, Fdt, eta_v, eta_d, Cg, S)
            else:
                if law == NEO_HOOKEAN and not _det(Ft) > 0:
                    return False
                _gram(Ft, Ft, Cg)
                if not _stress(law, par, Cg, S, Ci, low)[1]:
                    return False
            _stress_grad(S, Ft, g)
            add_force(Q, e, D, q, wt[e, q], g)
    return True


@njit
def _cm_tangent(D, wt, E, law, par, K):
    """Add the elastic tangent ``∫ [δ_ij ∇S_k·S·∇S_l + (F∇S):𝒞:(F∇S)] dV`` to ``K``; False when
    a Neo-Hookean point is inverted."""
    ne, nq, d, ns = D.shape
    m = d * d
    Ft, Cg, S, Ci, Bt = (np.empty((d, d)), np.empty((d, d)), np.empty((d, d)),
                         np.empty((d, d)), np.empty((d, d)))
    low, H, X = np.empty(3), np.empty((m, m)), np.empty((m, ns * d))
    PK = np.zeros((ns * d, ns * d))  # element scratch
    for e in range(ne):
        for q in range(nq):
            point_vectors(D, E, e, q, Ft)
            if law == NEO_HOOKEAN and not _det(Ft) > 0:
                return False
            _gram(Ft, Ft, Cg)
            if not _stress(law, par, Cg, S, Ci, low)[1]:
                return False
            H[:] = 0.0
            if law == STVK:
                _stvk_pair(Ft, Ft, par[0], par[1], par[2], H)
            else:
                _neo_hookean_material(Ft, Ci, low, Bt, H)
            _add_geometric(S, H)
            add_tangent(PK, D, e, q, wt[e, q], H, X)
        store_tangent(K, e, PK, d)
    return True


@njit
def _cm_damping_tangents(D, wt, E, Ed, eta_v, eta_d, want, C, Kd):
    """Add the damping matrix ``∫ (F∇S):𝒞_v:(F∇S) dV`` (``want`` bit 1) to ``C`` and the damping
    stiffness ``δ_ij ∇S_k·S_v·∇S_l + (F∇S):𝒞_v:(Ḟ∇S)`` (bit 2) to ``Kd``."""
    ne, nq, d, ns = D.shape
    m = d * d
    Ft, Fdt, L, Sv = np.empty((d, d)), np.empty((d, d)), np.empty((d, d)), np.empty((d, d))
    H, X = np.empty((m, m)), np.empty((m, ns * d))
    PC, PKd = np.zeros((ns * d, ns * d)), np.zeros((ns * d, ns * d))  # element scratch
    for e in range(ne):
        for q in range(nq):
            point_vectors(D, E, e, q, Ft)
            if want & 1:
                H[:] = 0.0
                _stvk_pair(Ft, Ft, eta_v, eta_d, 0.0, H)
                add_tangent(PC, D, e, q, wt[e, q], H, X)
            if want & 2:
                point_vectors(D, Ed, e, q, Fdt)
                _viscous_stress(Ft, Fdt, eta_v, eta_d, L, Sv)
                H[:] = 0.0
                _stvk_pair(Ft, Fdt, eta_v, eta_d, 0.0, H)
                _add_geometric(Sv, H)
                add_tangent(PKd, D, e, q, wt[e, q], H, X)
        if want & 1:
            store_tangent(C, e, PC, d)
        if want & 2:
            store_tangent(Kd, e, PKd, d)


@njit
def _cm_energy(D, wt, E, law, par, U):
    """Add ``∫ W dV`` per element to ``U (n_el,)``; False when det C <= 0 somewhere."""
    ne, nq, d, _ = D.shape
    Ft, Cg, S, Ci, low = (np.empty((d, d)), np.empty((d, d)), np.empty((d, d)),
                          np.empty((d, d)), np.empty(3))
    for e in range(ne):
        for q in range(nq):
            point_vectors(D, E, e, q, Ft)
            _gram(Ft, Ft, Cg)
            W, ok = _stress(law, par, Cg, S, Ci, low)
            if not ok:
                return False
            U[e] += wt[e, q] * W
    return True


def _refuse_inverted(ok: bool) -> None:
    """A Neo-Hookean point with det F <= 0 (or det C <= 0) is a state error, not an input error:
    the integrators halve the step on DivergenceError. (C = FᵀF alone cannot tell an inverted
    point from its mirror image; det F can.)"""
    if not ok:
        raise DivergenceError(_INVERTED)


def _section_extent(section) -> tuple[float, float]:
    """Rectangle (height along y, width along z) of the section, or the equivalent one from A, I."""
    h = section.height
    if h is None:
        h = float(np.sqrt(12 * section.iz / section.area))
    w = section.width if section.width is not None else section.area / h
    return h, w


class Continuum(ElasticForce):
    """Continuum-mechanics forces for ``beam2d`` / ``beam3d`` / planar ``cubiclinear`` elements.

    Parameters
    ----------
    element, size, e0
        Element type, lengths ``(n_el,)`` (m), reference coordinates ``(n_el, n_coords)``.
    material : Material
        E, ν (St VK) or μ, k (Neo-Hookean, ``Material.neo_hookean(d)``: by default the St VK
        law's small-strain response in d = 2 and 3).
    section : Section
        Rectangle height (y) × width (z); planar elements use the width as thickness (plane stress).
    rule : str or tuple of int
        ``"full"`` (5×3×3 / 5×3), ``"522"``, ``"422"`` or explicit points per direction.
    law : {"stvk", "neo-hookean"}
    poisson_fix : bool
        Integrate the λ (Poisson) part of the St VK law on the centre line only.
    damping : (float, float)
        Kelvin–Voigt viscosities (η_vol, η_dev) in Pa·s: viscous stress
        ``S_v = η_vol tr(Ė) I + 2 η_dev Ė`` added to S (thesis §3.4 dilatation / deviatoric factors
        in this linear form), Ė = sym(FᵀḞ).
    """

    accepts = ("beam2d", "beam3d", "cubiclinear")

    def __init__(self, element, size, e0, material: Material, section=None, rule="full",
                 law: str = "stvk", poisson_fix: bool = False,
                 damping: tuple[float, float] = (0.0, 0.0)) -> None:
        super().__init__(element, size, e0)
        if not element.fully_parameterised:
            raise SolverError(f"Continuum: element type {element.name!r} (dim {element.dim}) is "
                              "gradient deficient; continuum mechanics needs all gradients")
        if len(damping) != 2 or min(damping) < 0:
            raise SolverError(f"Continuum: damping must be (η_vol, η_dev) >= 0, got {damping}")
        self.eta = (float(damping[0]), float(damping[1]))  # (η_vol, η_dev) Pa·s
        section = element.section if section is None else section
        if isinstance(rule, str) and rule not in RULES:
            raise SolverError(f"Continuum: unknown rule {rule!r}, expected one of {sorted(RULES)}")
        orders = RULES[rule][self.d] if isinstance(rule, str) else tuple(int(n) for n in rule)
        if len(orders) != self.d or min(orders) < 1:
            raise SolverError(f"Continuum: rule {rule!r} needs {self.d} positive point counts")
        h, w = _section_extent(section)
        mu, lam = material.G, material.lame(self.d)
        if law == "stvk" and poisson_fix:
            E = material.E
            main, centre = (STVK, (0.0, mu, E - 2 * mu)), (STVK, (lam, 0.0, 2 * mu - E))
        elif law == "stvk":
            main, centre = (STVK, (lam, mu, 0.0)), None
        elif law == "neo-hookean":
            main, centre = (NEO_HOOKEAN, (*material.neo_hookean(self.d), 0.0)), None
        else:
            raise SolverError(f"Continuum: unknown law {law!r} (use 'stvk' or 'neo-hookean')")
        pts, wq = tensor_rule(*orders)
        self.sets = [self._set(pts, wq, h, w, main)]
        if centre is not None:
            xi, wx = gauss_legendre(orders[0])
            cpts = np.zeros((xi.size, self.d))
            cpts[:, 0], cpts[:, 1:] = xi, 0.5
            self.sets.append(self._set(cpts, wx, h, w, centre))

    def _set(self, pts, wq, h, w, law):
        """∇_X S ``D (n_el, n_qp, d, n_shape)``, dV weights ``(n_el, n_qp)`` and the law
        ``(code, params (3,))`` of one point set."""
        d = self.d
        x = np.zeros((self.n_el, pts.shape[0], 3))
        x[..., 0] = self.size[:, None] * pts[None, :, 0]
        x[..., 1] = h * (pts[None, :, 1] - 0.5)
        if d == 3:
            x[..., 2] = w * (pts[None, :, 2] - 0.5)
        dS = self.element.shape_derivatives(x, self.size, 1)[:, :, :d]
        J0 = np.einsum("eki,eqak->eqia", self._nodal(self.e0), dS)
        det = np.linalg.det(J0)
        if np.any(det <= 0):
            bad = int(np.argwhere(det <= 0)[0, 0])
            raise SolverError(f"Continuum: element {bad} has a degenerate reference (det J0 <= 0)")
        D = np.ascontiguousarray(np.einsum("eqai,eqak->eqik", np.linalg.inv(J0), dS))
        wt = det * (self.size[:, None] * h * w * wq[None])
        return D, wt, (law[0], np.array(law[1], dtype=float))

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy per element ``(n_el,)`` (J)."""
        U = np.zeros(self.n_el)
        E = self._nodal(e)
        for D, wt, (law, par) in self.sets:
            _refuse_inverted(_cm_energy(D, wt, E, law, par, U))
        return U

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∫ F S ∇S dV``, ``(n_el, n_coords)`` (N)."""
        Q = np.zeros((self.n_el, self.element.n_coords))
        E = self._nodal(e)
        for D, wt, (law, par) in self.sets:
            _refuse_inverted(_cm_forces(D, wt, E, E, law, par, 0.0, 0.0, False, Q))
        return Q

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = −∂Q/∂e``, ``(n_el, n_coords, n_coords)`` (N/m)."""
        n = self.element.n_coords
        K = np.zeros((self.n_el, n, n))
        E = self._nodal(e)
        for D, wt, (law, par) in self.sets:
            _refuse_inverted(_cm_tangent(D, wt, E, law, par, K))
        return K

    # -- Kelvin–Voigt damping (main point set): 𝒞_v is the St VK tensor with λ → η_vol, μ → η_dev
    def damping_forces(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``Q_d = −∫ F S_v ∇S dV``, ``(n_el, n_coords)`` (N)."""
        Q = np.zeros((self.n_el, self.element.n_coords))
        D, wt, (law, par) = self.sets[0]
        _cm_forces(D, wt, self._nodal(e), self._nodal(edot), law, par, *self.eta, True, Q)
        return Q

    def _damping_tangents(self, e, edot, want):
        n = self.element.n_coords
        C = np.zeros((self.n_el if want & 1 else 0, n, n))
        Kd = np.zeros((self.n_el if want & 2 else 0, n, n))
        D, wt, _ = self.sets[0]
        E = self._nodal(e)
        Ed = E if edot is None else self._nodal(edot)
        _cm_damping_tangents(D, wt, E, Ed, *self.eta, want, C, Kd)
        return C, Kd

    def damping_matrix(self, e: np.ndarray) -> np.ndarray:
        """``C = −∂Q_d/∂ė = ∫ (F∇S) : 𝒞_v : (F∇S) dV``, ``(n_el, n_coords, n_coords)`` (N·s/m)."""
        return self._damping_tangents(e, None, 1)[0]

    def damping_stiffness(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``−∂Q_d/∂e`` at fixed ė, ``(n_el, n_coords, n_coords)`` (N/m).

        ``δ_ij ∇S_k·S_v·∇S_l + (F_iI ∂_J S_k) 𝒞_v,IJKL (Ḟ_jK ∂_L S_l)``: the second term is the
        mixed (F, Ḟ) St VK pair (the derivative of Ė = sym(FᵀḞ) w.r.t. F at fixed Ḟ).
        """
        return self._damping_tangents(e, edot, 2)[1]

    def tangents(self, e: np.ndarray, edot: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Elastic tangent, damping matrix and damping stiffness.

        Equal to ``(tangent(e), damping_matrix(e), damping_stiffness(e, edot))``; both damping
        matrices come from one pass over the main point set.

        Parameters
        ----------
        e, edot : ndarray, shape (n_el, n_coords)
            Element coordinates (m) and their rates (m/s).

        Returns
        -------
        K : ndarray, shape (n_el, n_coords, n_coords)
            ``−∂Q/∂e`` of the elastic force (N/m).
        C : ndarray, shape (n_el, n_coords, n_coords)
            ``−∂Q_d/∂ė`` (N·s/m).
        K_d : ndarray, shape (n_el, n_coords, n_coords)
            ``−∂Q_d/∂e`` at fixed ė (N/m).
        """
        return (self.tangent(e), *self._damping_tangents(e, edot, 3))
