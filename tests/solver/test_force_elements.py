"""Force elements and planar joints of the composable system (issue 11).

Tangents against central differences of the forces; the joints' Jacobians and force Jacobians
against differences of the constraints; and a wheel on an arm on a chassis — three bodies, two
pins, a prismatic joint, two spring-dampers — against an independent model in minimal
coordinates written here (static equilibrium, the motion, the damped period).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from solver.bodies import PlanarBody
from solver.elements import Cable2D, Section
from solver.errors import SolverError
from solver.force_elements import (
    BodyTorque,
    Bushing,
    PointForce,
    RotationalSpringDamper,
    SpringDamper,
)
from solver.forces import Material
from solver.joints import FixedJoint, PinJoint, PrismaticJoint
from solver.markers import BodyPoint, GroundPoint, MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

G = 9.81


def _fd(fun, x0, h=1e-6):
    return np.array([(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]).T


def _mixed_system():
    """A cable (two elements), two planar bodies and one force element of each kind."""
    el = Cable2D(section=Section.rectangle(0.02, 0.02))
    mesh = Mesh.straight(el, 0.5, 2)
    model = AncfModel(mesh, "cable-eb", Material(E=1e7, rho=1000.0), gravity=(0.0, -G))
    a = PlanarBody("a", 2.0, 0.05, position=(0.1, 0.3), angle=0.2, gravity=(0.0, -G))
    b = PlanarBody("b", 3.0, 0.08, position=(0.6, 0.2), angle=-0.4)
    forces = [
        SpringDamper(BodyPoint("a", (0.1, 0.05)), MeshPoint(1, (0.1, 0.0)), 300.0, 4.0, 0.2,
                     5.0, name="s1"),
        SpringDamper(BodyPoint("a", (-0.05, 0.02)), BodyPoint("b", (0.07, -0.03)), 500.0, 2.0,
                     0.3, name="s2"),
        Bushing(BodyPoint("b", (0.1, 0.0)), GroundPoint((0.7, 0.0)), (100.0, 200.0),
                (1.0, 3.0), offset=(0.0, 0.1)),
        RotationalSpringDamper("a", "b", 20.0, 0.5, 0.3, 1.0),
        RotationalSpringDamper(None, "b", 10.0, 0.2, name="to ground"),
        PointForce(BodyPoint("b", (0.2, 0.1)), (3.0, -4.0), scale=lambda t: 1.0 + t),
        BodyTorque("a", 2.0),
    ]
    return MultibodySystem(model, [a, b], forces=forces)


def test_force_element_tangents_are_exact():
    system = _mixed_system()
    rng = np.random.default_rng(4)
    q0, _ = system.initial_state()
    q = q0 + 1e-2 * rng.standard_normal(system.n)
    v = rng.standard_normal(system.n)
    K, C = (A.toarray() for A in system.tangent(0.3, q, v))
    Kfd = -_fd(lambda x: system.forces(0.3, x, v), q)
    Cfd = -_fd(lambda x: system.forces(0.3, q, x), v)
    scale = np.abs(Kfd).max()
    np.testing.assert_allclose(K, Kfd, atol=1e-6 * scale)
    np.testing.assert_allclose(C, Cfd, atol=1e-6 * np.abs(Cfd).max())
    Kd, Cd = system.dense_tangent(0.3, q, v)  # the dense path: the same numbers
    np.testing.assert_allclose(Kd, K, atol=1e-12 * scale)
    np.testing.assert_allclose(Cd, C, atol=1e-12 * np.abs(C).max())


def test_spring_damper_force_is_the_law():
    """Tension ``k (ℓ − ℓ₀) + c ℓ̇ + f₀`` and equal, opposite forces along the line."""
    body = PlanarBody("m", 1.0, 0.1, position=(0.3, 0.4))
    spring = SpringDamper(GroundPoint((0.0, 0.0)), BodyPoint("m"), 100.0, 5.0, 0.4, 2.0)
    system = MultibodySystem(None, [body], forces=[spring])
    q, v = np.array([0.3, 0.4, 0.0]), np.array([0.6, 0.8, 0.0])  # moving away at 1 m/s
    f = 100.0 * (0.5 - 0.4) + 5.0 * 1.0 + 2.0
    assert spring.tension(system.view, 0.0, q, v) == pytest.approx(f)
    np.testing.assert_allclose(system.forces(0.0, q, v), [-0.6 * f, -0.8 * f, 0.0], atol=1e-12)


def test_force_elements_refuse_nonsense():
    body = PlanarBody("m", 1.0, 0.1)
    with pytest.raises(SolverError, match="spring-damper 's': stiffness must be finite"):
        SpringDamper(GroundPoint((0, 0)), BodyPoint("m"), float("nan"), name="s")
    with pytest.raises(SolverError, match="unknown body 'x'"):
        MultibodySystem(None, [body], forces=[SpringDamper(GroundPoint((0, 0)), BodyPoint("x"),
                                                          1.0)])
    with pytest.raises(SolverError, match="markers have 3 and 2 components"):
        MultibodySystem(None, [body], forces=[SpringDamper(GroundPoint((0, 0, 0)),
                                                          BodyPoint("m"), 1.0)])
    with pytest.raises(SolverError, match="names must be unique"):
        MultibodySystem(None, [body], forces=[BodyTorque("m", 1.0), BodyTorque("m", 2.0)])


def test_planar_joint_jacobians_match_differences():
    a = PlanarBody("a", 2.0, 0.05, position=(0.1, 0.3), angle=0.2)
    b = PlanarBody("b", 3.0, 0.08, position=(0.6, 0.2), angle=-0.4)
    joints = [
        PrismaticJoint(BodyPoint("a", (0.1, 0.0)), BodyPoint("b", (0.0, 0.05)), (1.0, 0.5), 0.1),
        PrismaticJoint(GroundPoint((0.0, 0.0)), BodyPoint("a", (0.02, 0.0)), (0.0, 1.0)),
        FixedJoint(BodyPoint("a", (0.2, 0.1)), BodyPoint("b", (-0.1, 0.0)), 0.3),
    ]
    system = MultibodySystem(None, [a, b], joints=joints)
    rng = np.random.default_rng(5)
    q = system.initial_state()[0] + 1e-1 * rng.standard_normal(system.n)
    J = system.constraint_jacobian(0.0, q).toarray()
    np.testing.assert_allclose(J, _fd(lambda x: system.constraints(0.0, x), q), atol=1e-8)
    lam = rng.standard_normal(system.n_constraints)
    H = system.constraint_force_jacobian(0.0, q, lam).toarray()
    Hfd = _fd(lambda x: system.constraint_jacobian(0.0, x).T @ lam, q)
    np.testing.assert_allclose(H, Hfd, atol=1e-7)


# -- a wheel on an arm on a chassis ----------------------------------------------------------------
MC, JC, MA, JA, MW, JW = 50.0, 5.0, 5.0, 0.1, 10.0, 0.2
A_CM, B_W = 0.2, 0.4  # arm centre of mass and wheel centre from the pivot [m]
PIVOT = 0.2  # pivot on the chassis, x in the chassis frame [m]
KS, CS, LS, H = 1.0e4, 30.0, 0.8, 1.0  # support spring from the ground point (0, H)
K, C, L = 4.7e4, 60.0, 0.305  # arm spring: chassis (PIVOT, 0.3) to the arm 0.1 m from the pivot
E_ARM = 0.1
M0, S, I = MC + MA + MW, MA * A_CM + MW * B_W, MA * A_CM**2 + JA + MW * B_W**2


def _minimal_rhs(t, x):
    """Lagrange's equations in (y, φ) written by hand (the wheel spins freely, ψ̈ = 0)."""
    y, phi, yd, phid = x
    d = np.array([E_ARM * math.cos(phi), E_ARM * math.sin(phi) - 0.3])
    ell = np.linalg.norm(d)
    dl = -0.3 * E_ARM * math.cos(phi) / ell  # ∂ℓ/∂φ
    Qy = -G * M0 + KS * ((H - y) - LS) - CS * yd
    Qphi = -G * S * math.cos(phi) - (K * (ell - L) + C * dl * phid) * dl
    Mm = np.array([[M0, S * math.cos(phi)], [S * math.cos(phi), I]])
    rhs = np.array([Qy + S * math.sin(phi) * phid**2, Qphi])
    yy, pp = np.linalg.solve(Mm, rhs)
    return [yd, phid, yy, pp]


