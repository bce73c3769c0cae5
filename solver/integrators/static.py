"""Static equilibrium by load stepping: ``Q(λ, q, 0) − Φ_qᵀμ = 0``, ``Φ(λ, q) = 0``.

The time argument of the system is the load factor ``λ`` ∈ [t0, t_bound] (usually [0, 1]); the load
is raised in equal increments and each equilibrium is found by Newton's method with a backtracking
line search on ``½‖R‖²``, starting from the previous equilibrium. Failing increments are halved (as
in the dynamic integrators), which is what lets the path approach a limit point.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike

from solver.errors import DivergenceError, SolverError
from solver.integrators.base import FixedStepIntegrator, check_finite, warn_extraneous
from solver.system import MechanicalSystem

__all__ = ["StaticLoadStepping"]


class StaticLoadStepping(FixedStepIntegrator):
    """Newton–Raphson with line search over load increments.

    Parameters
    ----------
    system, t0, q0, v0, t_bound
        See :class:`solver.integrators.base.Integrator`; ``v0`` is ignored (statics).
    h : float
        Load increment; default ``(t_bound − t0)/10``.
    newton_tol : float
        Convergence when ``‖R‖∞ ≤ newton_tol · ‖R0‖∞`` (``R0`` the residual of the first load step).
    newton_max_iter : int
        Newton iterations per increment before it is halved.
    max_backtrack : int
        Line-search halvings of a Newton update.
    """

    supports_constraints = True

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        h: float | None = None,
        min_step: float | None = None,
        newton_tol: float = 1e-10,
        newton_max_iter: int = 30,
        max_backtrack: int = 10,
        **extraneous,
    ) -> None:
        warn_extraneous(extraneous, type(self))
        h = (t_bound - t0) / 10.0 if h is None else h
        super().__init__(system, t0, q0, np.zeros(system.n), t_bound, h, min_step)
        if not 0 < newton_tol < 1:
            raise SolverError(
                f"StaticLoadStepping: `newton_tol` must be in (0, 1), got {newton_tol}"
            )
        self.newton_tol = float(newton_tol)
        self.newton_max_iter = int(newton_max_iter)
        self.max_backtrack = int(max_backtrack)
        self.mu = self._initial_multipliers()
        self._scale = 0.0

    def _initial_multipliers(self) -> np.ndarray:
        """Least-squares ``μ`` of ``Φ_qᵀμ = Q`` at the start: with ``μ = 0`` a structure held only
        by its constraints (no stiffness, ``K = 0``) would have a singular first Newton matrix."""
        sys_ = self.system
        if sys_.n_constraints == 0:
            return np.zeros(0)
        Q = sys_.forces(self.t, self.q, np.zeros(sys_.n))
        Phi_q = sp.csr_matrix(sys_.constraint_jacobian(self.t, self.q))
        return spla.lsqr(Phi_q.T, Q, atol=1e-14, btol=1e-14)[0]

    def _residual(self, lam, q, mu):
        sys_, zero = self.system, np.zeros(self.system.n)
        Q = sys_.forces(lam, q, zero)
        check_finite(lam, forces=Q)
        if sys_.n_constraints == 0:
            return Q, np.zeros(0), None
        Phi_q = sp.csr_matrix(sys_.constraint_jacobian(lam, q))
        return Q - Phi_q.T @ mu, sys_.constraints(lam, q), Phi_q

    def _advance(self, h, t_new):
        q, mu, m = self.q.copy(), self.mu.copy(), self.system.n_constraints
        R, Phi, Phi_q = self._residual(t_new, q, mu)
        self._scale = max(self._scale, np.abs(R).max())
        for _ in range(self.newton_max_iter):
            if np.abs(R).max() <= self.newton_tol * self._scale and (
                m == 0 or np.abs(Phi).max() <= self.newton_tol * max(np.abs(q).max(), 1e-300)
            ):
                self.q, self.mu, self.t = q, mu, t_new
                return
            K, _ = self.system.tangent(t_new, q, np.zeros_like(q))
            if m:
                H = self.system.constraint_force_jacobian(t_new, q, mu)
                K = K if H is None else K + H
                A = sp.bmat([[K, Phi_q.T], [Phi_q, None]], format="csc")
                rhs = np.concatenate([R, -Phi])
            else:
                A, rhs = sp.csc_matrix(K), R
            try:
                dx = spla.splu(A).solve(rhs)
            except RuntimeError:  # exactly singular tangent (a limit or bifurcation point)
                raise DivergenceError(
                    f"divergence at load factor {t_new:.9g}: singular tangent"
                ) from None
            self.nlu += 1
            self.n_newton += 1
            q, mu, R, Phi, Phi_q = self._line_search(t_new, q, mu, R, Phi, dx)
        raise DivergenceError(
            f"divergence at load factor {t_new:.9g}: Newton did not converge in"
            f" {self.newton_max_iter} iterations"
            f" (relative residual {np.abs(R).max() / self._scale:.3g})"
        )

    def _line_search(self, lam, q, mu, R, Phi, dx):
        """Backtrack ``s = 1, ½, ¼, ...`` until ``½‖[R, Φ]‖²`` decreases."""
        n = self.system.n
        merit0 = R @ R + Phi @ Phi
        s = 1.0
        for _ in range(self.max_backtrack):
            try:
                q1, mu1 = q + s * dx[:n], mu + s * dx[n:]
                R1, Phi1, Phi_q1 = self._residual(lam, q1, mu1)
            except DivergenceError:
                s *= 0.5
                continue
            if R1 @ R1 + Phi1 @ Phi1 < merit0:
                return q1, mu1, R1, Phi1, Phi_q1
            s *= 0.5
        raise DivergenceError(f"divergence at load factor {lam:.9g}: line search found no descent")
