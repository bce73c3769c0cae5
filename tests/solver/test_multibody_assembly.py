"""Dense in-place tangent assembly of :class:`solver.multibody.MultibodySystem` (issue 7).

``dense_tangent`` must give the numbers of the sparse route (``tangent``, COO/CSR blocks) and
both must be the exact derivatives of the forces: checked against central differences of
``forces`` on a two-pulley belt drive (closed cable loop, a driven and a free rotor) in a state
with sticking points (slip far below ``μ p / c_t``, the linear branch of the tanh law) and
sliding points (slip far above it), once with shared nodes (``B`` the identity) and once with
per-element node copies joined by pins (``B`` a selection, the ``Bᵀ A B`` route).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import Ramp
from solver.constraints import Joint
from solver.contact import BeltContact, ContactLaw
from solver.elements import Cable2D, Section
from solver.forces import Material
from solver.integrators.generalized_alpha import DENSE_NEWTON_LIMIT
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.presets import pulley

R, D, N_EL, SPEED = 0.05, 0.2, 10, 1.0  # belt radius and span [m], elements, belt speed [m/s]
LAW = ContactLaw(9.0e7, 2.0e3, 0.3, 1.0e6)  # k [N/m³], c_d, μ, c_t [N·s/m³] (slope)


def _stadium(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit tangents ``(k, 2)`` at arc length ``s`` on the counter-clockwise stadium
    of the pulley circles (centres (0, 0), (D, 0)); ``s = 0`` at ``(0, −R)``."""
    arc, out_p, out_t = math.pi * R, [], []
    for x in np.mod(s, 2 * D + 2 * arc):
        if x < D:
            out_p.append([x, -R]), out_t.append([1.0, 0.0])
        elif x < D + arc:
            phi = -0.5 * math.pi + (x - D) / R
            out_p.append([D + R * math.cos(phi), R * math.sin(phi)])
            out_t.append([-math.sin(phi), math.cos(phi)])
        elif x < 2 * D + arc:
            out_p.append([D - (x - D - arc), R]), out_t.append([-1.0, 0.0])
        else:
            phi = 0.5 * math.pi + (x - 2 * D - arc) / R
            out_p.append([R * math.cos(phi), R * math.sin(phi)])
            out_t.append([-math.sin(phi), math.cos(phi)])
    return np.array(out_p), np.array(out_t)


def _belt(shared: bool):
    """Belt system and a state ``(t, q, v)`` with sticking and sliding contact points."""
    L = 2 * D + 2 * math.pi * R
    s = (np.arange(N_EL) + 0.3) * L / N_EL  # element start points, off the wrap boundaries
    p, tan = _stadium(s)
    nodes = np.stack([p, tan], axis=1)  # (n, 2 kinds r, r_x, 2)
    sec = Section.rectangle(0.01, 0.004)
    if shared:
        conn, joints = np.c_[np.arange(N_EL), (np.arange(N_EL) + 1) % N_EL], ()
    else:  # own copies of the end nodes, positions pinned (B selects, r_x stays free per side)
        nodes = np.concatenate([nodes, np.roll(nodes, -1, axis=0)])
        conn = np.c_[np.arange(N_EL), N_EL + np.arange(N_EL)]
        joints = tuple(Joint("pin", (N_EL + k, (k + 1) % N_EL)) for k in range(N_EL))
    mesh = Mesh(Cable2D(section=sec), nodes, conn, np.full(N_EL, L / N_EL), joints)
    model = AncfModel(mesh, "cable-eb", Material(E=5e7, rho=1200.0), damping=(500.0, 0.0))
    # driving: prescribed at the belt speed (sticks); driven: free and at rest (slides)
    parts = pulley("driving", 1e-3, R, (0.0, 0.0, 0.0), width=0.01,
                   omega=Ramp(0.0, 0.01, SPEED / R))
    parts += pulley("driven", 5e-4, R, (D, 0.0, 0.0), width=0.01, torque=Ramp(0.0, 0.01, -0.5))
    contact = BeltContact(mesh, parts.wheels, LAW, surface=0.0, n_points=4)
    system = MultibodySystem(model, parts.bodies, contacts=[contact], forces=parts.forces,
                             drivers=parts.drivers)
    rng = np.random.default_rng(7)
    k = nodes.shape[0]
    # rigid circulation at the belt speed: r moves along the tangent, r_x turns with it
    # (central difference of the stadium's tangent along the arc length)
    ds = 1e-6
    s_nodes = np.concatenate([s, np.roll(s, -1)])[:k] if not shared else s
    turn = (_stadium(s_nodes + ds)[1] - _stadium(s_nodes - ds)[1]) / (2 * ds)
    e = nodes.reshape(-1).copy()
    ed = np.stack([SPEED * nodes[:, 1], SPEED * turn], axis=1).reshape(-1)
    e.reshape(k, 2, 2)[:, 0] *= 1.0 - 2e-4  # ≈ 10 µm into both pulleys on the wraps
    ed += 2e-4 * rng.standard_normal(e.size)  # slip ~1e-4 m/s on the driving pulley: sticks
    e += 1e-6 * rng.standard_normal(e.size)
    B = model.mesh.constraints.B.toarray()
    # reduced coordinates of that mesh state (least squares: the pin copies agree up to the noise)
    q, v = system.initial_state(
        q_mesh=np.linalg.lstsq(B, e, rcond=None)[0], v_mesh=np.linalg.lstsq(B, ed, rcond=None)[0]
    )
    return system, 0.05, q, v


