"""Momentum of meshes and bodies against rigid-body formulas, and its conservation."""

from __future__ import annotations

import numpy as np

from solver.bodies import PlanarBody, SpatialBody
from solver.elements import Beam3D, Cable2D, Section
from solver.forces import Material
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

RHO, LEN, W, H = 1000.0, 0.6, 0.05, 0.02  # kg/m³, m, section along y and z [m]


def _spin(mesh: Mesh, omega: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Nodal velocities of the rigid rotation ``v = ω × (r − c)`` (gradients: ``ω × r_α``);
    planar meshes: ``ω`` along z, the in-plane components."""
    d = mesh.element.dim
    nodes = np.zeros(mesh.nodes.shape[:2] + (3,))
    nodes[..., :d] = mesh.nodes
    nodes[:, 0] -= centre
    return np.cross(omega, nodes)[..., :d].reshape(-1)


def test_spinning_beam_has_the_rigid_angular_momentum_of_its_box():
    mesh = Mesh.straight(Beam3D(section=Section.rectangle(H, W)), LEN, 3)
    model = AncfModel(mesh, "continuum", Material(E=1e7, rho=RHO))
    system = MultibodySystem(model)
    c = np.array([LEN / 2, 0.0, 0.0])
    m = RHO * LEN * W * H
    widths = {}
    for axis in range(3):
        omega = np.eye(3)[axis] * 2.0
        v = model.Bt @ _spin(mesh, omega, c)  # no joints: B is the identity
        p, L = system.momentum(0.0, mesh.q0, v)
        np.testing.assert_allclose(p, 0.0, atol=1e-12)
        widths[axis] = L[axis] / (2.0 * m)
        np.testing.assert_allclose(np.delete(L, axis), 0.0, atol=1e-12)
    # box inertia about the centre: x (axis) (W² + H²)/12, y (L² + H²)/12, z (L² + W²)/12;
    # the section's extents: which is "width" follows Section.rectangle(extent z, extent y)
    got = sorted(widths.values())
    expected = sorted([(W**2 + H**2) / 12, (LEN**2 + H**2) / 12, (LEN**2 + W**2) / 12])
    np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_bodies_have_their_rigid_momentum():
    J = np.diag([0.1, 0.2, 0.3])
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # 90° about z
    w = np.array([0.3, -1.0, 2.0])
    spatial = SpatialBody("s", 2.0, J, position=(1.0, 2.0, 3.0), rotation=R,
                          velocity=(0.5, 0.0, -1.0), omega=w)
    system = MultibodySystem(None, [spatial])
    q, v = system.initial_state()
    p, L = system.momentum(0.0, q, v)
    r, rd = np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.0, -1.0])
    np.testing.assert_allclose(p, 2.0 * rd)
    np.testing.assert_allclose(L, R @ J @ R.T @ w + 2.0 * np.cross(r, rd), rtol=1e-12)
    planar = PlanarBody("b", 3.0, 0.4, position=(1.0, -2.0), velocity=(0.5, 1.5), omega=-2.0)
    system = MultibodySystem(None, [planar])
    q, v = system.initial_state()
    p, L = system.momentum(0.0, q, v)
    np.testing.assert_allclose(L, [0.4 * -2.0 + 3.0 * (1.0 * 1.5 - (-2.0) * 0.5)])


def test_free_flexible_cable_conserves_momentum_while_it_vibrates():
    mesh = Mesh.straight(Cable2D(section=Section.rectangle(W, H)), LEN, 4)
    model = AncfModel(mesh, "cable-eb", Material(E=2e5, rho=RHO))
    system = MultibodySystem(model)
    # spin about a point off the centre (it also drifts) and a bending velocity
    v = _spin(mesh, np.array([0.0, 0.0, 3.0]), np.array([0.1, 0.0, 0.0]))
    v[1::4] += 0.2 * np.sin(np.pi * mesh.nodes[:, 0, 0] / LEN)  # and a bending velocity
    p0, L0 = system.momentum(0.0, mesh.q0, v)
    assert abs(L0[0]) > 0.01 and np.linalg.norm(p0) > 0.01
    res = simulate(system, (0.0, 0.5), mesh.q0, v, method="hht", output_times=[0.5], h=1e-3,
                   newton_tol=1e-12)
    assert res.success, res.message
    p1, L1 = system.momentum(0.5, res.q[-1], res.v[-1])
    np.testing.assert_allclose(p1, p0, atol=1e-9 * np.linalg.norm(p0))
    np.testing.assert_allclose(L1, L0, rtol=1e-6)  # HHT at h = 1e-3: measured 1.2e-7
