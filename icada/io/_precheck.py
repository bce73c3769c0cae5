"""Checks of STEP, IGES and BREP text before the CAD kernel sees it, and of what it returns.

OpenCascade crashes, hangs or silently misreads on defects that a plain reading of the file's
records finds (issue 15): counts that do not fit the record, unknown entity types, index ranges,
duplicate ids, references that loop. Each ``check_*`` function reads the file independently of
the kernel, refuses such defects with one line, and returns what the file's own records say
(entity counts, IGES B-spline data) so that :func:`compare_iges` and :func:`check_counts` can
refuse a kernel result that dropped or changed an entity.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from icada.io._build import fail

__all__ = ["FileCounts", "IgesRecord", "check_brep", "check_counts", "check_iges", "check_step",
           "compare_iges"]

#: Largest B-spline degree the kernel supports (Geom_BSplineCurve::MaxDegree()).
MAX_DEGREE = 25


@dataclass
class IgesRecord:
    """An IGES B-spline entity (126 or 128) as its parameter record writes it."""

    etype: int
    degree: tuple[int, ...]
    knots: tuple[np.ndarray, ...]
    poles: np.ndarray
    weights: np.ndarray | None


@dataclass
class FileCounts:
    """What the file's records hold: free curves and faces (at least), IGES B-spline records."""

    curves: int = 0
    surfaces: int = 0
    iges: dict[int, IgesRecord] = field(default_factory=dict)


def check_counts(file: str, counts: FileCounts, model: Any) -> None:
    """Refuse a kernel result with fewer curves or surfaces than the file's records hold."""
    got = {"curve": 0, "surface": 0}
    for e in model.entities:
        got[e.kind] += 1
    for kind, want in (("curve", counts.curves), ("surface", counts.surfaces)):
        if got[kind] < want:
            raise fail(file, None, f"the CAD kernel returned {got[kind]} {kind}(s) but the file's "
                                   f"records hold {want}: an entity was dropped (malformed?)")


# --------------------------------------------------------------------------- STEP
_STRING = re.compile(rb"'(?:[^']|'')*'")
_TYPE = re.compile(rb"#\d+\s*=\s*([A-Za-z0-9_]*)")
_COMMENT = re.compile(rb"/\*.*?\*/", re.S)
_CURVE_TYPES = ("B_SPLINE_CURVE", "BEZIER_CURVE", "TRIMMED_CURVE", "LINE", "CIRCLE", "ELLIPSE",
                "POLYLINE", "PARABOLA", "HYPERBOLA", "COMPOSITE_CURVE", "OFFSET_CURVE_3D")
_DIGITS = 18  # longest entity id read (int64)


@dataclass
class _StepGraph:
    """The data section as arrays: ids and type names of the instances in file order, where
    each starts in `body`, and the references as (source index, target id) pairs."""

    body: bytes
    ids: np.ndarray
    types: list[str]
    starts: np.ndarray
    src: np.ndarray
    dst: np.ndarray


