"""External loads on ANCF elements: gravity, point loads at element points, distributed loads,
point moments.

Forces are generalized forces ``Q = ∫ Sᵀ f`` in the element coordinates ``(n_el, n_coords)``;
gravity and dead loads are constant (integrated exactly with 4 axial Gauss points × the exact
section rule, degree ≤ 3 integrands), so they are computed once.

A point **moment** is configuration dependent. In 2-D the virtual work ``M δθ`` of a moment about z
at a point with tangent ``a = r_x`` gives ``Q_a = M J a / |a|²`` (``J`` the +90° rotation), the
conservative load with potential ``−M θ(a)``; in 3-D ``Q_a = (M × a)/|a|²`` (the part of the
moment that bends the centre line; torsion is not carried by ``r_x``). ``Q = gᵀ Q_a`` with ``g``
the ``r_x`` row of the shape functions at the point.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from solver.errors import SolverError

__all__ = [
    "PointMoment",
    "distributed_load",
    "gravity_forces",
    "moment_forces",
    "moment_tangents",
    "point_load",
]


def _vector(v, d: int, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(-1)
    if v.shape != (d,) or not np.all(np.isfinite(v)):
        raise SolverError(f"{what}: expected {d} finite components, got {v.tolist()}")
    return v


def gravity_forces(element, size, rho: float, g) -> np.ndarray:
    """Exact gravity forces ``Q_g = ∫ ρ Sᵀ g dV``, ``(n_el, n_coords)`` (N).

    Parameters
    ----------
    element : Element
    size : ndarray, shape (n_el,) or (n_el, 2)
    rho : float
        Density (kg/m³).
    g : array_like, shape (dim,)
        Gravitational acceleration (m/s²).
    """
    g = _vector(g, element.dim, "gravity")
    x, w = element.volume_rule(size)
    S = element.shape(x, size)
    scalar = rho * np.einsum("eq,eqk->ek", w, S)
    return (scalar[:, :, None] * g).reshape(scalar.shape[0], -1)


def point_load(element, size, x_local, force) -> np.ndarray:
    """Generalized force of a point force ``F`` at local points: ``Q = S(x)ᵀ F``.

    Parameters
    ----------
    x_local : array_like, shape (3,)
        Local point (m) in every element: (x along the axis, y, z).
    force : array_like, shape (n_el, dim) or (dim,)
        Force in N per element.

    Returns
    -------
    ndarray, shape (n_el, n_coords)
    """
    s = element.check_size(size)
    S = element.shape(np.asarray(x_local, dtype=float).reshape(1, 3), s)[:, 0]  # (n_el, n_shape)
    F = np.broadcast_to(np.asarray(force, dtype=float), (s.shape[0], element.dim))
    return (S[:, :, None] * F[:, None, :]).reshape(s.shape[0], -1)


def distributed_load(element, size, q, n_gauss: int = 4) -> np.ndarray:
    """Line load ``q`` (N/m, constant per element, along the centre line): ``Q = ∫_0^l Sᵀ q dx``.

    ``q`` is ``(dim,)`` or ``(n_el, dim)``; exact for the cubic shape functions with 4 points.
    """
    from solver.quadrature import gauss_legendre

    s = element.check_size(size)
    xi, wq = gauss_legendre(n_gauss)
    x = np.zeros((s.shape[0], xi.size, 3))
    x[..., 0] = s[:, None] * xi[None]
    S = element.shape(x, s)
    qv = np.broadcast_to(np.asarray(q, dtype=float), (s.shape[0], element.dim))
    scalar = np.einsum("e,q,eqk->ek", s, wq, S)
    return (scalar[:, :, None] * qv[:, None, :]).reshape(s.shape[0], -1)


class PointMoment:
    """A moment ``M·scale(t)`` (N·m) at local axial point ``x`` (m) of element ``element``.

    Parameters
    ----------
    element : int
        Element index.
    x : float
        Axial local coordinate (m) from node A.
    moment : array_like, shape (1,) in 2-D (about z) or (3,) in 3-D
        N·m.
    scale : callable ``t -> float`` or None
        Time / load-factor function multiplying the moment (None: 1).

    :meth:`bind` to a mesh before :meth:`forces` / :meth:`tangent`; models take a sequence of
    these (:class:`solver.model.LoadedModel`) and evaluate them together with
    :func:`moment_forces`.
    """

    def __init__(
        self, element: int, x: float, moment, scale: Callable[[float], float] | None = None
    ) -> None:
        self.element, self.x = int(element), float(x)
        self.moment = np.asarray(moment, dtype=float).reshape(-1)
        if not np.all(np.isfinite(self.moment)):
            raise SolverError(f"PointMoment: element {element}: moment must be finite")
        self.scale = scale

    def bind(self, mesh) -> None:
        """Precompute the ``r_x`` row ``g (n_shape,)`` of the shape functions and the global
        indices ``idx (n_shape, dim)`` of the element coordinates."""
        el = mesh.element
        if not 0 <= self.element < mesh.n_elements:
            raise SolverError(
                f"PointMoment: element {self.element} not in 0..{mesh.n_elements - 1}"
            )
        if self.moment.size != (1 if el.dim == 2 else 3):
            raise SolverError(
                f"PointMoment: element {self.element}: a {el.dim}-D moment has"
                f" {1 if el.dim == 2 else 3} components, got {self.moment.size}"
            )
        pt = np.array([[self.x, 0.0, 0.0]])
        dS = el.shape_derivatives(pt, mesh.sizes[self.element : self.element + 1], 1)
        self.g = dS[0, 0, 0]  # (n_shape,): a = Σ g_k e_k
        self.idx = mesh.dof_map[self.element].reshape(el.n_shape, el.dim)
        self.d = el.dim

    def factor(self, t: float) -> float:
        """``scale(t)`` (1 without a scale)."""
        return 1.0 if self.scale is None else float(self.scale(t))

    def forces(self, t: float, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(indices (n_shape, d), Q (n_shape, d))``: the generalized force (N) on the element
        for mesh coordinates ``e (n_coordinates,)``."""
        idx, Q = moment_forces([self], t, e)
        return idx[0], Q[0]

    def tangent(self, t: float, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(indices (n), K (n, n))`` with ``K = −∂Q/∂e`` on the element coordinates
        (``n = n_shape·d``)."""
        idx, K = moment_tangents([self], t, e)
        return idx[0], K[0]


def _moment_arrays(moments: Sequence[PointMoment], t: float, e: np.ndarray):
    """Stacked ``g (k, n_shape)``, ``idx (k, n_shape, d)``, tangents ``a (k, d)`` and scaled
    moments ``M (k, 1 or 3)`` of bound point moments."""
    g = np.stack([m.g for m in moments])
    idx = np.stack([m.idx for m in moments])
    a = np.einsum("ks,ksd->kd", g, e[idx])
    M = np.stack([m.factor(t) * m.moment for m in moments])
    return g, idx, a, M


def moment_forces(
    moments: Sequence[PointMoment], t: float, e: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Generalized forces of bound point moments, vectorised over the moments.

    Parameters
    ----------
    moments : sequence of PointMoment (k of them, same element type, bound)
    t : float
        Time or load factor (s or 1).
    e : ndarray (n_coordinates,)
        Mesh coordinates (m).

    Returns
    -------
    idx : ndarray (k, n_shape, d)
        Global coordinate indices.
    Q : ndarray (k, n_shape, d)
        Generalized forces (N); scatter with ``np.add.at(Q_full, idx, Q)``.
    """
    g, idx, a, M = _moment_arrays(moments, t, e)
    m2 = np.einsum("kd,kd->k", a, a)
    if a.shape[1] == 2:
        qa = M[:, :1] * np.stack([-a[:, 1], a[:, 0]], axis=1)
    else:
        qa = np.cross(M, a)
    qa /= m2[:, None]
    return idx, g[:, :, None] * qa[:, None, :]


def moment_tangents(
    moments: Sequence[PointMoment], t: float, e: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Load stiffness ``K = −∂Q/∂e`` of bound point moments on their element coordinates.

    Returns ``idx (k, n)`` and ``K (k, n, n)`` with ``n = n_shape·d``: ``∂Q_a/∂a = W/|a|² −
    (W a)(2a)ᵀ/|a|⁴`` (``W`` the matrix of ``a ↦ M × a``) and ``K = −(g gᵀ) ⊗ ∂Q_a/∂a``.
    """
    g, idx, a, M = _moment_arrays(moments, t, e)
    k, d = a.shape
    m2 = np.einsum("kd,kd->k", a, a)
    W = np.zeros((k, d, d))
    if d == 2:
        W[:, 0, 1], W[:, 1, 0] = -M[:, 0], M[:, 0]
    else:
        W[:, 0, 1], W[:, 0, 2], W[:, 1, 2] = -M[:, 2], M[:, 1], -M[:, 0]
        W -= np.swapaxes(W, 1, 2)
    Wa = np.einsum("kij,kj->ki", W, a)
    dqa = W / m2[:, None, None] - 2.0 * np.einsum("ki,kj->kij", Wa, a) / (m2**2)[:, None, None]
    gg = np.einsum("ks,kr->ksr", g, g)
    K = -np.einsum("ksr,kij->ksirj", gg, dqa).reshape(k, g.shape[1] * d, g.shape[1] * d)
    return idx.reshape(k, -1), K
