"""All geometric and numerical tolerances of icada, in one place.

Lengths are in metres unless a name says otherwise; parametric tolerances are relative to the
parameter domain's length.
"""

from __future__ import annotations

__all__ = [
    "KNOT_TOL",
    "POINT_TOL",
    "ANGLE_TOL_DEG",
    "JUNCTION_TOL",
    "EXACT_TOL",
    "PLANAR_TOL",
]

#: Two knots closer than this (relative to the domain length) are the same knot.
KNOT_TOL = 1e-10
#: Two points closer than this (relative to the model's bounding-box diagonal) coincide.
POINT_TOL = 1e-8
#: A tangent (or tangent-plane) jump below this angle, in degrees, counts as continuous.
ANGLE_TOL_DEG = 1e-6
#: Curve ends closer than this (relative to the bounding-box diagonal) meet at a junction.
JUNCTION_TOL = 1e-6
#: Geometric error (relative to the bounding-box diagonal) below which a conversion is "exact".
EXACT_TOL = 1e-12
#: A point set is planar when its smallest principal extent is below this share of its largest
#: (the frames of converted spatial beams then keep r_z on the plane normal).
PLANAR_TOL = 1e-9
