"""Element base class, cross sections and the cubic Hermite / linear 1-D bases shared by all
elements.

An :class:`Element` instance describes one element *type* (with its section or thickness); every
method is vectorised over elements (sizes ``(n_el,)`` or ``(n_el, 2)``) and points. Shape functions
are scalar: ``r(x) = Σ_k S_k(x) e_k`` with nodal vectors ``e_k`` ordered node by node, kind by
kind, so the element nodal vector is ``e = [r^A, r_x^A, ..., r^B, ...]`` (each ``dim`` components).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from solver.errors import SolverError
from solver.quadrature import gauss_legendre, tensor_rule

__all__ = ["KIND_DERIVATIVE", "Element", "Section", "hermite_basis", "linear_basis"]

#: Which partial derivative of r each node kind stores, as a tuple of axis indices (0=x, 1=y, 2=z).
KIND_DERIVATIVE: dict[str, tuple[int, ...]] = {
    "r": (),
    "r_x": (0,),
    "r_y": (1,),
    "r_z": (2,),
    "r_xy": (0, 1),
}


@dataclass(frozen=True)
class Section:
    """Beam cross section: area and second moments about the centroid (principal axes y, z).

    Parameters
    ----------
    area : float
        A = ∫ dA in m².
    iy : float
        I_y = ∫ z² dA in m⁴ (bending about y; pairs with the r_z gradient).
    iz : float
        I_z = ∫ y² dA in m⁴ (bending about z; pairs with the r_y gradient; the planar moment).
    width, height : float or None
        Rectangle sides along z and y (m) when built by :meth:`rectangle`.
    """

    area: float
    iy: float
    iz: float
    width: float | None = None
    height: float | None = None

    def __post_init__(self) -> None:
        for key in ("area", "iy", "iz"):
            v = getattr(self, key)
            if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0):
                raise SolverError(f"Section: {key} must be a positive finite number, got {v!r}")

    @classmethod
    def rectangle(cls, width: float, height: float) -> Section:
        """Rectangle ``width`` (along z, out of plane in 2-D) × ``height`` (along y), in metres."""
        if not (width > 0 and height > 0):
            raise SolverError(
                f"Section.rectangle: width and height must be > 0, got {width}, {height}"
            )
        return cls(
            width * height, height * width**3 / 12.0, width * height**3 / 12.0, width, height
        )

    def rule(self) -> tuple[np.ndarray, np.ndarray]:
        """Four-point section rule ``(yz (4, 2) in m, weights (4,) in m²)``.

        It reproduces ∫1, ∫y, ∫z, ∫y², ∫z², ∫yz = A, 0, 0, I_z, I_y, 0 exactly, which is all the
        mass matrix needs (shape functions are at most linear in y and z). For a rectangle it is the
        2×2 Gauss rule.
        """
        sy, sz = math.sqrt(self.iz / self.area), math.sqrt(self.iy / self.area)
        yz = np.array([[-sy, -sz], [-sy, sz], [sy, -sz], [sy, sz]])
        return yz, np.full(4, self.area / 4.0)


def hermite_basis(xi: np.ndarray, l: np.ndarray, order: int = 2) -> np.ndarray:
    """Cubic Hermite functions ``[s1, l s2, s3, l s4]`` and their x-derivatives.

    Parameters
    ----------
    xi : ndarray, shape (n_el, n_pts)
        ξ = x / l.
    l : ndarray, shape (n_el, 1)
        Element lengths (m).
    order : int
        Highest derivative (0..3).

    Returns
    -------
    ndarray, shape (order+1, n_el, n_pts, 4)
        ``[k]`` is d^k/dx^k (1/m^k), columns (value A, slope A, value B, slope B).
    """
    x1, x2, x3 = xi, xi * xi, xi**3
    one = np.ones_like(xi)
    rows = [
        [1 - 3 * x2 + 2 * x3, l * (x1 - 2 * x2 + x3), 3 * x2 - 2 * x3, l * (x3 - x2)],
        [(-6 * x1 + 6 * x2) / l, 1 - 4 * x1 + 3 * x2, (6 * x1 - 6 * x2) / l, 3 * x2 - 2 * x1],
        [(-6 + 12 * x1) / l**2, (-4 + 6 * x1) / l, (6 - 12 * x1) / l**2, (6 * x1 - 2) / l],
        [12 * one / l**3, 6 * one / l**2, -12 * one / l**3, 6 * one / l**2],
    ]
    return np.stack([np.stack(np.broadcast_arrays(*r), axis=-1) for r in rows[: order + 1]])


def linear_basis(xi: np.ndarray, l: np.ndarray, order: int = 2) -> np.ndarray:
    """Linear functions ``[1 − ξ, ξ]`` and x-derivatives, shape ``(order+1, n_el, n_pts, 2)``."""
    one = np.ones_like(xi)
    rows = [[1 - xi, xi], [-one / l, one / l]] + [[0 * xi, 0 * xi]] * max(order - 1, 0)
    return np.stack([np.stack(r, axis=-1) for r in rows[: order + 1]])


@dataclass(frozen=True)
class Element:
    """One ANCF element type. Subclasses set the class attributes and implement :meth:`_basis`.

    Attributes
    ----------
    name : str
        ``"cable2d"``, ``"beam2d"``, ``"cable3d"``, ``"beam3d"``, ``"plate"``, ``"cubiclinear"``.
    dim : int
        Number of position components (2 or 3).
    n_nodes : int
    node_kinds : tuple of str
        Nodal vector kinds per node, e.g. ``("r", "r_x")``; see :data:`KIND_DERIVATIVE`.
    fully_parameterised : bool
        True when the nodal gradients span the whole space (J is square and invertible).
    size_width : int
        1 for line elements (length l), 2 for plates (a, b).
    """

    name: ClassVar[str] = ""
    dim: ClassVar[int] = 0
    n_nodes: ClassVar[int] = 2
    node_kinds: ClassVar[tuple[str, ...]] = ()
    fully_parameterised: ClassVar[bool] = False
    size_width: ClassVar[int] = 1

    # -- sizes -------------------------------------------------------------------------------------
    @property
    def n_shape(self) -> int:
        """Number of scalar shape functions, ``n_nodes · len(node_kinds)``."""
        return self.n_nodes * len(self.node_kinds)

    @property
    def n_coords(self) -> int:
        """Number of element nodal coordinates, ``n_shape · dim``."""
        return self.n_shape * self.dim

    @property
    def gradient_deficient(self) -> bool:
        """True when the element does not carry a full set of gradients (cables, plates)."""
        return not self.fully_parameterised

    def check_size(self, size: np.ndarray | float) -> np.ndarray:
        """Validate element sizes; returns ``(n_el,)`` (lines) or ``(n_el, 2)`` (plates) floats."""
        s = np.asarray(size, dtype=float)
        if self.size_width == 1:
            s = s.reshape(-1)
        else:
            s = s.reshape(-1, 2)
        if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
            raise SolverError(f"{self.name}: element sizes must be positive and finite")
        return s

    def _points(self, x: np.ndarray, n_el: int) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            x = x[:, None]
        if x.shape[-1] < 3:
            x = np.concatenate([x, np.zeros(x.shape[:-1] + (3 - x.shape[-1],))], axis=-1)
        if x.ndim == 2:
            x = np.broadcast_to(x, (n_el,) + x.shape)
        if x.ndim != 3 or x.shape[0] != n_el or x.shape[2] != 3:
            raise SolverError(f"{self.name}: points must have shape (n_pts, 3) or (n_el, n_pts, 3)")
        return x

    # -- shape functions ---------------------------------------------------------------------------
    def _basis(self, x: np.ndarray, size: np.ndarray, order: int) -> list[np.ndarray]:
        """Return ``[S (n_el,n_pts,n_shape), dS (...,3,n_shape), d2S
        (...,3,3,n_shape)][:order+1]``."""

        raise NotImplementedError

    def shape(self, x: np.ndarray, size: np.ndarray | float) -> np.ndarray:
        """Scalar shape functions ``S (n_el, n_pts, n_shape)`` at local points ``x`` in metres.

        ``x`` is ``(n_pts, 3)`` (same local point in every element) or ``(n_el, n_pts, 3)``:
        (along the axis from node A, y, z) for lines, (x, y, z) from corner A for plates.
        """
        s = self.check_size(size)
        return self._basis(self._points(x, s.shape[0]), s, 0)[0]

    def shape_derivatives(
        self, x: np.ndarray, size: np.ndarray | float, order: int = 1
    ) -> np.ndarray:
        """Shape-function derivatives: ``(n_el, n_pts, 3, n_shape)`` (order 1, 1/m) or
        ``(n_el, n_pts, 3, 3, n_shape)`` (order 2, 1/m²) with respect to (x, y, z)."""
        if order not in (1, 2):
            raise SolverError(f"{self.name}: shape_derivatives order must be 1 or 2, got {order}")
        s = self.check_size(size)
        return self._basis(self._points(x, s.shape[0]), s, order)[order]

    def shape_second(self, x: np.ndarray, size: np.ndarray | float) -> np.ndarray:
        """Second derivatives ``(n_el, n_pts, 3, 3, n_shape)`` (1/m²)."""
        return self.shape_derivatives(x, size, order=2)

    # -- geometry helpers --------------------------------------------------------------------------
    def node_points(self, size: np.ndarray | float) -> np.ndarray:
        """Local coordinates of the nodes, ``(n_el, n_nodes, 3)`` in metres."""
        s = self.check_size(size)
        out = np.zeros((s.shape[0], self.n_nodes, 3))
        if self.size_width == 1:
            out[:, 1, 0] = s
        else:  # corners counter-clockwise: (0,0), (a,0), (a,b), (0,b)
            out[:, 1, 0] = out[:, 2, 0] = s[:, 0]
            out[:, 2, 1] = out[:, 3, 1] = s[:, 1]
        return out

    def volume_rule(self, size: np.ndarray | float, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
        """Integration points and weights over the element volume.

        Returns
        -------
        x : ndarray, shape (n_el, n_q, 3)
            Local points (m).
        w : ndarray, shape (n_el, n_q)
            Weights (m³), summing to the element volume.
        """
        raise NotImplementedError

    def scalar_mass_matrix(self, size: np.ndarray | float, rho: float) -> np.ndarray:
        """Mass matrix per direction ``(n_el, n_shape, n_shape)`` in kg, so that M = M̂ ⊗ I_dim.

        Integrated with a 4-point Gauss rule per in-plane direction (exact for the degree-6
        products of cubic functions) times the exact section rule.
        """
        if not (np.isfinite(rho) and rho > 0):
            raise SolverError(f"{self.name}: density rho must be positive, got {rho!r}")
        x, w = self.volume_rule(size)
        s = self._basis(x, self.check_size(size), 0)[0]
        return rho * np.einsum("eq,eqa,eqb->eab", w, s, s)

    def mass_matrix(self, size: np.ndarray | float, rho: float) -> np.ndarray:
        """Constant consistent mass matrix ``(n_el, n_coords, n_coords)`` in kg, ``M̂ ⊗ I_dim``."""
        scalar = self.scalar_mass_matrix(size, rho)
        return np.einsum("eab,ij->eaibj", scalar, np.eye(self.dim)).reshape(
            scalar.shape[0], self.n_coords, self.n_coords
        )


def line_rule(size: np.ndarray, section: Section, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Gauss rule along the axis × the section rule, ``x (n_el, 4n, 3)``, ``w (n_el, 4n)``."""
    xi, wx = gauss_legendre(n)
    yz, wa = section.rule()
    l = size[:, None, None]
    x = np.zeros((size.shape[0], n, 4, 3))
    x[..., 0] = l[..., 0:1] * xi[:, None][None]
    x[..., 1:] = yz[None, None]
    w = size[:, None, None] * wx[None, :, None] * wa[None, None, :]
    return x.reshape(size.shape[0], 4 * n, 3), w.reshape(size.shape[0], 4 * n)


def plane_rule(size: np.ndarray, thickness: float, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss rule over a×b times the thickness, ``x (n_el, n², 3)``, ``w (n_el, n²)``."""
    p, w = tensor_rule(n, n)
    x = np.zeros((size.shape[0], p.shape[0], 3))
    x[..., :2] = p[None] * size[:, None, :]
    return x, thickness * np.prod(size, axis=1)[:, None] * w[None]
