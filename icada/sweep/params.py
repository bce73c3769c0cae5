"""Study parameters: ``KEY=VALUES`` specifications and the designs built from them.

A parameter is a dotted path into the scene document (``material.E``, ``geometry.n_elements``,
``loads.tip.value``) and a set of values written as

======================  ===========================================================================
``1e9,2e9,4e9``         a list (numbers, ``true``/``false``, words; ``[0,-5]`` is one array value)
``START:STOP:NUM``      ``NUM`` equally spaced values, both ends included (``numpy.linspace``)
``log:START:STOP:NUM``  ``NUM`` geometrically spaced values (``numpy.geomspace``), ends > 0
======================  ===========================================================================

Ranges whose ends are written as integers give integers when every value is one (``2:8:4`` →
2, 4, 6, 8). Designs: ``grid`` (every combination, the last parameter varying fastest), ``zip``
(the i-th value of every parameter; equal lengths) and ``samples`` (``N`` points of a Latin
hypercube over the ranges, ``START:STOP`` uniform, ``log:START:STOP`` log-uniform, a list picked
uniformly; integer ranges give integers in ``[START, STOP]``).
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from icada.errors import IcadaError

__all__ = ["DESIGNS", "Parameter", "SweepError", "check_key", "design", "parse_vary"]

#: Ways of combining the parameters into runs.
DESIGNS = ("grid", "zip", "samples")

_INT = re.compile(r"^[+-]?\d+$")


class SweepError(IcadaError):
    """A study that cannot be set up (bad ``--vary`` text, unknown key, unequal ``zip`` lengths)."""


@dataclass(frozen=True)
class Parameter:
    """One varied scene key.

    Attributes
    ----------
    key : str
        Dotted path into the scene document, e.g. ``"material.E"``.
    kind : str
        ``"list"``, ``"range"`` (linear) or ``"log"``.
    values : tuple
        The values of a list, or of a range with ``NUM`` (empty for a ``samples`` range).
    bounds : tuple of float
        ``(start, stop)`` of a range (empty for a list).
    integer : bool
        A range written with integer ends (its values are integers where possible).
    """

    key: str
    kind: str
    values: tuple = ()
    bounds: tuple[float, ...] = ()
    integer: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ("list", "range", "log"):
            raise SweepError(f"--vary {self.key}: unknown kind {self.kind!r}")
        parts = self.key.split(".")
        if len(parts) < 2 or not all(parts):
            raise SweepError(f"--vary {self.key}: the key must be a dotted path TABLE.KEY, "
                             "e.g. material.E")
        if self.kind == "list" and not self.values:
            raise SweepError(f"--vary {self.key}: no values")
        if self.kind != "list" and len(self.bounds) != 2:
            raise SweepError(f"--vary {self.key}: a range needs START:STOP")
        if self.kind == "log" and min(self.bounds) <= 0:
            raise SweepError(f"--vary {self.key}: log range ends must be > 0, got {self.bounds}")

    def spec(self) -> str:
        """The values as ``--vary`` text (recorded in the study table's metadata)."""
        if self.kind == "list":
            return ",".join(json.dumps(v) for v in self.values)
        head = "log:" if self.kind == "log" else ""
        num = f":{len(self.values)}" if self.values else ""
        return f"{head}{self.bounds[0]:.17g}:{self.bounds[1]:.17g}{num}"


def _scalar(token: str):
    """A list item: int, float, bool, JSON array or plain word."""
    t = token.strip()
    if _INT.match(t):
        return int(t)
    try:
        return float(t)
    except ValueError:
        pass
    if t in ("true", "false"):
        return t == "true"
    if t.startswith("["):
        try:
            return json.loads(t)
        except json.JSONDecodeError:
            raise SweepError(f"cannot read the array {t!r}") from None
    return t


def _split_list(text: str) -> list[str]:
    """Split at commas outside brackets (``[0,-5],[0,-10]`` is two values)."""
    out, depth, cur = [], 0, []
    for ch in text:
        depth += (ch == "[") - (ch == "]")
        if ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    out.append("".join(cur))
    return [s for s in out if s.strip()]


def _number(key: str, token: str) -> float:
    try:
        x = float(token)
    except ValueError:
        raise SweepError(f"--vary {key}: {token!r} is not a number") from None
    if not math.isfinite(x):
        raise SweepError(f"--vary {key}: {token!r} is not finite")
    return x


def _range(key: str, text: str) -> Parameter:
    log = text.startswith("log:")
    parts = text[4:].split(":") if log else text.split(":")
    if len(parts) not in (2, 3):
        raise SweepError(f"--vary {key}: a range is START:STOP:NUM or log:START:STOP:NUM, "
                         f"got {text!r}")
    a, b = (_number(key, p) for p in parts[:2])
    integer = not log and all(_INT.match(p.strip()) for p in parts[:2])
    values: tuple = ()
    if len(parts) == 3:
        if not _INT.match(parts[2].strip()) or int(parts[2]) < 1:
            raise SweepError(f"--vary {key}: NUM must be an integer >= 1, got {parts[2]!r}")
        n = int(parts[2])
        x = np.geomspace(a, b, n) if log and a > 0 and b > 0 else np.linspace(a, b, n)
        if integer and np.all(x == np.round(x)):
            values = tuple(int(v) for v in np.round(x))
        else:
            values = tuple(float(v) for v in x)
    return Parameter(key, "log" if log else "range", values, (a, b), integer)


def parse_vary(text: str, values=None) -> Parameter:
    """Read one ``KEY=VALUES`` specification (or ``KEY`` with ``values`` given separately).

    Parameters
    ----------
    text : str
        ``"material.E=1e9:1e11:5"``, ``"geometry.n_elements=2,4,8"``, or just the key.
    values : str or sequence, optional
        The values as text (same syntax as after ``=``) or as a Python sequence.

    Returns
    -------
    Parameter

    Raises
    ------
    SweepError
        One line naming the key and what is wrong.
    """
    if values is None:
        if "=" not in text:
            raise SweepError(f"--vary {text!r}: expected KEY=VALUES, e.g. material.E=1e9,2e9")
        key, spec = (s.strip() for s in text.split("=", 1))
    else:
        key, spec = text.strip(), values
    if not isinstance(spec, str):
        items = [v.item() if isinstance(v, np.generic) else v for v in spec]
        return Parameter(key, "list", tuple(items))
    if not spec.strip():
        raise SweepError(f"--vary {key}: no values")
    if ":" in spec and not spec.lstrip().startswith("["):
        return _range(key, spec.strip())
    return Parameter(key, "list", tuple(_scalar(t) for t in _split_list(spec)))


def as_parameters(vary) -> list[Parameter]:
    """Normalise ``vary`` (mapping key → values, or ``KEY=VALUES`` strings) to parameters."""
    if isinstance(vary, str):
        vary = [vary]
    if isinstance(vary, Mapping):
        params = [parse_vary(k, v) for k, v in vary.items()]
    else:
        params = [p if isinstance(p, Parameter) else parse_vary(p) for p in vary]
    if not params:
        raise SweepError("a study needs at least one --vary KEY=VALUES")
    keys = [p.key for p in params]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise SweepError(f"--vary {dup[0]}: given more than once")
    return params


def _sample_column(p: Parameter, u: np.ndarray) -> list:
    """Map uniform samples ``u`` in [0, 1) to the parameter's values."""
    if p.kind == "list":
        return [p.values[i] for i in np.minimum((u * len(p.values)).astype(int), len(p.values) - 1)]
    a, b = p.bounds
    if p.kind == "log":
        return [float(v) for v in np.exp(np.log(a) + u * (np.log(b) - np.log(a)))]
    if p.integer:
        lo, hi = int(min(a, b)), int(max(a, b))
        return [int(v) for v in np.minimum(lo + np.floor(u * (hi - lo + 1)), hi)]
    return [float(v) for v in a + u * (b - a)]


def design(params: Sequence[Parameter], mode: str = "grid", samples: int | None = None,
           seed: int = 0) -> list[dict]:
    """The runs of a study: one ``{key: value}`` dict per run, in run order.

    Parameters
    ----------
    params : sequence of Parameter
    mode : {"grid", "zip", "samples"}
    samples : int, optional
        Number of runs for ``mode="samples"``.
    seed : int
        Seed of the Latin hypercube (the same seed gives the same runs).

    Raises
    ------
    SweepError
        A range without NUM outside ``samples``, unequal ``zip`` lengths, a missing sample count.
    """
    if mode not in DESIGNS:
        raise SweepError(f"design {mode!r} is not one of {', '.join(DESIGNS)}")
    keys = [p.key for p in params]
    if mode == "samples":
        if samples is None or samples < 1:
            raise SweepError(f"--lhs must be an integer >= 1, got {samples}")
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(params), seed=seed).random(samples)  # (samples, n_params)
        cols = [_sample_column(p, u[:, j]) for j, p in enumerate(params)]
        return [dict(zip(keys, row, strict=True)) for row in zip(*cols, strict=True)]
    if samples is not None:
        raise SweepError(f"--lhs needs the 'samples' design, not '{mode}'")
    for p in params:
        if not p.values:
            raise SweepError(f"--vary {p.key}: a range needs NUM (START:STOP:NUM) in a {mode} "
                             "study")
    if mode == "zip":
        n = {len(p.values) for p in params}
        if len(n) > 1:
            sizes = ", ".join(f"{p.key} has {len(p.values)}" for p in params)
            raise SweepError(f"--zip needs equally many values ({sizes})")
        return [dict(zip(keys, row, strict=True))
                for row in zip(*(p.values for p in params), strict=True)]
    return [dict(zip(keys, row, strict=True))
            for row in itertools.product(*(p.values for p in params))]


