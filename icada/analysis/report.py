"""The inspection report: per-entity continuity, junctions and flags, and its JSON form.

``analyse(model)`` is the only entry point; :meth:`Report.to_json` gives the schema of
``icada inspect --json`` (docs/inspect.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from icada.analysis._knots import homogeneous, multiplicity, n_spans, refined_window
from icada.analysis.continuity import (
    KnotRecord,
    angle_deg,
    curve_end_tangents,
    curve_knots,
    surface_knot_lines,
)
from icada.analysis.faces import FaceJoin, face_joins
from icada.analysis.flags import Flag, all_flags
from icada.analysis.junctions import Group, find_junctions
from icada.tolerances import ANGLE_TOL_DEG, JUNCTION_TOL, POINT_TOL

if TYPE_CHECKING:
    from icada.geometry.model import CadModel, Entity

__all__ = ["EntityReport", "Flag", "Report", "analyse", "FORMAT_NAMES"]

#: CadModel.format -> the name reported by ``icada inspect``.
FORMAT_NAMES = {
    "step": "STEP",
    "iges": "IGES",
    "brep": "BREP",
    "3dm": "3DM",
    "dxf": "DXF",
    "json": "JSON",
}


@dataclass(frozen=True)
class EntityReport:
    """Continuity summary of one entity.

    Curves carry scalars/one knot list; surfaces carry pairs ``(u, v)`` and two knot lists.
    ``length`` is in metres (None for surfaces); ``seam_kink_deg`` is the tangent jump at the seam
    of a closed, non-periodic curve (None otherwise); ``trim`` the ids of a trimmed face's loop
    curves (None: untrimmed).
    """

    id: str
    kind: str
    degree: tuple[int, ...]
    rational: bool
    periodic: bool | tuple[bool, bool]
    closed: bool | tuple[bool, bool]
    n_bezier_segments: int | tuple[int, int]
    knots: tuple[tuple[KnotRecord, ...], ...]
    length: float | None = None
    seam_kink_deg: float | None = None
    trim: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("curve", "surface"):
            raise ValueError(f"entity {self.id}: kind must be curve or surface, got {self.kind!r}")
        if len(self.knots) != len(self.degree):
            raise ValueError(f"entity {self.id}: one knot list per parameter direction expected")

    def to_json(self) -> dict[str, Any]:
        """The entity object of the ``--json`` schema."""
        out: dict[str, Any] = {
            "id": self.id,
            "kind": self.kind,
            "degree": list(self.degree),
            "rational": self.rational,
            "periodic": _listify(self.periodic),
            "closed": _listify(self.closed),
            "n_bezier_segments": _listify(self.n_bezier_segments),
        }
        if self.kind == "curve":
            out["length"] = self.length
            out["breakpoints"] = [_knot_json(k, "tangent_continuous") for k in self.knots[0]]
        else:
            for name, recs in zip(("breakpoints_u", "breakpoints_v"), self.knots, strict=True):
                out[name] = [_knot_json(k, "tangent_plane_continuous") for k in recs]
            out["trim"] = None if self.trim is None else list(self.trim)
        return out


def _listify(x):
    return list(x) if isinstance(x, tuple) else x


def _knot_json(k: KnotRecord, key: str) -> dict[str, Any]:
    return {
        "u": k.u,
        "multiplicity": k.multiplicity,
        "continuity": k.continuity,
        key: k.tangent_continuous,
        "kink_angle_deg": k.kink_angle_deg,
    }


@dataclass(frozen=True)
class Report:
    """Everything ``icada inspect`` reports about one CAD model."""

    file: str
    format: str
    length_unit: str
    metres_per_unit: float
    entities: tuple[EntityReport, ...]
    junctions: tuple[Group, ...]
    flags: tuple[Flag, ...]
    edges: tuple[FaceJoin, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """The single JSON object printed by ``icada inspect --json`` (plain Python types)."""
        mpu = self.metres_per_unit
        return {
            "file": self.file,
            "format": self.format,
            "length_unit": self.length_unit,
            "metres_per_unit": mpu,
            "entities": [e.to_json() for e in self.entities],
            "junctions": [
                {
                    "kind": j.kind,
                    "point": [float(x) * mpu for x in j.point],
                    "members": [{"entity": m.entity, "u": m.u, "at": m.at} for m in j.members],
                }
                for j in self.junctions
            ],
            "edges": [e.to_json() for e in self.edges],
            "flags": [f.to_json() for f in self.flags],
        }


def _declared(entity: Entity, key: str, kernel: Any) -> bool | tuple[bool, ...]:
    value = entity.declared.get(key, kernel)
    return tuple(bool(v) for v in value) if isinstance(value, (tuple, list)) else bool(value)


def _curve_report(entity: Entity, tol: float, mpu: float, tangents: dict) -> EntityReport:
    g = entity.geometry
    p = int(g.degree)
    x0, t0, x1, t1 = tangents[entity.id] = curve_end_tangents(g, tol)  # junctions reuse them
    closed = bool(np.linalg.norm(x0 - x1) <= tol)
    periodic = _declared(entity, "periodic", g.periodic)
    seam = None
    if closed and not periodic:
        kink = float(angle_deg(t1, t0))
        seam = kink if kink > ANGLE_TOL_DEG else 0.0
    return EntityReport(
        id=entity.id,
        kind="curve",
        degree=(p,),
        rational=bool(g.rational),
        periodic=periodic,
        closed=closed,
        n_bezier_segments=n_spans(g.knots, p),
        knots=(tuple(curve_knots(g, tol)),),
        length=float(g.length()) * mpu,
        seam_kink_deg=seam,
    )


def _surface_closed(g, tol: float) -> tuple[bool, bool]:
    """Closed in u (first and last control rows coincide after clamping) and in v."""
    out = []
    Pw = homogeneous(g.control_points, g.weights)
    for d, (p, k) in enumerate(zip(g.degree, g.knots, strict=True)):
        net = np.moveaxis(Pw, d, 0)
        k = np.asarray(k, dtype=float)
        a, b = float(k[p]), float(k[len(k) - p - 1])
        rows = []
        for u in (a, b):  # clamp this direction at the end so the boundary row lies on the surface
            ref, il, ir = refined_window(net, k, int(p), u, multiplicity(k, u))
            rows.append(ref[ir if u == a else il])
        c0, c1 = (r[..., :-1] / r[..., -1:] for r in rows)
        out.append(bool(np.all(np.linalg.norm(c0 - c1, axis=-1) <= tol)))
    return out[0], out[1]


def _surface_report(entity: Entity, tol: float) -> EntityReport:
    g = entity.geometry
    p, q = (int(x) for x in g.degree)
    return EntityReport(
        id=entity.id,
        kind="surface",
        degree=(p, q),
        rational=bool(g.rational),
        periodic=_declared(entity, "periodic", tuple(g.periodic)),
        closed=_surface_closed(g, tol),
        n_bezier_segments=(n_spans(g.knots[0], p), n_spans(g.knots[1], q)),
        knots=(tuple(surface_knot_lines(g, 0, tol)), tuple(surface_knot_lines(g, 1, tol))),
        trim=None if entity.trim is None else tuple(c.id for c in entity.trim),
    )


def analyse(model: CadModel) -> Report:
    """Continuity, junctions and flags of every entity of a CAD model.

    Parameters
    ----------
    model : CadModel

    Returns
    -------
    Report
        Lengths in metres, parameters in each entity's own domain.
    """
    diag = model.diagonal if model.entities else 1.0
    point_tol = POINT_TOL * diag
    tangents: dict = {}
    entities = tuple(
        _curve_report(e, point_tol, model.metres_per_unit, tangents)
        if e.kind == "curve"
        else _surface_report(e, point_tol)
        for e in model.entities
    )
    junctions = tuple(find_junctions(model, point_tol, JUNCTION_TOL * diag, tangents))
    edges = tuple(face_joins(model, point_tol))
    flags = tuple(all_flags(model, entities, junctions, edges))
    return Report(
        file=str(model.file),
        format=FORMAT_NAMES.get(str(model.format).lower(), str(model.format).upper()),
        length_unit=str(model.length_unit),
        metres_per_unit=float(model.metres_per_unit),
        entities=entities,
        junctions=junctions,
        flags=flags,
        edges=edges,
    )