@pytest.fixture(scope="module", params=[True, False], ids=["shared-nodes", "pinned-copies"])
def belt(request):
    return _belt(request.param)


def test_state_has_sticking_and_sliding_points(belt):
    system, t, q, v = belt
    assert system.n <= DENSE_NEWTON_LIMIT  # the dense Newton path is the one that uses this
    r = system.contact_state(t, q, v)
    on = r.pressure > 0
    limit = LAW.mu * r.pressure[on] / LAW.slope  # slip speed at which the tanh law saturates
    slip = r.slip[on]
    assert np.count_nonzero(slip < 0.2 * limit) >= 4  # sticking, linear branch
    assert np.count_nonzero(slip > 5.0 * limit) >= 4  # sliding, saturated branch


def test_dense_tangent_equals_sparse_assembly(belt):
    system, t, q, v = belt
    Ks, Cs = (A.toarray() for A in system.tangent(t, q, v))
    Kd, Cd = system.dense_tangent(t, q, v)
    assert isinstance(Kd, np.ndarray) and Kd.shape == (system.n, system.n)
    # same entries summed in another order: round-off only
    np.testing.assert_allclose(Kd, Ks, rtol=0, atol=1e-13 * np.abs(Ks).max())
    np.testing.assert_allclose(Cd, Cs, rtol=0, atol=1e-13 * np.abs(Cs).max())
    i = int(system.body_index["driven"][2])  # the free pulley couples to the mesh both ways
    mesh = system.mesh_slice
    assert np.abs(Cd[i, mesh]).max() > 0 and np.abs(Cd[mesh, i]).max() > 0
    assert np.abs(Kd[i, mesh]).max() > 0 and Cd[i, i] != 0


