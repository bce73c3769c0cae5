"""Integrator base classes in the shape of scipy's ``OdeSolver``.

The base holds ``t, q, v, status`` and the work counters and has a public :meth:`Integrator.step`;
subclasses implement ``_step_impl() -> (success, message)``. :meth:`Integrator.advance_to` is what
:func:`solver.simulate.simulate` calls to reach each output time exactly.
"""

from __future__ import annotations

import math
import threading
import warnings

import numpy as np
from numpy.typing import ArrayLike

from solver.errors import DivergenceError, SolverError
from solver.system import MechanicalSystem
from solver.tolerances import LANDING_TOL, MIN_STEP_SLACK

__all__ = ["INTERRUPT", "Integrator", "FixedStepIntegrator", "warn_extraneous", "check_finite"]

#: Set by :func:`solver.simulate.simulate`'s SIGINT handler: the next step raises
#: KeyboardInterrupt. Ctrl-C thus lands between steps (never inside a results write, never in a
#: library callback such as a garbage-collector hook, where Python would swallow it).
INTERRUPT = threading.Event()


def warn_extraneous(extraneous: dict, cls: type) -> None:
    """Warn about options the integrator does not know (as scipy's ``solve_ivp`` does)."""
    if extraneous:
        names = ", ".join(f"`{k}`" for k in extraneous)
        warnings.warn(
            f"{cls.__name__}: ignoring unknown options: {names}", UserWarning, stacklevel=3
        )


def check_finite(t: float, **arrays: np.ndarray) -> None:
    """Raise :class:`DivergenceError` naming ``t`` and the first non-finite quantity."""
    for name, x in arrays.items():
        if not np.isfinite(x).all():  # (the method: half the cost of np.all's dispatch)
            raise DivergenceError(f"divergence at t = {t:.9g}: non-finite {name}")


class Integrator:
    """Base class of all integrators.

    Parameters
    ----------
    system : MechanicalSystem
        The system to integrate.
    t0 : float
        Initial time [s] (load factor for static solvers).
    q0, v0 : ndarray (n,)
        Initial coordinates and velocities.
    t_bound : float
        Final time; the integrator never steps past it.

    Attributes
    ----------
    t : float
    q, v : ndarray (n,)
    status : {"running", "finished", "failed"}
    steps, n_rejected, nlu, n_newton : int
        Accepted steps, rejected (halved) attempts, matrix factorisations, Newton iterations.
    """

    #: True for methods that handle the nonlinear constraints ``Φ(t, q) = 0``.
    supports_constraints = False

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
    ) -> None:
        self.system = system
        self.t = float(t0)
        self.t_bound = float(t_bound)
        if not self.t_bound > self.t:
            raise SolverError(f"{type(self).__name__}: t_bound {t_bound} must exceed t0 {t0}")
        self.q = np.array(q0, dtype=float)
        self.v = np.zeros_like(self.q) if v0 is None else np.array(v0, dtype=float)
        if self.q.shape != (system.n,) or self.v.shape != (system.n,):
            raise SolverError(f"{type(self).__name__}: q0, v0 must have shape ({system.n},)")
        if system.n_constraints and not self.supports_constraints:
            raise SolverError(
                f"method {type(self).__name__}: the system has {system.n_constraints} nonlinear"
                " constraints, which this ODE method cannot enforce; use method 'hht', 'genalpha',"
                " 'abm', 'RK45' or 'DOP853'"
            )
        check_finite(self.t, q=self.q, v=self.v)
        self.status = "running"
        self.message: str | None = None
        self.steps = self.n_rejected = self.nlu = self.n_newton = 0
        self._nfev0, self._njev0 = system.nfev, system.njev

    @property
    def nfev(self) -> int:
        """Force evaluations since construction."""
        return self.system.nfev - self._nfev0

    @property
    def njev(self) -> int:
        """Tangent evaluations since construction."""
        return self.system.njev - self._njev0

    def step(self) -> str | None:
        """Take one step; return None on success or the failure message (``status`` updated)."""
        if self.status != "running":
            raise RuntimeError("Attempt to step on a failed or finished integrator.")
        if INTERRUPT.is_set():
            raise KeyboardInterrupt
        try:
            success, message = self._step_impl()
        except DivergenceError as exc:
            success, message = False, str(exc)
        if not success:
            self.status, self.message = "failed", message
            return message
        self.steps += 1
        if self.t >= self.t_bound:
            self.status = "finished"
        return None

    def advance_to(self, t_out: float) -> tuple[np.ndarray, np.ndarray]:
        """Integrate up to ``t_out`` and return ``(q, v)`` there.

        Raises
        ------
        DivergenceError
            If a step fails; the message names the time and the quantity.
        """
        raise NotImplementedError

    def _step_impl(self) -> tuple[bool, str | None]:
        raise NotImplementedError


