"""Explicit Adams–Bashforth–Moulton predictor–corrector (PECE), variable step, for constrained
multibody systems — the "explicit Adams" of Hamed (2014, §4.6–4.7) and Shabana's group.

The state ``y = [q, v]`` obeys ``ẏ = f(t, y) = [v, a]`` with the accelerations (and multipliers)
of the index-1 equations of :class:`~solver.integrators.first_order.FirstOrderForm`. One step
from ``t_n`` to ``t_n + h`` with the derivatives ``f_n, f_{n-1}, …, f_{n-k+1}`` of the last ``k``
steps (any spacing):

* **P**: ``y_p = y_n + h Σ_j β_j f_{n-j}``, the Adams–Bashforth formula of order ``k``;
* **E**: ``f_p = f(t_{n+1}, y_p)``;
* **C**: ``y_c = y_n + h (β*_0 f_p + Σ_j β*_{j+1} f_{n-j})``, the Adams–Moulton formula of order
  ``k + 1`` on the same history (local extrapolation, as Shampine & Gordon's DE/STEP);
* the error estimate ``‖y_c − y_p‖`` (the order-``k`` local error) against
  ``atol + rtol |y|`` (RMS norm) accepts the step or rejects it (one evaluation lost);
* the accepted ``y_c`` is **projected** onto ``Φ = 0``, ``Φ̇ = 0`` (coordinate projection in the
  mass metric, the drift control of :mod:`~solver.integrators.first_order`), and
* **E**: ``f_{n+1} = f(t_{n+1}, y_{n+1})`` at the projected state enters the history (and gives
  the multipliers there).

Two evaluations per accepted step, whatever the order. The weights are those of the
interpolating polynomial through the actual (variable) step points, integrated over the new step
(a small Vandermonde solve per step), so the step changes freely: the next step is
``h · min(2, max(0.2, 0.9 err^{-1/(k+1)}))``. The run starts at order 1 (Euler predictor,
trapezoidal corrector) and raises the order by one per step until it reaches ``order − 1``
(predictor) / ``order`` (corrector). With a fixed step ``h`` (error control off) those first steps
are taken adaptively at a tight tolerance, so a fixed-step run has the method's order from the
start (what the order test measures). Output times are landed on exactly (the step is shortened;
no interpolation), so the multipliers at an output are those of the state there.

Explicit: the step is bounded by the stability of the highest frequencies (the axial modes of
stiff cables); physical damping of those modes (e.g. the viscoelastic ``cable-eb`` damping)
moves them and lets the error control take longer steps. Every evaluation counts against the
budget ``max_evaluations`` (:data:`~solver.integrators.first_order.MAX_EVALUATIONS`).
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import ArrayLike

from solver.errors import DivergenceError, SolverError
from solver.integrators.base import Integrator, check_finite, warn_extraneous
from solver.integrators.first_order import FirstOrderForm, budget, check_initial_constraints
from solver.system import MechanicalSystem
from solver.tolerances import IVP_ATOL, IVP_RTOL, LANDING_TOL

__all__ = ["AdamsBashforthMoulton", "adams_weights"]

#: Step-size controller: safety factor and the bounds of the change per step (growth beyond 2
#: makes the variable-step multistep formulas lose their zero-stability).
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 2.0
#: Tolerance of the adaptive start of a fixed-step run, relative to the solution.
_START_TOL = 1e-13


def adams_weights(tau: np.ndarray) -> np.ndarray:
    """Weights ``w (len(tau),)`` with ``∫₀¹ p(s) ds = Σ w_j p(τ_j)`` for every polynomial ``p``
    of degree ``< len(tau)``: the Adams weights of a step of unit length from 0 to 1.

    Parameters
    ----------
    tau : ndarray (k,)
        Distinct nodes in units of the step (0 is the step's start, negative the past ones, 1 its
        end for the Moulton formula).
    """
    k = tau.size
    V = np.vander(tau, k, increasing=True).T  # V[p, j] = τ_j^p
    return np.linalg.solve(V, 1.0 / np.arange(1, k + 1))


class AdamsBashforthMoulton(Integrator):
    """Variable-step explicit Adams–Bashforth–Moulton PECE with projection (module docstring).

    Parameters
    ----------
    system, t0, q0, v0, t_bound
        See :class:`solver.integrators.base.Integrator`.
    rtol, atol : float
        Tolerances of the local error estimate.
    order : int
        Order of the corrector, 2–8 (predictor ``order − 1``); default 4.
    h : float or None
        A fixed step [s] (error control off; the start is adaptive); None (default): adaptive.
    first_step, max_step : float, optional
        First and largest step [s] of the adaptive method.
    max_evaluations : int or None
        Budget of force evaluations (None: :data:`~solver.integrators.first_order.MAX_EVALUATIONS`).

    Attributes
    ----------
    lam : ndarray (m,) or None
        Multipliers at the current state (None without constraints).
    """

    supports_constraints = True

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        rtol: float = IVP_RTOL,
        atol: float = IVP_ATOL,
        order: int = 4,
        h: float | None = None,
        first_step: float | None = None,
        max_step: float | None = None,
        max_evaluations: int | None = None,
        **extraneous,
    ) -> None:
        super().__init__(system, t0, q0, v0, t_bound)
        warn_extraneous(extraneous, type(self))
        name = type(self).__name__
        if isinstance(order, bool) or order not in range(2, 9):
            raise SolverError(f"{name}: `order` must be an integer in 2..8, got {order!r}")
        for key, x in (("rtol", rtol), ("atol", atol), ("h", h), ("first_step", first_step),
                       ("max_step", max_step)):
            if x is not None and not (np.isfinite(x) and x > 0):
                raise SolverError(f"{name}: `{key}` must be positive, got {x}")
        self.rtol, self.atol, self.k = float(rtol), float(atol), int(order) - 1
        self.fixed_h = None if h is None else float(h)
        self.max_step = np.inf if max_step is None else float(max_step)
        if self.fixed_h is not None:
            self.max_step = min(self.max_step, self.fixed_h)
        self._rhs = FirstOrderForm(system, budget(max_evaluations, type(self)), True)
        if system.n_constraints:
            check_initial_constraints(system, self.t, self.q, self.v)
        y = np.concatenate([self.q, self.v])
        f = self._rhs.fun(self.t, y)
        self.lam = self._rhs.lam.copy() if system.n_constraints else None
        self._y = y
        self._ts: deque = deque([self.t], maxlen=self.k)  # newest first
        self._fs: deque = deque([f], maxlen=self.k)
        self._h = self._first_step(y, f) if first_step is None else float(first_step)
        self._h = min(self._h, self.max_step, self.t_bound - self.t)
        self._t_stop = self.t_bound
        self._start: AdamsBashforthMoulton | None = None  # the start of a fixed-step run

    def _first_step(self, y: np.ndarray, f: np.ndarray) -> float:
        """``0.01 ‖y‖/‖f‖`` in the error norm (the usual guess; the order-1 start corrects it)."""
        scale = self.atol + self.rtol * np.abs(y)
        d0, d1 = _rms(y / scale), _rms(f / scale)
        return 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1

    @property
    def n_projections(self) -> int:
        """Simplified-Newton position corrections of the projection so far."""
        return self._rhs.n_projections

    def _attempt(self, h: float, t_new: float, k: int):
        """One PEC attempt of order ``k``; returns ``(err, y_c)`` (err in the error norm)."""
        tau = (np.array(list(self._ts)[:k]) - self.t) / h
        F = np.array(list(self._fs)[:k])
        y_p = self._y + h * (adams_weights(tau) @ F)
        f_p = self._rhs.fun(t_new, y_p)
        w = adams_weights(np.concatenate([[1.0], tau]))
        y_c = self._y + h * (w[0] * f_p + w[1:] @ F)
        check_finite(t_new, q=y_c[: self.system.n], v=y_c[self.system.n :])
        scale = self.atol + self.rtol * np.maximum(np.abs(self._y), np.abs(y_c))
        return _rms((y_c - y_p) / scale), y_c

    def _clip(self, h: float) -> tuple[float, float]:
        """``(h, t_new)``: the step shortened to land on the stop time (two equal steps
        instead of a sliver before it)."""
        remaining = self._t_stop - self.t
        if h >= remaining * (1.0 - LANDING_TOL):
            return remaining, self._t_stop
        if h > 0.5 * remaining:
            h = 0.5 * remaining
        return h, self.t + h

    def _step_impl(self):
        if self.fixed_h is None:
            ok = self._adaptive_step()
        else:
            ok = self._fixed_step()
        if ok is not True:
            return False, ok
        n = self.system.n
        self.q, self.v = self._y[:n].copy(), self._y[n:].copy()
        if self.lam is not None:
            self.lam = self._rhs.lam.copy()
        return True, None

    def _accept(self, t_new: float, y: np.ndarray, f: np.ndarray) -> bool:
        self.t, self._y = t_new, y
        self._ts.appendleft(t_new)
        self._fs.appendleft(f)
        return True

    def _fixed_step(self):
        h, t_new = self._clip(self.fixed_h)
        if len(self._ts) < self.k:
            # the start: one step of the fixed grid by a tight adaptive run (its order ramp
            # would otherwise cost the fixed-step run its order); its state continues the grid
            if self._start is None:
                scale = max(1.0, float(np.abs(self._y).max()))
                n = self.system.n
                self._start = AdamsBashforthMoulton(
                    self.system, self.t, self._y[:n], self._y[n:], self.t_bound,
                    rtol=_START_TOL, atol=_START_TOL * scale, order=8,
                    max_evaluations=self._rhs.budget)
            self._start.advance_to(t_new)
            self._rhs.lam = self._start._rhs.lam
            return self._accept(t_new, self._start._y, self._start._fs[0])
        self._start = None
        k = self.k
        try:
            _, y_c = self._attempt(h, t_new, k)
            y = self._rhs.project(t_new, y_c)
            return self._accept(t_new, y, self._rhs.fun(t_new, y))
        except DivergenceError as exc:
            return f"{exc} (fixed step h = {h:.3g} s)"

    def _adaptive_step(self):
        h_prop = self._h
        k = min(self.k, len(self._ts))
        h, rejected = h_prop, False
        while True:
            h, t_new = self._clip(h)
            if h <= 16.0 * np.finfo(float).eps * max(abs(self.t), 1.0):
                return (f"step size collapsed at t = {self.t:.9g} (h = {h:.3g} s,"
                        f" {self.steps} steps, {self.n_rejected} rejected)")
            try:
                err, y_c = self._attempt(h, t_new, k)
                if err <= 1.0:
                    y = self._rhs.project(t_new, y_c)
                    f = self._rhs.fun(t_new, y)
                    break
            except DivergenceError:
                if self._rhs.count >= self._rhs.budget:
                    raise
                err = np.inf
            self.n_rejected += 1
            rejected = True
            h *= max(_MIN_FACTOR, _SAFETY * err ** (-1.0 / (k + 1))) if np.isfinite(err) \
                else 0.25
        raw = np.inf if err == 0 else _SAFETY * err ** (-1.0 / (k + 1))
        h_next = h * min(_MAX_FACTOR, raw)
        if h < h_prop and not rejected:  # shortened to land: the proposal still stands
            h_next = max(h_next, min(h_prop, h * raw))
        self._h = min(h_next, self.max_step)
        return self._accept(t_new, y, f)

    def advance_to(self, t_out):
        self._t_stop = min(float(t_out), self.t_bound)
        while self.t < self._t_stop and self.status == "running":
            message = self.step()
            if message is not None:
                raise DivergenceError(message)
        return self.q.copy(), self.v.copy()


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x)))
