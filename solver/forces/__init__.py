"""Elastic, damping and external force models of ANCF elements, vectorised over elements.

Every elastic model is bound to one element type, the element sizes and the reference nodal
coordinates, and returns ``Q = −∂U/∂e`` (``forces``), ``K = −∂Q/∂e`` (``tangent``) and the strain
energy (``energy``) for element nodal coordinates ``e (n_el, n_coords)``.
"""

from __future__ import annotations

from solver.forces.base import ElasticForce, Material
from solver.forces.cable_eb import CableEB
from solver.forces.continuum import RULES, Continuum
from solver.forces.elastic_line import ElasticLine
from solver.forces.loads import distributed_load, gravity_forces, point_load
from solver.forces.neo_hookean import NeoHookean
from solver.forces.plate_director import PlateDirector
from solver.forces.plate_kl import PlateKL, SimplifiedPlate
from solver.forces.simplified_eb import SimplifiedEB

#: Elastic force models by name (used by :class:`solver.model.AncfModel` and the scene files).
FORCE_MODELS = {
    "cable-eb": CableEB,
    "simplified-eb": SimplifiedEB,
    "continuum": Continuum,
    "elastic-line": ElasticLine,
    "neo-hookean": NeoHookean,
    "plate-kl": PlateKL,
    "simplified-plate": SimplifiedPlate,
    "plate-director": PlateDirector,
}

__all__ = [
    "FORCE_MODELS",
    "RULES",
    "CableEB",
    "Continuum",
    "ElasticForce",
    "ElasticLine",
    "Material",
    "NeoHookean",
    "PlateDirector",
    "PlateKL",
    "SimplifiedEB",
    "SimplifiedPlate",
    "distributed_load",
    "gravity_forces",
    "point_load",
]
