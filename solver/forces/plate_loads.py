"""Dead surface, pressure and edge loads on plate elements (constant generalized forces).

The constant loads have a **fixed direction**: they are integrated once over the reference
configuration and do not follow the deformation; they are given per unit *reference* area or
length, so a curved or non-arc-length parameterised reference carries the load its CAD surface
would:

    surface load   Q = ∫ Sᵀ q |R_x × R_y| dx dy               (q in N/m², a fixed vector)
    pressure       Q = ∫ Sᵀ p (R_x × R_y) dx dy               (p in Pa along the reference normal
                                                               N = R_x×R_y/|R_x×R_y|)
    edge load      Q = ∫ Sᵀ f |R_t| dt  along element sides   (f in N/m, a fixed vector)

(``R`` the reference mid-surface, ``t`` the side's coordinate). Each has
``element_forces(mesh) -> (n_el, n_coords)`` and a ``scale`` function of time / load factor, which
is what :class:`solver.model.AncfModel` asks of a load. Integration: 4×4 (areas) and 4 (sides) Gauss
points, exact for a flat affine reference (integrands of degree ≤ 6 per direction).

:class:`FollowerPressure` is the configuration-dependent alternative (current normal, current
area, with its load stiffness), taken by :class:`solver.model.LoadedModel` as ``followers``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from solver.errors import SolverError
from solver.kinematics import skew
from solver.quadrature import gauss_legendre, tensor_rule

__all__ = ["EdgeLoad", "FollowerPressure", "Pressure", "SurfaceLoad", "SIDES"]

#: Element sides of a plate: (start corner, end corner) in local coordinates, counter-clockwise.
SIDES = {0: ((0, 0), (1, 0)), 1: ((1, 0), (1, 1)), 2: ((1, 1), (0, 1)), 3: ((0, 1), (0, 0))}


def _elements(mesh, elements: tuple[int, ...], what: str) -> np.ndarray:
    if mesh.element.size_width != 2:
        raise SolverError(f"{what}: needs a plate mesh, got {mesh.element.name}")
    idx = np.arange(mesh.n_elements) if not elements else np.array(elements)
    if idx.min() < 0 or idx.max() >= mesh.n_elements:
        raise SolverError(f"{what}: elements {list(elements)} not in 0..{mesh.n_elements - 1}")
    return idx


def _vector(v, what: str) -> np.ndarray:
    v = np.asarray(v, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise SolverError(f"{what}: expected 3 finite components, got {v.tolist()}")
    return v


def _area_terms(mesh, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shape functions ``S (k, n_qp, n_shape)`` and ``(R_x × R_y) dx dy`` weights
    ``(k, n_qp, 3)``."""
    el, size = mesh.element, mesh.sizes[idx]
    p, wq = tensor_rule(4, 4)
    x = np.zeros((idx.size, p.shape[0], 3))
    x[..., :2] = p[None] * size[:, None, :]
    S = el.shape(x, size)
    dS = el.shape_derivatives(x, size, 1)
    E0 = mesh.element_coordinates()[idx].reshape(idx.size, el.n_shape, el.dim)
    rx, ry = np.einsum("eqk,eki->eqi", dS[:, :, 0], E0), np.einsum("eqk,eki->eqi", dS[:, :, 1], E0)
    w = np.prod(size, axis=1)[:, None] * wq[None]
    return S, np.cross(rx, ry) * w[..., None]


