"""Compiled vector arithmetic of the generalized-α Newton iteration (numba, see :mod:`solver._jit`).

Each Newton iteration of :class:`~solver.integrators.generalized_alpha.GeneralizedAlphaBase` on a
system of a few dozen unknowns spent more time in about twenty numpy calls on ``(n,)`` vectors
(≈1 µs each: the state from the acceleration, the balance residual, its norms, the finite checks,
the dense Newton matrix) than in the element kernels. These helpers do them in one pass each.
Every entry is computed with the same operations in the same order as the numpy expressions they
replace (no fastmath, no fused multiply-add), so results agree to the last bit; the matrix–vector
products (``M a``) and dot products stay in numpy's BLAS, whose summation order a loop here would
not reproduce. Results go into arrays the caller passes (a returned array costs ≈0.5 µs of boxing
per call, as much as the arithmetic here); the functions return only scalars.
"""

from __future__ import annotations

import numpy as np

from solver._jit import njit

__all__ = ["balance", "newton_matrix", "predict", "predictors", "subtract_update"]


@njit
def predictors(q, v, a, G, Ma_m, h, cqa, cva, af, q_hat, v_hat, base):
    """Per step: ``q̂ = q + h v + cqa a``, ``v̂ = v + cva a`` (``cqa = h²(½ − β)``,
    ``cva = h(1 − γ)``) and the old-value residual part ``base = M(α_m a) + α_f G`` from
    ``Ma_m = M(α_m a)``, into ``q_hat, v_hat, base (n,)``; returns ``max |G|``."""
    n = q.size
    for i in range(n):
        q_hat[i] = (q[i] + h * v[i]) + cqa * a[i]
        v_hat[i] = v[i] + cva * a[i]
    gmax = 0.0
    for i in range(G.size):
        base[i] = Ma_m[i] + af * G[i]
        x = abs(G[i])
        if x > gmax:
            gmax = x
    return gmax


@njit
def predict(q_hat, v_hat, a, cq, cv, q, v):
    """``q = q̂ + cq a``, ``v = v̂ + cv a`` (Newmark, ``cq = βh²``, ``cv = γh``) into ``q, v``;
    returns ``max |q|``."""
    n = a.size
    qmax = 0.0
    for i in range(n):
        q[i] = q_hat[i] + cq * a[i]
        v[i] = v_hat[i] + cv * a[i]
        x = abs(q[i])
        if x > qmax:
            qmax = x
    return qmax


@njit
def balance(Ma, base, Q, G, wm, wf, negate, r1):
    """The balance residual ``r₁ = wm M a + base + wf G`` (into ``r1``) and its scales.

    ``G`` is ``Φ_qᵀλ − Q`` as given, or (``negate``) written here as ``−Q``. Returns
    ``(max|M a|, max|Q|, max|r₁|, Q finite)``.
    """
    n = Q.size
    ma = qm = rm = 0.0
    finite = True
    for i in range(n):
        if negate:
            G[i] = -Q[i]
        r1[i] = (wm * Ma[i] + base[i]) + wf * G[i]
        x, y, z = abs(Ma[i]), abs(Q[i]), abs(r1[i])
        if not np.isfinite(Q[i]):
            finite = False
        if x > ma:
            ma = x
        if y > qm:
            qm = y
        if z > rm:
            rm = z
    return ma, qm, rm, finite


@njit
def subtract_update(a, dx, out):
    """``out = a − dx[:n]`` (``n = a.size``); returns ``max |dx[:n]|`` and whether all of ``dx``
    is finite."""
    n = a.size
    dmax = 0.0
    for i in range(n):
        out[i] = a[i] - dx[i]
        x = abs(dx[i])
        if x > dmax:
            dmax = x
    finite = True
    for i in range(dx.size):
        if not np.isfinite(dx[i]):
            finite = False
    return dmax, finite


@njit
def newton_matrix(K, wk, M, wm, C, wc, damped):
    """``K ← wk K + wm M (+ wc C)`` in place: the dense Newton matrix of the coordinates."""
    n = K.shape[0]
    for i in range(n):
        for j in range(n):
            s = K[i, j] * wk + wm * M[i, j]
            if damped:
                s = s + wc * C[i, j]
            K[i, j] = s
