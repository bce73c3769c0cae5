"""IGES and BREP (and the shared OpenCascade machinery of STEP, see :mod:`icada.io.step`) through
OpenCascade (``OCP``, package cadquery-ocp-novtk 8).

Reading keeps every entity as the file wrote it:

- the length unit is read from the file (STEP ``FileUnits``, IGES global section) and the kernel's
  working unit (``xstep.cascade.unit``) is set to it, so coordinates are not rescaled;
- IGES B-splines are read raw from the file's entities 126/128 (the IGES translator would split
  curves at C0 knots and clamp periodic curves);
- STEP/BREP curves come from the shapes; the STEP translator turns closed clamped curves periodic,
  which is undone (``SetNotPeriodic``) and recorded as ``declared = {"periodic": False}``;
- lines, circles and other analytic types are converted to B-splines, ``declared["type"]`` says so;
- free edges (not bounding a face) become curve entities, faces become surface entities, shared
  TopoDS vertices of free edges become :class:`~icada.geometry.model.Vertex` records.
OpenCascade imports are lazy: ``import icada.io`` stays fast.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from icada.geometry.model import CadModel, Entity
from icada.io._atomic import atomic_write_with
from icada.io._batch import CurveBatch, PackedVertices, RawModel, build_model, check_poles
from icada.io._build import fail, make_curve, make_surface
from icada.io._kernel import run_isolated
from icada.io._precheck import check_brep, check_counts, check_iges, compare_iges
from icada.tolerances import POINT_TOL

__all__ = ["read_iges", "read_brep", "write_iges", "write_brep", "model_shape", "entity_shapes",
           "curve_to_occ",
           "surface_to_occ"]

#: STEP/IGES unit names -> icada unit symbols.
_UNIT_NAMES = {"metre": "m", "millimetre": "mm", "centimetre": "cm", "kilometre": "km",
               "micrometre": "um", "inch": "in", "foot": "ft", "mile": "mi", "m": "m",
               "mm": "mm", "cm": "cm", "km": "km", "in": "in", "inch ": "in", "ft": "ft",
               "mil": "mil", "um": "um", "mi": "mi", "uin": "uin"}
#: icada unit symbols -> OpenCascade's ``xstep.cascade.unit`` / ``write.step.unit`` codes.
_OCC_CODES = {"unitless": "M", "m": "M", "mm": "MM", "cm": "CM", "km": "KM", "um": "UM",
              "in": "INCH", "ft": "FT",
              "mi": "MI", "mil": "MIL", "uin": "UIN"}
#: IGES global-section unit flags (parameter 14) -> icada unit symbols.
_IGES_FLAGS = {1: "in", 2: "mm", 4: "ft", 5: "mi", 6: "m", 7: "km", 8: "mil", 9: "um", 10: "cm",
               11: "uin"}


# --------------------------------------------------------------------------- OCC <-> numpy
def _arr1(cls: Any, values: Any) -> Any:
    a = cls(1, len(values))
    for i, v in enumerate(values, start=1):
        a.SetValue(i, v)
    return a


def _distinct(knots: np.ndarray) -> tuple[list[float], list[int]]:
    """Distinct knots and multiplicities of an expanded, non-decreasing knot vector."""
    u, counts = np.unique(knots, return_counts=True)
    return [float(x) for x in u], [int(c) for c in counts]


def _pnt(p: np.ndarray) -> Any:
    from OCP.gp import gp_Pnt

    return gp_Pnt(*(float(x) for x in np.pad(p, (0, 3 - p.size))))


def curve_to_occ(curve: Any) -> Any:
    """A :class:`BSplineCurve` as a ``Geom_BSplineCurve`` (periodic curves are re-wrapped)."""
    from OCP.collections import Array1_double, Array1_gp_Pnt, Array1_int
    from OCP.Geom import Geom_BSplineCurve

    p, k, w = curve.degree, np.asarray(curve.knots), curve.weights
    cp = np.asarray(curve.control_points)
    if curve.periodic:
        n1 = cp.shape[0] - p  # unique poles; the domain knots carry the periodic pattern
        cp, k = cp[:n1], k[p:cp.shape[0] + 1]
        w = None if w is None else np.asarray(w)[:n1]
    u, m = _distinct(k)
    poles = _arr1(Array1_gp_Pnt, [_pnt(x) for x in cp])
    args = [poles] + ([] if w is None else [_arr1(Array1_double, [float(x) for x in w])])
    return Geom_BSplineCurve(*args, _arr1(Array1_double, u), _arr1(Array1_int, m), p,
                             bool(curve.periodic))


def surface_to_occ(surface: Any) -> Any:
    """A non-periodic :class:`BSplineSurface` as a ``Geom_BSplineSurface``."""
    from OCP.collections import Array1_double, Array1_int, Array2_double, Array2_gp_Pnt
    from OCP.Geom import Geom_BSplineSurface

    cp = np.asarray(surface.control_points)
    nu, nv = cp.shape[:2]
    poles = Array2_gp_Pnt(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, _pnt(cp[i, j]))
    (uk, um), (vk, vm) = (_distinct(np.asarray(k)) for k in surface.knots)
    args: list[Any] = [poles]
    if surface.weights is not None:
        w = np.asarray(surface.weights)
        wa = Array2_double(1, nu, 1, nv)
        for i in range(nu):
            for j in range(nv):
                wa.SetValue(i + 1, j + 1, float(w[i, j]))
        args.append(wa)
    p, q = surface.degree
    return Geom_BSplineSurface(*args, _arr1(Array1_double, uk), _arr1(Array1_double, vk),
                               _arr1(Array1_int, um), _arr1(Array1_int, vm), p, q)


def _xyz(p: Any) -> list[float]:
    return [p.X(), p.Y(), p.Z()]


def _curve_raw(c: Any) -> tuple[int, list[float], list[tuple[float, ...]], list[float] | None,
                                bool]:
    """Degree, expanded knots, poles, weights (None: polynomial) and periodic flag of a
    ``Geom_BSplineCurve`` as plain lists (cheap to gather for 10⁵ curves)."""
    p, n = c.Degree(), c.NbPoles()
    ks = c.KnotSequence()  # periodic curves: the unwrapped sequence of length n + 2p + 1
    knots = [ks.Value(i) for i in range(ks.Lower(), ks.Upper() + 1)]
    idx = list(range(1, n + 1))
    periodic = bool(c.IsPeriodic())
    if periodic:
        idx += idx[:p]  # unwrapped storage repeats the first p poles
    poles = [c.Pole(i).Coord() for i in idx]
    w = [c.Weight(i) for i in idx] if c.IsRational() else None
    return p, knots, poles, w, periodic


def _surface_data(s: Any) -> dict[str, Any]:
    nu, nv = s.NbUPoles(), s.NbVPoles()
    seqs = []
    for ks in (s.UKnotSequence(), s.VKnotSequence()):
        seqs.append(np.array([ks.Value(i) for i in range(ks.Lower(), ks.Upper() + 1)]))
    cp = np.array([[_xyz(s.Pole(i, j)) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
    rational = s.IsURational() or s.IsVRational()
    w = (np.array([[s.Weight(i, j) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
         if rational else None)
    return {"degree": (s.UDegree(), s.VDegree()), "knots": tuple(seqs), "control_points": cp,
            "weights": w, "periodic": (bool(s.IsUPeriodic()), bool(s.IsVPeriodic()))}


# --------------------------------------------------------------------------- shapes -> entities
def _edge_curve(edge: Any) -> tuple[Any, dict[str, Any]]:
    """The edge's 3-D curve as a ``Geom_BSplineCurve`` and what was declared about it."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineCurve, Geom_TrimmedCurve
    from OCP.GeomConvert import GeomConvert

    c = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if c is None:
        return None, {}
    if not edge.Location().IsIdentity():
        c = c.Transformed(edge.Location().Transformation())
    declared: dict[str, Any] = {}
    while isinstance(c, Geom_TrimmedCurve):
        c = c.BasisCurve()
    if not isinstance(c, Geom_BSplineCurve):
        declared["type"] = c.DynamicType().Name().removeprefix("Geom_").lower()
        first, last = BRep_Tool.Range_s(edge)
        c = GeomConvert.CurveToBSplineCurve_s(Geom_TrimmedCurve(c, first, last))
    elif c.IsPeriodic() and c.Multiplicity(c.FirstUKnotIndex()) >= c.Degree():
        # The STEP translator makes closed clamped curves periodic; a seam knot of
        # multiplicity p shows the file wrote a clamped curve: restore it.
        c = c.Copy()  # OCP returns the most derived type
        c.SetNotPeriodic()
        declared["periodic"] = False
    return c, declared


