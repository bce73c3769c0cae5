"""Benchmarks of scenes: error against wall time over ladders of discretisations and settings.

>>> from icada.bench import run_bench, to_markdown      # doctest: +SKIP
>>> print(to_markdown(run_bench("samples/verification/cantilever_small.toml", ["elements"])))  # doctest: +SKIP

``icada bench SCENE`` is the command-line front end (docs/benchmarks.md).
"""

from __future__ import annotations

from icada.bench.ladders import AXES, LADDERS, Ladder, ladder_for
from icada.bench.references import BenchError, Reference, elastica, scene_reference
from icada.bench.report import fastest, plot, recommend, to_json, to_markdown
from icada.bench.runner import Sample, Setting, run_bench, settings_for

__all__ = [
    "AXES",
    "LADDERS",
    "BenchError",
    "Ladder",
    "Reference",
    "Sample",
    "Setting",
    "elastica",
    "fastest",
    "ladder_for",
    "plot",
    "recommend",
    "run_bench",
    "scene_reference",
    "settings_for",
    "to_json",
    "to_markdown",
]
