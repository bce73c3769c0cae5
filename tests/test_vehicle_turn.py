"""The full vehicle in 3-D with spatial rigid bodies, toward cornering (issue 12, docs/vehicle.md
§9.6).

samples/vehicle/full_vehicle_turn.toml (written by samples/vehicle/make_vehicle_turn.py from
full_vehicle_3d.toml) is checked against its generator, counted by hand, and run for a very short
settle next to the planar-body full vehicle: before the drive's ramp the sprockets' axle drives
hold them to the chassis within τ/c (the planar scene's drivers hold them exactly), so the
spatial bodies' chassis must drop as the planar bodies' and stay upright and centred.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from icada.scenes import load_scene
from icada.scenes.builder import build, run

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
SCENE = HERE / "full_vehicle_turn.toml"
sys.path.insert(0, str(HERE))

T_SETTLE = 0.02  # s: 10 steps of 2 ms, the chassis drops about 2 mm
SETTINGS = {"output.t_end": T_SETTLE, "output.dt": 0.01, "integrator.step": 2e-3}


@pytest.fixture(scope="module")
def built():
    return build(load_scene(SCENE, SETTINGS))


def test_the_scene_is_what_the_generator_writes():
    import make_vehicle_turn

    assert make_vehicle_turn.scene_text() == SCENE.read_text()


def test_counts(built):
    """By hand: the tracks as full_vehicle_3d's (2 × 768 coordinates, 128 eb_pins eliminating
    512 equations: 1024 left). 27 spatial bodies × 12 natural coordinates = 324: 1348
    coordinates, no drivers (the sprockets' speeds are axle drives, forces). Equations: each
    body's 6 orthonormality conditions (162); per side the sprocket's axle, 5 arm pivots, 5
    wheel axles and the idler's axle revolute (12 × 5 = 60), the idler's slide prismatic (5):
    65, both sides 130; 292 in all. DOF 1348 − 292 = 1056: the planar-body vehicle's 1051, plus
    the chassis's roll, yaw and lateral motion, plus the two sprockets' rotations (driven
    coordinates there, speed-controlled here)."""
    model = built.model
    kinds = Counter(type(j).__name__ for j in model.joints)
    counts = {
        "coordinates": model.n, "bodies": len(model.bodies), "drivers": len(model.drivers),
        "pin equations eliminated": built.n_constraints_eliminated,
        "equations": model.n_constraints, "degrees of freedom": model.n - model.n_constraints,
    }
    assert counts == {"coordinates": 1348, "bodies": 27, "drivers": 0,
                      "pin equations eliminated": 512, "equations": 292,
                      "degrees of freedom": 1056}
    assert kinds == {"RigidBodyConstraint": 27, "SpatialRevoluteJoint": 24,
                     "SpatialPrismaticJoint": 2}
    J = np.asarray(model.body("chassis").inertia)
    np.testing.assert_allclose(np.diag(J), [1786.92, 10449.67, 10721.22])  # Table I


def test_a_short_settle_drops_as_the_planar_bodies_vehicle(built):
    """Straight, before the drive's ramp: the spatial bodies' chassis drops, pitches and moves
    as the planar bodies' (full_vehicle_3d.toml, the same settings) and stays centred and
    upright. Measured (0.02 s, ``python benchmarks/scenes/bench_vehicle_turn.py --settle
    0.02``): drop 2.15 mm, the drops agree to 6.3e-10 m, x to 1.9e-10 m, the pitch to 1.7e-9
    rad (the axle drives' τ/c lag: a sprocket turns while the planar drivers hold it); the
    chassis's lateral position 2e-18 m and its axis w off z by 7e-17. Bounds about 100 × those
    (the lateral ones: round-off). About 100 s CPU (the two settles)."""
    spatial = run(built, report=None)
    planar = run(build(load_scene(HERE / "full_vehicle_3d.toml", SETTINGS)), report=None)
    assert spatial.success and planar.success
    s, p = spatial.probes["chassis"], planar.probes["chassis"]
    drop, drop_p = s[0, 1] - s[:, 1], p[0, 1] - p[:, 1]
    assert drop[-1] > 1e-3  # the chassis goes down
    np.testing.assert_allclose(drop, drop_p, atol=6e-8)
    np.testing.assert_allclose(s[:, 0], p[:, 0], atol=2e-8)
    np.testing.assert_allclose(np.arctan2(s[:, 4], s[:, 3]), p[:, 2], atol=2e-7)  # pitch
    assert np.abs(s[:, 2]).max() < 1e-12  # centred: the two sides mirror each other
    np.testing.assert_allclose(s[:, 9:12], np.tile([0.0, 0.0, 1.0], (len(s), 1)),
                               atol=1e-12)  # w along z: no roll, no yaw
