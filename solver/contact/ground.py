"""Points of a line-element mesh (an ANCF chain, track or belt) on a ground plane.

Contact points sit at Gauss points along each element's centre line; each carries the reference
area ``dA = |X_x| w_x · width``. For the plane through ``p₀`` with unit normal ``n``
(pointing out of the ground) and a surface ``offset`` (the half thickness of the link below its
centre line):

.. math::

    δ = \\text{offset} - n·(p - p₀), \\quad \\dot δ = -n·\\dot p, \\quad
    p_n = k δ + c_d \\dot δ \\;(\\text{active if } δ > 0,\\ p_n > 0),

    v_t = \\dot p - n (n·\\dot p), \\quad f = dA\\,[p_n n - c_t h(σ) v_t],

with :class:`~solver.contact.base.ContactLaw` and ``h = tanh(σ)/σ`` of the regularised Coulomb law
(``|f_t| → μ dA p_n`` when sliding). The exact derivatives of ``f`` with respect to the point
positions and velocities are assembled on the mesh coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from solver.contact.base import Contact, ContactLaw, friction_shape
from solver.errors import SolverError
from solver.items import SystemView
from solver.quadrature import gauss_legendre

__all__ = ["GroundContact", "GroundResult"]


@dataclass(frozen=True)
class GroundResult:
    """Contact state of a mesh on the ground.

    Attributes
    ----------
    points : ndarray (n_el, n_pts, dim)
        Contact point positions [m].
    force : ndarray (n_el, n_pts, dim)
        Force of the ground on the mesh at each point [N].
    pressure, slip : ndarray (n_el, n_pts)
        Normal pressure [Pa] (0 where inactive) and slip speed ``|v_t|`` [m/s].
    Q : ndarray (n_coordinates,)
        Generalized force on the mesh coordinates [N].
    total : ndarray (dim,)
        Resultant force of the ground on the mesh [N].
    dQ_de, dQ_dedot : scipy.sparse.csr_matrix or None
        ``∂Q/∂e``, ``∂Q/∂ė`` (when requested).
    """

    points: np.ndarray
    force: np.ndarray
    pressure: np.ndarray
    slip: np.ndarray
    Q: np.ndarray
    total: np.ndarray
    dQ_de: sp.csr_matrix | None = None
    dQ_dedot: sp.csr_matrix | None = None


class GroundContact(Contact):
    """Contact of a line-element mesh with a rigid plane.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
        Line-element mesh (any cable or beam, planar or spatial).
    law : ContactLaw
        ``stiffness`` [N/m³], ``damping`` [N·s/m³], ``mu``, ``slope`` [N·s/m³].
    normal : array_like (dim,)
        Outward normal of the ground (normalised here); default +y (planar) or +z (spatial).
    point : array_like (dim,)
        A point of the ground plane [m].
    offset : float
        Distance of the contact surface below the centre line [m] (half the link thickness).
    width : float or None
        Contact width [m] across the element; None: the section's width.
    n_points : int
        Gauss points per element.
    name : str
    """

    def __init__(self, mesh, law: ContactLaw | None = None, normal=None, point=None,
                 offset: float = 0.0, width: float | None = None, n_points: int = 4,
                 name: str = "ground") -> None:
        el = mesh.element
        self.name, self.mesh, self.dim = name, mesh, el.dim
        self.law = ContactLaw() if law is None else law
        d = self.dim
        n = np.eye(d)[d - 1] if normal is None else np.asarray(normal, dtype=float).ravel()
        p0 = np.zeros(d) if point is None else np.asarray(point, dtype=float).ravel()
        if n.shape != (d,) or not np.all(np.isfinite(n)) or not np.linalg.norm(n) > 0:
            raise SolverError(f"contact {name!r}: normal must be {d} finite numbers, not zero")
        if p0.shape != (d,) or not np.all(np.isfinite(p0)):
            raise SolverError(f"contact {name!r}: point must be {d} finite numbers")
        if not (np.isfinite(offset) and offset >= 0):
            raise SolverError(f"contact {name!r}: offset must be >= 0 [m], got {offset!r}")
        if int(n_points) < 1:
            raise SolverError(f"contact {name!r}: n_points must be >= 1, got {n_points!r}")
        self.normal, self.point, self.offset = n / np.linalg.norm(n), p0, float(offset)
        sec = el.section
        w = (sec.width or 1.0) if width is None else float(width)
        if not (np.isfinite(w) and w > 0):
            raise SolverError(f"contact {name!r}: width must be positive [m], got {width!r}")
        self.dof_map = mesh.dof_map
        xi, wx = gauss_legendre(int(n_points))
        l = mesh.sizes
        x = np.zeros((l.size, xi.size, 3))
        x[..., 0] = l[:, None] * xi[None]
        self.S = el.shape(x, l)  # (n_el, n_pts, n_shape)
        e0 = mesh.element_coordinates().reshape(l.size, el.n_shape, d)
        rx0 = np.einsum("eps,esi->epi", el.shape_derivatives(x, l)[:, :, 0], e0)
        self.area = w * l[:, None] * wx[None] * np.linalg.norm(rx0, axis=-1)  # (n_el, n_pts)

    def bind(self, view: SystemView) -> None:
        """The mesh must be the system's."""
        if view.model is None or self.mesh is not view.model.mesh:
            raise SolverError(f"contact {self.name!r}: the contact must use the model's mesh")

    def _points(self, e: np.ndarray) -> np.ndarray:
        el = self.mesh.element
        return np.einsum("eps,esi->epi", self.S, e[self.dof_map].reshape(-1, el.n_shape, el.dim))

    def evaluate(self, e: np.ndarray, edot: np.ndarray, jacobian: bool = False) -> GroundResult:
        """Contact forces for mesh coordinates ``e`` and velocities ``edot`` (each
        ``(n_coordinates,)``)."""
        law, n = self.law, self.normal
        p, pd = self._points(e), self._points(edot)
        delta = self.offset - (p - self.point) @ n
        nv = pd @ n
        pn = law.stiffness * delta - law.damping * nv
        active = (delta > 0) & (pn > 0)
        pn = np.where(active, pn, 0.0)
        vt = pd - nv[..., None] * n
        tm = np.linalg.norm(vt, axis=-1)
        if law.mu > 0:
            sigma = law.slope * tm / (law.mu * np.where(active, pn, 1.0))
            h, g = friction_shape(sigma)
        else:  # frictionless: no tangential traction (σ = ∞ would give h = 0 as 0/0)
            sigma, h, g = (np.zeros_like(tm) for _ in range(3))
        A = np.where(active, self.area, 0.0)
        f = A[..., None] * (pn[..., None] * n - law.slope * h[..., None] * vt)
        Qe = np.einsum("eps,epi->esi", self.S, f).reshape(self.mesh.n_elements, -1)
        nc = self.mesh.n_coordinates
        Q = np.bincount(self.dof_map.ravel(), weights=Qe.ravel(), minlength=nc)
        out = dict(points=p, force=f, pressure=pn, slip=tm, Q=Q, total=f.sum(axis=(0, 1)))
        if jacobian:
            out.update(self._jacobian(active, pn, vt, h, g, sigma, A))
        return GroundResult(**out)

    def _jacobian(self, active, pn, vt, h, g, sigma, A) -> dict:
        """``∂Q/∂e``, ``∂Q/∂ė`` from the per-point ``∂f/∂p``, ``∂f/∂ṗ`` (active points only)."""
        law, n, d = self.law, self.normal, self.dim
        ie, ip = np.nonzero(active)
        pn, vt, h, g, s, A = pn[ie, ip], vt[ie, ip], h[ie, ip], g[ie, ip], sigma[ie, ip], A[ie, ip]
        eye = np.eye(d)
        kap = law.slope / (law.mu * pn) if law.mu > 0 else np.zeros_like(pn)
        Mt = h[:, None, None] * eye + (g * kap**2)[:, None, None] * vt[:, :, None] * vt[:, None, :]
        hp = (g * s**2 / pn)[:, None]  # ∂f_t ∋ +c_t (g σ²/p_n) v_t ∂p_nᵀ
        # ∂p_n/∂p = −k n, ∂p_n/∂ṗ = −c_d n
        u = n[None, :] + law.slope * hp * vt  # ∂f/∂p_n per unit A
        Fp = -law.stiffness * A[:, None, None] * u[:, :, None] * n[None, None, :]
        Fpd = A[:, None, None] * (
            -law.damping * u[:, :, None] * n[None, None, :]
            - law.slope * Mt @ (eye - np.outer(n, n))
        )
        return {"dQ_de": self._block(ie, ip, Fp), "dQ_dedot": self._block(ie, ip, Fpd)}

    def _block(self, ie, ip, F) -> sp.csr_matrix:
        """``Σ_points Sᵀ F S`` on the mesh coordinates, CSR ``(n_coordinates, n_coordinates)``."""
        d, nc = self.dim, self.mesh.n_coordinates
        S = self.S[ie, ip]  # (m, ns)
        ns = S.shape[1]
        # ke[(s, i), (t, j)] = S_s F_ij S_t
        ke = (S[:, :, None, None, None] * F[:, None, :, None, :] * S[:, None, None, :, None])
        ke = ke.reshape(-1, ns * d, ns * d)
        dofs = self.dof_map[ie]
        rows = np.repeat(dofs, ns * d, axis=1).ravel()
        cols = np.tile(dofs, (1, ns * d)).ravel()
        return sp.csr_matrix((ke.ravel(), (rows, cols)), shape=(nc, nc))

    # -- the force-item protocol -------------------------------------------------------------------
    def energy(self, view: SystemView, t: float, q: np.ndarray) -> tuple[float, float]:
        """``(½ k Σ dA δ₊², 0)`` [J]: the penalty springs' stored energy (elastic), whose
        negative gradient is the normal force with the damper off; damper and friction store
        nothing."""
        p = self._points(view.mesh_coordinates(t, q))
        delta = np.maximum(self.offset - (p - self.point) @ self.normal, 0.0)
        return 0.5 * self.law.stiffness * float((self.area * delta**2).sum()), 0.0

    def state(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray,
              jacobian: bool = False) -> GroundResult:
        """The :class:`GroundResult` at system state ``(t, q, v)``."""
        e, ed = view.mesh_state(t, q, v)
        return self.evaluate(e, ed, jacobian)

    def add_forces(self, view, t, q, v, Q) -> None:
        """``Bᵀ Q_c`` on the mesh coordinates."""
        Q[view.mesh_slice] += view.mesh_Bt(self.state(view, t, q, v).Q)

    def tangent_entries(self, view, t, q, v):
        """``−Bᵀ ∂Q/∂(e, ė) B`` as COO entries on the system coordinates."""
        r = self.state(view, t, q, v, jacobian=True)
        B, m0 = view.model.B, view.mesh_slice.start
        Kc = sp.coo_matrix(-(view.model.Bt @ r.dQ_de @ B))
        Cc = sp.coo_matrix(-(view.model.Bt @ r.dQ_dedot @ B))
        # one set of (rows, cols): the union of both patterns
        nm = B.shape[1]
        key = np.union1d(Kc.row * nm + Kc.col, Cc.row * nm + Cc.col)
        rows, cols = key // nm, key % nm
        k = np.asarray(sp.csr_matrix(Kc)[rows, cols]).ravel()
        c = np.asarray(sp.csr_matrix(Cc)[rows, cols]).ravel()
        return rows + m0, cols + m0, k, c
