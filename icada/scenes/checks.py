"""The one validator of scene tables: keys and types against a schema, one line per problem.

Every problem is a :class:`~icada.errors.SceneError` naming the file, the table and the key
(``beam.toml: [material] unknown key 'Young' (did you mean 'E'?)``); :class:`PartCtx` names the
tables of a ``[parts.<name>]`` ``[parts.<name>.<table>]``, so the checks of the first part's
tables serve every part. Used by :mod:`icada.scenes.parse` and the modules it hands tables to.
"""

from __future__ import annotations

import difflib
import math
from pathlib import Path

from icada.errors import SceneError
from icada.scenes.schema import Field

__all__ = ["Ctx", "PartCtx", "check_table", "convert", "is_number", "named", "suggest",
           "typename", "unused"]


class Ctx:
    """Error-message prefix for one file; ``parts`` are the names of its ``[parts.*]``;
    ``meshless`` is set for a scene of rigid bodies only (icada.scenes.bodies_only)."""

    def __init__(self, path: Path, parts: tuple[str, ...] = ()) -> None:
        self.path, self.parts = path, parts
        self.meshless = False

    def error(self, table: str, message: str) -> SceneError:
        where = f" [{table}]" if table else ""
        return SceneError(f"{self.path}:{where} {message}")


class PartCtx(Ctx):
    """The context of one ``[parts.<name>]``: its tables are named ``[parts.<name>.<table>]``,
    so the validators of the top-level tables serve every part."""

    def __init__(self, ctx: Ctx, name: str) -> None:
        super().__init__(ctx.path, ctx.parts)
        self.prefix = f"parts.{name}"

    def error(self, table: str, message: str) -> SceneError:
        return super().error(f"{self.prefix}.{table}" if table else self.prefix, message)


def suggest(key: str, valid) -> str:
    close = difflib.get_close_matches(key, list(valid), n=1, cutoff=0.5)
    if not close:
        close = [v for v in valid if v.lower() == key.lower()]
    return f" (did you mean '{close[0]}'?)" if close else f" (valid keys: {', '.join(valid)})"


def typename(v) -> str:
    return {
        bool: "boolean",
        int: "integer",
        float: "number",
        str: "string",
        list: "array",
        dict: "table",
    }.get(type(v), type(v).__name__)


def is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def convert(ctx: Ctx, table: str, key: str, f: Field, v):
    """Check and normalise one value against its field."""

    def bad(what: str) -> SceneError:
        return ctx.error(table, f"{key} must be {what}, got {typename(v)} {v!r}")

    k = f.kind
    if k in ("number", "positive", "nonnegative"):
        if not is_number(v):
            raise bad("a finite number")
        if (k == "positive" and v <= 0) or (k == "nonnegative" and v < 0):
            raise bad("> 0" if k == "positive" else ">= 0")
        return float(v)
    if k in ("int", "posint"):
        if not isinstance(v, int) or isinstance(v, bool) or (k == "posint" and v < 1):
            raise bad("an integer" + (" >= 1" if k == "posint" else ""))
        return int(v)
    if k == "str":
        if not isinstance(v, str):
            raise bad("a string")
        if f.choices and v not in f.choices:
            close = difflib.get_close_matches(v, f.choices, n=1, cutoff=0.5)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            raise ctx.error(table, f"{key} = {v!r} is not one of {', '.join(f.choices)}{hint}")
        return v
    if k == "bool":
        if not isinstance(v, bool):
            raise bad("true or false")
        return v
    if k in ("vector", "numbers"):
        if not isinstance(v, list) or not all(is_number(x) for x in v) or not v:
            raise bad("an array of numbers")
        if k == "vector" and len(v) not in (2, 3):
            raise bad("an array of 2 or 3 numbers")
        return tuple(float(x) for x in v)
    if k == "ints":
        if not isinstance(v, list) or not all(
            isinstance(x, int) and not isinstance(x, bool) for x in v
        ):
            raise bad("an array of integers")
        return tuple(int(x) for x in v)
    if k == "points":
        if (
            not isinstance(v, list)
            or len(v) < 2
            or not all(isinstance(p, list) and all(is_number(x) for x in p) for p in v)
            or len({len(p) for p in v}) != 1
            or len(v[0]) not in (2, 3)
        ):
            raise bad("an array of at least two [x, y] or [x, y, z] points")
        return tuple(tuple(float(x) for x in p) for p in v)
    if k == "function":
        if is_number(v) or isinstance(v, (str, dict)):
            return v
        raise bad("a number, a function name or an inline function table")
    if k == "marker":  # parsed by icada.scenes.system, which knows the bodies
        if isinstance(v, (str, dict)):
            return v
        raise bad("a body name or a marker table")
    if k == "rate":  # a rotation rate about z (planar) or an angular velocity vector (3-D)
        if is_number(v):
            return float(v)
        if isinstance(v, list) and len(v) == 3 and all(is_number(x) for x in v):
            return tuple(float(x) for x in v)
        raise bad("a number (rad/s about z, planar) or [wx, wy, wz] (rad/s, 3-D)")
    if k == "inertia":  # a planar body's moment or a spatial body's principal moments
        if is_number(v) and v > 0:
            return float(v)
        if isinstance(v, list) and len(v) == 3 and all(is_number(x) and x > 0 for x in v):
            return tuple(float(x) for x in v)
        raise bad("> 0 (planar) or [Jx, Jy, Jz] > 0 (spatial, body axes)")
    if k == "table":
        if not isinstance(v, dict):
            raise bad("a table")
        return v
    if k == "strs":
        if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
            raise bad("an array of names")
        return tuple(v)
    raise AssertionError(f"unknown field kind {k}")  # pragma: no cover - schema bug


def check_table(ctx: Ctx, table: str, data, spec: dict[str, Field]) -> dict:
    """Keys and types of one table; returns the values with defaults filled in."""
    if not isinstance(data, dict):
        raise ctx.error("", f"{table} must be a table, got {typename(data)}")
    for key in data:
        if key not in spec:
            raise ctx.error(table, f"unknown key '{key}'" + suggest(key, spec))
    out = {}
    for key, f in spec.items():
        if key in data:
            out[key] = convert(ctx, table, key, f, data[key])
        elif f.required:
            raise ctx.error(table, f"missing required key '{key}'")
        elif f.default is not None:
            out[key] = f.default
    return out


def unused(ctx: Ctx, table: str, data: dict, allowed, why: str) -> None:
    """Reject keys that were given but mean nothing in this context."""
    extra = [k for k in data if k not in allowed]
    if extra:
        raise ctx.error(table, f"key '{extra[0]}' does not apply {why}")


def named(ctx: Ctx, doc: dict, table: str) -> dict:
    entries = doc.get(table, {})
    if not isinstance(entries, dict):
        raise ctx.error("", f"{table} must be a table of named tables, e.g. [{table}.tip]")
    for name, body in entries.items():
        if not isinstance(body, dict):
            raise ctx.error(
                f"{table}",
                f"'{name}' must be a table [{table}.{name}], got "
                f"{typename(body)} (write [{table}.{name}] with keys below it)",
            )
    return entries
