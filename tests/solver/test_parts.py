"""Several flexible parts in one system: each item acts on its own part.

References: the same chain as one mesh with its pin eliminated (a linear ANCF joint) against two
parts joined by a pin with a multiplier; and uncoupled sub-systems, which must move exactly as
they do alone.
"""

from __future__ import annotations

import numpy as np
import pytest

from solver.bodies import PlanarBody
from solver.constraints import Joint
from solver.contact import ContactLaw, GroundContact
from solver.elements import Cable2D, Section
from solver.errors import SolverError
from solver.force_elements import SpringDamper
from solver.forces import Material
from solver.joints import PinJoint
from solver.markers import BodyPoint, MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

LEN, N_EL = 0.4, 2  # length of one part [m], its elements
EL = Cable2D(section=Section.rectangle(0.02, 0.01))
MAT = Material(E=1e7, rho=1000.0)
G = (0.0, -9.81)


def _line(x0: float, n_el: int, pinned: bool) -> tuple[np.ndarray, np.ndarray]:
    """Nodes ``(n_el + 1, 2, 2)`` of a horizontal line from ``(x0, 0)`` and its connectivity."""
    x = x0 + np.linspace(0.0, LEN, n_el + 1)
    nodes = np.stack([np.c_[x, 0 * x], np.tile([1.0, 0.0], (x.size, 1))], axis=1)
    return nodes, np.c_[np.arange(n_el), np.arange(1, n_el + 1)]


def _part(x0: float, pinned: bool) -> AncfModel:
    nodes, conn = _line(x0, N_EL, pinned)
    joints = (Joint("prescribed", (0,), kinds=("r",), name="ground pin"),) if pinned else ()
    mesh = Mesh(EL, nodes, conn, np.full(N_EL, LEN / N_EL), joints)
    return AncfModel(mesh, "cable-eb", MAT, gravity=G)


def _run(system, t_end=0.25, h=1e-3):
    q0, v0 = system.initial_state()
    times = np.linspace(0.0, t_end, 6)
    res = simulate(system, (0.0, t_end), q0, v0, method="hht", output_times=times, h=h,
                   newton_tol=1e-10)
    assert res.success, res.message
    return res


def test_two_parts_pinned_by_a_multiplier_equal_one_mesh_with_the_pin_eliminated():
    # one mesh: nodes of both halves, the middle node doubled and the copies pinned (eliminated)
    a, ca = _line(0.0, N_EL, True)
    b, cb = _line(LEN, N_EL, False)
    nodes = np.concatenate([a, b])
    joints = (Joint("prescribed", (0,), kinds=("r",), name="ground pin"),
              Joint("pin", (N_EL, N_EL + 1), name="middle pin"))
    mesh = Mesh(EL, nodes, np.r_[ca, cb + N_EL + 1], np.full(2 * N_EL, LEN / N_EL), joints)
    one = MultibodySystem(AncfModel(mesh, "cable-eb", MAT, gravity=G))
    first, second = _part(0.0, True), _part(LEN, False)
    pin = PinJoint(MeshPoint(N_EL - 1, (LEN / N_EL,), part=0), MeshPoint(0, (0.0,), part=1))
    two = MultibodySystem([first, second], joints=[pin])
    assert two.n == first.n + second.n and two.n_constraints == 2
    assert one.n == two.n - 2  # the eliminated pin removes the two equations the multiplier holds
    r1, r2 = _run(one), _run(two)
    tip1 = [one.model.coordinates(0.0, q)[0][-4:-2] for q in r1.q]
    tip2 = [second.coordinates(0.0, q[two.mesh_slices[1]])[0][-4:-2] for q in r2.q]
    drop = abs(tip1[-1][1])
    assert drop > 0.1  # the chain swings down
    np.testing.assert_allclose(tip2, tip1, atol=1e-6 * drop)


def test_items_act_on_their_own_part():
    """A pendulum part with a body on a spring at its tip, and a cable part lying on the
    ground: together they move exactly as the two sub-systems alone."""
    law = ContactLaw(1e6, 50.0, 0.3, 1e3)

    def pendulum_items(model_part):
        body = PlanarBody("weight", 0.05, 1e-5, position=(LEN, -0.05), gravity=G)
        spring = SpringDamper(MeshPoint(N_EL - 1, (LEN / N_EL,), part=model_part),
                              BodyPoint("weight"), stiffness=200.0, damping=0.5,
                              name="spring")
        return [body], [spring]

    def ground_part():
        m = _part(0.0, False)
        # the cable's lower surface (5 mm below its centre line) starts 0.1 mm into the floor:
        # about the static penetration of its weight, 1.96 N/m over 0.02 m at k = 1e6 N/m³
        return m, GroundContact(m.mesh, law, normal=(0.0, 1.0), point=(0.0, -0.0049),
                                offset=0.005, name="floor")

    pend = _part(0.0, True)
    floor_model, floor = ground_part()
    bodies, forces = pendulum_items(0)
    both = MultibodySystem([pend, floor_model], bodies, contacts=[floor], forces=forces)
    alone_p = MultibodySystem(_part(0.0, True), *pendulum_items(0)[:1],
                              forces=pendulum_items(0)[1])
    m2, c2 = ground_part()
    alone_f = MultibodySystem(m2, contacts=[c2])
    rb, rp, rf = _run(both), _run(alone_p), _run(alone_f)
    n_p = pend.n
    bp = both.body_index["weight"]
    np.testing.assert_allclose(rb.q[:, :n_p], rp.q[:, :n_p], atol=1e-9)
    np.testing.assert_allclose(rb.q[:, bp], rp.q[:, alone_p.body_index["weight"]], atol=1e-9)
    np.testing.assert_allclose(rb.q[:, both.mesh_slices[1]], rf.q[:, : m2.n], atol=1e-9)
    pressure = both.contact_state(0.25, rb.q[-1], rb.v[-1], name="floor").pressure
    assert (pressure > 0).all()  # the floor holds the second part (free fall: 0.31 m)...
    assert np.abs(rb.q[:, both.mesh_slices[1]][:, 1::4]).max() < 1e-3
    tip = pend.coordinates(0.0, rb.q[-1, both.mesh_slices[0]])[0][-3]
    assert tip < -0.1  # ... and not the pendulum, which swings down


def test_an_item_on_a_mesh_outside_the_system_is_refused():
    stray = _part(0.0, False)
    with pytest.raises(SolverError, match="'floor': its mesh is none of the system's parts"):
        MultibodySystem([_part(0.0, True)], contacts=[GroundContact(stray.mesh, name="floor")])
    pin = PinJoint(MeshPoint(0, (0.0,), part=3), MeshPoint(0, (0.0,), part=0))
    with pytest.raises(SolverError, match="no flexible part 3"):
        MultibodySystem([_part(0.0, True)], joints=[pin])
