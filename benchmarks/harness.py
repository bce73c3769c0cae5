"""The one harness every benchmark script uses: timers, BLAS pinning, tables, ``--json``, argparse.

Scripts live in folders by purpose (``kernels/``, ``scenes/``, ``io/``, ``tools/``, ``peers/``,
``hard/``) and start with::

    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

    from benchmarks.harness import cpu_per_call, parser, print_table, write_json  # noqa: E402

so they run as ``python benchmarks/kernels/bench_forces.py`` and as
``python -m benchmarks.kernels.bench_forces``; ``benchmarks/run_all.py`` runs them all.

Timing on the project's shared 2-core machine: :func:`cpu_per_call` (least CPU seconds per call
over batches) for short calls, :func:`timed` (CPU and wall seconds of one call) for whole runs and
:func:`best_of` (the least of a few timed calls, keeping the result) for calls of seconds;
both with OpenBLAS pinned to one thread where BLAS is involved (:func:`single_blas_thread`).
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = [
    "ROOT",
    "Timing",
    "best_of",
    "case_rows",
    "cpu_per_call",
    "cpu_per_call_interleaved",
    "format_table",
    "load_average",
    "parser",
    "print_case_rows",
    "print_table",
    "single_blas_thread",
    "solve_seconds",
    "timed",
    "write_json",
]

#: The repository root (samples/, docs/, benchmarks/).
ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------------------- BLAS threads
def _openblas_setters() -> list[tuple[Callable, Callable]]:
    """``(get, set)`` thread-count functions of every OpenBLAS loaded in this process.

    numpy and scipy wheels each bundle their own OpenBLAS (numpy's with 64-bit integers and a
    ``64_`` suffix); both are used in a step (batched matmul in the force kernels, LAPACK LU in
    Newton), so both are pinned. Found from ``/proc/self/maps``; elsewhere the list is empty.
    """
    try:
        with open("/proc/self/maps") as fh:
            paths = {
                ln.split()[-1] for ln in fh if "openblas" in ln and ln.rstrip().endswith(".so")
            }
    except OSError:
        return []
    out = []
    for path in sorted(paths):
        lib = ctypes.CDLL(path)
        for suffix in ("64_", ""):
            get = getattr(lib, f"scipy_openblas_get_num_threads{suffix}", None)
            put = getattr(lib, f"scipy_openblas_set_num_threads{suffix}", None)
            if get is None or put is None:
                get = getattr(lib, f"openblas_get_num_threads{suffix}", None)
                put = getattr(lib, f"openblas_set_num_threads{suffix}", None)
            if get is not None and put is not None:
                get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                out.append((get, put))
                break
    return out


@contextlib.contextmanager
def single_blas_thread() -> Iterator[int]:
    """Run the body with every loaded OpenBLAS on one thread; yields how many libraries were pinned.

    Timing on a shared 2-core machine: a threaded BLAS call that has to wait for a descheduled
    peer thread costs 10–80× its single-thread time, so threaded timings measure the load, not
    the code. The previous thread counts are restored on exit.
    """
    import numpy  # noqa: F401  (loads numpy's OpenBLAS)
    import scipy.linalg  # noqa: F401  (loads scipy's)

    libs = _openblas_setters()
    before = [get() for get, _ in libs]
    for _, put in libs:
        put(1)
    try:
        yield len(libs)
    finally:
        for (_, put), n in zip(libs, before, strict=True):
            put(n)


# ------------------------------------------------------------------------------------ timers
def cpu_per_call(fn: Callable[[], object], repeats: int = 5, min_time: float = 0.05) -> float:
    """Least CPU seconds per call of ``fn`` over ``repeats`` batches of at least ``min_time`` s.

    CPU time and the minimum are the least disturbed by other processes on a shared machine
    (with one BLAS thread CPU time is the time of this thread). One untimed call first: the first
    call pays einsum path planning, numba compilation and lazy imports.
    """
    return cpu_per_call_interleaved([fn], repeats, min_time)[0]


def cpu_per_call_interleaved(
    fns: Sequence[Callable[[], object]],
    repeats: int = 5,
    min_time: float = 0.05,
    reduce: Callable[[Sequence[float]], float] = min,
) -> list[float]:
    """:func:`cpu_per_call` for several functions, round-robin: each round times every function
    once, and ``reduce`` (default the least; ``numpy.median`` for a typical value) of the
    ``repeats`` rounds is kept. A load change on the shared machine then hits all functions alike
    instead of whichever model happened to run at the time."""
    for fn in fns:
        fn()
    per_round: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            reps, t0 = 0, time.process_time()
            while (t := time.process_time() - t0) < min_time:
                fn()
                reps += 1
            per_round[i].append(t / reps)
    return [float(reduce(ts)) for ts in per_round]


@dataclass(frozen=True)
class Timing:
    """CPU and wall seconds of one call and what it returned."""

    cpu: float
    wall: float
    value: object


def timed(fn: Callable[[], object]) -> Timing:
    """Time one call of ``fn`` (a whole run: seconds, not microseconds; no warm-up)."""
    t0, c0 = time.perf_counter(), time.process_time()
    value = fn()
    return Timing(time.process_time() - c0, time.perf_counter() - t0, value)


def solve_seconds(t: Timing) -> float:
    """The time the peer benchmarks report for a run: its wall seconds, or its process CPU seconds
    when ``ICADA_BENCH_CLOCK=cpu`` (on a machine shared with other jobs the wall time of a
    descheduled run says more about the load than about the code)."""
    return t.cpu if os.environ.get("ICADA_BENCH_CLOCK") == "cpu" else t.wall


def best_of(fn: Callable[[], object], repeats: int = 3) -> Timing:
    """Least CPU (and wall) seconds of ``repeats`` single calls, with the last call's value.

    For calls of a second or more whose result is needed too (a conversion, a run); no warm-up.
    """
    runs = [timed(fn) for _ in range(max(repeats, 1))]
    return Timing(min(r.cpu for r in runs), min(r.wall for r in runs), runs[-1].value)


#: Per-item units of :func:`case_rows`.
_UNITS = {"s": 1.0, "ms": 1e3, "us": 1e6, "ns": 1e9}


def case_rows(
    cases: Sequence[tuple[str, int, Callable[[], object]]], repeats: int = 5, unit: str = "ms"
) -> list[dict]:
    """Time ``(name, count, fn)`` cases (``fn`` does ``count`` items) with :func:`cpu_per_call`.

    Returns rows ``case, count, seconds`` (CPU s per call) and ``per_item_<unit>``; printed with
    :func:`print_table` by :func:`print_case_rows`.
    """
    rows = []
    for name, count, fn in cases:
        t = cpu_per_call(fn, repeats=repeats)
        rows.append({"case": name, "count": count, "seconds": t,
                     f"per_item_{unit}": _UNITS[unit] * t / count})
    return rows


def print_case_rows(rows: Sequence[dict], unit: str = "ms") -> None:
    """The table of :func:`case_rows`."""
    print_table(rows, [("case", "case", ""), ("count", "count", "d"),
                       ("seconds", "CPU s", ".4f"), (f"per_item_{unit}", f"{unit}/item", ".3f")])


def load_average() -> float:
    """The 1-minute load average (reported next to timings: the machine is shared)."""
    return os.getloadavg()[0]


# ------------------------------------------------------------------------------ tables, JSON
def _cell(x, spec: str) -> str:
    if x is None:
        return ""
    if not spec and isinstance(x, float | np.floating):
        spec = ".4g"  # a number without a format: four significant digits
    return format(x, spec)


def format_table(
    rows: Sequence[dict], columns: Sequence[tuple[str, str, str] | str]
) -> str:
    """Plain-text table; ``columns`` are ``(key, header, format spec)``, e.g. ``("t", "s", ".3f")``,
    or a bare key (header = key, floats to four digits).

    A missing or None value prints as an empty cell; strings are left-aligned, numbers right.
    """
    columns = [(c, c, "") if isinstance(c, str) else c for c in columns]
    cells = [[_cell(r.get(k), spec) for k, _, spec in columns] for r in rows]
    widths = [max([len(h)] + [len(c[j]) for c in cells]) for j, (_, h, _) in enumerate(columns)]
    left = [
        next((isinstance(r[k], str) for r in rows if r.get(k) is not None), True)
        for k, _, _ in columns
    ]

    def line(vals):
        return "  ".join(
            v.ljust(w) if lft else v.rjust(w) for v, w, lft in zip(vals, widths, left, strict=True)
        ).rstrip()

    out = [line([h for _, h, _ in columns]), "  ".join("-" * w for w in widths)]
    return "\n".join(out + [line(c) for c in cells])


def print_table(
    rows: Sequence[dict], columns: Sequence[tuple[str, str, str] | str], title: str = ""
) -> None:
    """Print :func:`format_table` (after ``title`` if given)."""
    if title:
        print(title)
    print(format_table(rows, columns), flush=True)


def _plain(x):
    """JSON-able form of numpy scalars and arrays."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"not JSON-serialisable: {type(x).__name__}")


