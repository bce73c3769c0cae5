"""Versioned HDF5 results: streamed in blocks, readable after a crash, renamed atomically.

Layout (docs/results-format.md): ``/times (k,)``, ``/q (k, n)``, ``/v (k, n)``, ``/probes/<name>/t
(k,)`` and ``/value (k, ...)``, ``/settings`` (one JSON string attribute per key), ``/mesh``
(written by the mesh module through the ``mesh_writer`` hook) and root attributes ``format``,
``format_version``, versions, ``status`` and the work counters.

While running, the file is ``<path>.tmp-<pid>`` opened in HDF5 SWMR mode: every block is flushed
with ordered metadata writes, so a killed process leaves a file any reader can open holding all
outputs up to the last flush (``status = "running"``). :meth:`ResultWriter.close` records
``"complete"`` or ``"failed: <message>"`` and moves the file to ``path`` with :func:`os.replace`.
"""

from __future__ import annotations

import datetime
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from solver.errors import SolverError

__all__ = ["FORMAT", "FORMAT_VERSION", "ResultWriter", "Results", "read_results"]

FORMAT = "icada-results"
FORMAT_VERSION = 1
#: Chunks hold at most this many bytes (HDF5's default chunk cache is 1 MiB).
_CHUNK_BYTES = 2**20


