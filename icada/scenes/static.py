"""Static load stepping for scenes: the solver's :class:`StaticLoadStepping`, relaxed line search.

The solver's backtracking accepts a Newton step only if ``‖R‖²`` decreases. For slender beams this
stalls: a correct large-rotation step inflates the residual through the axial stiffness (EA/EI ~
12/h² per metre²), and the backtracking then creeps forward by ~0.2 % of the residual per iteration
(seen on rollup.toml: 30 iterations, then step halving down to λ = 1e-5). Here the full step is
taken unless the residual grows by more than :data:`GROWTH` (or becomes non-finite), then it
halves as before.
Newton's local quadratic convergence does the rest; the load-step halving of the base class still
catches steps that do not converge.
"""

from __future__ import annotations

import numpy as np

from solver.errors import DivergenceError
from solver.integrators.static import StaticLoadStepping

__all__ = ["GROWTH", "SceneStatic"]

#: Largest accepted growth of ‖[R, Φ]‖∞ in one full Newton step.
GROWTH = 1.0e4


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
