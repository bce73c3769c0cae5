"""Simplified Euler–Bernoulli cable forces with constant stiffness matrices (thesis Eq. 4.11–4.15;
Berzeri & Shabana): ``ε̄ = (eᵀS_l e − l)/(2l)``, ``Q = −(EA ε̄ S_l e + EI S_t e)``.

``S_l = ∫ S_xᵀS_x dx`` and ``S_t = ∫ S_xxᵀS_xx dx`` are integrated once (exactly, 3-point Gauss for
the degree-4 integrands) from the element's own shape functions. The bending term ``EI S_t e`` is
objective only for an initially straight element, so curved references are refused.
"""

from __future__ import annotations

import numpy as np

from solver.errors import SolverError
from solver.forces.base import ElasticForce, Material, ein
from solver.quadrature import gauss_legendre

__all__ = ["SimplifiedEB"]

#: Relative size of |r0_xx|·l / |r0_x| above which a reference element counts as curved.
STRAIGHT_TOL = 1e-8


class SimplifiedEB(ElasticForce):
    """Constant-matrix (Berzeri) cable forces for ``cable2d`` / ``cable3d``.

    Parameters
    ----------
    element, size, e0
        Element type, lengths ``(n_el,)`` (m), straight reference ``(n_el, n_coords)``.
    material : Material
        E (Pa).
    section : Section
        ``area`` (m²), ``iz`` (m⁴).

    Notes
    -----
    ``ε̄`` is measured from the reference, ``(eᵀS_l e − e0ᵀS_l e0)/(2l)``, which equals Berzeri's
    ``(eᵀS_l e − l)/(2l)`` for an arc-length parameterised reference (``e0ᵀS_l e0 = l``).
    """

    accepts = ("cable2d", "cable3d")

    def __init__(self, element, size, e0, material: Material, section) -> None:
        super().__init__(element, size, e0)
        self.EA = material.E * section.area
        self.EI = material.E * section.iz
        xi, wq = gauss_legendre(3)
        x = np.zeros((self.n_el, 3, 3))
        x[..., 0] = self.size[:, None] * xi[None]
        sx = element.shape_derivatives(x, self.size, 1)[:, :, 0]
        sxx = element.shape_derivatives(x, self.size, 2)[:, :, 0, 0]
        w = self.size[:, None] * wq[None]
        self.Sl = ein("eq,eqa,eqb->eab", w, sx, sx)  # (n_el, n_shape, n_shape) per direction
        self.St = ein("eq,eqa,eqb->eab", w, sxx, sxx)
        self._check_straight(sx, sxx)
        E0 = self._nodal(e0)
        self.ref = ein("eki,ekl,eli->e", E0, self.Sl, E0)

    def _check_straight(self, sx, sxx):
        E0 = self._nodal(self.e0)
        a = ein("eqk,eki->eqi", sx, E0)
        b = ein("eqk,eki->eqi", sxx, E0)
        ratio = np.linalg.norm(b, axis=-1) * self.size[:, None] / np.linalg.norm(a, axis=-1)
        bad = np.flatnonzero(np.max(ratio, axis=1) > STRAIGHT_TOL)
        if bad.size:
            raise SolverError(
                f"SimplifiedEB: element {int(bad[0])} has a curved reference "
                f"(|r0_xx| l/|r0_x| = {np.max(ratio[bad[0]]):.3g}); use CableEB for curved elements"
            )

    def _strain(self, E):
        SlE = np.matmul(self.Sl, E)
        eps = ((E * SlE).sum(axis=(1, 2)) - self.ref) / (2 * self.size)
        return eps, SlE

    def energy(self, e: np.ndarray) -> np.ndarray:
        """``U = ½EA l ε̄² + ½EI eᵀS_t e`` per element (J)."""
        E = self._nodal(e)
        eps, _ = self._strain(E)
        return 0.5 * self.EA * self.size * eps**2 + 0.5 * self.EI * ein(
            "eki,ekl,eli->e", E, self.St, E)

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −(EA ε̄ S_l e + EI S_t e)``, ``(n_el, n_coords)`` (N)."""
        E = self._nodal(e)
        eps, SlE = self._strain(E)
        Q = (self.EA * eps)[:, None, None] * SlE
        Q += self.EI * np.matmul(self.St, E)
        return -Q.reshape(self.n_el, -1)

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = EA ε̄ S_l + (EA/l) S_l e eᵀS_l + EI S_t`` (N/m)."""
        E = self._nodal(e)
        eps, SlE = self._strain(E)
        ns, d = E.shape[1], self.d
        scalar = (self.EA * eps)[:, None, None] * self.Sl + self.EI * self.St
        v = SlE.reshape(self.n_el, -1)
        K = (self.EA / self.size)[:, None, None] * v[:, :, None] * v[:, None, :]
        idx = np.arange(d)
        K.reshape(self.n_el, ns, d, ns, d)[:, :, idx, :, idx] += scalar  # scalar ⊗ I
        return K
