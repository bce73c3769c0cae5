"""Planar chain of N rigid bars joined by pins, first pin driven along x: minimal coordinates.

Bar ``i`` (length ``l``, mass ``m``, centroidal inertia ``J = m (l² + h²)/12`` — the ``h²`` term is
the rotary inertia of the cross section that the fully parameterised ANCF element carries) has the
absolute angle ``θ_i`` from +x. Joint 0 moves as ``(X(t), 0)``; joint ``j`` is at
``p_0 + l Σ_{k<j} u_k`` with ``u = (cos θ, sin θ)``, ``n = (−sin θ, cos θ)``, and the centre of bar
``i`` at ``p_0 + l Σ_k C_ik u_k`` with ``C_ik = 1 (k < i), ½ (k = i), 0 (k > i)``.

Lagrange's equations (Kane form ``Σ_i (∂c_i/∂θ)ᵀ(m c̈_i − m g) + J θ̈ = 0``) give

.. math:: [m l² (CᵀC)_{kj} \\cos(θ_k − θ_j) + J δ_{kj}] θ̈_j
          = m l [σ_k n_k·(g − Ẍ e_x) + l Σ_j (CᵀC)_{kj} θ̇_j² \\sin(θ_j − θ_k)],

``σ_k = Σ_i C_ik``, integrated with scipy's DOP853 at tight tolerances.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["RigidChain"]


@dataclass(frozen=True)
class RigidChain:
    """N equal rigid bars, pinned in series, base joint driven along x.

    Parameters
    ----------
    n : int
        Number of bars.
    length : float
        Bar length l (m).
    mass : float
        Bar mass m (kg).
    height : float
        Section height h (m) for the rotary inertia; 0 gives the slender-rod ``m l²/12``.
    g : float
        Gravity (m/s²) along −y.
    base_acc : callable ``t -> Ẍ(t)`` or None
        Base acceleration (m/s²); None means a fixed base.
    base_pos : callable ``t -> X(t)`` or None
        Base position (m), used only for output positions.
    """

    n: int
    length: float
    mass: float
    height: float = 0.0
    g: float = 9.81
    base_acc: Callable[[float], float] | None = None
    base_pos: Callable[[float], float] | None = None

    def __post_init__(self) -> None:
        if self.n < 1 or not (self.length > 0 and self.mass > 0 and self.height >= 0):
            raise ValueError("RigidChain: n >= 1, length > 0, mass > 0 and height >= 0 required")

    @property
    def C(self) -> np.ndarray:
        """Centre weights ``C (n, n)``."""
        return np.tril(np.ones((self.n, self.n)), -1) + 0.5 * np.eye(self.n)

    @property
    def inertia(self) -> float:
        """Centroidal moment of inertia J (kg·m²)."""
        return self.mass * (self.length**2 + self.height**2) / 12.0

    def mass_matrix(self, theta: np.ndarray) -> np.ndarray:
        """Generalized mass ``M(θ) (n, n)`` in kg·m²."""
        C = self.C
        CtC = C.T @ C
        return self.mass * self.length**2 * CtC * np.cos(theta[:, None] - theta[None, :]) + (
            self.inertia * np.eye(self.n)
        )

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """First-order right side for ``y = (θ (n), θ̇ (n))``."""
        n, l, m = self.n, self.length, self.mass
        th, om = y[:n], y[n:]
        C = self.C
        CtC = C.T @ C
        acc = 0.0 if self.base_acc is None else float(self.base_acc(t))
        nk = np.stack([-np.sin(th), np.cos(th)], axis=-1)
        field = np.array([-acc, -self.g])  # g − Ẍ e_x
        sig = C.sum(axis=0)
        f = m * l * (sig * (nk @ field) + l * (CtC * np.sin(th[None, :] - th[:, None])) @ (om**2))
        return np.concatenate([om, np.linalg.solve(self.mass_matrix(th), f)])

    def solve(
        self, t_eval: np.ndarray, theta0=None, omega0=None, rtol: float = 1e-11, atol: float = 1e-12
    ):
        """Integrate from rest (horizontal bars by default) and return ``(θ, θ̇)`` at ``t_eval``.

        Returns
        -------
        theta, omega : ndarray, shape (k, n)
        """
        th0 = np.zeros(self.n) if theta0 is None else np.asarray(theta0, dtype=float)
        om0 = np.zeros(self.n) if omega0 is None else np.asarray(omega0, dtype=float)
        t_eval = np.asarray(t_eval, dtype=float)
        sol = solve_ivp(
            self.rhs,
            (0.0, float(t_eval[-1])),
            np.concatenate([th0, om0]),
            method="DOP853",
            t_eval=t_eval,
            rtol=rtol,
            atol=atol,
        )
        if not sol.success:
            raise RuntimeError(f"RigidChain: integration failed: {sol.message}")
        return sol.y[: self.n].T, sol.y[self.n :].T

    def points(self, t: np.ndarray, theta: np.ndarray, s: float) -> np.ndarray:
        """Position of the point at fraction ``s ∈ [0, 1]`` along the last bar, shape (k, 2)."""
        base = np.zeros_like(t) if self.base_pos is None else np.vectorize(self.base_pos)(t)
        u = np.stack([np.cos(theta), np.sin(theta)], axis=-1)  # (k, n, 2)
        p = u[:, :-1].sum(axis=1) * self.length + s * self.length * u[:, -1]
        return p + np.stack([base, np.zeros_like(base)], axis=-1)

    def energy(self, t: float, y: np.ndarray) -> float:
        """Kinetic + gravitational energy (J) — conserved when the base is fixed."""
        n, l, m = self.n, self.length, self.mass
        th, om = y[:n], y[n:]
        T = 0.5 * om @ self.mass_matrix(th) @ om
        yc = l * (self.C @ np.sin(th))
        return float(T + m * self.g * yc.sum())
