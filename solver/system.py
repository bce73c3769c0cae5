"""The mechanical-system protocol every integrator drives.

A system lives in reduced coordinates ``q (n,)`` (the linear joints ``e = B q + b`` are already
eliminated) and obeys

.. math:: M \\ddot q = Q(t, q, \\dot q) - \\Phi_q^T \\lambda, \\qquad \\Phi(t, q) = 0,

with a constant sparse SPD mass matrix ``M (n, n)``, the generalized forces ``Q`` (external +
elastic + damping) and ``m`` optional nonlinear constraints ``Φ``. Tangents are ``K = -∂Q/∂q`` and
``C = -∂Q/∂v``. For static problems ``t`` plays the load factor: ``forces(t=λ, q, 0)``.

Subclasses implement the underscored hooks (``_forces``, ``_tangent``, ...); the public methods
count calls (``nfev``, ``njev``) so integrators can report work.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

from solver.errors import SolverError

__all__ = ["DENSE_MASS_LIMIT", "LinearSystem", "MassFactor", "MechanicalSystem", "motion_step"]

#: Up to this many coordinates the mass matrix is factorised densely (LAPACK Cholesky): below a few
#: thousand unknowns a dense ``cho_factor`` is faster than SuperLU and exact SPD. Above it,
#: SuperLU on the sparse (banded for ANCF meshes) matrix keeps memory linear. scipy has no sparse
#: Cholesky.
DENSE_MASS_LIMIT = 1500


def motion_step(q: np.ndarray, v: np.ndarray) -> float:
    """Central-difference step ``s`` [s] along the motion ``(t + s, q + s v)`` for ``γ``.

    ``s |v| = 1e-6 (1 + |q|)`` (the usual relative step of the scleronomic part), at most 1 µs so
    that the drivers' time functions are differenced on their own time scale.
    """
    return 1e-6 * min((1.0 + np.linalg.norm(q)) / max(np.linalg.norm(v), 1e-300), 1.0)


class MassFactor:
    """Cached factorisation of the constant SPD mass matrix.

    Parameters
    ----------
    M : sparse or dense (n, n)
        Symmetric positive-definite mass matrix [kg, kg·m², ...].
    """

    def __init__(self, M: sp.spmatrix | np.ndarray) -> None:
        n = M.shape[0]
        self.n = n
        self.dense = n <= DENSE_MASS_LIMIT
        if self.dense:
            A = M.toarray() if sp.issparse(M) else np.asarray(M, dtype=float)
            if not np.isfinite(A).all():
                raise SolverError("mass matrix: non-finite entries")
            # LAPACK potrf directly: cho_factor's factor, without its ≈10 µs of checks (a run
            # of a small model factorises its mass matrix once, for the initial acceleration)
            c, info = lapack.dpotrf(A, lower=False, clean=False)
            if info != 0:
                raise SolverError("mass matrix: not positive definite")
            self._cho = (c, False)
        else:
            self._lu = spla.splu(sp.csc_matrix(M))

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """Return ``M⁻¹ rhs`` for ``rhs (n,)`` or ``(n, k)``."""
        if self.dense:
            # LAPACK potrs directly: same arithmetic as cho_solve without its ≈15 µs of argument
            # checking, which the explicit ODE methods pay on every right-hand side.
            x, info = lapack.dpotrs(self._cho[0], np.asarray(rhs, dtype=float), lower=self._cho[1])
            if info != 0:
                raise SolverError(f"mass matrix: LAPACK potrs failed (info {info})")
            return x
        return self._lu.solve(np.asarray(rhs, dtype=float))


class MechanicalSystem:
    """Base class of a mechanical system ``M q̈ = Q − Φ_qᵀλ``, ``Φ = 0``.

    Parameters
    ----------
    M : sparse (n, n)
        Constant symmetric positive-definite mass matrix.
    n_constraints : int
        Number ``m`` of nonlinear constraints (0 if none).

    Attributes
    ----------
    nfev, njev : int
        Calls of :meth:`forces` and :meth:`tangent` so far.
    multipliers : ndarray (m,) or None
        The Lagrange multipliers ``λ`` at the current output time, set by
        :func:`solver.simulate.simulate` before the probes run (None for methods without them).
    """

    multipliers: np.ndarray | None = None

    def __init__(self, M: sp.spmatrix | np.ndarray, n_constraints: int = 0) -> None:
        M = sp.csr_matrix(M, dtype=float)
        if M.shape[0] != M.shape[1]:
            raise SolverError(f"mass matrix: shape {M.shape} is not square")
        self.M = M
        self.n = M.shape[0]
        self.n_constraints = int(n_constraints)
        self.nfev = 0
        self.njev = 0
        self._mass_factor: MassFactor | None = None

    @property
    def mass_factor(self) -> MassFactor:
        """The cached factorisation of ``M`` (computed on first use)."""
        if self._mass_factor is None:
            self._mass_factor = MassFactor(self.M)
        return self._mass_factor

    def forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Generalized forces ``Q (n,)`` [N] at time (or load factor) ``t``."""
        self.nfev += 1
        return self._forces(t, q, v)

    def tangent(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[sp.spmatrix, sp.spmatrix]:
        """Tangents ``(K, C)`` = ``(−∂Q/∂q, −∂Q/∂v)``, sparse ``(n, n)`` (dense accepted)."""
        self.njev += 1
        return self._tangent(t, q, v)

    def constraints(self, t: float, q: np.ndarray) -> np.ndarray:
        """Constraint values ``Φ (m,)``."""
        return np.zeros(0)

    def constraint_jacobian(self, t: float, q: np.ndarray) -> sp.spmatrix | np.ndarray:
        """Constraint Jacobian ``Φ_q (m, n)``, sparse (or dense for small blocks)."""
        return sp.csr_matrix((0, self.n))

    def constraint_velocity_rhs(self, t: float, q: np.ndarray) -> np.ndarray:
        """Right side ``ν = −Φ_t (m,)`` of the velocity constraint ``Φ_q v = ν``."""
        return np.zeros(self.n_constraints)

    def constraint_acceleration_rhs(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Right side ``γ (m,)`` of ``Φ_q a = γ``: ``γ = −(Φ_q v)_q v − 2 Φ_qt v − Φ_tt``.

        The default differentiates the velocity residual ``c(t, q) = Φ_q(t, q) v − ν(t, q)``
        (``v`` held) along the motion ``(t + s, q + s v)`` by central differences, which gives
        all three terms, the rheonomic ones (drivers) included; subclasses with a closed form
        override it.
        """
        if self.n_constraints == 0:
            return np.zeros(0)
        s = motion_step(q, v)

        def c(sign: float) -> np.ndarray:
            ts, qs = t + sign * s, q + sign * s * v
            return self.constraint_jacobian(ts, qs) @ v - self.constraint_velocity_rhs(ts, qs)

        return -(c(1.0) - c(-1.0)) / (2.0 * s)

    def constraint_force_jacobian(
        self, t: float, q: np.ndarray, lam: np.ndarray
    ) -> sp.spmatrix | None:
        """``∂(Φ_qᵀλ)/∂q (n, n)``, or None to leave it out of Newton (slower convergence only)."""
        return None

    def kinetic(self, v: np.ndarray) -> float:
        """Kinetic energy ``½ vᵀ M v`` [J]."""
        return 0.5 * float(v @ (self.M @ v))

    def potential(self, q: np.ndarray) -> float:
        """Potential energy [J] of conservative forces; NaN when the system has none defined."""
        return float("nan")

    def _forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _tangent(self, t: float, q: np.ndarray, v: np.ndarray) -> tuple[sp.spmatrix, sp.spmatrix]:
        raise NotImplementedError


class LinearSystem(MechanicalSystem):
    """Linear system ``M q̈ + C q̇ + K q = f(t)``.

    Parameters
    ----------
    M, K, C : sparse or dense (n, n)
        Mass, stiffness and damping matrices (``C`` None means undamped).
    f : callable ``f(t) -> (n,)`` or None
        External load [N]; None means no load.
    """

    def __init__(self, M, K, C=None, f: Callable[[float], np.ndarray] | None = None) -> None:
        super().__init__(M)
        self.K = sp.csr_matrix(K, dtype=float)
        self.C = sp.csr_matrix((self.n, self.n)) if C is None else sp.csr_matrix(C, dtype=float)
        self.f = f

    def _forces(self, t, q, v):
        load = np.zeros(self.n) if self.f is None else np.asarray(self.f(t), dtype=float)
        return load - self.K @ q - self.C @ v

    def _tangent(self, t, q, v):
        return self.K, self.C

    def potential(self, q):
        """Strain energy ``½ qᵀ K q`` [J] (the load is not included)."""
        return 0.5 * float(q @ (self.K @ q))
