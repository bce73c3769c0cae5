"""Belt–pulley contact: exact Jacobians (central differences), torque identities, friction law
limits and the capstan (Euler–Eytelwein) equation as an independent reference."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from solver.bodies import VectorRamp
from solver.constraints import Joint
from solver.contact import BeltContact, ContactLaw, Wheel
from solver.elements import Beam2D, Beam3D, Cable2D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.mesh import Mesh
from solver.model import AncfModel, PointLoad
from solver.multibody import MultibodySystem
from solver.presets import pulley
from solver.simulate import simulate


def _fd(fun, x0, h):
    cols = []
    for i in range(x0.size):
        xp, xm = x0.copy(), x0.copy()
        xp[i] += h
        xm[i] -= h
        cols.append((fun(xp) - fun(xm)) / (2 * h))
    return np.array(cols).T


def _strip(El, dim, seed=0, axis=1):
    """A straight belt strip lying across two pulleys, perturbed, with random velocities."""
    rng = np.random.default_rng(seed)
    el = El(section=Section.rectangle(0.01, 0.004))
    mesh = Mesh.straight(el, 0.2, 4, origin=np.r_[-0.1, 0.0577, 0.0][:dim])
    e = mesh.e0 + 1e-4 * rng.standard_normal(mesh.n_coordinates)
    ed = 0.5 * rng.standard_normal(mesh.n_coordinates)
    wheels = [Wheel("a", 0.058, 0.01), Wheel("b", 0.058, 0.01)]
    # the pairs span the sticking (σ < 1) and the sliding (σ > 1) regime
    contact = BeltContact(
        mesh, wheels, ContactLaw(slope=1e6), surface=-0.002, n_points=5, n_width=2
    )
    # wheel a's axis moves (a pretension ramp at t = 0.05 s), b's is fixed
    d, dv, _ = VectorRamp((0.01, 0, 0)).state(0.05)
    centres = (np.array([d, [0.1, 0.05, 0.0]]), np.array([dv, np.zeros(3)]))
    contact.evaluate = functools.partial(contact.evaluate, centres=centres)
    return contact, e, ed, np.array([3.0, -2.0])


@pytest.mark.parametrize("El, dim, axis", [(Beam3D, 3, 1), (Beam3D, 3, 2), (Beam2D, 2, 1)])
def test_jacobians_match_central_differences(El, dim, axis):
    contact, e, ed, om = _strip(El, dim, axis=axis)
    t = 0.05
    r = contact.evaluate(t, e, ed, om, jacobian=True)
    assert (r.pressure > 0).sum() >= 10  # both pulleys touch the strip
    slip = r.slip[r.pressure > 0]
    sigma_range = 1e6 * slip / (1.2 * r.pressure[r.pressure > 0])
    assert sigma_range.min() < 1.0 < sigma_range.max()  # both friction regimes are exercised
    checks = [
        (lambda x: contact.evaluate(t, x, ed, om).Q, e, 1e-8, r.dQ_de.toarray()),
        (lambda x: contact.evaluate(t, e, x, om).Q, ed, 1e-6, r.dQ_dedot.toarray()),
        (lambda x: contact.evaluate(t, e, ed, x).Q, om, 1e-6, r.dQ_domega),
        (lambda x: contact.evaluate(t, x, ed, om).torque, e, 1e-8, r.dtau_de),
        (lambda x: contact.evaluate(t, e, x, om).torque, ed, 1e-6, r.dtau_dedot),
        (lambda x: contact.evaluate(t, e, ed, x).torque, om, 1e-6, r.dtau_domega),
    ]
    for fun, x0, h, exact in checks:
        J = _fd(fun, x0, h)
        assert np.abs(J - exact).max() <= 1e-6 * np.abs(J).max()


def test_torque_is_tangential_force_times_lever():
    """τ = −Σ (a × d)·f equals Σ ρ (a × n)·(−f): the normal pressure carries no moment."""
    contact, e, ed, om = _strip(Beam3D, 3, seed=3)
    r = contact.evaluate(0.05, e, ed, om)
    assert np.all(np.abs(r.torque) > 1e-3)
    np.testing.assert_allclose(r.torque, r.tangential, rtol=1e-12, atol=1e-14)


def test_friction_regimes():
    """Sticking: f = dA(p_n n − c_t v_t); sliding: |f_t| = μ p_n dA; none beside the pulley."""
    law = ContactLaw(stiffness=1e8, damping=0.0, mu=0.5, slope=1e6)
    el = Cable2D(section=Section.rectangle(0.01, 0.002))
    mesh = Mesh.straight(el, 0.02, 1, origin=(-0.01, 0.0995))
    c = BeltContact(mesh, [Wheel("p", 0.1)], law, n_points=3)
    at_rest = (np.zeros((1, 3)), np.zeros((1, 3)))
    e = mesh.e0
    for speed in (1e-5, 10.0):
        ed = np.zeros_like(e)
        ed[0::4] = speed  # x velocity of r at both nodes (kinds r, r_x): uniform along the strip
        r = c.evaluate(0.0, e, ed, np.zeros(1), centres=at_rest)
        pn = r.pressure[0, :, 0]
        assert np.all(pn > 0)
        p = r.points[0]
        n = p / np.linalg.norm(p, axis=1, keepdims=True)
        v = np.array([speed, 0.0])
        vt = v - n * (n @ v)[:, None]
        ft = r.force[0] - (c.area[0] * pn)[:, None] * n
        if speed < 1e-3:  # σ = c_t |v_t| / (μ p_n) ≈ 1e-3: linear (viscous) transition
            np.testing.assert_allclose(ft, -law.slope * c.area[0][:, None] * vt, rtol=1e-6)
        else:  # σ ≈ 400: Coulomb
            np.testing.assert_allclose(
                np.linalg.norm(ft, axis=1), law.mu * pn * c.area[0], rtol=1e-9
            )
            assert np.all(np.einsum("pi,pi->p", ft, vt) < 0)
    beside = Wheel("n", 0.1, width=0.01, z=0.02)
    off = (np.array([[0.0, 0.0, 0.02]]), np.zeros((1, 3)))
    m3 = Mesh.straight(
        Beam3D(section=Section.rectangle(0.01, 0.002)), 0.02, 1, origin=(-0.01, 0.0995, 0.0)
    )
    r3 = BeltContact(m3, [beside], law).evaluate(0.0, m3.e0, np.zeros(m3.n_coordinates), [0.0],
                                               centres=off)
    assert np.all(r3.pressure == 0)  # |s| = 0.02 > w/2
    r3 = BeltContact(m3, [beside], law).evaluate(0.0, m3.e0, m3.e0 * 0, [0.0], jacobian=True,
                                               centres=off)
    assert r3.dQ_de.nnz == 0 and not r3.dtau_de.any()  # no active pair: zero derivatives


def _capstan_mesh(R, tail, n_arc, n_tail):
    """Cable2D path: left tail up, half circle over the top (clockwise), right tail down."""
    th = np.linspace(math.pi, 0.0, n_arc + 1)
    arc_p = np.c_[R * np.cos(th), R * np.sin(th)]
    arc_t = np.c_[np.sin(th), -np.cos(th)]
    y = np.linspace(-tail, 0.0, n_tail + 1)
    left_p, left_t = np.c_[np.full_like(y, -R), y], np.tile([0.0, 1.0], (y.size, 1))
    right_p, right_t = np.c_[np.full_like(y, R), y[::-1]], np.tile([0.0, -1.0], (y.size, 1))
    p = np.concatenate([left_p, arc_p[1:], right_p[1:]])
    t = np.concatenate([left_t, arc_t[1:], right_t[1:]])
    n = p.shape[0]
    el = Cable2D(section=Section.rectangle(0.01, 0.001))
    sizes = np.concatenate(
        [
            np.full(n_tail, tail / n_tail),
            np.full(n_arc, math.pi * R / n_arc),
            np.full(n_tail, tail / n_tail),
        ]
    )
    nodes = np.stack([p, t], axis=1)
    conn = np.c_[np.arange(n - 1), np.arange(1, n)]
    return Mesh(el, nodes, conn, sizes, (Joint("prescribed", (0,), name="clamp"),))


@pytest.mark.parametrize("omega, sign", [(-10.0, 1.0), (10.0, -1.0)])
def test_capstan_euler_eytelwein(omega, sign):
    """Static belt held at one end, loaded by T at the other, over a pulley sliding beneath it:
    the clamp tension is T e^{±μφ} (φ = π) depending on the sliding direction; the pulley torque is
    the tension difference times R."""
    R, mu, T = 0.1, 0.3, 10.0
    mesh = _capstan_mesh(R, 0.05, 16, 2)
    mat = Material(E=1e9, rho=1000.0)  # EI/(T R²) = 8e-3: close to a perfectly flexible rope
    load = PointLoad(mesh.n_elements - 1, (mesh.sizes[-1], 0.0, 0.0), (0.0, -T))
    model = AncfModel(mesh, "cable-eb", mat, loads=[load])
    parts = pulley("pulley", 1.0, R, omega=omega)
    law = ContactLaw(stiffness=9e7, damping=0.0, mu=mu, slope=1e6)
    contact = BeltContact(mesh, parts.wheels, law, n_points=4)
    system = MultibodySystem(model, parts.bodies, contacts=[contact], drivers=parts.drivers)
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 1.0), q0, v0, method="static", h=0.25, output_times=[0.0, 1.0])
    assert res.success, res.message
    qm = res.q[-1][system.mesh_slice]
    _, reaction = model.reactions(1.0, qm)
    r = system.contact_state(1.0, res.q[-1], np.zeros(system.n))
    T_clamp = reaction[1]  # the belt pulls the clamp up with its tension there
    # ω > 0 drags the belt toward its loaded end: tension falls toward the clamp
    assert T_clamp / T == pytest.approx(math.exp(sign * mu * math.pi), rel=2e-3)
    assert abs(r.torque[0]) == pytest.approx(abs(T_clamp - T) * R, rel=5e-3)
    assert np.all(r.slip[r.pressure > 0] > 0.9)  # sliding everywhere in contact (|v| = ωR = 1)


def test_input_errors():
    el = Cable2D(section=Section.rectangle(0.01, 0.002))
    mesh = Mesh.straight(el, 0.02, 1)
    wheel = Wheel("p", 0.1)
    with pytest.raises(SolverError, match="no r_y gradient"):
        BeltContact(mesh, [wheel], surface=0.001)
    with pytest.raises(SolverError, match="wheels must be a non-empty sequence of Wheel"):
        BeltContact(mesh, [])
    with pytest.raises(SolverError, match="mu must be"):
        ContactLaw(mu=-1.0)
    with pytest.raises(SolverError, match="omega must have 1"):
        BeltContact(mesh, [wheel]).evaluate(0.0, mesh.e0, mesh.e0 * 0, [1.0, 2.0],
                                            centres=(np.zeros((1, 3)), np.zeros((1, 3))))
    with pytest.raises(SolverError, match="radius must be positive"):
        Wheel("p", 0.0)


def test_cached_pattern_follows_the_active_elements():
    # One BeltContact through states whose active-element sets differ (strip slid along x, lifted
    # clear of both pulleys, slid back): the cached CSR pattern of each set must be rebuilt or
    # reused correctly, so every Jacobian still equals central differences of Q, and its
    # structure is exactly the union of the active elements' blocks.
    contact, e, ed, om = _strip(Beam3D, 3)
    mesh, t = contact.mesh, 0.05
    rng = np.random.default_rng(3)
    noise = 1e-4 * rng.standard_normal(mesh.n_coordinates)
    states = [mesh.rigidly_moved(np.eye(3), np.r_[dx, dy, 0.0]) + noise
              for dx, dy in ((0.0, 0.0), (0.045, 0.0), (0.0, 0.3), (0.0, 0.0))]
    sets, kept = [], []
    for x in states:
        r = contact.evaluate(t, x, ed, om, jacobian=True)
        kept.append((r.dQ_de, r.dQ_de.toarray()))  # later calls must not overwrite it
        act = np.flatnonzero((r.pressure > 0).any(axis=(1, 2)))
        sets.append(tuple(act))
        block = np.zeros((mesh.n_coordinates,) * 2, dtype=bool)
        for i in act:
            block[np.ix_(contact.dof_map[i], contact.dof_map[i])] = True
        for A in (r.dQ_de, r.dQ_dedot):
            A.sort_indices()
            assert A.has_canonical_format
            np.testing.assert_array_equal(A.toarray() != 0, block & (A.toarray() != 0))
            assert A.nnz == block.sum()  # no entries outside the active blocks, none missing
        J = _fd(lambda y, x=x: contact.evaluate(t, y, ed, om).Q, x, 1e-8)
        assert np.abs(J - r.dQ_de.toarray()).max() <= 1e-6 * max(np.abs(J).max(), 1.0)
        Jd = _fd(lambda y, x=x: contact.evaluate(t, x, y, om).Q, ed, 1e-6)
        assert np.abs(Jd - r.dQ_dedot.toarray()).max() <= 1e-6 * max(np.abs(Jd).max(), 1.0)
    assert sets[0] == sets[3] and sets[0] != sets[1] and sets[2] == ()  # the sets did change
    for A, dense in kept:
        np.testing.assert_array_equal(A.toarray(), dense)
    assert len(sets[0]) >= 2 and len(sets[1]) >= 1
