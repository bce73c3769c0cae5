"""Writers: arbitrary models (rational curves and surfaces, unclamped, 2-D, millimetres) survive
STEP, IGES, BREP, 3dm and DXF, and the OpenCascade readers print nothing on stdout."""

from __future__ import annotations

import numpy as np
import pytest

from icada.errors import CadReadError
from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity
from icada.geometry.surface import BSplineSurface
from icada.io import read, write_3dm, write_brep, write_dxf, write_iges, write_json, write_step

#: relative precision of the files' number formats: BREP, DXF and JSON are exact (17 digits),
#: 3dm stores w*P (one rounding), OpenCascade prints STEP reals with ~12 and IGES reals with
#: 9-10 significant digits.
PRECISION = {"brep": 0.0, "3dm": 1e-15, "dxf": 0.0, "json": 0.0, "step": 1e-11, "iges": 1e-8}
WRITERS = {"step": write_step, "iges": write_iges, "brep": write_brep, "3dm": write_3dm,
           "json": write_json}


def _model(with_surface=True):
    rng = np.random.default_rng(7)
    knots = np.concatenate([[0.0] * 4, np.sort(rng.random(4)) * 10, [10.0] * 4])
    rational = BSplineCurve(3, knots, rng.standard_normal((8, 3)) * 100, rng.random(8) + 0.2)
    unclamped = BSplineCurve(2, np.arange(9.0), rng.standard_normal((6, 3)) * 50)
    ents = [Entity("rational", rational), Entity("unclamped", unclamped)]
    if with_surface:
        ku, kv = np.array([0, 0, 0, 0, 0.4, 1, 1, 1, 1.0]), np.array([0, 0, 0.5, 1, 1.0])
        surf = BSplineSurface((3, 1), (ku, kv), rng.standard_normal((5, 3, 3)) * 20,
                              rng.random((5, 3)) + 0.5)
        ents.append(Entity("surface", surf))
    return CadModel("random", "json", "mm", 1e-3, tuple(ents))


def _by_kind(model):
    """Curves, then surfaces, each in file order (BREP/IGES list edges before faces)."""
    return sorted(model.entities, key=lambda e: e.kind == "surface")


def _compare(got, want, rtol):
    if got.format == "brep":  # BREP declares no unit: read as metres
        assert (got.length_unit, got.metres_per_unit) == ("m", 1.0)
    else:
        assert (got.length_unit, got.metres_per_unit) == (want.length_unit, want.metres_per_unit)
    for a, b in zip(_by_kind(got), _by_kind(want), strict=True):
        assert a.kind == b.kind
        ga, gb = a.geometry, b.geometry
        assert np.array_equal(np.atleast_1d(ga.degree), np.atleast_1d(gb.degree))
        for ka, kb in zip(*(np.atleast_2d(g.knots) if a.kind == "curve" else g.knots
                            for g in (ga, gb)), strict=True):
            if got.format == "3dm":  # Rhino keeps no end knots: unclamped ends come back clamped
                ka, kb = ka[1:-1], kb[1:-1]
            np.testing.assert_allclose(ka, kb, rtol=rtol, atol=0)
        if a.kind == "curve":  # the end knots do not change the curve on its domain
            u = np.linspace(*gb.domain, 17)
            scale = np.abs(gb.control_points).max()
            np.testing.assert_allclose(ga.evaluate(u), gb.evaluate(u), rtol=0,
                                       atol=max(rtol, 1e-14) * 10 * scale)
        scale = np.abs(gb.control_points).max()
        np.testing.assert_allclose(ga.control_points, gb.control_points, rtol=0,
                                   atol=rtol * scale)
        assert (ga.weights is None) == (gb.weights is None)
        if gb.weights is not None:
            np.testing.assert_allclose(ga.weights, gb.weights, rtol=rtol, atol=0)


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_writer_round_trip(tmp_path, fmt):
    model = _model()
    path = WRITERS[fmt](model, tmp_path / f"m.{fmt}")
    _compare(read(path), model, PRECISION[fmt])
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"m.{fmt}"]  # no temporary left


def test_dxf_round_trip_and_refuses_surfaces(tmp_path):
    _compare(read(write_dxf(_model(False), tmp_path / "c.dxf")), _model(False), 0.0)
    with pytest.raises(CadReadError, match="DXF has no NURBS surfaces"):
        write_dxf(_model(), tmp_path / "s.dxf")
    assert not (tmp_path / "s.dxf").exists()


