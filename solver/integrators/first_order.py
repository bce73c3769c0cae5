"""The first-order form ``y = [q, v]``, ``ẏ = [v, a]`` of a system for the explicit ODE methods.

Without constraints ``a = M⁻¹ Q(t, q, v)``. With the nonlinear constraints ``Φ(t, q) = 0`` the
accelerations and multipliers come from the index-1 (acceleration-level) equations

.. math::

    \\begin{bmatrix} M & Φ_q^T \\\\ Φ_q & 0 \\end{bmatrix}
    \\begin{bmatrix} a \\\\ λ \\end{bmatrix} =
    \\begin{bmatrix} Q \\\\ γ \\end{bmatrix}, \\qquad
    γ = -(Φ_q \\dot q)_q \\dot q - 2 Φ_{qt} \\dot q - Φ_{tt},

solved through the Schur complement of the constant mass matrix: ``Y = M⁻¹Φ_qᵀ`` and
``S = Φ_q Y (m, m)`` (dense LU, :func:`solver.denselu.factor_dense`), ``λ = S⁻¹(Φ_q M⁻¹Q − γ)``,
``a = M⁻¹Q − Y λ``. ``M`` is factorised once (:attr:`MechanicalSystem.mass_factor`); below
:data:`~solver.system.DENSE_MASS_LIMIT` coordinates its inverse is formed once from that
factorisation, so ``Y`` costs one product with the sparse ``Φ_q`` instead of ``m`` triangular
solves. ``γ`` is the system's :meth:`~solver.system.MechanicalSystem.constraint_acceleration_rhs`
(drivers included).

**Drift control: coordinate projection** after every accepted step (:meth:`FirstOrderForm.project`).
The index-1 equations keep ``Φ̈ = 0`` only; integration errors make ``Φ`` and ``Φ̇`` drift
(linearly and quadratically in time). The state is projected back in the mass metric
(the closest point in ``‖·‖_M``): positions by simplified Newton ``q ← q − Y S⁻¹ Φ(q)`` until
``‖Φ‖∞ ≤`` :data:`~solver.tolerances.PROJECTION_TOL` ``· max(1, ‖q‖∞)``, then velocities
exactly, ``v ← v − Y S⁻¹ (Φ_q v − ν)``. Projection was chosen over Baumgarte stabilisation
because it holds ``Φ`` and ``Φ̇`` at round-off over any run length whatever the step, needs no
problem-dependent gains (Baumgarte's gains add stiff constraint-violation modes that an explicit
step must also resolve, and leave a drift that grows with the step), and does not change the
dynamics on the manifold; it costs a constraint evaluation per Newton iteration (on the last
evaluation's ``Y``, ``S``) and one Jacobian and ``m × m`` factorisation at the projected state,
which the evaluation made there reuses.
The projected state is where the method's last evaluation (the final *E* of PECE) is made.

Every evaluation counts against a budget, ``max_evaluations`` (default :data:`MAX_EVALUATIONS`):
past the explicit stability limit of a stiff model (axial modes of a cable, a stiff contact or
friction law) an explicit method takes steps of a few µs whatever the tolerance; exceeding the
budget ends the run with a :class:`DivergenceError` naming the time and the count.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from solver.denselu import factor_dense
from solver.errors import DivergenceError, SolverError
from solver.integrators.base import check_finite
from solver.system import DENSE_MASS_LIMIT, MechanicalSystem
from solver.tolerances import INITIAL_CONSTRAINT_TOL, PROJECTION_TOL

__all__ = ["MAX_EVALUATIONS", "FirstOrderForm", "budget", "check_initial_constraints"]

#: Default budget of force evaluations per run: 12 s of a 16-element cable at ~25 µs per
#: evaluation, ~10⁵ RK45 steps; far above what a non-stiff run needs (a 1 s pendulum at rtol 1e-6:
#: a few thousand).
MAX_EVALUATIONS = 500_000

#: Simplified-Newton iterations of the position projection before the step counts as failed
#: (the correction is of the size of the local error, so one or two suffice).
_PROJECTION_ITERATIONS = 6


def budget(max_evaluations: int | None, cls: type) -> int:
    """The evaluation budget ``max_evaluations`` (None: :data:`MAX_EVALUATIONS`), checked."""
    n = MAX_EVALUATIONS if max_evaluations is None else max_evaluations
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        msg = f"{cls.__name__}: `max_evaluations` must be a positive integer, got {n!r}"
        raise SolverError(msg)
    return int(n)


def check_initial_constraints(system: MechanicalSystem, t: float, q: np.ndarray,
                              v: np.ndarray) -> None:
    """Refuse initial states off the constraint manifold (position and velocity level)."""
    Phi_q = system.constraint_jacobian(t, q)
    scale = abs(Phi_q).max()
    phi = np.abs(system.constraints(t, q))
    if phi.max() > INITIAL_CONSTRAINT_TOL * scale * max(np.abs(q).max(), 1e-300):
        k = int(phi.argmax())
        raise SolverError(f"initial coordinates violate constraint {k}: |Φ| = {phi[k]:.3g}")
    dphi = np.abs(Phi_q @ v - system.constraint_velocity_rhs(t, q))
    if dphi.max() > INITIAL_CONSTRAINT_TOL * scale * max(np.abs(v).max(), 1.0):
        k = int(dphi.argmax())
        raise SolverError(
            f"initial velocities violate constraint {k}: |Φ_q v − ν| = {dphi[k]:.3g}"
        )


class FirstOrderForm:
    """``ẏ = [v, a(t, q, v)]`` of a system, with its multipliers and the constraint projection.

    Parameters
    ----------
    system : MechanicalSystem
    budget : int
        Force evaluations allowed over the run.
    explicit : bool
        Whether the caller is an explicit method (only changes the budget's message).

    Attributes
    ----------
    count : int
        Evaluations of :meth:`fun` so far.
    lam : ndarray (m,)
        Multipliers ``λ`` [N, N·m] of the last evaluation of :meth:`fun`.
    n_projections : int
        Simplified-Newton position corrections made by :meth:`project`.
    """

    def __init__(self, system: MechanicalSystem, budget: int, explicit: bool) -> None:
        self.system = system
        self.n, self.m = system.n, system.n_constraints
        self.budget, self.explicit = budget, explicit
        self.count = self.n_projections = 0
        self.lam = np.zeros(self.m)
        # M⁻¹ formed once from the cached factorisation when dense: a product then costs n² and
        # Y = M⁻¹Φ_qᵀ only nnz(Φ_q)·n, against m triangular solves of 2n² each
        self._Minv = system.mass_factor.solve(np.eye(self.n)) if self.n <= DENSE_MASS_LIMIT \
            else None
        self._key: tuple | None = None  # (t, q bytes) of the cached Schur complement
        self._schur: tuple | None = None

    def _mass_solve(self, rhs: np.ndarray) -> np.ndarray:
        if self._Minv is not None:
            return self._Minv @ rhs
        return self.system.mass_factor.solve(rhs)

    def fun(self, t: float, y: np.ndarray) -> np.ndarray:
        """``ẏ (2n,)`` at ``y = [q, v] (2n,)``; sets :attr:`lam`."""
        self.count += 1
        if self.count > self.budget:
            cause = (
                "explicit stability limit of a stiff model"
                if self.explicit
                else "evaluation budget exhausted (a stiff or very long run)"
            )
            raise DivergenceError(
                f"divergence at t = {t:.9g}: {cause} ({self.budget} force evaluations, the"
                " `max_evaluations` budget, used up); use an implicit method (hht, genalpha) or"
                " raise `max_evaluations`"
            )
        q, v = y[: self.n], y[self.n :]
        Q = self.system.forces(t, q, v)
        # Non-finite forces end the run (an adaptive method would otherwise keep shrinking h).
        check_finite(t, forces=Q)
        a = self._mass_solve(Q)
        if self.m:
            Phi_q, Y, solve = self.schur(t, q)
            self.lam = solve(Phi_q @ a - self.system.constraint_acceleration_rhs(t, q, v))
            a = a - Y @ self.lam
        return np.concatenate([v, a])

    def schur(self, t: float, q: np.ndarray) -> tuple:
        """``(Φ_q, Y = M⁻¹Φ_qᵀ (n, m), solve)`` at ``(t, q)``, ``solve`` applying ``S⁻¹``;
        cached for the last ``(t, q)`` (the projection and the next evaluation share it)."""
        key = (t, q.tobytes())
        if key != self._key:
            Phi_q = sp.csr_matrix(self.system.constraint_jacobian(t, q))
            if self._Minv is not None:
                Y = np.asarray((Phi_q @ self._Minv).T)  # M⁻¹ is symmetric
            else:
                Y = self.system.mass_factor.solve(Phi_q.T.toarray())
            solve = factor_dense(np.asarray(Phi_q @ Y, dtype=float))
            if solve is None:
                raise SolverError(
                    f"constraints at t = {t:.9g}: Φ_q M⁻¹ Φ_qᵀ is singular (redundant joints);"
                    " the explicit methods need independent constraints"
                )
            self._key, self._schur = key, (Phi_q, Y, solve)
        return self._schur

    def project(self, t: float, y: np.ndarray) -> np.ndarray:
        """``y = [q, v]`` projected onto ``Φ = 0``, ``Φ_q v = ν`` in the mass metric.

        Raises
        ------
        DivergenceError
            If the position correction does not reach the tolerance (the step is too long).
        """
        if not self.m:
            return y
        n, sys_ = self.n, self.system
        q, v = y[:n].copy(), y[n:].copy()
        tol = PROJECTION_TOL * max(1.0, float(np.abs(q).max()))
        # simplified Newton on the last evaluation's Y and S (at the predictor of this step,
        # O(local error) away): the correction converges as fast and saves a Jacobian per step
        same_t = self._key is not None and self._key[0] == t
        _, Y, solve = self._schur if same_t else self.schur(t, q)
        for _ in range(_PROJECTION_ITERATIONS):
            phi = sys_.constraints(t, q)
            if np.abs(phi).max() <= tol:
                break
            q -= Y @ solve(phi)
            self.n_projections += 1
        else:
            raise DivergenceError(
                f"divergence at t = {t:.9g}: the constraint projection left |Φ| ="
                f" {np.abs(phi).max():.3g} after {_PROJECTION_ITERATIONS} iterations"
            )
        Phi_q, Y, solve = self.schur(t, q)
        v -= Y @ solve(Phi_q @ v - sys_.constraint_velocity_rhs(t, q))
        return np.concatenate([q, v])

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        """Exact Jacobian ``[[0, I], [−M⁻¹K, −M⁻¹C]] (2n, 2n)`` of an unconstrained system."""
        n = self.n
        K, C = self.system.tangent(t, y[:n], y[n:])
        lower = -self.system.mass_factor.solve(sp.hstack([K, C]).toarray())
        return np.block([[np.zeros((n, n)), np.eye(n)], [lower]])
