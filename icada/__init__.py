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
