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
    eid = d.get("id")
    if not isinstance(eid, str) or not eid:
        raise fail(file, f"entity {index}", "'id' must be a non-empty string")
    missing = sorted({"id", "kind", "degree", "knots", "control_points"} - d.keys())
    unknown = sorted(d.keys() - _ENTITY_KEYS)
    if missing or unknown:
        what = f"missing key {missing[0]!r}" if missing else f"unknown key {unknown[0]!r}"
        raise fail(file, eid, what)
    kind = d["kind"]
    if kind == "curve":
        geom = make_curve(file, eid, d["degree"], d["knots"], d["control_points"],
                          d.get("weights"), _flag(file, eid, d.get("periodic", False)))
    elif kind == "surface":
        per = d.get("periodic", [False, False])
        if not isinstance(per, list) or len(per) != 2:
            raise fail(file, eid, "'periodic' of a surface must be a list of two booleans")
        geom = make_surface(file, eid, _pair(file, eid, d["degree"], "degree"),
                            _pair(file, eid, d["knots"], "knots"), d["control_points"],
                            d.get("weights"), [_flag(file, eid, b) for b in per])
    else:
        raise fail(file, eid, f"'kind' must be 'curve' or 'surface', got {kind!r}")
    declared = d.get("declared", {})
    if not isinstance(declared, dict):
        raise fail(file, eid, "'declared' must be a JSON object")
    return Entity(eid, geom, declared)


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
    if not isinstance(mpu, (int, float)) or isinstance(mpu, bool) or not mpu > 0:
        raise fail(file, None, f"'metres_per_unit' must be a positive number, got {mpu!r}")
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
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise fail(file, None, f"not valid JSON (line {exc.lineno}, column {exc.colno}: "
                               f"{exc.msg})") from None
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
    unit = doc.get("length_unit")
    if not isinstance(unit, str):
        raise fail(file, None, "'length_unit' must be a string")
    mpu = _metres_per_unit(file, unit, doc.get("metres_per_unit"))
    ents = doc.get("entities")
    if not isinstance(ents, list):
        raise fail(file, None, "'entities' must be a list")
    entities = tuple(_entity_from_dict(file, i, d) for i, d in enumerate(ents))
    try:
        return CadModel(file, "json", unit, float(mpu), entities)
    except ValueError as exc:
        raise fail(file, None, str(exc)) from None
