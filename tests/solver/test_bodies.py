"""Rigid bodies, drivers, the composite system and nonlinear joints against analytic solutions,
an independent ODE solution in minimal coordinates, trimesh mass properties and differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from solver.bodies import PlanarBody, Ramp, VectorRamp
from solver.constraints import Joint
from solver.drivers import Driver
from solver.elements import Cable2D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.joints import PinJoint, SlidingJoint
from solver.markers import BodyPoint, GroundPoint, MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.presets import pulley
from solver.simulate import simulate

OMEGA = Ramp(0.3, 1.0, 100.0)  # thesis Eq. 3.12
MOMENT = Ramp(0.3, 1.0, -1.1)  # thesis Eq. 3.13


def test_ramp_profiles_match_the_thesis_and_quadrature():
    assert [OMEGA(t) for t in (0.0, 0.3, 0.65, 1.0, 2.0)] == pytest.approx([0, 0, 50, 100, 100])
    assert MOMENT(0.65) == pytest.approx(-0.55)
    for t in (-0.1, 0.2, 0.5, 1.0, 1.7):
        exact = quad(OMEGA, 0.0, t, points=[0.3, 1.0])[0] if t > 0 else 0.0
        assert OMEGA.integral(t) == pytest.approx(exact, abs=1e-10)
    assert OMEGA.rate(0.5) == pytest.approx(100 / 0.7) and OMEGA.rate(1.5) == 0.0


@pytest.mark.parametrize("shape", ["smooth", "linear"])
def test_vector_ramp_derivatives(shape):
    r = VectorRamp((-0.06, 0.0), 0.0, 0.2, shape=shape)
    assert r.state(0.2)[0] == pytest.approx([-0.06, 0, 0]) and r.state(1.0)[1] == pytest.approx(0)
    h = 1e-6
    for t in (0.03, 0.1, 0.17):
        x, v, a = r.state(t)
        np.testing.assert_allclose(v, (r.state(t + h)[0] - r.state(t - h)[0]) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(a, (r.state(t + h)[1] - r.state(t - h)[1]) / (2 * h), atol=1e-5)
    if shape == "smooth":  # starts and ends at rest: the pulley does not strike the belt
        assert r.state(0.0)[1] == pytest.approx(0) and r.state(0.2 - 1e-9)[1] == pytest.approx(
            0, abs=1e-8
        )


def _system(parts):
    return MultibodySystem(None, parts.bodies, forces=parts.forces, drivers=parts.drivers)


def test_pulleys_follow_prescribed_and_applied_torque_analytically():
    parts = pulley("driving", 0.01, 0.058, omega=OMEGA) + pulley("driven", 0.0075, 0.058,
                                                                    torque=MOMENT)
    system = _system(parts)
    assert system.n == 1  # the driver's and both axes' coordinates are eliminated
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 1.5, 7)
    # trapezoidal rule (α = 0) with the ramp corners on the grid: exact for the piecewise-linear
    # torque, so ω matches to round-off; θ (piecewise cubic) has the average-acceleration error
    # h²/12 · Δα, Δα = 1.1/0.0075 the acceleration change over the ramp
    res = simulate(system, (0.0, 1.5), q0, v0, method="hht", h=1e-3, alpha=0.0, output_times=ts)
    assert res.success
    omega = np.array([MOMENT.integral(t) / 0.0075 for t in ts])  # ω = ∫M dt / J
    theta = np.array([quad(lambda s: MOMENT.integral(s) / 0.0075, 0, t)[0] for t in ts])
    np.testing.assert_allclose(res.v[:, 0], omega, rtol=1e-10, atol=1e-10)
    bound = 1e-3**2 / 12 * 1.1 / 0.0075
    assert np.abs(res.q[:, 0] - theta).max() == pytest.approx(bound, rel=1e-3)
    th, w, a = system.rotor_state("driving", 0.65, res.q[0], res.v[0])
    assert (th, w, a) == pytest.approx((OMEGA.integral(0.65), 50.0, 100 / 0.7))
    assert system.driver_torque("driving", 0.65, res.q[0], res.v[0]) == pytest.approx(
        0.01 * 100 / 0.7
    )  # J α with no contact


def test_pulley_bearing_damping_decays_exponentially():
    system = _system(pulley("idler", 0.02, 0.05, damping=0.01, omega0=30.0))
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 2.0), q0, v0, method="hht", h=1e-3, alpha=0.0, output_times=[2.0])
    assert res.v[-1, 0] == pytest.approx(30.0 * math.exp(-0.01 / 0.02 * 2.0), rel=1e-6)


def test_planar_body_pendulum_matches_minimal_coordinates():
    m, L = 2.0, 1.0
    body = PlanarBody("link", m, m * L**2 / 12, position=(L / 2, 0.0), gravity=(0.0, -9.81))
    pin = PinJoint(BodyPoint("link", (-L / 2, 0.0)), GroundPoint((0.0, 0.0)))
    system = MultibodySystem(None, [body], joints=[pin])
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 1.0, 11)
    res = simulate(system, (0.0, 1.0), q0, v0, method="hht", h=5e-4, output_times=ts)
    assert res.success
    JO = m * L**2 / 3  # about the pin: J θ'' = −m g (L/2) cos θ
    ref = solve_ivp(
        lambda t, y: [y[1], -m * 9.81 * 0.5 * L * math.cos(y[0]) / JO],
        (0, 1),
        [0.0, 0.0],
        t_eval=ts,
        rtol=1e-11,
        atol=1e-12,
    )
    np.testing.assert_allclose(res.q[:, 2], ref.y[0], atol=2e-5)
    np.testing.assert_allclose(np.abs(system.constraints(1.0, res.q[-1])), 0, atol=1e-10)


def _fd_jacobian(fun, x0, h=1e-7):
    return np.array([(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]).T


def _incline(angle_deg=30.0):
    """Fixed inclined base cable (1 m) and a free 0.2 m slider cable starting 0.2 m along it."""
    al = math.radians(angle_deg)
    d = np.array([math.cos(al), -math.sin(al)])
    el = Cable2D(section=Section.rectangle(0.02, 0.02))
    nodes = np.array([[0 * d, d], [1.0 * d, d], [0.2 * d, d], [0.4 * d, d]])
    joints = (Joint("prescribed", (0,)), Joint("prescribed", (1,)))
    mesh = Mesh(el, nodes, [[0, 1], [2, 3]], [1.0, 0.2], joints)
    model = AncfModel(mesh, "cable-eb", Material(E=1e9, rho=1000.0), gravity=(0.0, -9.81))
    return MultibodySystem(model, joints=[SlidingJoint(0, 1, (0.0, 0.0, 0.0))]), al


def test_sliding_joint_frictionless_incline():
    """§4.3.3: the slider stays parallel to the base and slides with u = u0 + ½ g sin α t²."""
    system, al = _incline()
    assert system.n_constraints == 4 and system.n == 8 + 2  # slider cable + (u, m)
    q0, v0 = system.initial_state()
    assert q0[-2:] == pytest.approx([0.2, 1.0])
    ts = np.linspace(0.0, 0.2, 5)
    res = simulate(system, (0.0, 0.2), q0, v0, method="hht", h=2e-3, output_times=ts)
    assert res.success
    np.testing.assert_allclose(res.q[:, -2], 0.2 + 0.5 * 9.81 * math.sin(al) * ts**2, atol=1e-7)
    np.testing.assert_allclose(res.q[:, -1], 1.0, atol=1e-6)


def test_sliding_joint_jacobians():
    system, _ = _incline()
    rng = np.random.default_rng(2)
    q = system.initial_state()[0] + 1e-2 * rng.standard_normal(system.n)
    J = system.constraint_jacobian(0.0, q).toarray()
    np.testing.assert_allclose(J, _fd_jacobian(lambda x: system.constraints(0.0, x), q), atol=1e-7)
    lam = rng.standard_normal(system.n_constraints)
    H = system.constraint_force_jacobian(0.0, q, lam).toarray()
    Hfd = _fd_jacobian(lambda x: system.constraint_jacobian(0.0, x).T @ lam, q)
    np.testing.assert_allclose(H, Hfd, atol=1e-6)


def test_nonlinear_mesh_pin_equals_eliminated_pin():
    """A stiff cable pendulum pinned by a Lagrange-multiplier PinJoint moves like the same
    pendulum with the pin eliminated linearly (prescribed r)."""
    el = Cable2D(section=Section.rectangle(0.02, 0.02))
    mat = Material(E=1e8, rho=1000.0)
    free = Mesh.straight(el, 0.5, 2)
    pinned = free.with_joints([Joint("prescribed", (0,), kinds=("r",))])
    ref_model = AncfModel(pinned, "cable-eb", mat, gravity=(0.0, -9.81))
    model = AncfModel(free, "cable-eb", mat, gravity=(0.0, -9.81))
    system = MultibodySystem(
        model, joints=[PinJoint(MeshPoint(0, (0.0, 0.0)), GroundPoint((0, 0)))]
    )
    q0, v0 = system.initial_state()
    kw = dict(method="hht", h=1e-3, output_times=[0.3])
    a = simulate(system, (0.0, 0.3), q0, v0, **kw)
    b = simulate(ref_model, (0.0, 0.3), pinned.q0, None, **kw)
    assert a.success and b.success
    ea = model.coordinates(0.3, a.q[-1])[0]
    eb = ref_model.coordinates(0.3, b.q[-1])[0]
    np.testing.assert_allclose(ea, eb, atol=1e-6)
    assert abs(ea[-4] - 0.5) > 0.05  # it really swung


def test_input_errors():
    with pytest.raises(SolverError, match="driven pulley"):
        pulley("x", 1.0, 0.1, omega=1.0, torque=1.0)
    with pytest.raises(SolverError, match="inertia must be positive"):
        pulley("x", -1.0, 0.1)
    with pytest.raises(SolverError, match="t1"):
        Ramp(1.0, 0.5, 1.0)
    with pytest.raises(SolverError, match="unique"):
        _system(pulley("x", 1.0, 0.1) + pulley("x", 1.0, 0.1))
    body = PlanarBody("b", 1.0, 1.0)
    with pytest.raises(SolverError, match="driven twice"):
        MultibodySystem(None, [body], drivers=[Driver("b", "x"), Driver("b", 0)])
    with pytest.raises(SolverError, match="no coordinate 'z'"):
        MultibodySystem(None, [body], drivers=[Driver("b", "z")])
    with pytest.raises(SolverError, match="unknown body 'c'"):
        MultibodySystem(None, [body], drivers=[Driver("b", "x", relative_to="c")])


def test_spatial_body_torque_free_motion_follows_euler_equations():
    """Natural coordinates (constant mass matrix, 6 orthonormality multipliers): a body spinning
    about a non-principal axis matches Euler's equations J ω̇ = −ω × Jω in body axes; angular
    momentum and orthonormality are kept."""
    from solver.bodies import SpatialBody

    J = np.diag([0.02, 0.05, 0.08])
    rot = np.linalg.qr(np.array([[1.0, 0.2, 0.1], [0.1, 1.0, 0.3], [0.2, 0.1, 1.0]]))[0]
    rot *= np.sign(np.linalg.det(rot))
    w_body0 = np.array([1.0, 8.0, 0.5])  # near the unstable intermediate axis: far from trivial
    body = SpatialBody("top", 3.0, J, rotation=rot, omega=rot @ w_body0, velocity=(0.1, 0, 0))
    system = MultibodySystem(None, [body])
    assert system.n == 12 and system.n_constraints == 6
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 0.5, 6)
    res = simulate(system, (0.0, 0.5), q0, v0, method="hht", h=2.5e-4, alpha=0.0, output_times=ts)
    assert res.success, res.message
    ref = solve_ivp(
        lambda t, w: np.linalg.solve(J, -np.cross(w, J @ w)),
        (0, 0.5),
        w_body0,
        t_eval=ts,
        rtol=1e-11,
        atol=1e-12,
    )
    wb = np.array(
        [SpatialBody.body_angular_velocity(q, v) for q, v in zip(res.q, res.v, strict=True)]
    )
    np.testing.assert_allclose(wb, ref.y.T, atol=1e-4)  # O(h²): 5.6e-5 here, 2.3e-4 at 2h
    L0 = rot @ J @ w_body0
    for q, w in zip(res.q, wb, strict=True):
        A = SpatialBody.rotation_matrix(q)
        np.testing.assert_allclose(A.T @ A, np.eye(3), atol=1e-9)
        np.testing.assert_allclose(A @ J @ w, L0, atol=2e-6)
    np.testing.assert_allclose(res.q[-1, :3], [0.05, 0.0, 0.0], atol=1e-12)  # free flight
    lam = np.random.default_rng(0).standard_normal(6)
    q = res.q[-1]
    H = system.constraint_force_jacobian(0.0, q, lam).toarray()
    Hfd = _fd_jacobian(lambda x: system.constraint_jacobian(0.0, x).T @ lam, q)
    np.testing.assert_allclose(H, Hfd, atol=1e-7)


def test_spatial_body_on_a_spherical_joint_swings_like_the_planar_pendulum():
    """A rod in natural coordinates hung from a spherical joint at its end, released horizontally,
    swings in its plane exactly as the compound pendulum in minimal coordinates."""
    from solver.bodies import SpatialBody
    from solver.markers import SpatialBodyPoint

    m, L = 2.0, 1.0
    J = np.diag([1e-4, m * L**2 / 12, m * L**2 / 12])  # slender rod along body x
    body = SpatialBody("rod", m, J, position=(L / 2, 0.0, 0.0), gravity=(0.0, -9.81, 0.0))
    pin = PinJoint(SpatialBodyPoint("rod", (-L / 2, 0.0, 0.0)), GroundPoint((0.0, 0.0, 0.0)))
    system = MultibodySystem(None, [body], joints=[pin])
    assert system.n_constraints == 3 + 6
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 1.0, 11)
    res = simulate(system, (0.0, 1.0), q0, v0, method="hht", h=5e-4, output_times=ts)
    assert res.success, res.message
    JO = m * L**2 / 3
    ref = solve_ivp(
        lambda t, y: [y[1], -m * 9.81 * 0.5 * L * math.cos(y[0]) / JO],
        (0, 1),
        [0.0, 0.0],
        t_eval=ts,
        rtol=1e-11,
        atol=1e-12,
    )
    angle = np.arctan2(res.q[:, 1], res.q[:, 0])  # of the centre of mass about the pin
    np.testing.assert_allclose(angle, ref.y[0], atol=2e-5)
    np.testing.assert_allclose(res.q[:, 2], 0.0, atol=1e-12)  # stays in its plane
