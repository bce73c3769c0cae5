"""B-spline/NURBS curves -> ANCF meshes by linear transformation, and the way back.

>>> import numpy as np
>>> from icada.geometry import BSplineCurve
>>> from icada.geometry.model import CadModel, Entity
>>> from icada.conversion import convert
>>> c = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0], [1, 1], [2, 1], [3, 0]])
>>> conv = convert(CadModel("doc", "json", "m", 1.0, (Entity("c", c),)))
>>> conv.element, conv.mesh.n_dof, conv.exact
('cable2d', 8, True)
"""

from __future__ import annotations

from icada.conversion.build import CURVE_ELEMENTS, ELEMENT_CHOICES, Conversion, convert
from icada.conversion.joints import JOINT_MODELS, USER_CHOICES
from icada.conversion.segments import CubicSegments, approximate_segments, exact_segments

__all__ = [
    "CURVE_ELEMENTS",
    "ELEMENT_CHOICES",
    "JOINT_MODELS",
    "USER_CHOICES",
    "Conversion",
    "CubicSegments",
    "approximate_segments",
    "convert",
    "exact_segments",
]
