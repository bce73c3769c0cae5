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
    with pytest.raises(SolverError, match="'ground': its mesh is none of the system's parts"):
        MultibodySystem(model, contacts=[GroundContact(other)])


class Magnet(Contact):
    """A toy contact kind, defined only here: a body is pulled to a point by ``−k (x − x₀)``
    once it comes within ``reach``; it proves a new kind plugs in with nothing but this class."""

    def __init__(self, body: str, point, k: float, reach: float, name: str = "magnet"):
        self.body, self.point, self.k = body, np.asarray(point), k
        self.reach, self.name = reach, name

    def bind(self, view):
        view.body(self.body, f"contact {self.name!r}")
        self._i = view.body_index[self.body][0]  # x, y: the first two coordinates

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


# -- wheels carried by bodies -------------------------------------------------------------------
LAW_K = 1e8


def _three_pulley_drive(preload: float = 100.0, n: int = 24):
    """A cable belt on a fixed pulley, a free pulley and an idler on a slider pushed outward
    (−y) by a preloaded spring: the tensioner."""
    from solver.contact import BeltContact, Wheel
    from solver.force_elements import SpringDamper
    from solver.joints import PrismaticJoint
    from solver.markers import BodyPoint, GroundPoint
    from solver.presets import pulley
    from tests.references.belt_loop import cable_loop_mesh

    R, Ri = 0.05, 0.03
    rc = 0.5e-3 / 2  # the cable touches on its centre line: radii grow by half its thickness
    centres = [(0.0, 0.0), (0.3, 0.0), (0.15, -0.12)]
    el = Cable2D(section=Section.rectangle(0.05, 0.5e-3))
    mesh, total = cable_loop_mesh(el, centres[::-1], [Ri + rc, R + rc, R + rc], n)
    model = AncfModel(mesh, "cable-eb", Material(E=2e9, rho=1200.0), damping=(5e-4, 0.0))
    parts = pulley("fixed", 1e-3, R + rc, centres[0], omega=0.0)
    parts += pulley("free", 1e-3, R + rc, centres[1], damping=1e-3)
    idler = PlanarBody("idler", 0.2, 1e-4, position=centres[2])
    law = ContactLaw(LAW_K, 2e4, 0.5, 1e5)
    belt = BeltContact(mesh, parts.wheels + (Wheel("idler", Ri + rc),), law, n_points=4)
    slider = PrismaticJoint(GroundPoint((0.15, 0.0)), BodyPoint("idler"), (0.0, 1.0))
    spring = SpringDamper(GroundPoint((0.15, 0.0)), BodyPoint("idler"), 1e3, 20.0,
                          free_length=0.12 + preload / 1e3, name="tensioner")
    system = MultibodySystem(model, parts.bodies + (idler,), contacts=[belt], joints=[slider],
                             forces=parts.forces + (spring,), drivers=parts.drivers)
    return system, belt, spring, model


def test_carried_wheel_tangents_are_exact():
    system, belt, _, _ = _three_pulley_drive(n=24)
    rng = np.random.default_rng(3)
    q, _ = system.initial_state()
    q = q + 1e-5 * rng.standard_normal(system.n)
    q[system.body_index["idler"]] += [2e-4, -3e-4, 0.1]  # pressed into the belt, turned
    v = 0.02 * rng.standard_normal(system.n)
    r = system.contact_state(0.0, q, v)
    assert (r.pressure[..., 2] > 0).sum() > 3  # the idler touches
    K, C = (A.toarray() for A in system.tangent(0.0, q, v))
    Kfd = -_fd(lambda x: system.forces(0.0, x, v), q, h=1e-8)
    Cfd = -_fd(lambda x: system.forces(0.0, q, x), v)
    np.testing.assert_allclose(K, Kfd, atol=2e-6 * np.abs(Kfd).max())
    np.testing.assert_allclose(C, Cfd, atol=1e-6 * np.abs(Cfd).max())
    Kd, Cd = system.dense_tangent(0.0, q, v)
    np.testing.assert_allclose(Kd, K, atol=1e-10 * np.abs(K).max())
    np.testing.assert_allclose(Cd, C, atol=1e-10 * np.abs(C).max())


