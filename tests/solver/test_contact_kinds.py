"""Contact kinds as items: the ground contact against statics, Coulomb sliding and differences,
several contacts in one system, and a toy kind defined in this file alone that plugs in."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import PlanarBody
from solver.contact import Contact, ContactLaw, GroundContact
from solver.elements import Cable2D, Cable3D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

G = 9.81
RHO, W, T, LEN = 1000.0, 0.02, 0.01, 0.4  # kg/m³, width, thickness, length [m]


def _cable(dim: int, n_el: int = 4, height: float = 0.0, velocity=None):
    el = (Cable2D if dim == 2 else Cable3D)(section=Section.rectangle(W, T))
    origin = np.zeros(dim)
    origin[dim - 1] = height
    mesh = Mesh.straight(el, LEN, n_el, origin=origin)
    g = np.zeros(dim)
    g[dim - 1] = -G
    model = AncfModel(mesh, "cable-eb", Material(E=1e7, rho=RHO), gravity=tuple(g))
    return mesh, model


def _fd(fun, x0, h=1e-7):
    return np.array([(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]).T


@pytest.mark.parametrize("dim", [2, 3])
def test_ground_contact_tangents_are_exact(dim):
    mesh, model = _cable(dim, height=0.004)  # the surface (offset 5 mm) is 1 mm in the ground
    law = ContactLaw(1e8, 2e3, 0.4, 1e4)
    normal = np.zeros(dim)
    normal[dim - 1] = 1.0
    ground = GroundContact(mesh, law, normal=normal * 1.0, offset=T / 2)
    system = MultibodySystem(model, contacts=[ground])
    rng = np.random.default_rng(1)
    q, _ = system.initial_state()
    q = q + 2e-4 * rng.standard_normal(system.n)
    v = 0.05 * rng.standard_normal(system.n)  # slipping and sticking points
    assert (ground.state(system.view, 0.0, q, v).pressure > 0).sum() > 4
    K, C = (A.toarray() for A in system.tangent(0.0, q, v))
    Kfd = -_fd(lambda x: system.forces(0.0, x, v), q)
    Cfd = -_fd(lambda x: system.forces(0.0, q, x), v)
    np.testing.assert_allclose(K, Kfd, atol=1e-6 * np.abs(Kfd).max())
    np.testing.assert_allclose(C, Cfd, atol=1e-6 * np.abs(Cfd).max())


def test_cable_resting_on_the_ground_carries_its_weight():
    """Settled: the ground's resultant equals the weight and the penetration is p/k."""
    mesh, model = _cable(2, height=T / 2)
    k = 1e7
    ground = GroundContact(mesh, ContactLaw(k, 5e3, 0.5, 1e4), offset=T / 2)
    system = MultibodySystem(model, contacts=[ground])
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 0.3), q0, v0, method="hht", h=1e-3, output_times=[0.3])
    assert res.success
    r = ground.state(system.view, 0.3, res.q[-1], res.v[-1])
    weight = RHO * W * T * LEN * G
    assert r.total[1] == pytest.approx(weight, rel=1e-4)
    assert abs(r.total[0]) < 1e-6 * weight
    p = weight / (W * LEN)  # uniform pressure [Pa]
    centre = model.coordinates(0.3, res.q[-1][system.mesh_slice])[0][1]
    assert T / 2 - centre == pytest.approx(p / k, rel=1e-3)


def test_sliding_cable_decelerates_at_mu_g():
    """Coulomb: a cable sliding on the ground loses speed at μ g while it slides."""
    mesh, model = _cable(2, height=T / 2 - 1e-5)
    mu = 0.3
    ground = GroundContact(mesh, ContactLaw(1e8, 2e4, mu, 1e6), offset=T / 2)
    system = MultibodySystem(model, contacts=[ground])
    q0, _ = system.initial_state()
    assert model.B.shape[0] == model.B.shape[1]  # no joints: q of the mesh is e
    v0 = np.zeros(system.n)
    v0[system.mesh_slice][0::4] = 1.0  # node by node [r, r_x]: r moves at 1 m/s along x
    res = simulate(system, (0.0, 0.2), q0, v0, method="hht", h=5e-4, output_times=[0.1, 0.2])
    assert res.success
    vx = [model.coordinates(t, q[system.mesh_slice], v[system.mesh_slice])[1][0]
          for t, q, v in zip(res.t, res.q, res.v, strict=True)]
    np.testing.assert_allclose(vx, [1.0 - mu * G * 0.1, 1.0 - mu * G * 0.2], rtol=2e-3)


