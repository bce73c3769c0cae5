"""Fully parameterised ANCF plate: 4 corner nodes with (r, r_x, r_y, r_xy, r_z), 60 coordinates.

The mid-surface is the bicubic thin plate (:class:`~solver.elements.plate.Plate`, exactly a bicubic
Bézier patch, so B-spline surfaces still convert exactly); the transverse gradient ``r_z`` is
interpolated bilinearly and carries the material line through the thickness:

    r(x, y, z) = Σ_k H_k(x, y) e_k + z Σ_i L_i(x, y) r_z^i,   z ∈ [−h/2, h/2],

with ``H_k`` the 16 Hermite products of the plate and ``L_i`` the bilinear corner functions. With
r_z the element is *fully parameterised* (``[r_x r_y r_z]`` is square), which is what a rigid
crease needs: the constant gradient transformation ``[r_x r_y r_z]_j = [r_x r_y r_z]_i A`` of thesis
Eq. 3.7, as for beam kinks. The node keeps r_xy (unlike the 48-coordinate shell of Chrono's 3443,
r, r_x, r_y, r_z) because a bicubic patch needs its twist vectors to be represented exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from solver.elements.base import Element
from solver.elements.plate import Plate
from solver.errors import SolverError
from solver.quadrature import gauss_legendre, tensor_rule

__all__ = ["FullPlate"]

_CORNERS = np.array([(0, 0), (1, 0), (1, 1), (0, 1)], dtype=float)
# element column of each (node, kind): the plate's 4 kinds, then r_z, node by node
_PLATE_COLS = np.array([5 * n + k for n in range(4) for k in range(4)])
_Z_COLS = np.array([5 * n + 4 for n in range(4)])


@dataclass(frozen=True)
class FullPlate(Element):
    """Fully parameterised bicubic plate of constant ``thickness`` (m); sizes ``(n_el, 2)``."""

    thickness: float = 1.0
    name: ClassVar[str] = "fullplate"
    dim: ClassVar[int] = 3
    n_nodes: ClassVar[int] = 4
    node_kinds: ClassVar[tuple[str, ...]] = ("r", "r_x", "r_y", "r_xy", "r_z")
    fully_parameterised: ClassVar[bool] = True
    size_width: ClassVar[int] = 2

    def __post_init__(self) -> None:
        t = self.thickness
        if not (isinstance(t, (int, float)) and math.isfinite(t) and t > 0):
            raise SolverError(f"fullplate: thickness must be a positive number, got {t!r}")

    @property
    def mid_surface(self) -> Plate:
        """The thin plate of the same thickness (the r, r_x, r_y, r_xy part)."""
        return Plate(thickness=self.thickness)

    def _bilinear(self, x: np.ndarray, size: np.ndarray) -> tuple[np.ndarray, ...]:
        """``L (n_el, n_pts, 4)`` and ``∂L/∂x``, ``∂L/∂y`` (1/m), ``∂²L/∂x∂y`` (1/m²)."""
        a, b = size[:, 0:1, None], size[:, 1:2, None]
        xi, eta = x[..., 0:1] / a, x[..., 1:2] / b
        cx, cy = _CORNERS[:, 0], _CORNERS[:, 1]
        fx = cx * xi + (1 - cx) * (1 - xi)
        fy = cy * eta + (1 - cy) * (1 - eta)
        gx, gy = (2 * cx - 1) / a, (2 * cy - 1) / b
        return fx * fy, gx * fy, fx * gy, gx * gy + 0 * fx

    def _basis(self, x: np.ndarray, size: np.ndarray, order: int) -> list[np.ndarray]:
        plate = self.mid_surface._basis(x, size, order)
        L, Lx, Ly, Lxy = self._bilinear(x, size)
        z = x[..., 2:3]
        ne, npt = x.shape[:2]
        S = np.zeros((ne, npt, self.n_shape))
        S[..., _PLATE_COLS] = plate[0]
        S[..., _Z_COLS] = z * L
        out = [S]
        if order >= 1:
            d1 = np.zeros((ne, npt, 3, self.n_shape))
            d1[..., _PLATE_COLS] = plate[1]
            d1[..., 0, _Z_COLS], d1[..., 1, _Z_COLS], d1[..., 2, _Z_COLS] = z * Lx, z * Ly, L
            out.append(d1)
        if order >= 2:
            d2 = np.zeros((ne, npt, 3, 3, self.n_shape))
            d2[..., _PLATE_COLS] = plate[2]
            d2[..., 0, 1, _Z_COLS] = d2[..., 1, 0, _Z_COLS] = z * Lxy
            d2[..., 0, 2, _Z_COLS] = d2[..., 2, 0, _Z_COLS] = Lx
            d2[..., 1, 2, _Z_COLS] = d2[..., 2, 1, _Z_COLS] = Ly
            out.append(d2)
        return out

    def volume_rule(self, size: np.ndarray | float, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
        """n×n Gauss points over a×b times 2 through the thickness (exact for the mass matrix:
        degree ≤ 6 in x, y and ≤ 2 in z), ``x (n_el, 2n², 3)``, ``w (n_el, 2n²)`` in m³."""
        s = self.check_size(size)
        p, wp = tensor_rule(n, n)
        zeta, wz = gauss_legendre(2)
        x = np.zeros((s.shape[0], p.shape[0], 2, 3))
        x[..., :2] = p[None, :, None] * s[:, None, None, :]
        x[..., 2] = self.thickness * (zeta - 0.5)
        w = (np.prod(s, axis=1)[:, None, None] * self.thickness) * (wp[:, None] * wz[None])[None]
        return x.reshape(s.shape[0], -1, 3), w.reshape(s.shape[0], -1)
