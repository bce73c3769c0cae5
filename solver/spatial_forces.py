"""Force elements between spatial bodies in natural coordinates.

:class:`AxleDrive` — a speed-controlled axle: the torque ``τ = c (ω_ref(t) − ω_rel)`` about the
driven body's third axis ``a = w₂`` (the axis of a spatial revolute joint about it), with the
relative rate ``ω_rel = a·(ω₂ − ω₁)``. With ``ω_i = ½ Σ_j u_ij × u̇_ij`` (the angular velocity
of a body whose frame ``[u v w]`` is orthonormal), both the rate and the torque's generalized
forces are one vector ``g`` on the two bodies' frame coordinates,

.. math::

    ω_{rel} = g·\\dot q, \\quad g_{2j} = ½\\, a × u_{2j}, \\quad g_{1j} = −½\\, a × u_{1j},
    \\qquad Q = τ g,

(a torque ``T`` on a body gives ``Q_{u_j} = ½ T × u_j``), so ``C = c g gᵀ`` and
``K = c g (vᵀ G) − τ G`` with ``G = ∂g/∂q``. A stiff ``c`` holds the rate to ``ω_ref`` within
``τ / c`` (a motor's speed control, a sprocket driven at a prescribed speed while a spatial
body's rotation cannot be a driven coordinate).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from solver.errors import SolverError
from solver.items import ForceItem, SystemView
from solver.kinematics import skew

__all__ = ["AxleDrive"]


@dataclass(eq=False)
class AxleDrive(ForceItem):
    """Speed-controlled torque about ``second``'s third axis, relative to ``first``.

    Parameters
    ----------
    first, second : str
        Spatial bodies: the carrier (a chassis) and the driven body (a sprocket on a spatial
        revolute joint about its third axis).
    damping : float
        ``c`` [N·m·s/rad] > 0.
    rate : float
        ``ω_ref`` [rad/s], times ``scale(t)``.
    scale : callable or None
        ``t -> s(t)`` (None: 1).
    name : str
    """

    first: str
    second: str
    damping: float
    rate: float
    scale: Callable[[float], float] | None = None
    name: str = "axle drive"

    def bind(self, view: SystemView) -> None:
        who = f"axle drive {self.name!r}"
        if not (np.isfinite(self.damping) and self.damping > 0 and np.isfinite(self.rate)):
            raise SolverError(f"{who}: damping must be positive and rate finite, got "
                              f"{self.damping!r}, {self.rate!r}")
        cols = []
        for b in (self.first, self.second):
            if view.body(b, who).n_coordinates != 12:
                raise SolverError(f"{who}: body {b!r} is not a spatial body")
            cols.append(np.asarray(view.body_index[b][3:12], dtype=np.intp))
        self._cols = np.concatenate(cols)  # u₁ v₁ w₁ u₂ v₂ w₂

    def _g(self, q: np.ndarray):
        """``g (18,)``, ``G = ∂g/∂q (18, 18)`` on the frames' coordinates."""
        x = q[self._cols].reshape(6, 3)  # u₁ v₁ w₁ u₂ v₂ w₂
        a = x[5]
        A = skew(a)
        g, G = np.empty(18), np.zeros((18, 18))
        for k in range(6):
            s = 0.5 if k >= 3 else -0.5
            g[3 * k : 3 * k + 3] = s * (A @ x[k])
            G[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] += s * A
            G[3 * k : 3 * k + 3, 15:18] -= s * skew(x[k])  # through a = w₂
        return g, G

    def torque(self, view: SystemView, t: float, q: np.ndarray, v: np.ndarray) -> float:
        """``τ = c (ω_ref s(t) − ω_rel)`` [N·m] on ``second`` (``−τ`` on ``first``)."""
        g = self._g(q)[0]
        s = 1.0 if self.scale is None else float(self.scale(t))
        return self.damping * (self.rate * s - float(g @ v[self._cols]))

    def add_forces(self, view, t, q, v, Q) -> None:
        Q[self._cols] += self.torque(view, t, q, v) * self._g(q)[0]

    def energy(self, view, t, q) -> tuple[float, float]:
        """Nothing stored (a damper with a moving reference)."""
        return 0.0, 0.0

    def tangent_entries(self, view, t, q, v):
        """``K = c g (vᵀ G) − τ G``, ``C = c g gᵀ`` on the frames' coordinates."""
        g, G = self._g(q)
        tau = self.torque(view, t, q, v)
        K = self.damping * np.outer(g, v[self._cols] @ G) - tau * G
        C = self.damping * np.outer(g, g)
        c = self._cols
        return np.repeat(c, c.size), np.tile(c, c.size), K.ravel(), C.ravel()
