"""Joint forces from the multipliers: a rigid pendulum's pin against its analytic tension."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from solver.bodies import PlanarBody
from solver.errors import SolverError
from solver.joints import PinJoint
from solver.markers import BodyPoint, GroundPoint
from solver.multibody import MultibodySystem
from solver.simulate import simulate

M, J, ELL, G = 2.0, 0.05, 0.4, 9.81  # kg, kg·m² about the centre of mass, pivot distance, m/s²


def test_pin_force_of_a_swinging_pendulum():
    body = PlanarBody("bob", M, J, position=(ELL, 0.0), gravity=(0.0, -G))  # released level
    pin = PinJoint(GroundPoint((0.0, 0.0)), BodyPoint("bob", (-ELL, 0.0)), name="pivot")
    system = MultibodySystem(None, [body], joints=[pin])
    times = np.linspace(0.0, 0.5, 6)
    seen = []

    def probe(t, q, v):
        seen.append(system.joint_multipliers("pivot"))
        return seen[-1]

    q0, v0 = system.initial_state()
    res = simulate(system, (0.0, 0.5), q0, v0, method="hht", output_times=times, h=1e-3,
                   probes={"pin": probe}, newton_tol=1e-12)
    assert res.success, res.message
    I0 = J + M * ELL**2

    def rhs(t, y):  # φ from the horizontal, down positive
        return [y[1], M * G * ELL * np.cos(y[0]) / I0]

    ref = solve_ivp(rhs, (0.0, 0.5), [0.0, 0.0], t_eval=times, rtol=1e-12, atol=1e-12)
    phi, w = ref.y
    alpha = M * G * ELL * np.cos(phi) / I0
    # centre of mass at ℓ(cos φ, −sin φ): its acceleration, and the pin force F = m a − m g on it
    acc = ELL * np.stack([-alpha * np.sin(phi) - w**2 * np.cos(phi),
                          -alpha * np.cos(phi) + w**2 * np.sin(phi)], axis=1)
    force_on_bob = M * acc - M * np.array([0.0, -G])
    # Φ = r_ground − r_bob: the pin pushes the bob (second marker) with +λ
    np.testing.assert_allclose(res.probes["pin"], force_on_bob, atol=2e-3 * M * G)
    assert np.abs(force_on_bob).max() > M * G  # the swing adds the centripetal part


def test_without_multipliers_the_joint_force_is_refused():
    body = PlanarBody("bob", M, J, position=(ELL, 0.0))
    pin = PinJoint(GroundPoint((0.0, 0.0)), BodyPoint("bob", (-ELL, 0.0)), name="pivot")
    system = MultibodySystem(None, [body], joints=[pin])
    with pytest.raises(SolverError, match="joint 'pivot': no multipliers"):
        system.joint_multipliers("pivot")
    system.multipliers = np.zeros(2)
    with pytest.raises(SolverError, match="no joint named 'hinge'"):
        system.joint_multipliers("hinge")
