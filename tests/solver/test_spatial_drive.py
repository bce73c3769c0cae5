"""The speed-controlled axle between spatial bodies (solver.spatial_forces.AxleDrive): exact
tangents against central differences at a state off the joint (frames not orthonormal, both
bodies turning), the rate it measures against the bodies' angular velocities, and a free wheel
on a revolute joint spun up to ω_ref as the first-order lag ``ω = ω_ref (1 − e^{−c t/J})``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import SpatialBody
from solver.markers import GroundPoint, SpatialBodyPoint
from solver.multibody import MultibodySystem
from solver.simulate import simulate
from solver.spatial_forces import AxleDrive
from solver.spatial_joints import SpatialFixedJoint, SpatialRevoluteJoint

J = np.diag([0.3, 0.3, 0.5])


def _fd(fun, x0, h):
    return np.array([(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]).T


def _two_bodies():
    bodies = [SpatialBody("chassis", 10.0, np.diag([1.0, 2.0, 3.0])),
              SpatialBody("wheel", 2.0, J, position=(0.5, 0.0, 0.3))]
    drive = AxleDrive("chassis", "wheel", 40.0, -4.0, scale=lambda t: 0.5 + t, name="drive")
    return MultibodySystem(None, bodies, forces=[drive]), drive


def test_tangents_are_exact():
    system, _ = _two_bodies()
    rng = np.random.default_rng(4)
    q, _ = system.initial_state()
    q = q + 0.1 * rng.standard_normal(system.n)
    v = rng.standard_normal(system.n)
    K, C = (M.toarray() for M in system.tangent(0.3, q, v))
    Kfd = -_fd(lambda x: system.forces(0.3, x, v), q, 1e-6)
    Cfd = -_fd(lambda x: system.forces(0.3, q, x), v, 1e-6)
    assert np.abs(K).max() > 1.0 and np.abs(C).max() > 1.0
    np.testing.assert_allclose(K, Kfd, atol=1e-7 * np.abs(Kfd).max())
    np.testing.assert_allclose(C, Cfd, atol=1e-7 * np.abs(Cfd).max())


def test_the_rate_is_the_relative_angular_velocity_about_the_axis():
    """Orthonormal frames turning at ω₁, ω₂: ``ω_rel = w₂·(ω₂ − ω₁)``, so the torque is
    ``c (ω_ref s(t) − ω_rel)``."""
    from scipy.spatial.transform import Rotation

    system, drive = _two_bodies()
    q, v = system.initial_state()
    rng = np.random.default_rng(1)
    w1, w2 = rng.standard_normal(3), rng.standard_normal(3)
    for name, om in (("chassis", w1), ("wheel", w2)):
        i = system.body_index[name]
        A = Rotation.from_rotvec(rng.standard_normal(3)).as_matrix()
        q[i[3:]] = A.T.ravel()
        v[i[3:]] = np.cross(om, A.T).ravel()  # u̇_j = ω × u_j
    a = q[system.body_index["wheel"][9:12]]
    t = 0.2
    assert drive.torque(system.view, t, q, v) == pytest.approx(
        40.0 * (-4.0 * 0.7 - a @ (w2 - w1)), rel=1e-12)


def test_a_free_wheel_spins_up_as_a_first_order_lag():
    c, rate = 25.0, -4.0
    bodies = [SpatialBody("frame", 10.0, np.diag([1.0, 1.0, 1.0])),
              SpatialBody("wheel", 2.0, J, position=(0.0, 0.0, 0.2))]
    joints = [SpatialFixedJoint(GroundPoint((0.0, 0.0, 0.0)), SpatialBodyPoint("frame"),
                                name="ground"),
              SpatialRevoluteJoint(SpatialBodyPoint("frame", (0.0, 0.0, 0.2)),
                                   SpatialBodyPoint("wheel"), (0.0, 0.0, 1.0), name="axle")]
    system = MultibodySystem(None, bodies, joints=joints,
                             forces=[AxleDrive("frame", "wheel", c, rate)])
    q0, v0 = system.initial_state()
    times = [0.01, 0.02, 0.04]
    res = simulate(system, (0.0, 0.04), q0, v0, method="hht", alpha=-0.1, h=2e-4,
                   output_times=times)
    assert res.success, res.message
    iw = system.body_index["wheel"]
    for k, t in enumerate(times):
        om = SpatialBody.body_angular_velocity(res.q[k][iw], res.v[k][iw])
        assert om[2] == pytest.approx(rate * (1 - math.exp(-c * t / J[2, 2])), rel=2e-3)
        assert abs(om[0]) + abs(om[1]) < 1e-9
