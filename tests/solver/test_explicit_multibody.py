"""The explicit methods on constrained multibody systems (index-1 form with projection,
solver/integrators/first_order.py): a rigid pendulum on a revolute joint against its
minimal-coordinate ODE integrated by scipy here, with the constraints held at round-off over
many periods (the driven crank and the closed loop: test_explicit_loops.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from solver.bodies import PlanarBody
from solver.joints import PinJoint
from solver.markers import BodyPoint, GroundPoint
from solver.multibody import MultibodySystem
from solver.simulate import simulate

G = 9.81


def _reference(rhs, t_end, y0, ts):
    ref = solve_ivp(rhs, (0.0, t_end), y0, t_eval=ts, rtol=1e-12, atol=1e-13, method="DOP853")
    assert ref.success
    return ref.y[0]


def _angle(system, name, res):
    return np.array([system.body_coordinates(name, t, q, v)[0][2]
                     for t, q, v in zip(res.t, res.q, res.v, strict=True)])


def _drift(system, res) -> tuple[float, float]:
    """Largest ``|Φ|`` and ``|Φ_q v − ν|`` over the outputs."""
    phi = max(np.abs(system.constraints(t, q)).max() for t, q in zip(res.t, res.q, strict=True))
    dphi = max(np.abs(system.constraint_jacobian(t, q) @ v
                      - system.constraint_velocity_rhs(t, q)).max()
               for t, q, v in zip(res.t, res.q, res.v, strict=True))
    return phi, dphi


def _pendulum():
    m, L = 2.0, 1.0
    body = PlanarBody("link", m, m * L**2 / 12, position=(L / 2, 0.0), gravity=(0.0, -G))
    pin = PinJoint(BodyPoint("link", (-L / 2, 0.0)), GroundPoint((0.0, 0.0)))
    system = MultibodySystem(None, [body], joints=[pin])
    # about the pin: J_O θ'' = −m g (L/2) cos θ, released horizontal (period ≈ 1.94 s)
    JO = m * L**2 / 3
    return system, lambda t, y: [y[1], -m * G * 0.5 * L * math.cos(y[0]) / JO]


@pytest.mark.parametrize(("method", "t_end", "options"), [
    ("abm", 4.0, {"order": 7}),  # two periods
    ("RK45", 1.0, {}),
    ("DOP853", 1.0, {}),
])
def test_rigid_pendulum_matches_its_minimal_coordinate_ode(method, t_end, options):
    system, rhs = _pendulum()
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, t_end, 9)
    res = simulate(system, (0.0, t_end), q0, v0, method=method, output_times=ts, rtol=1e-8,
                   atol=1e-10, **options)
    assert res.success, res.message
    theta = _angle(system, "link", res)
    assert np.abs(theta - _reference(rhs, t_end, [0.0, 0.0], ts)).max() < 1e-6
    phi, dphi = _drift(system, res)
    assert phi < 1e-10 and dphi < 1e-10


def test_constraint_drift_stays_at_round_off_over_many_periods():
    """At a loose tolerance the index-1 solution alone would drift by ~rtol per step; the
    projection holds Φ and Φ̇ at round-off over five periods."""
    system, rhs = _pendulum()
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, 10.0, 21)
    res = simulate(system, (0.0, 10.0), q0, v0, method="abm", output_times=ts, rtol=1e-4,
                   atol=1e-6, order=5)
    assert res.success, res.message
    phi, dphi = _drift(system, res)
    assert phi < 1e-12 and dphi < 1e-12
    # five periods at 1e-4: still on the reference's orbit within a few per cent of a radian
    assert np.abs(_angle(system, "link", res) - _reference(rhs, 10.0, [0.0, 0.0], ts)).max() \
        < 0.05
