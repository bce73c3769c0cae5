"""StaticLoadStepping on slender beams: round-off-aware convergence (energy norm of the Newton
correction, round-off floor), the relaxed line search, the locking diagnosis, and the solver's
point moments / ramped gravity (LoadedModel), all against analytic beam solutions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from solver.constraints import Joint
from solver.elements import Beam2D, Cable2D, Cable3D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.forces.loads import PointMoment, moment_forces, moment_tangents
from solver.integrators.static import StaticLoadStepping
from solver.tolerances import LOCKING_TOL
from solver.mesh import Mesh
from solver.model import AncfModel, LoadedModel, PointLoad
from solver.simulate import simulate

L, E = 2.0, 2.07e11
MAT = Material(E=E, nu=0.0, rho=7850.0)


def elastica_tip(k: float) -> np.ndarray:
    """Inextensible elastica of a cantilever under a dead transverse tip force, ``k = PL²/EI``:
    θ'' = −k cos θ on s ∈ [0, 1], θ(0) = 0, θ'(1) = 0 (shooting on θ'(0)); returns the tip
    displacement (u_x, u_y)/L with the force along −y."""

    def shoot(c):
        sol = solve_ivp(lambda s, y: [y[1], -k * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])],
                        (0, 1), [0.0, c, 0.0, 0.0], rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]

    c = brentq(lambda c: shoot(c)[1], 0.0, 1.5 * k)
    th, _, x, y = shoot(c)
    return np.array([x - 1.0, -y])


def test_elastica_reference_matches_the_classical_table():
    # Bisshopp & Drucker (1945), PL²/EI = 1: tip 0.3017 L down, 0.0564 L in
    assert elastica_tip(1.0) == pytest.approx([-0.05643, -0.30172], abs=5e-5)


def cantilever(El, slenderness: float, n: int, k: float = 1.0, model: str = "cable-eb"):
    h = L / slenderness
    sec = Section.rectangle(0.1, h)
    mesh = Mesh.straight(El(section=sec), L, n).with_joints([Joint("prescribed", nodes=(0,))])
    P = k * E * sec.iz / L**2
    m = AncfModel(mesh, model, MAT, loads=[PointLoad(n - 1, (L / n, 0, 0), (0.0, -P),
                                                     scale=lambda t: t)])
    return mesh, m


def tip(mesh, model, q):
    e, _ = model.coordinates(1.0, q)
    per_node = len(mesh.element.node_kinds) * mesh.element.dim
    i = (mesh.n_nodes - 1) * per_node
    return e[i : i + 2] - mesh.e0[i : i + 2]


def solve(model, q0, steps=5, **opts):
    return simulate(model, (0.0, 1.0), q0, None, method=StaticLoadStepping,
                    output_times=[0.0, 1.0], h=1.0 / steps, **opts)


def test_thin_cable_converges_by_energy_where_the_residual_test_cannot():
    # L/h = 1e4, PL²/EI = 1 on a cable (EA/EI·L² = 1.2e9): the relative residual floor is above
    # 1e-10, so the residual test alone never ends the iteration; the energy norm does, and the
    # 32-element answer is the elastica (membrane-locking error 1.4e-4 at this slenderness).
    mesh, m = cantilever(Cable2D, 1e4, 32)
    old = solve(m, mesh.q0, energy_tol=None, roundoff=None, line_search="descent")
    assert not old.success and ("Newton" in old.message or "line search" in old.message)
    res = solve(m, mesh.q0)
    assert res.success, res.message
    err = np.abs(tip(mesh, m, res.q[-1]) / L - elastica_tip(1.0)).max() / 0.30172
    assert err < 3e-4


def test_round_off_floor_of_a_tiny_load_is_accepted():
    # PL²/EI = 1e-4 at L/h = 1e3 on the continuum beam: the load (3.5e-7 N) is ~30 round-off units
    # of the axial forces; the correction energy stagnates at ~1e-14 of the first one, which is
    # the floor, and the linear answer PL³/3EI is reached.
    mesh, m = cantilever(Beam2D, 1e3, 8, k=1e-4, model="continuum")
    integ = StaticLoadStepping(m, 0.0, mesh.q0, None, 1.0, h=0.2)
    integ.advance_to(1.0)
    assert integ.converged_by in ("energy", "roundoff")
    uy = tip(mesh, m, integ.q)[1]
    assert uy == pytest.approx(-1e-4 * L / 3, rel=5e-3)


def test_locking_of_continuum_beams_is_diagnosed_and_refinement_cures_it():
    # L/h = 1e3, PL²/EI = 1. With 8 elements the linearly interpolated r_y shortens as the
    # section rotates: a third of the strain energy is spurious transverse normal strain and
    # the tip is half the elastica's. The check names it; with 64 elements it stays silent and
    # the tip is within 2e-3 of the elastica.
    mesh, m = cantilever(Beam2D, 1e3, 8, model="continuum")
    res = solve(m, mesh.q0, locking_tol=LOCKING_TOL)
    assert not res.success and res.message.startswith("curvature-thickness locking")
    integ = StaticLoadStepping(m, 0.0, mesh.q0, None, 1.0, h=0.2)  # no check: run to the end
    integ.advance_to(1.0)
    share = m.transverse_strain_share(integ.q, 1.0)
    assert 0.2 < share["normal"] < 0.5 and share["shear"] < 1e-3
    err = np.abs(tip(mesh, m, integ.q) / L - elastica_tip(1.0)).max() / 0.30172
    assert err == pytest.approx(0.495, abs=0.01)  # locked: same order as the share
    assert share["slenderness"] == pytest.approx(125.0)
    mesh, m = cantilever(Beam2D, 1e3, 64, model="continuum")
    res = solve(m, mesh.q0, locking_tol=LOCKING_TOL)
    assert res.success, res.message
    err = np.abs(tip(mesh, m, res.q[-1]) / L - elastica_tip(1.0)).max() / 0.30172
    assert err < 2e-3
    assert m.transverse_strain_share(res.q[-1], 1.0)["normal"] < 1e-3
    cable_mesh, cable = cantilever(Cable2D, 10, 2)
    assert cable.transverse_strain_share(cable_mesh.q0 + 1e-3) is None  # no section gradients


@pytest.mark.parametrize(
    ("key", "value"),
    [("line_search", "armijo"), ("growth", 1.0), ("energy_tol", 0.0), ("locking_tol", 2.0),
     ("roundoff", -1.0)],
)
def test_bad_options_are_refused_by_name(key, value):
    mesh, m = cantilever(Cable2D, 10, 2)
    with pytest.raises(SolverError, match=f"StaticLoadStepping: `{key}`"):
        StaticLoadStepping(m, 0.0, mesh.q0, None, 1.0, **{key: value})


def test_end_moment_rolls_the_cantilever_into_a_circle():
    # Pure bending: an end moment M gives the constant curvature M/EI (no axial force), so the
    # tip of a cantilever with ML/EI = φ lies on the circle of radius L/φ: (R sin φ, R(1 − cos φ)).
    # The moment ramps with the load factor; the growth line search takes the large rotation.
    n, phi = 8, np.pi / 2
    sec = Section.rectangle(0.1, 0.02)
    mesh = Mesh.straight(Cable2D(section=sec), L, n).with_joints([Joint("prescribed", nodes=(0,))])
    M = phi * E * sec.iz / L
    m = LoadedModel(mesh, "cable-eb", MAT, moments=[PointMoment(n - 1, L / n, [M], lambda t: t)])
    res = solve(m, mesh.q0, steps=4)
    assert res.success, res.message
    R = L / phi
    np.testing.assert_allclose(tip(mesh, m, res.q[-1]) + [L, 0.0],
                               [R * np.sin(phi), R * (1 - np.cos(phi))], atol=2e-4 * L)


def test_moments_vectorised_forces_are_the_rotation_gradient_and_tangent_is_exact():
    # 3-D: Q = ∂/∂e of the work; check the stacked tangent against central differences of the
    # stacked forces for two moments on different elements, and that the gravity scale only
    # scales gravity.
    sec = Section.rectangle(0.02, 0.01)
    mesh = Mesh.straight(Cable3D(section=sec), 1.0, 3).with_joints([Joint("prescribed",
                                                                          nodes=(0,))])
    mos = [PointMoment(1, 0.1, [1.0, -2.0, 0.5], lambda t: 2 * t), PointMoment(2, 0.3, [0, 3, 1])]
    m = LoadedModel(mesh, "cable-eb", MAT, gravity=[0, 0, -9.81], moments=mos,
                    gravity_scale=lambda t: 0.25)
    e = mesh.e0 + 1e-2 * np.random.default_rng(3).standard_normal(mesh.n_coordinates)
    idx, K = moment_tangents(mos, 0.7, e)
    h = 1e-6
    for j in range(idx.shape[1]):
        d = np.zeros_like(e)
        d[idx[0, j]] = h
        fp = moment_forces(mos[:1], 0.7, e + d)[1][0].reshape(-1)
        fm = moment_forces(mos[:1], 0.7, e - d)[1][0].reshape(-1)
        np.testing.assert_allclose(K[0][:, j], -(fp - fm) / (2 * h), rtol=1e-6, atol=1e-6)
    # single-moment API (icada's) equals the stacked one
    i1, q1 = mos[1].forces(0.7, e)
    np.testing.assert_array_equal(i1, moment_forces(mos, 0.7, e)[0][1])
    np.testing.assert_allclose(q1, moment_forces(mos, 0.7, e)[1][1])
    plain = AncfModel(mesh, "cable-eb", MAT, gravity=[0, 0, -9.81])
    np.testing.assert_allclose(m.external_forces(0.3), 0.25 * plain.external_forces(0.3))
    # no moments, no scale: the same forces as AncfModel (its fast path), to rounding
    bare = LoadedModel(mesh, "cable-eb", MAT, gravity=[0, 0, -9.81])
    qq = mesh.q0 + 1e-3 * np.arange(bare.n)
    np.testing.assert_allclose(bare.forces(0.3, qq, 0 * qq), plain.forces(0.3, qq, 0 * qq),
                               rtol=1e-12, atol=1e-9)
    # only the gravity scale: gravity scaled, elastic forces unchanged
    scaled = LoadedModel(mesh, "cable-eb", MAT, gravity=[0, 0, -9.81], gravity_scale=lambda t: t)
    elastic = plain.forces(0.3, qq, 0 * qq) - plain.Bt @ plain.Q_gravity
    np.testing.assert_allclose(scaled.forces(0.3, qq, 0 * qq),
                               elastic + 0.3 * plain.Bt @ plain.Q_gravity, rtol=1e-12, atol=1e-9)
    q = mesh.q0 + 1e-3
    Kr = m.tangent(0.7, q, np.zeros(m.n))[0].toarray()
    fd = np.stack([-(m.forces(0.7, q + h * c, 0 * q) - m.forces(0.7, q - h * c, 0 * q)) / (2 * h)
                   for c in np.eye(m.n)], axis=1)
    assert np.abs(Kr - fd).max() < 1e-6 * np.abs(Kr).max()


def test_growth_limit_above_the_stiffness_ratio_takes_every_load_step_whole():
    # 8 elements at L/h = 1e4: ℓ/h = 1250, EA·ℓ²/EI = 1.9e7. A good rotation step inflates the
    # residual by about that much; a growth limit of 1e4 shortens it and the increments fail
    # (halved), the default (1e10) takes every one of the 5 load steps whole.
    mesh, m = cantilever(Cable2D, 1e4, 8)
    small = solve(m, mesh.q0, growth=1e4)
    res = solve(m, mesh.q0)
    assert small.success and small.counters["n_rejected"] > 5
    assert res.success and res.counters["n_rejected"] == 0
    np.testing.assert_allclose(res.q[-1], small.q[-1], rtol=0, atol=1e-9)
