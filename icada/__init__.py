"""icada: integration of computer-aided design and analysis with ANCF finite elements.

CAD file -> geometry -> continuity analysis -> ANCF mesh -> model -> integrator -> HDF5 -> plots.
The ANCF solver lives in the separate package :mod:`solver`, which does not import icada.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("icada")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = ["__version__"]


def __getattr__(name: str):
    # ``icada.sweep(...)`` without importing the subpackage first; the subpackage is callable
    # (see icada/sweep/__init__.py) and is imported only when used, keeping ``import icada`` light.
    if name == "sweep":
        import importlib

        return importlib.import_module("icada.sweep")
    raise AttributeError(f"module 'icada' has no attribute {name!r}")
