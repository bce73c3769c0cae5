"""Chain pins on sprocket teeth and rollers (solver.contact.pins): a pin pressed into a tooth gap
against the linear law's δ = F/k, the sprocket torque against the pitch-radius moment of the pin
forces, exact tangents against central differences (sliding and sticking), the geometry checks,
and a driven sprocket pulling a rigid-link chain by its teeth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import PlanarBody
from solver.contact import ContactLaw, PinContact, PinGround, Roller, Sprocket, seat_phase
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
    res = simulate(system, (0.0, 0.08), q0, v0, method="hht", alpha=-0.3, h=1e-3,
                   output_times=[0.08])  # ζ = 0.7: settled to 1e-9 by then
    assert res.success, res.message
    q = res.q[-1]
    y = q[system.body_index["pin"][1]]
    assert RS - y == pytest.approx(F / K, rel=1e-6)
    r = contact.state(system.view, 0.08, *system.expand(0.08, q, res.v[-1]))
    assert r.penetration[0, 0] == pytest.approx(F / K, rel=1e-6)
    np.testing.assert_allclose(r.force[0], [0.0, F], rtol=1e-6, atol=1e-6 * F)


def _slider():
    from solver.joints import PrismaticJoint

    return PrismaticJoint(GroundPoint((0.0, 0.0)), BodyPoint("pin"), (0.0, 1.0))


def _mixed_system(mu: float, slope: float, weights=None):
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
    contact = PinContact(pins, wheels, law, pitch=PITCH, name="teeth",
                         weights=None if weights is None else weights(len(pins)))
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


def _held(body):
    return [Driver(body, c, name=f"hold_{body}_{c}") for c in ("x", "y", "theta")]


def test_sprocket_torque_is_the_pitch_radius_moment_of_the_pin_forces():
    """A torque T on a sprocket pinned at the origin, two pins of a fixed rack seated in its gaps
    on the pitch circle: the sprocket turns until its flanks carry T (the gaps ride up under
    the pins). Then the pins' tangential forces times the pitch radius equal T (moment balance
    of the sprocket, its inertia torque being negligible) and the contact's torque on the
    sprocket is −T."""
    from solver.force_elements import BodyTorque

    T = 3.0e3  # [N·m]: ≈ 6 kN per pin
    a = math.pi / 2
    pins = [BodyPoint("rack", (RS * math.cos(a + da), RS * math.sin(a + da)))
            for da in (0.0, 2 * math.pi / N)]
    bodies = [PlanarBody("sprocket", 5.0, 0.05), PlanarBody("rack", 1.0, 1.0)]
    axle = PinJoint(GroundPoint((0.0, 0.0)), BodyPoint("sprocket"), "axle")
    law = ContactLaw(K, 4e3, 0.15, 1e5)
    contact = PinContact(pins, [_sprocket()], law, pitch=PITCH)
    system = MultibodySystem(None, bodies, contacts=[contact], joints=[axle],
                             forces=[BodyTorque("sprocket", T)], drivers=_held("rack"))
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 0.2), q0, v0, method="hht", alpha=-0.3, h=2e-3,
                   output_times=[0.2])
    assert res.success, res.message
    x, xd = system.expand(0.2, res.q[-1], res.v[-1])
    i = system.body_index["sprocket"][2]
    assert x[i] > 0.05 and abs(xd[i]) < 5e-3  # turned onto the flanks, nearly at rest
    r = contact.state(system.view, 0.2, x, xd)
    assert r.torque[0] == pytest.approx(-T, rel=1e-5)
    p, f = r.points, r.force
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), RS, rtol=1e-12)  # the pitch circle
    ft = (f * np.stack([-p[:, 1], p[:, 0]], 1)).sum(1) / RS  # tangential (counter-clockwise)
    assert RS * ft.sum() == pytest.approx(T, rel=1e-5)
    assert (r.normal_force[:, 0] > 0).all() and (ft > 0).all()  # both teeth carry


def test_a_driven_sprocket_moves_a_rack_one_pitch_per_tooth():
    """Rack and pinion: a rack of pins at the tooth chord, pressed down by a force W on a
    sprocket turned at ω and pulled back by a load F, moves one pitch per tooth — mean speed
    ω N p / (2π) — although F is 1.4 times what friction alone (μ W) could carry. (W keeps the
    rack on the teeth against the polygon's lift, ≈ R (1 − cos π/N) per tooth.)"""
    from solver.force_elements import PointForce

    omega, mu, W = 3.0, 0.15, 4.0e3
    T = 2 * math.pi / (N * omega)  # one tooth [s]
    pins = [BodyPoint("rack", (k * PITCH, 0.0)) for k in range(-2, 6)]
    bodies = [PlanarBody("sprocket", 5.0, 0.05), PlanarBody("rack", 50.0, 1.0, position=(0.0, RS))]
    drive = [Driver("sprocket", "x"), Driver("sprocket", "y"),
             Driver("sprocket", "theta", velocity=omega), Driver("rack", "theta")]
    load = PointForce(BodyPoint("rack"), (1.4 * mu * W, -W))  # F against the motion (−x)
    law = ContactLaw(K, CD, mu, 1e5)
    contact = PinContact(pins, [_sprocket()], law, pitch=PITCH)
    system = MultibodySystem(None, bodies, contacts=[contact], drivers=drive, forces=[load])
    q0, v0 = system.initial_state()
    ts = [T, 3 * T]
    res = simulate(system, (0.0, ts[1]), q0, v0, method="hht", alpha=-0.3, h=1e-3,
                   output_times=ts)
    assert res.success, res.message
    x = [system.expand(t, q, v)[0][system.body_index["rack"][0]]
         for t, q, v in zip(res.t, res.q, res.v, strict=True)]
    assert x[1] - x[0] == pytest.approx(-2 * PITCH, rel=0.01)


def test_geometry_is_checked_on_input():
    with pytest.raises(SolverError, match=r"chain pitch 0\.17 m does not fit 10 teeth"):
        PinContact([BodyPoint("rack")], [_sprocket()], pitch=0.17, name="teeth")
    PinContact([BodyPoint("rack")], [_sprocket()], pitch=PITCH * 1.01)  # within the play
    with pytest.raises(SolverError, match="arc_radius 0.02 m must exceed the pin radius"):
        Sprocket("s", RS, N, RP, RT, 0.02)
    with pytest.raises(SolverError, match="leave no tooth"):
        Sprocket("s", RS, 16, RP, RT, RA)
    with pytest.raises(SolverError, match="teeth must be an integer >= 3"):
        Sprocket("s", RS, 2, RP, RT, RA)
    with pytest.raises(SolverError, match="roller 'w': radius must be positive"):
        Roller("w", 0.0)
    with pytest.raises(SolverError, match="a pin is a MeshPoint or a BodyPoint"):
        PinContact([GroundPoint((0.0, 0.0))], [Roller("w", 0.1)])
    body = PlanarBody("w", 1.0, 1.0)
    with pytest.raises(SolverError, match="contact 'pins': unknown body 'rack'"):
        MultibodySystem(None, [body], contacts=[PinContact([BodyPoint("rack")],
                                                             [Roller("w", 0.1)])])


def test_seat_phase_centres_the_gaps_on_the_pins():
    a = 0.3 + 2 * math.pi / N * np.arange(4) + np.array([0.01, -0.01, 0.005, -0.005])
    assert seat_phase(N, a) == pytest.approx(0.3, abs=1e-4)
    assert seat_phase(N, a + 2 * math.pi / N) == pytest.approx(0.3, abs=1e-4)


# -- PinGround: the points on a ground half-plane --------------------------------------------------
def _link_on_ground(mu: float, slope: float, tilt: float = 0.0, weights=None):
    """A rigid link (two pins, gravity) and a short cable (mesh pins) resting on a plane tilted by
    ``tilt`` [rad], both pressed a little into it."""
    n = np.array([-math.sin(tilt), math.cos(tilt)])
    link = PlanarBody("link", 20.0, 0.05, position=(0.1, -0.001), angle=0.02,
                      gravity=(0.0, -9.81))
    el = Cable2D(section=Section.rectangle(0.05, 0.01))
    mesh = Mesh.straight(el, 0.4, 4, origin=np.array([-0.35, -0.04]))
    model = AncfModel(mesh, "cable-eb", Material(E=1e8, rho=1000.0))
    pins = [BodyPoint("link", (-0.075, 0.0)), BodyPoint("link", (0.075, 0.0))]
    pins += [MeshPoint(k, (0.0, 0.0, 0.0)) for k in range(4)]
    contact = PinGround(pins, ContactLaw(K, CD, mu, slope), normal=n, point=(0.0, 0.0),
                        weights=None if weights is None else weights(len(pins)))
    return MultibodySystem(model, [link], contacts=[contact]), contact


@pytest.mark.parametrize("regime", ["sliding", "sticking"])
def test_ground_tangents_are_exact(regime):
    slope, vel = (1e5, 0.5) if regime == "sliding" else (1e6, 2e-5)
    system, contact = _link_on_ground(0.3, slope, tilt=0.1)
    rng = np.random.default_rng(3)
    q, _ = system.initial_state()
    q = q + 1e-4 * rng.standard_normal(system.n)
    v = vel * rng.standard_normal(system.n)
    r = contact.state(system.view, 0.0, *system.expand(0.0, q, v))
    assert (r.normal_force[:, 0] > 0).sum() >= 4
    _check_tangent(system, q, v, h=1e-8 if regime == "sliding" else 1e-9)


def _weights(n):
    return np.random.default_rng(11).uniform(0.3, 2.0, n)


@pytest.mark.parametrize("make", [_mixed_system, _link_on_ground])
def test_weights_scale_each_pins_law(make):
    """A pin of weight w carries w times the unit law's force at the same state (σ, the
    friction's shape, does not change), and the tangent stays exact."""
    (plain, c1), (scaled, c2) = make(0.3, 1e5), make(0.3, 1e5, weights=_weights)
    rng = np.random.default_rng(5)
    q, _ = plain.initial_state()
    q = q + 1e-4 * rng.standard_normal(plain.n)
    v = 0.5 * rng.standard_normal(plain.n)
    f1 = c1.state(plain.view, 0.0, *plain.expand(0.0, q, v)).force
    f2 = c2.state(scaled.view, 0.0, *scaled.expand(0.0, q, v)).force
    assert (np.abs(f1).sum(1) > 0).sum() >= 4
    np.testing.assert_allclose(f2, _weights(len(c1.points))[:, None] * f1, rtol=1e-12,
                               atol=1e-12 * np.abs(f1).max())
    _check_tangent(scaled, q, v, h=1e-8)
    with pytest.raises(SolverError, match="weights must be"):
        make(0.3, 1e5, weights=lambda n: -np.ones(n))


def test_a_link_resting_on_the_ground_sinks_its_weight_over_k():
    """A level rigid link of mass m on two pins settles δ = m g / (2 k) into the ground, each pin
    carrying half the weight; with friction the sticking link stays put."""
    m, g = 20.0, 9.81
    link = PlanarBody("link", m, 0.05, position=(0.0, 0.0), gravity=(0.0, -g))
    pins = [BodyPoint("link", (-0.075, 0.0)), BodyPoint("link", (0.075, 0.0))]
    contact = PinGround(pins, ContactLaw(K, CD, 0.5, 1e6))
    system = MultibodySystem(None, [link], contacts=[contact])
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 0.1), q0, v0, method="hht", alpha=-0.3, h=1e-3,
                   output_times=[0.1])
    assert res.success, res.message
    q = res.q[-1]
    x, y, th = q[system.body_index["link"]]
    assert -y == pytest.approx(m * g / (2 * K), rel=1e-6)
    assert abs(x) < 1e-9 and abs(th) < 1e-9
    r = contact.state(system.view, 0.1, *system.expand(0.1, q, res.v[-1]))
    np.testing.assert_allclose(r.normal_force[:, 0], m * g / 2, rtol=1e-6)


