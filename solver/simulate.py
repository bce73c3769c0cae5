"""The simulation driver: one call from initial state to outputs, probes, progress and results file.

``simulate(system, t_span, q0, v0, method="hht", ...)`` takes a name from :data:`METHODS` or an
integrator class. Outputs are produced only at the requested times: fixed-step methods choose equal
steps that land on each output time, adaptive methods interpolate with their dense output. A failed
step (non-finite state or forces, Newton failure at the minimum step) ends the run with
``success=False`` and a message naming the time and the quantity; nothing non-finite is recorded.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

from solver.errors import DivergenceError, SolverError
from solver.integrators.base import INTERRUPT, Integrator
from solver.integrators.explicit import AdamsBashforthMoulton
from solver.integrators.generalized_alpha import HHT, GeneralizedAlpha
from solver.integrators.scipy_ivp import BDF, DOP853, LSODA, RK45, AdamsVODE, Radau
from solver.integrators.static import StaticLoadStepping
from solver.system import MechanicalSystem

__all__ = ["METHODS", "Result", "simulate"]

#: Method names accepted by :func:`simulate`.
METHODS: dict[str, type[Integrator]] = {
    "hht": HHT,
    "genalpha": GeneralizedAlpha,
    "adams": AdamsVODE,
    "abm": AdamsBashforthMoulton,
    "RK45": RK45,
    "DOP853": DOP853,
    "Radau": Radau,
    "BDF": BDF,
    "LSODA": LSODA,
    "static": StaticLoadStepping,
}

#: Seconds of wall time between two progress reports.
_PROGRESS_INTERVAL = 0.2


@dataclass(frozen=True)
class Result:
    """Outcome of :func:`simulate`.

    Attributes
    ----------
    success : bool
    status : int
        0 reached the end, −1 failed.
    message : str
    t : ndarray (k,)
        Output times reached (a prefix of the requested ones on failure).
    q, v : ndarray (k, n)
    probes : dict name -> ndarray (k, ...)
    counters : dict
        ``nfev, njev, nlu, n_newton, steps, n_rejected`` and ``wall_time`` [s].
    """

    success: bool
    status: int
    message: str
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    probes: dict = field(default_factory=dict)
    counters: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.q.shape[0] != self.t.shape[0] or self.v.shape != self.q.shape:
            raise SolverError("Result: t, q, v lengths differ")

    def raise_for_status(self) -> None:
        """Raise :class:`DivergenceError` with the message if the run failed."""
        if not self.success:
            raise DivergenceError(self.message)


def _resolve(method) -> type[Integrator]:
    if isinstance(method, type) and issubclass(method, Integrator):
        return method
    if method not in METHODS:
        raise SolverError(f"simulate: unknown method {method!r}; choose one of {sorted(METHODS)}")
    return METHODS[method]


def _output_times(t_span, output_times) -> np.ndarray:
    t0, t1 = (float(x) for x in t_span)
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise SolverError(f"simulate: t_span must be increasing and finite, got {t_span}")
    if output_times is None:
        return np.linspace(t0, t1, 101)
    ts = np.asarray(output_times, dtype=float).ravel()
    if ts.size == 0 or (ts[1:] <= ts[:-1]).any() or ts[0] < t0 or ts[-1] > t1:
        raise SolverError("simulate: output_times must be increasing and inside t_span")
    return ts


class _Progress:
    """Throttled progress reports ``progress(t, steps_per_second, eta_seconds)``."""

    def __init__(self, callback, t0, t1):
        self.callback, self.t0, self.t1 = callback, t0, t1
        self.start = self.last = time.monotonic()

    def __call__(self, t, steps, force=False):
        now = time.monotonic()
        if self.callback is None or (not force and now - self.last < _PROGRESS_INTERVAL):
            return
        self.last = now
        elapsed = max(now - self.start, 1e-12)
        done = (t - self.t0) / (self.t1 - self.t0)
        eta = elapsed * (1.0 - done) / done if done > 0 else float("inf")
        self.callback(t, steps / elapsed, eta)


def simulate(
    system: MechanicalSystem,
    t_span,
    q0,
    v0=None,
    method="hht",
    output_times=None,
    probes: Mapping[str, Callable] | None = None,
    writer=None,
    progress: Callable[[float, float, float], None] | None = None,
    **options,
) -> Result:
    """Integrate ``system`` over ``t_span`` and record the state at ``output_times``.

    Parameters
    ----------
    system : MechanicalSystem
    t_span : (t0, t1)
        Time interval [s] (load-factor interval for ``method="static"``).
    q0, v0 : ndarray (n,)
        Initial coordinates and velocities (v0 None means at rest).
    method : str or Integrator subclass
        A key of :data:`METHODS` or a class.
    output_times : ndarray (k,), optional
        Increasing times inside ``t_span``; default 101 equally spaced.
    probes : dict name -> callable ``(t, q, v) -> array``, optional
        Recorded at every output time.
    writer : ResultWriter, optional
        Receives every output; closed with status ``"complete"`` or ``"failed: <message>"``.
    progress : callable ``(t, steps_per_second, eta_seconds)``, optional
        Called at most every 0.2 s and at the end.
    **options
        Passed to the integrator (``h``, ``alpha``, ``rho_inf``, ``rtol``, ``atol``, ...).

    Returns
    -------
    Result
    """
    cls = _resolve(method)
    ts = _output_times(t_span, output_times)
    t0, t1 = (float(x) for x in t_span)
    probes = dict(probes or {})
    wall0 = time.perf_counter()
    integrator = cls(system, t0, q0, v0, t1, **options)
    report = _Progress(progress, t0, t1)
    settings = {"method": cls.__name__, "t_span": [t0, t1], **options}
    recorder = _Recorder(system.n, list(probes), writer, settings)
    message, ok = "the end of t_span was reached", True
    try:
        with _sigint_between_steps():
            for t_out in ts:
                try:
                    q, v, values = _output(integrator, t_out, t0, probes)
                except DivergenceError as exc:
                    message, ok = str(exc), False
                    break
                if INTERRUPT.is_set():  # (methods that step inside a library, e.g. VODE)
                    raise KeyboardInterrupt
                recorder.add(t_out, q, v, values)
                report(t_out, integrator.steps)
    except BaseException as exc:  # Ctrl-C or a bug: still leave a complete, labelled file
        recorder.close(f"failed: {type(exc).__name__}: {exc}", _counters(integrator, wall0))
        raise
    report(recorder.t[-1] if recorder.t else t0, integrator.steps, force=True)
    counters = _counters(integrator, wall0)
    recorder.close("complete" if ok else f"failed: {message}", counters)
    return recorder.result(ok, message, counters)


@contextlib.contextmanager
def _sigint_between_steps() -> Iterator[None]:
    """While integrating, the first Ctrl-C (SIGINT) or SIGTERM (``timeout``, batch systems) only
    sets :data:`INTERRUPT`; the next step (or output) raises KeyboardInterrupt, so the results file
    is closed with its status either way. A second signal interrupts at once. Outside the main
    thread (Dask workers, GUIs) nothing is installed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        if INTERRUPT.is_set():  # impatient: the default behaviour, now
            raise KeyboardInterrupt
        INTERRUPT.set()

    INTERRUPT.clear()
    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
        INTERRUPT.clear()


