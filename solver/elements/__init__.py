"""ANCF element catalogue (see docs/architecture.md, "solver element contract")."""

from __future__ import annotations

from solver.elements.base import KIND_DERIVATIVE, Element, Section, hermite_basis, linear_basis
from solver.elements.line import Beam2D, Beam3D, Cable2D, Cable3D, CubicLinear, LineElement
from solver.elements.plate import Plate
from solver.elements.plate_full import FullPlate

#: Element classes by ``name``.
ELEMENTS: dict[str, type[Element]] = {
    c.name: c for c in (Cable2D, Beam2D, Cable3D, Beam3D, Plate, CubicLinear, FullPlate)
}

__all__ = [
    "ELEMENTS",
    "KIND_DERIVATIVE",
    "Beam2D",
    "Beam3D",
    "Cable2D",
    "Cable3D",
    "CubicLinear",
    "Element",
    "FullPlate",
    "LineElement",
    "Plate",
    "Section",
    "hermite_basis",
    "linear_basis",
]
