"""Simplified Euler–Bernoulli cable forces with constant stiffness matrices (thesis Eq. 4.11–4.15;
Berzeri & Shabana): ``ε̄ = (eᵀS_l e − l)/(2l)``, ``Q = −(EA ε̄ S_l e + EI S_t e)``.

``S_l = ∫ S_xᵀS_x dx`` and ``S_t = ∫ S_xxᵀS_xx dx`` are integrated once (exactly, 3-point Gauss for
the degree-4 integrands) from the element's own shape functions. The bending term ``EI S_t e`` is
objective only for an initially straight element, so curved references are refused. The
kernels are compiled (numba, :mod:`solver._jit`), one loop over the elements per call.
"""

from __future__ import annotations

import numpy as np

from solver._jit import njit
from solver.errors import SolverError
from solver.forces.base import ElasticForce, Material, ein
from solver.quadrature import gauss_legendre

__all__ = ["SimplifiedEB"]

#: Relative size of |r0_xx|·l / |r0_x| above which a reference element counts as curved.
STRAIGHT_TOL = 1e-8


@njit(inline="always")
def _strain(Sl, ref, size, E, e, SlE):
    """ε̄ of element ``e`` and ``S_l E`` into ``SlE (n_shape, d)``."""
    ns, d = E.shape[1], E.shape[2]
    s = 0.0
    for k in range(ns):
        for i in range(d):
            u = 0.0
            for l in range(ns):
                u += Sl[e, k, l] * E[e, l, i]
            SlE[k, i] = u
            s += E[e, k, i] * u
    return (s - ref[e]) / (2 * size[e])


@njit
def _seb_forces(Sl, St, ref, size, E, EA, EI):
    """``Q = −(EA ε̄ S_l E + EI S_t E)``, ``(n_el, n_shape·d)``."""
    ne, ns, d = E.shape
    Q = np.empty((ne, ns * d))
    SlE = np.empty((ns, d))
    for e in range(ne):
        a = EA * _strain(Sl, ref, size, E, e, SlE)
        for k in range(ns):
            for i in range(d):
                u = 0.0
                for l in range(ns):
                    u += St[e, k, l] * E[e, l, i]
                Q[e, k * d + i] = -(a * SlE[k, i] + EI * u)
    return Q


@njit
def _seb_tangent(Sl, St, ref, size, E, EA, EI):
    """``K = (EA ε̄ S_l + EI S_t) ⊗ I + (EA/l) S_l e eᵀS_l``, ``(n_el, n, n)``."""
    ne, ns, d = E.shape
    n = ns * d
    K = np.empty((ne, n, n))
    SlE = np.empty((ns, d))
    for e in range(ne):
        a = EA * _strain(Sl, ref, size, E, e, SlE)
        c = EA / size[e]
        for r in range(n):
            for col in range(n):
                K[e, r, col] = c * SlE[r // d, r % d] * SlE[col // d, col % d]
        for k in range(ns):
            for l in range(ns):
                s = a * Sl[e, k, l] + EI * St[e, k, l]
                for i in range(d):
                    K[e, k * d + i, l * d + i] += s
    return K


@njit
def _seb_energy(Sl, St, ref, size, E, EA, EI):
    """``U = ½EA l ε̄² + ½EI eᵀS_t e`` per element ``(n_el,)``."""
    ne, ns, d = E.shape
    U = np.empty(ne)
    SlE = np.empty((ns, d))
    for e in range(ne):
        eps = _strain(Sl, ref, size, E, e, SlE)
        b = 0.0
        for k in range(ns):
            for l in range(ns):
                for i in range(d):
                    b += E[e, k, i] * St[e, k, l] * E[e, l, i]
        U[e] = 0.5 * EA * size[e] * eps * eps + 0.5 * EI * b
    return U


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
        # (n_el, n_shape, n_shape) per direction, contiguous for the compiled kernels
        self.Sl = np.ascontiguousarray(ein("eq,eqa,eqb->eab", w, sx, sx))
        self.St = np.ascontiguousarray(ein("eq,eqa,eqb->eab", w, sxx, sxx))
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

    def _args(self, e):
        return self.Sl, self.St, self.ref, self.size, self._nodal(e), self.EA, self.EI

    def energy(self, e: np.ndarray) -> np.ndarray:
        """``U = ½EA l ε̄² + ½EI eᵀS_t e`` per element (J)."""
        return _seb_energy(*self._args(e))

    def forces(self, e: np.ndarray) -> np.ndarray:
        """``Q = −(EA ε̄ S_l e + EI S_t e)``, ``(n_el, n_coords)`` (N)."""
        return _seb_forces(*self._args(e))

    def tangent(self, e: np.ndarray) -> np.ndarray:
        """``K = EA ε̄ S_l + (EA/l) S_l e eᵀS_l + EI S_t`` (N/m)."""
        return _seb_tangent(*self._args(e))