def _at(b: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``b[idx]`` with 0 past the end of `b`."""
    out = b[np.minimum(idx, b.size - 1)]
    out[idx >= b.size] = 0
    return out


def _hash_tokens(b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every ``#<digits>`` of the byte array: position, number, and whether ``=`` follows
    (a definition rather than a reference); numpy only, so 200 MB take about a second.

    One pass per digit position over the tokens, stopping when no id is that long: a few
    arrays of one number per token, where a (tokens × 18 digits) table of int64 took 15 times
    the file's size in memory (issue 15).
    """
    pos = np.flatnonzero(b == ord("#"))
    value = np.zeros(pos.size, np.int64)
    length = np.zeros(pos.size, np.int64)
    alive = np.ones(pos.size, bool)
    for j in range(_DIGITS):
        c = _at(b, pos + 1 + j)
        alive &= (c >= ord("0")) & (c <= ord("9"))
        if not alive.any():
            break
        value[alive] = value[alive] * 10 + (c[alive] - ord("0"))
        length += alive
    after = pos + 1 + length
    blanks = np.frombuffer(b" \t\r\n", np.uint8)
    for _ in range(8):  # skip blanks between the id and a '='
        blank = np.isin(_at(b, after), blanks)
        if not blank.any():
            break
        after = after + blank
    ok = length > 0
    return pos[ok], value[ok], (_at(b, after) == ord("="))[ok]


def _step_graph(file: str) -> _StepGraph:
    """Read the file and parse its data section into arrays (linear in the file size; at most
    about three times the file in memory: the text is dropped once the strings are blanked)."""
    try:
        text = Path(file).read_bytes()
    except OSError as exc:
        raise fail(file, None, f"cannot read the file ({exc.strerror})") from None
    start, end = text.find(b"DATA;"), text.rfind(b"ENDSEC;")
    if start < 0 or end < start:
        raise fail(file, None, "not a readable STEP file (no DATA section; truncated?)")
    body: bytes | memoryview = memoryview(text)[start + 5:end]  # no copy
    if text.find(b"/*", start + 5, end) >= 0:  # comments may hold anything
        body = _COMMENT.sub(b" ", body)
    body = _STRING.sub(b"''", body)  # strings may hold '#', '=' or ';'
    del text
    b = np.frombuffer(body, np.uint8)
    semis = np.flatnonzero(b == ord(";"))
    pos, value, is_def = _hash_tokens(b)
    stmt = np.searchsorted(semis, pos)  # the statement each token is in
    if not np.array_equal(stmt[is_def], np.arange(semis.size)):
        raise fail(file, None, "not a readable STEP file (every statement must be one "
                               "'#id = ...;')")
    types = [t.decode("ascii").upper() for t in _TYPE.findall(body)]
    if len(types) != semis.size:
        raise fail(file, None, "not a readable STEP file (every statement must be one "
                               "'#id = ...;')")
    return _StepGraph(body, value[is_def], types, pos[is_def], stmt[~is_def], value[~is_def])


def _check_ids(file: str, g: _StepGraph) -> np.ndarray:
    """Refuse duplicate ids and references to undefined ids; return reference targets as
    instance indices."""
    order = np.argsort(g.ids, kind="stable")
    sid = g.ids[order]
    dup = np.flatnonzero(sid[1:] == sid[:-1])
    if dup.size:
        raise fail(file, f"entity #{int(sid[dup[0]])}", "is defined twice (duplicate entity id)")
    k = np.minimum(np.searchsorted(sid, g.dst), max(sid.size - 1, 0))
    undefined = np.flatnonzero(sid[k] != g.dst) if sid.size else np.arange(g.dst.size)
    if undefined.size:
        i = int(undefined[0])
        raise fail(file, f"entity #{int(g.ids[g.src[i]])}",
                   f"refers to #{int(g.dst[i])}, which the file does not define")
    return order[k]


def _check_loops(file: str, g: _StepGraph, tgt: np.ndarray) -> None:
    """Refuse reference loops: a self-reference or a strongly connected set of instances."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    selfref = np.flatnonzero(g.src == tgt)
    if selfref.size:
        eid = int(g.ids[g.src[selfref[0]]])
        raise fail(file, f"entity #{eid}", f"refers back to itself (a reference loop through "
                                           f"#{eid})")
    n = g.ids.size
    graph = coo_matrix((np.ones(tgt.size), (g.src, tgt)), shape=(n, n)).tocsr()
    _, label = connected_components(graph, directed=True, connection="strong")
    sizes = np.bincount(label)
    if np.any(sizes > 1):
        members = np.flatnonzero(sizes[label] > 1)
        first = members[np.argmin(g.ids[members])]
        via = [int(g.ids[t]) for s, t in zip(g.src, tgt, strict=True)
               if s == first and label[t] == label[first]]
        raise fail(file, f"entity #{int(g.ids[first])}", f"refers back to itself (a reference "
                                                         f"loop through #{min(via)})")


def _member_kind(g: _StepGraph, i: int) -> str:
    """"curve", "point", "surface" or "" (unknown) for a member of a geometric set."""
    name = g.types[i]
    if not name:  # a complex instance: look at its member names
        stop = g.body.find(b";", int(g.starts[i]))
        name = g.body[int(g.starts[i]):stop].decode("latin-1").upper()
    if "SURFACE" in name:
        return "surface"
    if any(t in name for t in _CURVE_TYPES):
        return "curve"
    return "point" if "POINT" in name else ""


def check_step(file: str) -> FileCounts:
    """Check a STEP file's data section (statements, duplicate ids, undefined references,
    reference loops); return its face count and the number of curves in its curve sets."""
    g = _step_graph(file)
    tgt = _check_ids(file, g)
    _check_loops(file, g, tgt)
    counts = FileCounts()
    sets = {i for i, name in enumerate(g.types) if name in ("GEOMETRIC_CURVE_SET",
                                                           "GEOMETRIC_SET")}
    counts.surfaces = sum(name in ("ADVANCED_FACE", "FACE_SURFACE") for name in g.types)
    in_set = np.isin(g.src, list(sets))
    for src, t in zip(g.src[in_set], tgt[in_set], strict=True):
        kind = _member_kind(g, int(t))
        if not kind:  # the kernel would skip it without a word
            raise fail(file, f"entity #{int(g.ids[src])}", f"set member #{int(g.ids[t])} of type "
                                                           f"{g.types[t][:40]!r} is not a curve, "
                                                           "point or surface")
        counts.curves += kind == "curve"
    return counts


# --------------------------------------------------------------------------- BREP
_BREP_SECTIONS = ("Locations", "Curve2ds", "Curves", "Polygon3D", "PolygonOnTriangulations",
                  "Surfaces", "Triangulations", "TShapes")


class _Tokens:
    """Numbers of one BREP section, consumed record by record."""

    def __init__(self, file: str, section: str, words: list[str]) -> None:
        self.file, self.section, self.words, self.pos = file, section, words, 0

    def take(self, n: int) -> list[float]:
        if n < 0 or self.pos + n > len(self.words):
            raise fail(self.file, None, f"BREP {self.section} section: a record needs {n} more "
                                        f"numbers, {len(self.words) - self.pos} remain "
                                        "(count out of range or truncated)")
        try:
            out = [float(w) for w in self.words[self.pos:self.pos + n]]
        except ValueError:
            raise fail(self.file, None, f"BREP {self.section} section: non-numeric value "
                                        "in a record") from None
        self.pos += n
        if not all(np.isfinite(out)):
            raise fail(self.file, None, f"BREP {self.section} section: a value is not finite")
        return out

    def count(self, what: str, low: int, high: int | None = None) -> int:
        (x,) = self.take(1)
        top = len(self.words) if high is None else high
        if x != int(x) or not low <= x <= top:
            raise fail(self.file, None, f"BREP {self.section} section: {what} {x:g} is out "
                                        f"of range [{low}, {top}]")
        return int(x)


#: Numbers of the analytic curve records by dimension and type (line, circle, ellipse,
#: parabola, hyperbola): location and axes, then radii/focal lengths.
_CONIC_SIZES = {3: {1: 6, 2: 13, 3: 14, 4: 13, 5: 14}, 2: {1: 4, 2: 7, 3: 8, 4: 7, 5: 8}}


def _brep_spline(t: _Tokens, dim: int, surface: bool) -> None:
    if surface:
        ur, vr, _, _ = (t.count("flag", 0, 1) for _ in range(4))
        p, q = (t.count("degree", 1, MAX_DEGREE) for _ in range(2))
        nu, nv, ku, kv = (t.count("count", 2) for _ in range(4))
        t.take(nu * nv * (dim + (1 if ur or vr else 0)))
        t.take(2 * ku)
        t.take(2 * kv)
        return
    rational, _ = t.count("flag", 0, 1), t.count("flag", 0, 1)
    t.count("degree", 1, MAX_DEGREE)
    n, k = t.count("pole count", 2), t.count("knot count", 2)
    t.take(n * (dim + rational))
    t.take(2 * k)


def _brep_curve(t: _Tokens, dim: int) -> None:
    """Consume one curve record (GeomTools/GeomTools_Curve2dSet layout) of dimension `dim`."""
    kind = t.count("curve type", 1, 9)
    if kind <= 5:  # line, circle, ellipse, parabola, hyperbola: axes, then radii
        t.take(_CONIC_SIZES[dim][kind])
    elif kind == 6:
        rational = t.count("flag", 0, 1)
        t.take((t.count("degree", 1, MAX_DEGREE) + 1) * (dim + rational))
    elif kind == 7:
        _brep_spline(t, dim, surface=False)
    elif kind == 8:
        t.take(2)
        _brep_curve(t, dim)
    else:
        t.take(1 + (3 if dim == 3 else 0))
        _brep_curve(t, dim)


def _brep_surface(t: _Tokens) -> None:
    """Consume one surface record (GeomTools_SurfaceSet layout)."""
    kind = t.count("surface type", 1, 11)
    if kind <= 5:
        t.take(12 + {1: 0, 2: 1, 3: 2, 4: 1, 5: 2}[kind])
    elif kind in (6, 7):
        t.take(3 if kind == 6 else 6)
        _brep_curve(t, 3)
    elif kind == 8:
        ur, vr = t.count("flag", 0, 1), t.count("flag", 0, 1)
        p, q = (t.count("degree", 1, MAX_DEGREE) for _ in range(2))
        t.take((p + 1) * (q + 1) * (3 + (1 if ur or vr else 0)))
    elif kind == 9:
        _brep_spline(t, 3, surface=True)
    else:
        t.take(4 if kind == 10 else 1)
        _brep_surface(t)


def _brep_sections(file: str, lines: list[str]) -> dict[str, tuple[int, int, int]]:
    """Section name -> (declared count, first line, end line)."""
    found: dict[str, list[int]] = {}
    for i, line in enumerate(lines):
        head = line.split()
        if len(head) == 2 and head[0] in _BREP_SECTIONS and head[0] not in found:
            try:
                found[head[0]] = [int(head[1]), i + 1]
            except ValueError:
                raise fail(file, None, f"BREP {head[0]} count {head[1]!r} is not an integer"
                           ) from None
    if "TShapes" not in found:
        raise fail(file, None, "not a readable BREP file (no TShapes section; truncated?)")
    order = sorted(found.items(), key=lambda kv: kv[1][1])
    out = {}
    for k, (name, (n, first)) in enumerate(order):
        end = order[k + 1][1][1] - 1 if k + 1 < len(order) else len(lines)
        if not 0 <= n <= end - first + (name == "Locations"):
            raise fail(file, None, f"BREP {name} count {n} does not fit its {end - first} lines")
        out[name] = (n, first, end)
    return out


_TSHAPE_TYPES = ("Ve", "Ed", "Wi", "Fa", "Sh", "So", "CS", "Co")
#: The line that ends the geometry lines of a vertex / edge record.
_GEOMETRY_END = {"Ve": "0 0", "Ed": "0"}


def _tshape_record(file: str, lines: list[str], i: int, n: int) -> tuple[int, str]:
    """Check the record starting at line `i` (type, numeric geometry lines up to a blank line,
    a flag line, sub-shape references ending in '*'); return the next line and its type."""
    where = f"BREP TShapes record at line {i + 1}"
    kind = lines[i].strip()
    if kind not in _TSHAPE_TYPES:
        raise fail(file, None, f"{where}: unknown shape type {kind[:8]!r}")
    j = i + 1
    while j < len(lines) and lines[j].strip():
        try:
            finite = all(np.isfinite([float(w) for w in lines[j].split()]))
        except ValueError:
            finite = False
        if not finite:
            raise fail(file, None, f"{where}: non-numeric or non-finite geometry at line "
                                   f"{j + 1}")
        j += 1
    geometry = [x.strip() for x in lines[i + 1:j]]
    if kind == "Ve" and (len(geometry) < 3 or len(geometry[0].split()) != 1
                         or len(geometry[1].split()) != 3):
        raise fail(file, None, f"{where}: needs a tolerance line and a point line of 3 numbers")
    end = _GEOMETRY_END.get(kind)
    if end is not None and (not geometry or geometry[-1].split() != end.split()):
        raise fail(file, None, f"{where}: its geometry does not end with {end!r} (truncated?)")
    if j + 1 >= len(lines) or not re.fullmatch(r"[01]{7}", lines[j + 1].strip()):
        raise fail(file, None, f"{where}: no flag line after its geometry (truncated?)")
    j, words = j + 2, []
    while j < len(lines) and "*" not in words:
        words += lines[j].split()
        j += 1
    if "*" not in words:
        raise fail(file, None, f"{where}: its sub-shape list does not end with '*'")
    refs = words[: words.index("*")]
    try:
        index = [abs(int(w)) for w in refs[::2]]
        [int(w) for w in refs[1::2]]
    except ValueError:
        raise fail(file, None, f"{where}: a sub-shape reference is not an integer") from None
    if len(refs) % 2 or any(not 1 <= k <= n for k in index):
        raise fail(file, None, f"{where}: a sub-shape reference is out of range 1..{n}")
    return j, kind


def _brep_tshapes(file: str, lines: list[str], n: int, first: int) -> int:
    """Check the `n` records of the TShapes section (OpenCascade's reader loops forever on
    some malformed ones); return the number of faces."""
    i, faces = first, 0
    for _ in range(n):
        while i < len(lines) and not lines[i].strip():
            i += 1
        if i >= len(lines):
            raise fail(file, None, f"BREP TShapes section: fewer than the declared {n} records "
                                   "(truncated?)")
        i, kind = _tshape_record(file, lines, i, n)
        faces += kind == "Fa"
    root = [x.split() for x in lines[i:] if x.strip()]
    if len(root) != 1 or len(root[0]) != 2 or not re.fullmatch(r"[+-]?\d+", root[0][0]) \
            or not 1 <= abs(int(root[0][0])) <= n:
        raise fail(file, None, f"BREP file: after the {n} TShapes records, one root shape "
                               f"reference '+k 0' (k in 1..{n}) must end the file")
    return faces


def check_brep(file: str) -> FileCounts:
    """Check the geometry records of a BREP file (counts, degrees, record lengths) and its
    vertex records; return its face count."""
    try:
        lines = Path(file).read_text(encoding="latin-1").splitlines()
    except OSError as exc:
        raise fail(file, None, f"cannot read the file ({exc.strerror})") from None
    sections = _brep_sections(file, lines)
    for name, dim in (("Curve2ds", 2), ("Curves", 3), ("Surfaces", 3)):
        if name not in sections:
            continue
        n, first, end = sections[name]
        t = _Tokens(file, name, " ".join(lines[first:end]).split())
        for _ in range(n):
            if name == "Surfaces":
                _brep_surface(t)
            else:
                _brep_curve(t, dim)
        if t.pos != len(t.words):
            raise fail(file, None, f"BREP {name} section: {len(t.words) - t.pos} numbers left "
                                   f"after its {n} records (a count is wrong)")
    n, first, _ = sections["TShapes"]
    return FileCounts(surfaces=_brep_tshapes(file, lines, n, first))


def compare_iges(file: str, records: dict[int, IgesRecord], model: Any) -> None:
    """Refuse a kernel result whose IGES B-spline data differ from the file's records (entities
    and the B-spline curves of trim loops)."""
    loops = [c for e in model.entities for c in (e.trim or ()) if not c.declared]
    for e in list(model.entities) + loops:
        rec = records.get(int(e.id.removeprefix("DE")))
        g = e.geometry
        knots = (g.knots,) if e.kind == "curve" else tuple(g.knots)
        same = rec is not None and all(
            np.array_equal(np.asarray(a), b) for a, b in zip(knots, rec.knots, strict=True))
        same = same and np.array_equal(np.asarray(g.control_points)[..., :3],
                                       rec.poles[..., : np.asarray(g.control_points).shape[-1]])
        if same and g.weights is not None:
            same = rec.weights is not None and np.array_equal(np.asarray(g.weights), rec.weights)
        if not same:
            raise fail(file, e.id, "the CAD kernel's knots, poles or weights differ from the "
                                   "file's parameter record (misread)")


# --------------------------------------------------------------------------- IGES
#: Entity types of IGES 5.3 (and 0, the null entity); others are refused before the kernel.
IGES_TYPES = frozenset(
    [0, 100, 102, 104, 106, 108, 110, 112, 114, 116, 118, 120, 122, 123, 124, 125, 126, 128,
     130, 132, 134, 136, 138, 140, 141, 142, 143, 144, 146, 148, 150, 152, 154, 156, 158, 160,
     162, 164, 168, 180, 182, 184, 186, 190, 192, 194, 196, 198, 202, 204, 206, 208, 210, 212,
     213, 214, 216, 218, 220, 222, 228, 230, 302, 304, 306, 308, 310, 312, 314, 316, 320, 322,
     402, 404, 406, 408, 410, 412, 414, 416, 418, 420, 422, 430, 502, 504, 508, 510, 514])


def _iges_lines(file: str) -> list[str]:
    """The file's records, checked: 80 columns, section letters, counts of the T record."""
    try:
        lines = Path(file).read_text(encoding="ascii", errors="strict").splitlines()
    except UnicodeDecodeError:
        raise fail(file, None, "not an IGES file (non-ASCII bytes)") from None
    except OSError as exc:
        raise fail(file, None, f"cannot read the file ({exc.strerror})") from None
    lines = [line for line in lines if line.strip()]
    if not lines or any(len(line) < 73 or line[72] not in "SGDPT" for line in lines):
        raise fail(file, None, "not an IGES file (records must be 80 columns with a section "
                               "letter in column 73)")
    counts = {c: sum(line[72] == c for line in lines) for c in "SGDP"}
    term = lines[-1]
    if term[72] != "T":
        raise fail(file, None, "truncated IGES file (no Terminate section)")
    try:
        declared = {term[8 * i]: int(term[8 * i + 1: 8 * i + 8]) for i in range(4)}
    except ValueError:
        raise fail(file, None, "malformed IGES Terminate section") from None
    for letter, n in counts.items():
        if declared.get(letter) != n:
            raise fail(file, None, f"truncated IGES file: section {letter} has {n} records, "
                                   f"the Terminate section declares {declared.get(letter)}")
    if counts["D"] % 2:
        raise fail(file, None, "truncated IGES file: odd number of Directory Entry records")
    return lines


