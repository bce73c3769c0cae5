"""Compiled pieces shared by the quadrature-point force kernels (numba, see :mod:`solver._jit`).

Every elastic model here evaluates, at each quadrature point ``q`` of element ``e``, point vectors
``y[α] = Σ_k G[e, q, α, k] E[e, k]`` (``E`` the element's nodal vectors ``(n_shape, d)``), a density
gradient ``g (n_α·d,)`` and Hessian ``H (n_α·d, n_α·d)`` with respect to them (index ``α·d + i``),
and contracts them into the element force and stiffness

    Q[k·d + i] −= w Σ_α G[α, k] g[α, i],
    K[k·d + i, l·d + j] += w Σ_{α,β} G[α, k] H[α·d + i, β·d + j] G[β, l].

The model kernels loop over elements and points and call these helpers, which numba inlines; the
tangent contraction goes through ``X = H (G ⊗ I)`` (n_α·d × n_shape·d) so each point costs
``(n_α d)² n_shape + n_α (n_shape d)²`` multiply-adds, halved in the second stage for symmetric
``H`` (elastic tangents, damping matrices).
"""

from __future__ import annotations

from solver._jit import njit

__all__ = ["add_force", "add_tangent", "mirror_upper", "point_vectors"]


@njit
def point_vectors(G, E, e, q, y):
    """``y[α, i] = Σ_k G[e, q, α, k] E[e, k, i]`` into ``y (n_α, d)``."""
    na, ns = G.shape[2], G.shape[3]
    d = E.shape[2]
    for a in range(na):
        for i in range(d):
            s = 0.0
            for k in range(ns):
                s += G[e, q, a, k] * E[e, k, i]
            y[a, i] = s


@njit
def add_force(Q, e, G, q, w, g):
    """``Q[e, k·d + i] −= w Σ_α G[e, q, α, k] g[α·d + i]`` for ``g (n_α·d,)``."""
    na, ns = G.shape[2], G.shape[3]
    d = g.shape[0] // na
    for a in range(na):
        for k in range(ns):
            c = w * G[e, q, a, k]
            for i in range(d):
                Q[e, k * d + i] -= c * g[a * d + i]


@njit
def add_tangent(K, e, G, q, w, H, X, symmetric):
    """``K[e] += w (G ⊗ I)ᵀ H (G ⊗ I)`` for ``H (n_α·d, n_α·d)``; ``X (n_α·d, n_shape·d)`` is
    scratch. With ``symmetric`` only the upper triangle is accumulated (:func:`mirror_upper`)."""
    na, ns = G.shape[2], G.shape[3]
    nad = H.shape[0]
    d = nad // na
    n = ns * d
    for r in range(nad):
        for l in range(ns):
            for j in range(d):
                s = 0.0
                for b in range(na):
                    s += H[r, b * d + j] * G[e, q, b, l]
                X[r, l * d + j] = s
    for a in range(na):
        for k in range(ns):
            c = w * G[e, q, a, k]
            if c == 0.0:
                continue
            for i in range(d):
                row = k * d + i
                xr = a * d + i
                start = row if symmetric else 0
                for col in range(start, n):
                    K[e, row, col] += c * X[xr, col]


@njit
def mirror_upper(K, e):
    """Copy the upper triangle of ``K[e]`` into its lower triangle."""
    n = K.shape[1]
    for r in range(n):
        for c in range(r + 1, n):
            K[e, c, r] = K[e, r, c]
