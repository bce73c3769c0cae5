"""Open HDF5 files as untrusted input: checked before h5py reads anything that could hurt.

A results or mesh file may come from anywhere. Before its data are read, :func:`open_checked`

* compares the end-of-file address the superblock records with the file's size: a truncated file is
  refused at once (a SWMR read of a truncated file, the fallback for files whose writer died,
  does not check it and HDF5 then retries reads past the end for a long time);
* walks every link without following any and refuses soft links (a loop is made of them),
  external links and user-defined links, and visits at most :data:`MAX_OBJECTS` of them;
* refuses virtual datasets and datasets with external raw storage (both read other files) and
  datasets or attributes whose declared size exceeds a share of the machine's memory;
* turns h5py's errors on damaged metadata (``KeyError``, ``RuntimeError``, ``OSError``) into one
  line.

:func:`json_attribute` decodes a JSON string attribute with limits on length and nesting.
"""

from __future__ import annotations

import contextlib
import json
import os
import struct
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from solver.errors import SolverError

__all__ = [
    "MAX_JSON_CHARS",
    "MAX_JSON_DEPTH",
    "MAX_OBJECTS",
    "H5_ERRORS",
    "check_superblock",
    "format_of",
    "is_hdf5",
    "json_attribute",
    "memory_budget",
    "open_checked",
]

#: Links (groups, datasets) a checked file may hold.
MAX_OBJECTS = 100_000
#: Characters and nesting depth of one JSON attribute.
MAX_JSON_CHARS = 16 * 2**20
MAX_JSON_DEPTH = 64
#: Errors h5py raises on damaged files (metadata checksums, heap signatures, decoding).
H5_ERRORS = (OSError, KeyError, RuntimeError, ValueError, TypeError, IndexError)

