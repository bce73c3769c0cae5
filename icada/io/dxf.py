"""DXF SPLINE entities through ezdxf: raw knots (not ezdxf's rescaled evaluator), handles as ids.

DXF has no NURBS surfaces. The drawing unit comes from the header variable ``$INSUNITS``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from icada.geometry.model import CadModel, Entity
from icada.io._atomic import atomic_write_with
from icada.io._build import fail, make_curve, unit_metres

__all__ = ["read_dxf", "write_dxf"]

#: $INSUNITS codes -> icada unit symbols (0 = unitless: icada assumes metres).
_INSUNITS = {0: "unitless", 1: "in", 2: "ft", 3: "mi", 4: "mm", 5: "cm", 6: "m", 7: "km", 8: "uin",
             9: "mil", 10: "yd", 13: "um"}
_CODES = {v: k for k, v in _INSUNITS.items()}
_CLOSED, _PERIODIC, _RATIONAL = 1, 2, 4


def _spline(file: str, e: Any) -> Entity:
    eid = str(e.dxf.handle)
    flags = int(e.dxf.get("flags", 0))
    cp = np.array([tuple(v) for v in e.control_points], dtype=float)
    w = np.array(list(e.weights), dtype=float) if len(e.weights) else None
    if w is None and flags & _RATIONAL:
        raise fail(file, eid, "SPLINE is flagged rational but has no weights")
    degree = int(e.dxf.degree)
    geom = make_curve(file, eid, degree, list(e.knots), cp, w, bool(flags & _PERIODIC))
    return Entity(eid, geom, {"closed": bool(flags & _CLOSED)} if flags & _CLOSED else {})


def read_dxf(path: str | Path) -> CadModel:
    """Read the SPLINE entities of a DXF file's modelspace exactly as written.

    Raises
    ------
    CadReadError
        Missing, truncated or malformed file, or an invalid spline.
    """
    import logging

    import ezdxf

    # ezdxf logs each skipped malformed tag; without a handler Python prints them on stderr,
    # around icada's one-line error (the CLI promises exactly one line).
    logging.getLogger("ezdxf").addHandler(logging.NullHandler())
    logging.getLogger("ezdxf").propagate = False
    file = str(path)
    if not Path(path).is_file():
        raise fail(file, None, "no such file")
    try:
        doc = ezdxf.readfile(file)
    except (OSError, UnicodeDecodeError, ezdxf.DXFError) as exc:
        raise fail(file, None, f"not a readable DXF file ({exc})") from None
    except Exception as exc:  # noqa: BLE001 - ezdxf's tag parser raises plain errors on garbage
        raise fail(file, None, f"not a readable DXF file ({type(exc).__name__}: {exc})") from None
    code = int(doc.header.get("$INSUNITS", 0))
    unit = _INSUNITS.get(code)
    if unit is None:
        raise fail(file, None, f"unsupported $INSUNITS {code}")
    entities = tuple(_spline(file, e) for e in doc.modelspace().query("SPLINE"))
    if not entities:
        raise fail(file, None, "no SPLINE entities found")
    try:
        return CadModel(file, "dxf", unit, unit_metres(file, unit), entities)
    except ValueError as exc:
        raise fail(file, None, str(exc)) from None


def write_dxf(model: CadModel, path: str | Path) -> Path:
    """Write the curves of `model` as DXF R2018 SPLINE entities (atomic); surfaces are refused.

    Returns the written path. Handles are assigned by ezdxf, so entity ids are not kept.
    """
    import ezdxf

    if any(e.kind == "surface" for e in model.entities):
        raise fail(str(path), None, "DXF has no NURBS surfaces")
    if model.length_unit not in _CODES:
        raise fail(str(path), None, f"cannot write length unit {model.length_unit!r} to DXF")
    doc = ezdxf.new("R2018")
    doc.header["$INSUNITS"] = _CODES[model.length_unit]
    msp = doc.modelspace()
    for e in model.entities:
        g = e.geometry
        flags = (_PERIODIC if g.periodic else 0) | (_RATIONAL if g.weights is not None else 0)
        flags |= _CLOSED if (g.periodic or e.declared.get("closed")) else 0
        s = msp.add_spline(degree=int(g.degree), dxfattribs={"flags": flags})
        cp = np.asarray(g.control_points, dtype=float)
        s.control_points = [tuple(np.pad(p, (0, 3 - p.size))) for p in cp]
        s.knots = [float(k) for k in g.knots]
        if g.weights is not None:
            s.weights = [float(x) for x in g.weights]
    return atomic_write_with(Path(path), lambda tmp: doc.saveas(tmp))