def test_two_contacts_and_the_refusals():
    mesh, model = _cable(2, height=0.004)
    a = GroundContact(mesh, ContactLaw(1e7), offset=T / 2, name="floor")
    b = GroundContact(mesh, ContactLaw(1e7), normal=(-1.0, 0.0), point=(0.39, 0.0), name="wall")
    system = MultibodySystem(model, contacts=[a, b])
    q, v = system.initial_state()
    Q = system.forces(0.0, q, v)
    Qa = system.view.mesh_Bt(a.state(system.view, 0.0, q, v).Q)
    Qb = system.view.mesh_Bt(b.state(system.view, 0.0, q, v).Q)
    np.testing.assert_allclose(Q, model.forces(0.0, q, v) + Qa + Qb, atol=1e-12)
    assert system.contact_state(0.0, q, v, name="wall").total[0] < 0  # the wall pushes back
    with pytest.raises(SolverError, match="unique"):
        MultibodySystem(model, contacts=[a, GroundContact(mesh, name="floor")])
    with pytest.raises(SolverError, match="offset must be >= 0"):
        GroundContact(mesh, offset=-1.0)
    other, _ = _cable(2)
    with pytest.raises(SolverError, match="contact 'ground': the contact must use the model's"):
        MultibodySystem(model, contacts=[GroundContact(other)])


class Magnet(Contact):
    """A toy contact kind, defined only here: a body is pulled to a point by ``−k (x − x₀)``
    once it comes within ``reach``; it proves a new kind plugs in with nothing but this class."""

    def __init__(self, body: str, point, k: float, reach: float, name: str = "magnet"):
        self.body, self.point, self.k = body, np.asarray(point), k
        self.reach, self.name = reach, name

    def bind(self, view):
        view.body(self.body, f"contact {self.name!r}")
        self._i = view.body_slices[self.body].start

    def state(self, view, t, q, v, jacobian=False):
        d = q[self._i : self._i + 2] - self.point
        return -self.k * d if np.linalg.norm(d) < self.reach else np.zeros(2)

    def add_forces(self, view, t, q, v, Q):
        Q[self._i : self._i + 2] += self.state(view, t, q, v)

    def tangent_entries(self, view, t, q, v):
        on = np.linalg.norm(q[self._i : self._i + 2] - self.point) < self.reach
        i = self._i
        return [i, i + 1], [i, i + 1], [self.k * on] * 2, [0.0, 0.0]


def test_a_toy_contact_kind_plugs_in():
    """The magnet makes a free body a harmonic oscillator: x(t) = x₀ + a cos(√(k/m) t)."""
    m, k, a = 2.0, 50.0, 0.05
    body = PlanarBody("puck", m, 0.01, position=(1.0 + a, 0.0))
    system = MultibodySystem(None, [body], contacts=[Magnet("puck", (1.0, 0.0), k, 0.5)])
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 1.0, 11)
    res = simulate(system, (0.0, 1.0), q0, v0, method="hht", alpha=0.0, h=1e-3, output_times=ts)
    w = math.sqrt(k / m)
    np.testing.assert_allclose(res.q[:, 0], 1.0 + a * np.cos(w * ts), atol=2e-5 * a / 0.05)
    with pytest.raises(SolverError, match="contact 'magnet': unknown body 'rock'"):
        MultibodySystem(None, [body], contacts=[Magnet("rock", (0, 0), k, 1.0)])