def _equilibrium() -> np.ndarray:
    return fsolve(lambda z: _minimal_rhs(0.0, [z[0], z[1], 0.0, 0.0])[2:], [0.0, 0.0], xtol=1e-12)


def _vehicle_corner(y: float, phi: float, yd: float = 0.0, phid: float = 0.0,
                   psid: float = 0.0) -> MultibodySystem:
    """The same mechanism as items: bodies at ``(y, φ)`` moving with ``(ẏ, φ̇)``, joints,
    spring-dampers, gravity."""
    g = (0.0, -G)
    pc = np.array([PIVOT, y])
    u, du = np.array([math.cos(phi), math.sin(phi)]), np.array([-math.sin(phi), math.cos(phi)])
    vc = np.array([0.0, yd])
    chassis = PlanarBody("chassis", MC, JC, position=(0.0, y), velocity=(0.0, yd), gravity=g)
    arm = PlanarBody("arm", MA, JA, position=tuple(pc + A_CM * u), angle=phi,
                     velocity=tuple(vc + A_CM * phid * du), omega=phid, gravity=g)
    wheel = PlanarBody("wheel", MW, JW, position=tuple(pc + B_W * u),
                       velocity=tuple(vc + B_W * phid * du), omega=psid, gravity=g)
    joints = [
        PrismaticJoint(GroundPoint((0.0, 0.0)), BodyPoint("chassis"), (0.0, 1.0)),
        PinJoint(BodyPoint("chassis", (PIVOT, 0.0)), BodyPoint("arm", (-A_CM, 0.0)), "pivot"),
        PinJoint(BodyPoint("arm", (B_W - A_CM, 0.0)), BodyPoint("wheel"), "axle"),
    ]
    forces = [
        SpringDamper(GroundPoint((0.0, H)), BodyPoint("chassis"), KS, CS, LS, name="support"),
        SpringDamper(BodyPoint("chassis", (PIVOT, 0.3)), BodyPoint("arm", (E_ARM - A_CM, 0.0)),
                     K, C, L, name="suspension"),
    ]
    return MultibodySystem(None, [chassis, arm, wheel], joints=joints, forces=forces)


