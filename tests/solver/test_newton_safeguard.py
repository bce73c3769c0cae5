"""The line-search safeguard of the HHT / generalized-α Newton loop (issue 7, stiff friction).

A block on a belt that moves at ``U`` is dragged by regularised Coulomb friction
``Q = μ N tanh(c_t (U − v) / (μ N))``: it accelerates at ``μ g`` and sticks at ``t = U / (μ g)``,
so ``v(t) = min(μ g t, U)`` exactly (the tanh is saturated to round-off while sliding, and once
stuck no other force acts, so there is no creep). With ``c_t = 1e8`` the tanh of the step that
crosses the stick is far steeper than the step even after 12 halvings, and plain Newton cycles
between two states of equal residual — the failure of docs/stability.md's μ = 3 rows, reproduced
here in one coordinate (the same time, 3.3984375 ms, and relative residual 1.6).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from solver.integrators import HHT, GeneralizedAlpha
from solver.simulate import simulate
from solver.system import MechanicalSystem
from tests.references.toy_systems import CartesianPendulum, DuffingSystem

G = 9.81


class Belt(MechanicalSystem):
    """Block of mass ``m`` [kg] on a belt at speed ``U`` [m/s], friction ``μ``, slope ``c_t``
    [N·s/m] of the regularised law at zero slip."""

    def __init__(self, m=1.0, mu=3.0, U=0.1, slope=1e8) -> None:
        super().__init__(sp.csr_matrix([[m]]))
        self.F, self.U, self.slope, self.mu = mu * m * G, U, slope, mu

    def _forces(self, t, q, v):
        return self.F * np.tanh(self.slope * (self.U - v) / self.F)

    def _tangent(self, t, q, v):
        th = np.tanh(self.slope * (self.U - v[0]) / self.F)
        return sp.csr_matrix((1, 1)), sp.csr_matrix([[self.slope * (1.0 - th * th)]])

    def velocity(self, t):
        """Exact ``v(t) = min(μ g t, U)``."""
        return np.minimum(self.mu * G * np.asarray(t), self.U)


TIMES = np.linspace(0.0, 0.02, 11)


def _run(system, method, h, **options):
    return simulate(
        system, (0.0, TIMES[-1]), [0.0], [0.0], method=method, output_times=TIMES, h=h, **options
    )


@pytest.mark.parametrize("method", ["hht", "genalpha"])
@pytest.mark.parametrize("h", [5e-3, 1e-3])
@pytest.mark.parametrize("newton", ["full", "modified"])
def test_stiff_friction_cycles_without_the_safeguard_and_sticks_with_it(method, h, newton):
    off = _run(Belt(), method, h, newton=newton, line_search=False)
    assert not off.success
    assert "Newton did not converge" in off.message
    t_stop = float(off.message.split("t = ")[1].split(":")[0])
    assert t_stop == pytest.approx(0.1 / (3.0 * G), rel=2e-3)  # at the stick, 3.40 ms
    on = _run(Belt(), method, h, newton=newton)
    assert on.success, on.message
    # measured 3e-11 … 1.5e-7 m/s (Newton tolerance 1e-8 of the friction force)
    np.testing.assert_allclose(on.v[:, 0], Belt().velocity(on.t), rtol=0, atol=1e-6)


@pytest.mark.parametrize("newton", ["full", "modified"])
def test_safeguard_counts_its_residuals(newton):
    integ = HHT(Belt(), 0.0, [0.0], [0.0], 0.02, 5e-3, newton=newton)
    integ.advance_to(0.02)
    assert integ.n_backtrack > 0
    # every residual is one force evaluation: the initial acceleration, the start of each
    # attempted step (a modified-Newton step retried with full Newton starts twice), one per
    # Newton solve (a refactorised retry included), one per shortened trial
    attempts = integ.steps + integ.n_rejected + integ.n_retried
    assert integ.nfev == 1 + attempts + integ.n_newton + integ.n_backtrack


@pytest.mark.parametrize("cls", [HHT, GeneralizedAlpha])
@pytest.mark.parametrize(
    ("system", "q0", "v0"),
    [(DuffingSystem(k3=50.0), [1.0], [0.0]), (CartesianPendulum(), [1.0, 0.0], [0.0, 0.0])],
)
def test_safeguard_leaves_contracting_newton_untouched(cls, system, q0, v0):
    # smooth problems: every full step lowers the residual, so the safeguard never shortens one
    # and the trajectories are bitwise those of plain Newton
    runs = []
    for line_search in (True, False):
        integ = cls(system, 0.0, q0, v0, 2.0, 1e-2, line_search=line_search, newton_tol=1e-12)
        q, v = integ.advance_to(2.0)
        runs.append((q, v, integ.nfev, integ.n_newton))
        if line_search:
            assert integ.n_backtrack == 0
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    assert runs[0][2:] == runs[1][2:]


@pytest.fixture(scope="module")
def sticking_rig():
    from tests.hard.contact import ContactRig, build

    rig = ContactRig(mu=3.0, slope=1.0e8, speed=0.1)

    def run(method, h, **options):
        system, q0, v0, probes = build(rig)
        res = simulate(
            system,
            (0.0, 0.02),
            q0,
            v0,
            method=method,
            output_times=TIMES,
            probes=probes,
            h=h,
            **options,
        )
        return res

    return rig, run, run("hht", 1e-4).probes["vx"][:, 0]


@pytest.mark.parametrize(("method", "h"), [("hht", 5e-3), ("genalpha", 5e-3)])
def test_cable_on_pulley_sticks_at_large_steps(sticking_rig, method, h):
    # docs/stability.md "stiff contact, friction | μ 3, c_t 1e8": diagnosed before the safeguard
    rig, run, vx_ref = sticking_rig
    # the h = 1e-4 reference itself is within 7.6e-6 U of v(t) = min(μ g t, U)
    assert np.abs(vx_ref - rig.velocity(TIMES)).max() < 2e-5 * rig.speed
    off = run(method, h, line_search=False)
    assert not off.success and "Newton did not converge" in off.message
    on = run(method, h)
    assert on.success, on.message
    # measured 1.5e-5 U (hht) and 1.3e-5 U (genalpha) from the h = 1e-4 run
    np.testing.assert_allclose(on.probes["vx"][:, 0], vx_ref, rtol=0, atol=5e-5 * rig.speed)


# -- modified Newton: keep the matrix while its contraction rate predicts convergence -----------


@pytest.mark.parametrize("cls", [HHT, GeneralizedAlpha])
@pytest.mark.parametrize(
    ("system", "q0", "v0"),
    [(DuffingSystem(k3=50.0), [1.0], [0.0]), (CartesianPendulum(), [1.0, 0.0], [0.0, 0.0])],
)
def test_modified_newton_agrees_with_full_on_fewer_matrices_without_retries(cls, system, q0, v0):
    runs = {}
    for newton in ("full", "modified"):
        integ = cls(system, 0.0, q0, v0, 2.0, 1e-2, newton=newton, newton_tol=1e-10)
        q, v = integ.advance_to(2.0)
        runs[newton] = (q, v, integ)
    (qf, vf, full), (qm, vm, mod) = runs["full"], runs["modified"]
    # both converge to 1e-10 of the force scale each step: measured |Δq| ≤ 4e-11 after 200 steps
    np.testing.assert_allclose(qm, qf, rtol=0, atol=1e-9)
    np.testing.assert_allclose(vm, vf, rtol=0, atol=1e-8)
    assert mod.steps == full.steps and mod.n_rejected == 0
    # measured 55 (Duffing) and 110 (pendulum) factorisations against ≈ 2 per step of full Newton
    assert mod.nlu < 0.35 * full.nlu
    # the rate prediction refactorises before a kept matrix fails: no step is retried (the old
    # "refresh when the residual does not halve" rule retried 4-5 pendulum steps)
    assert mod.n_retried == 0


def test_modified_newton_keeps_an_exact_matrix_for_the_whole_run():
    from tests.references.toy_systems import chain_system

    system, q0 = chain_system(6, stiffness=40.0, damping=0.3), np.zeros(6)
    v0 = np.linspace(0.1, 0.6, 6)
    out = []
    for newton in ("full", "modified"):
        integ = HHT(system, 0.0, q0, v0, 1.0, 1e-2, newton=newton, newton_tol=1e-12)
        out.append((*integ.advance_to(1.0), integ.nlu))
    # linear: one exact solve converges, θ ≈ round-off, so one factorisation serves every step
    assert out[1][2] == 1 and out[0][2] >= 100
    np.testing.assert_allclose(out[1][0], out[0][0], rtol=0, atol=1e-12 * np.abs(out[0][0]).max())
