"""Design studies: parameter sweeps of a scene, run in parallel on Dask (docs/sweeps.md).

Every run is one scene simulation with some keys overridden (dotted paths such as ``material.E``);
its results file is named by a hash of its resolved scene, so a study started again skips the runs
already complete. The study table (``study.csv``, ``study.h5``) collects the parameters, status,
one-line error, steps, wall time and chosen probe statistics of every run.

The package itself is callable, ``icada.sweep(scene, vary, ...)`` being :func:`sweep`:

>>> import icada.sweep
>>> icada.sweep.__call__.__doc__.splitlines()[0]
'Same as :func:`icada.sweep.sweep`.'
>>> from icada.sweep import parse_vary
>>> parse_vary("geometry.n_elements=2:8:4").values
(2, 4, 6, 8)
>>> parse_vary("material.E=log:1e9:1e11:3").values
(1000000000.0, 10000000000.0, 100000000000.0)
"""

from __future__ import annotations

import sys
import types

from icada.sweep.api import Progress, run_study, sweep
from icada.sweep.params import DESIGNS, Parameter, SweepError, design, parse_vary
from icada.sweep.runner import STATS
from icada.sweep.study import Run, Study, plan, run_id
from icada.sweep.table import read_table, to_frame

__all__ = [
    "DESIGNS",
    "STATS",
    "Parameter",
    "Progress",
    "Run",
    "Study",
    "SweepError",
    "design",
    "parse_vary",
    "plan",
    "read_table",
    "run_id",
    "run_study",
    "sweep",
    "to_frame",
]


class _CallableModule(types.ModuleType):
    """This package, callable: ``icada.sweep(...)`` runs :func:`sweep` (the issue's API) while
    ``icada.sweep.<name>`` keeps naming the package contents."""

    def __call__(self, *args, **kwargs):
        """Same as :func:`icada.sweep.sweep`."""
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
