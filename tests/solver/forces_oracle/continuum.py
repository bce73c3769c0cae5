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
"""

from __future__ import annotations

import numpy as np

from solver.errors import DivergenceError, SolverError
from solver.forces.base import ElasticForce, Material, ein
from solver.quadrature import gauss_legendre, tensor_rule

__all__ = ["Continuum", "RULES", "stvk_law", "neo_hookean_law"]

#: Named Gauss rules (axial × section points per direction) for 3-D and planar beams.
RULES = {
    "full": {3: (5, 3, 3), 2: (5, 3)},
    "522": {3: (5, 2, 2), 2: (5, 2)},
    "422": {3: (4, 2, 2), 2: (4, 2)},
}


def _sym_identity_inv(Ci: np.ndarray) -> np.ndarray:
    """𝕀_{C⁻¹}_IJKL = ½(C⁻¹_IK C⁻¹_JL + C⁻¹_IL C⁻¹_JK), shape (..., d, d, d, d)."""
    a = ein("...ik,...jl->...ijkl", Ci, Ci)
    return 0.5 * (a + ein("...il,...jk->...ijkl", Ci, Ci))


def _det(A: np.ndarray) -> np.ndarray:
    """Determinant of ``(..., d, d)`` matrices, closed form for d = 2, 3.

    ``np.linalg.det`` runs an LU per 3×3 point matrix; the cofactor expansion on whole arrays is
    ≈5× cheaper for the 400 points of a 20-element 3-D belt (measured 55 → ≈10 µs).
    """
    d = A.shape[-1]
    if d == 2:
        return A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    if d != 3:
        return np.linalg.det(A)
    return (A[..., 0, 0] * (A[..., 1, 1] * A[..., 2, 2] - A[..., 1, 2] * A[..., 2, 1])
            - A[..., 0, 1] * (A[..., 1, 0] * A[..., 2, 2] - A[..., 1, 2] * A[..., 2, 0])
            + A[..., 0, 2] * (A[..., 1, 0] * A[..., 2, 1] - A[..., 1, 1] * A[..., 2, 0]))


def _det_inv(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(det A, A⁻¹)`` of ``(..., d, d)`` matrices by the adjugate, closed form for d = 2, 3.

    Replaces ``np.linalg.inv`` + ``np.linalg.det`` (≈0.21 ms for 400 3×3 points, most of the
    Neo-Hookean law's cost) by a few whole-array products; for the well-conditioned right
    Cauchy–Green tensors of a beam the result agrees with LAPACK to round-off. The caller checks
    det A > 0 before using the inverse.
    """
    d = A.shape[-1]
    if d not in (2, 3):
        return np.linalg.det(A), np.linalg.inv(A)
    adj = np.empty_like(A)
    if d == 2:
        adj[..., 0, 0], adj[..., 1, 1] = A[..., 1, 1], A[..., 0, 0]
        adj[..., 0, 1], adj[..., 1, 0] = -A[..., 0, 1], -A[..., 1, 0]
        det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    else:
        for i in range(3):  # 9 cofactors: a fixed 3×3 unroll, not a loop over points
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            for j in range(3):
                j1, j2 = (j + 1) % 3, (j + 2) % 3
                adj[..., j, i] = A[..., i1, j1] * A[..., i2, j2] - A[..., i1, j2] * A[..., i2, j1]
        det = (A[..., 0, 0] * adj[..., 0, 0] + A[..., 0, 1] * adj[..., 1, 0]
               + A[..., 0, 2] * adj[..., 2, 0])
    with np.errstate(divide="ignore", invalid="ignore"):  # det <= 0 is refused by the caller
        inv = adj / det[..., None, None]
    return det, inv


