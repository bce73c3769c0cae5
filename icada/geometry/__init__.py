"""B-spline / NURBS geometry: curves and tensor-product surfaces, vectorised over parameters.

>>> import numpy as np
>>> from icada.geometry import BSplineCurve
>>> c = BSplineCurve(1, [0, 0, 1, 1], [[0.0, 0.0], [2.0, 0.0]])
>>> c.evaluate(0.25).tolist()
[0.5, 0.0]
"""

from __future__ import annotations

from icada.geometry.curve import BSplineCurve
from icada.geometry.fitting import chord_parameters, fit_points
from icada.geometry.surface import BSplineSurface

__all__ = ["BSplineCurve", "BSplineSurface", "chord_parameters", "fit_points"]