def check_key(doc: dict, key: str, schema: Mapping[str, Mapping], named: Sequence[str],
              source: str) -> None:
    """Refuse a key that cannot name a scene value, before any run starts.

    A key is accepted if it exists in the document, or if its table exists (or may be added, for
    a fixed table of the schema) and the last part is a key of that table's schema.

    Raises
    ------
    SweepError
        ``<scene>: --vary <key>: ...`` naming the part that is wrong.
    """
    parts = key.split(".")
    node = doc
    for i, part in enumerate(parts):
        if isinstance(node, dict) and part in node:
            node = node[part]
            continue
        table = parts[0]
        if table not in schema:
            raise SweepError(f"{source}: --vary {key}: unknown table [{table}] "
                             f"(tables: {', '.join(schema)})")
        depth = 3 if table in named else 2
        if table in named and i == 1:
            names = ", ".join(doc.get(table, {})) or "none"
            raise SweepError(f"{source}: --vary {key}: the scene has no [{table}.{part}] "
                             f"(it has: {names})")
        if len(parts) != depth or parts[-1] not in schema[table]:
            raise SweepError(f"{source}: --vary {key}: '{parts[-1]}' is not a key of "
                             f"[{'.'.join(parts[:-1])}] (keys: {', '.join(schema[table])})")
        return
    if isinstance(node, dict):
        raise SweepError(f"{source}: --vary {key}: names a whole table, not a value")
