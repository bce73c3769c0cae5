"""The compiled belt-contact pair kernels (``solver/contact/_belt_jit.py``) equal the numpy
implementation they replaced (frozen in ``tests/solver/contact_oracle.py``) to 1e-12 relative:
every per-pair output of ``BeltContact._pairs`` and the active-pair derivatives, on the strips of
``test_contact`` (sticking and sliding pairs, 2-D and 3-D, both thickness axes) and on a cable
sticking in the series branch of the friction shape (σ < 1e-3)."""

from __future__ import annotations

import numpy as np
import pytest

import tests.solver.contact_oracle as oracle
from solver.contact import BeltContact, ContactLaw, Wheel
from solver.elements import Beam2D, Beam3D, Cable2D, Section
from solver.mesh import Mesh
from tests.solver.test_contact import _strip

RTOL = 1e-12


def _inputs(contact, e, ed, om, centres):
    p, pd = contact._points(e, ed)
    el, d = contact.mesh.element, contact.dim
    for x, q in ((p, e), (pd, ed)):  # the compiled points: numpy's sum to the last bit
        ref = np.einsum("eps,esi->epi", contact.S, q[contact.dof_map].reshape(-1, el.n_shape, d))
        np.testing.assert_array_equal(x[..., :d], ref)
        assert not x[..., d:].any()
    c, cd, a, R, w, om = contact._wheel_state(om, centres)
    return p, pd, c, cd, a, R, w, om


def _compare(contact, args):
    ref = oracle.pairs(contact, *args, jacobian=True)
    new = contact._pairs(*args, jacobian=True)
    np.testing.assert_array_equal(new["active"], ref["active"])
    for a, b in zip(new["idx"], ref["idx"], strict=True):
        np.testing.assert_array_equal(a, b)
    for key in ("f", "pn", "slip", "wv", "n", "rho", "Fp", "Fpd", "ax"):
        x, y = new[key], ref[key]
        assert x.shape == y.shape, key
        assert np.abs(x - y).max() <= RTOL * np.abs(y).max(), key
    return ref


@pytest.mark.parametrize("El, dim, axis", [(Beam3D, 3, 1), (Beam3D, 3, 2), (Beam2D, 2, 1)])
@pytest.mark.parametrize("seed", [0, 3])
def test_pairs_equal_the_numpy_oracle_on_the_strips(El, dim, axis, seed):
    contact, e, ed, om = _strip(El, dim, seed=seed, axis=axis)
    centres = contact.evaluate.keywords["centres"]
    ref = _compare(contact, _inputs(contact, e, ed, om, centres))
    pn = ref["pn"][ref["active"]]
    assert pn.size >= 10
    sigma = 1e6 * ref["slip"][ref["active"]] / (1.2 * pn)
    assert sigma.min() < 1.0 < sigma.max()  # sticking and sliding pairs
    assert not ref["active"].all()  # inactive pairs too


def test_pairs_equal_the_numpy_oracle_in_the_series_branch():
    law = ContactLaw(stiffness=1e8, damping=50.0, mu=0.5, slope=1e6)
    mesh = Mesh.straight(Cable2D(section=Section.rectangle(0.01, 0.002)), 0.02, 2,
                         origin=(-0.01, 0.0995))
    contact = BeltContact(mesh, [Wheel("p", 0.1)], law, n_points=3)
    rng = np.random.default_rng(1)
    ed = 1e-7 * rng.standard_normal(mesh.n_coordinates)
    centres = (np.zeros((1, 3)), np.zeros((1, 3)))
    ref = _compare(contact, _inputs(contact, mesh.e0, ed, np.array([1e-6]), centres))
    sigma = law.slope * ref["slip"] / (law.mu * np.where(ref["active"], ref["pn"], 1.0))
    assert ref["active"].all() and sigma.max() < 1e-3


def test_friction_shape_against_the_numpy_formula():
    """The compiled h(σ), g(σ) on both sides of the series threshold and in the Coulomb range."""
    from solver.contact import friction_shape
    from tests.solver.contact_oracle import friction_shape as numpy_shape

    sigma = np.concatenate([np.linspace(0.0, 2e-3, 41), np.geomspace(2e-3, 1e3, 60)]).reshape(
        -1, 1, 1)
    h, g = friction_shape(sigma)
    h0, g0 = numpy_shape(sigma)
    assert h.shape == sigma.shape
    np.testing.assert_allclose(h, h0, rtol=1e-13, atol=0)
    # just above the series threshold the closed form of g cancels (relative error ≈ ε/σ² ≈ 2e-10
    # at σ = 1e-3), so two correct implementations (math.tanh, np.tanh) agree only that well there
    np.testing.assert_allclose(g, g0, rtol=1e-9, atol=0)


