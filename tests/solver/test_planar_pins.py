"""Planar pins evaluated together (:class:`solver.joints.PlanarPins`, issue 13).

A chain of four links hangs from a ground pin (the ground as the second marker of one pin and
the first of another), with a prismatic joint between the pins so the grouped rows interleave
with a joint evaluated on its own, and a driver on one link's angle (the Jacobian folds onto the
system coordinates). At a perturbed state:

* ``Φ`` equals the pin equations written here from ``r = x + R(θ) s`` (and the prismatic
  joint's own rows, in their place);
* ``Φ_q`` equals central differences of ``Φ``;
* ``∂(Φ_qᵀλ)/∂q`` equals central differences of ``Φ_qᵀλ``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from solver.bodies import PlanarBody
from solver.drivers import Driver
from solver.errors import SolverError
from solver.joints import PinJoint, PlanarPins, PrismaticJoint
from solver.markers import BodyPoint, GroundPoint
from solver.multibody import MultibodySystem

L = 0.3  # link length [m]
N_LINKS = 4


def _chain(driven: bool = True) -> MultibodySystem:
    links = [PlanarBody(f"l{k}", 1.0 + 0.1 * k, 0.01, position=((k + 0.5) * L, 0.0))
             for k in range(N_LINKS)]
    slider = PlanarBody("slider", 0.5, 0.002, position=(0.0, -0.5))
    half = (0.5 * L, 0.0)
    joints = [PinJoint(GroundPoint((0.0, 0.0)), BodyPoint("l0", (-half[0], 0.0)), "ground pin")]
    joints.append(PrismaticJoint(GroundPoint((0.0, 0.0)), BodyPoint("slider"), (1.0, 0.2),
                                 name="slide"))
    joints += [PinJoint(BodyPoint(f"l{k}", half), BodyPoint(f"l{k + 1}", (-half[0], 0.0)),
                        f"pin {k}") for k in range(N_LINKS - 1)]
    # the chain's free end to a ground point: the ground as the second marker
    joints.append(PinJoint(BodyPoint(f"l{N_LINKS - 1}", half), GroundPoint((N_LINKS * L, 0.0)),
                           "end pin"))
    drivers = [Driver("l2", "theta", velocity=0.7)] if driven else []
    return MultibodySystem(bodies=links + [slider], joints=joints, drivers=drivers)


def _state(sys_: MultibodySystem) -> np.ndarray:
    rng = np.random.default_rng(4)
    q0, _ = sys_.initial_state()
    return q0 + 0.05 * rng.standard_normal(q0.size)


def _reference_phi(sys_: MultibodySystem, t: float, q: np.ndarray) -> np.ndarray:
    """Φ of every joint from ``r = x + R(θ) s`` written out (the prismatic joint's own rows)."""
    x = sys_.expand(t, q)[0]

    def point(m):
        if isinstance(m, GroundPoint):
            return np.asarray(m.point, dtype=float)
        px, py, th = x[sys_.body_index[m.body]]
        sx, sy = m.s
        return np.array([px + math.cos(th) * sx - math.sin(th) * sy,
                         py + math.sin(th) * sx + math.cos(th) * sy])

    rows = []
    for j, view in zip(sys_.joints, sys_._contexts, strict=True):
        if isinstance(j, PinJoint):
            rows.append(point(j.first) - point(j.second))
        else:
            rows.append(j.constraints(view, t, x))
    return np.concatenate(rows)


def test_pins_are_grouped():
    sys_ = _chain()
    assert len(sys_._joint_groups) == 1 and isinstance(sys_._joint_groups[0], PlanarPins)
    assert [j.name for j, *_ in sys_._single_joints] == ["slide"]


def test_constraints_match_the_pin_equations():
    sys_ = _chain()
    t, q = 0.3, _state(sys_)
    np.testing.assert_allclose(sys_.constraints(t, q), _reference_phi(sys_, t, q),
                               rtol=0, atol=1e-15)


@pytest.mark.parametrize("driven", [True, False])
def test_jacobian_by_central_differences(driven):
    sys_ = _chain(driven)
    t, q, h = 0.3, _state(sys_), 1e-6
    J = sys_.constraint_jacobian(t, q).toarray()
    fd = np.stack([(sys_.constraints(t, q + h * e) - sys_.constraints(t, q - h * e)) / (2 * h)
                   for e in np.eye(q.size)], axis=1)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-8)
    assert np.abs(J).max() > 0.1


@pytest.mark.parametrize("driven", [True, False])
def test_force_jacobian_by_central_differences(driven):
    sys_ = _chain(driven)
    t, q, h = 0.3, _state(sys_), 1e-6
    lam = np.random.default_rng(7).standard_normal(sys_.n_constraints) * 100.0
    H = sys_.constraint_force_jacobian(t, q, lam).toarray()

    def g(y):
        return sys_.constraint_jacobian(t, y).T @ lam

    fd = np.stack([(g(q + h * e) - g(q - h * e)) / (2 * h) for e in np.eye(q.size)], axis=1)
    np.testing.assert_allclose(H, fd, rtol=0, atol=1e-6)
    assert np.abs(H).max() > 1.0


def test_one_pin_alone_equals_its_rows_in_the_system():
    """A pin evaluated on its own (as a fixed joint's pin is) gives the system's rows."""
    sys_ = _chain(driven=False)
    t, q = 0.0, _state(sys_)
    lam = np.arange(sys_.n_constraints, dtype=float)
    J = sys_.constraint_jacobian(t, q).toarray()
    for j, view, a, b in zip(sys_.joints, sys_._contexts, sys_._rows[:-1], sys_._rows[1:],
                             strict=True):
        if isinstance(j, PinJoint):
            np.testing.assert_array_equal(j.constraints(view, t, q), sys_.constraints(t, q)[a:b])
            np.testing.assert_array_equal(j.jacobian(view, t, q), J[a:b])
            rows, cols, vals = j.force_jacobian(view, t, q, lam[a:b])
            assert rows == cols and len(vals) == sum(isinstance(m, BodyPoint)
                                                     for m in (j.first, j.second))


def test_unknown_body_is_named():
    with pytest.raises(SolverError, match="joint 'p': unknown body 'nope'"):
        MultibodySystem(bodies=[PlanarBody("a", 1.0, 0.1)],
                        joints=[PinJoint(BodyPoint("a"), BodyPoint("nope"), "p")])
