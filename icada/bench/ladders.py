"""Benchmark ladders: the discretisations and settings each scene is run over, keyed by scene name.

The scene schema has no ladder section, so ladders live here. A :class:`Ladder` lists, per axis,
the rungs; :func:`ladder_for` returns the registered ladder or one derived from the scene itself
(elements ×½…×4, steps ×2…÷4), so every scene has one.

Axes
----
``elements``
    ``geometry.n_elements``, other settings as in the scene.
``steps``
    The time step ``integrator.step`` (dynamics) or the number of load steps (statics).
``force-model``
    One line per force model (with the element type it needs), each over the ``elements`` rungs.
``integrator``
    One line per method over the ``steps`` rungs (fixed-step methods) or the ``rtols`` rungs
    (adaptive ones); statics has the load-stepping method only.
"""

from __future__ import annotations

from dataclasses import dataclass

from icada.bench.references import BenchError

__all__ = ["AXES", "ADAPTIVE", "ELEMENT_FOR", "LADDERS", "Ladder", "ladder_for"]

AXES = ("elements", "steps", "force-model", "integrator")
#: Methods whose accuracy is set by rtol/atol rather than the step.
ADAPTIVE = ("adams", "RK45", "DOP853", "Radau", "BDF", "LSODA")
#: Force model -> the planar element type it runs on.
ELEMENT_FOR = {
    "cable_eb": "cable2d",
    "simplified_eb": "cable2d",
    "elastic_line": "beam2d",
    "continuum_full": "beam2d",
    "continuum_522": "beam2d",
    "continuum_422": "beam2d",
    "neo_hookean": "beam2d",
}


@dataclass(frozen=True)
class Ladder:
    """Rungs per axis for one scene.

    Parameters
    ----------
    elements : tuple of int
        Element counts, increasing.
    steps : tuple of float
        Time steps in s, decreasing (dynamics), or load-step counts, increasing (statics).
    force_models : tuple of str
        Scene force-model names (keys of :data:`ELEMENT_FOR`).
    integrators : tuple of str
        Scene method names.
    rtols : tuple of float
        Tolerances of the adaptive methods, decreasing.
    target : float
        Relative error the recommended default must reach.
    t_end : float or None
        Shorter end time for benchmarking long scenes (None: the scene's).
    refine_elements : bool
        Whether the finest-run reference doubles the elements (False where probes name elements of
        a fixed topology, e.g. one element per chain link).
    """

    elements: tuple[int, ...]
    steps: tuple[float, ...]
    force_models: tuple[str, ...] = ("cable_eb",)
    integrators: tuple[str, ...] = ("hht",)
    rtols: tuple[float, ...] = (1e-4, 1e-6, 1e-8)
    target: float = 1e-3
    t_end: float | None = None
    refine_elements: bool = True

    def __post_init__(self) -> None:
        if not self.elements or min(self.elements) < 1:
            raise BenchError("ladder: elements must be positive integers")
        if not self.steps or min(self.steps) <= 0:
            raise BenchError("ladder: steps must be positive")
        bad = [m for m in self.force_models if m not in ELEMENT_FOR]
        if bad:
            raise BenchError(f"ladder: unknown force model {bad[0]!r}")
        if not 0 < self.target < 1:
            raise BenchError(f"ladder: target error must lie in (0, 1), got {self.target}")


_STATIC_MODELS = ("cable_eb", "simplified_eb", "elastic_line", "continuum_422")

#: Registered ladders (scene name -> ladder). Rung counts are chosen so that a whole ladder runs in
#: well under a minute on 2 cores; the finest rungs reach the analytic references to ~1e-6.
LADDERS: dict[str, Ladder] = {
    "cantilever_small": Ladder(
        elements=(1, 2, 4, 8, 16),
        steps=(1, 2),
        target=1e-6,
        force_models=_STATIC_MODELS,
        integrators=("static",),
    ),
    "cantilever_elastica": Ladder(
        elements=(2, 4, 8, 16),
        steps=(5, 10, 20),
        force_models=("cable_eb", "elastic_line"),
        integrators=("static",),
        target=1e-4,
    ),
    "rollup": Ladder(
        elements=(4, 8, 16, 32),
        steps=(10, 20, 40),
        force_models=("cable_eb",),
        integrators=("static",),
        target=1e-3,
    ),
    "pendulum": Ladder(
        elements=(2, 4, 8),
        steps=(5e-3, 2.5e-3, 1e-3, 5e-4),
        force_models=("cable_eb", "simplified_eb"),
        integrators=("hht", "genalpha", "adams", "Radau"),
        target=1e-3,
    ),
    # Berzeri–Shabana pendulum (E = 0.7 MPa, strains ~10 %): first 0.2 s of the 1 s scene.
    "flexible_pendulum": Ladder(
        elements=(4, 8, 16),
        steps=(4e-3, 2e-3, 1e-3),
        integrators=("DOP853", "hht", "genalpha"),
        rtols=(1e-4, 1e-6, 1e-8),
        t_end=0.2,
        target=1e-3,
    ),
    # One element per link: the element count is the topology, only steps/models/methods vary.
    **{
        name: Ladder(
            elements=(8,),
            steps=(4e-3, 2e-3, 1e-3),
            force_models=("continuum_full", "continuum_422", "elastic_line"),
            integrators=("genalpha", "hht"),
            t_end=0.1,
            target=1e-3,
            refine_elements=False,
        )
        for name in ("eight_link_chain", "eight_link_chain_stiff")
    },
}


def _derived(scene) -> Ladder:
    n = scene.geometry.n_elements or 4
    elements = tuple(sorted({max(1, n // 2), n, 2 * n, 4 * n}))
    if scene.static:
        k = int(scene.integrator.option("load_steps", 10))
        return Ladder(elements, (max(1, k // 2), k, 2 * k), (scene.force["model"],), ("static",))
    h = float(scene.integrator.option("step", scene.output.t_end / 100))
    return Ladder(
        elements, (2 * h, h, h / 2, h / 4), (scene.force["model"],), ("hht", "genalpha", "adams")
    )


def ladder_for(scene) -> Ladder:
    """The registered ladder of ``scene`` (by name) or one derived from its own settings."""
    return LADDERS.get(scene.name) or _derived(scene)
