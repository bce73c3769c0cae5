"""Small mechanical systems with known solutions, for the integrator tests and benchmarks.

They are test fixtures, not part of the solver's API: a Duffing oscillator, a Cartesian pendulum
(one nonlinear constraint), a von Mises truss (a limit point for load stepping) and a chain of
masses with known eigenfrequencies.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solver.system import LinearSystem, MechanicalSystem

__all__ = ["CartesianPendulum", "DuffingSystem", "VonMisesTruss", "chain_system"]


def chain_system(n: int, mass: float = 1.0, stiffness: float = 1.0, damping: float = 0.0):
    """Test-system generator: ``n`` equal masses in a fixed–free spring chain.

    Parameters
    ----------
    n : int
        Number of masses (coordinates).
    mass, stiffness, damping : float
        Point mass [kg], spring stiffness [N/m] and dashpot [N·s/m] between neighbours.

    Returns
    -------
    LinearSystem
        With tridiagonal ``K`` and ``C = damping/stiffness · K``; eigenfrequencies
        ``ω_k = 2√(k/m) sin((2k−1)π / (2(2n+1)))``, k = 1..n.
    """
    main = np.full(n, 2.0)
    main[-1] = 1.0
    K = stiffness * sp.diags([main, -np.ones(n - 1), -np.ones(n - 1)], [0, -1, 1], format="csr")
    return LinearSystem(mass * sp.identity(n, format="csr"), K, damping / stiffness * K)


class DuffingSystem(MechanicalSystem):
    """Undamped Duffing oscillator ``m q̈ + k q + k3 q³ = 0`` (one coordinate, conservative)."""

    def __init__(self, mass: float = 1.0, k: float = 1.0, k3: float = 1.0) -> None:
        super().__init__(sp.csr_matrix([[mass]]))
        self.k, self.k3 = k, k3

    def _forces(self, t, q, v):
        return -(self.k * q + self.k3 * q**3)

    def _tangent(self, t, q, v):
        return sp.csr_matrix([[self.k + 3.0 * self.k3 * q[0] ** 2]]), sp.csr_matrix((1, 1))

    def potential(self, q):
        """``½ k q² + ¼ k3 q⁴`` [J]."""
        return float(0.5 * self.k * q[0] ** 2 + 0.25 * self.k3 * q[0] ** 4)


class CartesianPendulum(MechanicalSystem):
    """Rigid planar pendulum in Cartesian coordinates ``q = (x, y)``, constraint ``½(x²+y²−L²) =
    0``.

    Point mass ``m`` [kg] on a massless rod ``L`` [m], gravity ``g`` [m/s²] along −y.
    """

    def __init__(self, length: float = 1.0, mass: float = 1.0, g: float = 9.81) -> None:
        super().__init__(mass * sp.identity(2, format="csr"), n_constraints=1)
        self.L, self.m, self.g = length, mass, g
        self._zero = np.zeros((2, 2))  # gravity is constant: no stiffness, no damping

    def _forces(self, t, q, v):
        return np.array([0.0, -self.m * self.g])

    def _tangent(self, t, q, v):
        return self._zero, self._zero

    def constraints(self, t, q):
        return np.array([0.5 * (q @ q - self.L**2)])

    def constraint_jacobian(self, t, q):
        return q.reshape(1, 2)  # dense is fine (and cheaper) for tiny blocks

    def constraint_acceleration_rhs(self, t, q, v):
        return np.array([-(v @ v)])

    def constraint_force_jacobian(self, t, q, lam):
        return lam[0] * np.eye(2)

    def potential(self, q):
        """``m g y`` [J]."""
        return float(self.m * self.g * q[1])


class VonMisesTruss(MechanicalSystem):
    """Shallow two-bar (von Mises) truss, apex coordinates ``q = (u, w)`` (static load stepping).

    Bars of axial stiffness ``EA`` [N] from ``(±a, 0)`` to the apex at ``(u, h − w)``; vertical load
    ``t·P`` [N] downwards at the apex, ``t`` the load factor. Engineering strain ``(ℓ − ℓ0)/ℓ0``.
    A unit mass matrix makes it a dynamic system too.
    """

    def __init__(self, a: float = 1.0, h: float = 0.2, EA: float = 1.0e6, P: float = 1.0e3) -> None:
        super().__init__(sp.identity(2, format="csr"))
        self.a, self.h, self.EA, self.P = a, h, EA, P
        self.l0 = np.hypot(a, h)

    def _bars(self, q):
        # Bar vectors from each support to the apex, shape (2 bars, 2 components).
        apex = np.array([q[0], self.h - q[1]])
        d = apex[None, :] - np.array([[-self.a, 0.0], [self.a, 0.0]])
        return d, np.linalg.norm(d, axis=1)

    def _forces(self, t, q, v):
        d, ell = self._bars(q)
        N = self.EA * (ell - self.l0) / self.l0  # axial force [N]
        f_apex = -np.sum((N / ell)[:, None] * d, axis=0)  # bar forces on the apex
        # w points down, so the downward load t·P does positive work on w and F_y enters with −.
        return np.array([f_apex[0], t * self.P - f_apex[1]])

    def _tangent(self, t, q, v):
        d, ell = self._bars(q)
        N = self.EA * (ell - self.l0) / self.l0
        n = d / ell[:, None]
        k = (self.EA / self.l0 - N / ell)[:, None, None] * n[:, :, None] * n[:, None, :]
        k = k + (N / ell)[:, None, None] * np.eye(2)
        Kx = k.sum(axis=0)  # stiffness in apex coordinates (x, y); q = (x, −y) flips signs
        S = np.diag([1.0, -1.0])
        return sp.csr_matrix(S @ Kx @ S), sp.csr_matrix((2, 2))

    def load_at(self, w: float) -> float:
        """Closed-form load ``P(w)`` [N] in equilibrium at sag ``w`` [m] (symmetric branch, u =
        0)."""
        y = self.h - w
        ell = np.hypot(self.a, y)
        return float(2.0 * self.EA * (self.l0 - ell) / self.l0 * y / ell)