class FixedStepIntegrator(Integrator):
    """One-step method with a nominal step ``h`` and step halving on Newton failure.

    Parameters
    ----------
    h : float
        Nominal step [s]. :meth:`advance_to` shortens it to land on output times.
    min_step : float, optional
        Smallest step allowed when halving; default ``h / 2**12``; ``min_step = h`` turns
        halving off (the first failure ends the run).
    """

    def __init__(
        self,
        system: MechanicalSystem,
        t0: float,
        q0: ArrayLike,
        v0: ArrayLike | None,
        t_bound: float,
        h: float,
        min_step: float | None = None,
    ) -> None:
        super().__init__(system, t0, q0, v0, t_bound)
        if not (np.isfinite(h) and h > 0):
            raise SolverError(f"{type(self).__name__}: step `h` must be positive, got {h}")
        self.h = float(h)
        self.min_step = self.h / 2**12 if min_step is None else float(min_step)
        if not 0 < self.min_step <= self.h:
            raise SolverError(
                f"{type(self).__name__}: `min_step` must be in (0, h], got {min_step}"
            )
        # Attempt budget: step halving that never recovers would otherwise crawl on at h/2**12
        # for hours (e.g. one Newton iteration with a tight tolerance); stop with a diagnosis.
        self.max_attempts = 64 * math.ceil((self.t_bound - self.t) / self.h) + 1000
        self._h_land = self.h  # step that lands on the current stop time
        self._h_cap = np.inf  # cap left by step halving, relaxed again after successes
        self._t_stop = self.t_bound

    def _step_impl(self):
        remaining = self._t_stop - self.t
        h = min(self._h_land, self._h_cap, remaining)
        while True:
            if self.steps + self.n_rejected >= self.max_attempts:
                return False, (
                    f"step size collapsed at t = {self.t:.9g}: {self.steps} steps and "
                    f"{self.n_rejected} rejected attempts for a nominal step of {self.h:.3g} s "
                    "(Newton needs more iterations, a looser tolerance or a smaller nominal step)"
                )
            # Land exactly on the stop time (no round-off sliver left behind).
            landing = h >= remaining * (1.0 - LANDING_TOL)
            try:
                self._advance(remaining if landing else h, self._t_stop if landing else self.t + h)
            except DivergenceError as exc:
                self.n_rejected += 1
                if h / 2 < self.min_step * (1.0 - MIN_STEP_SLACK):
                    return False, f"{exc} (step halved down to the minimum {h:.3g} s)"
                h /= 2
                self._h_cap = h
                continue
            self._h_cap = 2.0 * h if 2.0 * h < self._h_land else np.inf
            return True, None

    def advance_to(self, t_out):
        self._t_stop = min(float(t_out), self.t_bound)
        while self.t < self._t_stop and self.status == "running":
            # Equal steps over the interval so that the last one lands on the output time.
            remaining = self._t_stop - self.t
            self._h_land = remaining / max(1, math.ceil(remaining / self.h - LANDING_TOL))
            message = self.step()
            if message is not None:
                raise DivergenceError(message)
        return self.q.copy(), self.v.copy()

    def _advance(self, h: float, t_new: float) -> None:
        """Advance the state by ``h`` to ``t_new`` or raise :class:`DivergenceError` unchanged."""
        raise NotImplementedError