def _edge_raw(c: Any, declared: dict[str, Any]) -> tuple[int, list[float], list[Any],
                                                        list[float] | None, bool]:
    """:func:`_curve_raw` of an edge curve from :func:`_edge_curve`."""
    p, knots, poles, w, periodic = _curve_raw(c)
    if declared.get("periodic") is False:
        # SetNotPeriodic leaves one spare knot outside the seam (multiplicity p there), which
        # does not affect the curve: restore the clamped ends the file wrote.
        a, b = knots[p], knots[-p - 1]
        knots[: p + 1], knots[-p - 1:] = [a] * (p + 1), [b] * (p + 1)
    return p, knots, poles, w, periodic


def _face_surface(face: Any) -> tuple[Any, dict[str, Any]]:
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineSurface, Geom_RectangularTrimmedSurface
    from OCP.GeomConvert import GeomConvert

    s = BRep_Tool.Surface_s(face)
    if not face.Location().IsIdentity():
        s = s.Transformed(face.Location().Transformation())
    declared: dict[str, Any] = {}
    while isinstance(s, Geom_RectangularTrimmedSurface):
        s = s.BasisSurface()
    if not isinstance(s, Geom_BSplineSurface):
        declared["type"] = s.DynamicType().Name().removeprefix("Geom_").lower()
        s = GeomConvert.SurfaceToBSplineSurface_s(s)
    flags = [bool(s.IsUPeriodic()), bool(s.IsVPeriodic())]
    if any(flags):
        # As for curves: the translator's periodic surfaces are written clamped in the file.
        s = s.Copy()
        for per, undo in zip(flags, ("SetUNotPeriodic", "SetVNotPeriodic"), strict=True):
            if per:
                getattr(s, undo)()
        declared["periodic"] = [False, False]
    return s, declared


