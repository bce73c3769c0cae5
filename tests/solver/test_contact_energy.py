"""The contacts' penalty potentials (``energy``): ``½ k Σ dA δ₊²`` (ground, belt) and
``½ k Σ δ₊²`` (pins) are the potentials of their normal forces: at rest (no damper or friction
force) the negative gradient by central differences equals ``add_forces`` on every coordinate
(mesh, wheel centres and angles, rigid pins), with many pairs in contact; the value against
the penetrations of the contacts' own state; and friction off (``mu = 0``) gives finite forces
and tangents on every kind."""

from __future__ import annotations

import numpy as np
import pytest

from solver.contact import ContactLaw, GroundContact
from tests.solver.test_contact_kinds import T, _cable, _three_pulley_drive
from tests.solver.test_pin_contact import _link_on_ground, _mixed_system, _weights


def _ground():
    mesh, model = _cable(2, height=0.004)  # the surface (offset 5 mm) is 1 mm in the ground
    ground = GroundContact(mesh, ContactLaw(1e8, 2e3, 0.4, 1e4), offset=T / 2)
    from solver.multibody import MultibodySystem

    return MultibodySystem(model, contacts=[ground]), ground, {}


def _belt():
    system, belt, _, _ = _three_pulley_drive(n=24)
    return system, belt, {"idler": [2e-4, -3e-4, 0.1]}  # pressed into the belt, turned


def _pins():
    system, contact = _mixed_system(0.3, 1e5)
    return system, contact, {}


def _pin_ground():
    system, contact = _link_on_ground(0.3, 1e5, tilt=0.05)
    return system, contact, {}


def _pins_weighted():  # per-pin law weights (quadrature points of a distributed law)
    system, contact = _mixed_system(0.3, 1e5, weights=_weights)
    return system, contact, {}


def _pin_ground_weighted():
    system, contact = _link_on_ground(0.3, 1e5, tilt=0.05, weights=_weights)
    return system, contact, {}


def _state(case, seed=5, scale=1e-5):
    """The system, its contact, perturbed coordinates ``q`` and the full coordinates at rest."""
    system, item, shift = case()
    rng = np.random.default_rng(seed)
    q, _ = system.initial_state()
    q = q + scale * rng.standard_normal(system.n)
    for body, dx in shift.items():
        q[system.body_index[body]] += dx
    x, _ = system.expand(0.0, q, np.zeros(system.n))
    return system, item, q, x


@pytest.mark.parametrize("case", [_ground, _belt, _pins, _pin_ground, _pins_weighted,
                                  _pin_ground_weighted])
def test_the_potential_gradient_is_the_contact_force(case):
    system, item, _, x = _state(case)
    view, z = system.view, np.zeros_like(x)
    Q = np.zeros_like(x)
    item.add_forces(view, 0.0, x, z, Q)
    assert np.count_nonzero(Q) > 4  # many pairs in contact
    V0 = item.energy(view, 0.0, x)
    assert V0[0] > 0 and V0[1] == 0.0  # stored as elastic energy
    h = 1e-8
    grad = np.array([(item.energy(view, 0.0, x + h * e)[0] - item.energy(view, 0.0, x - h * e)[0])
                     / (2 * h) for e in np.eye(x.size)])
    np.testing.assert_allclose(-grad, Q, atol=1e-6 * np.abs(Q).max())


def test_the_potential_is_half_k_delta_squared():
    """Against the contacts' own states: the ground's and belt's pressures are ``k δ`` at rest,
    the pins' penetrations ``δ``."""
    for case, area in ((_ground, "area"), (_belt, "area")):
        system, item, _, x = _state(case)
        r = item.state(system.view, 0.0, x, np.zeros_like(x))
        a = getattr(item, area)
        p = r.pressure if r.pressure.ndim == 2 else r.pressure.sum(axis=-1)
        ref = 0.5 * (a * p**2).sum() / item.law.stiffness
        assert item.energy(system.view, 0.0, x)[0] == pytest.approx(ref, rel=1e-12)
    system, item, _, x = _state(_pins)
    r = item.state(system.view, 0.0, x, np.zeros_like(x))
    ref = 0.5 * item.law.stiffness * (np.maximum(r.penetration, 0.0) ** 2).sum()
    assert item.energy(system.view, 0.0, x)[0] == pytest.approx(ref, rel=1e-12)


@pytest.mark.parametrize("case", [_ground, _belt])
def test_friction_off_is_finite_at_rest_and_sliding(case):
    """``mu = 0`` (allowed by the law) makes the friction's σ infinite, or 0/0 at rest: the
    kinds skip the friction then; forces and tangents stay finite, the ground's force normal."""
    from dataclasses import replace

    system, item, q, _ = _state(case)
    item.law = replace(item.law, mu=0.0)
    for v in (np.zeros(system.n), 0.05 * np.random.default_rng(2).standard_normal(system.n)):
        F = system.forces(0.0, q, v)
        K, C = (A.toarray() for A in system.tangent(0.0, q, v))
        assert np.isfinite(F).all() and np.isfinite(K).all() and np.isfinite(C).all()
        r = item.state(system.view, 0.0, *system.expand(0.0, q, v))
        assert (r.pressure > 0).sum() > 4
        if r.force.ndim == 3 and isinstance(item, GroundContact):  # no tangential force
            assert np.abs(r.force[..., 0]).max() < 1e-12 * np.abs(r.force[..., 1]).max()