def stvk_law(lam: float, mu: float, gamma: float = 0.0):
    """St Venant–Kirchhoff law ``W = λ/2 (tr E)² + μ E:E + γ/2 Σ E_II²`` as ``law(C, tangent)``.

    The returned callable maps right Cauchy–Green tensors ``C (..., d, d)`` to
    ``(W, S, 𝒞 or None)``; ``law(C, tangent, energy=False)`` skips W (returned as None).
    """

    def law(C, tangent, energy=True):
        d = C.shape[-1]
        I = np.eye(d)
        E = 0.5 * (C - I)
        dg = np.diagonal(E, axis1=-2, axis2=-1)
        tr = dg.sum(-1)
        W = None
        if energy:
            W = (0.5 * lam * tr**2 + mu * ein("...ij,...ij->...", E, E)
                 + 0.5 * gamma * np.sum(dg**2, -1))
        S = 2 * mu * E
        S += (lam * tr[..., None] + gamma * dg)[..., None] * I
        if not tangent:
            return W, S, None
        dd = np.zeros((d,) * 4)
        idx = np.arange(d)
        dd[idx, idx, idx, idx] = 1.0
        Cm = (lam * ein("ij,kl->ijkl", I, I)
              + mu * (ein("ik,jl->ijkl", I, I) + ein("il,jk->ijkl", I, I)) + gamma * dd)
        return W, S, np.broadcast_to(Cm, C.shape[:-2] + Cm.shape)

    law.params = (lam, mu, gamma)  # lets Continuum use the closed-form tangent
    return law


def _check_orientation(Ft: np.ndarray, law) -> None:
    """Refuse inverted material points for the Neo-Hookean law.

    The law sees only C = FᵀF, whose determinant (det F)² cannot tell an inverted point from its
    mirror image; det F itself can. A state error: the integrators halve the step.
    """
    if getattr(law, "low_rank", None) is not None and np.any(~(_det(Ft) > 0)):
        raise DivergenceError("NeoHookean: inverted element (det F <= 0) at a Gauss point")


def neo_hookean_law(mu: float, k: float):
    """Penalised incompressible Neo-Hookean law (thesis §3.4) as ``law(C, tangent)``.

    ``W = μ/2 (J^{-2/d} tr C − d) + k/2 (J − 1)²`` with ``J = √det C``; ``energy`` is accepted for
    the same call shape as :func:`stvk_law` (W is cheap here and always returned).
    """

    def parts(C):
        d = C.shape[-1]
        I = np.eye(d)
        detC, Ci = _det_inv(C)
        if np.any(~(detC > 0)):
            # a state, not an input, error: the integrators halve the step on DivergenceError
            raise DivergenceError("NeoHookean: inverted element (det F <= 0) at a Gauss point")
        J = np.sqrt(detC)
        trC = np.trace(C, axis1=-2, axis2=-1)
        a = J ** (-2.0 / d)
        W = 0.5 * mu * (a * trC - d) + 0.5 * k * (J - 1) ** 2
        x = lambda s: s[..., None, None]  # noqa: E731
        S = mu * x(a) * (I - x(trC / d) * Ci) + x(k * J * (J - 1)) * Ci
        return W, S, Ci, J, trC, a

    def low_rank(C):
        """``S, C⁻¹`` and the scalars of ``𝒞 = α(I⊗C⁻¹ + C⁻¹⊗I) + β C⁻¹⊗C⁻¹ + γ 𝕀_{C⁻¹}``."""
        d = C.shape[-1]
        _, S, Ci, J, trC, a = parts(C)
        alpha = -2 * mu * a / d
        beta = 2 * mu * a * trC / d**2 + k * (2 * J - 1) * J
        gamma = 2 * mu * a * trC / d - 2 * k * J * (J - 1)
        return S, Ci, alpha, beta, gamma

    def law(C, tangent, energy=True):
        d = C.shape[-1]
        I = np.eye(d)
        W, S, Ci, J, trC, a = parts(C)
        if not tangent:
            return W, S, None
        y = lambda s: s[..., None, None, None, None]  # noqa: E731
        CiCi = ein("...ij,...kl->...ijkl", Ci, Ci)
        ICi = ein("ij,...kl->...ijkl", I, Ci)
        sym = _sym_identity_inv(Ci)
        Cm = 2 * mu * y(a) * (-(ICi + np.swapaxes(np.swapaxes(ICi, -4, -2), -3, -1)) / d
                              + y(trC / d**2) * CiCi + y(trC / d) * sym)
        Cm = Cm + y(k * (2 * J - 1) * J) * CiCi - y(2 * k * J * (J - 1)) * sym
        return W, S, Cm

    law.low_rank = low_rank  # lets Continuum contract 𝒞 without forming it
    return law


