"""Read what the pictures need from a mesh file or a results file.

A mesh file (``icada convert``, docs/mesh-format.md) gives one configuration, the reference. A
results file (``icada simulate``, docs/results-format.md) gives the mesh from its ``/mesh`` group
(the mesh-format layout inside a group) and the reduced coordinates ``q(t)``, expanded here to the
mesh coordinates ``e(t) = B q(t) + b(t)`` with the mesh's joint elimination; the prescribed part
``b(t)`` and the drawn bodies (pulleys) at each output come from the file's ``/outputs`` and
``/bodies`` groups; every flexible part after the first comes from ``/parts/<name>`` (its mesh,
its columns of ``q``, its ``b(t)``). A run of a scene of rigid bodies only has no ``/mesh`` (its
settings record ``n_elements = 0``): its :class:`Run` has ``mesh = None`` and no mesh
coordinates; its probes plot, and pictures, animations and exports are refused in one line
(:meth:`Run.require_mesh`). Both files are untrusted input (:mod:`solver.h5safe`);
nothing here rebuilds a scene from ``/settings`` or opens a file the results name.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from icada.errors import IcadaError

__all__ = ["Run", "RunPart", "load_run", "mesh_from_group", "write_mesh_group"]

_MESH_FORMAT = "icada-ancf-mesh"
_RESULTS_FORMAT = "icada-results"


@dataclass(frozen=True, eq=False)
class RunPart:
    """A flexible part after the first: ``name``, ``mesh`` and its configurations ``e (k,
    n_coordinates)`` at the run's output times."""

    name: str
    mesh: object
    e: np.ndarray