def _same(a, b) -> bool:
    """Every field of two contact results equal to the last bit."""
    for key in ("Q", "torque", "wheel_force", "pressure", "slip", "dtau_de", "dQ_domega"):
        if not np.array_equal(getattr(a, key), getattr(b, key)):
            return False
    return np.array_equal(a.dQ_de.toarray(), b.dQ_de.toarray())


def test_tangent_reuses_the_residual_pairs_only_at_the_same_state():
    """The Jacobian call after a force call at the same state reuses its pair forces (the Newton
    matrix is built where the residual was just evaluated); a call at any other state, also one
    reached by changing the caller's array in place, is evaluated afresh: each result equals a
    new contact's evaluation to the last bit."""
    contact, e, ed, om = _strip(Beam3D, 3, seed=3)
    e_b = e + 1e-6

    def fresh(x):
        c = _strip(Beam3D, 3, seed=3)[0]
        return c.evaluate(0.05, x, ed, om, jacobian=True)

    ref_a, ref_b = fresh(e), fresh(e_b)
    assert not np.array_equal(ref_a.Q, ref_b.Q)
    contact.evaluate(0.05, e, ed, om)
    assert _same(contact.evaluate(0.05, e, ed, om, jacobian=True), ref_a)
    contact.evaluate(0.05, e_b, ed, om)
    assert _same(contact.evaluate(0.05, e, ed, om, jacobian=True), ref_a)
    x = e.copy()
    contact.evaluate(0.05, x, ed, om)
    x += 1e-6  # the caller's array changed in place: the inputs differ
    assert _same(contact.evaluate(0.05, x, ed, om, jacobian=True), ref_b)


def _belt_system():
    """A belt over a turning pulley in a system (the capstan strip of ``test_contact``)."""
    from solver.forces import Material
    from solver.model import AncfModel
    from solver.multibody import MultibodySystem
    from solver.presets import pulley
    from tests.solver.test_contact import _capstan_mesh

    mesh = _capstan_mesh(0.1, 0.05, 8, 2)
    model = AncfModel(mesh, "cable-eb", Material(E=1e9, rho=1000.0))
    parts = pulley("pulley", 1.0, 0.1, omega=3.0)
    contact = BeltContact(mesh, parts.wheels, ContactLaw(slope=1e6, mu=0.3), n_points=4)
    system = MultibodySystem(model, parts.bodies, contacts=[contact], drivers=parts.drivers)
    return system, contact


def test_system_state_reuses_the_last_evaluation_only_at_the_same_state():
    """``BeltContact.state`` keys its last evaluation by the system state ``(t, q, v)``: the
    tangent's call after the residual's at the same state reuses it; a call at a state changed
    in place (coordinates or velocities) is evaluated afresh. Each result equals a new
    system's to the last bit."""
    system, contact = _belt_system()
    q, v = system.initial_state()
    rng = np.random.default_rng(5)
    q = q + 1e-4 * rng.standard_normal(system.n)
    v = v + 0.05 * rng.standard_normal(system.n)
    t = 0.1

    def fresh(q_, v_):
        s, c = _belt_system()
        x, xd = s.expand(t, q_, v_)
        return c.state(s.view, t, x, xd, jacobian=True)

    x, xd = system.expand(t, q, v)
    ref = fresh(q, v)
    assert ref.pressure.max() > 0 and ref.slip.max() > 0
    contact.state(system.view, t, x, xd)
    assert _same(contact.state(system.view, t, x, xd, jacobian=True), ref)
    for arr in (x, xd):
        contact.state(system.view, t, x, xd)
        arr[system.mesh_slice] += 1e-6  # the caller's array changed in place
        new = fresh(x[: system.n].copy(), xd[: system.n].copy())
        assert not _same(new, ref)
        assert _same(contact.state(system.view, t, x, xd, jacobian=True), new)
        ref = new
