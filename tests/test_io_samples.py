"""Every sample file of every format reads back to the definition the generator wrote.

References: the generator's own definitions (samples/make_samples.py) and OpenCascade's evaluator
(for the periodic unwrapping convention). Tolerance 1e-12 m, except the weights of circle.iges
(OpenCascade's IGES writer prints 10 significant digits: 1/sqrt(2) -> 0.7071067812).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from icada.io import read

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"


def _load_generator():
    spec = importlib.util.spec_from_file_location("make_samples", SAMPLES / "make_samples.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


GEN = _load_generator()
DEFS = GEN.definitions()
CASES = [(name, fmt) for name, m in DEFS.items()
         for fmt in (GEN.SURFACE_FORMATS if m.entities[0].kind == "surface" else GEN.CURVE_FORMATS)]
#: what the kernels change on import and the readers record in Entity.declared
DECLARED = {("circle", "step"): {"periodic": False}, ("belt", "dxf"): {"closed": True}}
UNITS = {"m": 1.0, "mm": 1e-3}


def _flat(x):
    return np.concatenate([np.ravel(a) for a in x]) if isinstance(x, tuple) else np.ravel(x)


def _assert_same(model, ref, name, fmt, scale=1.0):
    assert len(model.entities) == len(ref.entities)
    wtol = 1e-9 if (name, fmt) == ("circle", "iges") else 1e-12
    for got, want in zip(model.entities, ref.entities, strict=True):
        g, w = got.geometry, want.geometry
        assert got.kind == want.kind
        assert np.array_equal(np.atleast_1d(g.degree), np.atleast_1d(w.degree))
        assert np.array_equal(np.atleast_1d(g.periodic), np.atleast_1d(w.periodic))
        kg, kw = _flat(g.knots), _flat(w.knots)
        assert kg.shape == kw.shape
        np.testing.assert_allclose(kg, kw, rtol=0, atol=1e-12)
        assert g.control_points.shape[:-1] == w.control_points.shape[:-1]
        cp = np.asarray(w.control_points)
        cp = np.concatenate([cp, np.zeros(cp.shape[:-1] + (3 - cp.shape[-1],))], axis=-1)
        np.testing.assert_allclose(np.asarray(g.control_points) * scale, cp, rtol=0, atol=1e-12)
        assert (g.weights is None) == (w.weights is None)
        if w.weights is not None:
            np.testing.assert_allclose(g.weights, w.weights, rtol=wtol, atol=0)
        assert got.declared == DECLARED.get((name, fmt), {})


def _check_file(path: Path, name: str, fmt: str) -> None:
    model = read(path)
    ref = DEFS[name]
    assert model.format == fmt
    assert (model.length_unit, model.metres_per_unit) == ("m", 1.0)  # BREP: no unit, read as m
    _assert_same(model, ref, name, fmt)
    if fmt in ("json", "3dm", "step"):
        assert model.ids == ref.ids  # names survive (STEP: product names); others: file order
    if fmt in ("json", "3dm", "dxf", "iges"):
        assert model.vertices is None
    else:
        assert model.vertices is not None


@pytest.mark.parametrize(("name", "fmt"), CASES)
def test_committed_sample_reads_back(name, fmt):
    _check_file(SAMPLES / f"{name}.{fmt}", name, fmt)


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("samples")
    paths = GEN.generate(out)
    return out, paths


def test_generator_writes_every_format(regenerated):
    out, paths = regenerated
    n_trimmed = len(GEN.trimmed()) * len(GEN.TRIMMED_FORMATS)
    assert len(paths) == len(CASES) + 1 + n_trimmed  # + chain_mm.step + the trimmed sheets
    suffixes = {".step", ".iges", ".brep", ".3dm", ".dxf", ".json"}
    committed = {p.name for p in SAMPLES.iterdir() if p.is_file() and p.suffix in suffixes}
    assert {p.name for p in paths} == committed


@pytest.mark.parametrize(("name", "fmt"), CASES)
def test_regenerated_sample_reads_back(regenerated, name, fmt):
    _check_file(regenerated[0] / f"{name}.{fmt}", name, fmt)


def test_step_in_millimetres_keeps_file_unit():
    model = read(SAMPLES / "chain_mm.step")
    assert (model.length_unit, model.metres_per_unit) == ("mm", 1e-3)
    # coordinates stay in mm as written (0.45 m -> 450 mm), metres via metres_per_unit
    assert model.entities[0].geometry.control_points[-1, 0] == pytest.approx(450.0, abs=1e-9)
    _assert_same(model, DEFS["chain"], "chain", "step", scale=1e-3)
    assert model.diagonal_m == pytest.approx(np.hypot(0.45, 0.15), rel=1e-14)


def test_brep_topology_shared_vertex_of_t_frame():
    model = read(SAMPLES / "tframe.brep")
    shared = [v for v in model.vertices if len(v.members) > 1]
    assert len(shared) == 1
    np.testing.assert_allclose(shared[0].point, [0.0, 0.0, 0.0], atol=1e-15)
    assert set(shared[0].members) == {("edge1", "end"), ("edge2", "start"), ("edge3", "start")}


@pytest.mark.parametrize("name", ["belt", "circle"])
def test_closed_curves_share_one_vertex(name):
    for fmt in ("brep", "step"):
        model = read(SAMPLES / f"{name}.{fmt}")
        (vertex,) = model.vertices
        eid = name if fmt == "step" else "edge1"
        assert set(vertex.members) == {(eid, "start"), (eid, "end")}


@pytest.mark.parametrize("name", ["belt", "circle", "chain"])
def test_read_curve_evaluates_like_opencascade(name):
    """Our evaluation of the imported (unwrapped/clamped) data equals OCC's own evaluator."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS, TopoDS_Shape

    path = SAMPLES / f"{name}.brep"
    shape = TopoDS_Shape()
    assert BRepTools.Read_s(shape, str(path), BRep_Builder())
    curve = BRep_Tool.Curve_s(TopoDS.Edge(TopExp_Explorer(shape, TopAbs_EDGE).Current()), 0.0, 0.0)
    geom = read(path).entities[0].geometry
    u = np.linspace(*geom.domain, 41)
    occ = np.array([[curve.Value(t).X(), curve.Value(t).Y(), curve.Value(t).Z()] for t in u])
    np.testing.assert_allclose(geom.evaluate(u), occ, rtol=0, atol=1e-14)


def test_circle_samples_lie_on_the_circle():
    """Independent of the generator: the imported NURBS circle has radius 0.058 everywhere."""
    for fmt in ("step", "brep", "3dm", "dxf", "json"):
        geom = read(SAMPLES / f"circle.{fmt}").entities[0].geometry
        pts = geom.evaluate(np.linspace(*geom.domain, 101))
        np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), GEN.PULLEY_RADIUS, atol=1e-12)
