"""Faces joined along a shared edge become one surface before conversion.

Two trimmed faces whose edge (:attr:`CadModel.edges`) runs along a whole boundary line of both
(untrimmed) patches, with the same degrees and the same control points along it, are one B-spline
surface: the control nets are concatenated across the edge (after exchanging, reversing and
reparametrising the patches so that the edge is ``u = end`` of the first and ``u = start`` of the
second), and the edge becomes a knot line of multiplicity p. The second patch's u parameter is
scaled so that the cross derivatives agree where the faces are tangent-continuous: a C1 join then
converts with shared nodes (shared gradients), and a C0 crease is a crease knot line that
:func:`~icada.conversion.surface_mesh.convert_surface` models as a rigid junction (``--kinks
structural``, Eq. 3.7) or a pin. The joined surface's control points are a selection of the
file's, so ``map_e`` stays exact (:func:`selection`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import scipy.sparse as sp

from icada.analysis.faces import Side, boundary_side, face_joins
from icada.conversion.surfaces import transposed
from icada.geometry.model import CadModel, Entity
from icada.tolerances import POINT_TOL

__all__ = ["convert_joined", "join_faces", "selection"]


def _oriented(surface: Any, index: np.ndarray, side: Side, at_end: bool) -> tuple[Any, np.ndarray]:
    """`surface` (and the grid of its control-point numbers) turned so that the edge is the
    boundary ``u = end`` (`at_end`) or ``u = start``."""
    if side.direction == 1:
        surface, index = transposed(surface), index.T
    if side.at_end != at_end:
        surface, index = surface.reversed(0), index[::-1]
    return surface, index


def _joinable(a: Any, b: Any, tol: float) -> str:
    """Why `a` (edge at u = end) and `b` (edge at u = start) cannot be concatenated, or ''."""
    if a.rational or b.rational:
        return "rational patches"
    if a.degree != b.degree:
        return f"degrees {a.degree} and {b.degree} differ"
    p = a.degree[0]
    ka, kb = np.asarray(a.knots[0]), np.asarray(b.knots[0])
    if any(a.periodic + b.periodic) or np.ptp(ka[-p - 1:]) > 0 or np.ptp(kb[:p + 1]) > 0:
        return "a patch is not clamped at the edge"
    (a0, a1), (b0, b1) = a.domain[1], b.domain[1]
    ka = (np.asarray(a.knots[1]) - a0) / (a1 - a0)
    kb = (np.asarray(b.knots[1]) - b0) / (b1 - b0)
    if ka.shape != kb.shape or np.abs(ka - kb).max() > 1e-12:
        return "the knots along the edge differ"
    gap = np.abs(np.asarray(a.control_points)[-1] - np.asarray(b.control_points)[0]).max()
    if gap > tol:
        return "the control points along the edge differ"
    return ""


def _concatenated(a: Any, b: Any) -> Any:
    """One surface of `a` then `b` across u (the shared row once; C0 knot of multiplicity p)."""
    from icada.geometry.surface import BSplineSurface

    p = a.degree[0]
    ka, kb = np.asarray(a.knots[0], float), np.asarray(b.knots[0], float)
    pa, pb = np.asarray(a.control_points, float), np.asarray(b.control_points, float)
    # cross derivatives at the edge (per row of the net): p (P_n - P_n-1) / h_a, p (Q_1 - Q_0) / h_b
    da = np.linalg.norm(pa[-1] - pa[-2], axis=-1) / (ka[-1] - ka[-p - 2])
    db = np.linalg.norm(pb[1] - pb[0], axis=-1) / (kb[p + 1] - kb[0])
    scale = float(np.mean(db) / np.mean(da)) if np.mean(da) > 0 and np.mean(db) > 0 else 1.0
    kb_new = ka[-1] + scale * (kb - kb[0])
    knots = np.concatenate([ka[:-1], kb_new[p + 1:]])
    net = np.concatenate([pa, pb[1:]], axis=0)
    return BSplineSurface(a.degree, (knots, a.knots[1]), net, None, (False, False), a.name)


def selection(index: np.ndarray, n_points: int, dim: int) -> sp.csr_matrix:
    """``p_joined = S @ p_file``: rows pick the file's control-point coordinates (flattened
    ``(n_cp, dim)`` per entity in model order) for the joined net's points ``index.ravel()``."""
    rows = index.ravel()
    pick = sp.csr_matrix((np.ones(rows.size), (np.arange(rows.size), rows)),
                         shape=(rows.size, n_points))
    return sp.kron(pick, sp.identity(dim), format="csr")


