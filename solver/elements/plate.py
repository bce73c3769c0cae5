"""Bicubic thin ANCF plate: 4 corner nodes with (r, r_x, r_y, r_xy), 48 coordinates.

Shape functions are tensor products ``H_α(x/a) H_β(y/b)`` of the cubic Hermite set, so the
element is
exactly a bicubic Bézier patch (reference §1.4). Corners are numbered counter-clockwise from
the origin:
A (0, 0), B (a, 0), C (a, b), D (0, b).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from solver.elements.base import Element, hermite_basis, plane_rule
from solver.errors import SolverError

__all__ = ["Plate"]

_CORNERS = ((0, 0), (1, 0), (1, 1), (0, 1))
# kind -> (slope in x, slope in y)
_KIND_SLOPES = {"r": (0, 0), "r_x": (1, 0), "r_y": (0, 1), "r_xy": (1, 1)}


@dataclass(frozen=True)
class Plate(Element):
    """Bicubic thin plate of constant ``thickness`` (m); sizes ``(n_el, 2)`` = (a, b)."""

    thickness: float = 1.0
    name: ClassVar[str] = "plate"
    dim: ClassVar[int] = 3
    n_nodes: ClassVar[int] = 4
    node_kinds: ClassVar[tuple[str, ...]] = ("r", "r_x", "r_y", "r_xy")
    size_width: ClassVar[int] = 2

    def __post_init__(self) -> None:
        t = self.thickness
        if not (isinstance(t, (int, float)) and math.isfinite(t) and t > 0):
            raise SolverError(f"plate: thickness must be a positive number, got {t!r}")

    def _columns(self) -> tuple[np.ndarray, np.ndarray]:
        cx, cy = [], []
        for i, j in _CORNERS:
            for kind in self.node_kinds:
                sx, sy = _KIND_SLOPES[kind]
                cx.append(2 * i + sx)
                cy.append(2 * j + sy)
        return np.array(cx), np.array(cy)

    def _basis(self, x: np.ndarray, size: np.ndarray, order: int) -> list[np.ndarray]:
        a, b = size[:, 0:1], size[:, 1:2]
        cx, cy = self._columns()
        hx = hermite_basis(x[..., 0] / a, a, order)[..., cx]  # (order+1, n_el, n_pts, 16)
        hy = hermite_basis(x[..., 1] / b, b, order)[..., cy]
        out = [hx[0] * hy[0]]
        if order >= 1:
            d1 = np.zeros(hx.shape[1:3] + (3, self.n_shape))
            d1[..., 0, :] = hx[1] * hy[0]
            d1[..., 1, :] = hx[0] * hy[1]
            out.append(d1)
        if order >= 2:
            d2 = np.zeros(hx.shape[1:3] + (3, 3, self.n_shape))
            d2[..., 0, 0, :] = hx[2] * hy[0]
            d2[..., 1, 1, :] = hx[0] * hy[2]
            d2[..., 0, 1, :] = d2[..., 1, 0, :] = hx[1] * hy[1]
            out.append(d2)
        return out

    def volume_rule(self, size: np.ndarray | float, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
        """4×4 Gauss rule over a×b (exact for bicubic products) times the thickness."""
        return plane_rule(self.check_size(size), self.thickness, n)
