"""Versioned HDF5 results: streamed in blocks, readable after a crash, renamed atomically.

Layout (docs/results-format.md): ``/times (k,)``, ``/q (k, n)``, ``/v (k, n)``, ``/probes/<name>/t
(k,)`` and ``/value (k, ...)``, ``/settings`` (one JSON string attribute per key), ``/mesh``
(written by the mesh module through the ``mesh_writer`` hook) and root attributes ``format``,
``format_version``, versions, ``status`` and the work counters. Format 2 adds ``/outputs/<name>
(k, ...)`` (arrays the caller computes at each output, e.g. the prescribed part ``b(t)`` of the mesh
coordinates) and ``/bodies/<name>`` (drawn rigid bodies: radius, width, axis and their centre and
angle at each output), so pictures never need the scene that produced the run; ``/parts/<name>``
holds each flexible part after the first (``/mesh``): its mesh, the columns of ``/q`` that are its
reduced coordinates and its prescribed ``b(t)``.

While running, the file is ``<path>.tmp-<pid>`` opened in HDF5 SWMR mode: every block is flushed
with ordered metadata writes, so a killed process leaves a file any reader can open holding all
outputs up to the last flush (``status = "running"``). :meth:`ResultWriter.close` records
``"complete"`` or ``"failed: <message>"`` and moves the file to ``path`` with :func:`os.replace`.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from solver.errors import SolverError
from solver.h5safe import H5_ERRORS, json_attribute, open_checked

__all__ = [
    "FORMAT", "FORMAT_VERSION", "DrawnBody", "DrawnPart", "ResultWriter", "Results", "is_complete",
    "picture_outputs", "read_results",
]

FORMAT = "icada-results"
FORMAT_VERSION = 2
#: ``(t, q, v) -> array`` evaluated at every output.
OutputFunction = Callable[[float, np.ndarray, np.ndarray], np.ndarray]
#: Chunks hold at most this many bytes (HDF5's default chunk cache is 1 MiB).
_CHUNK_BYTES = 2**20


def _chunk_rows(width: int) -> int:
    return int(np.clip(_CHUNK_BYTES // (8 * max(width, 1)), 1, 256))


@dataclass(frozen=True)
class DrawnBody:
    """A rigid body pictures draw (a pulley, a wheel): static description and its motion.

    Attributes
    ----------
    name : str
    radius, width : float
        Drawn disc radius and width [m].
    axis : tuple of 3 float
        Unit axis of the disc.
    centre : callable ``(t, q, v) -> (3,)``
        Centre [m] at an output.
    angle : callable ``(t, q, v) -> float``
        Rotation angle [rad] about ``axis`` at an output.
    """

    name: str
    radius: float
    width: float
    axis: tuple[float, float, float]
    centre: OutputFunction
    angle: Callable[[float, np.ndarray, np.ndarray], float]

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name:
            raise SolverError(f"DrawnBody: name {self.name!r} must be non-empty without '/'")
        if not (np.isfinite(self.radius) and self.radius > 0 and np.isfinite(self.width)):
            raise SolverError(f"DrawnBody {self.name}: radius and width must be finite, radius > 0")


@dataclass(frozen=True)
class DrawnPart:
    """A flexible part after the first that pictures draw (``/parts/<name>``).

    Attributes
    ----------
    name : str
    mesh_writer : callable ``(h5py.Group) -> None``
        Fills ``/parts/<name>/mesh`` (the layout of ``/mesh``, docs/mesh-format.md).
    columns : (int, int)
        ``(start, stop)``: its reduced coordinates are ``/q[:, start:stop]``.
    b : callable ``(t, q, v) -> (n_coordinates,)`` or None
        Its prescribed mesh coordinates ``b(t)`` (None: constant, the mesh's own ``b``).
    n_coordinates : int
        Its mesh coordinates (the shape of ``b``).
    """

    name: str
    mesh_writer: Callable
    columns: tuple[int, int]
    b: OutputFunction | None = None
    n_coordinates: int = 0

    def __post_init__(self) -> None:
        if not self.name or "/" in self.name:
            raise SolverError(f"DrawnPart: name {self.name!r} must be non-empty without '/'")
        if not 0 <= self.columns[0] <= self.columns[1]:
            raise SolverError(f"DrawnPart {self.name}: columns {self.columns} are not a range")


def _series(outputs, bodies, parts=()) -> list[tuple[str, OutputFunction, tuple[int, ...]]]:
    """(dataset path, function, value shape) of every per-output array besides q, v, probes."""
    out = []
    for name, (fn, shape) in (outputs or {}).items():
        if not name or "/" in name:
            raise SolverError(f"ResultWriter: output name {name!r} must be non-empty without '/'")
        out.append((f"outputs/{name}", fn, tuple(int(n) for n in shape)))
    for b in bodies or ():
        out.append((f"bodies/{b.name}/centre", b.centre, (3,)))
        out.append((f"bodies/{b.name}/angle", b.angle, ()))
    for p in parts:
        if p.b is not None:
            out.append((f"parts/{p.name}/b", p.b, (int(p.n_coordinates),)))
    return out


def picture_outputs(system, part_names: Sequence[str] = ()) -> dict:
    """:class:`ResultWriter` keywords that store what pictures need (docs/results-format.md).

    ``outputs={"b": ...}``: the prescribed part ``b(t)`` of the mesh coordinates at each output,
    when the model has prescribed motions; ``bodies``: every wheel of a contact (pulley,
    sprocket, idler) with its centre and angle at each output; ``parts``: every flexible part
    after the first, named ``part_names[k]`` (default ``part1``, ``part2``, ...).

    Parameters
    ----------
    system : AncfModel or MultibodySystem
        ``ResultWriter(path, mesh_writer=..., **picture_outputs(system))``.
    part_names : sequence of str, optional
        Names of the parts after the first.
    """
    model = getattr(system, "model", system)  # a MultibodySystem wraps its AncfModel
    kw: dict = {"bodies": [], "parts": []}
    if getattr(model, "prescribed", ()):
        n = int(model.mesh.n_coordinates)
        kw["outputs"] = {"b": (lambda t, q, v: model.prescribed_state(t)[0], (n,))}
    models = getattr(system, "models", (model,))
    slices = getattr(system, "mesh_slices", ())
    names = list(part_names) or [f"part{k}" for k in range(1, len(models))]
    for name, m, sl in zip(names, models[1:], slices[1:], strict=True):
        def b(t, q, v, m=m):
            return m.prescribed_state(t)[0]

        kw["parts"].append(DrawnPart(name, m.mesh.write_group, (sl.start, sl.stop),
                                     b if getattr(m, "prescribed", ()) else None,
                                     int(m.mesh.n_coordinates)))
    for contact in getattr(system, "contacts", ()):
        for wheel in getattr(contact, "wheels", ()):  # pulleys, sprockets, idlers: discs
            if any(d.name == wheel.body for d in kw["bodies"]):  # a wheel of two contacts
                continue
            width = wheel.width if math.isfinite(wheel.width) else 0.0
            if getattr(system.body(wheel.body), "n_coordinates", 3) == 12:
                axis, centre, angle = _spatial_wheel(system, wheel)
            else:
                axis, centre, angle = tuple(wheel.axis), *_planar_wheel(system, wheel)
            kw["bodies"].append(DrawnBody(wheel.body, wheel.radius, width, axis, centre, angle))
    return kw


def _planar_wheel(system, wheel):
    """Centre ``(x, y, z)`` and angle θ of a planar body's wheel at an output."""
    def centre(t, q, v):
        x = system.body_coordinates(wheel.body, t, q, v)[0]
        return np.array([x[0], x[1], wheel.z])

    def angle(t, q, v):
        return float(system.body_coordinates(wheel.body, t, q, v)[0][2])

    return centre, angle


def _spatial_wheel(system, wheel):
    """A spatial body's wheel (natural coordinates ``[r, u, v, w]``, frame ``A = [u v w]``):
    its world axis at the start (``A₀ a_b``; pictures draw a disc about a fixed axis: the
    vehicle's roll and yaw tilt it by mrad), the world centre ``r + A s_c`` and the angle of
    a body-fixed in-plane direction about that axis from its start [rad]."""
    a_b = np.asarray(wheel.axis, dtype=float)
    a_b = a_b / np.linalg.norm(a_b)
    s_c = np.asarray(wheel.centre, dtype=float) + wheel.z * np.array([0.0, 0.0, 1.0])
    # a body-frame direction ⊥ a_b: the coordinate axis least along it, made orthogonal
    e_b = np.eye(3)[int(np.argmin(np.abs(a_b)))]
    e_b = e_b - (e_b @ a_b) * a_b
    e_b /= np.linalg.norm(e_b)
    A0 = np.asarray(system.body(wheel.body).rotation, dtype=float)
    axis0, e0 = A0 @ a_b, A0 @ e_b
    f0 = np.cross(axis0, e0)

    def frame(t, q, v):
        x = system.body_coordinates(wheel.body, t, q, v)[0]
        return x[:3], x[3:12].reshape(3, 3).T

    def centre(t, q, v):
        r, A = frame(t, q, v)
        return r + A @ s_c

    def angle(t, q, v):
        e = frame(t, q, v)[1] @ e_b
        return float(np.arctan2(e @ f0, e @ e0))

    return tuple(float(c) for c in axis0), centre, angle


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
    outputs : mapping name -> ``(callable (t, q, v) -> array, shape)``, optional
        Arrays computed at every output and stored as ``/outputs/<name> (k, *shape)``; e.g.
        ``{"b": (lambda t, q, v: model.prescribed_state(t)[0], (n_coordinates,))}``.
    bodies : sequence of DrawnBody, optional
        Stored under ``/bodies/<name>``: attributes ``radius``, ``width``, ``axis`` and the
        datasets ``centre (k, 3)`` and ``angle (k,)``.
    probe_info : mapping name -> dict, optional
        ``{"unit": str, "components": [str, ...]}`` of a probe, stored as the attributes ``unit``
        and ``components`` (JSON) of ``/probes/<name>`` (axis labels and legends of plots).
    parts : sequence of DrawnPart, optional
        The flexible parts after the first, under ``/parts/<name>``: attributes ``index``,
        ``columns`` (start, stop), the group ``mesh`` and, if prescribed, the dataset ``b (k, n)``.
    """

    def __init__(
        self,
        path,
        mesh_writer: Callable[[h5py.Group], None] | None = None,
        block: int = 256,
        flush_interval: float = 1.0,
        outputs: Mapping[str, tuple[OutputFunction, tuple[int, ...]]] | None = None,
        bodies: Sequence[DrawnBody] = (),
        probe_info: Mapping[str, dict] | None = None,
        parts: Sequence[DrawnPart] = (),
    ) -> None:
        self.path = Path(path)
        self.probe_info = dict(probe_info or {})
        self.bodies, self.parts = tuple(bodies), tuple(parts)
        self._series = _series(outputs, self.bodies, self.parts)
        self.partial_path = self.path.with_name(f"{self.path.name}.tmp-{os.getpid()}")
        self.mesh_writer = mesh_writer
        self.written = self.path
        self.block = int(block)
        self.flush_interval = float(flush_interval)
        self._file: h5py.File | None = None
        self._buffer: list[tuple[float, np.ndarray, np.ndarray, dict, list]] = []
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
            info = self.probe_info.get(name, {})
            if "unit" in info:
                g.attrs["unit"] = str(info["unit"])
            if "components" in info:
                g.attrs["components"] = json.dumps([str(c) for c in info["components"]])
            self._probe_names.append(name)
        self._create_series(f)
        s = f.create_group("settings")
        for key, value in (settings or {}).items():
            s.attrs[key] = json.dumps(value, default=str)
        if self.mesh_writer is not None:
            self.mesh_writer(f.create_group("mesh"))
        f.swmr_mode = True  # from here on the file is readable at every flush
        self._file = f
        self._last_flush = time.monotonic()

    def _create_series(self, f) -> None:
        f.create_group("outputs")
        bodies = f.create_group("bodies")
        for i, b in enumerate(self.bodies):
            g = bodies.create_group(b.name)
            g.attrs.update({"kind": "disc", "index": i, "radius": float(b.radius),
                            "width": float(b.width),
                            "axis": np.asarray(b.axis, dtype=float)})
        parts = f.create_group("parts")
        for i, p in enumerate(self.parts):
            g = parts.create_group(p.name)
            g.attrs.update({"index": i, "columns": np.asarray(p.columns, dtype=np.int64)})
            p.mesh_writer(g.create_group("mesh"))
        for name, _, shape in self._series:
            f.create_dataset(name, (0, *shape), "f8", maxshape=(None, *shape),
                             chunks=(_chunk_rows(int(np.prod(shape))), *shape))

    def append(self, t: float, q: np.ndarray, v: np.ndarray, probes: dict | None = None) -> None:
        """Buffer one output; refuses non-finite values so none ever reach the file."""
        values = {k: np.asarray(x, dtype=float) for k, x in (probes or {}).items()}
        extra = [np.asarray(fn(t, q, v), dtype=float) for _, fn, _ in self._series]
        for (name, _, shape), x in zip(self._series, extra, strict=True):
            if x.shape != shape:
                raise SolverError(f"results {self.path}: {name} has shape {x.shape} at t = "
                                  f"{t:.9g}, declared {shape}")
        named = [(name, x) for (name, _, _), x in zip(self._series, extra, strict=True)]
        for name, x in (("q", q), ("v", v), *values.items(), *named):
            if not np.all(np.isfinite(x)):
                raise SolverError(
                    f"results {self.path}: non-finite {name} at t = {t:.9g} not written"
                )
        self._buffer.append(
            (float(t), np.array(q, dtype=float), np.array(v, dtype=float), values, extra)
        )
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
        for i, (name, _, _) in enumerate(self._series):
            columns[name] = np.stack([b[4][i] for b in self._buffer])
        # Data first, then the new extents: a reader never sees rows that are not yet written.
        for name, data in columns.items():
            ds = f[name]
            ds.resize(k0 + k, axis=0)
            ds[k0:] = data
        f.flush()
        self._buffer.clear()
        self._last_flush = time.monotonic()

    def close(self, status: str = "complete", attrs: dict | None = None) -> Path:
        """Write what is left, record ``status`` (and ``attrs``), move to the final name.

        A run that did not complete never replaces a complete result already at ``path``: it
        goes to :attr:`kept_path` beside it (``R.partial.h5``). Returns the path written
        (also :attr:`written`).
        """
        if self.closed:
            return self.written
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
        target = self.path
        if status != "complete" and is_complete(self.path):
            target = self.kept_path
        os.replace(self.partial_path, target)
        self.written = target
        return target

    @property
    def kept_path(self) -> Path:
        """Where an incomplete run goes when ``path`` holds a complete result: ``R.partial.h5``."""
        return self.path.with_name(f"{self.path.stem}.partial{self.path.suffix}")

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
    outputs : dict name -> ndarray (k, ...)
        ``/outputs`` (format 2), e.g. ``b`` the prescribed mesh coordinates at each output.
    bodies : dict name -> dict
        ``/bodies`` (format 2): ``radius``, ``width`` [m], ``axis (3,)``, ``centre (k, 3)`` [m],
        ``angle (k,)`` [rad].
    probe_info : dict name -> dict
        ``unit`` (str) and ``components`` (list of str) of the probes that have them.
    parts : dict name -> dict
        ``/parts``: ``columns`` ``(start, stop)`` of ``q`` and ``b (k, n)`` or None of each
        flexible part after the first (its mesh is the group ``/parts/<name>/mesh``).
    """

    path: Path
    times: np.ndarray
    q: np.ndarray
    v: np.ndarray
    probes: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)
    bodies: dict = field(default_factory=dict)
    probe_info: dict = field(default_factory=dict)
    parts: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        k = self.times.shape[0]
        if self.q.shape[0] != k or self.v.shape != self.q.shape:
            raise SolverError(f"results {self.path}: /times, /q, /v lengths differ")

    @property
    def status(self) -> str:
        """``"running"`` (crashed or still being written), ``"complete"`` or ``"failed: ..."``."""
        return str(self.attrs.get("status", ""))

    @property
    def version(self) -> int:
        """The file's ``format_version``."""
        return int(self.attrs.get("format_version", 1))


