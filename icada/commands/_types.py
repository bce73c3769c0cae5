"""argparse types of the commands, with messages a user reads (never an internal function name).

Each raises :class:`argparse.ArgumentTypeError`, whose text argparse prints as is:
``argument --tol: must be a positive number of metres, got '-1'``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = [
    "count_at_least",
    "finite_float",
    "finite_floats",
    "key_value",
    "picture_size",
    "positive_float",
]


def key_value(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` of ``--set``: a dotted scene key and a TOML value (``0.5``, ``true``,
    ``[0.0, -9.81]``, ``"pin"``); a value that is not TOML is taken as a string."""
    import tomllib

    key, sep, value = text.partition("=")
    key = key.strip()
    parts = key.split(".")
    if not sep or not key or not all(p.strip() for p in parts):
        raise argparse.ArgumentTypeError(
            f"must be KEY=VALUE with a dotted scene key (e.g. output.t_end=0.5), got {text!r}"
        )
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    if isinstance(parsed, float) and not math.isfinite(parsed):
        raise argparse.ArgumentTypeError(f"{key}: the value must be finite, got {value!r}")
    return key, parsed


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def finite_float(text: str) -> float:
    """A finite number."""
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def positive_float(unit: str = "") -> Callable[[str], float]:
    """A positive finite number (``unit`` named in the message, e.g. ``"metres"``)."""
    what = f"a positive number of {unit}" if unit else "a positive number"

    def parse(text: str) -> float:
        value = _number(text)
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return value

    return parse


def count_at_least(low: int) -> Callable[[str], int]:
    """An integer ``>= low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}")
        return value

    return parse


def finite_floats(text: str) -> list[float]:
    """Comma-separated finite numbers, at least one."""
    values = [finite_float(v) for v in text.split(",") if v.strip()]
    if not values:
        raise argparse.ArgumentTypeError(f"must be numbers separated by commas, got {text!r}")
    return values


def picture_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` in pixels, each 16 .. 8192."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be WIDTHxHEIGHT in pixels (e.g. 800x500), got "
                                         f"{text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"width and height must be 16 .. 8192 pixels, got "
                                         f"{text!r}")
    return w, h
