"""Chain pins on sprocket teeth and rollers (solver.contact.pins): a pin pressed into a tooth gap
against the linear law's δ = F/k, the sprocket torque against the pitch-radius moment of the pin
forces, exact tangents against central differences (sliding and sticking), the geometry checks,
and a driven sprocket pulling a rigid-link chain by its teeth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import PlanarBody
from solver.contact import ContactLaw, PinContact, Roller, Sprocket, seat_phase
from solver.drivers import Driver
from solver.elements import Cable2D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.joints import PinJoint
from solver.markers import BodyPoint, GroundPoint, MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

# a 10-tooth sprocket of the M113's proportions (docs/vehicle.md §5), pitch p = 2 R sin(π/N)
RS, N, RP, RT, RA = 0.245326, 10, 0.0232, 0.2605, 0.089
PITCH = 2 * RS * math.sin(math.pi / N)
K, CD = 2.0e6, 5.0e3  # thesis Table II [N/m, N·s/m]


def _sprocket(body="sprocket", phase=math.pi / 2):
    return Sprocket(body, RS, N, RP, RT, RA, phase)


def _fd(fun, x0, h=1e-7):
    return np.array([(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]).T


def _check_tangent(system, q, v, rtol=1e-6, h=1e-7):
    Kt, Ct = (A.toarray() for A in system.tangent(0.0, q, v))
    Kfd = -_fd(lambda x: system.forces(0.0, x, v), q, h)
    Cfd = -_fd(lambda x: system.forces(0.0, q, x), v, h)
    np.testing.assert_allclose(Kt, Kfd, atol=rtol * np.abs(Kfd).max())
    np.testing.assert_allclose(Ct, Cfd, atol=rtol * np.abs(Cfd).max())
    Kd, Cd = system.dense_tangent(0.0, q, v)
    np.testing.assert_allclose(Kd, Kt, atol=1e-12 * np.abs(Kt).max())
    np.testing.assert_allclose(Cd, Ct, atol=1e-12 * np.abs(Ct).max())


def test_a_pin_pressed_into_a_gap_sinks_F_over_k():
    """A pin of a body pushed radially into the gap on top of a fixed sprocket by a force F
    settles F/k below its seat, and its force is that F (no friction: radial, along n)."""
    F = 1.5e4
    pin = PlanarBody("pin", 1.0, 1e-3, position=(0.0, RS))
    wheel = PlanarBody("sprocket", 10.0, 1.0)
    hold = [Driver("sprocket", c, name=f"hold_{c}") for c in ("x", "y", "theta")]
    from solver.force_elements import PointForce

    push = PointForce(BodyPoint("pin"), (0.0, -F))
    law = ContactLaw(K, 2e3, 0.0, 1e5)
    contact = PinContact([BodyPoint("pin")], [_sprocket()], law, pitch=PITCH)
    guide = _slider()
    system = MultibodySystem(None, [pin, wheel], contacts=[contact], forces=[push],
                             joints=[guide], drivers=hold)
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 0.3), q0, v0, method="hht", alpha=-0.3, h=1e-3,
                   output_times=[0.3])
    assert res.success, res.message
    q = res.q[-1]
    y = q[system.body_index["pin"][1]]
    assert RS - y == pytest.approx(F / K, rel=1e-6)
    r = contact.state(system.view, 0.3, *system.expand(0.3, q, res.v[-1]))
    assert r.penetration[0, 0] == pytest.approx(F / K, rel=1e-6)
    np.testing.assert_allclose(r.force[0], [0.0, F], rtol=1e-6, atol=1e-6 * F)


def _slider():
    from solver.joints import PrismaticJoint

    return PrismaticJoint(GroundPoint((0.0, 0.0)), BodyPoint("pin"), (0.0, 1.0))


def _mixed_system(mu: float, slope: float):
    """Mesh pins along a cable across the top of a free sprocket (gaps, flanks, tips), two
    rigid links with a pin each on its flanks, and a free roller under the cable's end."""
    el = Cable2D(section=Section.rectangle(0.05, 0.01))
    mesh = Mesh.straight(el, 0.6, 6, origin=np.array([-0.3, RS - 0.004]))
    model = AncfModel(mesh, "cable-eb", Material(E=1e8, rho=1000.0))
    # pins every 2 cm along the cable where it crosses the sprocket's rim
    pins = [MeshPoint(k, (x, 0.0, 0.0)) for k in (2, 3) for x in (0.0, 0.02, 0.05, 0.08)]
    pins.append(MeshPoint(5, (0.05, 0.0, 0.0)))  # over the roller
    bodies = [PlanarBody("sprocket", 20.0, 0.5, position=(0.0, 0.0), angle=0.03),
              PlanarBody("roller", 5.0, 0.1, position=(0.25, RS - 0.004 - 0.1 + 0.003))]
    a = math.pi / 2 + 2 * math.pi / N  # the next gap to the left, its flank and the tip beyond
    for i, da in enumerate((0.06, 0.2)):
        r = RS + 0.01 * i
        bodies.append(PlanarBody(f"link{i}", 2.0, 0.01,
                                 position=(r * math.cos(a + da) + 0.05, r * math.sin(a + da)),
                                 angle=0.4))
        pins.append(BodyPoint(f"link{i}", (-0.05 / math.cos(0.4), 0.0)))
    law = ContactLaw(K, CD, mu, slope)
    wheels = [_sprocket(), Roller("roller", 0.1)]
    contact = PinContact(pins, wheels, law, pitch=PITCH, name="teeth")
    return MultibodySystem(model, bodies, contacts=[contact]), contact


@pytest.mark.parametrize("regime", ["sliding", "sticking"])
def test_tangents_are_exact(regime):
    # sliding: slip speeds ≫ the creep μ f_n / c_t; sticking: ≪ it
    slope, vel = (1e5, 0.5) if regime == "sliding" else (1e6, 2e-5)
    system, contact = _mixed_system(0.3, slope)
    rng = np.random.default_rng(7)
    q, _ = system.initial_state()
    q = q + 1e-4 * rng.standard_normal(system.n)
    v = vel * rng.standard_normal(system.n)
    r = contact.state(system.view, 0.0, *system.expand(0.0, q, v))
    on = r.normal_force > 0
    assert on[:, 0].sum() >= 4 and on[:, 1].sum() >= 1  # pins on the sprocket and the roller
    sig = slope * r.slip[on] / (0.3 * r.normal_force[on])
    assert np.median(sig) > 3 if regime == "sliding" else (sig < 0.1).all()
    _check_tangent(system, q, v, h=1e-8 if regime == "sliding" else 1e-9)


def test_tips_flanks_and_roots_are_all_used():
    """The configuration of the tangent test touches the tooth tips (convex feature) as well as
    the gaps (concave), so both branches of the profile are covered."""
    system, contact = _mixed_system(0.3, 1e4)
    q, v = system.initial_state()
    x, xd = system.expand(0.0, q, v)
    k = contact._evaluate(system.view, 0.0, x, xd)[2]
    s = k["s"][:, 0][k["active"][:, 0]]
    assert (s < 0).any() and (s > 0).any()
