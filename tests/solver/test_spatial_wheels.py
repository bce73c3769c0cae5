"""Contact wheels on spatial bodies (solver.contact.wheels): a belt's wheel and a sprocket on a
:class:`SpatialBody` in the x–y plane give the planar body's contact forces, and the planar
generalized forces mapped through the natural coordinates; the same configuration turned rigidly
in space gives the turned forces (frame invariance); the tangents are exact against central
differences; a free spatial wheel resting on a straight 3-D cable carries its weight."""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import PlanarBody, SpatialBody
from solver.constraints import Joint
from solver.contact import BeltContact, ContactLaw, PinContact, Sprocket, Wheel
from solver.elements import Cable3D, Section
from solver.forces import Material
from solver.markers import MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

R, ZW = 0.1, 0.03  # wheel radius, the wheel plane's offset along the body's third axis [m]
X0, Y0, TH = 0.013, 0.1 - 2e-3, 0.4  # the wheel body's centre and angle
OM, VEL = 3.0, (0.05, -0.02)  # its rate and velocity
# sprocket: 10 teeth of the M113's proportions (docs/vehicle.md §5), pitch 2 R_s sin(π/N)
RS, N, RP, RT, RA = 0.245326, 10, 0.0232, 0.2605, 0.089


def _rz(th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rotation(seed: int = 5) -> np.ndarray:
    """An arbitrary proper rotation (QR of a random matrix)."""
    Q, Rr = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    Q = Q * np.sign(np.diag(Rr))
    return Q if np.linalg.det(Q) > 0 else -Q


def _cable(n=12, length=0.6, y=0.0):
    el = Cable3D(section=Section.rectangle(0.05, 0.01))
    return Mesh.straight(el, length, n, origin=np.array([-0.5 * length, y, ZW]))


def _bodies(spatial: bool, name="w", position=(X0, Y0), angle=TH):
    if spatial:
        return SpatialBody(name, 2.0, np.diag([0.01, 0.01, 0.02]), (*position, 0.0),
                           rotation=_rz(angle))
    return PlanarBody(name, 2.0, 0.02, position, angle)


def _belt(spatial: bool, mu=0.3, slope=1e5, clamped=False):
    mesh = _cable()
    if clamped:  # e = B q + b: the wheel's mesh rows and columns through B
        mesh = mesh.with_joints([Joint("prescribed", nodes=(k,)) for k in (0, mesh.n_nodes - 1)])
    model = AncfModel(mesh, "cable-eb", Material(E=1e8, rho=1000.0))
    contact = BeltContact(mesh, [Wheel("w", R, width=0.08, z=ZW)],
                          ContactLaw(2e8, 2e3, mu, slope), n_points=4)
    return MultibodySystem(model, [_bodies(spatial)], contacts=[contact]), contact


def _pins(spatial: bool, mu=0.3, slope=1e5):
    """Mesh pins along a 3-D cable across the top of a sprocket (gaps, flanks, tips)."""
    mesh = _cable(n=6, y=RS - 0.004)
    model = AncfModel(mesh, "cable-eb", Material(E=1e8, rho=1000.0))
    pins = [MeshPoint(k, (x, 0.0, 0.0)) for k in (2, 3) for x in (0.0, 0.02, 0.05, 0.08)]
    contact = PinContact(pins, [Sprocket("w", RS, N, RP, RT, RA, math.pi / 2)],
                         ContactLaw(2e6, 5e3, mu, slope), name="teeth")
    body = _bodies(spatial, position=(0.0, 0.0), angle=0.03)
    return MultibodySystem(model, [body], contacts=[contact]), contact


def _state(system, seed=2, dq=1e-4, dv=0.3):
    """The initial state perturbed (mesh only) with random mesh velocities and the wheel's."""
    rng = np.random.default_rng(seed)
    q, v = system.initial_state()
    ms = system.mesh_slice
    q[ms] += dq * rng.standard_normal(ms.stop - ms.start)
    v[ms] = dv * rng.standard_normal(ms.stop - ms.start)
    return q, v


def _planar_to_spatial(system_s, q_p, v_p, system_p):
    """The spatial system's state of the planar one: ``r = (x, y, 0)``, ``A = R_z(θ)``,
    ``Ȧ = θ̇ [e_z]ₓ A``, and ``T = ∂q_s/∂q_p (12, 3)`` of the wheel's coordinates."""
    q, v = np.zeros(system_s.n), np.zeros(system_s.n)
    ms = system_p.mesh_slice
    q[system_s.mesh_slice], v[system_s.mesh_slice] = q_p[ms], v_p[ms]
    x, y, th = q_p[system_p.body_index["w"]]
    xd, yd, om = v_p[system_p.body_index["w"]]
    A = _rz(th)
    dA = np.array([[-math.sin(th), -math.cos(th), 0.0], [math.cos(th), -math.sin(th), 0.0],
                   [0.0, 0.0, 0.0]])
    i = system_s.body_index["w"]
    q[i] = np.r_[x, y, 0.0, A.T.ravel()]
    v[i] = np.r_[xd, yd, 0.0, (om * dA).T.ravel()]
    T = np.zeros((12, 3))
    T[0, 0] = T[1, 1] = 1.0
    T[3:, 2] = dA.T.ravel()
    return q, v, T


def _contact_forces(system, contact, q, v):
    Q = np.zeros(system.n)
    contact.add_forces(system.view, 0.0, q, v, Q)
    return Q


@pytest.mark.parametrize("make", [_belt, _pins])
def test_a_spatial_wheel_in_the_plane_is_the_planar_wheel(make):
    sp_, cs = make(True)
    pl, cp = make(False)
    q_p, v_p = _state(pl)
    i = pl.body_index["w"]
    q_p[i] += [1e-3, -2e-3, 0.1] if make is _belt else [0.0, 0.0, 0.02]
    v_p[i] = [*VEL, OM]
    q_s, v_s, T = _planar_to_spatial(sp_, q_p, v_p, pl)
    rp, rs = cp.state(pl.view, 0.0, q_p, v_p), cs.state(sp_.view, 0.0, q_s, v_s)
    on = (rp.pressure if make is _belt else rp.normal_force) > 0
    assert on.sum() >= 4
    ref = np.abs(rp.force).max()
    np.testing.assert_allclose(rs.force[..., :rp.force.shape[-1]], rp.force, rtol=0,
                               atol=1e-12 * ref)
    Qp, Qs = _contact_forces(pl, cp, q_p, v_p), _contact_forces(sp_, cs, q_s, v_s)
    ms_p, ms_s = pl.mesh_slice, sp_.mesh_slice
    scale = np.abs(Qp).max()
    np.testing.assert_allclose(Qs[ms_s], Qp[ms_p], rtol=0, atol=1e-12 * scale)
    # the planar body's generalized force is the spatial one's through q_s(q_p)
    np.testing.assert_allclose(T.T @ Qs[sp_.body_index["w"]], Qp[i], rtol=0, atol=1e-12 * scale)


def _turned(system, q, v, Rm):
    """The state turned rigidly by ``Rm``: the mesh's nodal vectors, the body's r, u, v, w."""
    q2, v2 = q.copy(), v.copy()
    ms = system.mesh_slice
    for x, x2 in ((q, q2), (v, v2)):
        x2[ms] = (x[ms].reshape(-1, 3) @ Rm.T).ravel()
        i = system.body_index["w"]
        x2[i] = (x[i].reshape(4, 3) @ Rm.T).ravel()
    return q2, v2


@pytest.mark.parametrize("make", [_belt, _pins])
def test_forces_turn_with_a_rigid_rotation_of_everything(make):
    system, contact = make(True)
    q, v, _ = _planar_to_spatial(system, *_state(make(False)[0]), make(False)[0])
    i = system.body_index["w"]
    Rm = _rotation()
    # a wheel also turning out of the plane: ω = (0.4, −0.7, 3) (Ȧ = [ω]ₓ A)
    A = q[i][3:].reshape(3, 3).T
    v[i][3:] = ((np.array([[0, -3.0, -0.7], [3.0, 0, -0.4], [0.7, 0.4, 0]]) @ A).T).ravel()
    Q = _contact_forces(system, contact, q, v)
    Q2 = _contact_forces(system, contact, *_turned(system, q, v, Rm))
    assert np.abs(Q).max() > 1.0
    np.testing.assert_allclose(Q2, _turned(system, Q, Q, Rm)[0], rtol=0,
                               atol=1e-10 * np.abs(Q).max())


def _fd(fun, x0, h):
    return np.array([(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]).T


@pytest.mark.parametrize("make", [_belt, _pins])
@pytest.mark.parametrize("regime", ["sliding", "sticking"])
def test_tangents_are_exact_on_the_spatial_wheel(make, regime):
    # sliding: slip speeds ≫ the creep μ f_n / c_t; sticking: ≪ it
    slope, vel = (1e6, 2.0) if regime == "sliding" else (1e7, 1e-5)
    system, contact = make(True, slope=slope, **({"clamped": True} if make is _belt else {}))
    q, v = _state(system, dv=vel)
    i = system.body_index["w"]
    # a wheel tilted out of the plane a little, turning about all axes
    q[i][3:] = (_rz(0.03 if make is _pins else TH) @ _small(_rotation(3))).T.ravel()
    A = q[i][3:].reshape(3, 3).T
    v[i][:3] = vel * np.array([0.5, -0.2, 0.1])
    v[i][3:] = ((vel * np.array([[0, -3.0, -0.7], [3.0, 0, -0.4], [0.7, 0.4, 0]]) @ A).T).ravel()
    r = contact.state(system.view, 0.0, q, v)
    pn = r.pressure if make is _belt else r.normal_force
    on = pn > 0
    sig = slope * r.slip[on] / (0.3 * pn[on])
    assert on.sum() >= 3
    assert np.median(sig) > 3 if regime == "sliding" else (sig < 0.1).all()
    K, C = (M.toarray() for M in system.tangent(0.0, q, v))
    h = 1e-8 if regime == "sliding" else 1e-9
    Kfd = -_fd(lambda x: system.forces(0.0, x, v), q, h)
    Cfd = -_fd(lambda x: system.forces(0.0, q, x), v, 1e-7)
    np.testing.assert_allclose(K, Kfd, atol=2e-6 * np.abs(Kfd).max())
    np.testing.assert_allclose(C, Cfd, atol=1e-6 * np.abs(Cfd).max())
    Kd, Cd = system.dense_tangent(0.0, q, v)
    np.testing.assert_allclose(Kd, K, atol=1e-10 * np.abs(K).max())
    np.testing.assert_allclose(Cd, C, atol=1e-10 * np.abs(C).max())
    # the wheel's own blocks are exercised: nonzero couplings to the mesh
    ms = system.mesh_slice
    assert np.abs(K[i][:, ms]).max() > 1e-3 * np.abs(K).max()


def _small(Rm: np.ndarray, angle: float = 0.05) -> np.ndarray:
    """A rotation by ``angle`` about the axis of ``Rm``."""
    w = np.array([Rm[2, 1] - Rm[1, 2], Rm[0, 2] - Rm[2, 0], Rm[1, 0] - Rm[0, 1]])
    w = angle * w / np.linalg.norm(w)
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(w).as_matrix()


def test_a_free_spatial_wheel_resting_on_a_cable_carries_its_weight():
    """A spatial wheel under gravity settles on a straight 3-D cable clamped at both ends: the
    contact's force on the wheel balances its weight, and the wheel stays upright."""
    g, m = 9.81, 2.0
    mesh = _cable(n=12)
    mesh = mesh.with_joints([Joint("prescribed", nodes=(k,)) for k in (0, mesh.n_nodes - 1)])
    model = AncfModel(mesh, "cable-eb", Material(E=2e11, rho=1000.0), damping=(5e-3, 0.0))
    # the centre of mass in the wheel's plane (off it the line contact tips the wheel over)
    wheel = SpatialBody("w", m, np.diag([0.005, 0.005, 0.01]), (0.0, R - 5e-5, ZW),
                        gravity=(0.0, -g, 0.0))
    contact = BeltContact(mesh, [Wheel("w", R, width=0.08)],
                          ContactLaw(2e8, 1e6, 0.3, 1e5), n_points=4)
    system = MultibodySystem(model, [wheel], contacts=[contact])
    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 0.15), q0, v0, method="hht", alpha=-0.3, h=2e-3,
                   output_times=[0.15])
    assert res.success, res.message
    q, v = system.expand(0.15, res.q[-1], res.v[-1])
    r = contact.state(system.view, 0.15, q, v)
    np.testing.assert_allclose(r.wheel_force[0], [0.0, m * g, 0.0], atol=1e-4 * m * g)
    A = q[system.body_index["w"]][3:].reshape(3, 3).T
    assert abs(A[:, 2] @ [0.0, 0.0, 1.0] - 1.0) < 1e-8  # the axis stays along z


