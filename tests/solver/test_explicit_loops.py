"""The explicit Adams PECE on a pendulum hung from a crank turned by a driver (a rheonomic
constraint: γ carries Φ_qt and Φ_tt) and on a closed slider-crank loop, against independent
minimal-coordinate ODEs integrated by scipy here; the constraints stay at round-off."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import PlanarBody
from solver.drivers import Driver
from solver.joints import PinJoint, PrismaticJoint
from solver.markers import BodyPoint, GroundPoint
from solver.multibody import MultibodySystem
from solver.simulate import simulate
from tests.solver.test_explicit_multibody import G, _angle, _drift, _reference
from tests.test_scene_bodies_only import PENDULUM


def test_pendulum_on_a_driven_crank_feels_the_rheonomic_constraint():
    """The crank turns at ω by a driver (its angle is eliminated: the pin at its tip is a
    rheonomic constraint of the link). Minimal coordinate φ of the link with the pivot
    ``p(t) = r (cos ωt, sin ωt)``: ``J_O φ'' = −m (L/2) (p̈ · e'(φ) + g cos φ)``."""
    r, w, m, L = 0.2, 3.0, 1.5, 0.8
    crank = PlanarBody("crank", 1.0, 0.01)
    link = PlanarBody("link", m, m * L**2 / 12, position=(r, -L / 2), angle=-np.pi / 2,
                      velocity=(0.0, w * r), gravity=(0.0, -G))
    joints = [PinJoint(BodyPoint("crank"), GroundPoint((0.0, 0.0))),
              PinJoint(BodyPoint("crank", (r, 0.0)), BodyPoint("link", (-L / 2, 0.0)))]
    system = MultibodySystem(None, [crank, link], joints=joints,
                             drivers=[Driver("crank", "theta", velocity=w)])
    JO = m * L**2 / 3

    def rhs(t, y):
        p_dd = -w * w * r * np.array([math.cos(w * t), math.sin(w * t)])
        e_d = np.array([-math.sin(y[0]), math.cos(y[0])])
        return [y[1], -m * 0.5 * L * (p_dd @ e_d + G * math.cos(y[0])) / JO]

    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 2.0, 9)
    res = simulate(system, (0.0, 2.0), q0, v0, method="abm", output_times=ts, rtol=1e-9,
                   atol=1e-11, order=6)
    assert res.success, res.message
    phi = _angle(system, "link", res)
    ref = _reference(rhs, 2.0, [-np.pi / 2, 0.0], ts)
    assert np.abs(phi - ref).max() < 1e-6
    assert np.abs(ref - ref[0]).max() > 0.3  # the crank really swings it
    assert max(_drift(system, res)) < 1e-10


def _slider_crank_kinematics(theta, r, l):
    """Crank centre, rod centre, rod angle and slider x of the closed loop at crank angle θ
    (complex-safe for complex-step derivatives)."""
    a = r * np.array([np.cos(theta), np.sin(theta)])
    xb = r * np.cos(theta) + np.sqrt(l * l - (r * np.sin(theta)) ** 2)
    beta = np.arctan(-r * np.sin(theta) / (xb - r * np.cos(theta)))
    return a / 2, (a + np.stack([xb, 0.0 * xb])) / 2, beta, xb