_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def memory_budget() -> int:
    """Bytes one file may ask to read: a quarter of the physical memory (8 GiB if unknown)."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")) // 4
    except (ValueError, OSError, AttributeError):
        return 8 * 2**30


def check_superblock(path: Path, what: str) -> None:
    """Refuse a file that is not HDF5 or is shorter than its superblock's end-of-file address.

    The superblock sits at offset 0 in files written by h5py (no user block). Versions 0/1 and
    2/3 (``libver="latest"``) store the end-of-file address at different offsets.
    """
    size = path.stat().st_size
    with open(path, "rb") as fh:
        head = fh.read(96)
    if len(head) < 12 or head[:8] != _SIGNATURE:
        raise SolverError(f"{_label(what, path)}: not an HDF5 file")
    version = head[8]
    if version in (0, 1):
        n_off = head[13]
        eof_at = 24 + (4 if version == 1 else 0) + 2 * n_off
    elif version in (2, 3):
        n_off = head[9]
        eof_at = 12 + 2 * n_off
    else:
        raise SolverError(f"{_label(what, path)}: unknown HDF5 superblock version {version}")
    if n_off not in (2, 4, 8) or len(head) < eof_at + n_off:
        raise SolverError(f"{_label(what, path)}: damaged HDF5 superblock (truncated file?)")
    fmt = {2: "<H", 4: "<I", 8: "<Q"}[n_off]
    (base,) = struct.unpack_from(fmt, head, eof_at - 2 * n_off)
    (eof,) = struct.unpack_from(fmt, head, eof_at)
    if base != 0:
        raise SolverError(f"{_label(what, path)}: HDF5 file with a user block is not supported")
    if eof > size:
        raise SolverError(f"{_label(what, path)}: truncated file ({size} of {eof} bytes)")


def _label(what: str, path) -> str:
    return f"{what} {path}" if what else str(path)


def _open(path: Path, what: str):
    import h5py

    try:
        return h5py.File(path, "r")
    except OSError:
        # A file whose writer died still carries the SWMR-writer flag; SWMR readers may open it.
        try:
            return h5py.File(path, "r", libver="latest", swmr=True)
        except OSError as exc:
            raise SolverError(f"{_label(what, path)}: cannot open ({_first_line(exc)})") from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _check_storage(obj, name: str, budget: int, where: str) -> int:
    """Declared bytes of a dataset; refuses virtual, external and oversized ones."""
    import h5py

    if not isinstance(obj, h5py.Dataset):
        return 0
    if obj.is_virtual:
        raise SolverError(f"{where}: /{name} is a virtual dataset (it reads other files); refused")
    if obj.id.get_create_plist().get_external_count() > 0:
        raise SolverError(f"{where}: /{name} stores its data in external files; refused")
    if obj.dtype.kind not in "fiubSOU" or obj.dtype.names is not None:
        raise SolverError(f"{where}: /{name} has an unsupported data type {obj.dtype}")
    nbytes = int(np.prod(obj.shape, dtype=object) or 0) * max(obj.dtype.itemsize, 1)
    if nbytes > budget:
        raise SolverError(f"{where}: /{name} of shape {obj.shape} declares {nbytes / 2**30:.3g} "
                          f"GiB, more than a quarter of this machine's memory; refused")
    return nbytes


def _check_attributes(obj, name: str, where: str) -> None:
    for key in obj.attrs:
        aid = obj.attrs.get_id(key)
        if aid.get_storage_size() > MAX_JSON_CHARS:
            raise SolverError(f"{where}: attribute {key!r} of /{name} is too large "
                              f"({aid.get_storage_size()} bytes)")


def _links(f, where: str) -> list[tuple[str, int]]:
    """``(name, link type)`` of every link, without following any (at most MAX_OBJECTS)."""
    found: list[tuple[str, int]] = []

    def collect(name: bytes, info):  # must not raise: h5py's visit callback is inside HDF5
        found.append((name.decode("utf-8", "replace"), info.type))
        return True if len(found) > MAX_OBJECTS else None

    f.id.links.visit(collect, info=True)
    if len(found) > MAX_OBJECTS:
        raise SolverError(f"{where}: more than {MAX_OBJECTS} objects; refused")
    return found


def _walk(f, where: str) -> None:
    """Check every link and every object it names."""
    import h5py

    budget, total = memory_budget(), 0
    _check_attributes(f, "", where)
    for name, kind in _links(f, where):
        if kind == h5py.h5l.TYPE_SOFT:
            raise SolverError(f"{where}: /{name} is a soft link; refused")
        if kind == h5py.h5l.TYPE_EXTERNAL:
            raise SolverError(f"{where}: /{name} is an external link to another file; refused")
        if kind != h5py.h5l.TYPE_HARD:
            raise SolverError(f"{where}: /{name} is a user-defined link; refused")
        obj = f[name]
        total += _check_storage(obj, name, budget, where)
        _check_attributes(obj, name, where)
    if total > budget:
        raise SolverError(f"{where}: datasets declare {total / 2**30:.3g} GiB in all, more "
                          f"than a quarter of this machine's memory; refused")


@contextlib.contextmanager
def open_checked(path: str | os.PathLike, what: str = "results") -> Iterator:
    """An open ``h5py.File`` (read-only) of an untrusted file, checked as the module says.

    Errors raised by h5py on damaged metadata inside the ``with`` block become one-line
    :class:`SolverError` messages naming the file.

    Parameters
    ----------
    path : path-like
    what : str
        The kind of file, for messages (``"results"``, ``"mesh"``).
    """
    path = Path(path)
    if not path.is_file():
        raise SolverError(f"{_label(what, path)}: no such file")
    check_superblock(path, what)
    f = _open(path, what)
    try:
        try:
            _walk(f, f"{_label(what, path)}")
            yield f
        except SolverError:
            raise
        except H5_ERRORS as exc:
            raise SolverError(f"{_label(what, path)}: damaged file ({_first_line(exc)})") from None
    finally:
        with contextlib.suppress(*H5_ERRORS):
            f.close()


def is_hdf5(path: str | os.PathLike) -> bool:
    """True if the file starts with the HDF5 signature (no user block)."""
    try:
        with open(path, "rb") as fh:
            return fh.read(8) == _SIGNATURE
    except OSError:
        return False


def format_of(path: str | os.PathLike) -> str | None:
    """The root ``format`` attribute of a checked HDF5 file; None if it has none or cannot be read
    as :func:`open_checked` requires (never raises)."""
    try:
        with open_checked(path, "") as f:
            fmt = f.attrs.get("format")
    except SolverError:
        return None
    return fmt if isinstance(fmt, str) else None


def _depth(value, limit: int) -> int:
    stack, deepest = [(value, 1)], 0
    while stack:
        v, d = stack.pop()
        deepest = max(deepest, d)
        if deepest > limit:
            break
        if isinstance(v, dict):
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            stack.extend((x, d + 1) for x in v)
    return deepest


def json_attribute(raw, where: str):
    """Decode one JSON string attribute; refuses non-strings, non-JSON, long or deep values."""
    if isinstance(raw, bytes):
        raw = raw.decode("utf-8", "replace")
    if not isinstance(raw, str):
        raise SolverError(f"{where}: expected a JSON string, got {type(raw).__name__}")
    if len(raw) > MAX_JSON_CHARS:
        raise SolverError(f"{where}: JSON value of {len(raw)} characters is too long")
    # The C decoder raises RecursionError past ~1000 levels; shallower ones are counted after.
    try:
        value = json.loads(raw)
    except RecursionError:
        raise SolverError(f"{where}: JSON nested deeper than {MAX_JSON_DEPTH} levels") from None
    except ValueError as exc:
        raise SolverError(f"{where}: not valid JSON ({_first_line(exc)})") from None
    if _depth(value, MAX_JSON_DEPTH) > MAX_JSON_DEPTH:
        raise SolverError(f"{where}: JSON nested deeper than {MAX_JSON_DEPTH} levels")
    return value
