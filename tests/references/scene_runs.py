"""Run a shipped scene to a short horizon through the public scene API (regression helper)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def run_scene_short(path: Path, horizon: float | None):
    """``(t, q, probes)`` at the last output time of the scene at ``path`` run to ``horizon``.

    ``horizon`` None runs the whole scene (static load stepping scenes are short).
    Probes are the values at the last output time.
    """
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    res = run(build(load_scene(path)), t_end=horizon, report=None)
    res.raise_for_status()
    return res.t[-1], res.q[-1], {k: np.asarray(v)[-1] for k, v in res.probes.items()}