def _shape_entities(file: str, fmt: str, unit: str, shape: Any, names: Any = None) -> RawModel:
    """Free edges and faces of `shape` with the vertices the free edges share, as the
    :class:`~icada.io._batch.RawModel` a kernel child sends back.

    `names` maps a sub-shape to its name in the file (or None); unnamed entities are
    ``"edge<k>"`` / ``"face<k>"`` with k the index in OpenCascade's shape map (file order).
    """
    names = names or (lambda s: None)
    used: set[str] = set()

    def _id(sub: Any, default: str) -> str:
        name = names(sub)
        eid = name if name and name not in used else default
        used.add(eid)
        return eid

    from OCP.collections import (
        IndexedDataMap_TopoDS_Shape_List_TopoDS_Shape_TopTools_ShapeMapHasher as ShapeListMap,
    )
    from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as ShapeMap
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS

    faces, edge_faces = ShapeMap(), ShapeListMap()
    TopExp.MapShapes_s(shape, TopAbs_FACE, faces)
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, edge_faces)
    vmap = ShapeMap()
    TopExp.MapShapes_s(shape, TopAbs_VERTEX, vmap)
    curves = CurveBatch()
    members: dict[int, list[tuple[str, str]]] = {}
    for i in range(1, edge_faces.Extent() + 1):
        if edge_faces.FindFromIndex(i).Size() > 0:
            continue  # a face boundary, not a free curve
        edge = TopoDS.Edge(edge_faces.FindKey(i))
        c, declared = _edge_curve(edge)
        eid = _id(edge, f"edge{i}")
        if c is None:  # a free edge without a curve: the file lost its geometry
            raise fail(file, eid, "a free edge has no 3-D curve (malformed file)")
        p, knots, poles, w, periodic = _edge_raw(c, declared)
        curves.add(eid, p, knots, poles, w, periodic, declared)
        for end, v in (("start", TopExp.FirstVertex_s(edge, True)),
                       ("end", TopExp.LastVertex_s(edge, True))):
            if not v.IsNull():
                members.setdefault(vmap.FindIndex(v), []).append((eid, end))
    surfaces = []
    for i in range(1, faces.Extent() + 1):
        face = TopoDS.Face(faces.FindKey(i))
        s, declared = _face_surface(face)
        eid = _id(face, f"face{i}")
        data = _surface_data(s)
        check_poles(file, eid, data["control_points"])
        trim = _outer_loop(file, face, edge_faces)
        surfaces.append(Entity(eid, make_surface(file, eid, **data), declared, trim))
    return RawModel(file, fmt, unit, curves, tuple(surfaces), _vertices(vmap, members))


