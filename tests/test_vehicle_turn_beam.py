"""The cornering vehicle on fully parameterised links (issue 12, docs/vehicle.md §9.8).

samples/vehicle/full_vehicle_turn_beam.toml (``make_vehicle_turn.py --element beam3d``, from
full_vehicle_3d_beam.toml by the code that turns the cable3d vehicle spatial): both tracks of 64
beam3d links closed by spatial pins (Eq. 3.10), every rigid body spatial. Checked here: the file
against its generator, the counts derived from the element, the pin and the joints' equations,
and a very short straight settle against the planar-body beam3d vehicle. About 45 s CPU
(two short settles of the 2.4k- and 2.6k-coordinate scenes).
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from icada.scenes import load_scene
from icada.scenes.builder import build, run
from solver.elements import Beam3D
from tests.test_vehicle_3d import track_counts

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
SCENE = HERE / "full_vehicle_turn_beam.toml"
sys.path.insert(0, str(HERE))

T_SETTLE = 0.02  # s: 10 steps of 2 ms, the chassis drops about 2.1 mm
SETTINGS = {"output.t_end": T_SETTLE, "output.dt": 0.01, "integrator.step": 2e-3}


@pytest.fixture(scope="module")
def built():
    return build(load_scene(SCENE, SETTINGS))


def test_the_scene_is_what_the_generator_writes():
    import make_vehicle_turn

    assert make_vehicle_turn.scene_text("beam3d") == SCENE.read_text()


def test_counts(built):
    """From the definitions: a beam3d link is one two-node element of r, r_x, r_y, r_z (24
    coordinates), 64 per track; a spatial pin shares r and the gradient along the pin axis (6
    equations), 64 per track: 2 × (64 × 24 − 64 × 6) = 2304 mesh coordinates. 27 spatial bodies
    × 12 natural coordinates (r and the frame's three unit vectors) = 324: 2628, no drivers
    (axle drives). Equations: 6 orthonormality conditions per body (162); per side 12 spatial
    revolute joints (sprocket, 5 arm pivots, 5 wheel axles, idler) and the idler's prismatic
    slide, 5 equations each (65), both sides 130: 292. DOF 2628 − 292 = 2336: the planar-body
    beam3d vehicle's 2331 plus the chassis's roll, yaw and lateral motion and the two
    sprockets' rotations."""
    per_link, per_pin, per_body = 2 * len(Beam3D.node_kinds) * 3, 3 + 3, 3 + 3 * 3
    links, pins, bodies, joints, per_joint = 64, 64, 27, 26, 5
    orthonormality = 6 * bodies
    n = 2 * (links * per_link - pins * per_pin) + per_body * bodies
    equations = orthonormality + per_joint * joints
    expected = {"links": [links, links], "coordinates per track": [links * per_link] * 2,
                "pin joints eliminated": 2 * pins, "pin equations eliminated": 2 * pins * per_pin,
                "drivers eliminated": 0, "coordinates after elimination": n,
                "remaining joints": bodies + joints, "remaining equations": equations,
                "degrees of freedom": n - equations}
    model = built.model
    counts = track_counts(built)
    print("cornering vehicle, beam3d links:", counts)
    assert counts == expected
    assert (n, equations, n - equations) == (2628, 292, 2336)
    assert Counter(type(j).__name__ for j in model.joints) == {
        "RigidBodyConstraint": 27, "SpatialRevoluteJoint": 24, "SpatialPrismaticJoint": 2}
    assert {j.kind for m in model.models for j in m.mesh.constraints.joints} == {"spatial_pin"}
    assert [m.mesh.element.name for m in model.models] == ["beam3d", "beam3d"]


def test_a_short_settle_moves_as_the_planar_bodies_vehicle(built):
    """Straight, before the drive's ramp: the spatial bodies' chassis drops, pitches and moves
    forward as the planar bodies' of full_vehicle_3d_beam.toml (the same settings) and stays
    centred and upright. Measured (0.02 s, ``python benchmarks/scenes/bench_vehicle_turn.py
    --settle 0.02 --scene beam``): drop 2.147 mm, the drops agree to 1.2e-10 m, x to 8e-11 m,
    the pitch to 3.1e-10 rad (the cable3d scenes: 6.3e-10, 1.9e-10, 1.7e-9; what differs is
    the axle drives' τ/c lag where the planar drivers hold the sprockets exactly, and the
    Newton tolerance), the chassis's lateral position 3e-17 m, its axis w off z by 5e-17.
    Bounds about 100 × those (the lateral ones: round-off). About 45 s CPU (the two settles)."""
    spatial = run(built, report=None)
    planar = run(build(load_scene(HERE / "full_vehicle_3d_beam.toml", SETTINGS)), report=None)
    assert spatial.success and planar.success
    s, p = spatial.probes["chassis"], planar.probes["chassis"]
    drop, drop_p = s[0, 1] - s[:, 1], p[0, 1] - p[:, 1]
    print("drop, x, pitch differences:", np.abs(drop - drop_p).max(),
          np.abs(s[:, 0] - p[:, 0]).max(), np.abs(np.arctan2(s[:, 4], s[:, 3]) - p[:, 2]).max(),
          "lateral, tilt:", np.abs(s[:, 2]).max(), np.abs(s[:, 9:11]).max())
    assert drop[-1] > 1e-3  # the chassis goes down
    np.testing.assert_allclose(drop, drop_p, atol=1.5e-8)
    np.testing.assert_allclose(s[:, 0], p[:, 0], atol=1e-8)
    np.testing.assert_allclose(np.arctan2(s[:, 4], s[:, 3]), p[:, 2], atol=3e-8)  # pitch
    assert np.abs(s[:, 2]).max() < 1e-12  # centred: the two sides mirror each other
    np.testing.assert_allclose(s[:, 9:12], np.tile([0.0, 0.0, 1.0], (len(s), 1)),
                               atol=1e-12)  # w along z: no roll, no yaw
