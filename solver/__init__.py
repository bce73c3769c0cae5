"""The ANCF solver: elements, meshes, linear constraints, force models, integrators, results.

It depends on numpy, scipy and h5py only and never imports :mod:`icada`.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("icada")
except PackageNotFoundError:
    __version__ = "0.0.0"

__all__ = ["__version__"]