def _outer_loop(file: str, face: Any, edge_faces: Any) -> tuple[Entity, ...] | None:
    """The face's outer wire as curve entities in wire order (ids ``"edge<k>"``, k the edge's
    index in the shape's edge map), each the part of its 3-D curve the edge uses."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools, BRepTools_WireExplorer

    wire = BRepTools.OuterWire_s(face)
    if wire.IsNull():
        return None
    loop = []
    explorer = BRepTools_WireExplorer(wire, face)
    while explorer.More():
        edge = explorer.Current()
        explorer.Next()
        c, declared = _edge_curve(edge)
        if c is None:  # a degenerate edge (a pole of the surface) has no 3-D curve
            continue
        first, last = BRep_Tool.Range_s(edge)
        if not declared and (c.FirstParameter() < first - 1e-12
                             or c.LastParameter() > last + 1e-12):
            c = c.Copy()  # the face uses part of the curve
            c.Segment(first, last)
        eid = f"edge{edge_faces.FindIndex(edge)}"
        p, knots, poles, w, periodic = _edge_raw(c, declared)
        cp = np.array(poles, dtype=float).reshape(-1, 3)
        check_poles(file, eid, cp)
        loop.append(Entity(eid, make_curve(file, eid, p, knots, cp, w, periodic)))
    return tuple(loop) or None


def _vertices(vmap: Any, members: dict[int, list[tuple[str, str]]]) -> PackedVertices:
    from OCP.BRep import BRep_Tool
    from OCP.TopoDS import TopoDS

    keys = sorted(members)
    packed = PackedVertices(members=[members[k] for k in keys])
    for k in keys:
        packed.points.extend(BRep_Tool.Pnt_s(TopoDS.Vertex(vmap.FindKey(k))).Coord())
    return packed


def quiet() -> None:
    """Remove OpenCascade's default message printer (it writes transfer statistics to stdout,
    which would corrupt e.g. ``icada inspect --json`` output). Idempotent."""
    from OCP.Message import Message, Message_PrinterOStream

    Message.DefaultMessenger_s().RemovePrinters(Message_PrinterOStream.get_type_descriptor_s())


@contextlib.contextmanager
def _stdout_silenced() -> Iterator[None]:
    """Send file descriptor 1 to /dev/null: the BREP parser reports errors on std::cout."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def _set_unit(code: str) -> None:
    from OCP.Interface import Interface_Static

    Interface_Static.SetCVal_s("xstep.cascade.unit", code)


def _plain(path: Path) -> str:
    """Check the file exists; return the path text (no kernel import)."""
    if not path.is_file():
        raise fail(str(path), None, "no such file")
    return str(path)


def _exists(path: Path) -> str:
    """Check the file exists and silence OpenCascade before it is used; return the path text."""
    if not path.is_file():
        raise fail(str(path), None, "no such file")
    quiet()
    return str(path)


def _knot_defect(degree: int, n_cp: int, mults: list[int], knots: list[float],
                 label: str = "") -> str | None:
    """What is wrong with one direction's knot data (None: nothing)."""
    if len(mults) != len(knots) or any(m < 1 for m in mults):
        return f"{label}knot multiplicities {mults} do not match knots {knots}"
    if sum(mults) != n_cp + degree + 1:
        return (f"{label}knot count {sum(mults)} != control points {n_cp} + degree "
                f"{degree} + 1 = {n_cp + degree + 1}")
    bad = [i for i in range(1, len(knots)) if knots[i] <= knots[i - 1]]
    if bad:
        i = bad[0]
        return f"{label}knots decrease at index {i} ({knots[i - 1]!r} >= {knots[i]!r})"
    return None