def _delimiters(glob: str) -> tuple[str, str]:
    """Parameter and record delimiters of the Global section (defaults ``,`` and ``;``)."""
    pd = glob[2] if glob.startswith("1H") and len(glob) > 2 else ","
    rest = glob[3:] if glob.startswith("1H") else glob[1:]
    rd = rest[2] if rest.startswith("1H") and len(rest) > 2 else ";"
    return pd, rd


def _iges_int(file: str, de: int, field_: str, what: str) -> int:
    try:
        return int(field_.strip() or "0")
    except ValueError:
        raise fail(file, f"DE{de}", f"{what} {field_.strip()!r} is not an integer") from None


def _iges_numbers(file: str, de: int, fields: list[str]) -> np.ndarray:
    """The numeric fields of a B-spline record; empty (defaulted), non-numeric or non-finite
    values are refused (the kernel reads them as 0)."""
    out = np.empty(len(fields))
    for i, f in enumerate(fields):
        text = f.strip().upper().replace("D", "E")
        try:
            out[i] = float(text) if text and text[0] in "+-.0123456789" else np.nan
        except ValueError:
            out[i] = np.nan
        if not np.isfinite(out[i]):
            what = "is empty" if not text else f"{f.strip()!r} is not a finite number"
            raise fail(file, f"DE{de}", f"parameter {i + 2} of the B-spline record {what}")
    return out


