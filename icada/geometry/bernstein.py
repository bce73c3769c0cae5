"""Bernstein-form kernels on Bézier segments: products, elevation, power form, derivatives.

A segment is given by its homogeneous Bézier points ``H (nseg, p+1, d+1)`` (as
:meth:`BSplineCurve.bezier_segments` returns them) on the local parameter ``t in [0, 1]``. The
derivative of a rational segment ``C = A / w`` is ``(A' w - A w') / w²``; its numerator and
denominator are polynomials whose Bernstein coefficients follow from exact products, so the
hodograph of a NURBS curve is again a NURBS curve (of degree 2p), and the extremes of every
coordinate are roots of a polynomial (exact bounding boxes).
"""

from __future__ import annotations

from math import comb

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "product",
    "elevate",
    "to_power",
    "derivative_numerator",
    "rational_hodograph",
    "extreme_parameters",
]

FloatArray = NDArray[np.float64]


def product(a: FloatArray, b: FloatArray) -> FloatArray:
    """Bernstein coefficients of the product of two polynomials given in Bernstein form.

    Parameters
    ----------
    a : (..., m+1, k) float
        Degree-m coefficients along axis -2, k independent columns.
    b : (..., n+1, k) float
        Degree-n coefficients, broadcastable against ``a`` in the leading and last axes.

    Returns
    -------
    (..., m+n+1, k) float
        ``c_l = sum_{i+j=l} C(m,i) C(n,j) / C(m+n,l) a_i b_j``.
    """
    m, n = a.shape[-2] - 1, b.shape[-2] - 1
    shape = np.broadcast_shapes(a.shape[:-2], b.shape[:-2]) + (m + n + 1,)
    out = np.zeros(shape + (np.broadcast_shapes(a.shape[-1:], b.shape[-1:])[0],))
    for i in range(m + 1):
        for j in range(n + 1):
            c = comb(m, i) * comb(n, j) / comb(m + n, i + j)
            out[..., i + j, :] += c * a[..., i, :] * b[..., j, :]
    return out


def elevate(a: FloatArray) -> FloatArray:
    """Degree elevation by one of Bernstein coefficients ``(..., q+1, k) -> (..., q+2, k)``."""
    q = a.shape[-2] - 1
    i = np.arange(q + 2)[:, None] / (q + 1)
    pad = np.zeros(a.shape[:-2] + (1, a.shape[-1]))
    lower = np.concatenate([pad, a], axis=-2)  # a_{i-1}
    upper = np.concatenate([a, pad], axis=-2)  # a_i
    return i * lower + (1.0 - i) * upper


def to_power(a: FloatArray) -> FloatArray:
    """Power-basis coefficients ``sum_j c_j t^j`` of Bernstein coefficients along axis -2.

    Returns
    -------
    (..., q+1, k) float, the coefficient of t^j at index j.
    """
    q = a.shape[-2] - 1
    M = np.zeros((q + 1, q + 1))  # M[i, j]: coefficient of t^j in B_{i,q}
    for i in range(q + 1):
        for j in range(i, q + 1):
            M[i, j] = comb(q, i) * comb(q - i, j - i) * (-1) ** (j - i)
    return np.einsum("ij,...ik->...jk", M, a)


def derivative_numerator(H: FloatArray, rational: bool) -> tuple[FloatArray, FloatArray]:
    """Numerator and denominator of ``dC/dt`` on each segment, in Bernstein form in t.

    Parameters
    ----------
    H : (nseg, p+1, d+1) float
        Homogeneous Bézier points ``[w·P, w]``.
    rational : bool
        False: ``w = 1`` and the numerator is ``A'`` of degree p-1 with denominator 1.

    Returns
    -------
    num : (nseg, q+1, d) float
        Degree ``q = p-1`` (polynomial) or ``2p-1`` (rational): ``A' w - A w'``.
    den : (nseg, q'+1, 1) float
        ``1`` (degree 0) or ``w²`` (degree 2p).
    """
    p = H.shape[1] - 1
    dH = p * (H[:, 1:] - H[:, :-1])
    if not rational:
        return dH[..., :-1], np.ones((H.shape[0], 1, 1))
    A, w = H[..., :-1], H[..., -1:]
    num = product(dH[..., :-1], w) - product(A, dH[..., -1:])
    return num, product(w, w)


def rational_hodograph(spans: FloatArray, H: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Homogeneous Bézier points of ``dC/du`` of rational segments: degree 2p, weights ``w²``.

    Parameters
    ----------
    spans : (nseg, 2) float
        Parameter interval of each segment (``dC/du = dC/dt / (u1 - u0)``).
    H : (nseg, p+1, d+1) float

    Returns
    -------
    points : (nseg, 2p+1, d) float
        Cartesian control points of the derivative segments, in [length]/[u].
    weights : (nseg, 2p+1) float
        Positive (products of positive weights).
    """
    num, den = derivative_numerator(H, True)
    num = elevate(num) / (spans[:, 1] - spans[:, 0])[:, None, None]
    return num / den, den[..., 0]


def extreme_parameters(num: FloatArray, rel: float = 1e-13) -> list[FloatArray]:
    """Local parameters ``t in [0, 1]`` where a coordinate of each segment may be extreme.

    Parameters
    ----------
    num : (nseg, q+1, d) float
        Bernstein coefficients of the derivative numerators (:func:`derivative_numerator`).
    rel : float
        Power coefficients below ``rel`` times the largest are dropped from the top (they are
        rounding left by cancellation, not a higher degree).

    Returns
    -------
    list of (r_e,) float, one per segment
        0, 1 and the real roots in [0, 1] of every coordinate. Near-real roots are kept generously:
        a superfluous candidate is still a point of the curve, so it never makes a box wrong.
    """
    power = to_power(num)
    out = []
    for e in range(num.shape[0]):
        ts = [np.array([0.0, 1.0])]
        for c in range(num.shape[2]):
            coef = power[e, :, c]
            big = np.abs(coef).max()
            if big == 0.0:
                continue
            keep = np.flatnonzero(np.abs(coef) > rel * big)
            coef = coef[: keep[-1] + 1]
            if coef.size < 2:
                continue
            r = np.polynomial.polynomial.polyroots(coef)
            r = r.real[np.abs(r.imag) <= 1e-6]
            ts.append(np.clip(r[(r >= -1e-9) & (r <= 1 + 1e-9)], 0.0, 1.0))
        out.append(np.unique(np.concatenate(ts)))
    return out
