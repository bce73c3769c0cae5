"""Closed-loop ANCF chain (tests/hard/chain.py) through the configuration that is singular for
the rigid four-bar in minimal coordinates (thesis §4.7): the ANCF ring has a constant mass matrix
and a constant, full-rank joint matrix B (the pins are linear and eliminated), its Newton matrix
stays well conditioned at the aligned configuration, and it follows the parallelogram branch
smoothly; Newton continuation of the minimal-coordinate model meets a singular Jacobian there
and silently leaves on the wrong branch."""

from __future__ import annotations

import numpy as np
import pytest

from tests.hard.chain import FourBar, build, rigid_jacobian, rigid_position_analysis

FB = FourBar()


@pytest.fixture(scope="module")
def run():
    from solver.simulate import simulate

    model, probes = build(FB)
    ts = np.linspace(0.0, FB.duration, 11)  # t = 0.25 s is θ = π: all links on the x axis
    res = simulate(
        model,
        (0.0, FB.duration),
        model.mesh.q0,
        None,
        method="hht",
        h=1e-3,
        output_times=ts,
        probes=probes,
    )
    assert res.success, res.message
    return model, res


def test_joint_elimination_is_constant_and_full_rank(run):
    model, _ = run
    B = model.B.toarray()
    # 12 nodes × 4 coordinates; 4 pins (ring closure included) and 3 prescribed positions remove
    # 2 each: 48 − 14 = 34 generalized coordinates, B of full column rank
    assert B.shape == (48, 34) and np.linalg.matrix_rank(B) == 34
    Mbar = (model.B.T @ model.M_full @ model.B).toarray()
    np.testing.assert_allclose(model.M.toarray(), Mbar, rtol=0, atol=1e-15 * np.abs(Mbar).max())
    assert np.linalg.cond(Mbar) == pytest.approx(1.27e4, rel=0.01)  # one value for all times


def test_ancf_ring_passes_the_aligned_configuration_smoothly(run):
    model, res = run
    assert np.all(np.isfinite(res.q))
    # pins hold exactly (eliminated): no constraint drift at all
    assert res.probes["pin_gap"].max() == 0.0
    # parallelogram branch: the rocker pin C = B + (d, 0) up to the elastic deformation
    # (measured 7e-5 m at the aligned configuration t = 0.25 s, ≤ 1.3e-6 m elsewhere)
    err = np.linalg.norm(res.probes["C"] - (FB.crank_pin(res.t) + [FB.d, 0.0]), axis=1)
    assert err.max() < 2e-4
    assert np.delete(err, 5).max() < 5e-6
    assert res.probes["C"][-1, 1] == pytest.approx(-FB.a, abs=1e-6)  # went through to below


def test_ancf_newton_matrix_has_no_singularity(run):
    # HHT iteration matrix M̄ + β h² K (α = −0.3): its condition number at θ = π stays within a
    # small factor of the start (measured 4.59e4 → 8.20e4), where the rigid Jacobian's → ∞
    model, res = run
    beta, h, M = (1.3) ** 2 / 4.0, 1e-3, model.M.toarray()
    conds = []
    for t, q, v in zip(res.t, res.q, res.v, strict=True):
        K, _ = model.tangent(t, q, v)
        conds.append(np.linalg.cond(M + beta * h * h * K.toarray()))
    assert max(conds) < 3.0 * conds[0]


def test_rigid_minimal_coordinates_are_singular_there():
    # On the parallelogram branch (θ₃ = 0, θ₄ = θ₂) det J = −d a sin θ₂: cond(J) ≈ 2.5/|θ₂ − π|
    for eps in (1e-2, 1e-4, 1e-6):
        assert np.linalg.cond(rigid_jacobian(FB, 0.0, np.pi - eps)) == pytest.approx(
            2.5 / eps, rel=1e-3
        )
    assert np.linalg.cond(rigid_jacobian(FB, 0.0, np.pi)) > 1e15


@pytest.mark.parametrize("n", [100, 101, 1000])
def test_rigid_continuation_leaves_the_branch_without_noticing(n):
    # Newton continuation from the parallelogram start, crank θ₂ = π/2 → 3π/2: the status is "ok"
    # (no singular matrix is ever hit exactly), but past θ₂ = π the coupler angle θ₃ is no longer
    # 0: the solution jumped to another branch (anti-parallelogram / wound) — a minimal-coordinate
    # model needs special handling (branch tracking) here, the ANCF ring does not.
    th2 = np.linspace(0.5 * np.pi, 1.5 * np.pi, n)
    theta3, theta4, status = rigid_position_analysis(FB, th2)
    assert status == "ok"
    before = th2 < np.pi - 0.05
    assert np.abs(theta3[before]).max() < 1e-9  # on the parallelogram branch before
    C = FB.a * np.stack([np.cos(th2), np.sin(th2)], 1) + FB.d * np.stack(
        [np.cos(theta3), np.sin(theta3)], 1
    )
    parallelogram = FB.a * np.stack([np.cos(th2), np.sin(th2)], 1) + [FB.d, 0.0]
    assert np.linalg.norm(C[-1] - parallelogram[-1]) > 0.1  # the rigid answer ends elsewhere


def test_prescribed_motion_reaches_pinned_copy():
    # the pin's copy was eliminated with the constant reference value, so a motion prescribed on
    # one copy used to open the pin; b(t) now carries it to every joined coordinate
    from solver.constraints import Joint
    from solver.elements import Cable2D, Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel, PrescribedMotion

    m = Mesh.straight(Cable2D(Section.rectangle(0.01, 0.01)), 2.0, 2, joint="pin")  # pin (1, 2)
    joints = m.joints + (Joint("prescribed", (1,), kinds=("r",)),)
    m = Mesh(m.element, m.nodes, m.connectivity, m.sizes, joints)
    moved = PrescribedMotion((4, 5), lambda t: np.array([1.0 + t, 0.0]))  # node 1 position
    model = AncfModel(m, "cable-eb", Material(E=1e9, rho=1000.0), prescribed=[moved])
    e, _ = model.coordinates(1.0, np.zeros(model.n))
    np.testing.assert_allclose(e[8:10], e[4:6])  # node 2 = node 1 (the pin)
