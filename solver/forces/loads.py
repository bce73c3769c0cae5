"""External loads on ANCF elements: gravity, point loads at element points, distributed loads.

All are generalized forces ``Q = ∫ Sᵀ f`` in the element coordinates ``(n_el, n_coords)``; gravity
and dead loads are constant (integrated exactly with 4 axial Gauss points × the exact section rule,
degree ≤ 3 integrands), so they are computed once.
"""

from __future__ import annotations

import numpy as np

from solver.errors import SolverError

__all__ = ["distributed_load", "gravity_forces", "point_load"]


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
