"""Frozen numpy implementations of the element force kernels, kept as independent oracles.

These are the vectorised numpy kernels the compiled (numba) production kernels replaced, copied
unchanged (only this package's imports differ). Tests and ``benchmarks/kernels`` compare the
production kernels against them; nothing in ``solver`` imports them.
"""

from __future__ import annotations

from tests.solver.forces_oracle.cable_eb import CableEB
from tests.solver.forces_oracle.continuum import Continuum
from tests.solver.forces_oracle.elastic_line import ElasticLine
from tests.solver.forces_oracle.simplified_eb import SimplifiedEB

__all__ = ["CableEB", "Continuum", "ElasticLine", "SimplifiedEB"]
