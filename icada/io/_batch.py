"""Many curves read by a kernel child, sent back as a few flat arrays and validated at once.

A STEP file of 10⁵ small curves spent most of its read in per-curve Python work: a dozen small
numpy calls of :func:`~icada.io._build.make_curve` per curve, then one pickled object per curve
through the pipe of :mod:`icada.io._kernel` (issue 15, ``python benchmarks/io/bench_read_size.py``).
The child now appends the kernel's numbers to plain lists (:class:`CurveBatch`), sends a few
arrays, and the parent checks every curve in one vectorised pass before building the geometry
objects; the first bad curve goes through :func:`~icada.io._build.make_curve` so the message is
the same one-liner as before.
"""

from __future__ import annotations

import dataclasses
import gc
from array import array
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from icada.geometry.model import CadModel, Entity, Vertex
from icada.io._build import _construct, fail, make_curve, shared_edges, unit_metres
from icada.tolerances import POINT_TOL

__all__ = ["CurveBatch", "PackedVertices", "RawModel", "build_model", "check_poles"]


def check_poles(file: str, eid: str, cp: np.ndarray) -> None:
    """Refuse empty, non-finite or all-zero poles: truncated files can come back from the
    kernel with every pole at the origin and no error."""
    if cp.size == 0 or not np.all(np.isfinite(cp)) or not np.any(cp):
        raise fail(file, eid, "control points are missing or all zero (truncated file?)")


def _doubles() -> array:
    return array("d")


def _ints() -> array:
    return array("q")


