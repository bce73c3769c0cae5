"""Joints in space between two markers: revolute, prismatic and fixed about any axis.

A spherical joint is :class:`solver.joints.PinJoint` of two spatial markers (``r₁ = r₂``). The
joints here add orientation conditions. Every direction of a spatial item is linear in the system
coordinates — a :class:`~solver.bodies.SpatialBody`'s frame ``[u v w]`` is made of its natural
coordinates, an ANCF ``beam3d`` element's frame ``[r_x r_y r_z]`` of its nodal coordinates, the
ground's is constant — so each condition is bilinear, ``Φ = (F₁ a)·(F₂ b)``, with a constant
second derivative: the force Jacobian is exact and the joint needs no rotation parameters.

The local directions come once from the reference configuration (the mesh's reference, the
bodies' initial poses): the joint's global ``axis`` and two unit normals ``n, m`` to it, each
expressed in both markers' frames (``F₀⁻¹ a``). Conditions (all zero in the reference):

* revolute: ``r₁ − r₂`` (3) and ``(F₁a₁)·(F₂n₂)``, ``(F₁a₁)·(F₂m₂)`` (2): 5 equations, one
  rotation about the axis left;
* prismatic: the three orientation conditions ``(F₁a₁)·(F₂n₂)``, ``(F₁a₁)·(F₂m₂)``,
  ``(F₁n₁)·(F₂m₂)`` and ``(r₂ − r₁)·(F₁n₁) − c_n``, ``(r₂ − r₁)·(F₁m₁) − c_m`` (the offset
  normal to the axis kept): 5 equations, one translation along the axis left;
* fixed: ``r₁ − r₂`` (3) and the three orientation conditions: 6 equations.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from solver.errors import SolverError
from solver.items import SystemView
from solver.tolerances import FRAME_SINGULAR_TOL

__all__ = ["SpatialFixedJoint", "SpatialPrismaticJoint", "SpatialRevoluteJoint"]


def _normals(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing ``axis`` to a right-handed orthonormal triad."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    n = np.cross(axis, helper)
    n /= np.linalg.norm(n)
    return n, np.cross(axis, n)


@dataclass(frozen=True)
class _SpatialJoint:
    """Shared machinery: positions, frames and the bilinear conditions."""

    first: object
    second: object
    axis: tuple = (0.0, 0.0, 1.0)
    name: str = "joint"
    _local: dict = field(default_factory=dict, compare=False, repr=False)

    n_extra = 0
    #: whether the two points coincide (3 position rows)
    pinned = True
    #: orientation conditions: pairs (direction of the first, direction of the second) among
    #: a, n, m (0, 1, 2)
    pairs: ClassVar[tuple] = ()
    #: offset conditions (r₂ − r₁)·(F₁ d₁) − c for the directions d of the first
    offsets: ClassVar[tuple] = ()

    def __post_init__(self) -> None:
        a = np.asarray(self.axis, dtype=float).reshape(-1)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
            raise SolverError(f"joint {self.name!r}: axis must be 3 finite numbers, not all 0")
        object.__setattr__(self, "axis", tuple(a / np.linalg.norm(a)))

    def n_equations(self, view: SystemView) -> int:
        """Position rows (3 if the points coincide) + orientation and offset rows."""
        for marker in (self.first, self.second):
            if marker.dim(view) != 3 or not hasattr(marker, "frame"):
                raise SolverError(
                    f"joint {self.name!r}: spatial joints need spatial markers with a frame "
                    f"(spatial bodies, beam3d mesh points or the ground), got {marker!r}"
                )
        self._local.clear()  # measured again in each system's reference (one system per joint)
        self._reference(view)
        return 3 * self.pinned + len(self.pairs) + len(self.offsets)

    def initial_extra(self, ctx: SystemView, q: np.ndarray) -> np.ndarray:
        """No extra coordinates."""
        return np.zeros(0)

    def _reference(self, view: SystemView) -> dict:
        """Local directions ``(3 markers' frames, 3 directions)`` and the offsets, from the
        reference configuration."""
        if "dirs" not in self._local:
            x0 = view.system.reference_coordinates()
            a = np.asarray(self.axis)
            triad = np.stack([a, *_normals(a)], axis=1)  # columns a, n, m
            dirs = []
            for marker in (self.first, self.second):
                F = marker.frame(view, 0.0, x0)[0]
                scale = np.prod(np.linalg.norm(F, axis=0))
                if not scale or abs(np.linalg.det(F)) < FRAME_SINGULAR_TOL * scale:
                    raise SolverError(f"joint {self.name!r}: a marker's frame is singular")
                dirs.append(np.linalg.solve(F, triad))  # local coefficients of a, n, m
            self._local["dirs"] = dirs
            self._local["c"] = np.zeros(len(self.offsets))
            if self.offsets:  # the reference offsets normal to the axis are kept
                phi = self._rows(view, 0.0, x0)[0]
                self._local["c"] = phi[phi.size - len(self.offsets) :].copy()
        return self._local

    def _rows(self, ctx: SystemView, t: float, q: np.ndarray):
        """``(Φ, Φ_q, [(J_u, J_w, row)])`` of the conditions (bilinear factors for the force
        Jacobian)."""
        dirs = self._local["dirs"]
        (r1, J1, c1), (r2, J2, c2) = self.first.evaluate(ctx, t, q), self.second.evaluate(ctx, t, q)
        if c1 is not None or c2 is not None:
            raise SolverError(f"joint {self.name!r}: a marker is not linear in the coordinates")
        F1, dF1 = self.first.frame(ctx, t, q)
        F2, dF2 = self.second.frame(ctx, t, q)
        vec1 = [(F1 @ dirs[0][:, k], np.einsum("ikn,k->in", dF1, dirs[0][:, k])) for k in range(3)]
        vec2 = [(F2 @ dirs[1][:, k], np.einsum("ikn,k->in", dF2, dirs[1][:, k])) for k in range(3)]
        phi, rows, bilinear = [], [], []
        if self.pinned:
            phi.append(r1 - r2)
            rows.append(J1 - J2)
        d, Jd = r2 - r1, J2 - J1
        factors = [(vec1[i], vec2[j]) for i, j in self.pairs]
        factors += [((d, Jd), vec1[i]) for i in self.offsets]
        c = self._local["c"]
        for k, ((u, Ju), (w, Jw)) in enumerate(factors):
            off = c[k - len(self.pairs)] if k >= len(self.pairs) else 0.0
            phi.append(np.array([u @ w - off]))
            rows.append((u @ Jw + w @ Ju)[None, :])
            bilinear.append((Ju, Jw, 3 * self.pinned + k))
        return np.concatenate(phi), np.vstack(rows), bilinear

    def constraints(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ`` ``(n_equations,)`` [m, -, m]."""
        self._reference(ctx)
        return self._rows(ctx, t, q)[0]

    def jacobian(self, ctx: SystemView, t: float, q: np.ndarray) -> np.ndarray:
        """``Φ_q`` ``(n_equations, n)``."""
        self._reference(ctx)
        return self._rows(ctx, t, q)[1]

    def force_jacobian(self, ctx: SystemView, t: float, q: np.ndarray, lam: np.ndarray):
        """``Σ λ_k (J_uᵀ J_w + J_wᵀ J_u)`` of the bilinear rows as COO triplets (constant)."""
        self._reference(ctx)
        rows, cols, vals = [], [], []
        for Ju, Jw, k in self._rows(ctx, t, q)[2]:
            used = np.flatnonzero(np.any(Ju != 0, axis=0) | np.any(Jw != 0, axis=0))
            A, B = Ju[:, used], Jw[:, used]
            H = lam[k] * (A.T @ B + B.T @ A)
            r, c = np.nonzero(H)
            rows.extend(used[r].tolist()), cols.extend(used[c].tolist())
            vals.extend(H[r, c].tolist())
        return rows, cols, vals


@dataclass(frozen=True)
class SpatialRevoluteJoint(_SpatialJoint):
    """Revolute joint about ``axis`` (global, in the reference configuration) at a common
    point: 5 equations.

    Parameters
    ----------
    first, second : marker
        Spatial markers with a frame (:class:`~solver.markers.SpatialBodyPoint`, a ``beam3d``
        :class:`~solver.markers.MeshPoint`, :class:`~solver.markers.GroundPoint`).
    axis : array_like (3,)
        Joint axis in world axes at the reference configuration (normalised).
    name : str
    """

    pairs = ((0, 1), (0, 2))


@dataclass(frozen=True)
class SpatialPrismaticJoint(_SpatialJoint):
    """Prismatic joint along ``axis``: no relative rotation, the offset normal to the axis
    kept (5 equations); the markers need not coincide."""

    pinned = False
    pairs = ((0, 1), (0, 2), (1, 2))
    offsets = (1, 2)


@dataclass(frozen=True)
class SpatialFixedJoint(_SpatialJoint):
    """Fixed joint: a common point and no relative rotation (6 equations); ``axis`` only picks
    the triad the conditions use."""

    pairs = ((0, 1), (0, 2), (1, 2))
