"""The scene's mechanical system: :class:`solver.model.LoadedModel` (an
:class:`~solver.model.AncfModel` with point moments and a gravity scale).

Point moments and ramped gravity now live in the solver (:class:`solver.forces.loads.PointMoment`,
:class:`solver.model.LoadedModel`); ``SceneModel`` and ``PointMoment`` keep their names and
constructors for :mod:`icada.scenes.builder`.
"""

from __future__ import annotations

from solver.forces.loads import PointMoment
from solver.model import LoadedModel

__all__ = ["PointMoment", "SceneModel"]


class SceneModel(LoadedModel):
    """:class:`solver.model.LoadedModel` under its scene name (``moments=``, ``gravity_scale=``)."""