def _trailing_ok(extra: np.ndarray) -> bool:
    """Extra parameters must be the optional pointer groups ``n, n pointers[, m, m pointers]``."""
    k = 0
    for _ in range(2):
        if k == extra.size:
            return True
        n = extra[k]
        if n != int(n) or n < 0 or k + 1 + int(n) > extra.size:
            return False
        k += 1 + int(n)
    return k == extra.size


def _spline_record(file: str, de: int, etype: int, v: np.ndarray) -> IgesRecord:
    """Decode a 126/128 parameter record (`v`: the numbers after the type), checking counts."""
    nk = 2 if etype == 126 else 4
    head = v[:nk]
    if head.size < nk or np.any(head != np.round(head)):
        raise fail(file, f"DE{de}", "upper indices and degrees must be integers")
    if etype == 126:
        (k1, m1), dims = (int(x) for x in head), 1
        ks, ms = [k1], [m1]
    else:
        k1, k2, m1, m2 = (int(x) for x in head)
        ks, ms, dims = [k1, k2], [m1, m2], 2
    for k, m in zip(ks, ms, strict=True):
        if not 1 <= m <= MAX_DEGREE or not m <= k <= v.size:
            raise fail(file, f"DE{de}", f"degree {m} and upper index {k} out of range (degree "
                                        f"1..{MAX_DEGREE}, upper index >= degree, and the record "
                                        f"has {v.size + 1} parameters)")
    n_cp = int(np.prod([k + 1 for k in ks]))
    nprop = 4 if etype == 126 else 5
    need = nk + nprop + sum(k + m + 2 for k, m in zip(ks, ms, strict=True)) + 4 * n_cp + 2 * dims
    tail = v[need:]
    normal = etype == 126 and tail.size >= 3 and _trailing_ok(tail[3:])  # 126 ends with a normal
    if v.size < need or not (normal or _trailing_ok(tail)):
        sizes = "x".join(str(int(k)) for k in ks)
        raise fail(file, f"DE{de}", f"the B-spline record has {v.size + 1} parameters; upper "
                                    f"index {sizes} and degree {max(ms)} need {need + 1}"
                                    f"{' (+3 for the normal)' if etype == 126 else ''}")
    pos = nk + nprop
    knots = []
    for k, m in zip(ks, ms, strict=True):
        knots.append(v[pos:pos + k + m + 2])
        pos += k + m + 2
    shape = tuple(k + 1 for k in ks)
    # IGES stores surface weights and poles with the u index fastest
    w = v[pos:pos + n_cp].reshape(shape[::-1]).T
    pts = v[pos + n_cp:pos + 4 * n_cp].reshape(*shape[::-1], 3).transpose(*range(dims)[::-1],
                                                                           dims)
    polynomial = bool(v[nk + 2])  # PROP3
    return IgesRecord(etype, tuple(ms), tuple(knots), np.ascontiguousarray(pts),
                      None if polynomial else np.ascontiguousarray(w))