@dataclass(frozen=True, eq=False)
class Run:
    """Configurations of one mesh at output times.

    Attributes
    ----------
    path : Path
    mesh : solver.mesh.Mesh or None
        None for a run of rigid bodies only (no ``/mesh``).
    times : ndarray, shape (k,)
        Output times in s (load factors for static runs); ``[0.0]`` for a mesh file.
    e : ndarray, shape (k, n_coordinates)
        Mesh nodal coordinates (SI) at each output time.
    probes : dict
        name -> ``(t (k,), value (k, ...))``.
    kind : str
        ``"mesh"`` or ``"results"``.
    status : str
        The results' status (``"complete"``, ``"running"``, ``"failed: ..."``), ``""`` for meshes.
    notes : tuple of str
        What the reader had to assume (e.g. prescribed motions held at their reference values).
    settings : dict
        The run's ``/settings`` (integrator method and options, the scene).
    bodies : dict
        name -> ``{"radius", "width", "axis" (3,), "centre" (k, 3), "angle" (k,)}`` of the
        drawn rigid bodies (``/bodies`` of a results file).
    probe_info : dict
        name -> ``{"unit": str, "components": [str, ...]}`` where the writer recorded them.
    parts : tuple of RunPart
        The flexible parts after the first (``mesh``, ``e``), drawn beside it.
    """

    path: Path
    mesh: object
    times: np.ndarray
    e: np.ndarray
    probes: dict = field(default_factory=dict)
    kind: str = "results"
    status: str = ""
    notes: tuple[str, ...] = ()
    settings: dict = field(default_factory=dict)
    bodies: dict = field(default_factory=dict)
    probe_info: dict = field(default_factory=dict)
    parts: tuple = ()

    def __post_init__(self) -> None:
        t, e = np.asarray(self.times, dtype=float), np.asarray(self.e, dtype=float)
        if self.mesh is None and (t.ndim != 1 or t.size == 0 or e.shape != (t.size, 0)):
            raise IcadaError(f"{self.path}: a run without a mesh has output times and no mesh "
                             f"coordinates, got {t.shape} times and {e.shape} coordinates")
        groups = ((self.mesh, e),) if self.mesh is not None else ()
        for mesh, ek in (*groups, *((p.mesh, p.e) for p in self.parts)):
            if t.ndim != 1 or t.size == 0 or ek.shape != (t.size, mesh.n_coordinates):
                raise IcadaError(f"{self.path}: {t.size} output times but configurations of "
                                 f"shape {ek.shape} for {mesh.n_coordinates} mesh coordinates")
        if self.kind not in ("mesh", "results"):
            raise IcadaError(f"{self.path}: unknown run kind {self.kind!r}")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "e", e)

    @property
    def static(self) -> bool:
        """True for load stepping (the times are load factors)."""
        method = self.settings.get("method") or (self.settings.get("integrator") or {}).get(
            "method", "")  # solver.simulate records it at the top, icada simulate nests it
        return "static" in str(method).lower()

    def pulleys(self, time: float | None = None) -> list:
        """The drawn bodies (``/bodies``) at the output nearest to ``time`` as
        :class:`icada.viz.render.Pulley` objects; empty for runs without any."""
        from icada.viz.render import Pulley

        k = self.index(time)
        return [Pulley(tuple(float(c) for c in b["centre"][k]), b["radius"],
                       tuple(float(a) for a in b["axis"]), b["width"])
                for b in self.bodies.values()]

    def require_mesh(self, what: str) -> None:
        """Refuse ``what`` (e.g. ``"pictures"``) in one line for a run of rigid bodies only.

        Raises
        ------
        IcadaError
            The run has no mesh.
        """
        if self.mesh is None:
            raise IcadaError(f"{self.path}: a run of rigid bodies only (no /mesh group): {what} "
                             "need a mesh; plot its probes with --probe")

    @property
    def label(self) -> str:
        """The file name without its suffix (legend entries)."""
        return self.path.stem

    def index(self, time: float | None) -> int:
        """Index of the output nearest to ``time`` (None: the last output)."""
        if time is None:
            return self.times.size - 1
        if not np.isfinite(time):
            raise IcadaError(f"{self.path}: time {time} is not a finite number")
        span = (self.times[0], self.times[-1])
        step = np.min(np.diff(self.times)) if self.times.size > 1 else 0.0
        if time < span[0] - step or time > span[1] + step:
            raise IcadaError(f"{self.path}: time {time:g} is outside the output times "
                             f"{span[0]:g} .. {span[1]:g} s")
        return int(np.argmin(np.abs(self.times - time)))

    def configuration(self, time: float | None = None) -> tuple[float, np.ndarray]:
        """``(t, e (n_coordinates,))`` at the output nearest to ``time`` (None: last)."""
        k = self.index(time)
        return float(self.times[k]), self.e[k]

    def probe(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """``(t (k,), value (k, ...))`` of probe ``name``; one-line error listing the probes."""
        if name not in self.probes:
            have = ", ".join(sorted(self.probes)) or "none"
            raise IcadaError(f"{self.path}: no probe {name!r} (probes: {have})")
        return self.probes[name]


# ------------------------------------------------------------------------------------ mesh group
def _element(attrs: dict, where: str):
    from solver.errors import SolverError
    from solver.mesh import element_from_attrs

    try:
        return element_from_attrs(attrs, where)
    except SolverError as exc:
        raise IcadaError(str(exc)) from None
    except (KeyError, ValueError, TypeError) as exc:
        raise IcadaError(f"{where}: cannot rebuild the element type ({exc})") from None


def mesh_from_group(group, where: str):
    """A :class:`solver.mesh.Mesh` from an HDF5 group in the docs/mesh-format.md layout.

    Parameters
    ----------
    group : h5py.Group
        The file root of a mesh file or the ``/mesh`` group of a results file.
    where : str
        File (and group) for error messages.
    """
    from solver.constraints import Joint
    from solver.errors import SolverError
    from solver.h5safe import json_attribute
    from solver.mesh import Mesh

    missing = [k for k in ("element", "nodes", "connectivity", "sizes") if k not in group]
    if missing:
        raise IcadaError(f"{where}: no mesh stored (missing {', '.join(missing)})")
    version = int(group.attrs.get("format_version", 1))
    if version != 1:
        raise IcadaError(f"{where}: mesh format_version {version} is not supported (expected 1)")
    try:
        el = _element(dict(group["element"].attrs), where)
        joints = tuple(Joint.from_dict(d) for d in json_attribute(
            group.attrs.get("joints", "[]"), f"{where}: attribute 'joints'"))
        return Mesh(el, group["nodes"][()], group["connectivity"][()], group["sizes"][()], joints)
    except (SolverError, KeyError, ValueError, TypeError, AttributeError, OSError,
            RuntimeError) as exc:
        raise IcadaError(f"{where}: cannot rebuild the mesh ({exc})") from None


def write_mesh_group(mesh, group) -> None:
    """Write ``mesh`` into an HDF5 group in the docs/mesh-format.md layout, e.g. as the
    ``mesh_writer`` of :class:`solver.results.ResultWriter`; :func:`mesh_from_group` reads it back.
    The writer is :func:`solver.mesh.write_group` (also used by ``Mesh.save``)."""
    from solver.mesh import write_group

    write_group(mesh, group)


# --------------------------------------------------------------------------------------- readers
def _expand(mesh, q: np.ndarray, where: str, start: int = 0) -> np.ndarray:
    """``e = B q + b`` of the mesh whose reduced coordinates start at column ``start``."""
    c = mesh.constraints
    # Multibody runs append the other parts', body and joint coordinates (solver.multibody).
    q = q[:, start : start + c.B.shape[1]]
    if q.shape[1] != c.B.shape[1]:
        raise IcadaError(f"{where}: /q has {q.shape[1]} coordinates from column {start} but the "
                         f"mesh has {c.B.shape[1]} independent ones")
    return np.asarray((c.B @ q.T).T) + c.b[None, :]


def _configurations(mesh, q, b_t, where: str, b_where: str, start: int = 0) -> np.ndarray:
    """The mesh coordinates at every output, with the prescribed ``b(t)`` (the dataset
    ``b_where``) when stored."""
    e = _expand(mesh, q, where, start)
    if b_t is not None:
        if b_t.shape != e.shape:
            raise IcadaError(f"{b_where} has shape {b_t.shape}, the mesh needs {e.shape}")
        e = e - mesh.constraints.b[None, :] + b_t
    return e


def _parts(path: Path, f, res) -> tuple:
    """The :class:`RunPart` of every ``/parts/<name>``."""
    out = []
    for name, p in res.parts.items():
        where = f"{path}:/parts/{name}"
        mesh = mesh_from_group(f["parts"][name]["mesh"], f"{where}/mesh")
        start, stop = p["columns"]
        if stop - start != mesh.constraints.B.shape[1]:
            raise IcadaError(f"{where}: columns {start}..{stop} do not hold the mesh's "
                             f"{mesh.constraints.B.shape[1]} independent coordinates")
        out.append(RunPart(name, mesh, _configurations(mesh, res.q, p["b"], where, f"{where}/b",
                                                       start)))
    return tuple(out)


def _needs_rerun(res, mesh) -> bool:
    """A format-1 file of a run with moving parts: its pictures need what it did not store."""
    if res.version >= 2:
        return False
    scene = res.settings.get("scene")
    scene = scene if isinstance(scene, dict) else {}
    joints = scene.get("joints") if isinstance(scene.get("joints"), dict) else {}
    moving = any(isinstance(j, dict) and j.get("type") == "prescribed" for j in joints.values())
    return moving or "drive" in scene or "mechanism" in scene


def _results_run(path: Path, f) -> Run:
    from solver.results import read_results

    res = read_results(path)
    if "mesh" not in f:
        if res.settings.get("n_elements") == 0 and not res.parts:  # rigid bodies only
            return Run(path, None, res.times, np.zeros((res.times.size, 0)), dict(res.probes),
                       "results", res.status, (), dict(res.settings), dict(res.bodies),
                       dict(res.probe_info))
        raise IcadaError(f"{path}: the results file holds no /mesh group; pass the mesh file")
    mesh = mesh_from_group(f["mesh"], f"{path}:/mesh")
    if _needs_rerun(res, mesh):
        raise IcadaError(f"{path}: written by an older icada (results format_version 1) without "
                         f"the prescribed motions and bodies pictures need; re-run the scene "
                         f"(icada simulate SCENE -o {path.name})")
    e = _configurations(mesh, res.q, res.outputs.get("b"), str(path), f"{path}: /outputs/b")
    return Run(path, mesh, res.times, e, dict(res.probes), "results", res.status, (),
               dict(res.settings), dict(res.bodies), dict(res.probe_info), _parts(path, f, res))


def load_run(path: str | os.PathLike) -> Run:
    """Read a mesh file or a results file (final or partial) into a :class:`Run`."""
    from solver.errors import SolverError
    from solver.h5safe import H5_ERRORS, open_checked

    p = Path(path)
    if not p.is_file():
        raise IcadaError(f"{p}: no such file")
    try:
        with open_checked(p, "") as f:
            fmt = f.attrs.get("format")
            try:
                if fmt == _MESH_FORMAT:
                    mesh = mesh_from_group(f, str(p))
                    return Run(p, mesh, np.zeros(1), mesh.e0[None, :], kind="mesh")
                if fmt == _RESULTS_FORMAT:
                    return _results_run(p, f)
            except H5_ERRORS as exc:
                if isinstance(exc, (IcadaError, SolverError)):
                    raise
                raise IcadaError(f"{p}: damaged file ({str(exc).splitlines()[0]})") from None
    except SolverError as exc:
        raise IcadaError(str(exc)) from None
    raise IcadaError(f"{p}: neither an {_MESH_FORMAT} nor an {_RESULTS_FORMAT} file "
                     f"(attribute 'format' is {fmt!r})")
