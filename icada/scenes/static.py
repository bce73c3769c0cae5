"""Static load stepping for scenes: the solver's :class:`StaticLoadStepping`, relaxed line search.

The solver's backtracking accepts a Newton step only if ``‖R‖²`` decreases. For slender beams this
stalls: a correct large-rotation step inflates the residual through the axial stiffness (EA/EI ~
12/h² per metre²), and the backtracking then creeps forward by ~0.2 % of the residual per iteration
(seen on rollup.toml: 30 iterations, then step halving down to λ = 1e-5). Here the full step is
taken unless the residual grows by more than :data:`GROWTH` (or becomes non-finite), then it
halves as before.
Newton's local quadratic convergence does the rest; the load-step halving of the base class still
catches steps that do not converge.

Convergence is also declared when the Newton correction is at round-off level
(``‖Δq‖∞ ≤`` :data:`ROUNDOFF` ``· ε · max(‖q‖∞, 1)``): the residual test alone, relative to the
first residual, cannot be met when a small load meets a large stiffness (the force round-off of
EA ~ 1e9 N is ~1e-7 N; seen on cantilever_small.toml with the default tolerance).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from solver.errors import DivergenceError
from solver.integrators.static import StaticLoadStepping

__all__ = ["GROWTH", "ROUNDOFF", "SceneStatic"]

#: Largest accepted growth of ‖[R, Φ]‖∞ in one full Newton step.
GROWTH = 1.0e4
#: A Newton correction below this many units of round-off (relative to ‖q‖∞) means converged.
ROUNDOFF = 64.0


class SceneStatic(StaticLoadStepping):
    """:class:`StaticLoadStepping` whose line search accepts residual growth up to GROWTH."""

    def _line_search(self, lam, q, mu, R, Phi, dx):
        n = self.system.n
        limit = GROWTH * max(np.abs(R).max(initial=0.0), np.abs(Phi).max(initial=0.0))
        s = 1.0
        for _ in range(self.max_backtrack):
            try:
                q1, mu1 = q + s * dx[:n], mu + s * dx[n:]
                R1, Phi1, Phi_q1 = self._residual(lam, q1, mu1)
            except DivergenceError:
                s *= 0.5
                continue
            if max(np.abs(R1).max(initial=0.0), np.abs(Phi1).max(initial=0.0)) <= limit:
                return q1, mu1, R1, Phi1, Phi_q1
            s *= 0.5
        raise DivergenceError(
            f"divergence at load factor {lam:.9g}: the Newton step blows up the residual"
        )

    def _advance(self, h, t_new):
        if self.system.n_constraints:  # scene models have none; keep the solver's path for others
            return super()._advance(h, t_new)
        q, mu, phi = self.q.copy(), self.mu, np.zeros(0)
        R = self._residual(t_new, q, mu)[0]
        self._scale = max(self._scale, np.abs(R).max())
        eps = np.finfo(float).eps
        for _ in range(self.newton_max_iter):
            if np.abs(R).max() <= self.newton_tol * self._scale:
                break
            K, _ = self.system.tangent(t_new, q, np.zeros_like(q))
            try:
                dx = spla.splu(sp.csc_matrix(K)).solve(R)
            except RuntimeError:  # exactly singular tangent (a limit or bifurcation point)
                msg = f"divergence at load factor {t_new:.9g}: singular tangent"
                raise DivergenceError(msg) from None
            self.nlu += 1
            self.n_newton += 1
            q, mu, R, _, _ = self._line_search(t_new, q, mu, R, phi, dx)
            if np.abs(dx).max() <= ROUNDOFF * eps * max(np.abs(q).max(), 1.0):
                break
        else:
            raise DivergenceError(
                f"divergence at load factor {t_new:.9g}: Newton did not converge in"
                f" {self.newton_max_iter} iterations"
                f" (relative residual {np.abs(R).max() / self._scale:.3g})"
            )
        self.q, self.t = q, t_new