def is_complete(path) -> bool:
    """True if ``path`` is an icada results file with ``status = "complete"`` (never raises)."""
    try:
        with open_checked(path) as f:
            return f.attrs.get("format") == FORMAT and f.attrs.get("status") == "complete"
    except SolverError:
        return False


def _dataset(f, name: str, ndim: int, where: str, width: int | None = None):
    """The float dataset ``name`` checked for its rank (and second extent)."""
    import h5py

    ds = f.get(name)
    if not isinstance(ds, h5py.Dataset):
        raise SolverError(f"{where}: /{name} is missing or not a dataset")
    if ds.ndim != ndim or ds.dtype.kind not in "fiu":
        raise SolverError(f"{where}: /{name} must be a {ndim}-D numeric array, got shape "
                          f"{ds.shape} of {ds.dtype}")
    if width is not None and ds.shape[1] != width:
        raise SolverError(f"{where}: /{name} has {ds.shape[1]} columns, n_coordinates = {width}")
    return ds


def _group(f, name: str, where: str, required: bool = True):
    import h5py

    g = f.get(name)
    if g is None and not required:
        return {}
    if not isinstance(g, h5py.Group):
        raise SolverError(f"{where}: /{name} is missing or not a group")
    return g


def _root_attrs(f, where: str) -> dict:
    version = f.attrs.get("format_version")
    if not isinstance(version, (int, np.integer)) or not 1 <= int(version) <= FORMAT_VERSION:
        raise SolverError(f"{where}: format_version {version!r} is not supported "
                          f"(1 .. {FORMAT_VERSION})")
    return {key: (value.item() if isinstance(value, np.generic) else value)
            for key, value in f.attrs.items()}


