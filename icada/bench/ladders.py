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
``contact``
    Scenes with belt contacts: contact points per element along the belt
    (``contacts.<name>.points_per_element``) at the scene's step.

The drive scenes of samples/drives (docs/drives.md) are CAD meshes, so they have ``steps``,
``integrator`` (hht, genalpha: contact and nonlinear joints need the implicit index-3 methods) and
``contact`` (belts and chains). The 2-s drive scenes take 5–20 min per run, so every drive ladder
benchmarks a short first stretch (``t_end``), the pretension phase of the belts.
"""

from __future__ import annotations

from dataclasses import dataclass

from icada.bench.references import BenchError

__all__ = ["AXES", "ADAPTIVE", "FORCE_LINES", "LADDERS", "Ladder", "ladder_for"]

AXES = ("elements", "steps", "force-model", "integrator", "contact")
#: Methods whose accuracy is set by rtol/atol rather than the step.
ADAPTIVE = ("adams", "abm", "RK45", "DOP853", "Radau", "BDF", "LSODA")


def _force_lines() -> dict[str, tuple[tuple[str, object], ...]]:
    """Lines of the ``force-model`` axis, derived from the registries (icada.scenes.schema).

    Label -> dotted-key overrides: the force model, its rule where the model takes one (labelled
    ``"<model> rule=<rule>"`` unless it is the default) and the planar element it runs on.
    """
    from icada.scenes.schema import ELEMENT_DIMS, FORCE_ELEMENTS, FORCE_RULES, RULE_MODELS

    lines = {}
    for model, elements in FORCE_ELEMENTS.items():
        element = next((e for e in elements if ELEMENT_DIMS[e] == 2), None)
        if element is None:  # the plate models: no planar element to run a line scene on
            continue
        for rule in FORCE_RULES if model in RULE_MODELS else (None,):
            label = model if rule in (None, FORCE_RULES[0]) else f"{model} rule={rule}"
            rule_key = () if rule is None else (("force.rule", rule),)
            lines[label] = (("force.model", model), *rule_key, ("element.type", element))
    return lines


#: Force-model ladder lines: label -> overrides (``force.model`` [, ``force.rule``],
#: ``element.type``).
FORCE_LINES = _force_lines()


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
        Force-model lines (keys of :data:`FORCE_LINES`).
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
    probe : str or None
        Probe the errors are measured on (None: the scene's first position/displacement probe).
    reference : dict or None
        ``[integrator]`` table of the reference run (None: the scene's method at a quarter of the
        smallest step), e.g. a tightly converged adaptive method independent of the ladder's.
    contact_points : tuple of int
        Contact points per element of the ``contact`` axis (belt contacts), increasing.
    from_start : bool
        Errors relative to the probe's change since t = 0 (a point released from rest) instead
        of its size.
    rationale : str
        One line on why these rungs (printed in the report).
    """

    elements: tuple[int, ...]
    steps: tuple[float, ...]
    force_models: tuple[str, ...] = ("cable-eb",)
    integrators: tuple[str, ...] = ("hht",)
    rtols: tuple[float, ...] = (1e-4, 1e-6, 1e-8)
    target: float = 1e-3
    t_end: float | None = None
    refine_elements: bool = True
    probe: str | None = None
    reference: dict | None = None
    contact_points: tuple[int, ...] = ()
    from_start: bool = False
    rationale: str = ""

    def __post_init__(self) -> None:
        if not self.elements or min(self.elements) < 1:
            raise BenchError("ladder: elements must be positive integers")
        if not self.steps or min(self.steps) <= 0:
            raise BenchError("ladder: steps must be positive")
        bad = [m for m in self.force_models if m not in FORCE_LINES]
        if bad:
            raise BenchError(f"ladder: unknown force model {bad[0]!r}")
        if not 0 < self.target < 1:
            raise BenchError(f"ladder: target error must lie in (0, 1), got {self.target}")
        if self.contact_points and min(self.contact_points) < 1:
            raise BenchError("ladder: contact points per element must be positive integers")
        if self.reference is not None and "method" not in self.reference:
            raise BenchError("ladder: the reference integrator table needs a method")


