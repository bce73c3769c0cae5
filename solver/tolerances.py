"""All numerical tolerances of the solver, in one place (icada's are in ``icada/tolerances.py``).

Relative tolerances are dimensionless and say what they are relative to; absolute ones give their
unit. Physical constants and algorithm parameters (line-search constants, step-size factors) are
not tolerances and stay with their algorithm. Contact, bodies, joints, the multibody system and
the force kernels keep theirs in their own modules for now (being rewritten).
"""

from __future__ import annotations

__all__ = ["PARALLEL_TOL"]

#: Two directions are parallel when the part of one normal to the other is below this share of
#: its length (a frame cannot be built from a tangent and an up-vector along it).
PARALLEL_TOL = 1e-12