def test_closed_slider_crank_loop_matches_its_minimal_coordinate_ode():
    r, l = 0.1, 0.3
    m1, m2, m3 = 1.0, 2.0, 0.5
    J1, J2 = m1 * r**2 / 12, m2 * l**2 / 12
    th0 = np.pi / 3
    c1, c2, b0, xb0 = (np.real(x) for x in _slider_crank_kinematics(th0, r, l))
    g = (0.0, -G)
    bodies = [PlanarBody("crank", m1, J1, position=tuple(c1), angle=th0, gravity=g),
              PlanarBody("rod", m2, J2, position=tuple(c2), angle=float(b0), gravity=g),
              PlanarBody("slider", m3, 0.01, position=(float(xb0), 0.0), gravity=g)]
    joints = [PinJoint(BodyPoint("crank", (-r / 2, 0.0)), GroundPoint((0.0, 0.0))),
              PinJoint(BodyPoint("crank", (r / 2, 0.0)), BodyPoint("rod", (-l / 2, 0.0))),
              PinJoint(BodyPoint("rod", (l / 2, 0.0)), BodyPoint("slider")),
              PrismaticJoint(GroundPoint((0.0, 0.0)), BodyPoint("slider"), (1.0, 0.0))]
    system = MultibodySystem(None, bodies, joints=joints)
    assert system.n - system.n_constraints == 1

    def mass(theta):  # generalized mass Σ m |∂c/∂θ|² + J (∂β/∂θ)², by complex step
        d = [np.imag(x) / 1e-30 for x in _slider_crank_kinematics(theta + 1e-30j, r, l)]
        return m1 * d[0] @ d[0] + J1 + m2 * d[1] @ d[1] + J2 * d[2] ** 2 + m3 * d[3] ** 2

    def rhs(t, y):
        dm = (mass(y[0] + 1e-5) - mass(y[0] - 1e-5)) / 2e-5
        dV = G * (m1 + m2) * r / 2 * math.cos(y[0])
        return [y[1], -(0.5 * dm * y[1] ** 2 + dV) / mass(y[0])]

    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 0.5, 6)
    res = simulate(system, (0.0, 0.5), q0, v0, method="abm", output_times=ts, rtol=1e-8,
                   atol=1e-10, order=7)
    assert res.success, res.message
    ref = _reference(rhs, 0.5, [th0, 0.0], ts)
    assert np.abs(_angle(system, "crank", res) - ref).max() < 1e-6
    assert ref.min() < 0.0  # it swung through the bottom
    xs = np.array([system.body_coordinates("slider", t, q, v)[0][0]
                   for t, q, v in zip(res.t, res.q, res.v, strict=True)])
    np.testing.assert_allclose(xs, np.real(_slider_crank_kinematics(ref, r, l)[3]), atol=1e-6)
    assert max(_drift(system, res)) < 1e-10


#: the bodies-only pendulum of tests/test_scene_bodies_only.py, integrated by ``abm``
SCENE = PENDULUM.replace('method = "hht"\nstep = 1e-3\nalpha = 0.0',
                         'method = "abm"\nrtol = 1e-9\natol = 1e-11\nstep = 0.01')


def test_scene_method_abm_runs_a_revolute_joint_with_its_multiplier():
    """``[integrator] method = "abm"`` (``step`` its largest step): (J + mL²) θ̈ = −m g L sin θ,
    and the pivot's force at t = 0 (the multiplier): m g cos θ₀ along the rod and, as the
    body's inertia J takes part of the fall, m g sin θ₀ J / (J + mL²) across it."""
    import tomllib

    from icada.scenes.builder import build, run
    from icada.scenes.parse import parse_scene

    m, J, L, th0 = 3.0, 0.05, 0.8, 0.6
    text = SCENE.format(x=L * math.sin(th0), y=-L * math.cos(th0), theta=th0, L=L)
    b = build(parse_scene(tomllib.loads(text), "pendulum.toml"))
    assert b.method == "abm" and b.options == {"rtol": 1e-9, "atol": 1e-11, "max_step": 0.01}
    res = run(b, report=None)
    assert res.success, res.message
    ref = _reference(lambda _, s: [s[1], -m * G * L * math.sin(s[0]) / (J + m * L * L)], 0.5,
                     [th0, 0.0], res.t)
    assert np.abs(res.probes["theta"][:, 0] - ref).max() < 1e-7
    f0 = res.probes["pivot"][0, :2]
    across = math.sin(th0) * J / (J + m * L * L)
    assert np.linalg.norm(f0) == pytest.approx(m * G * math.hypot(math.cos(th0), across),
                                               rel=1e-9)
