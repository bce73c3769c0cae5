"""The CAD model: the B-spline entities of one file, its length unit and (optionally) its topology.

A :class:`CadModel` keeps every entity exactly as the file wrote it (degree, knots, control points,
weights, periodic flag) in the file's own length unit; :attr:`CadModel.metres_per_unit` converts.
Where an import kernel changed an entity (OpenCascade makes closed clamped STEP curves periodic, for
instance) the reader undoes the change and records what the file declared in
:attr:`Entity.declared`.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from icada.errors import GeometryError

__all__ = ["CadModel", "Entity", "SharedEdge", "Vertex", "entity_kind"]

_ENDS = ("start", "end")


def entity_kind(geometry: Any) -> str:
    """Return ``"curve"`` or ``"surface"`` for a B-spline geometry object.

    Parameters
    ----------
    geometry : BSplineCurve or BSplineSurface

    Returns
    -------
    str
        ``"surface"`` when the control net is two-dimensional ``(nu+1, nv+1, d)``, else ``"curve"``.
    """
    return "surface" if np.ndim(geometry.control_points) == 3 else "curve"


@dataclass(frozen=True)
class Vertex:
    """A topological vertex shared by curve ends (from the kernel's topology).

    Parameters
    ----------
    point : ndarray, shape (3,)
        Position in the model's length unit.
    members : tuple of (str, str)
        ``(entity_id, "start" | "end")`` for every curve end at this vertex.
    """

    point: np.ndarray
    members: tuple[tuple[str, str], ...]

    def __post_init__(self) -> None:
        point = np.array(self.point, dtype=float).reshape(-1)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise GeometryError(f"vertex: point must be 3 finite numbers, got {self.point!r}")
        point.setflags(write=False)
        object.__setattr__(self, "point", point)
        members = tuple((str(e), str(end)) for e, end in self.members)
        bad = [end for _, end in members if end not in _ENDS]
        if bad:
            raise GeometryError(f"vertex: end must be 'start' or 'end', got {bad[0]!r}")
        object.__setattr__(self, "members", members)


@dataclass(frozen=True)
class SharedEdge:
    """A boundary curve two trimmed faces share (found by the reader, see
    :func:`icada.io._build.shared_edges`).

    Parameters
    ----------
    members : tuple of (str, int)
        ``(face_id, k)`` for each face along the edge: curve ``k`` of that face's
        :attr:`Entity.trim` loop. Two members.
    """

    members: tuple[tuple[str, int], ...]

    def __post_init__(self) -> None:
        members = tuple((str(f), int(k)) for f, k in self.members)
        if len(members) != 2 or members[0][0] == members[1][0]:
            raise GeometryError(f"shared edge: needs two different faces, got {members!r}")
        object.__setattr__(self, "members", members)


@dataclass(frozen=True)
class Entity:
    """One B-spline curve or surface of a CAD file.

    Parameters
    ----------
    id : str
        Identifier, unique in the model (file name of the entity, handle or order in the file).
    geometry : BSplineCurve or BSplineSurface
        The entity as written in the file, in the file's length unit.
    declared : mapping
        What the file declared where the import kernel changed it, e.g. ``{"periodic": False}``
        or ``{"type": "circle"}`` for an entity converted to a B-spline. Empty when unchanged.
    trim : tuple of Entity or None
        A trimmed face's outer loop: its boundary curves as curve entities (3-D, model unit, in
        loop order, ids as in the file). None for an untrimmed surface and for curves. The loop
        curves are part of the face, not entities of the model.
    """

    id: str
    geometry: Any
    declared: Mapping[str, Any] = field(default_factory=dict)
    trim: tuple[Entity, ...] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.id, str) or not self.id:
            raise GeometryError(f"entity: id must be a non-empty string, got {self.id!r}")
        if not hasattr(self.geometry, "control_points") or not hasattr(self.geometry, "degree"):
            raise GeometryError(f"entity {self.id}: geometry is not a B-spline curve or surface")
        object.__setattr__(self, "declared", dict(self.declared))
        if self.trim is not None:
            trim = tuple(self.trim)
            if self.kind != "surface" or not trim or not all(
                    isinstance(c, Entity) and c.kind == "curve" for c in trim):
                raise GeometryError(f"entity {self.id}: a trim loop is a non-empty tuple of "
                                    "curve entities of a surface")
            object.__setattr__(self, "trim", trim)

    @property
    def kind(self) -> str:
        """``"curve"`` or ``"surface"``."""
        return entity_kind(self.geometry)


@dataclass(frozen=True)
class CadModel:
    """All B-spline entities of one CAD file.

    Parameters
    ----------
    file : str or Path
        The file the model was read from (used in messages).
    format : str
        ``"step"``, ``"iges"``, ``"brep"``, ``"3dm"``, ``"dxf"`` or ``"json"``.
    length_unit : str
        The file's declared length unit, e.g. ``"m"`` or ``"mm"``.
    metres_per_unit : float
        Metres per model length unit (1.0 for metres, 0.001 for millimetres).
    entities : tuple of Entity
        In file order; ids are unique.
    vertices : tuple of Vertex or None
        Shared vertices from the kernel's topology, or None when the format carries no topology.
    edges : tuple of SharedEdge
        Trim-loop curves shared by two faces (faces joined along an edge).
    """

    file: str
    format: str
    length_unit: str
    metres_per_unit: float
    entities: tuple[Entity, ...]
    vertices: tuple[Vertex, ...] | None = None
    edges: tuple[SharedEdge, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "file", str(Path(self.file)) if self.file else "")
        mpu = float(self.metres_per_unit)
        if not (math.isfinite(mpu) and mpu > 0.0):
            raise GeometryError(f"{self.file}: metres_per_unit must be positive, got {mpu!r}")
        object.__setattr__(self, "metres_per_unit", mpu)
        entities = tuple(self.entities)
        if not all(isinstance(e, Entity) for e in entities):
            raise GeometryError(f"{self.file}: entities must be Entity objects")
        ids = [e.id for e in entities]
        dup = sorted(i for i, n in Counter(ids).items() if n > 1)  # linear: files hold 1e5+
        if dup:
            raise GeometryError(f"{self.file}: entity id {dup[0]!r} is not unique")
        object.__setattr__(self, "entities", entities)
        if self.vertices is not None:
            self._check_vertices(set(ids))
        self._check_edges()

    def _check_edges(self) -> None:
        edges = tuple(self.edges)
        loops = {e.id: len(e.trim) for e in self.entities if e.trim is not None}
        for edge in edges:
            for face, k in edge.members:
                if not 0 <= k < loops.get(face, 0):
                    raise GeometryError(f"{self.file}: shared edge refers to curve {k} of the "
                                        f"trim loop of {face!r}, which has none")
        object.__setattr__(self, "edges", edges)

    def _check_vertices(self, ids: set[str]) -> None:
        vertices = tuple(self.vertices or ())
        for vertex in vertices:
            for entity_id, _ in vertex.members:
                if entity_id not in ids:
                    raise GeometryError(
                        f"{self.file}: vertex refers to unknown entity {entity_id!r}")
        object.__setattr__(self, "vertices", vertices)

    def entity(self, id: str) -> Entity:
        """Return the entity with identifier `id`.

        Raises
        ------
        KeyError
            If no entity has that id (the message lists the known ids).
        """
        for e in self.entities:
            if e.id == id:
                return e
        raise KeyError(f"{self.file}: no entity {id!r} (known: {', '.join(self.ids)})")

    @property
    def ids(self) -> tuple[str, ...]:
        """Entity ids in file order."""
        return tuple(e.id for e in self.entities)

    def bounding_box(self) -> np.ndarray:
        """Axis-aligned box of all control points, shape (2, 3), in the model's length unit.

        With positive weights every curve and surface lies in the convex hull of its control
        points, so this box encloses the geometry; it is cheap and exact for tolerance scaling.
        2-D control points get z = 0. An empty model gives a zero box.
        """
        if not self.entities:
            return np.zeros((2, 3))
        pts = [_as_3d(e.geometry.control_points) for e in self.entities]
        allp = np.concatenate(pts, axis=0)
        return np.stack([allp.min(axis=0), allp.max(axis=0)])

    @property
    def diagonal(self) -> float:
        """Bounding-box diagonal in the model's length unit (the scale for relative tolerances)."""
        lo, hi = self.bounding_box()
        return float(np.linalg.norm(hi - lo))

    @property
    def diagonal_m(self) -> float:
        """Bounding-box diagonal in metres."""
        return self.diagonal * self.metres_per_unit


def _as_3d(control_points: np.ndarray) -> np.ndarray:
    """Flatten a control polygon/net to ``(k, 3)``, padding 2-D points with z = 0."""
    p = np.asarray(control_points, dtype=float)
    p = p.reshape(-1, p.shape[-1])
    if p.shape[1] == 2:
        p = np.hstack([p, np.zeros((p.shape[0], 1))])
    return p
