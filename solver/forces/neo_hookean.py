"""Penalised incompressible Neo-Hookean forces for fully parameterised beams (thesis §3.4).

``W = μ/2 (J^{-2/d} tr C − d) + k/2 (J − 1)²`` with the shear modulus μ and the incompressibility
(penalty) constant k of :meth:`Material.neo_hookean`, integrated with the continuum-mechanics
machinery of :mod:`solver.forces.continuum` (``F = J J0⁻¹``, so curved references are stress free).
"""

from __future__ import annotations

from solver.forces.base import Material
from solver.forces.continuum import Continuum

__all__ = ["NeoHookean"]


class NeoHookean(Continuum):
    """:class:`Continuum` with ``law="neo-hookean"`` (thesis belt model: μ = 2 MPa, k = 100 MPa).

    Parameters
    ----------
    element, size, e0, material, section, rule, damping
        As for :class:`Continuum`; ``material.mu_nh`` / ``k_nh`` default to G and the bulk modulus
        of the St VK law in d dimensions, E/(3(1−2ν)) (beam3d) or plane-stress E/(2(1−ν))
        (beam2d), so both laws agree at small strain.
    """

    def __init__(self, element, size, e0, material: Material, section=None, rule="full",
                 damping: tuple[float, float] = (0.0, 0.0)) -> None:
        super().__init__(element, size, e0, material, section, rule=rule, law="neo-hookean",
                         damping=damping)