def _directory(file: str, lines: list[str], n_p: int) -> list[tuple[int, int, int, int]]:
    """(DE number, type, first P line, P line count) of every directory entry, checked."""
    dirs = [line for line in lines if line[72] == "D"]
    out = []
    for k in range(0, len(dirs), 2):
        de = k + 1
        a, b = dirs[k], dirs[k + 1]
        etype = _iges_int(file, de, a[0:8], "entity type")
        if etype not in IGES_TYPES:
            raise fail(file, f"DE{de}", f"unknown IGES entity type {etype}")
        first = _iges_int(file, de, a[8:16], "parameter pointer")
        count = _iges_int(file, de, b[24:32], "parameter line count")
        if not (1 <= first and count >= 1 and first + count - 1 <= n_p):
            raise fail(file, f"DE{de}", f"parameter lines {first}..{first + count - 1} out of "
                                        f"range 1..{n_p}")
        out.append((de, etype, first, count))
    return out


def check_iges(file: str) -> FileCounts:
    """Check an IGES file's sections, directory and B-spline parameter records; return the
    records of its 126/128 entities (keyed by DE number) for :func:`compare_iges`."""
    lines = _iges_lines(file)
    glob = "".join(line[:72] for line in lines if line[72] == "G")
    pd, rd = _delimiters(glob)
    params = [line for line in lines if line[72] == "P"]
    counts = FileCounts()
    for de, etype, first, count in _directory(file, lines, len(params)):
        chunk = params[first - 1:first - 1 + count]
        if any(_iges_int(file, de, line[64:72], "back pointer") != de for line in chunk):
            raise fail(file, f"DE{de}", "its parameter lines point to another directory entry")
        text = "".join(line[:64] for line in chunk)
        fields = text.split(rd, 1)[0].split(pd)
        if _iges_int(file, de, fields[0], "parameter record type") != etype:
            raise fail(file, f"DE{de}", f"parameter record type {fields[0].strip()!r} != "
                                        f"directory entity type {etype}")
        if etype in (126, 128):
            values = _iges_numbers(file, de, fields[1:])
            counts.iges[de] = _spline_record(file, de, etype, values)
    return counts