_STATIC_MODELS = ("cable-eb", "simplified-eb", "elastic-line", "continuum rule=422")

#: Registered ladders (scene name -> ladder). Rung counts are chosen so that a whole ladder runs in
#: well under a minute on 2 cores; the finest rungs reach the analytic references to ~1e-6.
LADDERS: dict[str, Ladder] = {
    "cantilever_small": Ladder(
        elements=(1, 2, 4, 8, 16),
        steps=(1, 2),
        target=1e-6,
        force_models=_STATIC_MODELS,
        integrators=("static",),
        rationale="small-deflection cantilever: 1–16 elements, every static force model",
    ),
    "cantilever_elastica": Ladder(
        elements=(2, 4, 8, 16),
        steps=(5, 10, 20),
        force_models=("cable-eb", "elastic-line"),
        integrators=("static",),
        target=1e-4,
        rationale="elastica PL²/EI = 5: 2–16 elements, 5–20 load steps, cable vs elastic line",
    ),
    "rollup": Ladder(
        elements=(4, 8, 16, 32),
        steps=(10, 20, 40),
        force_models=("cable-eb",),
        integrators=("static",),
        target=1e-3,
        rationale="roll-up to a full circle: 4–32 elements, 10–40 load steps",
    ),
    "pendulum": Ladder(
        elements=(2, 4, 8),
        steps=(5e-3, 2.5e-3, 1e-3, 5e-4),
        force_models=("cable-eb", "simplified-eb"),
        integrators=("hht", "genalpha", "adams", "Radau"),
        target=1e-3,
        rationale="pinned cable pendulum: 2–8 elements, steps 5–0.5 ms, four methods",
    ),
    # Berzeri–Shabana pendulum (E = 0.7 MPa, strains ~10 %): first 0.2 s of the 1 s scene.
    "flexible_pendulum": Ladder(
        elements=(4, 8, 16),
        steps=(4e-3, 2e-3, 1e-3),
        integrators=("DOP853", "hht", "genalpha"),
        rtols=(1e-4, 1e-6, 1e-8),
        t_end=0.2,
        target=1e-3,
        rationale="Berzeri–Shabana pendulum, first 0.2 s: 4–16 elements, explicit vs implicit",
    ),
    # One element per link: the element count is the topology, only steps/models/methods vary.
    **{
        name: Ladder(
            elements=(8,),
            steps=(4e-3, 2e-3, 1e-3),
            force_models=("continuum", "continuum rule=422", "elastic-line"),
            integrators=("genalpha", "hht"),
            t_end=0.1,
            target=1e-3,
            refine_elements=False,
            rationale="one element per link: steps, force models and methods over 0.1 s",
        )
        for name in ("eight_link_chain", "eight_link_chain_stiff")
    },
    # README sample: CAD chain (fixed mesh, no elements axis). The reference is an independent
    # method, Adams (LSODA) at rtol 1e-10: DOP853 at 1e-10 agrees to 4e-13 m, while HHT at
    # h/4 = 62.5 µs (the former derived reference) is itself 4e-5 off, which hid every level
    # below 1e-4. HHT then converges at second order (1.6e-4 -> 4.1e-5 m from 125 to 62.5 µs).
    "chain_swing": Ladder(
        elements=(1,),  # unused: the CAD conversion fixes the mesh
        steps=(2e-3, 1e-3, 5e-4, 2.5e-4),
        integrators=("hht", "genalpha", "adams"),
        rtols=(1e-4, 1e-6, 1e-8),
        reference={"method": "adams", "rtol": 1e-10, "atol": 1e-13},
        refine_elements=False,
        target=1e-3,
        rationale="CAD chain, steps over 2–0.25 ms; reference Adams rtol 1e-10 (DOP853 agrees)",
    ),
    # §2.6.2 T mechanism released from rest: 0.4 s (C falls ~0.2 m), steps dividing the 40 ms
    # outputs; members are CAD topology (no elements axis).
    # The thesis's half tracked vehicle (samples/vehicle): 0.2 s of the settle under gravity
    # (the first drop to the 43 mm peak and back), the chassis height; the 64 links are the
    # chain's topology. The reference is the scene's HHT at a quarter of the smallest step.
    "half_vehicle": Ladder(
        elements=(64,),
        steps=(4e-3, 2e-3, 1e-3),
        t_end=0.2,
        refine_elements=False,
        probe="chassis_height",
        from_start=True,
        target=1e-2,
        rationale="half vehicle, 0.2 s of the settle: steps 4–1 ms, chassis height",
    ),
    "t_junction": Ladder(
        elements=(7,),
        steps=(4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4),
        integrators=("hht", "genalpha"),
        t_end=0.4,
        refine_elements=False,
        probe="point_c",
        from_start=True,
        target=1e-3,
        rationale="T mechanism, 0.4 s from rest: steps 4–0.25 ms, reference 62.5 µs, point C",
    ),
    # Cable belt of the Exudyn peer (benchmarks/peers/belt_drive.py): 0.2 s covers the ramp to
    # 50 rad/s and the load; the tension at a material point is smooth as the belt moves.
    "belt_drive_cable": Ladder(
        elements=(16,),
        steps=(4e-3, 2e-3, 1e-3),
        integrators=("genalpha",),
        t_end=0.2,
        probe="tight_tension_point",
        target=1e-2,
        rationale="cable belt (peer problem), 0.2 s: ramp to 50 rad/s, tight-span tension",
    ),
    # Planar C1 belt, pretension phase (0.1 s: tight span 0 -> 34 N); contact points are cheap
    # enough here to be an axis of their own (the CAD mesh fixes the elements).
    "belt_drive_planar": Ladder(
        elements=(20,),
        steps=(1e-3, 5e-4, 2.5e-4),
        integrators=("hht", "genalpha"),
        contact_points=(3, 5, 8),
        t_end=0.1,
        refine_elements=False,
        probe="tight_tension",
        target=1e-2,
        rationale="planar belt, 0.1 s of pretension: steps, 3–8 contact points",
    ),
    # 3-D belts and chain: ~0.5 s of wall time per simulated ms, so 60 ms (tight span 0 -> 9 N,
    # outputs every 6 ms) and three steps; the reference (125 µs) alone is ~2–3 min. Elements
    # stay at the CAD's 20 (a 40-element 3-D reference would take ~10 min); the chain's links
    # are its topology. Errors on the strains at every element's 5 sample points (material
    # points, the same in every run of a fixed mesh): the span tensions are read at the node
    # nearest the mid-span, which jumps between nodes as the belt moves, so their errors did not
    # fall with the step (tight tension of the chain, 2–0.5 ms: 7.7, 4.9, 6.9 %). Strain errors
    # measured: 1.2–7 % at 2–0.5 ms, 0.7–1.7 % at the scenes' 0.25 ms (contact points=5 row).
    **{
        name: Ladder(
            elements=(20,),
            steps=(2e-3, 1e-3, 5e-4),
            integrators=("hht", "genalpha"),
            contact_points=(3, 5),
            t_end=0.06,
            refine_elements=False,
            probe="strains",
            target=1e-2,
            rationale="3-D drive, 60 ms of pretension, belt strains: steps 2–0.5 ms, ref. 125 µs",
        )
        for name in ("belt_drive_c1", "belt_drive_c0c1", "chain_drive")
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
        elements,
        (2 * h, h, h / 2, h / 4),
        (scene.force["model"],),
        ("hht", "genalpha", "adams"),
        rationale="derived from the scene: elements ×½…×4, steps ×2…÷4",
    )


def ladder_for(scene) -> Ladder:
    """The registered ladder of ``scene`` (by name) or one derived from its own settings."""
    return LADDERS.get(scene.name) or _derived(scene)
