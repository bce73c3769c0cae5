"""An ANCF node attached rigidly to a planar body (FixedJoint with a mesh point).

References: a hub driven at constant ω carrying a stiff cable — its root gradient turns with the
hub and its tip follows the rigid rotation (a pin in its place lets the cable swing: the test
can tell them apart); the Jacobians against central differences.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver.bodies import PlanarBody
from solver.drivers import Driver
from solver.elements import Cable2D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.joints import FixedJoint, PinJoint, PrismaticJoint
from solver.markers import BodyPoint, GroundPoint, MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

R_HUB, LEN, OMEGA = 0.1, 0.3, 4.0  # hub radius, cable length [m], hub speed [rad/s]


def _system(joint_cls, E=1e11):
    el = Cable2D(section=Section.rectangle(0.02, 0.01))
    mesh = Mesh.straight(el, LEN, 3, origin=(R_HUB, 0.0))
    model = AncfModel(mesh, "cable-eb", Material(E=E, rho=1000.0), gravity=(0.0, -9.81))
    hub = PlanarBody("hub", 1.0, 0.01, angle=0.3)
    root = MeshPoint(0, (0.0,))
    # the hub point at the cable root: (R_HUB, 0) in world at θ = 0.3 → body frame
    c, s = np.cos(0.3), np.sin(0.3)
    s_body = (c * R_HUB, -s * R_HUB)
    joint = joint_cls(BodyPoint("hub", s_body), root, name="root")
    drivers = [Driver("hub", "x", position=0.0), Driver("hub", "y", position=0.0),
               Driver("hub", "theta", velocity=OMEGA)]
    return MultibodySystem(model, [hub], joints=[joint], drivers=drivers), model


def _rigid_start(system, model):
    """Initial state in the rigid rotation: the cable's nodal velocities ``ω × e``."""
    q0, v0 = system.initial_state()
    e0 = model.mesh.q0.reshape(-1, 2, 2)
    v0[system.mesh_slice] = (OMEGA * np.stack([-e0[..., 1], e0[..., 0]], axis=-1)).reshape(-1)
    return q0, v0


def test_attached_cable_turns_with_the_hub():
    system, model = _system(FixedJoint)
    t_end = 0.4
    q0, v0 = _rigid_start(system, model)
    res = simulate(system, (0.0, t_end), q0, v0, method="hht", output_times=[0.0, t_end],
                   h=1e-3, newton_tol=1e-11)
    assert res.success, res.message
    e = model.coordinates(t_end, res.q[-1, system.mesh_slice])[0].reshape(-1, 2, 2)
    a = OMEGA * t_end
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    tip = R @ [R_HUB + LEN, 0.0]
    root_dir = e[0, 1] / np.linalg.norm(e[0, 1])
    np.testing.assert_allclose(root_dir, R @ [1.0, 0.0], atol=1e-7)
    np.testing.assert_allclose(e[-1, 0], tip, atol=1e-5 * LEN)  # stiff: rigid to 1e-5


def test_a_pin_in_its_place_lets_the_cable_swing():
    system, model = _system(PinJoint)
    q0, v0 = _rigid_start(system, model)
    res = simulate(system, (0.0, 0.4), q0, v0, method="hht", output_times=[0.0, 0.4], h=1e-3)
    assert res.success, res.message
    e = model.coordinates(0.4, res.q[-1, system.mesh_slice])[0].reshape(-1, 2, 2)
    a = OMEGA * 0.4
    tip = np.array([np.cos(a), np.sin(a)]) * (R_HUB + LEN)
    assert np.linalg.norm(e[-1, 0] - tip) > 0.05


def test_attachment_jacobians_are_exact():
    system, _ = _system(FixedJoint, E=1e6)
    rng = np.random.default_rng(5)
    q = system.initial_state()[0] + 0.01 * rng.standard_normal(system.n)
    t, lam = 0.2, rng.standard_normal(system.n_constraints)
    h = 1e-6
    eye = np.eye(system.n)
    J = system.constraint_jacobian(t, q).toarray()
    Jfd = np.array([(system.constraints(t, q + h * e) - system.constraints(t, q - h * e)) / (2 * h)
                    for e in eye]).T
    np.testing.assert_allclose(J, Jfd, atol=1e-7 * np.abs(J).max())
    H = system.constraint_force_jacobian(t, q, lam).toarray()
    g = lambda x: system.constraint_jacobian(t, x).toarray().T @ lam  # noqa: E731
    Hfd = np.array([(g(q + h * e) - g(q - h * e)) / (2 * h) for e in eye]).T
    np.testing.assert_allclose(H, Hfd, atol=1e-6 * np.abs(Hfd).max())


def test_attachment_refusals():
    el = Cable2D(section=Section.rectangle(0.02, 0.01))
    model = AncfModel(Mesh.straight(el, LEN, 2), "cable-eb", Material(E=1e6, rho=1000.0))
    ends = MeshPoint(0, (0.0,)), MeshPoint(1, (LEN / 2,))
    with pytest.raises(SolverError, match="two mesh points are joined by the mesh's rigid joint"):
        MultibodySystem(model, joints=[FixedJoint(*ends, name="j")])
    with pytest.raises(SolverError, match="angle must be 0"):
        MultibodySystem(model, joints=[FixedJoint(GroundPoint((0.0, 0.0)), ends[0], 0.1, "j")])
    with pytest.raises(SolverError, match="prismatic joint is between bodies"):
        MultibodySystem(model, joints=[PrismaticJoint(GroundPoint((0.0, 0.0)), ends[0],
                                                      name="j")])