def _bodies(f, k: int, where: str) -> dict:
    out = {}
    groups = _group(f, "bodies", where, required=False)
    # in the writer's order (HDF5 lists groups by name)
    order = sorted(groups, key=lambda x: (int(groups[x].attrs.get("index", 0)), x))
    for name in order:
        g = groups[name]
        a = g.attrs
        axis = np.asarray(a.get("axis", ()), dtype=float)
        radius, width = a.get("radius"), a.get("width")
        if axis.shape != (3,) or not isinstance(radius, (float, np.floating)):
            raise SolverError(f"{where}: /bodies/{name} lacks radius or a 3-vector axis")
        out[name] = {"radius": float(radius), "width": float(width or 0.0), "axis": axis,
                     "centre": _dataset(g, "centre", 2, where)[:k],
                     "angle": _dataset(g, "angle", 1, where)[:k]}
    return out


def _parts(f, where: str) -> dict:
    """``/parts``: name -> ``{"columns": (start, stop), "b": dataset or None}`` in writer
    order."""
    groups = _group(f, "parts", where, required=False)
    out = {}
    for name in sorted(groups, key=lambda x: (int(groups[x].attrs.get("index", 0)), x)):
        g = groups[name]
        cols = np.asarray(g.attrs.get("columns", ()))
        if cols.shape != (2,) or cols.dtype.kind not in "iu" or not 0 <= cols[0] <= cols[1]:
            raise SolverError(f"{where}: /parts/{name} lacks its columns (start, stop)")
        b = _dataset(g, "b", 2, where) if "b" in g else None
        out[name] = {"columns": (int(cols[0]), int(cols[1])), "b": b}
    return out