@pytest.mark.parametrize("fmt", ["step", "iges", "brep"])
def test_opencascade_prints_nothing(tmp_path, capfd, fmt):
    path = WRITERS[fmt](_model(), tmp_path / f"m.{fmt}")
    read(path)
    bad = tmp_path / f"bad.{fmt}"
    bad.write_text(path.read_text()[:300])
    with pytest.raises(CadReadError):
        read(bad)
    out, _ = capfd.readouterr()
    assert out == ""


def _analytic_shape():
    """A full circle of radius 2 about (1, 0, 0) and a line segment, as OpenCascade edges."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pnt
    from OCP.TopoDS import TopoDS_Compound

    builder, compound = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(compound)
    circ = gp_Circ(gp_Ax2(gp_Pnt(1, 0, 0), gp_Dir(0, 0, 1)), 2.0)
    builder.Add(compound, BRepBuilderAPI_MakeEdge(circ).Edge())
    builder.Add(compound, BRepBuilderAPI_MakeEdge(gp_Pnt(0, 0, 5), gp_Pnt(3, 4, 5)).Edge())
    return compound


@pytest.mark.parametrize("fmt", ["brep", "step"])
def test_analytic_curves_become_bsplines_with_declared_type(tmp_path, fmt):
    from OCP.BRepTools import BRepTools
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    path = tmp_path / f"analytic.{fmt}"
    if fmt == "brep":
        BRepTools.Write_s(_analytic_shape(), str(path))
    else:
        writer = STEPControl_Writer()
        Interface_Static.SetCVal_s("write.step.unit", "M")
        Interface_Static.SetCVal_s("xstep.cascade.unit", "M")
        writer.Transfer(_analytic_shape(), STEPControl_AsIs)
        writer.Write(str(path))
    circle, line = read(path).entities
    assert circle.declared["type"] == "circle" and line.declared["type"] == "line"
    g = circle.geometry
    pts = g.evaluate(np.linspace(*g.domain, 50))
    np.testing.assert_allclose(np.hypot(pts[:, 0] - 1.0, pts[:, 1]), 2.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(pts[:, 2], 0.0, atol=1e-15)
    np.testing.assert_allclose(pts[0], pts[-1], atol=1e-12)  # the whole circle
    ends = line.geometry.evaluate(np.array(line.geometry.domain))
    np.testing.assert_allclose(ends, [[0, 0, 5], [3, 4, 5]], atol=1e-12)


def test_3dm_non_nurbs_curves_are_converted(tmp_path):
    import rhino3dm

    doc = rhino3dm.File3dm()
    doc.Settings.ModelUnitSystem = rhino3dm.UnitSystem.Millimeters
    doc.Objects.AddCurve(rhino3dm.LineCurve(rhino3dm.Point3d(0, 0, 0), rhino3dm.Point3d(3, 4, 0)))
    doc.Objects.AddCircle(rhino3dm.Circle(rhino3dm.Point3d(0, 0, 0), 5.0))
    doc.Write(str(tmp_path / "a.3dm"), 7)
    model = read(tmp_path / "a.3dm")
    assert model.length_unit == "mm" and model.ids == ("object0", "object1")
    line, circle = model.entities
    assert line.declared == {"type": "LineCurve"}
    np.testing.assert_allclose(line.geometry.evaluate(np.array(line.geometry.domain)),
                               [[0, 0, 0], [3, 4, 0]], atol=1e-15)
    pts = circle.geometry.evaluate(np.linspace(*circle.geometry.domain, 40))
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 5.0, rtol=1e-14)


@pytest.mark.parametrize(("fmt", "unit", "mpu"), [("dxf", "in", 0.0254), ("dxf", "unitless", 1.0),
                                                  ("3dm", "ft", 0.3048), ("iges", "in", 0.0254),
                                                  ("step", "in", 0.0254), ("json", "yd", 0.9144)])
def test_declared_units(tmp_path, fmt, unit, mpu):
    curve = BSplineCurve(1, [0, 0, 1, 1.0], [[0.0, 0.0, 0.0], [1.5, 2.0, 0.0]])
    model = CadModel("u", "json", unit, mpu, (Entity("c", curve),))
    writer = {"dxf": write_dxf, **WRITERS}[fmt]
    back = read(writer(model, tmp_path / f"u.{fmt}"))
    assert (back.length_unit, back.metres_per_unit) == (unit, mpu)
    # coordinates stay in the file's unit (no conversion to mm by OpenCascade)
    np.testing.assert_allclose(back.entities[0].geometry.control_points[1], [1.5, 2.0, 0.0],
                               rtol=1e-15)
