"""Run a shipped scene to a short horizon through the public scene API (regression helper)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def run_scene_short(path: Path, horizon: float | None):
    """``(t, q, probes)`` at the last output time of the scene at ``path`` run to ``horizon``.

    ``horizon`` None runs the whole scene (static load stepping scenes are short).
    Probes are the values at the last output time.
    """
    from icada.commands.simulate import _is_drive_scene

    if _is_drive_scene(str(path)):
        from icada.scenes.drives import build_drive_scene, load_drive_scene
        from solver.simulate import simulate

        scene = load_drive_scene(path)
        system, q0, v0, probes = build_drive_scene(scene)
        t_end = float(scene.times[-1]) if horizon is None else horizon
        times = scene.times[scene.times <= t_end * (1 + 1e-12)]
        if times[-1] < t_end * (1 - 1e-12):
            times = np.append(times, t_end)
        res = simulate(system, (0.0, t_end), q0, v0, method=scene.method, output_times=times,
                       probes=probes, **scene.options)
    else:
        from icada.scenes import load_scene
        from icada.scenes.builder import build, run

        res = run(build(load_scene(path)), t_end=horizon, report=None)
    res.raise_for_status()
    return res.t[-1], res.q[-1], {k: np.asarray(v)[-1] for k, v in res.probes.items()}
