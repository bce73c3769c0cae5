"""Integrators against analytic solutions, invariants and independent references."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.sparse as sp
import scipy.special

import solver.integrators.generalized_alpha as ga
from solver.errors import DivergenceError, SolverError
from solver.integrators import (
    BDF,
    DOP853,
    HHT,
    LSODA,
    RK45,
    AdamsVODE,
    GeneralizedAlpha,
    Radau,
    StaticLoadStepping,
)
from solver.simulate import METHODS, simulate
from solver.system import LinearSystem, MassFactor
from tests.references.toy_systems import (
    CartesianPendulum,
    DuffingSystem,
    VonMisesTruss,
    chain_system,
)

OMEGA = 2.0


def oscillator(omega=OMEGA):
    return LinearSystem(np.eye(1), [[omega**2]])


def oscillator_error(q, v, t, omega=OMEGA):
    """State error against q = cos ωt, v = −ω sin ωt (velocity scaled by 1/ω)."""
    return np.hypot(q - np.cos(omega * t), (v + omega * np.sin(omega * t)) / omega)


# --- constants (ancf-reference.md §7) --------------------------------------------------------


@pytest.mark.parametrize(
    ("alpha", "gamma", "beta", "rho"),
    [(-0.2, 0.7, 0.36, 2 / 3), (-0.1, 0.6, 0.3025, 0.818182), (-1 / 3, 5 / 6, 4 / 9, 0.5)],
)
def test_hht_constants(alpha, gamma, beta, rho):
    hht = HHT(oscillator(), 0.0, [1.0], [0.0], 1.0, 0.1, alpha=alpha)
    assert (hht.alpha_m, hht.alpha_f) == (0.0, -alpha)
    assert hht.gamma == pytest.approx(gamma, abs=1e-12)
    assert hht.beta == pytest.approx(beta, abs=1e-12)
    assert hht.rho_inf == pytest.approx(rho, abs=1e-6)


@pytest.mark.parametrize(
    ("rho", "am", "af", "gamma", "beta"),
    [
        (0.9, 0.4211, 0.4737, 0.5526, 0.2770),
        (0.8, 0.3333, 0.4444, 0.6111, 0.3086),
        (0.6, 0.125, 0.375, 0.75, 0.3906),
        (0.5, 0.0, 0.3333, 0.8333, 0.4444),
    ],
)
def test_generalized_alpha_constants(rho, am, af, gamma, beta):
    g = GeneralizedAlpha(oscillator(), 0.0, [1.0], [0.0], 1.0, 0.1, rho_inf=rho)
    assert [g.alpha_m, g.alpha_f, g.gamma, g.beta] == pytest.approx([am, af, gamma, beta], abs=1e-4)


def test_parameter_ranges_are_checked():
    with pytest.raises(SolverError, match="alpha"):
        HHT(oscillator(), 0.0, [1.0], [0.0], 1.0, 0.1, alpha=-0.5)
    with pytest.raises(SolverError, match="rho_inf"):
        GeneralizedAlpha(oscillator(), 0.0, [1.0], [0.0], 1.0, 0.1, rho_inf=1.5)
    with pytest.raises(SolverError, match="step `h`"):
        HHT(oscillator(), 0.0, [1.0], [0.0], 1.0, -0.1)


# --- accuracy order and numerical dissipation -------------------------------------------------


@pytest.mark.parametrize(
    ("cls", "kw"),
    [
        (HHT, {"alpha": -0.2}),
        (HHT, {"alpha": 0.0}),
        (GeneralizedAlpha, {"rho_inf": 0.8}),
        (GeneralizedAlpha, {"rho_inf": 0.5}),
    ],
)
def test_second_order_on_undamped_oscillator(cls, kw):
    hs = np.array([0.02, 0.01, 0.005, 0.0025])
    errors = []
    for h in hs:
        integ = cls(oscillator(), 0.0, [1.0], [0.0], 5.0, h, **kw)
        q, v = integ.advance_to(5.0)
        errors.append(oscillator_error(q[0], v[0], 5.0))
    slope = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.1)


def amplification_matrix(integ, h, k):
    """Columns = one step from the unit states (q, v, a) of the SDOF oscillator ``q̈ = −k q``."""
    cols = []
    for e in np.eye(3):
        integ.q, integ.v, integ.a = e[:1].copy(), e[1:2].copy(), e[2:].copy()
        integ._G = k * integ.q  # G = −Q at the old state
        integ._advance(h, integ.t + h)
        cols.append(np.concatenate([integ.q, integ.v, integ.a]))
    return np.array(cols).T


def closed_form_amplification(am, af, beta, gamma, h, k):
    """The same scheme solved by hand for a scalar oscillator (independent of the class)."""
    cols = []
    for q0, v0, a0 in np.eye(3):
        pred = q0 + h * v0 + h * h * (0.5 - beta) * a0
        a1 = -(am * a0 + k * ((1 - af) * pred + af * q0)) / ((1 - am) + (1 - af) * k * beta * h * h)
        cols.append([pred + beta * h * h * a1, v0 + h * ((1 - gamma) * a0 + gamma * a1), a1])
    return np.array(cols).T


@pytest.mark.parametrize(
    ("cls", "kw"),
    [
        (HHT, {"alpha": -0.2}),
        (GeneralizedAlpha, {"rho_inf": 0.8}),
        (GeneralizedAlpha, {"rho_inf": 0.3}),
    ],
)
def test_amplification_matrix_matches_closed_form(cls, kw):
    k, h = 7.0, 0.3
    integ = cls(oscillator(np.sqrt(k)), 0.0, [1.0], [0.0], 1e3, h, **kw)
    A = amplification_matrix(integ, h, k)
    ref = closed_form_amplification(integ.alpha_m, integ.alpha_f, integ.beta, integ.gamma, h, k)
    np.testing.assert_allclose(A, ref, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(("alpha", "rho"), [(-0.2, 0.666667), (-0.1, 0.818182), (-0.3, 0.538462)])
def test_hht_spectral_radius_at_large_h_omega(alpha, rho):
    # (α = −1/3 has a triple root, whose numerical eigenvalues split by ~(hω)^(-2/3); gen-α ρ∞ = 0.5
    # below covers it through trace and determinant.)
    k = 1e8  # ω = 1e4, h = 1: hω = 1e4
    integ = HHT(oscillator(np.sqrt(k)), 0.0, [1.0], [0.0], 1e9, 1.0, alpha=alpha)
    A = amplification_matrix(integ, 1.0, k)
    assert np.abs(np.linalg.eigvals(A)).max() == pytest.approx(rho, abs=2e-6)


def test_hht_dissipation_over_many_periods():
    """α = −0.2 at hω = 100: the amplitude decays per step by the spectral radius (≈ ρ∞ = 2/3)."""
    omega = 100.0
    integ = HHT(oscillator(omega), 0.0, [1.0], [0.0], 1e3, 1.0)
    amplitude = [
        np.hypot(*(x[0] / s for x, s in zip(integ.advance_to(float(t)), (1.0, omega), strict=True)))
        for t in range(1, 201)
    ]
    rate = np.exp(np.polyfit(np.arange(20, 200), np.log(amplitude[19:199]), 1)[0])
    A = closed_form_amplification(0.0, 0.2, 0.36, 0.7, 1.0, omega**2)
    assert rate == pytest.approx(np.abs(np.linalg.eigvals(A)).max(), abs=1e-3)  # 0.66759
    assert rate == pytest.approx(2 / 3, abs=2e-3)


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.8, 0.9])
def test_generalized_alpha_spectral_radius(rho):
    """At hω → ∞ all three roots equal −ρ∞: trace = −3ρ∞ and det = −ρ∞³ (insensitive invariants)."""
    k = 1e8
    integ = GeneralizedAlpha(oscillator(np.sqrt(k)), 0.0, [1.0], [0.0], 1e9, 1.0, rho_inf=rho)
    A = amplification_matrix(integ, 1.0, k)
    assert np.trace(A) / 3 == pytest.approx(-rho, abs=1e-6)
    assert np.linalg.det(A) == pytest.approx(-(rho**3), abs=1e-6)
    assert np.abs(np.linalg.eigvals(A)).max() == pytest.approx(rho, abs=5e-3)


@pytest.mark.parametrize(
    ("cls", "kw"), [(HHT, {"alpha": 0.0}), (GeneralizedAlpha, {"rho_inf": 1.0})]
)
def test_trapezoidal_conserves_energy_of_duffing(cls, kw):
    duffing = DuffingSystem(mass=1.0, k=1.0, k3=1.0)
    integ = cls(duffing, 0.0, [1.0], [0.0], 30.0, 0.01, **kw)
    e0 = duffing.kinetic(integ.v) + duffing.potential(integ.q)  # = 0.75 J
    drift = 0.0
    for t in np.linspace(0.5, 30.0, 60):  # ≈ 5 periods of the hardening oscillator
        q, v = integ.advance_to(t)
        drift = max(drift, abs(duffing.kinetic(v) + duffing.potential(q) - e0) / e0)
    assert e0 == pytest.approx(0.75)
    assert drift < 1e-4


# --- constrained pendulum (index 3) -----------------------------------------------------------


def pendulum_reference(times, g=9.81, L=1.0):
    """Minimal-coordinate θ (from the downward vertical), released at θ = π/2, DOP853 rtol 1e-10."""
    sol = scipy.integrate.solve_ivp(
        lambda t, y: [y[1], -g / L * np.sin(y[0])],
        (0, times[-1]),
        [np.pi / 2, 0.0],
        "DOP853",
        t_eval=times,
        rtol=1e-10,
        atol=1e-12,
    )
    return sol.y[0]


def zero_crossings(t, x):
    i = np.nonzero(np.sign(x[:-1]) != np.sign(x[1:]))[0]
    return t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])


@pytest.mark.parametrize(("method", "kw"), [("hht", {}), ("genalpha", {"rho_inf": 0.8})])
def test_cartesian_pendulum_against_minimal_coordinates(method, kw):
    times = np.linspace(0.0, 1.9, 191)  # x crosses zero at T/4 = 0.59 s and 3T/4 = 1.78 s
    res = simulate(
        CartesianPendulum(),
        (0.0, 1.9),
        [1.0, 0.0],
        [0.0, 0.0],
        method,
        output_times=times,
        h=1e-3,
        **kw,
    )
    assert res.success, res.message
    x, y = res.q.T
    np.testing.assert_allclose(np.hypot(x, y), 1.0, atol=1e-9)  # the constraint, at position level
    theta = np.arctan2(x, -y)
    assert np.abs(theta - pendulum_reference(times)).max() < 1e-4
    # Period of the large-amplitude pendulum: T = 4 √(L/g) K(sin²(θ0/2)) with θ0 = π/2.
    t1, t2 = zero_crossings(times, x)[:2]
    period = 4 * np.sqrt(1 / 9.81) * scipy.special.ellipk(0.5)
    assert 2 * (t2 - t1) == pytest.approx(period, rel=1e-5)


def test_inconsistent_initial_state_is_refused():
    with pytest.raises(SolverError, match="initial coordinates violate constraint 0"):
        HHT(CartesianPendulum(), 0.0, [1.1, 0.0], [0.0, 0.0], 1.0, 1e-3)
    with pytest.raises(SolverError, match="initial velocities violate constraint 0"):
        HHT(CartesianPendulum(), 0.0, [1.0, 0.0], [0.5, 0.0], 1.0, 1e-3)


def test_trapezoidal_rule_conserves_energy_of_a_large_linear_chain_exactly():
    """Average acceleration conserves ½vᵀMv + ½qᵀKq exactly for linear undamped systems; n = 400
    exercises the sparse (SuperLU) Newton path."""
    system = chain_system(400, stiffness=1e4)
    q0 = np.sin(np.linspace(0, 3 * np.pi, 400))
    integ = GeneralizedAlpha(system, 0.0, q0, None, 1.0, 1e-2, rho_inf=1.0)
    assert not integ._dense
    e0 = system.potential(q0)
    q, v = integ.advance_to(1.0)
    assert system.kinetic(v) + system.potential(q) == pytest.approx(e0, rel=1e-9)
    assert integ.n_newton == 100 and integ.nlu == 100  # linear: one Newton update per step
    damped = chain_system(400, stiffness=1e4, damping=10.0)
    q, v = HHT(damped, 0.0, q0, None, 1.0, 1e-2).advance_to(1.0)
    assert damped.kinetic(v) + damped.potential(q) < 0.99 * e0  # 0.974 e0: dissipates


def test_sparse_and_dense_newton_agree(monkeypatch):
    runs = []
    for limit in (200, 0):
        monkeypatch.setattr(ga, "DENSE_NEWTON_LIMIT", limit)
        integ = HHT(CartesianPendulum(), 0.0, [0.6, -0.8], [0.0, 0.0], 0.2, 1e-3)
        assert integ._dense == (limit > 0)
        runs.append(integ.advance_to(0.2))
    np.testing.assert_allclose(runs[0], runs[1], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("cls", [HHT, GeneralizedAlpha])
def test_modified_newton_gives_the_same_solution_with_fewer_factorisations(cls):
    runs = {}
    for newton in ("full", "modified"):
        integ = cls(
            DuffingSystem(k3=50.0), 0.0, [1.0], [0.0], 2.0, 1e-2, newton=newton, newton_tol=1e-12
        )
        runs[newton] = (integ.advance_to(2.0), integ.nlu, integ.n_newton)
    np.testing.assert_allclose(runs["modified"][0], runs["full"][0], rtol=1e-9)
    assert runs["modified"][1] < runs["full"][1] / 3  # factorisations
    assert runs["modified"][2] > runs["full"][2]  # paid for with more (cheap) iterations
    with pytest.raises(SolverError, match="`newton`"):
        cls(DuffingSystem(), 0.0, [1.0], [0.0], 2.0, 1e-2, newton="quasi")


# --- scipy adapters ---------------------------------------------------------------------------


@pytest.mark.parametrize("cls", [RK45, DOP853, Radau, BDF, LSODA, AdamsVODE])
def test_scipy_methods_match_analytic_oscillator(cls):
    rtol = 1e-8
    integ = cls(oscillator(), 0.0, [1.0], [0.0], 10.0, rtol=rtol, atol=1e-12)
    errors = [oscillator_error(*(x[0] for x in integ.advance_to(t)), t) for t in (0.37, 3.0, 10.0)]
    # Global error after ~3 periods: a few tens of local tolerances.
    assert max(errors) < 100 * rtol
    assert max(errors) > 1e-14  # they are not exact (guards against comparing with themselves)


@pytest.mark.parametrize("method", ["adams", "RK45", "DOP853", "Radau", "BDF", "LSODA"])
def test_simulate_interpolates_adaptive_methods_at_dense_outputs(method):
    times = np.linspace(0.0, 10.0, 2001)  # several outputs per internal step
    res = simulate(
        oscillator(), (0.0, 10.0), [1.0], [0.0], method, output_times=times, rtol=1e-9, atol=1e-12
    )
    assert res.counters["steps"] < 2000
    assert np.max(oscillator_error(res.q[:, 0], res.v[:, 0], times)) < 1e-6


@pytest.mark.parametrize("method", ["adams", "RK45", "DOP853", "Radau", "BDF", "LSODA"])
def test_max_step_is_honoured(method):
    res = simulate(
        oscillator(),
        (0.0, 1.0),
        [1.0],
        [0.0],
        method,
        output_times=[0.0, 1.0],
        rtol=1e-3,
        atol=1e-6,
        max_step=0.01,
    )
    assert res.success and res.counters["steps"] >= 100


@pytest.mark.parametrize("method", ["adams", "Radau", "BDF", "LSODA"])  # RK45, DOP853: project
def test_ode_methods_refuse_nonlinear_constraints(method):
    with pytest.raises(SolverError, match="nonlinear constraints"):
        simulate(CartesianPendulum(), (0, 1), [1.0, 0.0], [0.0, 0.0], method)


def test_mass_factor_dense_and_sparse_agree(monkeypatch):
    M = chain_system(30).K + 0.1 * sp.identity(30)
    b = np.linspace(-1, 1, 30)
    dense = MassFactor(M).solve(b)
    monkeypatch.setattr("solver.system.DENSE_MASS_LIMIT", 10)
    sparse = MassFactor(M)
    assert not sparse.dense
    np.testing.assert_allclose(sparse.solve(b), dense, rtol=1e-12)
    np.testing.assert_allclose(M @ dense, b, atol=1e-12)


# --- statics ----------------------------------------------------------------------------------


def test_von_mises_truss_load_stepping_matches_closed_form():
    truss = VonMisesTruss(a=1.0, h=0.2, EA=1e6)
    w = np.linspace(0.0, 0.2, 20001)
    loads = np.array([truss.load_at(x) for x in w])
    truss.P = 0.95 * loads.max()  # below the snap-through limit point (w ≈ 0.0853 m)
    lam = np.linspace(0.0, 1.0, 11)
    res = simulate(truss, (0.0, 1.0), [0.0, 0.0], None, "static", output_times=lam, h=0.1)
    assert res.success, res.message
    for factor, (u, sag) in zip(lam, res.q, strict=True):
        assert u == pytest.approx(0.0, abs=1e-12)
        assert truss.load_at(sag) == pytest.approx(factor * truss.P, rel=1e-8, abs=1e-6)
    assert res.q[-1, 1] < 0.0853


def test_static_with_nonlinear_constraint_hangs_the_pendulum():
    integ = StaticLoadStepping(CartesianPendulum(mass=2.0, g=9.81), 0.0, [0.6, -0.8], None, 1.0)
    q, _ = integ.advance_to(1.0)
    np.testing.assert_allclose(q, [0.0, -1.0], atol=1e-9)
    # Φ_qᵀμ = Q with Φ_q = (x, y) = (0, −1) and Q = (0, −m g): μ = m g.
    assert integ.mu[0] == pytest.approx(2.0 * 9.81, rel=1e-9)


# --- divergence -------------------------------------------------------------------------------


class BreaksAt(LinearSystem):
    """An oscillator whose forces become NaN after ``t_break``."""

    def __init__(self, t_break):
        super().__init__(np.eye(1), [[OMEGA**2]])
        self.t_break = t_break

    def _forces(self, t, q, v):
        return super()._forces(t, q, v) + (np.nan if t > self.t_break else 0.0)


@pytest.mark.parametrize("method", ["hht", "genalpha", "RK45", "adams", "Radau"])
def test_divergence_is_reported_with_time_and_quantity(method):
    kw = {"h": 0.01} if method in ("hht", "genalpha") else {}
    res = simulate(
        BreaksAt(0.5), (0.0, 1.0), [1.0], [0.0], method, output_times=np.linspace(0, 1, 21), **kw
    )
    assert not res.success and res.status == -1
    assert "non-finite forces" in res.message
    t_named = float(res.message.split("t = ")[1].split(":")[0])
    assert 0.5 < t_named < 0.6  # adaptive methods may overshoot by one step
    assert res.t[-1] <= 0.5 and np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.v))
    with pytest.raises(DivergenceError, match="t = "):
        res.raise_for_status()


def test_a_failed_run_keeps_the_outputs_it_reached_and_their_probes():
    times = np.linspace(0, 1, 21)
    res = simulate(BreaksAt(0.5), (0.0, 1.0), [1.0], [0.0], "hht", output_times=times,
                   probes={"x2": lambda t, q, v: np.array([q[0], 2 * q[0]])}, h=0.01)
    k = res.t.size
    assert not res.success and 0 < k < times.size and res.q.shape == res.v.shape == (k, 1)
    np.testing.assert_array_equal(res.t, times[:k])
    assert res.probes["x2"].shape == (k, 2)
    np.testing.assert_array_equal(res.probes["x2"], res.q[:, [0, 0]] * [1.0, 2.0])


def test_mass_factor_refuses_an_indefinite_or_non_finite_matrix():
    with pytest.raises(SolverError, match="not positive definite"):
        MassFactor(np.array([[1.0, 2.0], [2.0, 1.0]]))
    with pytest.raises(SolverError, match="non-finite"):
        MassFactor(np.array([[1.0, 0.0], [0.0, np.nan]]))


class WrongTangent(LinearSystem):
    """Stiff oscillator with the tangent of the wrong sign: Newton diverges at any step size."""

    def _tangent(self, t, q, v):
        return -self.K, self.C


def test_newton_failure_halves_the_step_then_reports():
    integ = HHT(WrongTangent(np.eye(1), [[1e4]]), 0.0, [1.0], [0.0], 1.0, 0.1, min_step=0.1 / 8)
    with pytest.raises(DivergenceError, match=r"t = .*Newton did not converge.*minimum"):
        integ.advance_to(1.0)
    assert integ.status == "failed" and integ.n_rejected == 4 and integ.t == 0.0


# --- interface (one per integrator) -----------------------------------------------------------


@pytest.mark.parametrize("name", sorted(METHODS))
def test_interface(name):
    cls = METHODS[name]
    kw = {"h": 0.05} if issubclass(cls, ga.FixedStepIntegrator) else {}
    system = chain_system(3, damping=0.1)
    system.f = lambda t: np.array([0.0, 0.0, 1.0 + t])
    integ = cls(system, 0.0, np.zeros(3), np.zeros(3), 1.0, **kw)
    assert integ.status == "running" and integ.steps == 0
    nfev = integ.nfev
    assert integ.step() is None
    assert integ.steps == 1 and integ.t > 0 and integ.nfev > nfev
    while integ.status == "running":
        integ.step()
    assert integ.status == "finished" and integ.t == pytest.approx(1.0)
    with pytest.raises(RuntimeError):
        integ.step()
    with pytest.warns(UserWarning, match="unknown options: `bogus`"):
        cls(system, 0.0, np.zeros(3), np.zeros(3), 1.0, bogus=1, **kw)


def test_simulate_lands_on_irregular_output_times_and_records_probes():
    times = np.array([0.0, 0.0137, 0.3, 0.31, 1.0])
    seen = []
    res = simulate(
        oscillator(),
        (0.0, 1.0),
        [1.0],
        [0.0],
        "genalpha",
        output_times=times,
        probes={"energy": lambda t, q, v: 0.5 * v @ v + 0.5 * OMEGA**2 * q @ q},
        progress=lambda *args: seen.append(args),
        h=1e-3,
    )
    np.testing.assert_array_equal(res.t, times)
    assert np.max(oscillator_error(res.q[:, 0], res.v[:, 0], times)) < 1e-5
    np.testing.assert_allclose(res.probes["energy"], 2.0, rtol=1e-5)
    assert seen[-1][0] == 1.0 and res.counters["steps"] >= 1000
    with pytest.raises(SolverError, match="unknown method"):
        simulate(oscillator(), (0.0, 1.0), [1.0], [0.0], "euler")


# --- integration with the ANCF model ----------------------------------------------------------


def test_flexible_pendulum_matches_reference_tip_positions():
    """Berzeri–Shabana flexible pendulum, 16 Cable2D elements (Green strain + curvature), pinned,
    released horizontally: tip vs the independent DOP853 (rtol 1e-9) reference of
    ancf-reference.md §4.6, t = 0.2 s → (1.17903, −0.19614), t = 0.4 s → (0.84332, −0.78283)."""
    from solver.constraints import Joint
    from solver.elements import Cable2D, Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel

    mesh = Mesh.straight(Cable2D(section=Section.rectangle(0.2, 0.009)), 1.2, 16)
    mesh = mesh.with_joints([Joint("prescribed", nodes=(0,), kinds=("r",))])
    model = AncfModel(mesh, "cable-eb", Material(E=0.7e6, nu=0.3, rho=5540.0), gravity=[0, -9.81])
    res = simulate(
        model,
        (0.0, 0.4),
        mesh.q0,
        None,
        "hht",
        output_times=[0.2, 0.4],
        h=1e-3,
        probes={"tip": lambda t, q, v: model.coordinates(t, q)[0][-4:-2]},
    )
    assert res.success, res.message
    np.testing.assert_allclose(
        res.probes["tip"], [[1.17903, -0.19614], [0.84332, -0.78283]], atol=1e-4
    )


@pytest.mark.parametrize("method", ["hht", "RK45", "adams"])
def test_ctrl_c_lands_between_steps_and_the_file_is_labelled(tmp_path, method):
    """SIGINT during a run (raised here from a probe, as a terminal would deliver it) only sets
    a flag; the run stops with KeyboardInterrupt at the next step or output, the results file is
    closed as failed with the outputs before the interrupt, and the previous SIGINT handler is
    back afterwards."""
    import signal

    from solver.results import ResultWriter, read_results

    system = oscillator()
    before = signal.getsignal(signal.SIGINT)

    finished = []

    def probe(t, q, v):
        if t >= 0.5:
            signal.raise_signal(signal.SIGINT)
            finished.append(t)  # deferred: the code around the delivery runs on
        return q[:1]

    path = tmp_path / "run.h5"
    opts = {"h": 0.01} if method == "hht" else {}
    with pytest.raises(KeyboardInterrupt):
        simulate(system, (0.0, 2.0), [1.0], [0.0], method=method,
                 output_times=np.linspace(0.0, 2.0, 21), probes={"x": probe},
                 writer=ResultWriter(path), **opts)
    assert signal.getsignal(signal.SIGINT) is before
    assert finished == [0.5]
    res = read_results(path)
    assert res.status.startswith("failed: KeyboardInterrupt")
    np.testing.assert_allclose(res.times, np.linspace(0.0, 0.4, 5))  # the outputs before it