@dataclass
class CurveBatch:
    """Raw curves in file order: ids, what was declared, and the numbers in flat buffers.

    :meth:`add` takes a curve as the kernel gives it (expanded knots, poles as (x, y, z)
    tuples, weights or None) into ``array`` buffers (8 bytes a number, where Python floats in
    lists took ~5 times that in the child); pickling sends them as numpy arrays;
    :meth:`entities` validates and builds the :class:`~icada.geometry.model.Entity` objects.
    """

    ids: list[str] = field(default_factory=list)
    declared: dict[int, Mapping[str, Any]] = field(default_factory=dict)
    degree: Any = field(default_factory=_ints)
    n_knots: Any = field(default_factory=_ints)
    n_poles: Any = field(default_factory=_ints)
    periodic: Any = field(default_factory=_ints)
    rational: Any = field(default_factory=_ints)
    knots: Any = field(default_factory=_doubles)
    poles: Any = field(default_factory=_doubles)
    weights: Any = field(default_factory=_doubles)

    def add(self, eid: str, degree: int, knots: Sequence[float],
            poles: Sequence[Sequence[float]], weights: Sequence[float] | None,
            periodic: bool, declared: Mapping[str, Any]) -> None:
        """Append one curve (poles (n, 3); weights (n,) or None for a polynomial curve)."""
        if declared:
            self.declared[len(self.ids)] = dict(declared)
        self.ids.append(eid)
        self.degree.append(degree)
        self.n_knots.append(len(knots))
        self.n_poles.append(len(poles))
        self.periodic.append(bool(periodic))
        self.rational.append(weights is not None)
        self.knots.extend(knots)
        for xyz in poles:
            self.poles.extend(xyz)
        self.weights.extend([1.0] * len(poles) if weights is None else weights)

    def __len__(self) -> int:
        return len(self.ids)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle as arrays: a few buffers instead of 10⁶ floats or 10⁵ objects."""
        state = dict(self.__dict__)
        for key, dtype in (("degree", np.int64), ("n_knots", np.int64), ("n_poles", np.int64),
                           ("periodic", bool), ("rational", bool), ("knots", float),
                           ("weights", float)):
            state[key] = np.asarray(state[key], dtype=dtype)
        state["poles"] = np.asarray(state["poles"], dtype=float).reshape(-1, 3)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def _arrays(self) -> CurveBatch:
        return self if isinstance(self.knots, np.ndarray) else _unpickled(self)

    def _bad(self) -> np.ndarray:
        """Per curve: True where a check of :func:`make_curve` / :func:`check_poles` fails."""
        n = len(self.ids)
        kseg = np.repeat(np.arange(n), self.n_knots)
        pseg = np.repeat(np.arange(n), self.n_poles)
        bad = (self.degree < 1) | (self.n_poles == 0)
        bad |= self.n_knots != self.n_poles + self.degree + 1
        nonfinite = ~np.isfinite(self.poles).all(axis=1)
        bad |= np.bincount(pseg, nonfinite, n) > 0
        bad |= np.bincount(pseg, np.abs(self.poles).sum(axis=1), n) == 0.0  # all at the origin
        bad |= np.bincount(kseg, ~np.isfinite(self.knots), n) > 0
        down = np.flatnonzero(np.diff(self.knots) < 0.0)  # within a curve, not across two
        bad[kseg[down[kseg[down] == kseg[down + 1]]]] = True
        w = self.weights
        bad |= np.bincount(pseg, ~(np.isfinite(w) & (w > 0.0)), n) > 0
        return bad

    def entities(self, file: str) -> list[Entity]:
        """The curves as entities, checked as :func:`make_curve` checks one.

        Raises
        ------
        CadReadError
            One line naming the file and the first defective curve.
        """
        from icada.geometry.curve import BSplineCurve

        b = self._arrays()
        if not b.ids:
            return []
        bad = b._bad()
        first = int(np.argmax(bad)) if bad.any() else len(b.ids)
        kcut = np.cumsum(b.n_knots)[:-1]
        pcut = np.cumsum(b.n_poles)[:-1]
        knots, poles = np.split(b.knots, kcut), np.split(b.poles, pcut)
        weights = np.split(b.weights, pcut)
        out = []
        for i, eid in enumerate(b.ids):
            p, cp = int(b.degree[i]), poles[i]
            w = weights[i] if b.rational[i] else None
            if i == first:  # the one-line message of the single-curve path
                check_poles(file, eid, cp)
                geometry = make_curve(file, eid, p, knots[i], cp, w, bool(b.periodic[i]))
            else:  # checked above; the constructor's own checks still name the file
                geometry = _construct(file, eid, BSplineCurve, degree=p, knots=knots[i],
                                      control_points=cp, weights=w,
                                      periodic=bool(b.periodic[i]))
            out.append(Entity(eid, geometry, b.declared.get(i, {})))
        return out


def _unpickled(batch: CurveBatch) -> CurveBatch:
    """A batch still holding its ``array`` buffers (never pickled: no isolation) as numpy
    arrays, as the parent gets it through the pipe."""
    new = CurveBatch.__new__(CurveBatch)
    new.__setstate__(batch.__getstate__())
    return new


@dataclass
class PackedVertices:
    """Shared vertices of free edges: points (n, 3) and the curve ends at each."""

    points: Any = field(default_factory=_doubles)  # x, y, z of each, flat
    members: list[list[tuple[str, str]]] = field(default_factory=list)

    def __getstate__(self) -> dict[str, Any]:
        return {"points": np.asarray(self.points, dtype=float).reshape(-1, 3),
                "members": self.members}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def vertices(self) -> tuple[Vertex, ...]:
        points = np.asarray(self.points, dtype=float).reshape(-1, 3)
        return tuple(Vertex(p, tuple(m)) for p, m in zip(points, self.members, strict=True))


def build_model(file: str, fmt: str, unit: str, entities: Sequence[Entity],
                vertices: tuple[Vertex, ...] | None) -> CadModel:
    """The read model; trim-loop curves two faces share become its edges."""
    if not entities:
        raise fail(file, None, "no B-spline curves or surfaces found (empty, truncated or "
                               "invalid file)")
    model = CadModel(file, fmt, unit, unit_metres(file, unit), tuple(entities), vertices)
    edges = shared_edges(model.entities, POINT_TOL * model.diagonal)
    return dataclasses.replace(model, edges=edges) if edges else model


@dataclass
class RawModel:
    """What a kernel child sends back: free curves as a :class:`CurveBatch`, faces as
    entities (few, each large), the free curves' shared vertices packed."""

    file: str
    fmt: str
    unit: str
    curves: CurveBatch
    faces: tuple[Entity, ...]
    vertices: PackedVertices | None

    def model(self) -> CadModel:
        """Validate the curves and build the :class:`CadModel` (in the parent)."""
        # 10⁵–10⁶ new objects and no reference cycles: the cyclic collector would only rescan
        # the growing heap (15-20 % of this build, issue 15), so it waits until the end.
        enabled = gc.isenabled()
        gc.disable()
        try:
            entities = [*self.curves.entities(self.file), *self.faces]
            vertices = None if self.vertices is None else self.vertices.vertices()
        finally:
            if enabled:
                gc.enable()
        return build_model(self.file, self.fmt, self.unit, entities, vertices)
