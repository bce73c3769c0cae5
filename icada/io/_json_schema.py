"""Schema checks of a parsed native JSON document before anything is built (issue 15).

Types, shapes, finiteness and sizes are checked in plain Python first, so that no numpy call or
geometry constructor ever sees a string where a number belongs, a ragged array, an infinity or a
magnitude whose square overflows; every defect is one line naming the file, entity and key. The
limits are documented in docs/json-format.md.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from icada.io._build import fail
from icada.tolerances import KNOT_TOL

__all__ = ["LIMITS", "check_depth", "check_spans", "check_weights", "loads", "numbers",
           "text_value"]

#: Limits of the JSON reader (docs/json-format.md, "Limits").
LIMITS: dict[str, float] = {
    "file_bytes": 512e6,  # larger documents are refused before parsing
    "depth": 16,  # nesting of arrays/objects (the schema itself needs 6)
    "entities": 100_000,
    "numbers_per_array": 10_000_000,  # knots, control-point coordinates or weights of an entity
    "degree": 25,  # OpenCascade's maximum B-spline degree
    "magnitude": 1e15,  # |coordinate|, |knot| (model units); squares stay far from overflow
    "weight_ratio": 1e12,  # largest / smallest weight of an entity
    "min_span": KNOT_TOL,  # smallest non-zero knot span, relative to max(|knot|, 1)
    "text": 200,  # characters of an id or unit name
}


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number (NaN and Infinity are not allowed)")


def loads(file: str, text: str) -> Any:
    """``json.loads`` refusing NaN/Infinity and too-deep nesting in one line."""
    if len(text) > LIMITS["file_bytes"]:
        raise fail(file, None, f"larger than the JSON reader's limit of "
                               f"{LIMITS['file_bytes'] / 1e6:g} MB")
    try:
        doc = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise fail(file, None, f"not valid JSON (line {exc.lineno}, column {exc.colno}: "
                               f"{exc.msg})") from None
    except ValueError as exc:  # from _no_constant
        raise fail(file, None, str(exc)) from None
    except RecursionError:
        raise fail(file, None, f"arrays or objects nested deeper than {LIMITS['depth']:g} "
                               "levels") from None
    check_depth(file, doc)
    return doc


def check_depth(file: str, doc: Any) -> None:
    """Refuse nesting deeper than ``LIMITS["depth"]`` (iterative: no recursion limit)."""
    level, depth = [doc], 0
    while level:
        level = [y for x in level if isinstance(x, (list, dict))
                 for y in (x.values() if isinstance(x, dict) else x)]
        depth += 1
        if depth > LIMITS["depth"] and level:
            raise fail(file, None, f"arrays or objects nested deeper than {LIMITS['depth']:g} "
                                   "levels")


def text_value(file: str, where: str | None, key: str, value: Any) -> str:
    """A non-empty one-line string of at most ``LIMITS["text"]`` characters."""
    if not isinstance(value, str) or not value:
        raise fail(file, where, f"'{key}' must be a non-empty string")
    if len(value) > LIMITS["text"]:
        raise fail(file, where, f"'{key}' is longer than {LIMITS['text']:g} characters")
    bad = next((c for c in value if ord(c) < 32 or ord(c) == 127), None)
    if bad is not None:
        raise fail(file, where, f"'{key}' {value[:40]!r} contains the control character "
                                f"{bad!r}")
    return value


def _rows(file: str, eid: str, key: str, value: Any, ndim: int) -> tuple[list[Any], list[int]]:
    """Flatten a rectangular `ndim`-deep nested list; the leaves and the shape."""
    level, shape = [value], []
    for d in range(ndim):
        if not all(isinstance(x, list) for x in level):
            what = "a list" if d == 0 else f"a list nested {ndim} deep"
            raise fail(file, eid, f"'{key}' must be {what} of numbers")
        n = len(level[0]) if level else 0
        if any(len(x) != n for x in level):
            raise fail(file, eid, f"'{key}' is ragged: its rows at depth {d + 1} have different "
                                  "lengths")
        shape.append(n)
        level = [y for x in level for y in x]
        if len(level) > LIMITS["numbers_per_array"]:
            raise fail(file, eid, f"'{key}' has more than {LIMITS['numbers_per_array']:g} "
                                  "numbers")
    return level, shape


def numbers(file: str, eid: str, key: str, value: Any, ndim: int,
            limit: float | None = None) -> np.ndarray:
    """A rectangular `ndim`-deep list of finite numbers within ``|x| <= limit`` as floats.

    Parameters
    ----------
    file, eid, key : str
        For messages.
    value : Any
        The parsed JSON value.
    ndim : int
        Required nesting (1 for knots, 2 for curve control points, ...).
    limit : float, optional
        Magnitude limit, default ``LIMITS["magnitude"]``.
    """
    leaves, shape = _rows(file, eid, key, value, ndim)
    top = LIMITS["magnitude"] if limit is None else limit
    for x in leaves:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            what = "control points are not an array of numbers" if key == "control_points" \
                else f"'{key}' holds {x!r} where a number belongs"
            raise fail(file, eid, what)
        if not abs(x) <= top:
            raise fail(file, eid, f"'{key}' value {x!r} exceeds the limit |x| <= {top:g}")
    return np.array(leaves, dtype=float).reshape(shape)


def check_spans(file: str, eid: str, knots: np.ndarray, label: str = "") -> None:
    """Refuse non-zero knot spans below ``LIMITS["min_span"] * max(|knot|, 1)``: such a knot is
    neither distinct nor equal to its neighbour for the geometry (KNOT_TOL), and a tiny domain
    makes derivatives overflow."""
    span = np.diff(knots)
    scale = max(float(np.max(np.abs(knots))) if knots.size else 0.0, 1.0)
    tiny = np.flatnonzero((span > 0) & (span < LIMITS["min_span"] * scale))
    if tiny.size:
        i = int(tiny[0])
        raise fail(file, eid, f"{label}knot span {i + 1} is {float(span[i])!r}, below "
                              f"{LIMITS['min_span']:g} x max(|knot|, 1) (equal knots make a "
                              "multiple knot)")


def check_weights(file: str, eid: str, w: np.ndarray) -> None:
    """Refuse weight ratios above ``LIMITS["weight_ratio"]`` (positivity: make_curve)."""
    if w.size and np.all(w > 0) and w.max() > LIMITS["weight_ratio"] * w.min():
        raise fail(file, eid, f"weights range from {float(w.min())!r} to {float(w.max())!r}, "
                              f"a ratio above {LIMITS['weight_ratio']:g}")