def _values(e: Any, name: str) -> list[Any]:
    """The list attribute `name` of a STEP entity, read through its ``<name>Value`` accessor
    (eight times cheaper than the array's own ``Value``); [] for a null list."""
    a = getattr(e, name)()
    if a is None:
        return []
    get = getattr(e, name + "Value")
    return [get(i) for i in range(a.Lower(), a.Upper() + 1)]


def _spline_defect(e: Any) -> str | None:
    """What is wrong with a raw STEP B-spline entity with knots (None: nothing or not one)."""
    name = type(e).__name__
    if not name.startswith("StepGeom_BSpline") or "WithKnots" not in name:
        return None
    if "Curve" in name:
        what = _knot_defect(e.Degree(), e.NbControlPointsList(),
                            _values(e, "KnotMultiplicities"), _values(e, "Knots"))
    else:
        what = (_knot_defect(e.UDegree(), e.NbControlPointsListI(),
                             _values(e, "UMultiplicities"), _values(e, "UKnots"), "u ")
                or _knot_defect(e.VDegree(), e.NbControlPointsListJ(),
                                _values(e, "VMultiplicities"), _values(e, "VKnots"), "v "))
    if what is None and hasattr(e, "WeightsData"):
        w = np.array(_values(e, "WeightsData") if "Curve" in name else [
            [e.WeightsDataValue(a, b) for b in range(1, e.NbControlPointsListJ() + 1)]
            for a in range(1, e.NbControlPointsListI() + 1)], dtype=float).reshape(-1)
        if np.any(~(w > 0.0)):
            j = int(np.flatnonzero(~(w > 0.0))[0])
            what = f"weight {j} is {float(w[j])!r}, weights must be positive"
    return what


def _check_step_entities(file: str, model: Any) -> None:
    """Validate the raw STEP B-spline entities: OpenCascade drops invalid ones silently.

    Only the B-spline entities are visited (filtered by type in the kernel: wrapping each of
    the file's 10⁶ entities for Python cost 0.1 ms per curve); the message names the entity's
    rank in the data section, searched for only when one is bad.
    """
    from OCP.StepGeom import StepGeom_BSplineCurve, StepGeom_BSplineSurface

    for kind in (StepGeom_BSplineCurve, StepGeom_BSplineSurface):
        it = model.Entities()
        it.SelectType(kind.get_type_descriptor_s(), True)
        it.Start()
        while it.More():
            e = it.Value()
            what = _spline_defect(e)
            if what is not None:
                i = next((k for k in range(1, model.NbEntities() + 1) if model.Value(k) is e), 0)
                raise fail(file, f"B-spline entity {i} of the data section", what)
            it.Next()


def read_brep(path: str | Path) -> CadModel:
    """Read an OpenCascade BREP file. BREP declares no unit; icada's BREP files are written in
    metres, so the model is reported in ``"m"`` (the inspect tests rely on no unit flag here).

    The geometry and vertex records are checked first (:func:`~icada.io._precheck.check_brep`),
    the kernel runs in a child process (:mod:`icada.io._kernel`), and no face may be dropped.
    """
    file = _plain(Path(path))
    counts = check_brep(file)
    model = run_isolated(file, "BREP", _read_brep_kernel).model()
    check_counts(file, counts, model)
    return model