def test_wheel_on_arm_on_chassis_static_equilibrium():
    y, phi = _equilibrium()
    system = _vehicle_corner(y, phi)
    q, v = system.initial_state()
    # in equilibrium the applied forces are balanced by the joint reactions: Q ∈ range(Φ_qᵀ)
    Q = system.forces(0.0, q, v)
    Jt = system.constraint_jacobian(0.0, q).toarray().T
    lam = np.linalg.lstsq(Jt, Q, rcond=None)[0]
    assert np.linalg.norm(Q - Jt @ lam) < 1e-9 * np.linalg.norm(Q)
    # and started there the mechanism stays at rest
    res = simulate(system, (0.0, 0.5), q, v, method="hht", h=2e-3, output_times=[0.5])
    assert res.success
    assert np.abs(res.q[-1] - q).max() < 1e-8 and np.abs(res.v[-1]).max() < 1e-7


def test_wheel_on_arm_on_chassis_motion_and_period():
    """Started along the arm's linear mode: the motion equals the minimal model's, and the arm
    swings with the damped period of that mode."""
    y, phi = _equilibrium()
    z0 = np.array([y, phi, 0.0, 0.0])
    A = _fd(lambda z: np.asarray(_minimal_rhs(0.0, z)), z0, h=1e-7)
    lam, vec = np.linalg.eig(A)
    k = max((i for i in range(4) if lam[i].imag > 0), key=lambda i: abs(vec[1, i]) / abs(vec[0, i]))
    w = np.real(vec[:, k] * np.conj(vec[1, k]) / abs(vec[1, k]))  # φ part real and positive
    start = z0 + 0.02 * w / w[1]  # 0.02 rad of arm swing in its mode
    system = _vehicle_corner(*start, psid=3.0)
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 0.8, 801)
    res = simulate(system, (0.0, 0.8), q0, v0, method="hht", alpha=0.0, h=1e-3, output_times=ts)
    assert res.success
    ref = solve_ivp(_minimal_rhs, (0.0, 0.8), start, t_eval=ts, rtol=1e-11, atol=1e-13)
    # the trapezoidal rule's phase error at ωh ≈ 0.03 over ~3 periods: ~3e-3 of the amplitude
    for got, want in ((res.q[:, 1], ref.y[0]), (res.q[:, 5], ref.y[1])):  # chassis y, arm φ
        np.testing.assert_allclose(got, want, atol=5e-3 * np.ptp(want))
    np.testing.assert_allclose(res.v[:, 8], 3.0, atol=1e-9)  # the wheel spins freely
    dphi = res.q[:, 5] - phi
    i = np.flatnonzero(np.diff(np.sign(dphi)) != 0)
    tc = ts[i] - dphi[i] * (ts[i + 1] - ts[i]) / (dphi[i + 1] - dphi[i])
    measured = 2.0 * np.mean(np.diff(tc))
    assert len(tc) >= 3
    assert measured == pytest.approx(2.0 * math.pi / lam[k].imag, rel=0.01)