def test_ground_input_is_checked():
    with pytest.raises(SolverError, match="normal"):
        PinGround([BodyPoint("link")], normal=(0.0, 0.0))
    with pytest.raises(SolverError, match="no pins"):
        PinGround([])


def _entries(contact, system, x, xd):
    """The contact's forces on the full coordinates and its COO tangent entries at ``(x, xd)``."""
    Q = np.zeros(x.size)
    contact.add_forces(system.view, 0.0, x, xd, Q)
    return Q, contact.tangent_entries(system.view, 0.0, x, xd)


@pytest.mark.parametrize("make", [_mixed_system, _link_on_ground])
def test_a_call_reuses_the_last_evaluation_only_at_the_same_state(make):
    """The tangent after the forces at the same state reuses their pair evaluation; a call at
    any other state, also one reached by changing the caller's array in place, is evaluated
    afresh: forces and tangent entries equal a new contact's to the last bit."""
    system, contact = make(0.3, 1e5)
    rng = np.random.default_rng(13)
    q, _ = system.initial_state()
    q = q + 1e-4 * rng.standard_normal(system.n)
    v = 0.5 * rng.standard_normal(system.n)
    xa, xd = system.expand(0.0, q, v)
    xb = xa + 1e-6

    def fresh(x):
        s, c = make(0.3, 1e5)
        return _entries(c, s, x.copy(), xd.copy())

    def same(a, b):
        return np.array_equal(a[0], b[0]) and all(np.array_equal(u, w) for u, w in
                                                  zip(a[1], b[1], strict=True))

    ref_a, ref_b = fresh(xa), fresh(xb)
    assert ref_a[1][2].size and not same(ref_a, ref_b)
    assert same(_entries(contact, system, xa, xd), ref_a)
    assert same(_entries(contact, system, xa, xd), ref_a)  # both calls from the kept one
    assert same(_entries(contact, system, xb, xd), ref_b)
    x = xa.copy()
    Q = np.zeros(x.size)
    contact.add_forces(system.view, 0.0, x, xd, Q)
    x += 1e-6  # the caller's array changed in place: the inputs differ
    assert same((fresh(x)[0], contact.tangent_entries(system.view, 0.0, x, xd)), ref_b)
    r = contact.state(system.view, 0.0, x, xd)  # the kept arrays cannot be changed through it
    with pytest.raises(ValueError, match="read-only"):
        r.normal_force[...] = 0.0
