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

__all__ = ["add_force", "add_tangent", "point_vectors", "store_tangent"]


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
def add_tangent(Kp, G, e, q, w, H, X):
    """``Kp += w (G ⊗ I)ᵀ H (G ⊗ I)`` for ``H (n_α·d, n_α·d)`` into the element scratch
    ``Kp (n_shape·d, d·n_shape)`` whose columns are ordered ``j·n_shape + l`` (see
    :func:`store_tangent`); ``X (n_α·d, d·n_shape)`` is scratch.

    Both stages are axpys over contiguous rows (``X[r, j·n_s:] += H[r, β·d + j] G[β]``, then
    ``Kp[k·d + i] += w G[α, k] X[α·d + i]``), which LLVM vectorises: the column order puts the
    shape index innermost (3-D continuum: 1.45× faster than the element's own column order,
    2–3× faster than reductions in the inner loop or an upper-triangle accumulation).
    """
    na, ns = G.shape[2], G.shape[3]
    nad = H.shape[0]
    d = nad // na
    n = ns * d
    Gq = G[e, q]
    for r in range(nad):
        Xr = X[r]
        Xr[:] = 0.0
        for b in range(na):
            Gb = Gq[b]
            for j in range(d):
                h = H[r, b * d + j]
                if h == 0.0:  # block-sparse Hessians (elastic line, cables)
                    continue
                o = j * ns
                for l in range(ns):
                    Xr[o + l] += h * Gb[l]
    for a in range(na):
        for i in range(d):
            Xr = X[a * d + i]
            for k in range(ns):
                c = w * Gq[a, k]
                if c == 0.0:  # e.g. ∂/∂y of the shape functions of r and r_x
                    continue
                Kr = Kp[k * d + i]
                for col in range(n):
                    Kr[col] += c * Xr[col]


@njit(inline="always")
def store_tangent(K, e, Kp, d):
    """``K[e, r, l·d + j] += Kp[r, j·n_shape + l]`` (the element's column order), then ``Kp = 0``
    for the next element."""
    n = Kp.shape[0]
    ns = n // d
    Ke = K[e]
    for r in range(n):
        Kr, Pr = Ke[r], Kp[r]
        for j in range(d):
            for l in range(ns):
                Kr[l * d + j] += Pr[j * ns + l]
        Pr[:] = 0.0