def join_faces(model: CadModel) -> tuple[CadModel, list[str], np.ndarray]:
    """Replace each pair of faces joined along a whole patch edge by one surface entity.

    Returns
    -------
    model : CadModel
        The joined surfaces (ids ``"A+B"``) in place of the first face, other entities unchanged
        but without their trim loops; no edges.
    flags : list of str
        One line per shared edge: joined (with its continuity) or why not.
    index : ndarray of int
        File control-point number of every control point of the returned model (flattened nets
        in model order), for :func:`selection`.
    """
    tol = POINT_TOL * max(model.diagonal, 1e-300)
    starts = np.cumsum([0] + [int(np.prod(e.geometry.control_points.shape[:-1]))
                              for e in model.entities])
    first = {e.id: int(s) for e, s in zip(model.entities, starts, strict=False)}
    entities, flags, done, grids = list(model.entities), [], set(), {}
    for join in face_joins(model, tol):
        fa, fb = join.faces
        what = f"faces {fa} and {fb} (shared edge {join.curves[0]})"
        if join.continuity == "-" or done & {fa, fb}:
            why = ("the edge is not a whole boundary line of both patches"
                   if join.continuity == "-" else "a face joins more than one face")
            flags.append(f"{what}: not joined ({why}); converted separately")
            continue
        ea, eb = model.entity(fa), model.entity(fb)
        grid = [first[e.id] + np.arange(np.prod(e.geometry.control_points.shape[:2])).reshape(
            e.geometry.control_points.shape[:2]) for e in (ea, eb)]
        a, ia = _oriented(ea.geometry, grid[0], join.sides[0], True)
        b, ib = _oriented(eb.geometry, grid[1], join.sides[1], False)
        corner = np.asarray(a.control_points)[-1, 0] - np.asarray(b.control_points)[0, 0]
        if np.abs(corner).max() > tol:  # the edge runs the other way along b's v
            b, ib = b.reversed(1), ib[:, ::-1]
        why = _joinable(a, b, tol)
        if why:
            flags.append(f"{what}: not joined ({why}); converted separately")
            continue
        joined = Entity(f"{fa}+{fb}", _concatenated(a, b), {"joined": [fa, fb]})
        grids[joined.id] = np.concatenate([ia, ib[1:]], axis=0)
        entities[entities.index(ea)] = joined
        entities.remove(eb)
        done |= {fa, fb}
        angle = f" crease of {join.angle_deg:.6g} deg" if join.continuity == "C0" else ""
        flags.append(f"{what}: joined into one mesh along the edge ({join.continuity}{angle})")
    # the trims are spent here (conversion meshes the untrimmed patches, :func:`_trim_flags`)
    out = replace(model, entities=tuple(replace(e, trim=None) for e in entities), edges=())
    index = np.concatenate([grids[e.id].ravel() if e.id in grids else
                            first[e.id] + np.arange(starts[1 + model.ids.index(e.id)]
                                                    - first[e.id]) for e in entities])
    return out, flags, index


def _trim_flags(model: CadModel) -> list[str]:
    """A flag for every face whose trim loop is not its patch's boundary (not applied)."""
    tol = POINT_TOL * max(model.diagonal, 1e-300)
    return [f"{e.id}: the trim loop is not the patch boundary; the untrimmed patch is converted"
            for e in model.entities if e.trim is not None
            and any(boundary_side(e.geometry, c.geometry, tol) is None for c in e.trim)]


def convert_joined(model: CadModel, convert: Callable[[CadModel], Any]) -> Any:
    """``convert`` (:func:`icada.conversion.convert` with its options) of the model with its
    joined faces (:func:`join_faces`); the flags say what was joined and which trim loops are
    not applied, ``map_e`` acts on the file's control points."""
    joined, flags, index = join_faces(model)
    flags += _trim_flags(model)
    conv = convert(joined)
    map_e = conv.map_e
    dims = {e.geometry.control_points.shape[-1] for e in model.entities}
    n_points = sum(int(np.prod(e.geometry.control_points.shape[:-1])) for e in model.entities)
    if map_e is not None:
        d = dims.pop() if len(dims) == 1 else 0
        # planar curves keep x, y only: no plain selection then (the map is dropped)
        map_e = (map_e @ selection(index, n_points, d)).tocsr() if (
            d and map_e.shape[1] == index.size * d) else None
    return replace(conv, map_e=map_e, flags=tuple(flags) + tuple(conv.flags))
