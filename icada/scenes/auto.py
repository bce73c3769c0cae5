"""``[integrator] method = "auto"``: HHT-α with a time step chosen by pilot runs.

A scene without ``[integrator]`` (or with ``method = "auto"``) is run with HHT-α (α = −0.2, the
solver's and the scene schema's default; docs/benchmarks.md finds HHT and generalized-α equally
accurate at equal step, and α hardly changes the error: on the 1 s flexible pendulum at
h = 0.75 ms, α = −0.3 … −0.02 give 2.3e-3 … 1.7e-3). The step is chosen for a relative error
target ``tolerance`` (default 1e-3, the benchmarks' target):

1. **Error measure.** Node positions only (the gradients are not lengths): the largest node
   distance over the outputs divided by the length of the structure's centre line, the relative
   position error of docs/benchmarks.md.
2. **Richardson pairs.** A pilot integrates with a step ``h0`` and with ``h0/2``; HHT-α is second
   order, so the error of the coarse run is ``e(h0) ≈ 4/3 ‖r_h0 − r_h0/2‖`` (checked against fine
   runs in tests/test_scenes_auto.py).
3. **First pass, whole run at the largest step.** ``h0`` = the output spacing (or ``max_step``),
   over all of ``t_end`` — cheap at that step — sampled in a *window* (the first
   ``PILOT_FRACTION`` of ``t_end``, at least two steps) and after it. It measures how much the
   error grows from the window to ``t_end`` (``growth``): released structures gather most of
   their error late (the pendulums ×10³ from 5 % to 100 % of the run, a short chain run ×10), so a
   fixed extrapolation is 100× too conservative on one scene or unsafe on another. If the pass
   stops early (wall-time budget ``PILOT_WALL_CAP``, or a divergence of the large step), the
   rest of the growth is taken as quadratic in time (motion from rest under constant loads).
4. **Later passes, the window only, near the chosen step.** The step is scaled to the target by
   ``e ∝ h^p`` — p = 2 at first, then the order observed between the last two window passes
   (1–2: the index-3 constraints and the vibrating error keep the pendulums near 1.5) — and,
   while it falls more than ``REPILOT`` below the pilot step, the window is piloted again there.
5. **Choice.** The largest ``h`` with ``SAFETY · e_window(h) · growth ≤ tolerance`` (``SAFETY``
   covers the growth being measured at the coarse step: it grows as the step shrinks), bounded
   above by the output spacing, ``max_step`` and ``GROWTH_LIMIT`` × the last pilot step, below by
   ``t_end / MAX_STEPS`` (the report then says the tolerance is not reachable).

What it cannot see: an error that a *finer* step amplifies more (the 2 s eight-link chains near
2 s, where runs at every affordable step still differ by 4e-2 — docs/scenes.md). Statics are not
chosen automatically: ``method = "static"`` keeps explicit load stepping.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass

import numpy as np

from solver.errors import DivergenceError

__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_TOLERANCE",
    "AutoChoice",
    "AutoSpec",
    "choose_step",
    "position_error",
]

#: Relative error target when the scene gives none (the benchmarks' target).
DEFAULT_TOLERANCE = 1e-3
#: HHT α of auto runs (the solver's default; ρ∞ = 2/3 damps the stiff axial modes of ANCF).
DEFAULT_ALPHA = -0.2
#: Share of ``t_end`` in the pilot window.
PILOT_FRACTION = 0.05
#: Sample times of the pilot error (equally spaced over the window, on coarse step ends).
PILOT_SAMPLES = 8
#: Samples of the first (full-length) pilot after its window.
FULL_SAMPLES = 20
#: Wall-time budget of one pilot pass (coarse and fine run) [s]: the coarse run stops after a
#: third of it.
PILOT_WALL_CAP = 20.0
#: Factor on the predicted error: the growth measured at the coarse step underestimates the
#: growth at finer steps (flexible pendulum, 1 s: 2000 at 2.5 ms, 5000 at 0.25 ms); with 3 the
#: measured errors are 0.02-0.8 × the tolerance 1e-3 on the scenes whose error a pilot can see
#: (benchmarks/scenes/bench_auto.py, docs/scenes.md; not the 2 s eight-link chains).
SAFETY = 3.0
#: The chosen step is at most this many times the coarse pilot step.
GROWTH_LIMIT = 2.0
#: A chosen step this many times below the pilot's is piloted again (the error scaling is not
#: trusted farther: the measured global orders of the pendulums are 1.3–1.6, not 2).
REPILOT = 1.5
#: The chosen step is at least ``t_end / MAX_STEPS``.
MAX_STEPS = 200_000
#: Smallest error order assumed between pilot passes.
MIN_ORDER = 1.0
#: Pilot passes at most (the first at the largest step, then near the chosen one).
_PASSES = 4
#: A pilot that diverges is retried with a four times smaller step at most this often.
_PILOT_RETRIES = 3


@dataclass(frozen=True)
class AutoSpec:
    """What the scene asks of an automatic choice.

    Parameters
    ----------
    tolerance : float
        Relative position error target over the run, in (0, 1).
    max_step : float or None
        Largest step allowed [s].
    alpha : float
        HHT α in [−1/3, 0].
    """

    tolerance: float = DEFAULT_TOLERANCE
    max_step: float | None = None
    alpha: float = DEFAULT_ALPHA


@dataclass(frozen=True)
class AutoChoice:
    """The step chosen by :func:`choose_step` and how.

    Attributes
    ----------
    h : float
        Chosen HHT step [s].
    alpha : float
    tolerance : float
        The target.
    t_end : float
        End of the run the step was chosen for [s].
    predicted_error : float
        Predicted relative error over ``t_end`` at ``h`` (safety factor included).
    pilot_error : float
        Richardson estimate of the relative error of the coarse pilot run at its window's end.
    order : float
        Order of the error in ``h`` used for the choice: 2 (HHT's), or the one observed between
        the last two window passes, in [``MIN_ORDER``, 2].
    pilot_step : float
        Coarse pilot step ``h0`` [s] (of the last pilot when it was repeated).
    pilot_t_end : float
        End of the pilot window [s].
    wall_time : float
        Wall time of the pilot runs [s].
    limited_by : str
        ``"tolerance"``, ``"output spacing"``, ``"max_step"``, ``"pilot step"`` (the growth
        limit) or ``"step floor"`` (the tolerance is not reachable within ``MAX_STEPS``).
    """

    h: float
    alpha: float
    tolerance: float
    t_end: float
    predicted_error: float
    pilot_error: float
    order: float
    pilot_step: float
    pilot_t_end: float
    wall_time: float
    limited_by: str

    def line(self) -> str:
        """The one-line report printed on stderr."""
        extra = "" if self.limited_by == "tolerance" else f", limited by the {self.limited_by}"
        return (
            f"icada: integrator auto: hht h = {self.h:.3g} s, alpha = {self.alpha:g} "
            f"(pilot error estimate {self.pilot_error:.2g} at h = {self.pilot_step:.3g} s over "
            f"{self.pilot_t_end:.3g} s, predicted {self.predicted_error:.2g} <= tolerance "
            f"{self.tolerance:.2g}{extra}, took {self.wall_time:.2f} s)"
        )

    def to_settings(self) -> dict:
        """Plain-JSON record stored under ``/settings`` ``integrator.auto``."""
        return {k: (float(v) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def _position_rows(mesh):
    """Rows of ``B`` that give the node positions: ``r = R q + r_b``, ``R (n_nodes·d, n_dof)``."""
    import scipy.sparse as sp  # lazily: scene parsing imports this module

    el = mesh.element
    nk, d = len(el.node_kinds), el.dim
    kr = el.node_kinds.index("r")
    nodes = np.arange(mesh.n_nodes)
    idx = ((nodes[:, None] * nk + kr) * d + np.arange(d)[None, :]).ravel()
    return sp.csr_matrix(mesh.constraints.B)[idx]


def _length(mesh) -> float:
    """Length of the centre line [m] (sum of the element lengths)."""
    return float(np.sum(np.asarray(mesh.sizes, dtype=float).reshape(mesh.n_elements, -1)[:, 0]))


def position_error(mesh, qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Largest node distance between two runs per output, relative to the centre-line length.

    Parameters
    ----------
    mesh : solver.mesh.Mesh
        The mesh whose reduced coordinates ``qa``, ``qb`` are (same times, so the prescribed part
        ``b(t)`` cancels).
    qa, qb : ndarray (k, n_dof)

    Returns
    -------
    ndarray (k,)
        ``max_node |r_a − r_b| / L`` (dimensionless).
    """
    R = _position_rows(mesh)
    dr = (R @ (np.atleast_2d(qa) - np.atleast_2d(qb)).T).T  # (k, n_nodes·d)
    d = mesh.element.dim
    dist = np.linalg.norm(dr.reshape(dr.shape[0], -1, d), axis=2)
    return dist.max(axis=1) / _length(mesh)


def _pilot(b, h: float, times: np.ndarray, alpha: float, deadline: float) -> np.ndarray:
    """Reduced coordinates at ``times`` (k, n) of one HHT run.

    Stops after ``deadline`` (perf_counter) or at a divergence with the prefix reached; a
    divergence before the first sample raises :class:`DivergenceError`.
    """
    from solver.integrators import HHT

    opts = {k: v for k, v in b.options.items() if k in ("newton_tol", "newton_max_iter", "newton")}
    integ = HHT(b.model, 0.0, b.q0, b.v0, float(times[-1]), h=h, alpha=alpha, **opts)
    out = []
    for t in times:
        try:
            out.append(integ.advance_to(float(t))[0])
        except DivergenceError:
            if not out:
                raise
            break  # a large pilot step that fails late still measured the growth up to here
        if time.perf_counter() > deadline:
            break
    return np.array(out)


def _estimate(b, h0: float, t_end: float, alpha: float, full: bool = False, window=None):
    """Richardson error of a coarse pilot at (about) step ``h0``.

    The window is ``PILOT_FRACTION · t_end`` rounded up to whole coarse steps (at least two), or
    ``window = (length, n_samples)`` of an earlier pass (so that the passes compare the same
    times). It is sampled ``n_samples ≤ PILOT_SAMPLES`` times on coarse step ends, so both runs
    take exactly ``h0`` and ``h0/2`` (``h0`` is reduced to fit). ``full``: the runs go on to
    ``t_end`` (``FULL_SAMPLES`` more samples, on coarse step ends) unless the wall-time budget
    or a divergence ends them earlier.

    Returns
    -------
    h0 : float
        The coarse step used [s].
    times : ndarray (k,)
        Sample times reached [s].
    error : ndarray (k,)
        Estimated relative position error of the coarse run at ``times``.
    window : (float, int)
        Window length [s] and its number of samples.
    """
    if window is None:
        n_coarse = max(2, math.ceil(PILOT_FRACTION * t_end / h0 - 1e-9))
        k = min(n_coarse, PILOT_SAMPLES)
        n_coarse = k * math.ceil(n_coarse / k)
        h0 = min(h0, t_end / n_coarse)
        length = n_coarse * h0
    else:
        length, k = window
        n_coarse = k * math.ceil(length / h0 / k - 1e-9)
        h0 = length / n_coarse
    times = length * np.arange(1, k + 1) / k
    if full:
        last = math.floor(t_end / h0 * (1 + 1e-9))
        m = np.unique(np.round(np.linspace(n_coarse, last, FULL_SAMPLES + 1)[1:]))
        times = np.concatenate([times, h0 * m[m > n_coarse]])
    budget = PILOT_WALL_CAP / 3.0  # the fine run costs about twice the coarse one
    coarse = _pilot(b, h0, times, alpha, time.perf_counter() + budget)
    fine = _pilot(b, h0 / 2.0, times[: len(coarse)], alpha, math.inf)
    n = len(fine)
    err = 4.0 / 3.0 * position_error(b.mesh, coarse[:n], fine)
    return h0, times[:n], err, (length, k)


def choose_step(b, t_end: float, spec: AutoSpec | None = None, output_times=None) -> AutoChoice:
    """Choose the HHT step of a built scene for ``spec.tolerance`` over ``[0, t_end]``.

    Parameters
    ----------
    b : icada.scenes.builder.Build
        The built scene (model, initial state, Newton options).
    t_end : float
        End of the run [s].
    spec : AutoSpec, optional
        Default: ``b.auto``.
    output_times : ndarray (k,), optional
        Output times (the step is at most their spacing); default ``b.times``.

    Returns
    -------
    AutoChoice

    Raises
    ------
    solver.errors.DivergenceError
        The pilot diverged even at a 64 times smaller step.
    """
    spec = spec or b.auto or AutoSpec()
    wall0 = time.perf_counter()
    ts = np.asarray(b.times if output_times is None else output_times, dtype=float)
    ts = np.unique(np.append(ts[ts <= t_end * (1 + 1e-12)], [0.0, t_end]))
    h_max = float(np.max(np.diff(ts)))
    limits = {"output spacing": h_max}
    if spec.max_step is not None:
        limits["max_step"] = float(spec.max_step)
    h_cap = min(limits.values())
    floor = t_end / MAX_STEPS
    h0 = h_cap  # the largest step the run could take: the pilot starts there
    growth = None  # e(t_end) / e(window), measured by the first, full-length pilot
    window = None  # (length, samples) of the first pass, kept by the later ones
    history: list[tuple[float, float]] = []  # (h0, window error) of each pass
    order = 2.0
    for attempt in range(_PASSES):  # later passes pilot again near the chosen step
        for retry in range(_PILOT_RETRIES + 1):
            try:
                h0, times, err, window = _estimate(
                    b, h0, t_end, spec.alpha, full=growth is None, window=window
                )
                break
            except DivergenceError as exc:
                if retry == _PILOT_RETRIES:
                    raise DivergenceError(
                        f"integrator auto: the pilot diverged at h = {h0:.3g} s: {exc}"
                    ) from None
                h0 /= 4.0
        e_window = float(np.max(err[: window[1]]))
        if growth is None:
            # quadratic growth over what the wall-time budget left unreached (module doc)
            unreached = (t_end / times[-1]) ** 2
            growth = unreached * (float(np.max(err)) / e_window if e_window > 0 else 1.0)
            growth = max(growth, 1.0)
        history.append((h0, e_window))
        if len(history) >= 3:
            # the order observed between the two passes near the choice (the first, at the
            # largest step, is often outside the asymptotic range); the pendulums show 1.3-1.6,
            # the index-3 constraints and the vibrating error keep it below the nominal 2
            (h_a, e_a), (h_b, e_b) = history[-2], history[-1]
            if h_a > h_b * 1.2 and e_a > 0 and e_b > 0:
                p = math.log(e_a / e_b) / math.log(h_a / h_b)
                order = float(np.clip(p, MIN_ORDER, 2.0))
        predicted0 = SAFETY * e_window * growth  # at h0
        h_tol = h0 * (spec.tolerance / predicted0) ** (1 / order) if predicted0 > 0 else math.inf
        if attempt < _PASSES - 1 and h_tol < h0 / REPILOT and h0 > floor:
            # far below the pilot step: the scaling is not trusted that far, pilot again there
            h0 = max(h_tol, floor)
            continue
        break
    candidates = {"tolerance": h_tol, "pilot step": GROWTH_LIMIT * h0, **limits}
    limited_by = min(candidates, key=candidates.get)
    h = candidates[limited_by]
    if h < floor:
        h, limited_by = floor, "step floor"
    return AutoChoice(
        h=float(h),
        alpha=float(spec.alpha),
        tolerance=float(spec.tolerance),
        t_end=float(t_end),
        predicted_error=float(predicted0 * (h / h0) ** order),
        order=order,
        pilot_error=float(e_window),
        pilot_step=float(h0),
        pilot_t_end=float(times[-1]),
        wall_time=time.perf_counter() - wall0,
        limited_by=limited_by,
    )


def report_stderr(line: str) -> None:
    """Default report: the line on stderr."""
    print(line, file=sys.stderr, flush=True)
