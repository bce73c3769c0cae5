"""A drive scene swept over its contact friction on the local Dask default (issue 11)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icada.sweep import SweepError, sweep

SCENE = Path(__file__).resolve().parents[1] / "samples" / "drives" / "belt_drive_cable.toml"
SHORT = {"output.t_end": 0.02, "output.dt": 0.01}


def test_drive_scene_swept_over_friction(tmp_path):
    table = sweep(SCENE, {"contacts.belt.mu": [0.8, 1.2]}, directory=tmp_path / "study",
                  n_workers=2, as_frame=False, fixed=SHORT)
    assert list(table["status"]) == ["complete", "complete"]
    assert list(table["contacts.belt.mu"]) == [0.8, 1.2]
    # the drive's own probes are the study's outputs; friction changes how the belt slips
    slip = [c for c in table.dtype.names if c.startswith("max_slip")]
    assert slip and not np.isclose(table[slip[0]][0], table[slip[0]][1], rtol=1e-6)
    from icada.viz import load_run

    run = load_run(next((tmp_path / "study").glob("*.h5")))  # a run file pictures can read
    assert run.times[-1] == pytest.approx(0.02) and len(run.pulleys()) == 2


def test_drive_sweep_refuses_a_key_naming_nothing(tmp_path):
    with pytest.raises(SweepError, match=r"--vary contacts.belt.muu: 'muu' is not a key of "
                                         r"\[contacts.belt\]"):
        sweep(SCENE, {"contacts.belt.muu": [0.8]}, directory=tmp_path / "s", fixed=SHORT)