def _output(integrator: Integrator, t_out: float, t0: float, probes: dict) -> tuple:
    """State and probe values at ``t_out``; :class:`DivergenceError` if anything is non-finite."""
    # Compare with t0, not integrator.t: adaptive methods may already have stepped past t_out.
    if t_out > t0:
        q, v = integrator.advance_to(t_out)
    else:  # the initial time
        q, v = integrator.q.copy(), integrator.v.copy()
    # fixed-step methods land on t_out, so their multipliers are λ(t_out): joint-force probes
    lam = getattr(integrator, "lam", None)
    integrator.system.multipliers = None if lam is None else np.array(lam, dtype=float)
    values = {name: np.asarray(fn(t_out, q, v), dtype=float) for name, fn in probes.items()}
    for name, x in values.items():
        if not np.isfinite(x).all():
            raise DivergenceError(f"divergence at t = {t_out:.9g}: non-finite probe {name}")
    return q, v, values


class _Recorder:
    """Collects outputs in memory and forwards them to the results writer (opened lazily, once
    the probe shapes are known from the first output)."""

    def __init__(self, n: int, probe_names: list, writer, settings: dict) -> None:
        self.n, self.writer, self.settings = n, writer, settings
        self.t: list[float] = []
        self.q: list[np.ndarray] = []
        self.v: list[np.ndarray] = []
        self.probes: dict[str, list] = {name: [] for name in probe_names}

    def add(self, t: float, q: np.ndarray, v: np.ndarray, values: dict) -> None:
        if self.writer is not None:
            if not self.t:
                shapes = {name: x.shape for name, x in values.items()}
                self.writer.open(self.n, shapes, self.settings)
            self.writer.append(t, q, v, values)
        self.t.append(t)
        self.q.append(q)
        self.v.append(v)
        for name, x in values.items():
            self.probes[name].append(x)

    def close(self, status: str, counters: dict) -> None:
        if self.writer is not None and getattr(self.writer, "is_open", False):
            self.writer.close(status, counters)

    def result(self, ok: bool, message: str, counters: dict) -> Result:
        return Result(
            success=ok,
            status=0 if ok else -1,
            message=message,
            t=np.array(self.t),
            q=np.array(self.q).reshape(-1, self.n),
            v=np.array(self.v).reshape(-1, self.n),
            probes={name: np.array(x) for name, x in self.probes.items()},
            counters=counters,
        )


def _counters(integrator: Integrator, wall0: float) -> dict:
    names = ("nfev", "njev", "nlu", "n_newton", "steps", "n_rejected")
    counters = {name: int(getattr(integrator, name)) for name in names}
    for name in ("n_backtrack", "n_retried", "n_floor"):  # Newton safeguards, where present
        if hasattr(integrator, name):
            counters[name] = int(getattr(integrator, name))
    counters["wall_time"] = time.perf_counter() - wall0
    return counters
