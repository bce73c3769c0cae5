"""Compiled pieces shared by the quadrature-point force kernels (numba, see :mod:`solver._jit`).

Every elastic model here evaluates, at each quadrature point ``q`` of element ``e``, point vectors
``y[α] = Σ_k G[e, q, α, k] E[e, k]`` (``E`` the element's nodal vectors ``(n_shape, d)``), a density
gradient ``g (n_α·d,)`` and Hessian ``H (n_α·d, n_α·d)`` with respect to them (index ``α·d + i``),
and contracts them into the element force and stiffness

    Q[k·d + i] −= w Σ_α G[α, k] g[α, i],
    K[k·d + i, l·d + j] += w Σ_{α,β} G[α, k] H[α·d + i, β·d + j] G[β, l].

The model kernels loop over elements and points and call these helpers, inlined by numba (a call
per point with a dozen array arguments cost more than the point's arithmetic); the tangent
contraction goes through ``X = H (G ⊗ I)`` (n_α·d × n_shape·d), ``(n_α d)² n_shape + n_α (n_shape
d)²`` multiply-adds per point.
"""

from __future__ import annotations

from solver._jit import njit

__all__ = ["add_force", "add_tangent", "point_vectors"]


@njit(inline="always")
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


@njit(inline="always")
def add_force(Q, e, G, q, w, g):
    """``Q[e, k·d + i] −= w Σ_α G[e, q, α, k] g[α·d + i]`` for ``g (n_α·d,)``."""
    na, ns = G.shape[2], G.shape[3]
    d = g.shape[0] // na
    for a in range(na):
        for k in range(ns):
            c = w * G[e, q, a, k]
            for i in range(d):
                Q[e, k * d + i] -= c * g[a * d + i]


@njit(inline="always")
def add_tangent(K, e, G, q, w, H, X):
    """``K[e] += w (G ⊗ I)ᵀ H (G ⊗ I)`` for ``H (n_α·d, n_α·d)``; ``X (n_α·d, n_shape·d)`` is
    scratch.

    Both stages are axpys over whole contiguous rows (``X[r] += H[r, β·d + j] G[β] ⊗ e_j``, then
    ``K[e, k·d + i] += w G[α, k] X[α·d + i]``), which LLVM vectorises: 2–3× faster than
    reductions in the inner loop or accumulating only the upper triangle (whose varying row start
    defeats the vectoriser), although the triangle has half the multiply-adds.
    """
    na, ns = G.shape[2], G.shape[3]
    nad = H.shape[0]
    d = nad // na
    n = ns * d
    Gq = G[e, q]
    Ke = K[e]
    for r in range(nad):
        Xr = X[r]
        Xr[:] = 0.0
        for b in range(na):
            Gb = Gq[b]
            for j in range(d):
                h = H[r, b * d + j]
                for l in range(ns):
                    Xr[l * d + j] += h * Gb[l]
    for a in range(na):
        for i in range(d):
            Xr = X[a * d + i]
            for k in range(ns):
                c = w * Gq[a, k]
                Kr = Ke[k * d + i]
                for col in range(n):
                    Kr[col] += c * Xr[col]
