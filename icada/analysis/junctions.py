"""Junctions: where curve ends meet each other or another curve's interior.

Classification (documented in docs/inspect.md). Each member contributes the direction pointing away
from the junction along it (``+t`` at a start, ``-t`` at an end):

* ``T``      an end lies on another curve's interior, or three or more ends meet and two of them
             are collinear (a through-path with a branch);
* ``smooth`` two ends whose away directions are opposite (tangent continuous);
* ``L``      otherwise, when the angle between the members is within [45°, 135°];
* ``V``      otherwise (a sharp angle < 45° or a shallow bend > 135°).

For three or more ends without a collinear pair, the smallest pairwise angle decides L or V.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import combinations
from typing import TYPE_CHECKING, Any

import numpy as np

from icada.analysis.continuity import angle_deg, curve_end_tangents
from icada.tolerances import ANGLE_TOL_DEG, KNOT_TOL

if TYPE_CHECKING:
    from icada.geometry.model import CadModel, Entity, Vertex

__all__ = ["End", "Group", "find_junctions", "classify", "L_RANGE_DEG"]

#: Angles between two members (degrees) that make an "L" corner rather than a "V".
L_RANGE_DEG = (45.0, 135.0)


@dataclass(frozen=True)
class End:
    """One member of a junction: a curve end, or a point of a curve's interior.

    ``point`` is ``(3,)`` in the model unit; ``away`` the unit direction away from the junction
    along the curve (zeros for interior members, which are through-paths).
    """

    entity: str
    at: str
    u: float
    point: np.ndarray
    away: np.ndarray

    def __post_init__(self) -> None:
        if self.at not in ("start", "end", "interior"):
            raise ValueError(f"junction member {self.entity}: at must be start/end/interior")


@dataclass(frozen=True)
class Group:
    """A classified junction: kind, members and (for T) the branch members."""

    kind: str
    members: tuple[End, ...]
    branches: tuple[End, ...]

    @property
    def point(self) -> np.ndarray:
        """Mean position of the members, ``(3,)`` in the model unit."""
        return np.mean([m.point for m in self.members], axis=0)


def _pad(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.concatenate([x, np.zeros(3 - x.size)]) if x.size < 3 else x


def _unit(x: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(x)
    return x / n if n > 0 else x


def curve_ends(entities: Sequence[Entity], point_tol: float,
               tangents: Mapping[str, tuple] | None = None) -> list[End]:
    """Start and end members of every curve entity (surfaces are skipped); `tangents` holds
    :func:`curve_end_tangents` already computed (by id, with the same `point_tol`)."""
    ends = []
    for ent in entities:
        if ent.kind != "curve":
            continue
        g = ent.geometry
        a, b = (float(x) for x in g.domain)
        got = None if tangents is None else tangents.get(ent.id)
        x0, t0, x1, t1 = got if got is not None else curve_end_tangents(g, point_tol)
        ends.append(End(ent.id, "start", a, _pad(x0), _unit(_pad(t0))))
        ends.append(End(ent.id, "end", b, _pad(x1), _unit(-_pad(t1))))
    return ends


def _cluster(ends: list[End], vertices: Sequence[Vertex] | None, tol: float) -> list[list[End]]:
    """Group coincident ends: the kernel's vertices when given, then merged geometrically."""
    seeds = [[e] for e in ends]
    if vertices is not None:
        index = {(e.entity, e.at): e for e in ends}
        seeds = [[index[m] for m in v.members if m in index] for v in vertices]
        listed = {id(e) for g in seeds for e in g}
        seeds = [g for g in seeds if g] + [[e] for e in ends if id(e) not in listed]
    # Coincident groups merge even when the kernel gave them separate vertices: files written as
    # separate wires still meet physically, and every format must give the same junctions.
    # A seed joins the earliest group whose first point lies within tol (a KD-tree finds the
    # candidates, so this is near-linear rather than a scan of all groups per seed).
    if not seeds:
        return []
    from scipy.spatial import cKDTree

    pts = np.array([s[0].point for s in seeds])
    near = cKDTree(pts).query_ball_point(pts, r=tol)
    group_of: dict[int, int] = {}  # leading seed -> its group
    groups: list[list[End]] = []
    for i, seed in enumerate(seeds):
        leaders = [j for j in near[i] if j < i and j in group_of]
        if leaders:
            groups[group_of[min(leaders)]].extend(seed)
        else:
            group_of[i] = len(groups)
            groups.append(list(seed))
    return groups


