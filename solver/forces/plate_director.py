"""Forces of the fully parameterised plate (``fullplate``): Kirchhoff–Love mid-surface plus the
transverse Green strains of the director ``r_z`` sampled at the nodes.

Energy per element (capitals: reference configuration):

    U = U_KL(r, r_x, r_y, r_xy)                                   (:class:`PlateKL`, exact)
      + Σ_corners w_c [½ κ_s G h (γ_x² + γ_y²) + ½ E h ε_z²],
    γ_α = (r_α·r_z − R_α·R_z) / (|R_α| |R_z|),   ε_z = (r_z·r_z − R_z·R_z) / (2 R_z·R_z),

with ``w_c = a b |R_x × R_y| / 4`` the corner's share of the reference area and the shear factor
κ_s = 5/6. ``2γ_α`` and ``ε_z`` are the transverse components of the continuum Green–Lagrange
strain ``E = ½(FᵀF − I)`` on the mid-surface (thesis Eq. 5.1–5.3; normalised by the reference so a
curved, non-orthogonal reference is stress free).

Why this and not the 3-D continuum forces of the beams (:mod:`solver.forces.continuum`). With a
bicubic mid-surface and a bilinear ``r_z`` the continuum transverse shear cannot vanish inside an
element in pure bending (r_x varies quadratically, r_z bilinearly): shear locking that stiffens a
thin plate by ~(a/h)², and the constant-through-thickness ``ε_zz`` adds Poisson thickness locking.
The beams' remedy integrates the locking-prone (Poisson) part on the centre line only, i.e.
samples it where it is compatible; the same idea here samples the transverse strains at the nodes
(the tying points of assumed-natural-strain elements, Bathe & Dvorkin 1986; Dvorkin–Bathe MITC4),
where ``r_z`` equals the mid-surface normal exactly in a Kirchhoff deformation, and takes the
in-plane and bending response from the exact plane-stress Kirchhoff–Love energy (Poisson thickness
locking cannot occur). The transverse terms then vanish for every Kirchhoff deformation with
``r_z`` = the nodal normal, so the thin-plate answers are those of :class:`PlateKL`, and they give
``r_z`` the stiffness (G h per unit area) that a rigid crease (``rigid`` joint, thesis Eq. 3.7)
transmits through.
"""

from __future__ import annotations

import numpy as np

from solver.errors import SolverError
from solver.forces.base import ElasticForce, Material, ein
from solver.forces.continuum import STVK, Continuum
from solver.forces.plate_kl import PlateKL
from solver.quadrature import tensor_rule

__all__ = ["PlateContinuum", "PlateDirector", "SHEAR_FACTOR"]

#: Transverse shear correction factor κ_s of a homogeneous plate.
SHEAR_FACTOR = 5.0 / 6.0
# element coordinates of the mid-surface (r, r_x, r_y, r_xy of each node) and of r_x, r_y, r_z
_MID = np.array([3 * (5 * n + k) + c for n in range(4) for k in range(4) for c in range(3)])
_DIRECTOR = np.array([[[3 * (5 * n + k) + c for c in range(3)] for k in (1, 2, 4)]
                      for n in range(4)])  # (corner, (r_x, r_y, r_z), component)


