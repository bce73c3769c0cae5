"""Progress bar (rich) and the pre-run estimates of a simulation, shared by the commands.

The bar is drawn only on an interactive stderr and never with ``--quiet``, so pipes, logs and
batch jobs get no control characters. :func:`check_estimates` refuses, before any work, a run whose
step count or stored outputs the machine cannot hold, in one line naming the scene key.
"""

from __future__ import annotations

import math
import sys

from icada.errors import IcadaError

__all__ = ["COUNT_LIMITS", "MAX_STEPS", "check_document", "check_estimates", "progress_bar"]

#: Time steps a run may ask for (10⁸ steps take about a day at 1000 steps/s).
MAX_STEPS = 10**8


class _Bar:
    """``progress(t, steps_per_second, eta_seconds)`` drawing a rich bar on stderr."""

    def __init__(self, t_end: float, unit: str) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn

        self.t_end = t_end
        self._progress = Progress(
            TextColumn("{task.description}"), BarColumn(),
            TextColumn("{task.completed:.4g}/{task.total:.4g}  {task.fields[rate]}  "
                       "ETA {task.fields[eta]}"),
            console=Console(file=sys.stderr), transient=False,
        )
        self._task = self._progress.add_task(unit, total=t_end, rate="", eta="--")
        self._progress.start()

    def __call__(self, t: float, rate: float, eta: float) -> None:
        eta_s = f"{eta:.1f} s" if math.isfinite(eta) else "--"
        self._progress.update(self._task, completed=min(max(t, 0.0), self.t_end),
                              rate=f"{rate:.0f} steps/s", eta=eta_s)

    def close(self) -> None:
        self._progress.stop()


def progress_bar(t_end: float, unit: str, quiet: bool):
    """A progress callback for :func:`solver.simulate.simulate`, or None (quiet or no TTY)."""
    if quiet or not sys.stderr.isatty():
        return None
    return _Bar(float(t_end), unit)


def _budget() -> int:
    from solver.h5safe import memory_budget

    return memory_budget()


def check_estimates(label, t_end: float, step: float | None, n_outputs: int, n: int,
                    probes=None) -> None:
    """Refuse a run whose steps or in-memory outputs exceed what the machine can do.

    Parameters
    ----------
    label : str or Path
        The scene, for messages.
    t_end : float
        End time [s] (load factor for static runs).
    step : float or None
        Fixed step [s]; None for adaptive methods (no step estimate).
    n_outputs, n : int
        Output times and state size; the run keeps ``q, v`` of every output in memory.
    probes : mapping, optional
        Probe names (each costs at least one value per output).
    """
    if step is not None:
        steps = t_end / step if step > 0 else math.inf
        if not math.isfinite(steps) or steps > MAX_STEPS:
            raise IcadaError(f"{label}: [integrator] step = {step:g} needs {steps:.3g} steps to "
                             f"t_end = {t_end:g} (at most {MAX_STEPS:.0e}); choose a larger step")
    need = 8 * 2 * n_outputs * (2 * n + len(probes or ()))  # kept in memory and buffered
    if need > _budget():
        raise IcadaError(f"{label}: [output] n_outputs = {n_outputs} keeps {need / 2**30:.3g} "
                         f"GiB of states in memory, more than a quarter of this machine's "
                         f"({4 * _budget() / 2**30:.3g} GiB); record fewer outputs")


#: Upper bounds of counts in a scene document (beyond them the parser or the build would run out
#: of memory or time before any estimate): key -> limit.
COUNT_LIMITS = {("geometry", "n_elements"): 10**6, ("geometry", "n_per_segment"): 10**5,
                ("force", "n_gauss"): 64, ("integrator", "load_steps"): 10**6,
                ("integrator", "max_iterations"): 10**4, ("output", "n_outputs"): 10**7}


def _number(doc: dict, table: str, key: str):
    value = doc.get(table, {}).get(key) if isinstance(doc.get(table), dict) else None
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    return value if ok and math.isfinite(value) else None  # the parser reports the others


def check_document(label, doc: dict) -> None:
    """Bounds on the counts and the step of a raw scene document, before it is parsed.

    Refuses in one line naming the key: a count beyond :data:`COUNT_LIMITS`, ``[output] dt`` or
    ``[integrator] step`` giving more than ``n_outputs`` limit outputs or :data:`MAX_STEPS` steps to
    ``t_end``. Values of the wrong type are left to the parser's own message.
    """
    for (table, key), limit in COUNT_LIMITS.items():
        value = _number(doc, table, key)
        if value is not None and value > limit:
            raise IcadaError(f"{label}: [{table}] {key} = {value:.6g} is too large (at most "
                             f"{limit:g})")
    t_end = _number(doc, "output", "t_end")
    if t_end is None:
        return
    dt = _number(doc, "output", "dt")
    limit = COUNT_LIMITS[("output", "n_outputs")]
    if dt is not None and dt > 0 and t_end / dt > limit:
        raise IcadaError(f"{label}: [output] dt = {dt:g} gives {t_end / dt:.3g} outputs to "
                         f"t_end = {t_end:g} (at most {limit:g})")
    step = _number(doc, "integrator", "step")
    if step is not None and step > 0:
        check_estimates(label, t_end, step, 1, 0)