def write_json(path: str | Path | None, payload: object, benchmark: str = "") -> None:
    """Write ``payload`` to ``path`` (nothing if None) with the load average and the benchmark name.

    A dict payload gets ``benchmark`` and ``load_average_1min`` keys added; anything else is
    wrapped as ``{"benchmark", "load_average_1min", "rows": payload}``.
    """
    if path is None:
        return
    meta = {"benchmark": benchmark, "load_average_1min": load_average()}
    doc = {**meta, **payload} if isinstance(payload, dict) else {**meta, "rows": payload}
    Path(path).write_text(json.dumps(doc, indent=1, default=_plain), encoding="utf-8")


# ---------------------------------------------------------------------------------- argparse
def parser(doc: str | None, repeats: int | None = 5) -> argparse.ArgumentParser:
    """The common command line: ``--json PATH``, ``--quick`` and (unless None) ``--repeats N``.

    ``--quick`` asks for a smoke-sized run (seconds, a few rows) that ``run_all.py --quick`` uses
    to check every script still works; the numbers it prints are not measurements.
    """
    ap = argparse.ArgumentParser(
        description=(doc or "").strip().splitlines()[0] if doc else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--json", type=Path, default=None, metavar="PATH",
                    help="also write the results to this JSON file")
    ap.add_argument("--quick", action="store_true",
                    help="smoke-sized run (checks the script, numbers are not measurements)")
    if repeats is not None:
        ap.add_argument("--repeats", type=int, default=repeats, metavar="N",
                        help=f"repeats per measurement (default {repeats})")
    return ap
