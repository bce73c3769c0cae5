"""The native JSON format (docs/json-format.md): exact, human-readable B-spline entities.

Floats are written with Python's shortest round-trip repr, so ``read_json(write_json(m))``
reproduces every number bit for bit.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from icada.geometry.model import CadModel, Entity
from icada.io._atomic import atomic_write_text
from icada.io._build import UNIT_METRES, fail, make_curve, make_surface, unit_metres
from icada.io._json_schema import (
    LIMITS,
    check_spans,
    check_weights,
    loads,
    numbers,
    text_value,
)

__all__ = ["FORMAT_NAME", "SCHEMA_VERSION", "dumps", "model_to_dict", "read_json", "write_json"]

FORMAT_NAME = "icada-cad"
SCHEMA_VERSION = 1
_TOP_KEYS = {"format", "schema_version", "length_unit", "metres_per_unit", "entities"}
_ENTITY_KEYS = {"id", "kind", "degree", "knots", "control_points", "weights", "periodic",
                "declared"}


def _entity_to_dict(entity: Entity) -> dict[str, Any]:
    g = entity.geometry
    surface = entity.kind == "surface"
    knots = [np.asarray(k).tolist() for k in g.knots] if surface else np.asarray(g.knots).tolist()
    return {
        "id": entity.id,
        "kind": entity.kind,
        "degree": [int(d) for d in g.degree] if surface else int(g.degree),
        "knots": knots,
        "control_points": np.asarray(g.control_points).tolist(),
        "weights": None if g.weights is None else np.asarray(g.weights).tolist(),
        "periodic": [bool(b) for b in g.periodic] if surface else bool(g.periodic),
        "declared": dict(entity.declared),
    }


def model_to_dict(model: CadModel) -> dict[str, Any]:
    """The JSON document of `model` as plain Python objects (lists, floats, str)."""
    return {
        "format": FORMAT_NAME,
        "schema_version": SCHEMA_VERSION,
        "length_unit": model.length_unit,
        "metres_per_unit": model.metres_per_unit,
        "entities": [_entity_to_dict(e) for e in model.entities],
    }


def write_json(model: CadModel, path: str | Path) -> Path:
    """Write `model` in the native JSON format, atomically.

    Parameters
    ----------
    model : CadModel
    path : str or Path
        Target file; written to a temporary file first and renamed over the target.

    Returns
    -------
    Path
        The written path.
    """
    return atomic_write_text(Path(path), dumps(model))


def _compact(value: Any) -> str:
    return json.dumps(value, allow_nan=False, separators=(", ", ": "))


def dumps(model: CadModel) -> str:
    """The JSON text of `model`: one key per line, each array on one line (diff-friendly).

    Floats use Python's shortest round-trip repr, so reading the text back is exact.
    """
    doc = model_to_dict(model)
    head = [f" {_compact(k)}: {_compact(v)}" for k, v in doc.items() if k != "entities"]
    ents = []
    for ent in doc["entities"]:
        body = ",\n".join(f"   {_compact(k)}: {_compact(v)}" for k, v in ent.items())
        ents.append("  {\n" + body + "\n  }")
    return "{\n" + ",\n".join(head) + ',\n "entities": [\n' + ",\n".join(ents) + "\n ]\n}\n"


def _entity_from_dict(file: str, index: int, d: Any) -> Entity:
    if not isinstance(d, dict):
        raise fail(file, f"entity {index}", "is not a JSON object")
    eid = text_value(file, f"entity {index}", "id", d.get("id"))
    missing = sorted({"id", "kind", "degree", "knots", "control_points"} - d.keys())
    unknown = sorted(d.keys() - _ENTITY_KEYS)
    if missing or unknown:
        what = f"missing key {missing[0]!r}" if missing else f"unknown key {unknown[0]!r}"
        raise fail(file, eid, what)
    kind = d["kind"]
    if kind == "curve":
        geom = _curve(file, eid, d)
    elif kind == "surface":
        geom = _surface(file, eid, d)
    else:
        raise fail(file, eid, f"'kind' must be 'curve' or 'surface', got {kind!r}")
    declared = d.get("declared", {})
    if not isinstance(declared, dict):
        raise fail(file, eid, "'declared' must be a JSON object")
    return Entity(eid, geom, declared)


def _degree(file: str, eid: str, value: Any, label: str = "") -> int:
    top = int(LIMITS["degree"])
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value) \
            or not 1 <= value <= top:
        raise fail(file, eid, f"{label}degree must be a positive integer <= {top}, got "
                              f"{value!r}")
    return int(value)


def _weights(file: str, eid: str, value: Any, ndim: int) -> np.ndarray | None:
    if value is None:
        return None
    w = numbers(file, eid, "weights", value, ndim)
    check_weights(file, eid, w)
    return w


def _curve(file: str, eid: str, d: dict[str, Any]) -> Any:
    """A curve entity: schema checks of every array, then the validated constructor."""
    p = _degree(file, eid, d["degree"])
    knots = numbers(file, eid, "knots", d["knots"], 1)
    cp = numbers(file, eid, "control_points", d["control_points"], 2)
    w = _weights(file, eid, d.get("weights"), 1)
    check_spans(file, eid, knots)
    return make_curve(file, eid, p, knots, cp, w, _flag(file, eid, d.get("periodic", False)))


def _surface(file: str, eid: str, d: dict[str, Any]) -> Any:
    """A surface entity: schema checks of every array, then the validated constructor."""
    per = d.get("periodic", [False, False])
    if not isinstance(per, list) or len(per) != 2:
        raise fail(file, eid, "'periodic' of a surface must be a list of two booleans")
    degrees = [_degree(file, eid, x, lab)
               for x, lab in zip(_pair(file, eid, d["degree"], "degree"), ("u ", "v "),
                                 strict=True)]
    knots = [numbers(file, eid, "knots", k, 1) for k in _pair(file, eid, d["knots"], "knots")]
    cp = numbers(file, eid, "control_points", d["control_points"], 3)
    w = _weights(file, eid, d.get("weights"), 2)
    for k, lab in zip(knots, ("u ", "v "), strict=True):
        check_spans(file, eid, k, lab)
    return make_surface(file, eid, degrees, knots, cp, w, [_flag(file, eid, b) for b in per])


def _flag(file: str, eid: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise fail(file, eid, f"'periodic' must be true or false, got {value!r}")
    return value


def _pair(file: str, eid: str, value: Any, key: str) -> list[Any]:
    if not isinstance(value, list) or len(value) != 2:
        raise fail(file, eid, f"'{key}' of a surface must be a list of two")
    return value


def _metres_per_unit(file: str, unit: str, mpu: Any) -> float:
    """`metres_per_unit` of the document: required for a unit icada does not know, else optional
    and then it must agree with the unit."""
    if mpu is None:
        return unit_metres(file, unit)
    if not isinstance(mpu, (int, float)) or isinstance(mpu, bool) or not 1e-12 <= mpu <= 1e12:
        raise fail(file, None, f"'metres_per_unit' must be a positive number in [1e-12, 1e12], "
                               f"got {mpu!r}")
    known = UNIT_METRES.get(unit)
    if known is not None and abs(mpu - known) > 1e-12 * known:
        raise fail(file, None, f"'metres_per_unit' {mpu!r} contradicts length_unit {unit!r} "
                               f"({known!r} m)")
    return float(mpu)


def read_json(path: str | Path) -> CadModel:
    """Read a native JSON CAD file.

    Raises
    ------
    CadReadError
        Malformed JSON, wrong format name or schema version, unknown keys, or invalid entities.
    """
    file = str(path)
    if Path(path).stat().st_size > LIMITS["file_bytes"]:
        raise fail(file, None, f"larger than the JSON reader's limit of "
                               f"{LIMITS['file_bytes'] / 1e6:g} MB")
    try:
        doc = loads(file, Path(path).read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise fail(file, None, "not a UTF-8 text file") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        raise fail(file, None, f"not an icada JSON file ('format' must be {FORMAT_NAME!r})")
    if doc.get("schema_version") != SCHEMA_VERSION:
        raise fail(file, None, f"schema_version {doc.get('schema_version')!r} is not supported "
                               f"(expected {SCHEMA_VERSION})")
    unknown = sorted(doc.keys() - _TOP_KEYS)
    if unknown:
        raise fail(file, None, f"unknown key {unknown[0]!r}")
    unit = text_value(file, None, "length_unit", doc.get("length_unit"))
    mpu = _metres_per_unit(file, unit, doc.get("metres_per_unit"))
    ents = doc.get("entities")
    if not isinstance(ents, list):
        raise fail(file, None, "'entities' must be a list")
    if len(ents) > LIMITS["entities"]:
        raise fail(file, None, f"more than {LIMITS['entities']:g} entities")
    entities = tuple(_entity_from_dict(file, i, d) for i, d in enumerate(ents))
    try:
        return CadModel(file, "json", unit, float(mpu), entities)
    except ValueError as exc:
        raise fail(file, None, str(exc)) from None
