"""``load_scene`` called from Python is bounded as ``icada simulate`` is (issue 15)."""

from __future__ import annotations

import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.parse import MAX_SCENE_BYTES
from tests.test_plot_cli import SHAKE


def _scene(tmp_path, text=SHAKE):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_counts_and_steps_are_bounded_from_python(tmp_path):
    for key, value, match in [
        ("n_outputs = 5", "n_outputs = 1000000000", "[output] n_outputs = 1e+09 is too large"),
        ("n_outputs = 5", "dt = 1e-300", "[output] dt = 1e-300 gives 2e+299 outputs"),
        ("n_elements = 2", "n_elements = 10000000", "[geometry] n_elements = 1e+07 is too large"),
        ("step = 0.01", "step = 1e-12", "[integrator] step = 1e-12 needs 2e+11 steps"),
    ]:
        assert key in SHAKE
        path = _scene(tmp_path, SHAKE.replace(key, value))
        with pytest.raises(SceneError) as info:
            load_scene(path)
        msg = str(info.value)
        assert msg.startswith(f"{path}: ") and match in msg and "\n" not in msg


def test_overrides_are_bounded_too(tmp_path):
    path = _scene(tmp_path)
    assert load_scene(path).output.t_end == pytest.approx(0.2)  # the scene itself is fine
    with pytest.raises(SceneError, match=r"\[output\] n_outputs = 1e\+08 is too large"):
        load_scene(path, {"output.n_outputs": 10**8})


def test_a_huge_file_is_refused_without_reading_it_all(tmp_path):
    big = tmp_path / "big.toml"
    with big.open("wb") as fh:  # sparse: no disk or time spent
        fh.truncate(64 * MAX_SCENE_BYTES)
    with pytest.raises(SceneError, match=r"big\.toml: larger than 16 MiB, not a scene file"):
        load_scene(big)
    with pytest.raises(SceneError, match="larger than 16 MiB"):
        load_scene("/dev/zero")
