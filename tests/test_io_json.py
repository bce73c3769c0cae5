"""The native JSON format: exact round trip, schema checks, and the CadModel container."""

from __future__ import annotations

import json

import numpy as np
import pytest

from icada.errors import CadReadError, GeometryError
from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity, Vertex
from icada.geometry.surface import BSplineSurface
from icada.io import read, write_json
from icada.io.json import FORMAT_NAME, SCHEMA_VERSION, dumps


def _random_model(seed=0):
    rng = np.random.default_rng(seed)
    knots = np.concatenate([[0.0] * 4, np.sort(rng.random(3)), [1.0] * 4])
    curve = BSplineCurve(3, knots, rng.standard_normal((7, 3)) / 3.0, rng.random(7) + 0.1)
    ku, kv = np.array([0, 0, 0.3, 1, 1.0]), np.array([0, 0, 0, 1, 1, 1.0])
    surf = BSplineSurface((1, 2), (ku, kv), rng.standard_normal((3, 3, 3)) * 1e-7)
    plane = BSplineCurve(1, [0, 0, 1, 1.0], [[0.1, 0.2], [0.3, 1 / 3]])
    ents = (Entity("c", curve, {"periodic": False}), Entity("s", surf), Entity("p2", plane))
    return CadModel("x", "json", "mm", 1e-3, ents)


def test_round_trip_is_bit_exact(tmp_path):
    model = _random_model()
    path = write_json(model, tmp_path / "m.json")
    back = read(path)
    assert (back.length_unit, back.metres_per_unit, back.ids) == ("mm", 1e-3, ("c", "s", "p2"))
    for a, b in zip(model.entities, back.entities, strict=True):
        assert a.declared == b.declared
        for key in ("control_points", "weights"):
            x, y = getattr(a.geometry, key), getattr(b.geometry, key)
            assert (x is None and y is None) or np.array_equal(x, y)  # bitwise, not approximately
        ka, kb = (np.atleast_2d(e.geometry.knots) if e.kind == "curve" else e.geometry.knots
                  for e in (a, b))
        assert all(np.array_equal(x, y) for x, y in zip(ka, kb, strict=True))
    assert dumps(back) == path.read_text()  # writing the read model reproduces the text
    assert back.entity("p2").geometry.control_points.shape == (2, 2)  # 2-D points stay 2-D


def test_document_layout(tmp_path):
    doc = json.loads(write_json(_random_model(), tmp_path / "m.json").read_text())
    assert (doc["format"], doc["schema_version"]) == (FORMAT_NAME, SCHEMA_VERSION)
    assert (FORMAT_NAME, SCHEMA_VERSION) == ("icada-cad", 1)
    c, s = doc["entities"][:2]
    assert c["kind"] == "curve" and len(c["knots"]) == 11 and c["degree"] == 3
    assert s["kind"] == "surface" and s["degree"] == [1, 2] and s["periodic"] == [False, False]
    assert s["weights"] is None


def test_write_is_atomic_and_leaves_no_temp_file(tmp_path):
    target = tmp_path / "m.json"
    target.write_text("old")
    write_json(_random_model(), target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]


def _doc(**changes):
    doc = {"format": FORMAT_NAME, "schema_version": 1, "length_unit": "m", "metres_per_unit": 1.0,
           "entities": [{"id": "a", "kind": "curve", "degree": 1, "knots": [0, 0, 1, 1],
                         "control_points": [[0, 0, 0], [1, 0, 0]], "weights": None,
                         "periodic": False}]}
    ent = doc["entities"][0]
    for key, value in changes.items():
        (ent if key in ent or key.startswith("e_") else doc)[key.removeprefix("e_")] = value
    return doc


@pytest.mark.parametrize(("changes", "needle"), [
    ({"schema_version": 2}, "schema_version 2"),
    ({"format": "other"}, "not an icada JSON file"),
    ({"extra": 1}, "unknown key 'extra'"),
    ({"length_unit": "furlong", "metres_per_unit": None}, "unknown length unit 'furlong'"),
    ({"length_unit": "mm"}, "'metres_per_unit' 1.0 contradicts length_unit 'mm'"),
    ({"metres_per_unit": -1.0}, "'metres_per_unit' must be a positive number"),
    ({"kind": "solid"}, "a: 'kind' must be"),
    ({"degree": 0}, "a: degree must be a positive integer"),
    ({"periodic": "yes"}, "a: 'periodic' must be true or false"),
    ({"control_points": [[0, 0, 0], [1, 0, "x"]]}, "a: control points are not"),
    ({"weights": [1.0, 0.0]}, "a: weight 1 is 0.0"),
    ({"knots": [0, 0, 1]}, "a: knot count 3 != control points 2 + degree 1 + 1 = 4"),
    ({"knots": [0, 1, 0.5, 1]}, "a: knots decrease at index 2"),
    ({"e_colour": "red"}, "a: unknown key 'colour'"),
])
def test_malformed_documents(tmp_path, changes, needle):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(_doc(**changes)))
    with pytest.raises(CadReadError) as info:
        read(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and needle in msg and "\n" not in msg


def test_unknown_unit_with_explicit_scale_is_accepted(tmp_path):
    doc = _doc(length_unit="furlong", metres_per_unit=201.168)
    (tmp_path / "f.json").write_text(json.dumps(doc))
    model = read(tmp_path / "f.json")
    assert (model.length_unit, model.metres_per_unit) == ("furlong", 201.168)


def test_duplicate_ids_are_a_read_error(tmp_path):
    doc = _doc()
    doc["entities"].append(dict(doc["entities"][0]))
    (tmp_path / "d.json").write_text(json.dumps(doc))
    with pytest.raises(CadReadError, match="'a' is not unique"):
        read(tmp_path / "d.json")


def test_model_validation_and_lookup():
    line = BSplineCurve(1, [0, 0, 1, 1.0], [[0.0, 0, 0], [3.0, 4.0, 12.0]])
    model = CadModel("f", "json", "m", 1.0, (Entity("a", line),),
                     (Vertex([3, 4, 12], (("a", "end"),)),))
    assert model.diagonal == pytest.approx(13.0, rel=1e-15)  # 3-4-12-13 box
    assert model.entity("a").geometry is line
    with pytest.raises(KeyError, match="no entity 'b'"):
        model.entity("b")
    with pytest.raises(GeometryError, match="metres_per_unit"):
        CadModel("f", "json", "m", 0.0, ())
    with pytest.raises(GeometryError, match="unknown entity 'z'"):
        CadModel("f", "json", "m", 1.0, (Entity("a", line),), (Vertex([0, 0, 0], (("z", "end"),)),))
    with pytest.raises(GeometryError, match="'start' or 'end'"):
        Vertex([0, 0, 0], (("a", "middle"),))
    with pytest.raises(GeometryError, match="3 finite numbers"):
        Vertex([0, 0], (("a", "end"),))
    with pytest.raises(GeometryError, match="non-empty string"):
        Entity("", line)
