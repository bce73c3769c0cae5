"""Adapters to scipy's ODE integrators on the first-order form ``y = [q, v]``.

``ẏ = [v, a]`` of :class:`~solver.integrators.first_order.FirstOrderForm` (``a = M⁻¹Q`` with the
mass factorisation cached on the system). The implicit methods (Radau, BDF, LSODA) get the exact
Jacobian ``[[0, I], [−M⁻¹K, −M⁻¹C]]``, formed densely (fine for the few thousand coordinates these
methods are meant for; HHT/gen-α are the sparse workhorses); they and VODE's Adams refuse systems
with nonlinear constraints. The explicit Runge–Kutta methods (RK45, DOP853) integrate constrained
systems in the index-1 form of ``FirstOrderForm`` and project the state back onto ``Φ = 0``,
``Φ̇ = 0`` after every step (one more evaluation per step, at the projected state, which scipy's
next step starts from); their dense output is projected as well.

Every adapter has a budget of right-hand-side (force) evaluations, ``max_evaluations`` (default
:data:`MAX_EVALUATIONS`): a 20 ms stiff-contact run needs ~10⁵–10⁶ evaluations
(tests/hard/contact.py), i.e. minutes to hours; exceeding the budget ends the run with a
:class:`DivergenceError` naming the time and the count, instead of an open-ended crawl.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.integrate
from numpy.typing import ArrayLike

from solver.errors import DivergenceError, SolverError
from solver.integrators.base import Integrator, check_finite, warn_extraneous
from solver.integrators.first_order import (
    MAX_EVALUATIONS,
    FirstOrderForm,
    budget,
    check_initial_constraints,
)
from solver.system import MechanicalSystem
from solver.tolerances import IVP_ATOL, IVP_RTOL

__all__ = [
    "MAX_EVALUATIONS",
    "IvpAdapter",
    "RK45",
    "DOP853",
    "Radau",
    "BDF",
    "LSODA",
    "AdamsVODE",
]

class IvpAdapter(Integrator):
    """A scipy ``solve_ivp`` method driven on ``y = [q, v]``.

    Parameters
    ----------
    system, t0, q0, v0, t_bound
        See :class:`solver.integrators.base.Integrator`.
    rtol, atol : float
        Tolerances passed to scipy.
    max_evaluations : int or None
        Budget of force evaluations (None: :data:`MAX_EVALUATIONS`); exceeding it raises
        :class:`DivergenceError` naming the time.
    **options
        ``first_step``, ``max_step`` are passed on; anything else triggers a warning.
    """

    scipy_method: type = scipy.integrate.RK45
    implicit = False
    _passed = ("first_step", "max_step")

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        rtol: float = IVP_RTOL,
        atol: float = IVP_ATOL,
        max_evaluations: int | None = None,
        **options,
    ) -> None:
        super().__init__(system, t0, q0, v0, t_bound)
        warn_extraneous({k: v for k, v in options.items() if k not in self._passed}, type(self))
        kwargs = {k: v for k, v in options.items() if k in self._passed}
        self._rhs = FirstOrderForm(system, budget(max_evaluations, type(self)), not self.implicit)
        if self.implicit:
            kwargs["jac"] = self._rhs.jac
        if system.n_constraints:
            check_initial_constraints(system, self.t, self.q, self.v)
        y0 = np.concatenate([self.q, self.v])
        self._solver = self.scipy_method(
            self._rhs.fun, self.t, y0, self.t_bound, rtol=rtol, atol=atol, **kwargs
        )
        # λ at t0 (scipy's first evaluation); None without constraints, as the other ODE methods
        self.lam = self._rhs.lam.copy() if system.n_constraints else None

    def _step_impl(self):
        s = self._solver
        message = s.step()
        if s.status == "failed":
            return False, f"divergence at t = {s.t:.9g}: {message}"
        check_finite(s.t, q=s.y[: self.system.n], v=s.y[self.system.n :])
        if self.system.n_constraints:
            # back onto the manifold; the next step starts from here (its FSAL derivative too)
            s.y = self._rhs.project(s.t, s.y)
            s.f = self._rhs.fun(s.t, s.y)
            self.lam = self._rhs.lam.copy()
        self.t = s.t
        self.q, self.v = s.y[: self.system.n].copy(), s.y[self.system.n :].copy()
        self.nlu = getattr(s, "nlu", 0)
        return True, None

    def advance_to(self, t_out):
        t_out = min(float(t_out), self.t_bound)
        if t_out == self.t:
            return self.q.copy(), self.v.copy()
        while self.t < t_out:
            message = self.step()
            if message is not None:
                raise DivergenceError(message)
        # Dense output of the last step covers [t_old, t] ∋ t_out.
        y = self._solver.dense_output()(t_out)
        if self.system.n_constraints:  # projected, with λ there (joint-force probes)
            y = self._rhs.project(t_out, y)
            self._rhs.fun(t_out, y)
            self.lam = self._rhs.lam.copy()
        n = self.system.n
        return y[:n].copy(), y[n:].copy()


class RK45(IvpAdapter):
    """Dormand–Prince 5(4), explicit; constrained systems in index-1 form with projection."""

    scipy_method = scipy.integrate.RK45
    supports_constraints = True


class DOP853(IvpAdapter):
    """Dormand–Prince 8(5,3), explicit; constrained systems in index-1 form with projection."""

    scipy_method = scipy.integrate.DOP853
    supports_constraints = True


class Radau(IvpAdapter):
    """Radau IIA order 5, implicit (exact Jacobian)."""

    scipy_method = scipy.integrate.Radau
    implicit = True


class BDF(IvpAdapter):
    """Variable-order BDF, implicit (exact Jacobian)."""

    scipy_method = scipy.integrate.BDF
    implicit = True


class LSODA(IvpAdapter):
    """ODEPACK LSODA: Adams ↔ BDF switching (exact Jacobian for the stiff phases)."""

    scipy_method = scipy.integrate.LSODA
    implicit = True


class AdamsVODE(Integrator):
    """Variable-order (1–12) explicit Adams–Bashforth–Moulton predictor–corrector (VODE, Adams).

    Functional iteration (``method='adams'``, no Jacobian): the nonstiff PECE family Shabana's group
    uses on the reduced ANCF equations.

    Parameters
    ----------
    system, t0, q0, v0, t_bound
        See :class:`solver.integrators.base.Integrator`.
    rtol, atol : float
        VODE tolerances.
    max_order : int
        Highest Adams order (≤ 12).
    nsteps : int
        Internal steps allowed per call before VODE gives up.
    max_evaluations : int or None
        Budget of force evaluations over the run (None: :data:`MAX_EVALUATIONS`).
    first_step, max_step : float, optional
        Initial and largest internal step [s] (0 / None: VODE's own choice).
    """

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        rtol: float = IVP_RTOL,
        atol: float = IVP_ATOL,
        max_order: int = 12,
        nsteps: int = 100000,
        first_step: float | None = None,
        max_step: float | None = None,
        max_evaluations: int | None = None,
        **extraneous,
    ) -> None:
        super().__init__(system, t0, q0, v0, t_bound)
        warn_extraneous(extraneous, type(self))
        if not 1 <= max_order <= 12:
            raise SolverError(f"AdamsVODE: `max_order` must be in 1..12, got {max_order}")
        # functional iteration (no Jacobian): explicit in its stability
        self._rhs = FirstOrderForm(system, budget(max_evaluations, type(self)), True)
        self._error: DivergenceError | None = None
        self._ode = scipy.integrate.ode(self._fun)
        self._ode.set_integrator(
            "vode",
            method="adams",
            rtol=rtol,
            atol=atol,
            order=max_order,
            nsteps=nsteps,
            first_step=first_step or 0.0,
            max_step=max_step or 0.0,
        )
        self._ode.set_initial_value(np.concatenate([self.q, self.v]), self.t)

    def _fun(self, t, y):
        # Exceptions cannot cross the Fortran callback: remember the first one and hand VODE NaNs,
        # which makes it fail, then re-raise after it returns.
        try:
            return self._rhs.fun(t, y)
        except DivergenceError as exc:
            self._error = self._error or exc
            return np.full_like(y, np.nan)

    def _integrate(self, t_target, step):
        # VODE reports failures as UserWarnings; turn them into the DivergenceError below.
        with np.errstate(all="ignore"), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            y = self._ode.integrate(t_target, step=step)
        if self._error is not None:
            raise DivergenceError(f"{self._error} (VODE Adams)")
        if not self._ode.successful():
            raise DivergenceError(
                f"divergence at t = {self._ode.t:.9g}: VODE Adams failed"
                f" (istate {self._ode.get_return_code()}:"
                f" {'; '.join(str(w.message) for w in caught)})"
            )
        check_finite(self._ode.t, q=y[: self.system.n], v=y[self.system.n :])
        return y

    def _step_impl(self):
        # One internal VODE step (it may pass t_bound; ``advance_to`` interpolates instead).
        y = self._integrate(self.t_bound, step=True)
        self.t = min(self._ode.t, self.t_bound)
        self.q, self.v = y[: self.system.n].copy(), y[self.system.n :].copy()
        return True, None

    def advance_to(self, t_out):
        t_out = min(float(t_out), self.t_bound)
        if t_out > self.t:
            # VODE steps past t_out internally and interpolates (itask 1): outputs cost no steps.
            y = self._integrate(t_out, step=False)
            self.t = t_out
            self.q, self.v = y[: self.system.n].copy(), y[self.system.n :].copy()
            self.steps = int(self._ode._integrator.iwork[10])
            if self.t >= self.t_bound:
                self.status = "finished"
        return self.q.copy(), self.v.copy()
