"""Spatial revolute, prismatic and fixed joints between markers.

References: a rigid pendulum about a tilted axis against its one-degree-of-freedom equation in
the joint angle (scipy, written here); a block sliding down a tilted guide against ½ (g·a) t²;
the constraint and force Jacobians against central differences, on spatial bodies and on an
ANCF beam3d mesh.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from solver.bodies import SpatialBody
from solver.elements import Beam3D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.markers import GroundPoint, MeshPoint, SpatialBodyPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate
from solver.spatial_joints import SpatialFixedJoint, SpatialPrismaticJoint, SpatialRevoluteJoint

G = np.array([0.0, 0.0, -9.81])
M, JB = 2.0, np.diag([0.01, 0.02, 0.03])  # kg, kg·m² in body axes


def _rodrigues(a: np.ndarray, th: float) -> np.ndarray:
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def test_pendulum_about_a_tilted_axis_follows_the_one_dof_equation():
    a = np.array([0.0, 1.0, 0.4]) / np.linalg.norm([0.0, 1.0, 0.4])
    rho0 = np.array([0.3, 0.0, 0.0])  # pivot → centre of mass, normal to the axis
    body = SpatialBody("rod", M, JB, position=tuple(rho0), gravity=tuple(G))
    joint = SpatialRevoluteJoint(GroundPoint((0.0, 0.0, 0.0)),
                                 SpatialBodyPoint("rod", tuple(-rho0)), axis=tuple(a), name="hinge")
    system = MultibodySystem(None, [body], joints=[joint])
    assert system.n_constraints == 5 + 6  # the hinge and the body's orthonormality
    t_end = 0.6
    times = np.linspace(0.0, t_end, 7)
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, t_end), q0, v0, method="hht", output_times=times, h=1e-3,
                   newton_tol=1e-12)
    assert res.success, res.message
    Ia = a @ JB @ a + M * rho0 @ rho0  # body axes = world axes at rest

    def rhs(t, y):
        rho = _rodrigues(a, y[0]) @ rho0
        return [y[1], a @ np.cross(rho, M * G) / Ia]

    ref = solve_ivp(rhs, (0.0, t_end), [0.0, 0.0], t_eval=times, rtol=1e-11, atol=1e-12)
    com_ref = np.array([_rodrigues(a, th) @ rho0 for th in ref.y[0]])
    com = res.q[:, system.body_index["rod"][:3]]
    swing = np.linalg.norm(com_ref - rho0, axis=1).max()
    assert swing > 0.1
    err = np.abs(com - com_ref).max()
    assert err < 2e-3 * swing, err / swing
    # the body rotates about the axis only: its frame is the axis rotation of the reference
    A = SpatialBody.rotation_matrix(res.q[-1, system.body_index["rod"]])
    np.testing.assert_allclose(A, _rodrigues(a, ref.y[0, -1]), atol=1e-3)


def test_block_slides_down_a_tilted_guide():
    a = np.array([1.0, 0.0, -0.5]) / np.linalg.norm([1.0, 0.0, -0.5])
    body = SpatialBody("block", M, JB, position=(0.0, 0.0, 0.0), gravity=tuple(G))
    guide = SpatialPrismaticJoint(GroundPoint((0.0, 0.1, 0.0)),
                                  SpatialBodyPoint("block", (0.05, 0.0, 0.02)), axis=tuple(a),
                                  name="guide")
    system = MultibodySystem(None, [body], joints=[guide])
    t_end = 0.5
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, t_end), q0, v0, method="hht", output_times=[0.0, t_end],
                   h=1e-3, newton_tol=1e-12)
    assert res.success, res.message
    x = res.q[-1, system.body_index["block"]]
    expected = 0.5 * (G @ a) * t_end**2 * a
    np.testing.assert_allclose(x[:3], expected, atol=1e-6)
    np.testing.assert_allclose(SpatialBody.rotation_matrix(x), np.eye(3), atol=1e-9)


def _beam_system(joint_cls, **kw):
    el = Beam3D(section=Section.rectangle(0.02, 0.01))
    mesh = Mesh.straight(el, 0.5, 2, origin=(0.0, 0.0, 0.0))
    model = AncfModel(mesh, "continuum", Material(E=1e7, rho=1000.0))
    R = _rodrigues(np.array([0, 0, 1.0]), 0.3)
    body = SpatialBody("box", M, JB, position=tuple(np.array([0.5, 0, 0]) + R @ [0.1, 0, 0]),
                       rotation=tuple(map(tuple, R)))
    joint = joint_cls(MeshPoint(1, (0.25, 0.0, 0.0)), SpatialBodyPoint("box", (-0.1, 0.0, 0.0)),
                      axis=(0.0, 1.0, 0.0), name="j", **kw)
    return MultibodySystem(model, [body], joints=[joint])


@pytest.mark.parametrize("cls", [SpatialRevoluteJoint, SpatialPrismaticJoint, SpatialFixedJoint])
def test_jacobians_are_exact_on_a_beam_and_a_body(cls):
    system = _beam_system(cls)
    q0, _ = system.initial_state()
    assert np.abs(system.constraints(0.0, q0)).max() < 1e-12  # the reference satisfies them
    rng = np.random.default_rng(3)
    q = q0 + 0.02 * rng.standard_normal(system.n)
    lam = rng.standard_normal(system.n_constraints)
    J = system.constraint_jacobian(0.0, q).toarray()
    h = 1e-6
    eye = np.eye(system.n)
    Jfd = np.array([(system.constraints(0.0, q + h * e) - system.constraints(0.0, q - h * e))
                    / (2 * h) for e in eye]).T
    np.testing.assert_allclose(J, Jfd, atol=1e-7 * np.abs(J).max())
    H = system.constraint_force_jacobian(0.0, q, lam).toarray()
    g = lambda x: system.constraint_jacobian(0.0, x).toarray().T @ lam  # noqa: E731
    Hfd = np.array([(g(q + h * e) - g(q - h * e)) / (2 * h) for e in eye]).T
    np.testing.assert_allclose(H, Hfd, atol=1e-6 * np.abs(Hfd).max())


def test_joint_inputs_are_refused_in_one_line():
    with pytest.raises(SolverError, match="joint 'j': axis must be 3 finite numbers"):
        SpatialRevoluteJoint(GroundPoint((0, 0, 0)), GroundPoint((0, 0, 0)), axis=(0, 0, 0),
                             name="j")
    from solver.elements import Cable3D

    mesh = Mesh.straight(Cable3D(section=Section.rectangle(0.01, 0.01)), 0.5, 2)
    model = AncfModel(mesh, "cable-eb", Material(E=1e7, rho=1000.0))
    joint = SpatialRevoluteJoint(MeshPoint(0, (0.0,)), GroundPoint((0.0, 0.0, 0.0)), name="j")
    with pytest.raises(SolverError, match="cable3d element has no frame"):
        MultibodySystem(model, joints=[joint])
