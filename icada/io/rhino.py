"""Rhino .3dm files through rhino3dm: NurbsCurve and NurbsSurface objects, names as ids.

rhino3dm hands out control points homogeneous, ``(x·w, y·w, z·w, w)``; they are divided here.
Rhino stores n+p knots (no "superfluous" end knots); the full vector gets them back: equal to the
neighbouring knot for non-periodic curves, continued with the period for periodic ones.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from icada.geometry.model import CadModel, Entity
from icada.io._atomic import atomic_write_with
from icada.io._build import fail, make_curve, make_surface, unit_metres
from icada.io._kernel import run_isolated

__all__ = ["read_3dm", "write_3dm"]

_UNITS = {"Meters": "m", "Millimeters": "mm", "Centimeters": "cm", "Kilometers": "km",
          "Microns": "um", "Inches": "in", "Feet": "ft", "Miles": "mi", "Mils": "mil",
          "None": "unitless"}
_SYSTEMS = {v: k for k, v in _UNITS.items()}


def _full_knots(stored: list[float], p: int, periodic: bool) -> np.ndarray:
    k = np.asarray(stored, dtype=float)
    if periodic:
        n1 = k.size + 2 - 2 * p - 1  # unique control points N (stored knots: N + 2p - 1)
        period = k[n1 + p - 1] - k[p - 1]
        first, last = k[n1 - 1] - period, k[2 * p - 1] + period
    else:
        first, last = k[0], k[-1]
    return np.concatenate([[first], k, [last]])


def _cartesian(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split homogeneous points ``(..., 4)`` into Cartesian points and weights."""
    w = h[..., 3]
    # Zero weights are reported by the weight check in make_curve, not as a division warning.
    safe = np.where(w > 0.0, w, 1.0)
    return h[..., :3] / safe[..., None], w


def _curve(file: str, eid: str, c: Any) -> Any:
    p, periodic = c.Degree, bool(c.IsPeriodic)
    h = np.array([[q.X, q.Y, q.Z, q.W] for q in (c.Points[i] for i in range(len(c.Points)))])
    cp, w = _cartesian(h)
    knots = _full_knots([c.Knots[i] for i in range(len(c.Knots))], p, periodic)
    return make_curve(file, eid, p, knots, cp, w if c.IsRational else None, periodic)


def _surface(file: str, eid: str, s: Any) -> Any:
    nu, nv = s.Points.CountU, s.Points.CountV
    pts = s.Points
    h = np.array([[[q.X, q.Y, q.Z, q.W] for q in (pts[i, j] for j in range(nv))]
                  for i in range(nu)])
    cp, w = _cartesian(h)
    per = (bool(s.IsPeriodic(0)), bool(s.IsPeriodic(1)))
    deg = (s.OrderU - 1, s.OrderV - 1)
    knots = tuple(_full_knots([kl[i] for i in range(len(kl))], d, pr)
                  for kl, d, pr in zip((s.KnotsU, s.KnotsV), deg, per, strict=True))
    return make_surface(file, eid, deg, knots, cp, w if s.IsRational else None, per)


def read_3dm(path: str | Path) -> CadModel:
    """Read the NURBS curves and surfaces of a Rhino .3dm file (ids: object names, else order).

    openNURBS (rhino3dm) loops forever on some corrupt files (tests/test_fuzz.py), so the read runs
    in a child process with a time and memory limit like the OpenCascade readers
    (:mod:`icada.io._kernel`).
    """
    file = str(path)
    if not Path(path).is_file():
        raise fail(file, None, "no such file")
    return run_isolated(file, "3dm", _read_3dm_kernel, modules=("rhino3dm",))


def _read_3dm_kernel(file: str) -> CadModel:
    """The openNURBS part of :func:`read_3dm` (runs in the child)."""
    import rhino3dm

    doc = rhino3dm.File3dm.Read(file)
    if doc is None:
        raise fail(file, None, "not a readable .3dm file (corrupt or truncated)")
    unit_name = str(doc.Settings.ModelUnitSystem).split(".")[-1]
    unit = _UNITS.get(unit_name)
    if unit is None:
        raise fail(file, None, f"unsupported model unit system {unit_name!r}")
    entities = []
    for i, obj in enumerate(doc.Objects):
        g, eid = obj.Geometry, obj.Attributes.Name or f"object{i}"
        if isinstance(g, rhino3dm.NurbsCurve):
            entities.append(Entity(eid, _curve(file, eid, g)))
        elif isinstance(g, rhino3dm.NurbsSurface):
            entities.append(Entity(eid, _surface(file, eid, g)))
        elif isinstance(g, rhino3dm.Curve):
            entities.append(Entity(eid, _curve(file, eid, g.ToNurbsCurve()),
                                   {"type": type(g).__name__}))
    if not entities:
        raise fail(file, None, "no NURBS curves or surfaces found")
    try:
        return CadModel(file, "3dm", unit, unit_metres(file, unit), tuple(entities))
    except ValueError as exc:
        raise fail(file, None, str(exc)) from None


def _homogeneous(cp: np.ndarray, w: Any) -> np.ndarray:
    cp = np.asarray(cp, dtype=float)
    cp = np.concatenate([cp, np.zeros(cp.shape[:-1] + (3 - cp.shape[-1],))], axis=-1)
    w = np.ones(cp.shape[:-1]) if w is None else np.asarray(w, dtype=float)
    return np.concatenate([cp * w[..., None], w[..., None]], axis=-1)


def _rhino_curve(g: Any) -> Any:
    import rhino3dm

    h = _homogeneous(g.control_points, g.weights)
    c = rhino3dm.NurbsCurve(3, g.weights is not None, g.degree + 1, h.shape[0])
    for i, q in enumerate(h):
        c.Points[i] = rhino3dm.Point4d(*q)
    for i, k in enumerate(np.asarray(g.knots)[1:-1]):
        c.Knots[i] = float(k)
    return c


def _rhino_surface(g: Any) -> Any:
    import rhino3dm

    h = _homogeneous(g.control_points, g.weights)
    (p, q), (nu, nv) = g.degree, h.shape[:2]
    s = rhino3dm.NurbsSurface.Create(3, g.weights is not None, p + 1, q + 1, nu, nv)
    for i in range(nu):
        for j in range(nv):
            s.Points[i, j] = rhino3dm.Point4d(*h[i, j])
    for kl, k in zip((s.KnotsU, s.KnotsV), g.knots, strict=True):
        for i, x in enumerate(np.asarray(k)[1:-1]):
            kl[i] = float(x)
    return s


def write_3dm(model: CadModel, path: str | Path) -> Path:
    """Write `model` as a Rhino 7 .3dm file (object names = entity ids), atomically."""
    import rhino3dm

    if model.length_unit not in _SYSTEMS:
        raise fail(str(path), None, f"cannot write length unit {model.length_unit!r} to .3dm")
    doc = rhino3dm.File3dm()
    doc.Settings.ModelUnitSystem = getattr(rhino3dm.UnitSystem, _SYSTEMS[model.length_unit])
    for e in model.entities:
        attrs = rhino3dm.ObjectAttributes()
        attrs.Name = e.id
        if e.kind == "surface":
            doc.Objects.AddSurface(_rhino_surface(e.geometry), attrs)
        else:
            doc.Objects.AddCurve(_rhino_curve(e.geometry), attrs)

    def _write(tmp: Path) -> None:
        if not doc.Write(str(tmp), 7):
            raise fail(str(path), None, "rhino3dm could not write the file")

    return atomic_write_with(Path(path), _write)
