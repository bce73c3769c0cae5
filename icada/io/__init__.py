"""Reading and writing CAD files: one :func:`read` for every supported format.

>>> from icada.io import READERS
>>> sorted(READERS)
['.3dm', '.brep', '.dxf', '.iges', '.igs', '.json', '.step', '.stp']

Readers keep each entity exactly as written (degree, expanded knots, control points in the file's
length unit, weights, periodic flag) and raise :class:`~icada.errors.CadReadError` with one line
``"<file>: <entity>: <what>"`` for anything malformed; they never return a partial model.
Kernel imports (OpenCascade, rhino3dm, ezdxf) happen inside the readers.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from icada.geometry.model import CadModel
from icada.io._build import fail
from icada.io.json import read_json, write_json

__all__ = ["READERS", "read", "write_json", "write_step", "write_iges", "write_brep",
           "write_3dm", "write_dxf"]


def _lazy(module: str, name: str) -> Callable[..., CadModel]:
    def call(*args, **kwargs):  # type: ignore[no-untyped-def]
        from importlib import import_module

        return getattr(import_module(f"icada.io.{module}"), name)(*args, **kwargs)

    call.__name__ = name
    call.__doc__ = f"Lazy wrapper of :func:`icada.io.{module}.{name}`."
    return call


READERS: dict[str, Callable[[str | Path], CadModel]] = {
    ".step": _lazy("step", "read_step"), ".stp": _lazy("step", "read_step"),
    ".iges": _lazy("occ", "read_iges"), ".igs": _lazy("occ", "read_iges"),
    ".brep": _lazy("occ", "read_brep"), ".3dm": _lazy("rhino", "read_3dm"),
    ".dxf": _lazy("dxf", "read_dxf"), ".json": read_json,
}
write_step = _lazy("step", "write_step")
write_iges = _lazy("occ", "write_iges")
write_brep = _lazy("occ", "write_brep")
write_3dm = _lazy("rhino", "write_3dm")
write_dxf = _lazy("dxf", "write_dxf")


def read(path: str | Path) -> CadModel:
    """Read a CAD file into a :class:`~icada.geometry.model.CadModel`, choosing by suffix.

    Parameters
    ----------
    path : str or Path
        ``.step/.stp``, ``.iges/.igs``, ``.brep``, ``.3dm``, ``.dxf`` or ``.json``.

    Raises
    ------
    CadReadError
        Unknown suffix, missing file, or a malformed file or entity (one-line message).
    """
    path = Path(path)
    reader = READERS.get(path.suffix.lower())
    if reader is None:
        raise fail(str(path), None, f"unknown CAD file suffix {path.suffix!r} (known: "
                                    f"{', '.join(sorted(READERS))})")
    if not path.is_file():
        raise fail(str(path), None, "no such file")
    return reader(path)
