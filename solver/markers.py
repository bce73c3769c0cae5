"""Markers: the only way items refer to points of other items (mesh, bodies, ground).

A marker evaluates, at ``(t, q)``, its global position ``r (d,)``, the Jacobian ``∂r/∂q (d, n)``
and the curvature of ``r`` in ``q`` where it is not linear; with ``v`` its velocity.

* :class:`MeshPoint` — a material point of the ANCF mesh, ``r = S(x) e``, ``e = B q + b(t)``;
* :class:`BodyPoint` — a point ``s`` of a planar body's frame, ``r = x + R(θ) s``;
* :class:`SpatialBodyPoint` — a point of a spatial body in natural coordinates, ``r + A s``,
  linear in them;
* :class:`GroundPoint` — a fixed point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from solver.bodies import rotation2d
from solver.errors import SolverError
from solver.items import SystemView

__all__ = ["BodyPoint", "GroundPoint", "MeshPoint", "SpatialBodyPoint", "kron_rows"]


def kron_rows(shape_row: np.ndarray, d: int) -> np.ndarray:
    """Row of scalar shape functions → ``(d, n_shape·d)`` matrix ``S`` with ``r = S e``."""
    return np.kron(shape_row[None, :], np.eye(d))


@dataclass(frozen=True)
class MeshPoint:
    """Material point of a mesh: element index, local point ``x (3,)`` [m] and the index of the
    system's flexible part the mesh is (0: the first)."""

    element: int
    x: tuple[float, ...] = (0.0, 0.0, 0.0)
    part: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", tuple(float(v) for v in self.x) + (0.0,) * (3 - len(self.x)))

    def dim(self, view: SystemView) -> int:
        """Number of position components (the mesh's)."""
        return view.part(self.part).model.mesh.element.dim

    def _S(self, view: SystemView) -> np.ndarray:
        view = view.part(self.part)
        return kron_rows(view.fixed_shape(self.element, self.x, 0), self.dim(view))

    def evaluate(self, view: SystemView, t: float, q: np.ndarray):
        """Position ``(d,)``, Jacobian ``(d, n)`` and the curvature (None: linear in q)."""
        view = view.part(self.part)
        S = self._S(view)
        e = view.mesh_coordinates(t, q)[view.element_rows(self.element)]
        return S @ e, view.lift(self.element, S), None

    def gradient(self, view: SystemView, t: float, q: np.ndarray):
        """``r_x`` ``(d,)`` at the point and its constant Jacobian ``(d, n)`` (a mesh point's
        orientation: what a fixed joint to a body holds)."""
        view = view.part(self.part)
        d = self.dim(view)
        Sx = kron_rows(view.fixed_shape(self.element, self.x, 1)[0], d)
        e = view.mesh_coordinates(t, q)[view.element_rows(self.element)]
        return Sx @ e, view.lift(self.element, Sx)

    def frame(self, view: SystemView, t: float, q: np.ndarray):
        """Gradients ``F = [r_x r_y r_z]`` ``(3, 3)`` at the point and ``∂F/∂q`` ``(3, 3, n)``
        (constant: the gradients are linear in ``q``). Spatial elements with the three
        gradients only (``beam3d``): a cable has no section to carry a frame."""
        view = view.part(self.part)
        el = view.model.mesh.element
        if el.dim != 3 or len(el.node_kinds) < 4:
            raise SolverError(
                f"marker on element {self.element}: a {el.name} element has no frame "
                "(r_x, r_y, r_z); spatial joints need beam3d"
            )
        dS = view.fixed_shape(self.element, self.x, 1)  # (3 derivatives, n_shape)
        e = view.mesh_coordinates(t, q)[view.element_rows(self.element)]
        F = np.stack([kron_rows(dS[k], 3) @ e for k in range(3)], axis=1)
        J = np.stack([view.lift(self.element, kron_rows(dS[k], 3)) for k in range(3)], axis=1)
        return F, J

    def velocity(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``ṙ = S ė`` ``(d,)`` [m/s] (includes prescribed mesh motion)."""
        view = view.part(self.part)
        _, ed = view.mesh_state(t, q, v)
        return self._S(view) @ ed[view.element_rows(self.element)]


@dataclass(frozen=True)
class BodyPoint:
    """Point ``s (2,)`` [m] in the frame of a planar body (coordinates ``x, y, θ``)."""

    body: str
    s: tuple[float, float] = (0.0, 0.0)

    def dim(self, view: SystemView) -> int:
        """2."""
        return 2

    def evaluate(self, view: SystemView, t: float, q: np.ndarray):
        """Position, Jacobian ``(2, n)`` and ``(index of θ, ∂²r/∂θ² (2,))``."""
        view.body(self.body, "marker")
        ix, iy, it = view.body_index[self.body]
        Rs = rotation2d(q[it]) @ np.asarray(self.s, dtype=float)
        J = np.zeros((2, view.n))
        J[0, ix] = J[1, iy] = 1.0
        J[:, it] = [-Rs[1], Rs[0]]
        return np.array([q[ix], q[iy]]) + Rs, J, (it, -Rs)

    def velocity(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``ẋ + θ̇ R' s`` ``(2,)`` [m/s]."""
        _, J, _ = self.evaluate(view, t, q)
        return J @ v


@dataclass(frozen=True)
class SpatialBodyPoint:
    """Point ``s (3,)`` [m] in the frame of a spatial body:
    ``r + A s = r + s₁u + s₂v + s₃w`` — linear in the natural coordinates."""

    body: str
    s: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def dim(self, view: SystemView) -> int:
        """3."""
        return 3

    def evaluate(self, view: SystemView, t: float, q: np.ndarray):
        """Position ``(3,)``, constant Jacobian ``(3, n)``, no curvature."""
        view.body(self.body, "marker")
        idx = view.body_index[self.body]
        J = np.zeros((3, view.n))
        J[:, idx] = np.hstack([np.eye(3)] + [self.s[k] * np.eye(3) for k in range(3)])
        return J[:, idx] @ q[idx], J, None

    def velocity(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``J v`` ``(3,)`` [m/s]."""
        return self.evaluate(view, t, q)[1] @ v

    def frame(self, view: SystemView, t: float, q: np.ndarray):
        """``A = [u v w]`` ``(3, 3)`` and ``∂A/∂q`` ``(3, 3, n)`` (constant)."""
        view.body(self.body, "marker")
        idx = view.body_index[self.body]
        J = np.zeros((3, 3, view.n))
        for k in range(3):
            J[:, k, idx[3 + 3 * k : 6 + 3 * k]] = np.eye(3)
        return q[idx[3:12]].reshape(3, 3).T, J


@dataclass(frozen=True)
class GroundPoint:
    """Fixed point of the ground [m]."""

    point: tuple[float, ...]

    def dim(self, view: SystemView) -> int:
        """The number of coordinates given."""
        return len(self.point)

    def evaluate(self, view: SystemView, t: float, q: np.ndarray):
        """Constant position, zero Jacobian."""
        p = np.asarray(self.point, dtype=float)
        return p, np.zeros((p.size, view.n)), None

    def frame(self, view: SystemView, t: float, q: np.ndarray):
        """The world axes and a zero derivative ``(3, 3, n)``."""
        return np.eye(3), np.zeros((3, 3, view.n))

    def velocity(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Zero."""
        return np.zeros(len(self.point))