def test_spring_loaded_idler_sets_the_belt_tension():
    """Settled, every span carries T = F_spring / ((t₁ + t₂)·u): the idler's force balance
    along its slider, with the span directions of the settled geometry."""
    from solver import kinematics as kin
    from tests.references.belt_loop import loop_path

    system, belt, spring, model = _three_pulley_drive(n=24)
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 0.1), q0, v0, method="hht", alpha=-0.3, h=2e-3,
                   output_times=[0.1])  # settled within 1e-4 relative by then
    assert res.success, res.message
    q, v = res.q[-1], res.v[-1]
    # items see the full coordinates (the fixed pulleys' driven ones included)
    force = -spring.tension(system.view, 0.1, *system.expand(0.1, q, v))  # pushes the idler down
    assert force == pytest.approx(100.0, rel=0.05)
    ci = q[system.body_index["idler"]][:2]
    R, Ri, rc = 0.05, 0.03, 0.25e-3
    pieces = loop_path([ci, (0.3, 0.0), (0.0, 0.0)], [Ri + rc, R + rc, R + rc])
    spans = [p for p in pieces if p[0] == "line"]
    t_out = (spans[0][2] - spans[0][1]) / np.linalg.norm(spans[0][2] - spans[0][1])
    t_in = (spans[2][1] - spans[2][2]) / np.linalg.norm(spans[2][1] - spans[2][2])
    T = force / float((t_out + t_in) @ np.array([0.0, 1.0]))
    # the axial force EA ε at the middle of each span
    mesh = model.mesh
    e = model.coordinates(0.1, q[system.mesh_slice])[0]
    ee, e0 = mesh.element_coordinates(e), mesh.element_coordinates()
    x = np.zeros((mesh.n_elements, 1, 3))
    x[..., 0] = 0.5 * mesh.sizes[:, None]
    mid = kin.position(mesh.element, ee, mesh.sizes, x)[:, 0]
    rx = kin.gradient(mesh.element, ee, mesh.sizes, x)[:, 0, :, 0]
    rx0 = kin.gradient(mesh.element, e0, mesh.sizes, x)[:, 0, :, 0]
    N = 2e9 * 0.05 * 0.5e-3 * 0.5 * ((rx**2).sum(-1) / (rx0**2).sum(-1) - 1.0)
    for p in spans:
        k = int(np.argmin(np.linalg.norm(mid - 0.5 * (p[1] + p[2]), axis=1)))
        # measured: 87.1–87.3 N against 88.3 N (bending stiffness, 24 elements)
        assert N[k] == pytest.approx(T, rel=0.02)


def test_a_kind_must_give_its_forces_state_and_tangent():
    """The protocol is enforced: no forces or state → the class cannot be made; no tangent → the
    system refuses it at assembly, naming it."""

    class NoState(Contact):
        def add_forces(self, view, t, q, v, Q):
            return None  # the class is refused (no state) before it could be used

    with pytest.raises(TypeError, match="abstract"):
        NoState()

    class NoTangent(Magnet):
        tangent_entries = Contact.tangent_entries

    body = PlanarBody("puck", 1.0, 0.01)
    with pytest.raises(SolverError, match="NoTangent 'magnet' defines no tangent"):
        MultibodySystem(None, [body], contacts=[NoTangent("puck", (0.0, 0.0), 1.0, 1.0)])


def test_frictionless_contacts_push_along_the_normal_only():
    """μ = 0 (the scene default) at rest and sliding: the ground's and the belt's forces are
    finite and normal only — the tangential parts vanish (σ = c_t v_t / (μ p_n) is not formed:
    0/0 at rest made them NaN) — and the tangents stay exact."""
    mesh, model = _cable(2, height=T / 2 - 1e-5)
    ground = GroundContact(mesh, ContactLaw(1e8, 2e4, 0.0, 1e6), offset=T / 2)
    system = MultibodySystem(model, contacts=[ground])
    q, v = system.initial_state()
    for vel in (0.0, 0.5):  # at rest, then sliding along x
        v = np.zeros(system.n)
        v[system.mesh_slice][0::4] = vel
        r = system.contact_state(0.0, q, v)
        assert np.isfinite(r.force).all() and r.total[1] > 0
        assert np.abs(r.force[..., 0]).max() == 0.0  # no friction along the ground
    K, _ = (A.toarray() for A in system.tangent(0.0, q, v))
    np.testing.assert_allclose(K, -_fd(lambda x: system.forces(0.0, x, v), q),
                               atol=1e-6 * np.abs(K).max())
    drive, belt, _, _ = _three_pulley_drive(n=24)
    law = belt.law
    object.__setattr__(belt, "law", ContactLaw(law.stiffness, law.damping, 0.0, law.slope))
    q, v = drive.initial_state()
    q = q.copy()
    q[drive.body_index["idler"]] += [2e-4, -3e-4, 0.0]  # pressed into the belt
    assert np.isfinite(drive.contact_state(0.0, q, np.zeros(drive.n)).force).all()  # at rest
    v = 0.02 * np.random.default_rng(1).standard_normal(drive.n)
    r = drive.contact_state(0.0, q, v)
    assert np.isfinite(r.force).all() and (r.pressure > 0).any()
    K, C = (A.toarray() for A in drive.tangent(0.0, q, v))
    assert np.isfinite(K).all() and np.isfinite(C).all()
    np.testing.assert_allclose(K, -_fd(lambda x: drive.forces(0.0, x, v), q, h=1e-8),
                               atol=2e-6 * np.abs(K).max())