class _BoxIndex:
    """The curves' control-point boxes, for "which boxes contain this point" queries.

    Boxes are put in size classes (half-diagonal in ``(2**(k-1), 2**k]``) with a KD-tree of
    their centres each, so a query costs one ball query per class instead of a scan of every
    curve. `curves` maps id -> (curve, box low, box high), in file order.
    """

    def __init__(self, curves: dict[str, Any]) -> None:
        from scipy.spatial import cKDTree

        self.ids = list(curves)
        self.lo = np.array([curves[c][1] for c in self.ids]).reshape(-1, 3)
        self.hi = np.array([curves[c][2] for c in self.ids]).reshape(-1, 3)
        radius = 0.5 * np.linalg.norm(self.hi - self.lo, axis=1)
        size = np.ceil(np.log2(np.maximum(radius, 1e-300)))
        self.classes = []
        for k in np.unique(size):
            idx = np.flatnonzero(size == k)
            centres = 0.5 * (self.lo[idx] + self.hi[idx])
            self.classes.append((2.0 ** k, idx, cKDTree(centres)))

    def containing(self, x: np.ndarray, tol: float) -> list[str]:
        """Ids of the curves whose box padded by `tol` contains `x`, in file order."""
        found: list[int] = []
        for r, idx, tree in self.classes:
            found.extend(idx[tree.query_ball_point(x, r + tol)])
        found.sort()
        return [self.ids[i] for i in found
                if np.all(x >= self.lo[i] - tol) and np.all(x <= self.hi[i] + tol)]


def _interior_hits(group: list[End], curves: dict[str, Any], boxes: _BoxIndex,
                   tol: float) -> list[End]:
    """Interior points of other curves on which an end of this group lies (closest point).

    `curves` maps id -> (curve, box low, box high).
    """
    hits = []
    own = {e.entity for e in group}
    x = group[0].point
    # Convex-hull property: a curve cannot pass within tol of x unless its box does.
    for cid in boxes.containing(x, tol):
        if cid in own:
            continue
        curve = curves[cid][0]
        if not _near_a_span(curve, x, tol):
            continue  # the whole curve's box holds x, but no span's hull comes near it
        u, _, dist = curve.closest_point(x[: curve.dim])
        a, b = (float(v) for v in curve.domain)
        inside = KNOT_TOL * (b - a) < float(u) - a and float(u) < b - KNOT_TOL * (b - a)
        if float(dist) <= tol and inside:
            hits.append(End(cid, "interior", float(u), x, np.zeros(3)))
    return hits


def _near_a_span(curve: Any, x: np.ndarray, tol: float) -> bool:
    """Whether `x` is within `tol` of the box of some knot span's p + 1 control points.

    Each span of a B-spline (rational with positive weights too) lies in the convex hull of
    those points, so a curve that fails this cannot pass within `tol` of `x`: the costly
    closest-point search is skipped (issue 15: it was most of the junction search).
    """
    pts = np.asarray(curve.control_points, dtype=float)
    win = np.lib.stride_tricks.sliding_window_view(pts, int(curve.degree) + 1, axis=0)
    y = x[: pts.shape[1]]
    inside = (y >= win.min(axis=-1) - tol) & (y <= win.max(axis=-1) + tol)
    return bool(inside.all(axis=1).any())


def _box(curve: Any) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box of the control points, padded to 3-D."""
    pts = np.asarray(curve.control_points, dtype=float)
    pts = np.hstack([pts, np.zeros((pts.shape[0], 3 - pts.shape[1]))])
    return pts.min(axis=0), pts.max(axis=0)


def _is_self_seam(group: list[End]) -> bool:
    """Only the start and end of one (closed) curve: its seam, not a junction."""
    return len(group) == 2 and group[0].entity == group[1].entity


def classify(members: list[End]) -> Group:
    """Junction kind of a group of two or more members (rules in the module docstring)."""
    ends = [m for m in members if m.at != "interior"]
    if len(ends) < len(members):
        return Group("T", tuple(members), tuple(ends))
    pairs = {
        (i, j): float(angle_deg(ends[i].away, ends[j].away))
        for i, j in combinations(range(len(ends)), 2)
    }
    collinear = [ij for ij, ang in pairs.items() if ang >= 180.0 - ANGLE_TOL_DEG]
    if len(ends) >= 3 and collinear:
        through = set(collinear[0])
        return Group("T", tuple(members), tuple(e for k, e in enumerate(ends) if k not in through))
    if len(ends) == 2 and collinear:
        return Group("smooth", tuple(members), ())
    theta = min(pairs.values())
    lo, hi = L_RANGE_DEG
    return Group("L" if lo <= theta <= hi else "V", tuple(members), ())


def find_junctions(model: CadModel, point_tol: float, junction_tol: float,
                   tangents: Mapping[str, tuple] | None = None) -> list[Group]:
    """All junctions of a model's curves.

    Parameters
    ----------
    model : CadModel
    point_tol : float
        Control points closer than this coincide (model unit).
    junction_tol : float
        Ends closer than this meet (model unit).
    tangents : mapping, optional
        :func:`~icada.analysis.continuity.curve_end_tangents` of the curves by id, when the
        caller has them (with the same `point_tol`).

    Returns
    -------
    list of Group
        In order of first appearance of their members in the file.
    """
    ends = curve_ends(model.entities, point_tol, tangents)
    curves = {e.id: (e.geometry, *_box(e.geometry)) for e in model.entities if e.kind == "curve"}
    boxes = _BoxIndex(curves)
    out = []
    for group in _cluster(ends, model.vertices, junction_tol):
        if _is_self_seam(group):
            continue
        members = group + _interior_hits(group, curves, boxes, junction_tol)
        if len(members) >= 2:
            out.append(classify(members))
    return out
