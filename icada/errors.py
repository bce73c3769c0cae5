"""Exceptions for user errors.

Every error a user can cause (a malformed CAD file, a bad option, a misspelt scene key) is
raised as :class:`IcadaError` with a one-line message that names the file, entity or key and says what is wrong.
The command line prints that line on stderr and exits with code 2, without a traceback.
"""

from __future__ import annotations

__all__ = ["IcadaError", "CadReadError", "GeometryError", "SceneError", "ConversionError"]


class IcadaError(ValueError):
    """A user error with a one-line, self-contained message."""


class GeometryError(IcadaError):
    """Invalid B-spline/NURBS data (knots, weights, control points)."""


class CadReadError(IcadaError):
    """A CAD file that cannot be read or holds malformed entities."""


class ConversionError(IcadaError):
    """A conversion request that cannot be satisfied (element, joint model, tolerance)."""


class SceneError(IcadaError):
    """A scene file with an unknown key, a wrong type or an impossible combination."""