def _stvk_material(wt, D, F, lam, mu, gamma):
    """Closed-form material tangent of the St VK law, ``(n_el, n_shape, d, n_shape, d)``.

    With ``G_ki = (F ∇S_k)_i``: ``λ G_ki G_lj + μ[(FFᵀ)_ij ∇S_k·∇S_l + G_li G_kj]
    + γ Σ_I F_iI ∂_I S_k F_jI ∂_I S_l`` — avoids contracting the 4th-order tensor.
    """
    G = ein("eqiI,eqIk->eqki", F, D)
    Gw = G * wt[..., None, None]
    FF = ein("eqiI,eqjI->eqij", F, F)
    DD = ein("eq,eqIk,eqIl->eqkl", wt, D, D)
    K = lam * ein("eqki,eqlj->ekilj", Gw, G, pairwise=True)
    K += mu * (ein("eqij,eqkl->ekilj", FF, DD, pairwise=True)
               + ein("eqli,eqkj->ekilj", Gw, G, pairwise=True))
    if gamma:
        P = ein("eqiI,eqIk->eqkiI", F, D)
        K += gamma * ein("eq,eqkiI,eqljI->ekilj", wt, P, P)
    return K


class _FastSet:
    """Constant, pre-weighted operands of one point set for batched-matmul kernels.

    With ``Fᵗ[I, i] = F_iI = Σ_k D[I, k] E[k, i]`` every contraction of the kernels is a batched
    ``matmul`` on contiguous arrays: the force ``−(w D)ᵀ (S Fᵗ)``, the geometric stiffness
    ``(w D)ᵀ (S D)`` and the material stiffness ``(w A)ᵀ (𝒞 A)`` with ``A_IJ,ki = F_iI D_Jk``.
    Replaces 4-operand einsums whose per-call path handling dominated small models (8-link
    planar chain: ≈5× fewer µs per tangent).
    """

    def __init__(self, D: np.ndarray, wt: np.ndarray) -> None:
        ne, nq, d, ns = D.shape
        self.dims = (ne, nq, d, ns)
        self.wt = wt
        self.D = np.ascontiguousarray(D)
        self.DT = np.ascontiguousarray(np.swapaxes(D, -1, -2))  # contiguous: matmul is 2× faster
        self.Dm = self.D.reshape(ne, nq * d, ns)
        Dw = D * wt[:, :, None, None]
        self.DwT = np.ascontiguousarray(Dw.reshape(ne, nq * d, ns).transpose(0, 2, 1))
        # Σ_q w ∇S_k·∇S_l [A_q]_ij as (k l) × q, for the μ (FFᵀ)_ij ∇S_k·∇S_l term
        DD = np.matmul(np.swapaxes(Dw, -1, -2), D)  # (ne, nq, ns, ns)
        self.DDwT = np.ascontiguousarray(DD.reshape(ne, nq, ns * ns).transpose(0, 2, 1))

    def kinematics(self, E: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``Fᵗ (n_el, n_qp, d, d)`` (``Fᵗ[I, i] = F_iI``) and ``C = FᵀF`` for nodal ``E``."""
        ne, nq, d, _ = self.dims
        Ft = np.matmul(self.Dm, E).reshape(ne, nq, d, d)
        # a contiguous F: batched matmul with a transposed view is ≈2× slower than a copy + matmul
        return Ft, np.matmul(Ft, np.ascontiguousarray(np.swapaxes(Ft, -1, -2)))

    def force(self, Ft: np.ndarray, S: np.ndarray) -> np.ndarray:
        """``−∫ F S ∇S dV`` as ``(n_el, n_shape, d)``."""
        ne, nq, d, _ = self.dims
        return -np.matmul(self.DwT, np.matmul(S, Ft).reshape(ne, nq * d, d))

    def geometric(self, S: np.ndarray) -> np.ndarray:
        """``∫ ∇S_k · S · ∇S_l dV``, ``(n_el, n_shape, n_shape)``."""
        ne, nq, d, ns = self.dims
        return np.matmul(self.DwT, np.matmul(S, self.D).reshape(ne, nq * d, ns))

    def _G(self, Ft):
        """``G_ki = (F ∇S_k)_i`` as ``(n_el, n_qp, n_shape·d)``."""
        ne, nq, d, ns = self.dims
        return np.matmul(self.DT, Ft).reshape(ne, nq, ns * d)

    def stvk_parts(self, Ft, G=None):
        """The F-dependent pieces of the St VK-shaped kernels, shared by the elastic tangent, the
        damping matrix and the damping stiffness of one configuration.

        Returns ``G (n_el, n_qp, n_shape·d)`` (:meth:`_G`), contiguous ``F (n_el, n_qp, d, d)``,
        ``M1 = Σ_q w G_ki G_lj`` and ``T3 = Σ_q w (FFᵀ)_ij ∇S_k·∇S_l``, both
        ``(n_el, n_shape, d, n_shape, d)``; ``G`` is reused when given.
        """
        ne, nq, d, ns = self.dims
        G = self._G(Ft) if G is None else G
        M1 = np.matmul(np.swapaxes(G * self.wt[:, :, None], -1, -2), G).reshape(ne, ns, d, ns, d)
        F = np.ascontiguousarray(np.swapaxes(Ft, -1, -2))
        FF = np.matmul(F, Ft).reshape(ne, nq, d * d)  # (F Fᵀ)_ij
        T3 = np.matmul(self.DDwT, FF).reshape(ne, ns, ns, d, d).transpose(0, 1, 3, 2, 4)
        return G, F, M1, T3

    def stvk_material(self, Ft, lam, mu, gamma, parts=None) -> np.ndarray:
        """Closed-form St VK material stiffness (see :func:`_stvk_material`),
        ``(n_el, n_shape, d, n_shape, d)``; ``parts`` from :meth:`stvk_parts` of the same Ft."""
        ne, nq, d, ns = self.dims
        _, _, M1, T3 = self.stvk_parts(Ft) if parts is None else parts
        K = lam * M1 + mu * (T3 + M1.transpose(0, 1, 4, 3, 2))
        if gamma:
            # Σ_{q,I} w (F_iI ∂_I S_k)(F_jI ∂_I S_l)
            P = (self.D[:, :, :, :, None] * Ft[:, :, :, None, :]).reshape(ne, nq * d, ns * d)
            Pw = P * np.repeat(self.wt, d, axis=1)[:, :, None]
            K = K + gamma * np.matmul(np.swapaxes(Pw, -1, -2), P).reshape(ne, ns, d, ns, d)
        return K

    def low_rank_material(self, Ft, Ci, alpha, beta, gamma, uI=None) -> np.ndarray:
        """Material stiffness of ``𝒞 = α(I⊗C⁻¹ + C⁻¹⊗I) + β C⁻¹⊗C⁻¹ + γ 𝕀_{C⁻¹}`` (Neo-Hookean)
        without forming 𝒞, ``(n_el, n_shape, d, n_shape, d)``.

        With ``A_IJ,ki = F_iI ∂_J S_k``: ``A:(X⊗Y):A = u_X u_Yᵀ`` for ``u_X = vec(F X ∇S)``, and
        ``A:𝕀_{C⁻¹}:A = ½[(F C⁻¹ Fᵀ)_ij (∇Sᵀ C⁻¹ ∇S)_kl + (F C⁻¹ ∇S)_il (F C⁻¹ ∇S)_jk]``, so every
        term is a rank-one or Kronecker sum over the points: d⁴ fewer operations per point than
        contracting the 4th-order tensor (3-D, 64 elements: ≈4× faster tangent). ``uI`` is
        :meth:`_G` of the same Ft when the caller already has it.
        """
        ne, nq, d, ns = self.dims
        w = self.wt
        uI = self._G(Ft) if uI is None else uI  # vec(F ∇S) as (k, i)
        CiFt = np.matmul(Ci, Ft)  # (C⁻¹ Fᵀ)[J, i]
        uC = np.matmul(self.DT, CiFt).reshape(ne, nq, ns * d)  # vec(F C⁻¹ ∇S) as (k, i)
        Kuu = np.matmul(np.swapaxes(uI * (w * alpha)[..., None], -1, -2), uC)
        K = Kuu + np.swapaxes(Kuu, -1, -2)
        K += np.matmul(np.swapaxes(uC * (w * beta)[..., None], -1, -2), uC)
        K = K.reshape(ne, ns, d, ns, d)
        hg = 0.5 * w * gamma
        M = np.matmul(np.swapaxes(uC * hg[..., None], -1, -2), uC).reshape(ne, ns, d, ns, d)
        K += M.transpose(0, 1, 4, 3, 2)  # (F C⁻¹ ∇S)_il (F C⁻¹ ∇S)_jk
        F = np.ascontiguousarray(np.swapaxes(Ft, -1, -2))
        X = np.matmul(F, CiFt).reshape(ne, nq, d * d)  # (F C⁻¹ Fᵀ)_ij
        Y = np.matmul(self.DT, np.matmul(Ci, self.D)) * hg[..., None, None]  # (∇Sᵀ C⁻¹ ∇S)_kl
        T = np.matmul(np.swapaxes(Y.reshape(ne, nq, ns * ns), -1, -2), X)
        K += T.reshape(ne, ns, ns, d, d).transpose(0, 1, 3, 2, 4)
        return K

    def material(self, Ft, Cm) -> np.ndarray:
        """``∫ (F∇S) : 𝒞 : (F∇S) dV`` for a general 𝒞 ``(n_el, n_qp, d, d, d, d)``."""
        ne, nq, d, ns = self.dims
        # A[IJ, ki] = F_iI ∂_J S_k
        A = (Ft[:, :, :, None, None, :] * self.D[:, :, None, :, :, None]).reshape(
            ne, nq, d * d, ns * d)
        X = np.matmul(Cm.reshape(ne, nq, d * d, d * d), A)
        Aw = (A * self.wt[:, :, None, None]).reshape(ne, nq * d * d, ns * d)
        K = np.matmul(np.swapaxes(Aw, -1, -2), X.reshape(ne, nq * d * d, ns * d))
        return K.reshape(ne, ns, d, ns, d)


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
        E, ν (St VK) or μ, k (Neo-Hookean, ``Material.neo_hookean(d)``).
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
        self.viscous = stvk_law(float(damping[0]), float(damping[1]))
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
            main, centre = stvk_law(0.0, mu, E - 2 * mu), stvk_law(lam, 0.0, 2 * mu - E)
        elif law == "stvk":
            main, centre = stvk_law(lam, mu), None
        elif law == "neo-hookean":
            main, centre = neo_hookean_law(*material.neo_hookean(self.d)), None
        else:
            raise SolverError(f"Continuum: unknown law {law!r} (use 'stvk' or 'neo-hookean')")
        pts, wq = tensor_rule(*orders)
        self.sets = [self._set(pts, wq, h, w, main)]
        if centre is not None:
            xi, wx = gauss_legendre(orders[0])
            cpts = np.zeros((xi.size, self.d))
            cpts[:, 0], cpts[:, 1:] = xi, 0.5
            self.sets.append(self._set(cpts, wx, h, w, centre))
        self._fast = [_FastSet(D, wt) for D, wt, _ in self.sets]

    def _set(self, pts, wq, h, w, law):
        """Precompute ∇_X S (n_el, n_qp, d, n_shape) and dV weights for one point set."""
        d = self.d
        x = np.zeros((self.n_el, pts.shape[0], 3))
        x[..., 0] = self.size[:, None] * pts[None, :, 0]
        x[..., 1] = h * (pts[None, :, 1] - 0.5)
        if d == 3:
            x[..., 2] = w * (pts[None, :, 2] - 0.5)
        dS = self.element.shape_derivatives(x, self.size, 1)[:, :, :d]
        J0 = ein("eki,eqak->eqia", self._nodal(self.e0), dS)
        det = np.linalg.det(J0)
        if np.any(det <= 0):
            bad = int(np.argwhere(det <= 0)[0, 0])
            raise SolverError(f"Continuum: element {bad} has a degenerate reference (det J0 <= 0)")
        D = ein("eqai,eqak->eqik", np.linalg.inv(J0), dS)
        wt = det * (self.size[:, None] * h * w * wq[None])
        return D, wt, law

    def _kin(self, D, e):
        F = ein("eki,eqIk->eqiI", self._nodal(e), D, pairwise=True)
        return F, ein("eqiI,eqiJ->eqIJ", F, F)

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy per element ``(n_el,)`` (J)."""
        U = np.zeros(self.n_el)
        E = self._nodal(e)
        for fs, (_, wt, law) in zip(self._fast, self.sets, strict=True):
            W = law(fs.kinematics(E)[1], False)[0]
            U += ein("eq,eq->e", wt, W)
        return U

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∫ F S ∇S dV``, ``(n_el, n_coords)`` (N)."""
        Q = None
        E = self._nodal(e)
        for fs, (_, _, law) in zip(self._fast, self.sets, strict=True):
            Ft, C = fs.kinematics(E)
            _check_orientation(Ft, law)
            q = fs.force(Ft, law(C, False, energy=False)[1])
            Q = q if Q is None else Q + q
        return Q.reshape(self.n_el, -1)

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = −∂Q/∂e``, ``(n_el, n_coords, n_coords)`` (N/m)."""
        ns, d = self.element.n_shape, self.d
        K = np.zeros((self.n_el, ns, d, ns, d))
        E = self._nodal(e)
        idx = np.arange(d)
        for fs, (_, _, law) in zip(self._fast, self.sets, strict=True):
            Ft, C = fs.kinematics(E)
            _check_orientation(Ft, law)
            params, low = getattr(law, "params", None), getattr(law, "low_rank", None)
            if params is not None:
                S = law(C, False, energy=False)[1]
                K += fs.stvk_material(Ft, *params)
            elif low is not None:
                S, *scalars = low(C)
                K += fs.low_rank_material(Ft, *scalars)
            else:
                _, S, Cm = law(C, True, energy=False)
                K += fs.material(Ft, Cm)
            K[:, :, idx, :, idx] += fs.geometric(S)  # δ_ij ∇S_k·S·∇S_l
        return K.reshape(self.n_el, ns * d, ns * d)

    # -- Kelvin–Voigt damping (main point set) -----------------------------------------------------
    # 𝒞_v is the constant St VK-shaped tensor (λ → η_vol, μ → η_dev), so every damping kernel is
    # the closed-form batched matmul of :class:`_FastSet` instead of 6-index einsums over 𝒞_v (the
    # old path formed (n_el, n_qp, n_shape, d, d, d) operands; ≈6× faster on the 3-D drives, see
    # benchmarks/bench_contact.py).
    def _viscous(self, e, edot):
        """``Fᵗ``, ``Ḟᵗ`` (n_el, n_qp, d, d) and ``S_v = η_vol tr Ė I + 2 η_dev Ė`` (main set)."""
        fs = self._fast[0]
        ne, nq, d, _ = fs.dims
        Ft = np.matmul(fs.Dm, self._nodal(e)).reshape(ne, nq, d, d)
        Fdt = np.matmul(fs.Dm, self._nodal(edot)).reshape(ne, nq, d, d)
        return fs, Ft, Fdt, self._viscous_stress(Ft, Fdt)

    def _viscous_stress(self, Ft, Fdt):
        """``S_v = η_vol tr Ė I + 2 η_dev Ė`` (n_el, n_qp, d, d) from ``Fᵗ``, ``Ḟᵗ``."""
        d = Ft.shape[-1]
        # FᵀḞ[I, J] = Σ_i F_iI Ḟ_iJ = (Fᵗ Ḟᵗᵀ)_IJ; Ė is its symmetric part
        L = np.matmul(Ft, np.swapaxes(Fdt, -1, -2))
        Edot = 0.5 * (L + np.swapaxes(L, -1, -2))
        eta_vol, eta_dev, _ = self.viscous.params
        Sv = 2.0 * eta_dev * Edot
        tr = np.trace(Edot, axis1=-2, axis2=-1)
        Sv[..., np.arange(d), np.arange(d)] += eta_vol * tr[..., None]
        return Sv

    def damping_forces(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``Q_d = −∫ F S_v ∇S dV``, ``(n_el, n_coords)`` (N)."""
        fs, Ft, _, Sv = self._viscous(e, edot)
        return fs.force(Ft, Sv).reshape(self.n_el, -1)

    def _pair(self, wt, D, F1, F2, Cm):
        """Einsum reference ``∫ (F₁∇S) : 𝒞 : (F₂∇S) dV`` for a general 𝒞 (tests check the matmul
        kernels against it; not used on the hot path)."""
        A1 = ein("eqiI,eqJk->eqkiIJ", F1, D)
        A2 = ein("eqiI,eqJk->eqkiIJ", F2, D)
        AC = ein("eq,eqkiIJ,eqIJKL->eqkiKL", wt, A1, Cm)
        return ein("eqkiKL,eqljKL->ekilj", AC, A2, pairwise=True)

    def damping_matrix(self, e: np.ndarray) -> np.ndarray:
        """``C = −∂Q_d/∂ė = ∫ (F∇S) : 𝒞_v : (F∇S) dV``, ``(n_el, n_coords, n_coords)`` (N·s/m)."""
        fs = self._fast[0]
        ne, nq, d, _ = fs.dims
        Ft = np.matmul(fs.Dm, self._nodal(e)).reshape(ne, nq, d, d)
        eta_vol, eta_dev, _ = self.viscous.params
        n = self.element.n_coords
        return fs.stvk_material(Ft, eta_vol, eta_dev, 0.0).reshape(self.n_el, n, n)

    def damping_stiffness(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``−∂Q_d/∂e`` at fixed ė, ``(n_el, n_coords, n_coords)`` (N/m).

        ``δ_ij ∇S_k·S_v·∇S_l + (F_iI ∂_J S_k) 𝒞_v,IJKL (Ḟ_jK ∂_L S_l)``: the second term is the
        mixed (F, Ḟ) St VK pair, ``η_vol G Ġᵀ + η_dev[(FḞᵀ)_ij (∇Sᵀ∇S)_kl + G_li Ġ_kj]`` with
        ``G = F∇S``, ``Ġ = Ḟ∇S`` (the derivative of Ė = sym(FᵀḞ) with respect to F at fixed Ḟ).
        """
        fs, Ft, Fdt, Sv = self._viscous(e, edot)
        F = np.ascontiguousarray(np.swapaxes(Ft, -1, -2))
        n = self.element.n_coords
        return self._damping_stiffness(fs, fs._G(Ft), F, Fdt, Sv).reshape(self.n_el, n, n)

    def _damping_stiffness(self, fs, G, F, Fdt, Sv):
        """Kernel of :meth:`damping_stiffness` from ``G = F∇S`` (n_el, n_qp, n_shape·d), the
        contiguous ``F`` and ``Ḟᵗ`` (n_el, n_qp, d, d) and S_v; ``(n_el, n_shape, d, n_shape, d)``."""
        ne, nq, d, ns = fs.dims
        eta_vol, eta_dev, _ = self.viscous.params
        Gd = fs._G(Fdt)  # (n_el, n_qp, ns·d)
        M1 = np.matmul(np.swapaxes(G * fs.wt[:, :, None], -1, -2), Gd).reshape(ne, ns, d, ns, d)
        FFd = np.matmul(F, Fdt).reshape(ne, nq, d * d)
        T3 = np.matmul(fs.DDwT, FFd).reshape(ne, ns, ns, d, d).transpose(0, 1, 3, 2, 4)
        K = eta_vol * M1 + eta_dev * (T3 + M1.transpose(0, 3, 2, 1, 4))
        idx = np.arange(d)
        K[:, :, idx, :, idx] += fs.geometric(Sv)  # δ_ij ∇S_k·S_v·∇S_l
        return K

    def tangents(self, e: np.ndarray, edot: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Elastic tangent, damping matrix and damping stiffness in one pass.

        Equal to ``(tangent(e), damping_matrix(e), damping_stiffness(e, edot))`` to round-off
        (the same kernels on the same operands), but F, C = FᵀF and ``G = F∇S`` of the main point
        set are formed once, and for the St VK law the damping matrix is the elastic tangent's
        own ``M1``, ``T3`` recombined with (η_vol, η_dev) instead of a second material kernel:
        Newton asks for all three at every iteration of a damped model.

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
        ns, d = self.element.n_shape, self.d
        n = self.element.n_coords
        K = np.zeros((self.n_el, ns, d, ns, d))
        E = self._nodal(e)
        idx = np.arange(d)
        eta_vol, eta_dev, _ = self.viscous.params
        Cd = Kd = None
        for i, (fs, (_, _, law)) in enumerate(zip(self._fast, self.sets, strict=True)):
            Ft, C = fs.kinematics(E)
            _check_orientation(Ft, law)
            params, low = getattr(law, "params", None), getattr(law, "low_rank", None)
            parts = fs.stvk_parts(Ft) if i == 0 else None  # damping lives on the main set
            if params is not None:
                S = law(C, False, energy=False)[1]
                K += fs.stvk_material(Ft, *params, parts=parts)
            elif low is not None:
                S, *scalars = low(C)
                K += fs.low_rank_material(Ft, *scalars, uI=None if parts is None else parts[0])
            else:
                _, S, Cm = law(C, True, energy=False)
                K += fs.material(Ft, Cm)
            K[:, :, idx, :, idx] += fs.geometric(S)  # δ_ij ∇S_k·S·∇S_l
            if i == 0:
                G, F = parts[0], parts[1]
                Cd = fs.stvk_material(Ft, eta_vol, eta_dev, 0.0, parts=parts)
                Fdt = np.matmul(fs.Dm, self._nodal(edot)).reshape(Ft.shape)
                Kd = self._damping_stiffness(fs, G, F, Fdt, self._viscous_stress(Ft, Fdt))
        shape = (self.n_el, n, n)
        return K.reshape(shape), Cd.reshape(shape), Kd.reshape(shape)
