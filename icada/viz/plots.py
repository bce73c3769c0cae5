"""Line plots (matplotlib, Agg): probes against time and fields along the arc length.

The figures are built with :class:`matplotlib.figure.Figure` directly (no pyplot state, no display)
and returned, so callers and tests can inspect their axes and lines; :func:`save_figure` writes
them. A field along the arc length is drawn one line per run with a break (NaN) at every element
end, so a jump at a joint is a visible step instead of a steep segment (thesis Figs. 15–16, 28–31).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from icada.errors import IcadaError
from icada.viz._fields import arc_length, check_field, field_values

__all__ = ["MAX_LINES", "along_figure", "along_values", "probe_figure", "save_figure"]

_SIZE_IN, _DPI = (8.0, 5.0), 100  # 800 × 500 pixels
_COMPONENTS = "xyz"
#: More lines than this on a probe plot: each run is drawn as its envelope and mean instead.
MAX_LINES = 10
_JOINT_GID = "joint"


def _figure():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=_SIZE_IN, dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, out: str | os.PathLike) -> Path:
    """Write ``fig`` to ``out`` (format from the suffix) atomically; returns the path."""
    out = Path(out)
    if not out.parent.is_dir():
        raise IcadaError(f"{out}: directory {out.parent} does not exist")
    tmp = out.with_name(f"{out.name}.tmp-{os.getpid()}")
    try:
        fig.savefig(tmp, format=out.suffix.lstrip(".") or "png")
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return out


def _labels(runs: Sequence, labels: Sequence[str] | None) -> list[str]:
    if labels is None:
        return [r.label for r in runs]
    if len(labels) != len(runs):
        raise IcadaError(f"{len(labels)} labels for {len(runs)} files")
    return list(labels)


def _probe_columns(name: str, value: np.ndarray, component: int | None,
                   names: Sequence[str] | None = None):
    """``[(suffix, column (k,))]`` of a probe: scalars as is, vectors per component."""
    flat = value.reshape(value.shape[0], -1)
    if component is not None:
        if not 0 <= component < flat.shape[1]:
            raise IcadaError(f"probe {name!r}: component {component} not in 0..{flat.shape[1] - 1}")
        return [(_suffix(component, flat.shape[1], names), flat[:, component])]
    return [(_suffix(j, flat.shape[1], names), flat[:, j]) for j in range(flat.shape[1])]


def _suffix(j: int, n: int, names: Sequence[str] | None = None) -> str:
    if n == 1:
        return f" {names[0]}" if names and len(names) == 1 and names[0] else ""
    if names is not None and len(names) == n:
        return f" {names[j]}"
    return f" {_COMPONENTS[j]}" if n <= 3 else f" [{j}]"


def _groups(name: str, value: np.ndarray, component: int | None, names) -> list:
    """``[(suffix, values (k, m))]``: one group per named last-axis component (``m`` = the other
    axes, e.g. the sample points of a strain profile), else one per flat column."""
    if component is None and names and value.ndim > 2 and value.shape[-1] == len(names):
        k = value.shape[0]
        return [(f" {n}", value[..., j].reshape(k, -1)) for j, n in enumerate(names)]
    return [(suffix, col[:, None]) for suffix, col in
            _probe_columns(name, value, component, names if value.ndim <= 2 else None)]


def _draw(ax, t, groups, label: str, envelope: bool) -> None:
    """Each group as its lines, or (``envelope``) as its mean and min..max band."""
    if envelope and len(groups) > 1 and all(g.shape[1] == 1 for _, g in groups):
        groups = [("", np.hstack([g for _, g in groups]))]  # many unnamed columns: one band
    for suffix, g in groups:
        if g.shape[1] == 1 or not envelope:
            for j in range(g.shape[1]):
                ax.plot(t, g[:, j], label=f"{label}{suffix}" if j == 0 else None)
            continue
        line = ax.plot(t, g.mean(axis=1), label=f"{label}{suffix} mean of {g.shape[1]}")[0]
        ax.fill_between(t, g.min(axis=1), g.max(axis=1), color=line.get_color(), alpha=0.25,
                        label=f"{label}{suffix} min..max")


def probe_figure(runs: Sequence, probe: str, component: int | None = None,
                 labels: Sequence[str] | None = None, ylabel: str | None = None):
    """A probe against time for one or several runs on one axis (thesis Figs. 9–11, 23).

    Parameters
    ----------
    runs : sequence of icada.viz.data.Run
    probe : str
        Probe name (``/probes/<name>``).
    component : int, optional
        Only this component of a vector probe (default: every component, one line each).
    labels : sequence of str, optional
        Legend entries per run (default: file names).
    ylabel : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        One axis with ``len(runs) × n_components`` lines named by the recorded component names;
        beyond :data:`MAX_LINES` lines each run is drawn as the mean line and the min..max band
        of its components. The y label carries the recorded unit.
    """
    fig = _figure()
    ax = fig.add_subplot()
    parts = []
    for run, label in zip(runs, _labels(runs, labels), strict=True):
        t, value = run.probe(probe)
        info = getattr(run, "probe_info", {}).get(probe, {})
        parts.append((t, label, _groups(probe, np.asarray(value), component,
                                        info.get("components"))))
    many = sum(g.shape[1] for _, _, gs in parts for _, g in gs) > MAX_LINES
    for t, label, groups in parts:
        _draw(ax, t, groups, label, many)
    static = all(r.static for r in runs)
    ax.set_xlabel("load factor λ [-]" if static else "time t [s]")
    units = {getattr(r, "probe_info", {}).get(probe, {}).get("unit") for r in runs}
    unit = units.pop() if len(units) == 1 else None
    ax.set_ylabel(ylabel or (f"{probe} [{unit}]" if unit else probe))
    ax.grid(True, alpha=0.3)
    if len(ax.lines) > 1 or many:
        ax.legend(fontsize="small")
    return fig


def along_values(run, field: str, time: float | None = None,
                 n_samples: int = 17) -> tuple[float, np.ndarray, np.ndarray]:
    """``(t, s (n_el, n), values (n_el, n))``: field ``field`` on the centre line against the
    reference arc length ``s`` (m) at the output nearest to ``time`` (None: last)."""
    mesh = run.mesh
    if mesh.element.size_width != 1:
        raise IcadaError(f"{run.path}: values along the arc length need line elements, "
                         f"not {mesh.element.name}")
    check_field(mesh.element, field)
    t, e = run.configuration(time)
    u = np.linspace(0.0, 1.0, n_samples)
    x = np.zeros((mesh.n_elements, n_samples, 3))
    x[..., 0] = u[None] * mesh.sizes[:, None]
    return t, arc_length(mesh, u), field_values(mesh, e, field, x)


def _joint_positions(run, s: np.ndarray) -> np.ndarray:
    """Arc lengths of element ends joined by a joint rather than a shared node."""
    conn = run.mesh.connectivity
    shared = conn[1:, 0] == conn[:-1, 1]
    return s[:-1, -1][~shared]


def along_figure(runs: Sequence, field: str, time: float | None = None,
                 labels: Sequence[str] | None = None, n_samples: int = 17):
    """A field along the arc length at one time for one or several runs on one axis.

    Parameters
    ----------
    runs : sequence of icada.viz.data.Run
    field : str
        Field name (``exx``, ``kappa``, ...).
    time : float, optional
        Output time (nearest output is used; None: last).
    labels : sequence of str, optional
    n_samples : int
        Points per element.

    Returns
    -------
    matplotlib.figure.Figure
        One data line per run (label = file/label, ``gid`` None); the element ends of the first
        run's joints are dotted vertical lines with ``gid = "joint"``.
    """
    fig = _figure()
    ax = fig.add_subplot()
    info = None
    used = []
    for k, (run, label) in enumerate(zip(runs, _labels(runs, labels), strict=True)):
        run.require_mesh("fields along the arc length")
        t, s, v = along_values(run, field, time, n_samples)
        info = check_field(run.mesh.element, field)
        nan = np.full((s.shape[0], 1), np.nan)
        ax.plot(np.hstack([s, nan]).ravel(), np.hstack([v, nan]).ravel(), label=f"{label}")
        used.append(t)
        if k == 0:
            for sj in _joint_positions(run, s):
                ax.axvline(sj, color="grey", ls=":", lw=0.8, gid=_JOINT_GID)
    ax.set_xlabel("arc length s [m]")
    ax.set_ylabel(info.title)
    times = sorted({f"{t:g}" for t in used})
    ax.set_title(f"t = {', '.join(times)} s")
    ax.grid(True, alpha=0.3)
    if len(runs) > 1:
        ax.legend()
    return fig