def test_relative_driver_is_eliminated_and_carries_its_inertia():
    """A wheel B driven relative to a free body A (a sprocket turning on a chassis): one
    coordinate remains, ``(J_A + J_B) θ̈_A = τ − J_B α_rel``; B's angle follows θ_A + ∫ω_rel."""
    from solver.bodies import Ramp
    from solver.drivers import Driver

    JA, JB, tau = 2.0, 0.5, 3.0
    rel = Ramp(0.0, 1.0, 5.0)  # relative speed 0 → 5 rad/s over 1 s: α_rel = 5 rad/s²
    a, b = PlanarBody("a", 10.0, JA), PlanarBody("b", 1.0, JB)
    drivers = [Driver(n, c) for n in "ab" for c in ("x", "y")]
    drivers.append(Driver("b", "theta", velocity=rel, relative_to="a"))
    system = MultibodySystem(None, [a, b], forces=[BodyTorque("b", tau)], drivers=drivers)
    assert system.n == 1
    q0, v0 = system.initial_state()
    ts = np.array([0.5, 1.0, 1.5])
    res = simulate(system, (0.0, 1.5), q0, v0, method="hht", alpha=0.0, h=1e-3, output_times=ts)
    # θ_A: constant acceleration until 1 s, then τ/(J_A + J_B)
    a1, a2 = (tau - JB * 5.0) / (JA + JB), tau / (JA + JB)
    late = 0.5 * a1 + a1 * (ts - 1) + 0.5 * a2 * (ts - 1) ** 2
    th_a = np.where(ts <= 1.0, 0.5 * a1 * ts**2, late)
    # the trapezoidal rule is exact for piecewise-constant accelerations but for the step that
    # ends on the ramp's corner (α_rel is right-continuous): h/2 Δa of velocity, 0.5 s long
    tol = np.where(ts < 1.0, 1e-9, 1e-3 / 2 * (a2 - a1) * np.maximum(ts - 1.0, 1e-3 / 2) * 1.01)
    assert np.all(np.abs(res.q[:, 0] - th_a) <= tol)
    th_b = [system.rotor_state("b", t, q, v)[0] for t, q, v in zip(res.t, res.q, res.v,
                                                                   strict=True)]
    assert np.all(np.abs(th_b - th_a - [rel.integral(t) for t in ts]) <= tol)
    # the absolute driver of a's x holds it: its reaction balances nothing (no force on x)
    assert system.driver_reaction("a", "x", 0.5, res.q[0], res.v[0]) == pytest.approx(0.0)


def test_undamped_mechanism_conserves_its_energy():
    """With the dampers off, the wheel on the arm on the chassis keeps kinetic + spring +
    gravity energy (the trapezoidal rule: bounded oscillation of O((ωh)²), no drift)."""
    import dataclasses

    y, phi = _equilibrium()
    system = _vehicle_corner(y + 0.02, phi + 0.05, psid=2.0)
    forces = [dataclasses.replace(f, damping=0.0) for f in system.force_elements]
    system = MultibodySystem(None, system.bodies, joints=system.joints[:3], forces=forces)
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 0.5, 26)
    res = simulate(system, (0.0, 0.5), q0, v0, method="hht", alpha=0.0, h=1e-3, output_times=ts)
    E = np.array([sum(system.energies(t, q, v)) for t, q, v in zip(res.t, res.q, res.v,
                                                                   strict=True)])
    kin = np.array([system.energies(t, q, v)[0] for t, q, v in zip(res.t, res.q, res.v,
                                                                   strict=True)])
    assert kin.max() > 2.0  # the motion is not trivial (J)
    assert np.abs(E - E[0]).max() < 1e-5 * kin.max()  # measured 1e-6
