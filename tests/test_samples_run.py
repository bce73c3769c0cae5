"""Every scene file shipped at the top of samples/ (and the tutorial's) builds and runs.

The runs are cut to a few output steps; the physics of each scene is asserted elsewhere
(tests/test_verification.py, tests/test_drives.py). Here the checks are that a scene a user copies
from samples/ is valid, starts from its CAD file, and moves under its loads without a non-finite value.
"""

from pathlib import Path

import numpy as np
import pytest

from icada.scenes import load_scene
from icada.scenes.builder import build, run

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted(ROOT.glob("samples/*.toml")) + sorted(ROOT.glob("docs/tutorial/*.toml"))


def test_there_are_sample_scenes():
    assert any(p.parent.name == "samples" for p in SCENES)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: str(p.relative_to(ROOT)))
def test_sample_scene_runs(path):
    scene = load_scene(path)
    b = build(scene)
    times = scene.output.times
    result = run(b, t_end=times[min(3, len(times) - 1)])
    assert result.success, result.message
    assert np.all(np.isfinite(result.q)) and np.all(np.isfinite(result.v))
    # gravity or loads act, so the state leaves the reference configuration
    assert np.abs(result.q[-1] - result.q[0]).max() > 0
