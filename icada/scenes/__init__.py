"""Scene files: TOML descriptions of a simulation (geometry, element, material, forces, joints,
loads, integrator, outputs and probes) and the builder that turns them into a solver model.

>>> from icada.scenes import load_scene          # doctest: +SKIP
>>> scene = load_scene("samples/verification/cantilever_small.toml")  # doctest: +SKIP

The schema is documented in docs/scenes.md.
"""

from __future__ import annotations

from icada.scenes.parse import load_scene, parse_scene
from icada.scenes.scene import (
    Geometry,
    IntegratorSpec,
    JointSpec,
    LoadSpec,
    Location,
    OutputSpec,
    ProbeSpec,
    Scene,
    TimeFunction,
)

__all__ = [
    "Geometry",
    "IntegratorSpec",
    "JointSpec",
    "LoadSpec",
    "Location",
    "OutputSpec",
    "ProbeSpec",
    "Scene",
    "TimeFunction",
    "load_scene",
    "parse_scene",
]
