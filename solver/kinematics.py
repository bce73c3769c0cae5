"""Kinematics at points of ANCF elements: positions, gradients, deformation gradient and strains.

All functions are vectorised over elements and points. ``e`` is the batch of element nodal vectors
``(n_el, n_coords)`` (see :meth:`solver.mesh.Mesh.element_coordinates`), ``e0`` the reference ones,
``size`` the element sizes and ``x`` local points ``(n_pts, 3)`` or ``(n_el, n_pts, 3)`` in metres.
The reference configuration is the stress-free state: ``F = J J0⁻¹`` with ``J = ∂r/∂x``,
``J0 = ∂X/∂x`` (Shabana), so curved or non-arc-length references carry no initial strain.
"""

from __future__ import annotations

import numpy as np

from solver.elements.base import Element
from solver.errors import SolverError
from solver.tolerances import PARALLEL_TOL

__all__ = [
    "axial_strain",
    "curvature",
    "deformation_gradient",
    "gradient",
    "green_lagrange",
    "jacobian",
    "position",
    "reference_axis",
    "second_gradient",
    "skew",
    "tangent_frame",
]


def skew(a: np.ndarray) -> np.ndarray:
    """``[a]ₓ`` ``(..., 3, 3)`` of vectors ``a (..., 3)``: ``[a]ₓ b = a × b``."""
    a = np.asarray(a, dtype=float)
    out = np.zeros(a.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -a[..., 2], a[..., 1], -a[..., 0]
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = a[..., 2], -a[..., 1], a[..., 0]
    return out


def reference_axis(t: np.ndarray) -> np.ndarray:
    """The coordinate axis least aligned with each tangent, ``(..., 3)`` unit vectors.

    The default up-vector of :func:`tangent_frame`: it is never parallel to ``t`` (its angle to
    ``t`` is at least arccos(1/√3) ≈ 54.7°), so the frame built from it is well conditioned.
    """
    t = np.asarray(t, dtype=float)
    return np.eye(t.shape[-1])[np.argmin(np.abs(t), axis=-1)]


def tangent_frame(t: np.ndarray, up: np.ndarray | None = None, name: str = "frame") -> np.ndarray:
    """Orthonormal frame from a tangent and a reference up-vector, vectorised.

    The one construction of reference frames of the project (mesh node vectors, converted beams,
    pictures of cable sections).

    Parameters
    ----------
    t : (..., d) float, d = 2 or 3
        Tangents, any non-zero length.
    up : (..., 3) float, optional
        3-D only: the frame's second axis is the unit part of ``up`` normal to ``t`` (Gram–Schmidt).
        None: :func:`reference_axis` of ``t``.
    name : str
        Names the caller in the error message.

    Returns
    -------
    (..., d, d) float
        Rows ``t̂, n̂`` (2-D: ``n̂`` is ``t̂`` turned by +90°) and in 3-D ``b̂ = t̂ × n̂``.

    Raises
    ------
    SolverError
        If ``up`` is parallel to ``t`` (within :data:`~solver.tolerances.PARALLEL_TOL`).
    """
    t = np.asarray(t, dtype=float)
    t = t / np.linalg.norm(t, axis=-1, keepdims=True)
    if t.shape[-1] == 2:
        return np.stack([t, np.stack([-t[..., 1], t[..., 0]], axis=-1)], axis=-2)
    up = reference_axis(t) if up is None else np.asarray(up, dtype=float)
    n = up - np.sum(up * t, axis=-1, keepdims=True) * t
    size = np.linalg.norm(n, axis=-1, keepdims=True)
    if np.any(size <= PARALLEL_TOL * np.linalg.norm(up, axis=-1, keepdims=True)):
        raise SolverError(f"{name}: the reference vector is parallel to the tangent")
    n = n / size
    return np.stack([t, n, np.cross(t, n)], axis=-2)


def _nodal(element: Element, e: np.ndarray) -> np.ndarray:
    e = np.asarray(e, dtype=float)
    if e.ndim == 1:
        e = e[None]
    if e.shape[-1] != element.n_coords:
        raise SolverError(
            f"{element.name}: element vectors must have {element.n_coords} coordinates, "
            f"got {e.shape[-1]}"
        )
    return e.reshape(e.shape[0], element.n_shape, element.dim)


def position(element: Element, e: np.ndarray, size: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Positions ``r (n_el, n_pts, dim)`` in metres."""
    return np.einsum("eps,esi->epi", element.shape(x, size), _nodal(element, e))


def gradient(element: Element, e: np.ndarray, size: np.ndarray, x: np.ndarray) -> np.ndarray:
    """All first derivatives ``∂r_i/∂x_j`` as ``(n_el, n_pts, dim, 3)`` (dimensionless)."""
    ds = element.shape_derivatives(x, size)
    return np.einsum("epjs,esi->epij", ds, _nodal(element, e))


def second_gradient(element: Element, e: np.ndarray, size: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Second derivatives ``∂²r_i/∂x_j∂x_k`` as ``(n_el, n_pts, dim, 3, 3)`` in 1/m."""
    d2 = element.shape_second(x, size)
    return np.einsum("epjks,esi->epijk", d2, _nodal(element, e))


def _parameter_count(element: Element) -> int:
    """Number of local directions the element parameterises (1 line, 2 surface, dim if full)."""
    if element.fully_parameterised:
        return element.dim
    return 2 if "r_y" in element.node_kinds else 1


def jacobian(element: Element, e: np.ndarray, size: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Gradients along the parameterised directions, ``(n_el, n_pts, dim, k)``.

    ``k = dim`` for fully parameterised elements (square J), 1 for cables, 2 for plates and the
    spatial cubic×linear strip.
    """
    return gradient(element, e, size, x)[..., : _parameter_count(element)]


def deformation_gradient(
    element: Element, e: np.ndarray, e0: np.ndarray, size: np.ndarray, x: np.ndarray
) -> np.ndarray:
    """Deformation gradient ``F = J J0⁻¹`` ``(n_el, n_pts, dim, dim)`` (fully parameterised
    only)."""
    if not element.fully_parameterised:
        raise SolverError(
            f"{element.name}: deformation gradient needs a fully parameterised element "
            "(beam2d, beam3d, cubiclinear dim=2); use green_lagrange for gradient-deficient ones"
        )
    j, j0 = jacobian(element, e, size, x), jacobian(element, e0, size, x)
    # F J0 = J  ->  J0ᵀ Fᵀ = Jᵀ
    return np.swapaxes(np.linalg.solve(np.swapaxes(j0, -1, -2), np.swapaxes(j, -1, -2)), -1, -2)


def green_lagrange(
    element: Element, e: np.ndarray, e0: np.ndarray, size: np.ndarray, x: np.ndarray
) -> np.ndarray:
    """Green–Lagrange strain ``(n_el, n_pts, k, k)``.

    Fully parameterised: ``E = ½(FᵀF − I)`` in the global frame (k = dim). Gradient deficient:
    the strain of the line/surface in an orthonormal frame of the reference tangent space,
    ``E = ½ L⁻ᵀ (JᵀJ − J0ᵀJ0) L⁻¹`` with ``J0 = Q L`` (thin QR); for a cable this is
    ``ε = ½(|r_x|²/|R_x|² − 1)``. Both vanish exactly under rigid motions of ``e0``.
    """
    if element.fully_parameterised:
        f = deformation_gradient(element, e, e0, size, x)
        return 0.5 * (np.swapaxes(f, -1, -2) @ f - np.eye(element.dim))
    j, j0 = jacobian(element, e, size, x), jacobian(element, e0, size, x)
    _, l = np.linalg.qr(j0)
    diff = np.swapaxes(j, -1, -2) @ j - np.swapaxes(j0, -1, -2) @ j0
    linv = np.linalg.inv(l)
    return 0.5 * np.swapaxes(linv, -1, -2) @ diff @ linv


def axial_strain(
    element: Element, e: np.ndarray, e0: np.ndarray, size: np.ndarray, x: np.ndarray
) -> np.ndarray:
    """Axial Green strain ``ε = ½(r_x·r_x / R_x·R_x − 1)`` ``(n_el, n_pts)`` (thesis Eq. 4.8 with
    the reference as the stress-free state; reduces to ½(r_xᵀr_x − 1) for an arc-length
    reference)."""
    rx = gradient(element, e, size, x)[..., 0]
    rx0 = gradient(element, e0, size, x)[..., 0]
    return 0.5 * (np.einsum("epi,epi->ep", rx, rx) / np.einsum("epi,epi->ep", rx0, rx0) - 1.0)


def curvature(element: Element, e: np.ndarray, size: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Centre-line curvature ``κ = (r_x × r_xx)/|r_x|³`` ``(n_el, n_pts)`` in 1/m.

    Signed (about +z) for planar elements, the magnitude in 3-D (thesis Eq. 4.10 with
    f = |r_x × r_xx|). Subtract the reference value for the curvature change.
    """
    rx = gradient(element, e, size, x)[..., 0]
    rxx = second_gradient(element, e, size, x)[..., 0, 0]
    norm3 = np.einsum("epi,epi->ep", rx, rx) ** 1.5
    if element.dim == 2:
        return (rx[..., 0] * rxx[..., 1] - rx[..., 1] * rxx[..., 0]) / norm3
    return np.linalg.norm(np.cross(rx, rxx), axis=-1) / norm3
