"""Faces joined along a shared edge (:attr:`CadModel.edges`) and the continuity across it.

An edge joins two trimmed faces; where it runs along a whole boundary parameter line of each
face's (untrimmed) patch, the continuity across it comes from the two surfaces' cross-boundary
derivatives ``d_A``, ``d_B`` (each pointing into its face) at points along the edge:

- ``C0``: a crease; the angle is ``angle(-d_A, d_B)`` (0 for a smooth sheet), the largest along
  the edge;
- ``G1``: tangent-continuous (angle <= ``ANGLE_TOL_DEG``) with a varying ratio ``|d_B|/|d_A|``;
- ``C1``: tangent-continuous with one ratio along the edge, so that rescaling one face's cross
  parameter makes the joined surface C1 (what a mesh with shared gradients needs);
- ``-``: the edge is not a whole boundary line of both patches (the continuity is not computed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from icada.analysis.continuity import angle_deg
from icada.tolerances import ANGLE_TOL_DEG

if TYPE_CHECKING:
    from icada.geometry.model import CadModel

__all__ = ["FaceJoin", "Side", "boundary_side", "face_joins"]

#: Points along an edge at which the continuity is evaluated.
N_SAMPLES = 9
#: Relative spread of |d_B| / |d_A| along the edge below which the join is C1 (not only G1).
RATIO_TOL = 1e-9


@dataclass(frozen=True)
class Side:
    """Where an edge lies on a face's patch: the boundary line ``param = const``.

    Parameters
    ----------
    direction : int
        The parameter that is constant along the edge: 0 (u) or 1 (v).
    at_end : bool
        True when the constant value is the end of that parameter's domain, else its start.
    """

    direction: int
    at_end: bool


@dataclass(frozen=True)
class FaceJoin:
    """Two faces joined along an edge.

    Parameters
    ----------
    faces, curves : (str, str)
        The face ids and the ids of the edge's curve in each face's trim loop.
    sides : (Side or None, Side or None)
        The boundary line of each patch the edge runs along (None: not a whole boundary line).
    continuity : str
        ``"C0"``, ``"G1"``, ``"C1"`` or ``"-"`` (see the module docstring).
    angle_deg : float
        Largest crease angle along the edge in degrees (0 when not computed).
    """

    faces: tuple[str, str]
    curves: tuple[str, str]
    sides: tuple[Side | None, Side | None]
    continuity: str
    angle_deg: float

    def to_json(self) -> dict[str, Any]:
        """Plain-type form for ``icada inspect --json``."""
        return {"faces": list(self.faces), "curves": list(self.curves),
                "continuity": self.continuity, "angle_deg": self.angle_deg}


def _ends(curve: Any) -> np.ndarray:
    a, b = curve.domain
    return np.asarray(curve.evaluate(np.array([a, b])), dtype=float)


def _iso(surface: Any, side: Side) -> Any:
    """The patch boundary line of `side` (a curve along the other parameter)."""
    lo, hi = surface.domain[side.direction]
    return surface.isocurve(1 - side.direction, hi if side.at_end else lo)


def boundary_side(surface: Any, curve: Any, tol: float) -> Side | None:
    """The whole boundary line of `surface` that `curve` runs along, or None.

    The curve's ends must be the line's ends (either way) and three interior points of the curve
    must lie on the line, all within `tol` (model unit).
    """
    a, b = curve.domain
    frac = np.array([0.25, 0.5, 0.75])
    inner = np.asarray(curve.evaluate(a + (b - a) * frac))
    ends = _ends(curve)
    for direction in (0, 1):
        for at_end in (False, True):
            side = Side(direction, at_end)
            line = _iso(surface, side)
            e = _ends(line)
            if min(np.abs(e - ends).max(), np.abs(e[::-1] - ends).max()) > tol:
                continue
            if _on_line(line, inner, frac, tol) is not None:
                return side
    return None


def _on_line(line: Any, points: np.ndarray, frac: np.ndarray, tol: float) -> np.ndarray | None:
    """Parameters of `points` (k, d) on the curve `line`, or None when one is off it by > tol.

    `frac` (k,) are the points' fractions along their own curve: where the line has the same
    parametrisation (either way) the points are found without a search, else each is projected
    (:meth:`BSplineCurve.closest_point`).
    """
    a, b = line.domain
    for t in (a + (b - a) * frac, b - (b - a) * frac):
        if np.abs(np.asarray(line.evaluate(t)) - points).max() <= tol:
            return t
    found = [line.closest_point(p) for p in points]
    return None if max(f[2] for f in found) > tol else np.array([f[0] for f in found])


def _inward(surface: Any, side: Side, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and cross-boundary derivatives pointing into the patch at the free parameters."""
    lo, hi = surface.domain[side.direction]
    fixed = np.full_like(free, hi if side.at_end else lo)
    u, v = (fixed, free) if side.direction == 0 else (free, fixed)
    d = surface.derivatives(u, v, 1)
    cross = d[1, 0] if side.direction == 0 else d[0, 1]
    return d[0, 0], (-cross if side.at_end else cross)


def _continuity(sa: Any, side_a: Side, sb: Any, side_b: Side, tol: float) -> tuple[str, float]:
    lo, hi = sa.domain[1 - side_a.direction]
    pa, da = _inward(sa, side_a, np.linspace(lo, hi, N_SAMPLES))
    free_b = _on_line(_iso(sb, side_b), pa, np.linspace(0.0, 1.0, N_SAMPLES), tol)
    if free_b is None:  # cannot happen for a boundary line found by boundary_side
        return "-", 0.0
    _, db = _inward(sb, side_b, free_b)
    angle = float(np.max(angle_deg(-da, db)))
    if angle > ANGLE_TOL_DEG:
        return "C0", angle
    ratio = np.linalg.norm(db, axis=1) / np.linalg.norm(da, axis=1)
    spread = float(np.ptp(ratio) / max(float(np.max(ratio)), 1e-300))
    return ("C1" if spread <= RATIO_TOL else "G1"), angle


def face_joins(model: CadModel, tol: float) -> list[FaceJoin]:
    """Every shared edge of `model` with the continuity across it.

    Parameters
    ----------
    model : CadModel
    tol : float
        Point tolerance in the model's unit (edge on a patch boundary line).

    Returns
    -------
    list of FaceJoin
        In the order of ``model.edges``.
    """
    out = []
    faces = {e.id: e for e in model.entities if e.trim is not None}
    for edge in model.edges:
        (fa, ka), (fb, kb) = edge.members
        ea, eb = faces[fa], faces[fb]
        ca, cb = ea.trim[ka], eb.trim[kb]
        sides = (boundary_side(ea.geometry, ca.geometry, tol),
                 boundary_side(eb.geometry, cb.geometry, tol))
        if sides[0] is None or sides[1] is None:
            cont, angle = "-", 0.0
        else:
            cont, angle = _continuity(ea.geometry, sides[0], eb.geometry, sides[1], tol)
        out.append(FaceJoin((fa, fb), (ca.id, cb.id), sides, cont, angle))
    return out
