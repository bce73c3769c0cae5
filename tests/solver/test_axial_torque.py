"""A torque about a beam's own axis: angular momentum balance and the exact tangent."""

from __future__ import annotations

import numpy as np
import pytest

from solver.elements import Beam3D, Cable3D, Section
from solver.errors import SolverError
from solver.force_elements import AxialTorque
from solver.forces import Material
from solver.markers import MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

LEN, TAU = 0.5, 1e-4  # m, N·m (α ≈ 3 rad/s²: a slow spin, where HHT keeps L to 1e-6)


def _beam(E=1e7):
    mesh = Mesh.straight(Beam3D(section=Section.rectangle(0.02, 0.03)), LEN, 2)
    return AncfModel(mesh, "continuum", Material(E=E, rho=1000.0))


def test_free_beam_gains_angular_momentum_at_the_torque_rate():
    model = _beam()
    torque = AxialTorque(MeshPoint(1, (LEN / 2,)), TAU, scale=None, name="motor")
    system = MultibodySystem(model, forces=[torque])
    q0, v0 = system.initial_state()
    times = np.linspace(0.0, 0.3, 4)
    res = simulate(system, (0.0, 0.3), q0, v0, method="hht", output_times=times, h=1e-3,
                   newton_tol=1e-12)
    assert res.success, res.message
    for t, q, v in zip(times, res.q, res.v, strict=True):
        p, L = system.momentum(t, q, v)
        np.testing.assert_allclose(p, 0.0, atol=1e-12)
        np.testing.assert_allclose(L, [TAU * t, 0.0, 0.0], atol=1e-6 * TAU * 0.3)
    e = model.coordinates(0.3, res.q[-1])[0].reshape(-1, 4, 3)
    ry = e[-1, 2] / np.linalg.norm(e[-1, 2])
    assert ry[2] > 0.05  # the loaded end's section turned about +x


def test_tangent_is_exact():
    model = _beam(E=1e5)
    system = MultibodySystem(model, forces=[AxialTorque(MeshPoint(1, (0.1,)), TAU, name="m")])
    rng = np.random.default_rng(2)
    q = system.initial_state()[0] + 0.02 * rng.standard_normal(system.n)
    v = np.zeros(system.n)
    K = system.tangent(0.0, q, v)[0].toarray()
    f = lambda x: system.forces(0.0, x, v)  # noqa: E731
    h = 1e-7
    Kfd = -np.array([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(system.n)]).T
    np.testing.assert_allclose(K, Kfd, atol=1e-6 * np.abs(Kfd).max())


def test_a_cable_has_no_section_to_twist():
    mesh = Mesh.straight(Cable3D(section=Section.rectangle(0.02, 0.02)), LEN, 2)
    model = AncfModel(mesh, "cable-eb", Material(E=1e7, rho=1000.0))
    with pytest.raises(SolverError, match="cable3d element has no frame"):
        MultibodySystem(model, forces=[AxialTorque(MeshPoint(0, (0.0,)), TAU, name="m")])
