"""The JSON reader's schema checks and limits (issue 15): each hostile document is refused in one
line naming the file, the entity and the key, before any geometry is built."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from icada.errors import CadReadError
from icada.io import read
from icada.io._json_schema import LIMITS

ROOT = Path(__file__).resolve().parents[1]


def _line() -> dict:
    return {"id": "a", "kind": "curve", "degree": 1, "knots": [0, 0, 1, 1],
            "control_points": [[0, 0, 0], [1, 0, 0]], "weights": None}


def _patch() -> dict:
    return {"id": "s", "kind": "surface", "degree": [1, 1], "knots": [[0, 0, 1, 1], [0, 0, 1, 1]],
            "control_points": [[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0]]],
            "weights": [[1, 1], [1, 1]]}


def _text(entity: dict, **top) -> str:
    doc = {"format": "icada-cad", "schema_version": 1, "length_unit": "m", **top,
           "entities": [entity]}
    return json.dumps(doc)


def _with(**changes) -> dict:
    return {**_line(), **changes}


DEEP = 100_000
CASES = {
    "coordinate_1e308": (_text(_with(control_points=[[0, 0, 0], [1e308, 0, 0]])),
                         "a: 'control_points' value 1e+308 exceeds the limit |x| <= 1e+15"),
    "id_with_newline": (_text(_with(id="a\nb")),
                        "entity 0: 'id' 'a\\nb' contains the control character '\\n'"),
    "knot_span_1e-300": (_text(_with(knots=[0, 0, 1e-300, 1e-300], control_points=[[0, 0, 0],
                                                                                  [1, 0, 0]])),
                         "a: knot span 2 is 1e-300, below 1e-10 x max(|knot|, 1)"),
    "deeply_nested": (_text(_with()).replace('"weights": null',
                                             '"weights": ' + "[" * DEEP + "]" * DEEP),
                      "arrays or objects nested deeper than 16 levels"),
    "nested_within_recursion_limit": (_text(_with(declared={"x": [[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]}
                                                    )),
                                      "nested deeper than 16 levels"),
    "degree_infinity": (_text(_with()).replace('"degree": 1', '"degree": Infinity'),
                        "Infinity is not a JSON number (NaN and Infinity are not allowed)"),
    "nan_coordinate": (_text(_with()).replace("[1, 0, 0]", "[NaN, 0, 0]"),
                       "NaN is not a JSON number"),
    "knot_as_string": (_text(_with(knots=[0, 0, "1", 1])),
                       "a: 'knots' holds '1' where a number belongs"),
    "knot_as_bool": (_text(_with(knots=[0, 0, True, 1])),
                     "a: 'knots' holds True where a number belongs"),
    "ragged_weights": (_text({**_patch(), "weights": [[1, 1], [1]]}),
                       "s: 'weights' is ragged: its rows at depth 2 have different lengths"),
    "ragged_control_points": (_text(_with(control_points=[[0, 0, 0], [1, 0]])),
                              "a: 'control_points' is ragged"),
    "degree_26": (_text(_with(degree=26)), "a: degree must be a positive integer <= 25, got 26"),
    "degree_float": (_text(_with(degree=1.5)), "a: degree must be a positive integer"),
    "weight_ratio": (_text(_with(weights=[1e-10, 1e10])),
                     "a: weights range from 1e-10 to 10000000000.0, a ratio above 1e+12"),
    "metres_per_unit_huge": (_text(_line(), metres_per_unit=1e308),
                             "'metres_per_unit' must be a positive number in [1e-12, 1e12]"),
    "unit_with_tab": (_text(_line()).replace('"length_unit": "m"', '"length_unit": "m\\t"'),
                      "'length_unit' 'm\\t' contains the control character"),
    "long_id": (_text(_with(id="x" * 201)), "entity 0: 'id' is longer than 200 characters"),
    "surface_knots_string": (_text({**_patch(), "knots": ["0011", [0, 0, 1, 1]]}),
                             "s: 'knots' must be a list of numbers"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_hostile_document_is_refused_in_one_line(tmp_path, name):
    text, needle = CASES[name]
    path = tmp_path / f"{name}.json"
    path.write_text(text)
    with pytest.raises(CadReadError) as info:
        read(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: ") and "\n" not in msg
    assert needle in msg, msg


def test_values_at_the_limits_are_read_exactly(tmp_path):
    """The limits are inclusive: a coordinate of 1e15 reads, a span of 2e-10 too."""
    ent = _with(degree=1, knots=[0, 0, 2e-10, 1, 1],
                control_points=[[0, 0, 0], [1e15, 0, 0], [-1e15, 2, 0]])
    path = tmp_path / "edge.json"
    path.write_text(_text(ent))
    g = read(path).entities[0].geometry
    assert g.control_points[1, 0] == 1e15 and g.knots[2] == 2e-10


def test_limits_are_documented():
    """docs/json-format.md names every limit with the value the reader uses."""
    doc = (ROOT / "docs" / "json-format.md").read_text().split("## Limits", 1)[1]
    for key, value in LIMITS.items():
        row = re.search(rf"^\| `{key}` \| ([^|]+) \|", doc, re.M)
        assert row is not None, key
        assert float(row.group(1).strip().replace(" ", "").replace("_", "")) == value, key
