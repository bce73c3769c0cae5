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
"""

from __future__ import annotations

import numpy as np

from solver.errors import SolverError
from solver.forces.base import ElasticForce, Material, PointContraction, ein
from solver.quadrature import gauss_legendre

__all__ = ["CableEB", "cable_invariants"]

_TINY = 1e-300
_TINY_T = 1e-100  # smallest curvature (1/m) divided by where the reference is curved


# ∂m/∂y = y ∘ (2, 2, 0, 0) and ∂n/∂y = y[(3, 2, 1, 0)] ∘ (1, −1, −1, 1) for y = (a0, a1, b0, b1)
_DM = np.array([2.0, 2.0, 0.0, 0.0])
_PERM_N = np.array([3, 2, 1, 0])
_SIGN_N = np.array([1.0, -1.0, -1.0, 1.0])


def _invariant_hessians(d: int) -> np.ndarray:
    """Constant Hessians of the invariants w.r.t. y = (a, b), shape (k, 2, d, 2, d)."""
    I = np.eye(d)
    Z = np.zeros((d, d))
    blocks = lambda aa, ab, ba, bb: np.array([[aa, ab], [ba, bb]]).transpose(0, 2, 1, 3)  # noqa: E731
    m = blocks(2 * I, Z, Z, Z)
    if d == 2:
        N = np.array([[0.0, 1.0], [-1.0, 0.0]])  # ∂²(a0 b1 − a1 b0)/∂a_i ∂b_j
        return np.stack([m, blocks(Z, N, N.T, Z)])
    return np.stack([m, blocks(Z, I, I, Z), blocks(Z, Z, Z, 2 * I)])


def cable_invariants(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Invariants and their gradients w.r.t. ``(a, b)``.

    Parameters
    ----------
    a, b : ndarray, shape (..., d)
        r_x and r_xx at the points.

    Returns
    -------
    inv : ndarray, shape (..., k)
        (m, n) for d = 2 or (m, p, s) for d = 3.
    dinv : ndarray, shape (..., k, 2, d)
    """
    zero = np.zeros_like(a)
    m = ein("...i,...i->...", a, a)
    dm = np.stack([2 * a, zero], axis=-2)
    if a.shape[-1] == 2:
        n = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        dn_a = np.stack([b[..., 1], -b[..., 0]], -1)
        dn_b = np.stack([-a[..., 1], a[..., 0]], -1)
        dn = np.stack([dn_a, dn_b], -2)
        return np.stack([m, n], -1), np.stack([dm, dn], -3)
    p = ein("...i,...i->...", a, b)
    s = ein("...i,...i->...", b, b)
    dp = np.stack([b, a], axis=-2)
    ds = np.stack([zero, 2 * b], axis=-2)
    return np.stack([m, p, s], -1), np.stack([dm, dp, ds], -3)


def _curvature2d(m, n):
    """κ = n m^{-3/2} with first and second derivatives w.r.t. (m, n)."""
    k = n * m**-1.5
    dk = np.stack([-1.5 * n * m**-2.5, m**-1.5], -1)
    h_mm = 3.75 * n * m**-3.5
    h_mn = -1.5 * m**-2.5
    hk = np.stack([np.stack([h_mm, h_mn], -1), np.stack([h_mn, 0 * m], -1)], -2)
    return k, dk, hk