def _read_brep_kernel(file: str) -> RawModel:
    """The kernel part of :func:`read_brep` (runs in the child)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    _exists(Path(file))
    shape = TopoDS_Shape()
    try:
        with _stdout_silenced():
            ok = BRepTools.Read_s(shape, file, BRep_Builder())
    except Exception as exc:  # OCC raises Standard_Failure subclasses on garbage input
        raise fail(file, None, f"not a readable BREP file ({exc})") from None
    if not ok or shape.IsNull():
        raise fail(file, None, "not a readable BREP file (syntax error or truncated)")
    return _shape_entities(file, "brep", "m", shape)


# --------------------------------------------------------------------------- IGES (raw entities)
def _iges_curve(file: str, eid: str, e: Any) -> Entity:
    p, n = e.Degree(), e.UpperIndex()
    knots = np.array([e.Knot(i) for i in range(-p, n + 2)])
    cp = np.array([_xyz(e.Pole(i)) for i in range(n + 1)])
    check_poles(file, eid, cp)
    w = None if e.IsPolynomial() else np.array([e.Weight(i) for i in range(n + 1)])
    return Entity(eid, make_curve(file, eid, p, knots, cp, w, bool(e.IsPeriodic())))


def _iges_surface(file: str, eid: str, e: Any, trim: tuple[Entity, ...] | None = None) -> Entity:
    p, q, nu, nv = e.DegreeU(), e.DegreeV(), e.UpperIndexU(), e.UpperIndexV()
    ku = np.array([e.KnotU(i) for i in range(-p, nu + 2)])
    kv = np.array([e.KnotV(i) for i in range(-q, nv + 2)])
    cp = np.array([[_xyz(e.Pole(i, j)) for j in range(nv + 1)] for i in range(nu + 1)])
    check_poles(file, eid, cp)
    w = None if e.IsPolynomial() else np.array(
        [[e.Weight(i, j) for j in range(nv + 1)] for i in range(nu + 1)])
    per = (bool(e.IsPeriodicU()), bool(e.IsPeriodicV()))
    return Entity(eid, make_surface(file, eid, (p, q), (ku, kv), cp, w, per), trim=trim)


def _iges_members(curve: Any) -> list[Any]:
    """The curves of a composite curve (102), flattened; a single curve alone."""
    from OCP.IGESGeom import IGESGeom_CompositeCurve

    if curve is None:  # a null pointer (142 without a 3-D or parameter curve)
        return []
    if isinstance(curve, IGESGeom_CompositeCurve):
        return [c for k in range(1, curve.NbCurves() + 1) for c in _iges_members(curve.Curve(k))]
    return [curve]


def _iges_trims(file: str, model: Any) -> tuple[dict[int, tuple[Entity, ...]], set[int]]:
    """Outer loops of the trimmed surfaces (144 -> 142): surface DE number -> loop curves (their
    3-D B-spline 126 and line 110 curves), and the DE numbers of every curve a 142 uses (these
    are parts of a face, not curve entities)."""
    from OCP.IGESGeom import IGESGeom_BSplineCurve, IGESGeom_Line, IGESGeom_TrimmedSurface

    loops: dict[int, tuple[Entity, ...]] = {}
    used: set[int] = set()
    for i in range(1, model.NbEntities() + 1):
        ent = model.Entity(i)
        if not isinstance(ent, IGESGeom_TrimmedSurface):
            continue
        contours = [ent.OuterContour()] if ent.HasOuterContour() else []
        contours += [ent.InnerContour(k) for k in range(1, ent.NbInnerContours() + 1)]
        for k, cos in enumerate(contours):
            if cos is None:  # a null pointer in the 144: nothing to trim with
                continue
            used.update(model.DNum(c) for c in _iges_members(cos.CurveUV()))
            loop = []
            for c in _iges_members(cos.Curve3D()):
                de = model.DNum(c)
                used.add(de)
                if isinstance(c, IGESGeom_BSplineCurve):
                    loop.append(_iges_curve(file, f"DE{de}", c))
                elif isinstance(c, IGESGeom_Line):
                    ends = np.array([_xyz(c.StartPoint()), _xyz(c.EndPoint())])
                    loop.append(Entity(f"DE{de}", make_curve(file, f"DE{de}", 1, [0, 0, 1, 1],
                                                             ends), {"type": "line"}))
            outer = k == 0 and ent.HasOuterContour()  # inner loops (holes) are not kept
            if outer and loop and ent.Surface() is not None:
                loops[model.DNum(ent.Surface())] = tuple(loop)
    return loops, used


def read_iges(path: str | Path) -> CadModel:
    """Read the B-spline entities (types 126 and 128) of an IGES file exactly as written.

    Entity ids are ``"DE<n>"`` with the directory-entry sequence number of the entity. IGES
    carries no shared topology for loose curves, so ``vertices`` is None. A trimmed surface
    (144) is its 128 surface with the 3-D curves of its outer boundary (142) as
    :attr:`~icada.geometry.model.Entity.trim`; the boundary curves (3-D and parameter space) are
    not curve entities, and boundary curves two faces share are the model's ``edges``. The
    file's records are checked first (:func:`~icada.io._precheck.check_iges`), the kernel runs in
    a child process (:mod:`icada.io._kernel`), and its result must match the file's B-spline
    records: every 126/128 entity is returned, in a trim loop or used by a trimmed face, with
    the numbers the file wrote.

    Raises
    ------
    CadReadError
        Malformed records, a kernel crash or hang, or a kernel result that differs from them.
    """
    file = _plain(Path(path))
    counts = check_iges(file)
    model, skipped = run_isolated(file, "IGES", _read_iges_kernel)
    compare_iges(file, counts.iges, model)
    missing = sorted(set(counts.iges) - {int(e.id[2:]) for e in model.entities} - set(skipped))
    if missing:
        raise fail(file, f"DE{missing[0]}", "the CAD kernel dropped this B-spline entity")
    return model


def _read_iges_kernel(file: str) -> tuple[CadModel, list[int]]:
    """The kernel part of :func:`read_iges` (runs in the child): the model and the DE numbers
    of the curves trimmed faces use (their 3-D B-splines are in the faces' trim loops)."""
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.IGESControl import IGESControl_Reader
    from OCP.IGESGeom import IGESGeom_BSplineCurve, IGESGeom_BSplineSurface
    from OCP.Interface import Interface_Static

    _exists(Path(file))
    reader = IGESControl_Reader()
    Interface_Static.SetIVal_s("read.iges.bspline.continuity", 0)
    try:
        status = reader.ReadFile(file)
    except Exception as exc:  # noqa: BLE001 - OCC raises Standard_Failure on garbage
        raise fail(file, None, f"not a readable IGES file ({exc})") from None
    if status != IFSelect_RetDone:
        raise fail(file, None, "not a readable IGES file (syntax error or truncated)")
    model = reader.IGESModel()
    flag = model.GlobalSection().UnitFlag()
    unit = _IGES_FLAGS.get(flag)
    if unit is None:
        raise fail(file, None, f"unsupported IGES unit flag {flag}")
    loops, skipped = _iges_trims(file, model)
    entities = []
    for i in range(1, model.NbEntities() + 1):
        ent = model.Entity(i)
        eid = f"DE{2 * i - 1}"
        if isinstance(ent, IGESGeom_BSplineCurve) and 2 * i - 1 not in skipped:
            entities.append(_iges_curve(file, eid, ent))
        elif isinstance(ent, IGESGeom_BSplineSurface):
            entities.append(_iges_surface(file, eid, ent, loops.get(2 * i - 1)))
    return build_model(file, "iges", unit, entities, None), skipped


# --------------------------------------------------------------------------- writers
def entity_shapes(model: CadModel) -> list[Any]:
    """One OpenCascade shape per entity, in order: an edge per curve (edges share the model's
    vertices) and a face per surface (bounded by its trim loop, if it has one)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex

    ends: dict[tuple[str, str], Any] = {}
    for vertex in model.vertices or ():
        v = BRepBuilderAPI_MakeVertex(_pnt(vertex.point)).Vertex()
        ends.update({m: v for m in vertex.members})
    shapes = []
    for e in model.entities:
        if e.kind == "surface" and e.trim is not None:
            shapes.append(_trimmed_face(model.file, e))
        elif e.kind == "surface":
            shapes.append(BRepBuilderAPI_MakeFace(surface_to_occ(e.geometry), 1e-9).Face())
        else:
            c = curve_to_occ(e.geometry)
            shapes.append(_edge(c, ends.get((e.id, "start")), ends.get((e.id, "end"))))
    return shapes


def _trimmed_face(file: str, entity: Entity) -> Any:
    """The face of `entity`'s surface bounded by its trim loop: curve ends that coincide share
    a vertex (curves may run either way); OpenCascade's face fixer adds the parameter-space
    curves."""
    from OCP.BRepBuilderAPI import (
        BRepBuilderAPI_MakeFace,
        BRepBuilderAPI_MakeVertex,
        BRepBuilderAPI_MakeWire,
    )
    from OCP.ShapeFix import ShapeFix_Face

    curves = [curve_to_occ(c.geometry) for c in entity.trim or ()]
    scale = max((c.StartPoint().Distance(c.EndPoint()) for c in curves), default=1.0)
    points: list[Any] = []
    vertices: list[Any] = []

    def vertex(p: Any) -> Any:
        for q, v in zip(points, vertices, strict=True):
            if p.Distance(q) <= POINT_TOL * max(scale, 1e-300):
                return v
        points.append(p)
        vertices.append(BRepBuilderAPI_MakeVertex(p).Vertex())
        return vertices[-1]

    wire = BRepBuilderAPI_MakeWire()
    for c in curves:
        wire.Add(_edge(c, vertex(c.StartPoint()), vertex(c.EndPoint())))
    if not wire.IsDone():
        raise fail(file, entity.id, "the trim loop is not a closed chain of curves")
    mk = BRepBuilderAPI_MakeFace(surface_to_occ(entity.geometry), wire.Wire(), True)
    if not mk.IsDone():
        raise fail(file, entity.id, "OpenCascade could not bound the surface by its trim loop")
    fix = ShapeFix_Face(mk.Face())
    fix.Perform()
    return fix.Face()


def model_shape(model: CadModel) -> Any:
    """A ``TopoDS_Compound`` of :func:`entity_shapes`."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    builder, compound = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(compound)
    for shape in entity_shapes(model):
        builder.Add(compound, shape)
    return compound


def _edge(c: Any, a: Any, b: Any) -> Any:
    """An edge on the whole curve `c` between vertices `a` and `b` (made when None); a closed
    curve gets one vertex at both ends, as OpenCascade requires."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeVertex

    closed = c.StartPoint().Distance(c.EndPoint()) <= 1e-12 * max(1.0, c.StartPoint().Distance(
        c.Pole(1 + c.NbPoles() // 2)))
    a = a if a is not None else (b if closed and b is not None else
                                 BRepBuilderAPI_MakeVertex(c.StartPoint()).Vertex())
    b = a if closed else (b if b is not None else BRepBuilderAPI_MakeVertex(c.EndPoint()).Vertex())
    mk = BRepBuilderAPI_MakeEdge(c, a, b, c.FirstParameter(), c.LastParameter())
    if not mk.IsDone():
        raise fail("", None, "OpenCascade could not make an edge of a curve")
    return mk.Edge()


def _code(model: CadModel) -> str:
    quiet()  # every writer starts here
    try:
        return _OCC_CODES[model.length_unit]
    except KeyError:
        raise fail(model.file, None, f"cannot write length unit {model.length_unit!r}") from None


def write_iges(model: CadModel, path: str | Path) -> Path:
    """Write `model` as an IGES 5.3 file (entities 126/128) in the model's length unit (atomic)."""
    code, shape = _code(model), model_shape(model)

    def _write(tmp: Path) -> None:
        from OCP.IGESControl import IGESControl_Writer

        writer = IGESControl_Writer(code, 0)
        section = writer.Model().GlobalSection()
        # The shape's coordinates are in the model unit (cascade unit = mm per model unit), so
        # the writer does not rescale them.
        section.SetCascadeUnit(model.metres_per_unit * 1000.0)
        writer.Model().SetGlobalSection(section)
        writer.AddShape(shape)
        writer.ComputeModel()
        if not writer.Write(str(tmp)):
            raise fail(str(path), None, "OpenCascade could not write the IGES file")

    return atomic_write_with(Path(path), _write)


def write_brep(model: CadModel, path: str | Path) -> Path:
    """Write `model` as an OpenCascade BREP file (no unit; coordinates as stored) (atomic)."""
    from OCP.BRepTools import BRepTools

    shape = model_shape(model)
    return atomic_write_with(Path(path), lambda tmp: BRepTools.Write_s(shape, str(tmp)))
