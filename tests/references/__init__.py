"""Independent reference solutions used only by the verification tests.

Nothing here imports :mod:`solver` or :mod:`icada`: each module solves the continuum (or
rigid-body) problem by a different method (shooting on ODE boundary-value problems, Lagrange
equations in minimal coordinates, closed forms), so agreement with the ANCF model is evidence,
not a tautology.
"""

from tests.references.elastica import ElasticaSolution, extensible_elastica, inextensible_elastica
from tests.references.rigid_chain import RigidChain
from tests.references.rollup import rollup_circle

__all__ = [
    "ElasticaSolution",
    "RigidChain",
    "extensible_elastica",
    "inextensible_elastica",
    "rollup_circle",
]
