"""HHT-α and generalized-α (Chung–Hulbert) with index-3 Lagrange multipliers.

Both are the one-step family (convention of ancf-reference.md §7, weights on the *old* values)

.. math::

    M[(1-α_m) a_{n+1} + α_m a_n] + (1-α_f) G_{n+1} + α_f G_n = 0, \\quad
    G = Φ_q^T λ - Q(t, q, v), \\quad Φ(t_{n+1}, q_{n+1}) = 0,

    q_{n+1} = q_n + h v_n + h^2[(½-β) a_n + β a_{n+1}], \\quad
    v_{n+1} = v_n + h[(1-γ) a_n + γ a_{n+1}].

HHT-α is ``α_m = 0, α_f = −α``; weighting the constraint forces like the applied forces and
enforcing ``Φ = 0`` at position level is the HHT-I3 scheme of Negrut et al. (2007, JCND 2:73–85).
Newton solves for ``(a_{n+1}, λ_{n+1})`` on the sparse matrix

.. math::

    \\begin{bmatrix} S & (1-α_f) Φ_q^T \\\\ Φ_q & 0 \\end{bmatrix}, \\quad
    S = (1-α_m) M + (1-α_f)(γ h C + β h^2 [K + (Φ_q^T λ)_q]),

with the constraint row scaled by ``1/(β h²)`` (Negrut's scaling, which keeps the matrix condition
independent of ``h``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike

from solver.denselu import DENSE_NEWTON_LIMIT, as_dense, factor_dense
from solver.errors import DivergenceError, SolverError
from solver.fastsparse import square_constructor
from solver.integrators._newton_jit import (
    balance,
    newton_matrix,
    predict,
    predictors,
    subtract_update,
)
from solver.integrators.base import FixedStepIntegrator, check_finite, warn_extraneous
from solver.integrators.first_order import check_initial_constraints
from solver.system import MechanicalSystem
from solver.tolerances import (
    NEWTON_TOL,
    RANGE_SLACK,
    ROUNDOFF_TOL,
    ROUNDOFF_ULPS,
    STEP_MATCH_TOL,
)

__all__ = ["GeneralizedAlphaBase", "HHT", "GeneralizedAlpha"]

_EMPTY = np.zeros(0)  # Φ of unconstrained systems (read only)
_EPS, _TINY = float(np.finfo(float).eps), float(np.finfo(float).tiny)

#: Shortened steps the line search tries before it takes the last one (s ≥ 10⁻⁸).
_LINE_SEARCH_TRIALS = 8

#: Iterates the non-monotone line search compares a full Newton step against.
_LINE_SEARCH_WINDOW = 2

#: Modified Newton refactorises a kept matrix whose residual contraction rate
#: ``θ = ‖r_k+1‖∞ / ‖r_k‖∞`` exceeds this (a stalled iteration), whatever the prediction says.
_THETA_MAX = 0.9

#: A fresh-matrix Newton update that leaves the residual above this fraction of the last one
#: has stopped contracting (quadratic convergence would divide it by far more).
_STAGNATION = 0.5


class GeneralizedAlphaBase(FixedStepIntegrator):
    """Newton driver shared by :class:`HHT` and :class:`GeneralizedAlpha`.

    Parameters
    ----------
    system, t0, q0, v0, t_bound, h, min_step
        See :class:`solver.integrators.base.FixedStepIntegrator`.
    newton_tol : float
        Convergence when ``‖r‖∞ ≤ newton_tol · max(‖M a‖∞, ‖Q‖∞)`` and
        ``‖Φ‖∞ ≤ newton_tol · ‖Φ_q‖∞ ‖q‖∞``.
    newton_max_iter : int
        Iterations before the step counts as failed (and is halved).
    newton : {"full", "modified"}
        ``"full"`` refactorises the tangent every iteration; ``"modified"`` keeps the last
        factorisation (across iterations and steps, while ``h`` is unchanged) as long as its
        contraction rate ``θ`` (the largest ``‖r_k+1‖∞/‖r_k‖∞`` seen since it was factorised)
        is at most 0.9 and predicts convergence in the iterations left,
        ``‖r‖∞ θ^left ≤ newton_tol · scale``, and refactorises otherwise — fewer tangents
        and factorisations for a few more residuals (belt drives: 0.4–0.55× the
        factorisations); a step that fails on kept matrices is retried once with ``"full"``
        before it is halved.
    line_search : bool
        Safeguard (default on): when a full Newton update leaves ``‖F‖₂`` (``F`` the residual
        with the constraint rows scaled by ``1/(βh²)``) at or above the larger of the last two
        iterates' — a two-state cycle does exactly that — a kept matrix is refactorised, then
        the update is shortened (safeguarded quadratic backtracking, Armijo test) until the
        residual drops. Each damped iteration extends the iteration budget by one, up to
        ``2 · newton_max_iter``. It costs nothing while Newton contracts and one force
        evaluation per shortened trial; it ends the cycling of Newton on stiff regularised
        friction at the stick transition, which step halving cannot (the tanh stays steeper
        than the step even at ``h / 2¹²``).

    roundoff_tol : float
        Round-off floor acceptance: a fresh-matrix Newton update that no longer contracts the
        residual (by ≥ 2×) while ``‖r‖∞ ≤ roundoff_tol · scale`` (and ``‖Φ‖∞`` likewise) ends the
        iteration. The elastic forces are sums of terms of size ``E A |r| / l`` that cancel to
        the applied loads, so the residual cannot fall below ~``ε · E A / l · n`` — relative to
        the test's scale 3e-8 on a 64-link chain and 1.5e-7 on 128 links (n² growth), above
        the default ``newton_tol``; without this a long chain cycles at its floor until the step
        collapses. Default :data:`~solver.tolerances.ROUNDOFF_TOL`; 0 disables it.

    Attributes
    ----------
    n_floor : int
        Steps accepted at the residual's round-off floor (``roundoff_tol``).
    n_backtrack : int
        Residual evaluations spent on shortened (line-searched) updates.
    n_retried : int
        Modified-Newton steps that failed on kept matrices and were retried with full Newton.
    """

    supports_constraints = True
    alpha_m = 0.0
    alpha_f = 0.0
    beta = 0.25
    gamma = 0.5

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        h: float,
        min_step: float | None = None,
        newton_tol: float = NEWTON_TOL,
        newton_max_iter: int = 10,
        newton: str = "full",
        line_search: bool = True,
        roundoff_tol: float = ROUNDOFF_TOL,
        **extraneous,
    ) -> None:
        warn_extraneous(extraneous, type(self))
        super().__init__(system, t0, q0, v0, t_bound, h, min_step)
        if not 0 < newton_tol < 1:
            raise SolverError(
                f"{type(self).__name__}: `newton_tol` must be in (0, 1), got {newton_tol}"
            )
        self.newton_tol = float(newton_tol)
        self.newton_max_iter = int(newton_max_iter)
        if newton not in ("full", "modified"):
            raise SolverError(f"{type(self).__name__}: `newton` must be 'full' or 'modified'")
        self.newton = newton
        self.line_search = bool(line_search)
        if not 0 <= roundoff_tol < 1:
            raise SolverError(
                f"{type(self).__name__}: `roundoff_tol` must be in [0, 1), got {roundoff_tol}"
            )
        self.roundoff_tol = max(float(roundoff_tol), self.newton_tol)
        self.n_backtrack = self.n_retried = self.n_floor = 0
        self._lu = None  # (h, solve) of the last Newton matrix
        self._pattern = None  # _NewtonPattern of the sparse Newton matrix (built on first use)
        self._theta = 1.0  # observed contraction ‖r_k+1‖/‖r_k‖ of the kept matrix (modified)
        self._empty_C = None  # the last empty damping matrix the system returned
        self._predicted = (np.empty(system.n), np.empty(system.n), np.empty(system.n))
        self._dense = system.n + system.n_constraints <= DENSE_NEWTON_LIMIT
        self._M_dense = system.M.toarray() if self._dense else None
        # Systems that can assemble their tangents as dense arrays (MultibodySystem) do so for
        # the dense Newton path: new arrays each call, which _factor modifies in place.
        self._dense_tangent = getattr(system, "dense_tangent", None) if self._dense else None
        # M a in the residual: dense matvec below the limit (≈1.5 µs vs ≈8 µs sparse for n = 66)
        self._M_apply = self._M_dense if self._dense else system.M
        self.a, self.lam, self._G = self._initial_acceleration()

    def _initial_acceleration(self):
        """Consistent ``a0, λ0`` from ``M a + Φ_qᵀ λ = Q``, ``Φ_q a = γ``; also ``G0``."""
        sys_, t, q, v = self.system, self.t, self.q, self.v
        Q = sys_.forces(t, q, v)
        check_finite(t, forces=Q)
        m = sys_.n_constraints
        if m == 0:
            a = sys_.mass_factor.solve(Q)
            return a, np.zeros(0), -Q
        check_initial_constraints(sys_, t, q, v)
        Phi_q = sp.csr_matrix(sys_.constraint_jacobian(t, q))
        A = sp.bmat([[sys_.M, Phi_q.T], [Phi_q, None]], format="csc")
        rhs = np.concatenate([Q, sys_.constraint_acceleration_rhs(t, q, v)])
        x = spla.spsolve(A, rhs)
        self.nlu += 1
        a, lam = x[: sys_.n], x[sys_.n :]
        return a, lam, Phi_q.T @ lam - Q

    def _step_constants(self, h):
        """What the residual needs of the old state, once per step attempt.

        ``q = q̂ + βh² a``, ``v = v̂ + γh a`` (Newmark) with the predictors ``q̂, v̂`` of the old
        values (one compiled pass per residual, :func:`~solver.integrators._newton_jit.predict`),
        the old-value part of the residual and the old ``‖G‖∞`` of the residual scale.
        """
        # (the arrays of one step: a step's Newton iterations are over before the next begins)
        q_hat, v_hat, base = self._predicted
        g_old = predictors(
            self.q, self.v, self.a, self._G, self._M_apply @ (self.alpha_m * self.a), h,
            h * h * (0.5 - self.beta), h * (1.0 - self.gamma), self.alpha_f, q_hat, v_hat, base)
        return base, q_hat, v_hat, self.beta * h * h, self.gamma * h, g_old

    def _residual(self, h, t_new, a, lam, step):
        """State at ``a`` and the residuals; returns ``(q, v, G, Φ_q, r1, Φ, converged,
        ‖r1‖∞, within the round-off band, ‖q‖∞)``; ``step`` from :meth:`_step_constants`."""
        sys_, am, af, m = self.system, self.alpha_m, self.alpha_f, self.system.n_constraints
        base, q_hat, v_hat, cq, cv, g_old = step
        n = a.size
        q, v = np.empty(n), np.empty(n)
        q_max = predict(q_hat, v_hat, a, cq, cv, q, v)
        Q = sys_.forces(t_new, q, v)
        Phi_q = sys_.constraint_jacobian(t_new, q) if m else None
        G = (Phi_q.T @ lam - Q) if m else np.empty(n)
        Ma = self._M_apply @ a
        r1 = np.empty(n)
        ma, qa, norm, finite = balance(Ma, base, Q, G, 1.0 - am, 1.0 - af, not m, r1)
        # q and v are affine in a, which is finite (checked after every Newton update), so one
        # check of Q suffices here.
        if not finite:
            check_finite(t_new, forces=Q, q=q, v=v)
        self._res_scale = max(ma, qa, g_old)
        ok = norm <= self.newton_tol * self._res_scale
        near = norm <= self.roundoff_tol * self._res_scale
        Phi = sys_.constraints(t_new, q) if m else _EMPTY
        if m:
            phi_scale = abs(Phi_q).max() * q_max  # works for dense and sparse
            phi = np.abs(Phi).max()
            ok = ok and phi <= self.newton_tol * phi_scale
            near = near and phi <= self.roundoff_tol * phi_scale
        return q, v, G, Phi_q, r1, Phi, ok, norm, near, q_max

    def _advance(self, h, t_new):
        if self.newton == "full":
            return self._newton(h, t_new, False)
        try:
            return self._newton(h, t_new, True)
        except DivergenceError:
            # Modified Newton that stalls on a kept matrix is retried at the same h with a
            # fresh matrix every iteration before the caller halves the step (which would
            # change the time grid and cost more steps).
            self.n_retried += 1
            return self._newton(h, t_new, False)

    def _newton(self, h, t_new, keep):
        """Newton iterations of one step; ``keep``: reuse factorisations (modified Newton)."""
        n, bh2, m = self.system.n, self.beta * h * h, self.system.n_constraints
        a, lam = self.a.copy(), self.lam.copy()
        base = self._step_constants(h)  # old values
        dq_small, norm_old = False, np.inf
        res = self._residual(h, t_new, a, lam, base)
        merit = _merit(res, bh2)  # ‖F‖₂² of the current iterate
        recent = [merit]  # ‖F‖₂² of the accepted iterates
        # Damped iterations (globalisation, linear convergence) do not use up the budget of
        # Newton iterations, up to as many again.
        it, limit = 0, self.newton_max_iter
        while True:
            q, v, G, Phi_q, r1, Phi, ok, norm, _, q_max = res
            if keep and norm_old < np.inf:
                # the kept matrix's rate (an exact solve, norm_old = 0, has none to report)
                self._theta = max(self._theta, norm / max(norm_old, _TINY))
            if ok or dq_small:
                self.q, self.v, self.a, self.lam, self._G, self.t = q, v, a, lam, G, t_new
                return
            if it == limit:
                break
            it += 1
            # a landing step differs from h by round-off only: its matrix is as good
            fresh = not keep or self._lu is None or abs(self._lu[0] - h) > STEP_MATCH_TOL * h
            if not fresh:
                # Modified Newton: keep the matrix while its contraction rate θ (the largest
                # ‖r_k+1‖/‖r_k‖ seen since it was factorised, over steps) predicts convergence
                # within the iterations left, ‖r‖ θ^left ≤ tol; refactorise when it stalls
                # (θ > _THETA_MAX) or would not make it in time.
                theta, left = self._theta, limit - it + 1
                fresh = theta > _THETA_MAX or norm * theta**left > self.newton_tol * self._res_scale
            if fresh:
                self._lu = (h, self._factor(t_new, h, q, v, lam, Phi_q))
                self._theta = 0.0  # unknown until the next residual: trust a fresh matrix
            norm_old = norm
            F = np.concatenate([r1, Phi / bh2]) if m else r1
            dx, a_t, dx_max = self._newton_update(t_new, F, a)
            lam_t = lam - dx[n:] if m else lam
            res = self._residual(h, t_new, a_t, lam_t, base)
            # Safeguard, non-monotone (Grippo et al. 1986): a full step may raise ‖F‖₂ above the
            # current iterate's (Newton often does on its way in) but not above the larger of the
            # last two, which a two-state cycle does. Window 2 took the fewest residuals on the
            # stiff-friction rig (1 is monotone and 40 % dearer there; 4 lost the h = 5 ms runs).
            # A converged trial, or an update at round-off level, is taken as it is.
            ref, merit = max(recent[-_LINE_SEARCH_WINDOW:]), _merit(res, bh2)
            dq_small = bh2 * dx_max <= ROUNDOFF_ULPS * _EPS * max(q_max, _TINY)
            if fresh and res[8] and not res[6] and res[7] > _STAGNATION * norm:
                self.n_floor += 1  # stopped contracting at the force round-off: converged
                dq_small = True
            if self.line_search and merit >= ref and not (res[6] or dq_small):
                if not fresh:  # a stale matrix may point uphill: refactorise here first
                    self._lu = (h, self._factor(t_new, h, q, v, lam, Phi_q))
                    self._theta = 0.0
                    dx, a_t, _ = self._newton_update(t_new, F, a)
                    lam_t = lam - dx[n:] if m else lam
                    res = self._residual(h, t_new, a_t, lam_t, base)
                    merit = _merit(res, bh2)
                if merit >= ref:
                    a_t, lam_t, res = self._backtrack(h, t_new, a, lam, dx, recent[-1], base, merit)
                    merit = _merit(res, bh2)
                    limit = min(limit + 1, 2 * self.newton_max_iter)
            a, lam = a_t, lam_t
            recent.append(merit)
        self._lu = None
        raise DivergenceError(
            f"divergence at t = {t_new:.9g}: Newton did not converge in {it}"
            f" iterations (relative force residual {norm / max(self._res_scale, 1e-300):.3g})"
        )

    def _newton_update(self, t, F, a):
        """Solve the (possibly kept) Newton matrix for the residual ``F (n + m,)``; returns
        ``(dx (n + m,), a − dx[:n], max |dx[:n]|)``."""
        dx = self._lu[1](F)
        self.n_newton += 1
        a_t = np.empty(a.size)
        dx_max, finite = subtract_update(a, dx, a_t)
        if not finite:
            check_finite(t, **{"Newton update": dx})
        return dx, a_t, dx_max

    def _backtrack(self, h, t_new, a, lam, dx, merit0, base, merit1):
        """Damped update ``x − s·dx`` with the first ``s < 1`` that lowers ``‖F‖₂`` enough.

        Newton on a steep saturating law (the tanh of regularised friction at the stick
        transition) overshoots to the other branch and cycles between two states of equal
        residual; a shorter step lowers the residual since the exact Newton direction is a
        descent direction of ``φ(s) = ½‖F(x − s·dx)‖₂²`` with ``φ'(0) = −‖F‖₂²``. Each trial
        ``s`` minimises the quadratic through ``φ(0), φ'(0)`` and the last ``φ(s)``, kept in
        ``[s/10, s/2]`` (the standard safeguarded backtracking). ``merit0, merit1`` are
        ``‖F‖₂²`` at ``s = 0`` and ``s = 1``. Returns ``(a, λ, residual)`` of the accepted (or
        the last tried) step.
        """
        n, bh2 = self.system.n, self.beta * h * h
        s, merit = 1.0, merit1
        for _ in range(_LINE_SEARCH_TRIALS):
            # in units of ‖F‖²: the quadratic m0 (1 − 2s) + c s² through the last trial
            s_star = merit0 * s * s / (merit - merit0 + 2.0 * merit0 * s)
            s = min(max(s_star, 0.1 * s), 0.5 * s)
            a_t, lam_t = a - s * dx[:n], lam - s * dx[n:]
            res = self._residual(h, t_new, a_t, lam_t, base)
            self.n_backtrack += 1
            merit = _merit(res, bh2)
            if merit <= (1.0 - 2e-4 * s) * merit0:  # Armijo: φ(s) ≤ φ0 + 1e-4 s φ'(0)
                break
        return a_t, lam_t, res

    def _factor(self, t, h, q, v, lam, Phi_q):
        """Factorise the Newton matrix at ``(q, v, λ)``; return its solve function."""
        sys_, af = self.system, self.alpha_f
        if self._dense_tangent is not None:  # dense (K, C) built in place, no sparse blocks
            K, C = self._dense_tangent(t, q, v)
        else:
            K, C = sys_.tangent(t, q, v)
        H = None if Phi_q is None else sys_.constraint_force_jacobian(t, q, lam)
        bh2 = self.beta * h * h
        self.nlu += 1
        if self._dense:
            S = K if self._dense_tangent is not None else as_dense(K)
            # undamped models return an empty sparse C, the same object every time
            damped = C is not self._empty_C and not (sp.issparse(C) and C.nnz == 0)
            if not damped:
                self._empty_C = C
            # S = (1−α_f)βh² K + (1−α_m) M + (1−α_f)γh C in one pass, in place
            newton_matrix(S, (1.0 - af) * bh2, self._M_dense, 1.0 - self.alpha_m,
                          as_dense(C) if damped else S, (1.0 - af) * self.gamma * h, damped)
            if Phi_q is not None:
                if H is not None:
                    S += (1.0 - af) * bh2 * as_dense(H)
                P = as_dense(Phi_q)
                S = np.block([[S, (1.0 - af) * P.T], [P, np.zeros((P.shape[0], P.shape[0]))]])
            solve = factor_dense(S)
            if solve is None:
                raise DivergenceError(f"divergence at t = {t:.9g}: singular Newton matrix")
            return solve
        parts = _csr_parts(sys_.M, C, K, H, Phi_q)
        if self._pattern is None or not self._pattern.matches(parts):
            self._pattern = _NewtonPattern(parts, sys_.n)
        S = self._pattern.fill(parts, 1.0 - self.alpha_m, 1.0 - af, self.gamma * h, bh2)
        try:
            return spla.splu(S).solve
        except RuntimeError:  # exactly singular
            raise DivergenceError(f"divergence at t = {t:.9g}: singular Newton matrix") from None


def _csr_parts(M, C, K, H, Phi_q) -> tuple:
    """``(M, C, K, H, Φ_q)`` as CSR matrices (None for an absent or empty block).

    Not made canonical: a copy and sort of ``M`` (whose indices are unsorted) every
    factorisation would cost more than the sums it replaces; :class:`_NewtonPattern` sums
    duplicate entries itself.
    """
    out = []
    for k, A in enumerate((M, C, K, H, Phi_q)):
        if A is None:
            out.append(None)
            continue
        if not (sp.issparse(A) and A.format == "csr"):
            A = sp.csr_matrix(A)
        # M and Φ_q are kept when empty: they set the size (n + m) of the matrix
        out.append(A if A.nnz or k in (0, 4) else None)
    return tuple(out)


class _NewtonPattern:
    """The union CSC pattern of the sparse Newton matrix and where each block's entries go.

    The blocks of ``[[(1−α_m) M + (1−α_f)(γh C + βh² (K + H)), (1−α_f) Φ_qᵀ], [Φ_q, 0]]``
    (CSR, duplicates and unsorted indices allowed) keep their structure from one
    factorisation to the next (``M`` is constant, the mesh and multibody tangents come on
    fixed patterns), so their entries are mapped once to positions in the union pattern;
    each factorisation then fills the data array by a few vectorised multiply-adds instead
    of scipy sparse sums, a ``bmat`` and a CSC conversion (a third of a flexible-chain run,
    issue 7). :meth:`matches` detects a
    block whose structure changed (compared by ``indptr``, ``indices``), and the caller
    builds a new pattern.

    Parameters
    ----------
    parts : tuple
        ``(M, C, K, H, Φ_q)`` from :func:`_csr_parts`: CSR ``(n, n)`` blocks and the
        ``(m, n)`` constraint Jacobian, None where absent.
    n : int
        Number of coordinates.
    """

    def __init__(self, parts: tuple, n: int) -> None:
        self.n = n
        m = 0 if parts[4] is None else parts[4].shape[0]
        N = self.N = n + m
        self._struct = [None if A is None else (A.indptr.copy(), A.indices.copy())
                        for A in parts]
        rc = []  # (rows, cols) of each block's entries in the full matrix
        for k, A in enumerate(parts):
            if A is None:
                rc.append(None)
                continue
            rows = np.repeat(np.arange(A.shape[0], dtype=np.int64), np.diff(A.indptr))
            cols = A.indices.astype(np.int64)
            rc.append((rows + n, cols) if k == 4 else (rows, cols))
        if parts[4] is not None:  # the transposed block (1−α_f) Φ_qᵀ above the diagonal
            r, c = rc[4]
            rc.append((c, r))
        # column-major keys: sorted unique keys are CSC order
        keys = [c * N + r for r, c in (x for x in rc if x is not None)]
        self.keys = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=np.int64)
        self.indices = (self.keys % max(N, 1)).astype(np.int32)
        self.indptr = np.searchsorted(self.keys // max(N, 1), np.arange(N + 1)).astype(np.int32)
        self.pos = [None if x is None else np.searchsorted(self.keys, x[1] * N + x[0])
                    for x in rc]
        # blocks with duplicate entries (non-canonical CSR) are summed by bincount; the
        # others by one fancy-index update (unique positions, order irrelevant)
        self._dup = [p is not None and np.unique(p).size < p.size for p in self.pos]

    def matches(self, parts: tuple) -> bool:
        """Whether every block of ``parts`` has the structure this pattern was built for."""
        for A, st in zip(parts, self._struct, strict=True):
            if (A is None) != (st is None):
                return False
            # compared by value (O(nnz), ≈1 % of splu): the model's tangents come with fresh
            # copies of their index arrays, and a block sorted in place keeps its identity
            if A is not None and not (
                A.indices.size == st[1].size and A.indptr.size == st[0].size
                and np.array_equal(A.indptr, st[0]) and np.array_equal(A.indices, st[1])
            ):
                return False
        return True

    def fill(self, parts: tuple, wm: float, wf: float, gh: float, bh2: float) -> sp.csc_matrix:
        """The Newton matrix ``(N, N)`` for the block values of ``parts`` (same structure).

        ``wm = 1−α_m``, ``wf = 1−α_f``, ``gh = γh`` [s], ``bh2 = βh²`` [s²]. The products
        and sums are those (and in the order) of the scipy expression they replace, so the
        entries agree with it to the last bit.
        """
        M, C, K, H, P = parts
        data = np.zeros(self.keys.size)
        if K is not None:
            self._add(data, 2, bh2 * K.data)
        if C is not None:
            self._add(data, 1, gh * C.data)
        data *= wf
        self._add(data, 0, wm * M.data)
        if H is not None:
            self._add(data, 3, (wf * bh2) * H.data)
        if P is not None:
            self._add(data, 4, P.data)
            self._add(data, 5, wf * P.data)
        return _csc(data, self.indices, self.indptr, self.N)

    def _add(self, data: np.ndarray, k: int, vals: np.ndarray) -> None:
        """``data[pos_k] += vals`` (duplicate positions summed)."""
        if self._dup[k]:
            data += np.bincount(self.pos[k], weights=vals, minlength=data.size)
        else:
            data[self.pos[k]] += vals


# splu then skips its duplicate scan: the union pattern is canonical by construction
_csc = square_constructor("csc", canonical=True)


def _merit(res, bh2: float) -> float:
    """``‖F‖₂²`` of a :meth:`GeneralizedAlphaBase._residual` tuple, ``F = [r₁, Φ/(βh²)]``."""
    r1, Phi = res[4], res[5]
    if not Phi.size:  # no constraints: the empty product adds an exact zero to a sum of squares
        return float(r1 @ r1)
    return float(r1 @ r1 + (Phi @ Phi) / (bh2 * bh2))


class HHT(GeneralizedAlphaBase):
    """HHT-α (Hilber–Hughes–Taylor), index-3 with Lagrange multipliers (HHT-I3).

    Parameters
    ----------
    alpha : float
        In ``[−1/3, 0]``; default −0.2 (ρ∞ = (1+α)/(1−α) = 2/3). ``γ = ½ − α``,
        ``β = (1−α)²/4``. α = 0 is the trapezoidal rule.
    **options
        See :class:`GeneralizedAlphaBase`.
    """

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        h: float,
        alpha: float = -0.2,
        **options,
    ) -> None:
        if not -1.0 / 3.0 - RANGE_SLACK <= alpha <= 0.0:
            raise SolverError(f"HHT: `alpha` must be in [-1/3, 0], got {alpha}")
        self.alpha = float(alpha)
        self.alpha_m, self.alpha_f = 0.0, -self.alpha
        self.gamma = 0.5 - self.alpha
        self.beta = (1.0 - self.alpha) ** 2 / 4.0
        super().__init__(system, t0, q0, v0, t_bound, h, **options)

    @property
    def rho_inf(self) -> float:
        """Spectral radius at ``hω → ∞``: ``(1+α)/(1−α)``."""
        return (1.0 + self.alpha) / (1.0 - self.alpha)


class GeneralizedAlpha(GeneralizedAlphaBase):
    """Generalized-α of Chung & Hulbert (1993) with index-3 Lagrange multipliers.

    Parameters
    ----------
    rho_inf : float
        Spectral radius at ``hω → ∞`` in ``[0, 1]``; default 0.8.
        ``α_m = (2ρ∞−1)/(ρ∞+1)``, ``α_f = ρ∞/(ρ∞+1)``, ``γ = ½ − α_m + α_f``,
        ``β = (1 − α_m + α_f)²/4``.
    **options
        See :class:`GeneralizedAlphaBase`.
    """

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        h: float,
        rho_inf: float = 0.8,
        **options,
    ) -> None:
        if not 0.0 <= rho_inf <= 1.0:
            raise SolverError(f"GeneralizedAlpha: `rho_inf` must be in [0, 1], got {rho_inf}")
        self.rho_inf = float(rho_inf)
        self.alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
        self.alpha_f = rho_inf / (rho_inf + 1.0)
        self.gamma = 0.5 - self.alpha_m + self.alpha_f
        self.beta = (1.0 - self.alpha_m + self.alpha_f) ** 2 / 4.0
        super().__init__(system, t0, q0, v0, t_bound, h, **options)
