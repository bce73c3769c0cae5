"""Linear and angular momentum of meshes, bodies and whole systems (about the world origin).

ANCF makes both exact bilinear forms of the coordinates: a mesh point is ``r = Σ_a S_a e_a``
with nodal vectors ``e_a`` (positions and gradients), so with the scalar (shape-level) mass
matrix ``m_ab = ∫ρ S_a S_b dV`` — the assembled mass matrix is ``m ⊗ I`` —

    p = ∫ρ ṙ dV = Σ_{a ∈ positions} Σ_b m_ab ė_b,        L = ∫ρ r × ṙ dV = Σ_ab m_ab e_a × ė_b,

with no quadrature beyond the mass matrix's (``p`` sums the rows of the position vectors, whose
shape functions add up to one). A spatial body in natural coordinates
``[r, u, v, w]`` is the same form with ``m`` the body's ``diag(m, Ĵ)``; a planar body has
``L_z = J ω + m (x ẏ − y ẋ)``. Planar systems report ``L`` as ``(1,)`` (its z component).
"""

from __future__ import annotations

import numpy as np

__all__ = ["body_momentum", "mesh_momentum", "nodal_momentum"]


def nodal_momentum(m: np.ndarray, E: np.ndarray, Ed: np.ndarray,
                   positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(p (d,), L)`` of nodal vectors ``E, Ed (k, d)`` with scalar mass ``m (k, k)`` [kg] and
    the indices of the position vectors among them: ``p = Σ_{a∈positions} Σ_b m_ab ė_b``,
    ``L = Σ_ab m_ab e_a × ė_b`` (``(3,)`` in space, ``(1,)`` planar)."""
    P = m @ Ed  # (k, d)
    p = P[positions].sum(axis=0)
    if E.shape[1] == 2:
        return p, np.array([np.sum(E[:, 0] * P[:, 1] - E[:, 1] * P[:, 0])])
    return p, np.cross(E, P).sum(axis=0)


def mesh_momentum(model, t: float, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Momentum ``(p [kg·m/s], L [kg·m²/s])`` of an :class:`~solver.model.AncfModel` at reduced
    coordinates and velocities ``q, v (n,)`` (prescribed mesh motion included)."""
    mesh = model.mesh
    d, kinds = mesh.element.dim, len(mesh.element.node_kinds)
    e, ed = model.coordinates(t, q, v)
    m = model.M_full[0::d, 0::d]  # the scalar mass: components of a nodal vector are contiguous
    positions = np.arange(mesh.n_nodes) * kinds + mesh.element.node_kinds.index("r")
    return nodal_momentum(m, e.reshape(-1, d), ed.reshape(-1, d), positions)


def body_momentum(body, x: np.ndarray, xd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Momentum of a planar ``(x, y, θ)`` or spatial ``[r, u, v, w]`` body at its coordinates."""
    Mb = np.asarray(body.mass_matrix(), dtype=float)
    if body.n_coordinates == 3:
        p = Mb[0, 0] * xd[:2]
        return p, np.array([Mb[2, 2] * xd[2] + x[0] * p[1] - x[1] * p[0]])
    m = Mb[0::3, 0::3]  # diag(m, Ĵ): the natural coordinates' scalar mass
    return nodal_momentum(m, x.reshape(4, 3), xd.reshape(4, 3), np.array([0]))