def _probe_info(probes, where: str) -> dict:
    out = {}
    for name, g in probes.items():
        info = {}
        if "unit" in g.attrs:
            info["unit"] = str(g.attrs["unit"])
        if "components" in g.attrs:
            comps = json_attribute(g.attrs["components"], f"{where}: /probes/{name} components")
            if not isinstance(comps, list):
                raise SolverError(f"{where}: /probes/{name} components must be a JSON list")
            info["components"] = [str(c) for c in comps]
        out[name] = info
    return out


def _read(path: Path, f) -> Results:
    where = f"results {path}"
    if f.attrs.get("format") != FORMAT:
        raise SolverError(f"{where}: not an {FORMAT} file")
    attrs = _root_attrs(f, where)
    n = attrs.get("n_coordinates")
    n = int(n) if isinstance(n, int) else None
    series = {"times": _dataset(f, "times", 1, where), "q": _dataset(f, "q", 2, where, n),
              "v": _dataset(f, "v", 2, where, n)}
    probes = _group(f, "probes", where)
    for name, g in probes.items():
        series[f"probes/{name}/t"] = _dataset(g, "t", 1, where)
        series[f"probes/{name}/value"] = g.get("value")
    outputs = _group(f, "outputs", where, required=False)
    series.update({f"outputs/{x}": ds for x, ds in outputs.items()})
    parts = _parts(f, where)
    series.update({f"parts/{x}/b": p["b"] for x, p in parts.items() if p["b"] is not None})
    for name, ds in series.items():
        if not hasattr(ds, "shape") or len(ds.shape) < 1 or ds.dtype.kind not in "fiu":
            raise SolverError(f"{where}: /{name} is not an array of output values")
    # A killed writer may leave datasets of different lengths: keep the common prefix.
    k = min(ds.shape[0] for ds in series.values())
    settings = {key: json_attribute(value, f"{where}: /settings attribute {key!r}")
                for key, value in _group(f, "settings", where).attrs.items()}
    return Results(
        path, series["times"][:k].astype(float), series["q"][:k], series["v"][:k],
        {name: (g["t"][:k], g["value"][:k]) for name, g in probes.items()}, settings, attrs,
        {x: ds[:k] for x, ds in outputs.items()}, _bodies(f, k, where),
        _probe_info(probes, where),
        {x: {"columns": p["columns"], "b": None if p["b"] is None else p["b"][:k]}
         for x, p in parts.items()},
    )


def read_results(path) -> Results:
    """Read a results file (final or partial ``.tmp-<pid>``) into :class:`Results`.

    The file is untrusted input (:func:`solver.h5safe.open_checked`): links to other files,
    virtual datasets, soft links, oversized datasets, truncation and damaged metadata are
    refused with one-line :class:`SolverError` messages.
    """
    path = Path(path)
    with open_checked(path) as f:
        try:
            return _read(path, f)
        except H5_ERRORS as exc:  # damaged metadata found while reading the arrays
            line = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise SolverError(f"results {path}: damaged file ({line})") from None