def test_dense_tangent_is_the_derivative_of_the_forces(belt):
    system, t, q, v = belt

    def fd(fun, x0, h):
        cols = [(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]
        return np.array(cols).T

    Kd, Cd = system.dense_tangent(t, q, v)
    Kf = -fd(lambda x: system.forces(t, x, v), q, 1e-9)
    Cf = -fd(lambda x: system.forces(t, q, x), v, 1e-7)
    assert np.abs(Kd - Kf).max() <= 1e-5 * np.abs(Kf).max()
    assert np.abs(Cd - Cf).max() <= 1e-5 * np.abs(Cf).max()


def test_dense_tangent_counts_as_a_jacobian(belt):
    system, t, q, v = belt
    n0 = system.njev
    system.dense_tangent(t, q, v)
    assert system.njev == n0 + 1


def test_sparse_pattern_grows_to_entries_outside_it():
    # the CSR pattern of the sparse tangents comes from the first call (contact pairs lie in
    # the mesh's element blocks, the rotor rows are dense, so it does not change in a run);
    # an entry outside it grows the pattern and the tangent is assembled again on the new one
    from solver.multibody import _Pattern

    system, t, q, v = _belt(shared=True)
    lifted = q.copy()
    lifted[system.mesh_slice] *= 1.05  # 2.5 mm off both pulleys: no contact
    assert not np.any(system.contact_state(t, lifted, v).pressure > 0)
    system.tangent(t, lifted, v)
    full = system._pattern.keys.size
    Kd, Cd = system.dense_tangent(t, q, v)
    system._pattern, system._positions = _Pattern(system.n, system._pattern.keys[::3]), {}
    Ks, Cs = (A.toarray() for A in system.tangent(t, q, v))
    assert system._pattern.keys.size == full
    np.testing.assert_allclose(Ks, Kd, rtol=0, atol=1e-13 * np.abs(Kd).max())
    np.testing.assert_allclose(Cs, Cd, rtol=0, atol=1e-13 * np.abs(Cd).max())
    p = _Pattern(5).union(np.array([3, 0, 3]), np.array([1, 4, 1]))
    assert p.keys.tolist() == [4, 16] and p.find(np.array([3]), np.array([2])) is None
    assert p.indptr.tolist() == [0, 1, 1, 1, 2, 2] and p.indices.tolist() == [4, 1]


def test_two_wheels_on_one_body_add_up():
    """Two wheels of one contact carried by the same planar body (a stepped pulley's grooves)
    load that body with both wheels' torques and forces: the residual equals that of two
    contacts with one wheel each, and the tangent is the residual's derivative (a fancy-index
    ``+=`` keeps only one of two equal indices)."""
    from solver.contact import Wheel
    from tests.solver.test_contact import _capstan_mesh

    radius = 0.1
    mesh = _capstan_mesh(radius, 0.05, 8, 2)
    e = mesh.e0.copy()
    e.reshape(-1, 2, 2)[:, 0] *= 1.0 - 3e-3  # into both grooves (the inner one less)
    parts = pulley("p", 0.02, radius)  # free: its rotation is a coordinate
    grooves = (Wheel("p", radius), Wheel("p", radius - 1e-4))

    def system(contacts):
        model = AncfModel(mesh, "cable-eb", Material(E=1e9, rho=1000.0))
        return MultibodySystem(model, parts.bodies, contacts=contacts)

    law = ContactLaw(9.0e7, 2.0e3, 0.3, 1.0e6)
    one = system([BeltContact(mesh, grooves, law, n_points=4)])
    two = system([BeltContact(mesh, (w,), law, n_points=4, name=f"groove{k}")
                  for k, w in enumerate(grooves)])
    B = mesh.constraints.B.toarray()
    q, v = one.initial_state(q_mesh=np.linalg.lstsq(B, e, rcond=None)[0],
                             v_mesh=np.full(B.shape[1], 1e-3))
    v[one.body_index["p"][2]] = 2.0  # the pulley turns: friction on both grooves
    Q1, Q2 = one.forces(0.0, q, v), two.forces(0.0, q, v)
    rotor = one.body_index["p"][2]
    assert abs(Q2[rotor]) > 1e-3  # both grooves grip
    np.testing.assert_allclose(Q1, Q2, rtol=0, atol=1e-12 * np.abs(Q2).max())
    K, _ = one.dense_tangent(0.0, q, v)
    h = 1e-7
    for i in (rotor, int(one.body_index["p"][0])):
        dq = np.zeros_like(q)
        dq[i] = h
        fd = -(one.forces(0.0, q + dq, v) - one.forces(0.0, q - dq, v)) / (2 * h)
        np.testing.assert_allclose(K[:, i], fd, rtol=0, atol=1e-5 * np.abs(K).max())
