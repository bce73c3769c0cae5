"""Static equilibrium by load stepping: ``Q(λ, q, 0) − Φ_qᵀμ = 0``, ``Φ(λ, q) = 0``.

The time argument of the system is the load factor ``λ`` ∈ [t0, t_bound] (usually [0, 1]); the load
is raised in equal increments and each equilibrium is found by Newton's method, starting from the
previous equilibrium. Failing increments are halved (as in the dynamic integrators), which is what
lets the path approach a limit point.

Two details make this work on slender structures, where the axial stiffness ``EA`` exceeds the
bending stiffness ``EI/L²`` by ``12 (L/h)²`` (1.2e7 at L/h = 1000):

* **Line search** (``line_search="growth"``, the default). A correct large-rotation Newton step
  inflates the residual through the axial stiffness, so a descent test on ``‖R‖²`` rejects it and
  the backtracking creeps forward by ~0.2 % per iteration (seen on a roll-up cantilever: 30
  iterations, then load-step halving down to λ = 1e-5). The full step is taken unless ``‖[R, Φ]‖∞``
  grows by more than ``growth`` (:data:`GROWTH`, above the stiffness ratio 12 (ℓ/h)² of slender
  elements) or becomes non-finite; Newton's local quadratic convergence does the rest. A line
  search on the potential energy along the step (accept while ``ΔqᵀR(q + sΔq) ≥ −0.8 ΔqᵀR(q)``)
  was tried and is worse: cutting the overshooting rotation steps costs 13x the iterations on
  the thin cantilevers. ``line_search="descent"`` keeps the classical descent test.
* **Convergence** is declared on any of (i) the residual ``‖R‖∞ ≤ newton_tol · ‖R0‖∞`` (``R0`` the
  largest first residual of a load step), (ii) the energy norm of the correction,
  ``|Δqᵀ R| ≤ energy_tol · W0`` (``W0`` the largest first-iteration energy ``Δq₀ᵀR₀`` of a load
  step), (iii) a correction at round-off level, ``‖Δq‖∞ ≤ roundoff · ε · max(‖q‖∞, 1)``; the
  constraints must hold to ``newton_tol`` in every case. Test (i) alone cannot be met when a small
  load meets a large stiffness: the round-off of the elastic forces is ``~ε·EA`` (1e-9 N for EA =
  4e6 N) against a tip load of 3e-3 N (L/h = 1e4, PL²/EI = 1), a relative floor of 1e-7 that
  Newton then cycles on. Near the solution the correction energy falls quadratically to
  ``δRᵀK⁻¹δR`` (measured 1e-22 … 1e-18 of ``W0`` on the thin cantilevers), far below the
  default ``energy_tol`` = 1e-16 (a relative displacement error of ~1e-8 in the energy norm
  before the step, its square after it).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike

from solver.denselu import DENSE_NEWTON_LIMIT, as_dense, factor_dense
from solver.errors import DivergenceError, SolverError
from solver.integrators.base import FixedStepIntegrator, check_finite, warn_extraneous
from solver.system import MechanicalSystem
from solver.tolerances import (
    ENERGY_TOL,
    LSQR_TOL,
    ROUNDOFF_ULPS,
    STAGNATION_TOL,
    STATIC_NEWTON_TOL,
)

__all__ = ["GROWTH", "LINE_SEARCHES", "StaticLoadStepping"]

_EMPTY = np.zeros(0)  # Φ of unconstrained systems (read only)
_EPS = float(np.finfo(float).eps)

#: Largest accepted growth of ‖[R, Φ]‖∞ in one full Newton step (``line_search="growth"``). A
#: good large-rotation step of a slender element inflates the residual by up to the stiffness
#: ratio EA·ℓ²/EI = 12 (ℓ/h)² (2e5 at ℓ/h = 125, 2e7 at 1250); 1e10 covers ℓ/h ≤ 3e4. Measured
#: on the 8-element thin cantilevers (PL²/EI = 1, 5 load steps) and rollup.toml, Newton
#: iterations with growth 1e4 / 1e6 / 1e8: L/h = 1e3 cable 84 / 39 / 39, L/h = 1e4 cable
#: 921 (18 halved steps) / 202 / 52, simplified EB 920 / 124 / 49, rollup 280 / 180 / 180.
GROWTH = 1.0e10
#: Line-search rules of :class:`StaticLoadStepping`.
LINE_SEARCHES = ("growth", "descent")


class StaticLoadStepping(FixedStepIntegrator):
    """Newton–Raphson with line search over load increments.

    Parameters
    ----------
    system, t0, q0, v0, t_bound
        See :class:`solver.integrators.base.Integrator`; ``v0`` is ignored (statics).
    h : float
        Load increment; default ``(t_bound − t0)/10``.
    newton_tol : float
        Residual test ``‖R‖∞ ≤ newton_tol · ‖R0‖∞`` (``R0`` the largest first residual of a load
        step); also the constraint tolerance relative to ``‖q‖∞``.
    newton_max_iter : int
        Newton iterations per increment before it is halved.
    max_backtrack : int
        Line-search halvings of a Newton update.
    line_search : {"growth", "descent"}
        ``"growth"``: accept a step unless ``‖[R, Φ]‖∞`` grows by more than ``growth``;
        ``"descent"``: accept only if ``‖[R, Φ]‖²`` decreases.
    growth : float
        Accepted residual growth factor of ``line_search="growth"``.
    energy_tol : float or None
        Energy-norm test ``|Δqᵀ R| ≤ energy_tol · W0``; None: residual and round-off tests only.
    roundoff : float or None
        Round-off test ``‖Δq‖∞ ≤ roundoff · ε · max(‖q‖∞, 1)``; None: off.
    locking_tol : float or None
        After each load step, stop with a locking diagnosis when the system reports (method
        ``transverse_strain_share``, see :meth:`solver.model.AncfModel.transverse_strain_share`)
        more than this share of its strain energy in the transverse strains of the section
        gradients (``solver.tolerances.LOCKING_TOL`` = 1e-2 is a good value); None (default): no
        check.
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
        newton_tol: float = STATIC_NEWTON_TOL,
        newton_max_iter: int = 30,
        max_backtrack: int = 10,
        line_search: str = "growth",
        growth: float = GROWTH,
        energy_tol: float | None = ENERGY_TOL,
        roundoff: float | None = ROUNDOFF_ULPS,
        locking_tol: float | None = None,
        **extraneous,
    ) -> None:
        warn_extraneous(extraneous, type(self))
        h = (t_bound - t0) / 10.0 if h is None else h
        super().__init__(system, t0, q0, np.zeros(system.n), t_bound, h, min_step)
        name = type(self).__name__
        if not 0 < newton_tol < 1:
            raise SolverError(f"{name}: `newton_tol` must be in (0, 1), got {newton_tol}")
        if line_search not in LINE_SEARCHES:
            raise SolverError(
                f"{name}: `line_search` must be one of {LINE_SEARCHES}, got {line_search!r}"
            )
        if not growth > 1:
            raise SolverError(f"{name}: `growth` must exceed 1, got {growth}")
        if energy_tol is not None and not 0 < energy_tol < 1:
            raise SolverError(f"{name}: `energy_tol` must be in (0, 1) or None, got {energy_tol}")
        if locking_tol is not None and not 0 < locking_tol < 1:
            raise SolverError(f"{name}: `locking_tol` must be in (0, 1) or None, got {locking_tol}")
        if roundoff is not None and not roundoff > 0:
            raise SolverError(f"{name}: `roundoff` must be > 0 or None, got {roundoff}")
        self.newton_tol = float(newton_tol)
        self.newton_max_iter = int(newton_max_iter)
        self.max_backtrack = int(max_backtrack)
        self.line_search, self.growth = line_search, float(growth)
        self.energy_tol = None if energy_tol is None else float(energy_tol)
        self.roundoff = None if roundoff is None else float(roundoff)
        self.locking_tol = None if locking_tol is None else float(locking_tol)
        self._at_rest = np.zeros(system.n)  # v of every residual (read only)
        self._at_rest.flags.writeable = False
        self.mu = self._initial_multipliers()
        self._dense = system.n + system.n_constraints <= DENSE_NEWTON_LIMIT
        self._scale = 0.0  # largest first residual ‖R0‖∞ of a load step (N)
        self._energy = 0.0  # largest first-iteration correction energy W0 = |Δq₀ᵀR₀| (J)
        #: Which test ended the last increment: "residual", "energy" or "roundoff".
        self.converged_by: str | None = None

    def _initial_multipliers(self) -> np.ndarray:
        """Least-squares ``μ`` of ``Φ_qᵀμ = Q`` at the start: with ``μ = 0`` a structure held only
        by its constraints (no stiffness, ``K = 0``) would have a singular first Newton matrix."""
        sys_ = self.system
        if sys_.n_constraints == 0:
            return np.zeros(0)
        Q = sys_.forces(self.t, self.q, np.zeros(sys_.n))
        Phi_q = sp.csr_matrix(sys_.constraint_jacobian(self.t, self.q))
        return spla.lsqr(Phi_q.T, Q, atol=LSQR_TOL, btol=LSQR_TOL)[0]

    def _residual(self, lam, q, mu):
        sys_ = self.system
        Q = sys_.forces(lam, q, self._at_rest)
        check_finite(lam, forces=Q)
        if sys_.n_constraints == 0:
            return Q, _EMPTY, None
        Phi_q = sp.csr_matrix(sys_.constraint_jacobian(lam, q))
        return Q - Phi_q.T @ mu, sys_.constraints(lam, q), Phi_q

    def _newton_step(self, lam, q, mu, R, Phi, Phi_q) -> np.ndarray:
        """The Newton correction ``[Δq, Δμ]`` of ``[R, Φ]`` at ``(q, μ)``."""
        if self._dense:
            return self._dense_step(lam, q, mu, R, Phi, Phi_q)
        K, _ = self.system.tangent(lam, q, self._at_rest)
        if self.system.n_constraints:
            H = self.system.constraint_force_jacobian(lam, q, mu)
            K = K if H is None else K + H
            A = sp.bmat([[K, Phi_q.T], [Phi_q, None]], format="csc")
            rhs = np.concatenate([R, -Phi])
        else:
            A, rhs = sp.csc_matrix(K), R
        try:
            dx = spla.splu(A).solve(rhs)
        except RuntimeError:  # exactly singular tangent (a limit or bifurcation point)
            msg = f"divergence at load factor {lam:.9g}: singular tangent"
            raise DivergenceError(msg) from None
        self.nlu += 1
        self.n_newton += 1
        return dx

    def _dense_step(self, lam, q, mu, R, Phi, Phi_q) -> np.ndarray:
        """:meth:`_newton_step` by dense LU (systems of up to ``DENSE_NEWTON_LIMIT`` unknowns,
        where scipy.sparse's conversions and SuperLU's set-up cost more than the arithmetic)."""
        sys_, v = self.system, self._at_rest
        hook = getattr(sys_, "dense_tangent", None)
        K = hook(lam, q, v)[0] if hook is not None else as_dense(sys_.tangent(lam, q, v)[0])
        if sys_.n_constraints:
            H = sys_.constraint_force_jacobian(lam, q, mu)
            if H is not None:
                K += as_dense(H)
            P = as_dense(Phi_q)
            K = np.block([[K, P.T], [P, np.zeros((P.shape[0], P.shape[0]))]])
            rhs = np.concatenate([R, -Phi])
        else:
            rhs = R
        solve = factor_dense(K)
        if solve is None:
            raise DivergenceError(f"divergence at load factor {lam:.9g}: singular tangent")
        self.nlu += 1
        self.n_newton += 1
        return solve(rhs)

    def _advance(self, h, t_new):
        n, m = self.system.n, self.system.n_constraints
        q, mu = self.q.copy(), self.mu.copy()
        R, Phi, Phi_q = self._residual(t_new, q, mu)
        r_norm = np.abs(R).max(initial=0.0)  # ‖R‖∞ of the current iterate
        self._scale = max(self._scale, r_norm)
        eps = _EPS
        first, previous = True, np.inf
        for _ in range(self.newton_max_iter):
            closed = m == 0 or np.abs(Phi).max() <= self.newton_tol * max(np.abs(q).max(), 1e-300)
            if closed and r_norm <= self.newton_tol * self._scale:
                return self._accept(q, mu, t_new, "residual")
            dx = self._newton_step(t_new, q, mu, R, Phi, Phi_q)
            # |Δqᵀ R| is the energy norm ΔqᵀKΔq of the correction (symmetric K)
            work = abs(float(dx[:n] @ R))
            if first:
                self._energy, first = max(self._energy, work), False
            q, mu, R, Phi, Phi_q, s, r_norm = self._line_search(t_new, q, mu, R, Phi, dx, r_norm)
            closed = m == 0 or np.abs(Phi).max() <= self.newton_tol * max(np.abs(q).max(), 1e-300)
            if not closed or s < 1.0:  # a shortened step leaves the error of the rest behind
                continue
            if self.energy_tol is not None and work <= self.energy_tol * self._energy:
                return self._accept(q, mu, t_new, "energy")
            if self.roundoff is not None and (
                np.abs(dx[:n]).max() <= self.roundoff * eps * max(np.abs(q).max(), 1.0)
                or STAGNATION_TOL * self._energy >= work > 0.5 * previous
            ):
                # a correction at round-off level, or one that stopped falling (quadratically,
                # it would drop by orders of magnitude) while already tiny: the round-off floor
                return self._accept(q, mu, t_new, "roundoff")
            previous = work
        raise DivergenceError(
            f"divergence at load factor {t_new:.9g}: Newton did not converge in"
            f" {self.newton_max_iter} iterations"
            f" (relative residual {r_norm / max(self._scale, 1e-300):.3g},"
            f" correction energy {work / max(self._energy, 1e-300):.3g})"
        )

    def _step_impl(self):
        ok, message = super()._step_impl()
        if ok and self.locking_tol is not None:
            message = self._locking(self.t, self.q)
            ok = message is None
        return ok, message

    def _locking(self, lam: float, q: np.ndarray) -> str | None:
        """The locking diagnosis of an accepted equilibrium, or None."""
        share = getattr(self.system, "transverse_strain_share", None)
        info = None if share is None else share(q, lam)
        if info is None or max(info["normal"], info["shear"]) <= self.locking_tol:
            return None
        kind = "curvature-thickness" if info["normal"] >= info["shear"] else "shear"
        strain = "transverse normal" if kind != "shear" else "transverse shear"
        return (
            f"{kind} locking at load factor {lam:.9g}: Newton converged, but"
            f" {100 * max(info['normal'], info['shear']):.3g} % of the strain energy is"
            f" {strain} strain of the section gradients (a slender beam in bending has almost"
            f" none; elements {info['slenderness']:.3g} times longer than high), so the answer"
            " is too stiff by about that much or more: refine the mesh or use a cable model"
        )

    def _accept(self, q, mu, t_new, how: str) -> None:
        self.q, self.mu, self.t, self.converged_by = q, mu, t_new, how

    def _line_search(self, lam, q, mu, R, Phi, dx, r_norm):
        """Backtrack ``s = 1, ½, ¼, ...`` until the step is acceptable (see ``line_search``);
        returns the new ``q, μ, R, Φ, Φ_q``, ``s`` and ``‖R‖∞`` (``r_norm`` that of ``R``)."""
        n, m = self.system.n, self.system.n_constraints
        if self.line_search == "descent":
            merit0 = R @ R + Phi @ Phi
        else:
            # (‖Φ‖∞ of no constraints is 0 ≤ ‖R‖∞: the larger is ‖R‖∞)
            limit = self.growth * (max(r_norm, np.abs(Phi).max(initial=0.0)) if m else r_norm)
        s = 1.0
        for _ in range(self.max_backtrack):
            try:
                q1, mu1 = q + s * dx[:n], (mu + s * dx[n:] if m else mu)
                R1, Phi1, Phi_q1 = self._residual(lam, q1, mu1)
            except DivergenceError:
                s *= 0.5
                continue
            r1_norm = np.abs(R1).max(initial=0.0)
            if self.line_search == "descent":
                ok = R1 @ R1 + Phi1 @ Phi1 < merit0
            else:
                grown = max(r1_norm, np.abs(Phi1).max(initial=0.0)) if m else r1_norm
                ok = grown <= limit
            if ok:
                return q1, mu1, R1, Phi1, Phi_q1, s, r1_norm
            s *= 0.5
        if self.line_search == "descent":
            raise DivergenceError(
                f"divergence at load factor {lam:.9g}: line search found no descent"
            )
        raise DivergenceError(
            f"divergence at load factor {lam:.9g}: line search: the Newton step blows up the"
            f" residual by more than {self.growth:.3g}"
        )
