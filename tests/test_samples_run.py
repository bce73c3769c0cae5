"""Every scene file shipped at the top of samples/ (and the tutorial's) builds and runs.

The runs are cut to a few output steps; the physics of each scene is asserted elsewhere
(tests/test_verification.py, tests/test_drives.py). Here the checks are that a scene a user copies
from samples/ is valid, starts from its CAD file, and moves under its loads without a non-finite
value.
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


def test_icada_simulate_runs_a_drive_scene_into_a_plottable_file(tmp_path, capsys):
    # the drive and mechanism scenes are scenes like any other; the T mechanism of thesis
    # §2.6.2 is cut to 0.03 s (copied beside its CAD file)
    import json
    import shutil

    from icada.cli import main
    from icada.viz import load_run

    src = ROOT / "samples" / "drives"
    for name in ("t_mechanism.step", "t_mechanism.json"):
        shutil.copy(src / name, tmp_path / name)
    text = (src / "t_junction.toml").read_text()
    assert "t_end = 2.0\n" in text
    scene = tmp_path / "t_junction.toml"
    scene.write_text(text.replace("t_end = 2.0\n", "t_end = 0.03\n"))
    out = tmp_path / "tj.h5"
    assert main(["simulate", str(scene), "-o", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n_elements"] == 7 and summary["t_end"] == pytest.approx(0.03)
    assert set(summary["probes"]) >= {"point_b", "point_c"}
    run = load_run(out)
    assert run.mesh.n_elements == 7 and run.times[-1] == pytest.approx(0.03)
    assert np.all(np.isfinite(run.e))
