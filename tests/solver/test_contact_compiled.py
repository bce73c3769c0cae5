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
    p, pd = contact._points(e), contact._points(ed)
    c, cd, a, R, w, om = contact._wheel_state(om, centres)
    return contact._pad(p), contact._pad(pd), c, cd, a, R, w, om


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
