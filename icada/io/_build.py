"""Validated construction of geometry objects from raw file data, with file-naming messages.

Every reader funnels its raw numbers through :func:`make_curve` / :func:`make_surface`, so all
formats report the same defects (wrong knot count, decreasing knots, non-positive weights, wrong
array shapes, non-finite numbers) with one line ``"<file>: <entity>: <what>"``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from icada.errors import CadReadError

__all__ = ["make_curve", "make_surface", "fail", "shared_edges", "UNIT_METRES", "unit_metres"]

#: Length units the readers understand, in metres per unit. ``"unitless"``: the file declares no
#: unit (BREP, DXF with $INSUNITS = 0, Rhino "None"); icada then assumes metres.
UNIT_METRES: dict[str, float] = {
    "unitless": 1.0,
    "m": 1.0, "mm": 1e-3, "cm": 1e-2, "dm": 1e-1, "km": 1e3, "um": 1e-6, "nm": 1e-9,
    "in": 0.0254, "ft": 0.3048, "yd": 0.9144, "mi": 1609.344, "mil": 2.54e-5, "uin": 2.54e-8,
}


def fail(file: Any, entity: str | None, what: str) -> CadReadError:
    """Build the one-line :class:`CadReadError` ``"<file>: <entity>: <what>"``."""
    head = f"{file}: {entity}: " if entity else f"{file}: "
    return CadReadError(head + " ".join(str(what).split()))


def unit_metres(file: Any, unit: str) -> float:
    """Metres per `unit`, or a :class:`CadReadError` naming the file for an unknown unit."""
    try:
        return UNIT_METRES[unit]
    except KeyError:
        raise fail(file, None, f"unknown length unit {unit!r}") from None


def _knots(file: Any, eid: str, knots: Any, degree: int, n_cp: int, label: str = "") -> np.ndarray:
    k = np.asarray(knots, dtype=float).reshape(-1)
    if not np.all(np.isfinite(k)):
        raise fail(file, eid, f"{label}knots are not finite")
    if k.size != n_cp + degree + 1:
        raise fail(file, eid, f"{label}knot count {k.size} != control points {n_cp} + degree "
                              f"{degree} + 1 = {n_cp + degree + 1}")
    bad = np.flatnonzero(np.diff(k) < 0.0)
    if bad.size:
        i = int(bad[0])
        raise fail(file, eid, f"{label}knots decrease at index {i + 1} "
                              f"({float(k[i])!r} > {float(k[i + 1])!r})")
    return k


def _degree(file: Any, eid: str, degree: Any, label: str = "") -> int:
    try:
        p = int(degree)
    except (TypeError, ValueError):
        raise fail(file, eid, f"{label}degree {degree!r} is not an integer") from None
    if p != degree or p < 1:
        raise fail(file, eid, f"{label}degree must be a positive integer, got {degree!r}")
    return p


def _points(file: Any, eid: str, pts: Any, ndim: int) -> np.ndarray:
    try:
        a = np.asarray(pts, dtype=float)
    except (TypeError, ValueError):
        raise fail(file, eid, "control points are not an array of numbers") from None
    if a.ndim != ndim or a.shape[-1] not in (2, 3) or a.size == 0:
        raise fail(file, eid, f"control points have shape {a.shape}, expected {ndim - 1} "
                              "index/indices and 2 or 3 coordinates")
    if not np.all(np.isfinite(a)):
        raise fail(file, eid, "control points are not finite")
    return a


def _weights(file: Any, eid: str, weights: Any, shape: tuple[int, ...]) -> np.ndarray | None:
    if weights is None:
        return None
    w = np.asarray(weights, dtype=float)
    if w.shape != shape:
        raise fail(file, eid, f"weights have shape {w.shape}, expected {shape}")
    if not np.all(np.isfinite(w)) or np.any(w <= 0.0):
        i = int(np.flatnonzero(~(w.reshape(-1) > 0.0))[0])
        raise fail(file, eid, f"weight {i} is {float(w.reshape(-1)[i])!r}, weights must be "
                              "positive")
    return w


def _construct(file: Any, eid: str, cls: type, **kw: Any) -> Any:
    """Call the geometry constructor, turning its GeometryError into a file-naming CadReadError."""
    try:
        return cls(name=eid, **kw)
    except (ValueError, TypeError) as exc:  # GeometryError is a ValueError
        raise fail(file, eid, str(exc)) from None


def make_curve(file: Any, eid: str, degree: Any, knots: Any, control_points: Any,
               weights: Any = None, periodic: bool = False) -> Any:
    """Validate raw curve data and build a :class:`~icada.geometry.curve.BSplineCurve`.

    Parameters
    ----------
    file, eid : str
        File and entity id for messages.
    degree : int
    knots : array_like, shape (n+p+2,)
        Expanded knot vector (multiplicities written out).
    control_points : array_like, shape (n+1, d)
        Cartesian control points, d in {2, 3}, in the file's length unit.
    weights : array_like, shape (n+1,), or None
    periodic : bool
        Unwrapped periodic storage (see docs/architecture.md).
    """
    from icada.geometry.curve import BSplineCurve

    p = _degree(file, eid, degree)
    cp = _points(file, eid, control_points, 2)
    k = _knots(file, eid, knots, p, cp.shape[0])
    w = _weights(file, eid, weights, (cp.shape[0],))
    return _construct(file, eid, BSplineCurve, degree=p, knots=k, control_points=cp, weights=w,
                      periodic=bool(periodic))


def make_surface(file: Any, eid: str, degree: Sequence[Any], knots: Sequence[Any],
                 control_points: Any, weights: Any = None,
                 periodic: Sequence[bool] = (False, False)) -> Any:
    """Validate raw surface data and build a :class:`~icada.geometry.surface.BSplineSurface`.

    `degree` is ``(p, q)``, `knots` ``(ku, kv)`` expanded, `control_points` ``(nu+1, nv+1, d)``,
    `weights` ``(nu+1, nv+1)`` or None, `periodic` ``(bool, bool)``.
    """
    from icada.geometry.surface import BSplineSurface

    if len(degree) != 2 or len(knots) != 2 or len(periodic) != 2:
        raise fail(file, eid, "a surface needs two degrees, two knot vectors and two periodic "
                              "flags")
    p, q = (_degree(file, eid, d, lab) for d, lab in zip(degree, ("u ", "v "), strict=True))
    cp = _points(file, eid, control_points, 3)
    ku = _knots(file, eid, knots[0], p, cp.shape[0], "u ")
    kv = _knots(file, eid, knots[1], q, cp.shape[1], "v ")
    w = _weights(file, eid, weights, cp.shape[:2])
    return _construct(file, eid, BSplineSurface, degree=(p, q), knots=(ku, kv), control_points=cp,
                      weights=w, periodic=(bool(periodic[0]), bool(periodic[1])))


def _edge_samples(curve: Any) -> np.ndarray:
    """Points at 0, 1/3, 1/2, 2/3 and 1 of the curve's domain, shape (5, 3)."""
    a, b = curve.domain
    pts = np.asarray(curve.evaluate(a + (b - a) * np.array([0.0, 1 / 3, 0.5, 2 / 3, 1.0])))
    return np.pad(pts, ((0, 0), (0, 3 - pts.shape[1])))