def _curvature2_3d(m, p, s):
    """q = κ² = (ms − p²)/m³ with derivatives w.r.t. (m, p, s)."""
    cr = np.maximum(m * s - p * p, 0.0)
    q = cr / m**3
    dq = np.stack([(3 * p * p - 2 * m * s) / m**4, -2 * p / m**3, 1 / m**2], -1)
    z = 0 * m
    hq = np.stack(
        [
            np.stack([(6 * m * s - 12 * p * p) / m**5, 6 * p / m**4, -2 / m**3], -1),
            np.stack([6 * p / m**4, -2 / m**3, z], -1),
            np.stack([-2 / m**3, z, z], -1),
        ],
        -2,
    )
    return q, dq, hq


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
        self._pc = PointContraction(self.G, self.w, self.d)
        self.H_inv = _invariant_hessians(self.d)
        a0, b0 = self._point_vectors(e0)
        inv0, _ = cable_invariants(a0, b0)
        self.c0 = np.sqrt(inv0[..., 0])
        if np.any(self.c0 <= 0):
            bad = int(np.argwhere(self.c0 <= 0)[0, 0])
            raise SolverError(f"CableEB: element {bad} has a zero reference gradient r_x")
        self.kappa0 = self._kappa(inv0)
        # per-point constants of the planar closed forms
        self._ea_m = self.EA / (4 * self.c0**3)  # W_m = EA ε/(2c0) = _ea_m m − _ea_1
        self._ea_1 = self.EA / (4 * self.c0)
        self._ea_4c03 = self.EA / (4 * self.c0**3)
        self._H_mn = self.H_inv.reshape(self.H_inv.shape[0], -1)  # (k, (2d)²)
        self._kept = None  # (e, point quantities) of the last planar force evaluation
        self._ic2 = 1.0 / self.c0**2
        self._ei_c0 = self.EI * self.c0

    def _point_vectors(self, e):
        y = self._pc.points(self._nodal(e))
        return y[:, :, 0], y[:, :, 1]

    def _planar(self, e, hessian: bool):
        """Closed-form ∂W/∂y and ∂²W/∂y² of the planar density, y = (a, b) = (r_x, r_xx).

        Same quantities as :meth:`_grad_hess` (``W(m, n)`` by the chain rule through
        ``m = a·a``, ``n = a×b``) written out on ``(n_el, n_qp)`` arrays instead of stacking the
        invariant gradients (≈3× faster for 16 elements). With ``y = (a0, a1, b0, b1)`` the
        invariant gradients are ``∂m/∂y = (2a0, 2a1, 0, 0)`` and ``∂n/∂y = (b1, −b0, −a1, a0)``,
        so ``g = W_m ∂m + W_n ∂n`` and ``H = Dᵀ W_kl D + W_m ∂²m + W_n ∂²n`` (``D`` the two
        gradients as rows) are a few whole-array products: for a handful of elements the cost
        is the number of numpy calls, not the arithmetic.
        """
        # Full Newton asks for the tangent at the configuration whose forces it has just
        # evaluated: the point quantities of that force call are kept (with a copy of e) for
        # one tangent call, which then computes only the Hessian terms (≈ 33 → 17 µs for
        # 2 elements). Force calls never read them, and the tangent consumes them, so repeated
        # calls (benchmarks) cost what they always did.
        kept, self._kept = self._kept, None
        if (hessian and kept is not None and kept[0].shape == e.shape
                and np.array_equal(kept[0], e)):
            g, m, mi, m15, kap, dev, dkm, Wk, D = kept[1]
        else:
            y = self._pc.points(self._nodal(e))
            y4 = y.reshape(y.shape[:2] + (4,))
            a0, a1, b0, b1 = y4[..., 0], y4[..., 1], y4[..., 2], y4[..., 3]
            m = a0 * a0 + a1 * a1
            mi = 1.0 / m
            m15 = mi * np.sqrt(mi)  # m^{-3/2}
            kap = (a0 * b1 - a1 * b0) * m15
            dev = kap - self.kappa0
            dkm = -1.5 * kap * mi  # ∂κ/∂m; ∂κ/∂n = m^{-3/2}
            t = self._ei_c0 * dev
            Wk = np.empty(m.shape + (2,))  # (W_m, W_n)
            Wm, Wn = Wk[..., 0], Wk[..., 1]
            np.add(self._ea_m * m - self._ea_1, t * dkm, out=Wm)  # EA ε/(2c0) + EI c0 δκ κ_m
            np.multiply(t, m15, out=Wn)
            D = np.empty(m.shape + (2, 4))  # rows ∂m/∂y, ∂n/∂y
            np.multiply(y4, _DM, out=D[..., 0, :])
            np.multiply(y4[..., _PERM_N], _SIGN_N, out=D[..., 1, :])
            g = np.matmul(Wk[..., None, :], D).reshape(y.shape)
            if not hessian:
                self._kept = (np.array(e, dtype=float), (g, m, mi, m15, kap, dev, dkm, Wk, D))
                return g, None
        Wkl = np.empty(m.shape + (2, 2))
        Wkl[..., 0, 0] = self._ea_4c03 + self._ei_c0 * (dkm * dkm + 3.75 * dev * kap * mi * mi)
        Wkl[..., 0, 1] = Wkl[..., 1, 0] = self._ei_c0 * m15 * (dkm - 1.5 * dev * mi)
        Wkl[..., 1, 1] = self._ei_c0 * m15 * m15
        H = np.matmul(D.swapaxes(-1, -2), np.matmul(Wkl, D))
        H += np.matmul(Wk, self._H_mn).reshape(H.shape)  # W_m ∂²m + W_n ∂²n (constant)
        return g, H

    def _spatial(self, e, hessian: bool):
        """∂W/∂y and ∂²W/∂y² of the spatial density through the invariants (m, p, s).

        ``g = Σ_k W_k ∂inv_k/∂y`` and ``H = Σ_k ∂inv_k ⊗ (Σ_l W_kl ∂inv_l) + Σ_k W_k ∂²inv_k``
        written with strided assignments and outer products instead of stacked einsums.
        """
        y = self._pc.points(self._nodal(e))
        a, b = y[:, :, 0], y[:, :, 1]
        inv = np.empty(a.shape[:2] + (3,))
        inv[..., 0] = (a * a).sum(-1)
        inv[..., 1] = (a * b).sum(-1)
        inv[..., 2] = (b * b).sum(-1)
        _, Wi, Wij = self._density(inv)
        Wm, Wp, Ws = Wi[..., 0, None], Wi[..., 1, None], Wi[..., 2, None]
        g = np.empty_like(y)
        g[:, :, 0] = 2 * Wm * a + Wp * b
        g[:, :, 1] = Wp * a + 2 * Ws * b
        if not hessian:
            return g, None
        D = np.zeros((3,) + a.shape[:2] + (6,))  # ∂(m, p, s)/∂y, y = (a, b)
        D[0, ..., :3] = 2 * a
        D[1, ..., :3], D[1, ..., 3:] = b, a
        D[2, ..., 3:] = 2 * b
        H = (Wi @ self.H_inv.reshape(3, 36)).reshape(a.shape[:2] + (6, 6))
        for k in range(3):
            u = sum(Wij[..., k, j, None] * D[j] for j in range(3))
            H += D[k][..., :, None] * u[..., None, :]
        return g, H

    def _kappa(self, inv):
        if self.d == 2:
            return _curvature2d(inv[..., 0], inv[..., 1])[0]
        return np.sqrt(_curvature2_3d(inv[..., 0], inv[..., 1], inv[..., 2])[0])

    def _density(self, inv):
        """W (per dx) and its derivatives w.r.t. the invariants: (W, W_i, W_ij)."""
        m = inv[..., 0]
        c0, c2 = self.c0, self.c0**2
        eps = 0.5 * (m / c2 - 1.0)
        W = 0.5 * self.EA * c0 * eps**2
        k = inv.shape[-1]
        Wi = np.zeros(inv.shape)
        Wij = np.zeros(inv.shape + (k,))
        Wi[..., 0] = self.EA * eps / (2 * c0)
        Wij[..., 0, 0] = self.EA / (4 * c0**3)
        if self.d == 2:
            kap, dk, hk = _curvature2d(m, inv[..., 1])
            dev = kap - self.kappa0
            W = W + 0.5 * self.EI * c0 * dev**2
            Wi += (self.EI * c0 * dev)[..., None] * dk
            Wij += (self.EI * c0)[..., None, None] * (
                dk[..., :, None] * dk[..., None, :] + dev[..., None, None] * hk
            )
            return W, Wi, Wij
        q, dq, hq = _curvature2_3d(m, inv[..., 1], inv[..., 2])
        t = np.sqrt(q)
        # κ0/t and κ0/t³ vanish where the reference is straight, which keeps ½EI q smooth there.
        ts = np.where(self.kappa0 > 0, np.maximum(t, _TINY_T), 1.0)
        r1 = self.kappa0 / ts
        r3 = self.kappa0 / ts**3
        W = W + 0.5 * self.EI * c0 * (t - self.kappa0) ** 2
        Wi += (0.5 * self.EI * c0 * (1 - r1))[..., None] * dq
        Wij += (self.EI * c0)[..., None, None] * (
            0.5 * (1 - r1)[..., None, None] * hq
            + 0.25 * r3[..., None, None] * dq[..., :, None] * dq[..., None, :]
        )
        return W, Wi, Wij

    def _grad_hess(self, e, hessian: bool):
        a, b = self._point_vectors(e)
        inv, dinv = cable_invariants(a, b)
        W, Wi, Wij = self._density(inv)
        g = ein("eqk,eqkai->eqai", Wi, dinv)
        if not hessian:
            return W, g, None
        H = ein("eqkl,eqkai,eqlbj->eqaibj", Wij, dinv, dinv)
        H += ein("eqk,kaibj->eqaibj", Wi, self.H_inv)
        return W, g, H

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy per element ``(n_el,)`` (J)."""
        # The density alone (as in _density, without its derivatives): energy probes evaluate
        # this at every output, and the gradient path cost ≈5× more (105 → 20 µs, 2 elements).
        y = self._pc.points(self._nodal(e))
        a, b = y[:, :, 0], y[:, :, 1]
        m = (a * a).sum(-1)
        eps = 0.5 * (m * self._ic2 - 1.0)
        if self.d == 2:
            kap = (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]) / (m * np.sqrt(m))
        else:
            p, s2 = (a * b).sum(-1), (b * b).sum(-1)
            kap = np.sqrt(np.maximum(m * s2 - p * p, 0.0) / m**3)
        W = 0.5 * self.c0 * (self.EA * eps * eps + self.EI * (kap - self.kappa0) ** 2)
        return (self.w * W).sum(-1)

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∂U/∂e``, ``(n_el, n_coords)`` (N)."""
        g = (self._planar if self.d == 2 else self._spatial)(e, False)[0]
        return self._pc.force(g)

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = ∂²U/∂e²``, ``(n_el, n_coords, n_coords)`` (N/m)."""
        H = (self._planar if self.d == 2 else self._spatial)(e, True)[1]
        return self._pc.tangent(H)

    # -- Kelvin–Voigt damping ----------------------------------------------------------------------
    def _rates(self, e, hessians: bool = False):
        """Gradients of (ε, κ) w.r.t. y = (a, b), ``J (n_el, n_qp, 2, 2, d)``, the damping-law
        coefficients ``(n_el, n_qp, 2)`` (N·s, N·m²·s per unit length) and, on request, the
        Hessians ``(n_el, n_qp, 2, 2, d, 2, d)`` and the coefficient gradients ``(.., 2, 2, d)``."""
        a, b = self._point_vectors(e)
        inv, dinv = cable_invariants(a, b)
        m = inv[..., 0]
        coef = np.empty(m.shape + (2,))
        coef[..., 0] = self.eta[0] * self.c0
        coef[..., 1] = self.eta[1] * self.c0
        if self.viscoelastic:  # 1/(1 + 2ε) = c0²/|r_x|²
            coef[..., 0] *= self.c0**2 / m
        de = (0.5 / self.c0**2)[..., None, None] * dinv[:, :, 0]
        if self.d == 2:
            _, kd, kh = _curvature2d(m, inv[..., 1])
        else:
            q, dq, hq = _curvature2_3d(m, inv[..., 1], inv[..., 2])
            # κ = √q: ∂κ = ∂q/(2κ) is bounded but undefined exactly at κ = 0 (set to 0 there).
            ok = q > 1e-30 * m**-2
            t = np.sqrt(np.where(ok, q, 1.0))
            kd = np.where(ok[..., None], dq / (2 * t[..., None]), 0.0)
            t2 = t[..., None, None]
            kh = hq / (2 * t2) - dq[..., :, None] * dq[..., None, :] / (4 * t2**3)
            kh = np.where(ok[..., None, None], kh, 0.0)
        dkap = ein("eqk,eqkai->eqai", kd, dinv)
        J = np.stack([de, dkap], axis=2)
        if not hessians:
            return J, coef
        He = np.broadcast_to((0.5 / self.c0**2)[..., None, None, None, None] * self.H_inv[0],
                             m.shape + self.H_inv.shape[1:])
        Hk = ein("eqkl,eqkai,eqlbj->eqaibj", kh, dinv, dinv)
        Hk += ein("eqk,kaibj->eqaibj", kd, self.H_inv)
        dcoef = np.zeros(J.shape)
        if self.viscoelastic:
            dcoef[:, :, 0] = -(coef[..., 0] / m)[..., None, None] * dinv[:, :, 0]
        return J, coef, np.stack([He, Hk], axis=2), dcoef

    def damping_forces(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """Damping force ``Q_d = −∫ Σ η_s σ̇_s ∂σ_s/∂e c0 dx``, ``(n_el, n_coords)`` (N)."""
        J, coef = self._rates(e)
        ydot = self._pc.points(self._nodal(edot))
        rate = ein("eqsai,eqai->eqs", J, ydot)
        g = ein("eqs,eqs,eqsai->eqai", coef, rate, J)
        return self._pc.force(g)

    def damping_matrix(self, e: np.ndarray) -> np.ndarray:
        """``C = −∂Q_d/∂ė``, ``(n_el, n_coords, n_coords)`` (N·s/m)."""
        J, coef = self._rates(e)
        H = ein("eqs,eqsai,eqsbj->eqaibj", coef, J, J)
        return self._pc.tangent(H)

    def damping_stiffness(self, e: np.ndarray, edot: np.ndarray) -> np.ndarray:
        """``−∂Q_d/∂e`` at fixed ė, ``(n_el, n_coords, n_coords)`` (N/m)."""
        return self._pc.tangent(self._damping_hessian(edot, *self._rates(e, hessians=True)))

    def _damping_hessian(self, edot, J, coef, Hs, dcoef):
        """Point Hessian ``(n_el, n_qp, 2, d, 2, d)`` of the damping stiffness from :meth:`_rates`."""
        ydot = self._pc.points(self._nodal(edot))
        rate = ein("eqsai,eqai->eqs", J, ydot)
        Hyd = ein("eqsaibj,eqbj->eqsai", Hs, ydot)  # ∂(σ̇_s)/∂y
        H = ein("eqs,eqsai,eqsbj->eqaibj", coef, J, Hyd)
        H += ein("eqs,eqsaibj->eqaibj", coef * rate, Hs)
        H += ein("eqs,eqsai,eqsbj->eqaibj", rate, J, dcoef)
        return H

    def tangents(self, e: np.ndarray, edot: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Elastic tangent, damping matrix and damping stiffness in one pass.

        Equal to ``(tangent(e), damping_matrix(e), damping_stiffness(e, edot))`` to round-off;
        the invariants, curvature derivatives and their Hessians (:meth:`_rates`) are evaluated
        once for both damping matrices instead of twice.

        Parameters
        ----------
        e, edot : ndarray, shape (n_el, n_coords)
            Element coordinates (m) and their rates (m/s).

        Returns
        -------
        K, C, K_d : ndarray, shape (n_el, n_coords, n_coords)
            ``−∂Q/∂e`` (N/m), ``−∂Q_d/∂ė`` (N·s/m) and ``−∂Q_d/∂e`` at fixed ė (N/m).
        """
        K = self.tangent(e)
        J, coef, Hs, dcoef = self._rates(e, hessians=True)
        C = self._pc.tangent(ein("eqs,eqsai,eqsbj->eqaibj", coef, J, J))
        return K, C, self._pc.tangent(self._damping_hessian(edot, J, coef, Hs, dcoef))