def _assemble(mesh, idx: np.ndarray, S: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``Q[e] = Σ_q S[e, q]ᵀ f[e, q]`` into ``(n_el, n_coords)``."""
    Q = np.zeros((mesh.n_elements, mesh.element.n_coords))
    np.add.at(Q, idx, np.einsum("eqk,eqi->eki", S, f).reshape(idx.size, -1))
    return Q


@dataclass(frozen=True)
class SurfaceLoad:
    """Dead load ``q·scale(t)`` (N/m² of reference area, fixed direction) on ``elements`` (all
    when empty)."""

    q: tuple[float, float, float]
    elements: tuple[int, ...] = ()
    scale: Callable[[float], float] | None = None

    def element_forces(self, mesh) -> np.ndarray:
        """Generalized forces ``(n_el, n_coords)`` (N) at unit scale."""
        idx = _elements(mesh, tuple(self.elements), "SurfaceLoad")
        q = _vector(self.q, "SurfaceLoad")
        S, nw = _area_terms(mesh, idx)
        da = np.linalg.norm(nw, axis=-1)
        return _assemble(mesh, idx, S, da[..., None] * q)


@dataclass(frozen=True)
class Pressure:
    """Pressure ``p·scale(t)`` (Pa) along the *reference* unit normal ``N = R_x×R_y/|R_x×R_y|``
    (fixed direction, per reference area) on ``elements`` (all when empty); p > 0 pushes the
    plate towards +N."""

    p: float
    elements: tuple[int, ...] = ()
    scale: Callable[[float], float] | None = None

    def element_forces(self, mesh) -> np.ndarray:
        """Generalized forces ``(n_el, n_coords)`` (N) at unit scale."""
        idx = _elements(mesh, tuple(self.elements), "Pressure")
        if not np.isfinite(self.p):
            raise SolverError(f"Pressure: p must be finite, got {self.p!r}")
        S, nw = _area_terms(mesh, idx)
        return _assemble(mesh, idx, S, float(self.p) * nw)


@dataclass(frozen=True)
class EdgeLoad:
    """Line load ``f·scale(t)`` (N/m of reference length, fixed direction) along element sides.

    Parameters
    ----------
    f : (3,) floats
        Load per unit length (N/m).
    sides : tuple of (element, side)
        Sides as in :data:`SIDES`: 0 is y = 0, 1 is x = a, 2 is y = b, 3 is x = 0.
    scale : callable or None
    """

    f: tuple[float, float, float]
    sides: tuple[tuple[int, int], ...]
    scale: Callable[[float], float] | None = None

    def element_forces(self, mesh) -> np.ndarray:
        """Generalized forces ``(n_el, n_coords)`` (N) at unit scale."""
        f = _vector(self.f, "EdgeLoad")
        sides = np.array(self.sides, dtype=int).reshape(-1, 2)
        if sides.size == 0 or np.any((sides[:, 1] < 0) | (sides[:, 1] > 3)):
            raise SolverError(f"EdgeLoad: sides must be (element, 0..3) pairs, got {self.sides}")
        idx = _elements(mesh, tuple(sides[:, 0].tolist()), "EdgeLoad")
        el, size = mesh.element, mesh.sizes[idx]
        xi, wq = gauss_legendre(4)
        c = np.array([SIDES[s] for s in sides[:, 1]], dtype=float)  # (k, 2 corners, 2)
        loc = c[:, None, 0] + xi[None, :, None] * (c[:, None, 1] - c[:, None, 0])
        x = np.zeros((idx.size, xi.size, 3))
        x[..., :2] = loc * size[:, None, :]
        S = el.shape(x, size)
        dS = el.shape_derivatives(x, size, 1)[:, :, :2]
        E0 = mesh.element_coordinates()[idx].reshape(idx.size, el.n_shape, el.dim)
        tdir = (c[:, 1] - c[:, 0]) * size  # side vector in local coordinates (m)
        rt = np.einsum("ea,eqak,eki->eqi", tdir / np.linalg.norm(tdir, axis=1)[:, None], dS, E0)
        ds = np.linalg.norm(rt, axis=-1) * np.linalg.norm(tdir, axis=1)[:, None] * wq[None]
        return _assemble(mesh, idx, S, ds[..., None] * f)


class FollowerPressure:
    """Pressure ``p·scale(t)`` (Pa) along the *current* normal on the *current* area (a follower
    load, configuration dependent): ``Q = p ∫ Sᵀ (r_x × r_y) dx dy`` on ``elements`` (all when
    empty), p > 0 along ``r_x × r_y``.

    Its load stiffness ``K = −∂Q/∂e = −p ∫ Sᵀ (−[r_y]× S_x + [r_x]× S_y) dx dy`` is not symmetric
    in general. :meth:`bind` to a mesh first; :class:`solver.model.LoadedModel` takes these as
    ``followers`` and adds their forces and tangents.
    """

    def __init__(self, p: float, elements: tuple[int, ...] = (),
                 scale: Callable[[float], float] | None = None) -> None:
        if not np.isfinite(p):
            raise SolverError(f"FollowerPressure: p must be finite, got {p!r}")
        self.p, self.elements, self.scale = float(p), tuple(int(i) for i in elements), scale

    def bind(self, mesh) -> None:
        """Precompute shape rows ``S, S_x, S_y (k, n_qp, n_shape)``, weights and the element
        coordinate indices ``dof (k, n_coords)``."""
        idx = _elements(mesh, self.elements, "FollowerPressure")
        el, size = mesh.element, mesh.sizes[idx]
        p, wq = tensor_rule(4, 4)
        x = np.zeros((idx.size, p.shape[0], 3))
        x[..., :2] = p[None] * size[:, None, :]
        dS = el.shape_derivatives(x, size, 1)
        w = np.prod(size, axis=1)[:, None] * wq[None]
        self.S = el.shape(x, size) * w[..., None]
        self.Sx, self.Sy = dS[:, :, 0], dS[:, :, 1]
        self.dof = mesh.dof_map[idx]
        self.shape = (idx.size, el.n_shape, el.dim)

    def factor(self, t: float) -> float:
        """``scale(t)`` (1 without a scale)."""
        return 1.0 if self.scale is None else float(self.scale(t))

    def _vectors(self, e: np.ndarray):
        E = np.asarray(e, dtype=float)[self.dof].reshape(self.shape)
        return np.matmul(self.Sx, E), np.matmul(self.Sy, E)

    def forces(self, t: float, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(dof (k, n_coords), Q (k, n_coords))`` in N for mesh coordinates ``e``; scatter with
        ``np.add.at``."""
        rx, ry = self._vectors(e)
        Q = np.matmul(np.swapaxes(self.S, 1, 2), np.cross(rx, ry))
        return self.dof, self.p * self.factor(t) * Q.reshape(self.dof.shape)

    def tangent(self, t: float, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(dof (k, n_coords), K (k, n_coords, n_coords))``, ``K = −∂Q/∂e`` in N/m."""
        rx, ry = self._vectors(e)
        k, ns, d = self.shape
        # ∂(r_x × r_y) = −[r_y]× δr_x + [r_x]× δr_y,  [v]× u = v × u
        A = np.einsum("eqk,eqij,eql->ekilj", self.S, -skew(ry), self.Sx)
        A += np.einsum("eqk,eqij,eql->ekilj", self.S, skew(rx), self.Sy)
        return self.dof, -self.p * self.factor(t) * A.reshape(k, ns * d, ns * d)