class PlateDirector(ElasticForce):
    """Kirchhoff–Love + nodal transverse-strain forces of the ``fullplate`` element.

    Parameters
    ----------
    element : FullPlate
        Element type; its ``thickness`` h (m).
    size : ndarray, shape (n_el, 2)
        Element sides (a, b) in m.
    e0 : ndarray, shape (n_el, 60)
        Reference coordinates (possibly curved; r_z need not be unit or normal).
    material : Material
        E (Pa), ν.
    section : None
        Accepted for the common force-model signature.
    n_gauss : int
        Gauss points per direction of the Kirchhoff–Love part.
    """

    accepts = ("fullplate",)

    def __init__(self, element, size, e0, material: Material, section=None,
                 n_gauss: int = 4) -> None:
        super().__init__(element, size, e0)
        self.kl = PlateKL(element.mid_surface, self.size, self.e0[:, _MID], material,
                          n_gauss=n_gauss)
        Y0 = self.e0[:, _DIRECTOR]  # (n_el, 4, 3, 3): R_x, R_y, R_z at the corners
        n0 = np.linalg.norm(Y0, axis=-1)
        if np.any(n0[..., 2] <= 0):
            bad = int(np.argwhere(n0[..., 2] <= 0)[0, 0])
            raise SolverError(f"PlateDirector: element {bad} has a zero reference r_z")
        area = np.linalg.norm(np.cross(Y0[:, :, 0], Y0[:, :, 1]), axis=-1)
        wc = 0.25 * np.prod(self.size, axis=1)[:, None] * area  # (n_el, 4) m²
        h = float(element.thickness)
        self.k_g = wc * SHEAR_FACTOR * material.G * h  # J per unit γ² (N·m)
        self.k_z = wc * material.E * h
        self.s = n0[..., :2] * n0[..., 2:3]  # |R_α||R_z|, (n_el, 4, 2)
        self.c = ein("ecai,eci->eca", Y0[:, :, :2], Y0[:, :, 2])  # R_α·R_z
        self.cz = n0[..., 2] ** 2

    def _transverse(self, e):
        Y = np.asarray(e, dtype=float)[:, _DIRECTOR]
        a, d = Y[:, :, :2], Y[:, :, 2]
        gam = (ein("ecai,eci->eca", a, d) - self.c) / self.s
        ez = ((d * d).sum(-1) - self.cz) / (2 * self.cz)
        return a, d, gam, ez

    def energy(self, e: np.ndarray) -> np.ndarray:
        """Strain energy per element ``(n_el,)`` (J)."""
        e = np.asarray(e, dtype=float)
        _, _, gam, ez = self._transverse(e)
        Ut = 0.5 * (self.k_g * (gam * gam).sum(-1) + self.k_z * ez * ez).sum(-1)
        return self.kl.energy(e[:, _MID]) + Ut

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −∂U/∂e``, ``(n_el, 60)`` (N)."""
        e = np.asarray(e, dtype=float)
        a, d, gam, ez = self._transverse(e)
        tg = self.k_g[..., None] * gam / self.s  # (n_el, 4, 2)
        g = np.empty(a.shape[:2] + (3, 3))
        g[:, :, :2] = tg[..., None] * d[:, :, None]
        g[:, :, 2] = ein("eca,ecai->eci", tg, a) + (self.k_z * ez / self.cz)[..., None] * d
        Q = np.zeros_like(e)
        Q[:, _MID] = self.kl.forces(e[:, _MID])
        np.add.at(Q, (slice(None), _DIRECTOR), -g)
        return Q

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = ∂²U/∂e²``, ``(n_el, 60, 60)`` (N/m)."""
        e = np.asarray(e, dtype=float)
        a, d, gam, ez = self._transverse(e)
        ne = e.shape[0]
        I3 = np.eye(3)
        kg = self.k_g[..., None] / self.s**2  # (n_el, 4, 2)
        kz = self.k_z / self.cz**2
        H = np.zeros((ne, 4, 3, 3, 3, 3))  # (corner, y block, comp, y block, comp)
        dd = d[..., :, None] * d[..., None, :]
        for al in range(2):
            aa = a[:, :, al]
            H[:, :, al, :, al] = kg[..., al, None, None] * dd
            cross = kg[..., al, None, None] * d[..., :, None] * aa[..., None, :]
            cross += (self.k_g * gam[..., al] / self.s[..., al])[..., None, None] * I3
            H[:, :, al, :, 2] = cross
            H[:, :, 2, :, al] = np.swapaxes(cross, -1, -2)
            H[:, :, 2, :, 2] += kg[..., al, None, None] * aa[..., :, None] * aa[..., None, :]
        H[:, :, 2, :, 2] += kz[..., None, None] * dd
        H[:, :, 2, :, 2] += (self.k_z * ez / self.cz)[..., None, None] * I3
        K = np.zeros((ne, 60, 60))
        K[:, _MID[:, None], _MID[None, :]] = self.kl.tangent(e[:, _MID])
        idx = _DIRECTOR.reshape(4, 9)
        for c in range(4):
            K[:, idx[c][:, None], idx[c][None, :]] += H[:, c].reshape(ne, 9, 9)
        return K


class PlateContinuum(Continuum):
    """3-D continuum (St Venant–Kirchhoff) forces of the ``fullplate``, for comparison.

    The beams' continuum machinery (:class:`~solver.forces.continuum.Continuum`: F = J J0⁻¹,
    Green–Lagrange strain, the batched kernels) on an in-plane × thickness Gauss rule, with the
    beams' Poisson-locking remedy (``poisson_fix``: the λ part on the mid-surface only). It
    still shear-locks for thin plates (see the module docstring and docs/plates.md for the
    measured stiffening); :class:`PlateDirector` is the model to use.

    Parameters
    ----------
    element, size, e0, material, section
        As :class:`PlateDirector`.
    rule : tuple of int
        Gauss points (x, y, z), default (4, 4, 2).
    poisson_fix : bool
        Integrate the λ part of the law on the mid-surface only (default True).
    """

    accepts = ("fullplate",)

    def __init__(self, element, size, e0, material: Material, section=None,
                 rule: tuple[int, int, int] = (4, 4, 2), poisson_fix: bool = True) -> None:
        ElasticForce.__init__(self, element, size, e0)
        self.eta = (0.0, 0.0)  # no Kelvin–Voigt damping
        mu, lam, E = material.G, material.lam, material.E
        if poisson_fix:
            main, centre = (STVK, (0.0, mu, E - 2 * mu)), (STVK, (lam, 0.0, 2 * mu - E))
        else:
            main, centre = (STVK, (lam, mu, 0.0)), None
        pts, wq = tensor_rule(*rule)
        self.sets = [self._plate_set(pts, wq, main)]
        if centre is not None:
            mid, wm = tensor_rule(rule[0], rule[1])
            self.sets.append(self._plate_set(np.column_stack([mid, 0.5 + 0 * wm]), wm, centre))

    def _plate_set(self, pts, wq, law):
        """∇_X S (n_el, n_qp, 3, n_shape) and dV weights at points ``pts`` of the unit cell."""
        h = float(self.element.thickness)
        x = np.zeros((self.n_el, pts.shape[0], 3))
        x[..., :2] = pts[None, :, :2] * self.size[:, None, :]
        x[..., 2] = h * (pts[None, :, 2] - 0.5)
        dS = self.element.shape_derivatives(x, self.size, 1)
        J0 = ein("eki,eqak->eqia", self._nodal(self.e0), dS)
        det = np.linalg.det(J0)
        if np.any(det <= 0):
            bad = int(np.argwhere(det <= 0)[0, 0])
            raise SolverError(f"PlateContinuum: element {bad} has a degenerate reference")
        D = np.ascontiguousarray(ein("eqai,eqak->eqik", np.linalg.inv(J0), dS))
        wt = det * (np.prod(self.size, axis=1)[:, None] * h * wq[None])
        return D, wt, (law[0], np.array(law[1], dtype=float))
