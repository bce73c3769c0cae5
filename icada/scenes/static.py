"""Static load stepping for scenes: :class:`solver.integrators.static.StaticLoadStepping`.

The relaxed line search (accept a Newton step unless the residual grows by more than ``GROWTH``)
and the round-off-aware convergence tests (energy norm of the correction, correction at round-off
level) that scenes needed on slender beams now live in the solver, as its defaults; see
:mod:`solver.integrators.static` for the measurements behind them. ``SceneStatic`` keeps its name
and constructor for :mod:`icada.scenes.builder`.
"""

from __future__ import annotations

from solver.integrators.static import GROWTH, StaticLoadStepping
from solver.tolerances import LOCKING_TOL

__all__ = ["GROWTH", "SCENE_LOCKING_TOL", "SceneStatic"]

#: ``locking_tol`` of scene statics: a scene whose beam elements lock stops with a diagnosis that
#: names the locking instead of finishing with an answer that is too stiff (tests/hard thin rows:
#: 50 % at L/h = 1000 with 8 elements).
SCENE_LOCKING_TOL: float | None = LOCKING_TOL


class SceneStatic(StaticLoadStepping):
    """:class:`StaticLoadStepping` with the solver defaults and ``locking_tol`` =
    :data:`SCENE_LOCKING_TOL` unless given."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("locking_tol", SCENE_LOCKING_TOL)
        super().__init__(*args, **kwargs)
