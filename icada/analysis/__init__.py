"""Continuity analysis of CAD B-spline models: breakpoints, kinks, creases, junctions and flags.

>>> from icada.geometry import BSplineCurve
>>> from icada.geometry.model import CadModel, Entity
>>> c = BSplineCurve(1, [0, 0, 1, 2, 2], [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
>>> report = analyse(CadModel("l.json", "json", "m", 1.0, (Entity("l", c),)))
>>> k = report.entities[0].knots[0][0]
>>> (k.u, k.continuity, round(k.kink_angle_deg, 6))
(1.0, 0, 90.0)
"""

from __future__ import annotations

from icada.analysis.continuity import KnotRecord
from icada.analysis.faces import FaceJoin, face_joins
from icada.analysis.flags import Flag
from icada.analysis.junctions import L_RANGE_DEG, End, Group
from icada.analysis.report import EntityReport, Report, analyse
from icada.analysis.table import format_table

__all__ = [
    "End",
    "EntityReport",
    "FaceJoin",
    "Flag",
    "Group",
    "KnotRecord",
    "L_RANGE_DEG",
    "Report",
    "analyse",
    "face_joins",
    "format_table",
]
