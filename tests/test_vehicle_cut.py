"""The thesis's model (2) of the half vehicle: flexible links, the loop cut at one pin and closed
by a very stiff spring (samples/vehicle/half_vehicle_cut.toml, written by make_vehicle.py),
against model (3), the closed ANCF loop (half_vehicle.toml), and the ``omit_joints`` key of a
``mesh`` geometry that cuts it.

Counts by hand; a short settle of both (0.03 s, about 10 s each on an idle machine): the same
chassis motion, and the cut spring carries the closed loop's pin force.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
sys.path.insert(0, str(HERE))

import make_vehicle  # noqa: E402

T_END = 0.03  # s


def test_the_cut_scene_is_what_the_generator_writes():
    assert make_vehicle.scene_text(cut=True) == (HERE / "half_vehicle_cut.toml").read_text()


def test_omit_joints_names_single_joints_of_a_mesh_file():
    scene = HERE / "half_vehicle.toml"
    with pytest.raises(SceneError, match=r"omit_joints: 'track pin 65' names no single joint "
                                         r"of the mesh file 'track_links.h5'"):
        build(load_scene(scene, {"geometry.omit_joints": ["track pin 65"]}))
    with pytest.raises(SceneError, match="omit_joints names a joint twice"):
        load_scene(scene, {"geometry.omit_joints": ["track pin 1", "track pin 1"]})
    with pytest.raises(SceneError, match="omit_joints"):  # only a mesh file has named joints
        load_scene(scene, {"geometry.type": "cad", "geometry.file": "track.step",
                           "geometry.omit_joints": ["track pin 1"]})


@pytest.fixture(scope="module")
def models():
    over = {"output.t_end": T_END, "output.dt": 0.01}
    closed = build(load_scene(HERE / "half_vehicle.toml", {
        **over, "probes.pin64": {"quantity": "pin_force", "joint": make_vehicle.CUT_PIN}}))
    cut = build(load_scene(HERE / "half_vehicle_cut.toml", over))
    return closed, cut


def test_counts_of_the_cut_loop(models):
    """By hand: the cut loop eliminates 63 planar pins (126 equations), so 2 coordinates more
    than the closed loop's 425 remain: 427; the same 13 joints (26 equations) with
    multipliers; DOF 401. Both loops: 64 links, 512 mesh coordinates, 14 bodies."""
    closed, cut = models
    for b, pins, n in ((closed, 64, 425), (cut, 63, 427)):
        assert len(b.mesh.constraints.joints) == pins
        assert b.n_constraints_eliminated == 2 * pins
        assert b.mesh.n_coordinates + 3 * len(b.model.bodies) == 512 + 42
        assert (b.model.n, len(b.model.joints), b.model.n_constraints) == (n, 13, 26)
    names = {j.name for j in closed.mesh.joints} - {j.name for j in cut.mesh.joints}
    assert names == {make_vehicle.CUT_PIN}


def test_the_cut_loop_moves_like_the_closed_loop(models):
    """Settling from the same start: chassis position and height agree to 1 µm (the spring of
    1e10 N/m opens the cut by F/k ≈ 1.4 µm at 14 kN); the force of the cut spring on link 63
    equals the closed loop's pin force on link 63 (from link 63's elastic force: the
    ``pin_force`` probe) within 2 % in magnitude (the probe leaves out link 63's own load share
    at the pin: its weight, inertia and the sprocket's pressure near the tangent point)."""
    closed, cut = models
    a, c = run(closed, report=None), run(cut, report=None)
    assert a.success and c.success
    pa, pc = a.probes["chassis"], c.probes["chassis"]
    assert pa[-1, 1] < pa[0, 1] - 3e-3  # it settles: more than 3 mm down in 0.03 s
    np.testing.assert_allclose(pc[:, :2], pa[:, :2], atol=1e-6)
    spring, pin = c.probes["cut_spring"][-1], a.probes["pin64"][-1, :2]
    print(f"at {T_END} s: cut spring {spring} N, closed loop's pin on link 63 {pin} N, chassis "
          f"|dx|, |dy| {np.abs(pc[-1, :2] - pa[-1, :2])} m")
    assert np.linalg.norm(spring) > 5e3  # the chain is in tension
    assert np.linalg.norm(spring) == pytest.approx(np.linalg.norm(pin), rel=0.02)
    assert spring @ pin / (np.linalg.norm(spring) * np.linalg.norm(pin)) > 0.99  # 8° at most
    gap = np.linalg.norm(spring) / make_vehicle.K_CUT
    assert gap < 2e-6