def shared_edges(entities: Sequence[Any], tol: float) -> tuple[Any, ...]:
    """Trim-loop curves of two different faces that are the same curve (either direction).

    Two curves are one edge when their ends and three interior points (at 1/3, 1/2 and 2/3 of
    the domain) coincide within `tol` (model unit), the second curve possibly reversed. STEP
    products and IGES faces do not share edges in the file, so the join is found here for every
    format in the same way.

    Returns
    -------
    tuple of SharedEdge
    """
    from icada.geometry.model import SharedEdge

    loops = [(e.id, k, _edge_samples(c.geometry)) for e in entities if e.trim is not None
             for k, c in enumerate(e.trim)]
    # The midpoint (parameter 1/2) is the same point either way: hash it on a grid of cells
    # larger than tol, so that only curves in neighbouring cells are compared (files hold 1e4+
    # faces).
    cell = 4.0 * max(tol, 1e-300)
    keys = [tuple(np.floor(pts[2] / cell).astype(np.int64)) for _, _, pts in loops]
    grid: dict[tuple[int, ...], list[int]] = {}
    for i, key in enumerate(keys):
        grid.setdefault(key, []).append(i)
    near = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)]
    edges, taken = [], set()
    for i, (fa, ka, pa) in enumerate(loops):
        if (fa, ka) in taken:
            continue
        kx, ky, kz = keys[i]
        for j in sorted(j for dx, dy, dz in near for j in grid.get((kx + dx, ky + dy, kz + dz), ())
                        if j > i):
            fb, kb, pb = loops[j]
            if fa == fb or (fb, kb) in taken:
                continue
            if min(np.abs(pa - pb).max(), np.abs(pa - pb[::-1]).max()) <= tol:
                edges.append(SharedEdge(((fa, ka), (fb, kb))))
                taken.update({(fa, ka), (fb, kb)})
                break
    return tuple(edges)
