"""Gauss–Legendre and Gauss–Lobatto rules on [0, 1] and their tensor products (cached).

Every rule is returned as ``(points, weights)`` with points ``(n,)`` (1-D) or ``(n, k)`` (tensor) in
[0, 1] and weights summing to 1, so ``∫_0^l f dx ≈ l Σ w_i f(l x_i)``. Arrays are read-only
because the
cache hands out the same objects to every caller.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import legendre

from solver.errors import SolverError

__all__ = ["gauss_legendre", "gauss_lobatto", "tensor_rule"]


def _frozen(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    for a in arrays:
        a.setflags(write=False)
    return arrays


@lru_cache(maxsize=64)
def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre rule with ``n`` points on [0, 1], exact for polynomials of degree ``2n − 1``.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 1``.

    Returns
    -------
    points : ndarray, shape (n,)
    weights : ndarray, shape (n,)
        Sum to 1.
    """
    if int(n) != n or n < 1:
        raise SolverError(f"gauss_legendre: number of points must be a positive integer, got {n!r}")
    x, w = legendre.leggauss(int(n))
    return _frozen(0.5 * (x + 1.0), 0.5 * w)  # type: ignore[return-value]


@lru_cache(maxsize=64)
def gauss_lobatto(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Lobatto rule with ``n >= 2`` points on [0, 1] (end points included), exact to
    degree ``2n − 3``.

    Interior points are the roots of ``P'_{n−1}``, weights ``2 / (n (n−1) P_{n−1}(x)²)`` on [−1, 1].

    Returns
    -------
    points : ndarray, shape (n,)
    weights : ndarray, shape (n,)
        Sum to 1.
    """
    if int(n) != n or n < 2:
        raise SolverError(f"gauss_lobatto: number of points must be an integer >= 2, got {n!r}")
    n = int(n)
    c = np.zeros(n)
    c[-1] = 1.0  # P_{n-1}
    interior = legendre.legroots(legendre.legder(c)) if n > 2 else np.empty(0)
    x = np.concatenate(([-1.0], np.sort(interior.real), [1.0]))
    w = 2.0 / (n * (n - 1) * legendre.legval(x, c) ** 2)
    return _frozen(0.5 * (x + 1.0), 0.5 * w)  # type: ignore[return-value]


@lru_cache(maxsize=64)
def tensor_rule(*orders: int, kind: str = "legendre") -> tuple[np.ndarray, np.ndarray]:
    """Tensor product of 1-D rules on [0, 1]^k, first direction varying slowest.

    Parameters
    ----------
    *orders : int
        Number of points per direction.
    kind : {"legendre", "lobatto"}

    Returns
    -------
    points : ndarray, shape (prod(orders), k)
    weights : ndarray, shape (prod(orders),)
    """
    rules = {"legendre": gauss_legendre, "lobatto": gauss_lobatto}
    if kind not in rules:
        raise SolverError(f"tensor_rule: kind must be 'legendre' or 'lobatto', got {kind!r}")
    if not orders:
        raise SolverError("tensor_rule: at least one direction is required")
    pts = [rules[kind](n) for n in orders]
    grids = np.meshgrid(*[p for p, _ in pts], indexing="ij")
    wgrid = np.meshgrid(*[w for _, w in pts], indexing="ij")
    points = np.stack([g.ravel() for g in grids], axis=1)
    weights = np.prod(np.stack([g.ravel() for g in wgrid], axis=1), axis=1)
    return _frozen(points, weights)  # type: ignore[return-value]