def test_wheels_on_spatial_bodies_are_checked():
    from solver.errors import SolverError
    from solver.markers import BodyPoint

    mesh = _cable(n=6, y=RS - 0.004)
    model = AncfModel(mesh, "cable-eb", Material(E=1e8, rho=1000.0))
    pins = [MeshPoint(2, (0.0, 0.0, 0.0))]
    sprockets = [Sprocket(b, RS, N, RP, RT, RA) for b in ("w", "p")]
    mixed = [_bodies(True), _bodies(False, name="p")]
    with pytest.raises(SolverError, match="all planar or all spatial bodies"):
        MultibodySystem(model, mixed, contacts=[PinContact(pins, sprockets)])
    link = PlanarBody("link", 1.0, 0.01)
    with pytest.raises(SolverError, match="pins on spatial wheels are points of a 3-D mesh"):
        MultibodySystem(model, [_bodies(True), link],
                        contacts=[PinContact([BodyPoint("link")], sprockets[:1])])
    off = BeltContact(mesh, [Wheel("p", R, centre=(0.1, 0.0, 0.0))])
    with pytest.raises(SolverError, match="is on a planar body: its centre is the body's origin"):
        MultibodySystem(model, [_bodies(False, name="p")], contacts=[off])
    with pytest.raises(SolverError, match="axis must be 3 finite numbers"):
        Wheel("w", R, axis=(0.0, 0.0, 0.0))