def _chunk_rows(width: int) -> int:
    return int(np.clip(_CHUNK_BYTES // (8 * max(width, 1)), 1, 256))


class ResultWriter:
    """Streams outputs into an HDF5 results file.

    Parameters
    ----------
    path : str or Path
        Final file name.
    mesh_writer : callable ``(h5py.Group) -> None``, optional
        Fills the ``/mesh`` group (called once, before streaming starts).
    block : int
        Outputs buffered in memory before a write + flush.
    flush_interval : float
        Also write + flush when this many seconds [wall] have passed since the last flush, so a
        crash loses at most that much of a slow run.
    """

    def __init__(
        self,
        path,
        mesh_writer: Callable[[h5py.Group], None] | None = None,
        block: int = 256,
        flush_interval: float = 1.0,
    ) -> None:
        self.path = Path(path)
        self.partial_path = self.path.with_name(f"{self.path.name}.tmp-{os.getpid()}")
        self.mesh_writer = mesh_writer
        self.block = int(block)
        self.flush_interval = float(flush_interval)
        self._file: h5py.File | None = None
        self._buffer: list[tuple[float, np.ndarray, np.ndarray, dict]] = []
        self._probe_names: list[str] = []
        self.closed = False

    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close`."""
        return self._file is not None and not self.closed

    def open(
        self,
        n: int,
        probe_shapes: dict[str, tuple[int, ...]] | None = None,
        settings: dict | None = None,
    ) -> None:
        """Create the partial file with empty, resizable datasets and start SWMR streaming."""
        from solver import __version__

        try:
            f = h5py.File(self.partial_path, "w", libver="latest")
        except OSError as exc:
            raise SolverError(f"results {self.path}: cannot create the file ({exc})") from None
        f.attrs.update(
            {
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "solver_version": __version__,
                "h5py_version": h5py.version.version,
                "hdf5_version": h5py.version.hdf5_version,
                "numpy_version": np.__version__,
                "status": "running",
                "n_coordinates": n,
                "created": datetime.datetime.now(datetime.timezone.utc).isoformat(
                    timespec="seconds"
                ),
            }
        )
        rows = _chunk_rows(n)
        f.create_dataset("times", (0,), "f8", maxshape=(None,), chunks=(256,))
        for name in ("q", "v"):
            f.create_dataset(name, (0, n), "f8", maxshape=(None, n), chunks=(rows, n))
        probes = f.create_group("probes")
        for name, shape in (probe_shapes or {}).items():
            g = probes.create_group(name)
            g.create_dataset("t", (0,), "f8", maxshape=(None,), chunks=(256,))
            width = int(np.prod(shape))
            g.create_dataset(
                "value",
                (0, *shape),
                "f8",
                maxshape=(None, *shape),
                chunks=(_chunk_rows(width), *shape),
            )
            self._probe_names.append(name)
        s = f.create_group("settings")
        for key, value in (settings or {}).items():
            s.attrs[key] = json.dumps(value, default=str)
        if self.mesh_writer is not None:
            self.mesh_writer(f.create_group("mesh"))
        f.swmr_mode = True  # from here on the file is readable at every flush
        self._file = f
        self._last_flush = time.monotonic()

    def append(self, t: float, q: np.ndarray, v: np.ndarray, probes: dict | None = None) -> None:
        """Buffer one output; refuses non-finite values so none ever reach the file."""
        values = {k: np.asarray(x, dtype=float) for k, x in (probes or {}).items()}
        for name, x in (("q", q), ("v", v), *values.items()):
            if not np.all(np.isfinite(x)):
                raise SolverError(
                    f"results {self.path}: non-finite {name} at t = {t:.9g} not written"
                )
        self._buffer.append((float(t), np.array(q, dtype=float), np.array(v, dtype=float), values))
        if len(self._buffer) >= self.block or (
            time.monotonic() - self._last_flush >= self.flush_interval
        ):
            self.flush()

    def flush(self) -> None:
        """Write the buffered outputs as one block and flush them to disk."""
        f = self._file
        if f is None or not self._buffer:
            return
        k0, k = f["times"].shape[0], len(self._buffer)
        columns = {
            "times": np.array([b[0] for b in self._buffer]),
            "q": np.stack([b[1] for b in self._buffer]),
            "v": np.stack([b[2] for b in self._buffer]),
        }
        for name in self._probe_names:
            columns[f"probes/{name}/t"] = columns["times"]
            columns[f"probes/{name}/value"] = np.stack([b[3][name] for b in self._buffer])
        # Data first, then the new extents: a reader never sees rows that are not yet written.
        for name, data in columns.items():
            ds = f[name]
            ds.resize(k0 + k, axis=0)
            ds[k0:] = data
        f.flush()
        self._buffer.clear()
        self._last_flush = time.monotonic()

    def close(self, status: str = "complete", attrs: dict | None = None) -> Path:
        """Write what is left, record ``status`` (and ``attrs``), move to the final name."""
        if self.closed:
            return self.path
        self.closed = True
        if self._file is None:
            raise SolverError(f"results {self.path}: closed before it was opened")
        try:
            self.flush()
        finally:
            self._file.close()
        # Attributes cannot change under SWMR: reopen normally for the final status.
        with h5py.File(self.partial_path, "r+", libver="latest") as f:
            f.attrs["status"] = status
            for key, value in (attrs or {}).items():
                f.attrs[key] = value
        os.replace(self.partial_path, self.path)
        return self.path

    def __enter__(self) -> ResultWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.is_open:
            self.close("complete" if exc is None else f"failed: {type(exc).__name__}: {exc}")


@dataclass(frozen=True)
class Results:
    """Contents of a results file (arrays in memory).

    Attributes
    ----------
    times : ndarray (k,)
    q, v : ndarray (k, n)
        Reduced coordinates and velocities at the output times.
    probes : dict name -> (t (k,), value (k, ...))
    settings : dict
        Decoded from the JSON attributes of ``/settings``.
    attrs : dict
        Root attributes (format, versions, status, counters).
    """

    path: Path
    times: np.ndarray
    q: np.ndarray
    v: np.ndarray
    probes: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        k = self.times.shape[0]
        if self.q.shape[0] != k or self.v.shape != self.q.shape:
            raise SolverError(f"results {self.path}: /times, /q, /v lengths differ")

    @property
    def status(self) -> str:
        """``"running"`` (crashed or still being written), ``"complete"`` or ``"failed: ..."``."""
        return str(self.attrs.get("status", ""))


def _open(path: Path) -> h5py.File:
    try:
        return h5py.File(path, "r")
    except OSError:
        # A file whose writer died still carries the SWMR-writer flag; SWMR readers may open it.
        try:
            return h5py.File(path, "r", libver="latest", swmr=True)
        except OSError as exc:
            raise SolverError(f"results {path}: cannot open ({exc})") from None


def read_results(path) -> Results:
    """Read a results file (final or partial ``.tmp-<pid>``) into :class:`Results`."""
    path = Path(path)
    if not path.exists():
        raise SolverError(f"results {path}: no such file")
    with _open(path) as f:
        if f.attrs.get("format") != FORMAT:
            raise SolverError(f"results {path}: not an {FORMAT} file")
        version = int(f.attrs["format_version"])
        if version > FORMAT_VERSION:
            raise SolverError(
                f"results {path}: format_version {version} is newer than {FORMAT_VERSION}"
            )
        # A killed writer may leave datasets of different lengths: keep the common prefix.
        lengths = [f[name].shape[0] for name in ("times", "q", "v")]
        lengths += [g[x].shape[0] for g in f["probes"].values() for x in ("t", "value")]
        k = min(lengths)
        probes = {name: (g["t"][:k], g["value"][:k]) for name, g in f["probes"].items()}
        settings = {key: json.loads(value) for key, value in f["settings"].attrs.items()}
        attrs = {
            key: (value.item() if isinstance(value, np.generic) else value)
            for key, value in f.attrs.items()
        }
        return Results(path, f["times"][:k], f["q"][:k], f["v"][:k], probes, settings, attrs)
