"""ANCF element catalogue (see docs/architecture.md, "solver element contract")."""

from __future__ import annotations

from dataclasses import fields

from solver.elements.base import KIND_DERIVATIVE, Element, Section, hermite_basis, linear_basis
from solver.elements.line import Beam2D, Beam3D, Cable2D, Cable3D, CubicLinear, LineElement
from solver.elements.plate import Plate
from solver.elements.plate_full import FullPlate

#: Element classes by ``name``: the one spelling of element types (scene files, CLI, errors).
ELEMENTS: dict[str, type[Element]] = {
    c.name: c for c in (Cable2D, Beam2D, Cable3D, Beam3D, Plate, CubicLinear, FullPlate)
}
#: Names of the line elements of a fixed dimension (the ones a curve mesh is built of; the
#: cubic-linear element takes its dimension as a parameter).
CURVE_ELEMENTS: tuple[str, ...] = tuple(
    name
    for name, cls in ELEMENTS.items()
    if issubclass(cls, LineElement) and "dim" not in {f.name for f in fields(cls)}
)

__all__ = [
    "CURVE_ELEMENTS",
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
