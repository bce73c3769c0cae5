"""The scene's mechanical system: :class:`solver.model.AncfModel` plus what scenes add to it.

* Point **moments** (not in the solver's load catalogue): in 2-D the virtual work ``M δθ`` of a
  moment about z at a point with tangent ``a = r_x`` gives ``Q_a = M J a / |a|²`` (``J`` the +90°
  rotation), i.e. the conservative load with potential ``−M θ(a)``; in 3-D ``Q_a = (M × a)/|a|²``
  (the part of the moment that bends the centre line; torsion is not carried by ``r_x``).
* **Gravity scaled** by a function of time / load factor, so that statics ramps gravity with the
  other loads.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp

from solver.model import AncfModel

__all__ = ["PointMoment", "SceneModel"]


class PointMoment:
    """A moment ``M·scale(t)`` at local point ``x`` of element ``element``.

    Parameters
    ----------
    element : int
    x : float
        Axial local coordinate (m) from node A.
    moment : array_like, shape (1,) in 2-D (about z) or (3,) in 3-D
        N·m.
    scale : callable or None
    """

    def __init__(
        self, element: int, x: float, moment, scale: Callable[[float], float] | None
    ) -> None:
        self.element, self.x = int(element), float(x)
        self.moment = np.asarray(moment, dtype=float).reshape(-1)
        self.scale = scale

    def bind(self, mesh) -> None:
        """Precompute the r_x row of the shape functions and the global indices."""
        el = mesh.element
        pt = np.array([[self.x, 0.0, 0.0]])
        dS = el.shape_derivatives(pt, mesh.sizes[self.element : self.element + 1], 1)
        self.g = dS[0, 0, 0]  # (n_shape,): a = Σ g_k e_k
        self.idx = mesh.dof_map[self.element].reshape(el.n_shape, el.dim)
        self.d = el.dim

    def _factor(self, t: float) -> float:
        return 1.0 if self.scale is None else float(self.scale(t))

    def forces(self, t: float, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(indices (n_shape, d), Q (n_shape, d))``: the generalized force on the element."""
        a = self.g @ e[self.idx]
        m = a @ a
        M = self._factor(t) * self.moment
        qa = (M[0] * np.array([-a[1], a[0]]) if self.d == 2 else np.cross(M, a)) / m
        return self.idx, self.g[:, None] * qa[None, :]

    def tangent(self, t: float, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(indices (n), K (n, n))`` with ``K = −∂Q/∂e`` on the element coordinates."""
        a = self.g @ e[self.idx]
        m = a @ a
        M = self._factor(t) * self.moment
        if self.d == 2:
            W = M[0] * np.array([[0.0, -1.0], [1.0, 0.0]])
        else:
            W = np.array([[0.0, -M[2], M[1]], [M[2], 0.0, -M[0]], [-M[1], M[0], 0.0]])
        dqa = W / m - np.outer(W @ a, 2.0 * a) / (m * m)  # ∂Q_a/∂a
        K = -np.kron(np.outer(self.g, self.g), dqa)
        return self.idx.reshape(-1), K


class SceneModel(AncfModel):
    """:class:`AncfModel` with point moments and a gravity scale.

    Parameters
    ----------
    *args, **kwargs
        As :class:`AncfModel`.
    moments : sequence of PointMoment
    gravity_scale : callable ``t -> float`` or None
        Multiplies the gravity forces (None: 1).
    """

    def __init__(self, *args, moments=(), gravity_scale=None, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.moments = tuple(moments)
        for mo in self.moments:
            mo.bind(self.mesh)
        self.gravity_scale = gravity_scale

    def external_forces(self, t: float) -> np.ndarray:
        """Gravity (scaled) + dead loads at time (load factor) ``t``, ``(n_coordinates,)`` in N."""
        Q = super().external_forces(t)
        if self.gravity_scale is not None:
            Q += (float(self.gravity_scale(t)) - 1.0) * self.Q_gravity
        return Q

    def mesh_forces(self, t: float, e: np.ndarray, edot: np.ndarray | None) -> np.ndarray:
        """Elastic + damping + external + moment forces on the mesh coordinates (N)."""
        Q = super().mesh_forces(t, e, edot)
        for mo in self.moments:
            idx, q = mo.forces(t, e)
            np.add.at(Q, idx, q)
        return Q

    def _tangent(self, t, q, v):
        K, C = super()._tangent(t, q, v)
        if not self.moments:
            return K, C
        e, _ = self.coordinates(t, q)
        n = self.mesh.n_coordinates
        rows, cols, vals = [], [], []
        for mo in self.moments:
            idx, k = mo.tangent(t, e)
            rows.append(np.repeat(idx, idx.size)), cols.append(np.tile(idx, idx.size))
            vals.append(k.ravel())
        Km = sp.coo_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
        ).tocsr()
        return (K + self.Bt @ Km @ self.B).tocsr(), C

    def load_potential(self, t: float, q: np.ndarray) -> float:
        """``−Q_loads(t)ᵀ e`` of the dead loads at their current magnitude (J); moments excluded."""
        e, _ = self.coordinates(t, q)
        Q = super().external_forces(t) - self.Q_gravity
        return float(-Q @ e)

    def gravity_energy(self, t: float, q: np.ndarray) -> float:
        """Gravity potential at the current gravity scale (J), zero at e = 0."""
        s = 1.0 if self.gravity_scale is None else float(self.gravity_scale(t))
        return s * self.gravity_potential(q, t)
