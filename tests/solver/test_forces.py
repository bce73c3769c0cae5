"""Elastic force models: tangents vs finite differences, Q = −∂U/∂e, rigid-motion invariance,
linear cantilever (PL³/3EI), Poisson-locking ratios, Berzeri vs exact cable, loads."""

from __future__ import annotations

import numpy as np
import pytest

from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, Section
from solver.errors import SolverError
from solver.forces import (
    CableEB,
    Continuum,
    ElasticLine,
    Material,
    NeoHookean,
    SimplifiedEB,
    distributed_load,
    gravity_forces,
    point_load,
)

SEC = Section.rectangle(0.02, 0.01)
MAT = Material(E=2.0e9, nu=0.3, rho=1000.0)


def straight(el, n, L=1.0):
    """Straight arc-length reference along x with unit section gradients: (lengths, e0)."""
    d, nk = el.dim, len(el.node_kinds)
    E0 = np.zeros((n, 2, nk, d))
    for a in range(2):
        E0[:, a, 0, 0] = (np.arange(n) + a) * L / n
        for j in range(1, nk):
            E0[:, a, j, j - 1] = 1.0
    return np.full(n, L / n), E0.reshape(n, -1)


def curved(el, n, R=0.8, stretch=1.3):
    """Quarter circle of radius R, gradients of length ``stretch`` (not arc length)."""
    d, nk = el.dim, len(el.node_kinds)
    phi = np.linspace(0, np.pi / 2, n + 1)
    l = np.full(n, R * np.pi / 2 / n)
    E0 = np.zeros((n, 2, nk, d))
    for a in range(2):
        p = phi[a : a + n]
        t = np.stack([-np.sin(p), np.cos(p)], -1)
        E0[:, a, 0, :2] = R * np.stack([np.cos(p), np.sin(p)], -1)
        E0[:, a, 1, :2] = stretch * t
        if nk > 2:  # r_y = inward normal, r_z = binormal (right-handed, det J0 > 0)
            E0[:, a, 2, :2] = -np.stack([np.cos(p), np.sin(p)], -1)
        if nk > 3:
            E0[:, a, 3, 2] = 1.0
    return l, E0.reshape(n, -1)


def rigid(el, e, seed=3):
    """Apply a random rotation + translation to nodal coordinates ``e`` (n_el, n_coords)."""
    rng = np.random.default_rng(seed)
    d = el.dim
    if d == 2:
        c, s = np.cos(1.1), np.sin(1.1)
        R = np.array([[c, -s], [s, c]])
    else:
        R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R *= np.sign(np.linalg.det(R))
    t = rng.normal(size=d)
    E = e.reshape(e.shape[0], 2, len(el.node_kinds), d) @ R.T
    E[:, :, 0] += t
    return E.reshape(e.shape)


def fd_check(model, e, h=1e-7):
    """Relative errors of the tangent vs central differences of Q, and of Q vs −∂U/∂e."""
    Q, K = model.forces(e), model.tangent(e)
    Kfd, Qfd = np.zeros_like(K), np.zeros_like(Q)
    for j in range(e.shape[1]):
        ep, em = e.copy(), e.copy()
        ep[:, j] += h
        em[:, j] -= h
        Kfd[:, :, j] = -(model.forces(ep) - model.forces(em)) / (2 * h)
        Qfd[:, j] = -(model.energy(ep) - model.energy(em)) / (2 * h)
    return (np.abs(K - Kfd).max() / np.abs(K).max(), np.abs(Q - Qfd).max() / np.abs(Q).max())


def make(kind, curved_ref=False, n=2):
    el = {"cable2d": Cable2D, "cable3d": Cable3D, "beam2d": Beam2D, "beam3d": Beam3D}[kind[0]](
        section=SEC)
    l, e0 = (curved if curved_ref else straight)(el, n)
    return el, l, e0, kind[1](el, l, e0, MAT, SEC, **kind[2])


MODELS = [
    (("cable2d", CableEB, {}), True),
    (("cable3d", CableEB, {}), True),
    (("cable2d", SimplifiedEB, {}), False),
    (("cable3d", SimplifiedEB, {}), False),
    (("beam2d", Continuum, {}), True),
    (("beam3d", Continuum, {}), True),
    (("beam2d", Continuum, {"rule": "522"}), True),
    (("beam3d", Continuum, {"rule": "422"}), True),
    (("beam2d", Continuum, {"poisson_fix": True}), True),
    (("beam3d", Continuum, {"poisson_fix": True}), True),
    (("beam2d", Continuum, {"law": "neo-hookean"}), True),
    (("beam3d", Continuum, {"law": "neo-hookean"}), True),
    (("beam2d", ElasticLine, {}), True),
    (("beam3d", ElasticLine, {}), True),
]
IDS = [f"{k[0]}-{k[1].__name__}-{'-'.join(f'{a}={b}' for a, b in k[2].items())}" for k, _ in MODELS]


@pytest.mark.parametrize("kind,curved_ok", MODELS, ids=IDS)
def test_tangent_and_energy_gradient(kind, curved_ok):
    el, l, e0, model = make(kind, curved_ref=curved_ok)
    e = e0 + 0.03 * np.random.default_rng(1).normal(size=e0.shape)
    kerr, qerr = fd_check(model, e)
    assert kerr < 1e-6
    assert qerr < 1e-6
    K = model.tangent(e)
    assert np.abs(K - K.transpose(0, 2, 1)).max() < 1e-12 * np.abs(K).max()  # hyperelastic


@pytest.mark.parametrize("kind,curved_ok", MODELS, ids=IDS)
def test_rigid_motion_gives_zero_force(kind, curved_ok):
    el, l, e0, model = make(kind, curved_ref=curved_ok)
    typical = np.abs(model.forces(e0 + 0.01 * np.random.default_rng(2).normal(size=e0.shape))).max()
    assert np.abs(model.forces(rigid(el, e0))).max() < 1e-10 * typical
    assert np.abs(model.energy(rigid(el, e0))).max() < 1e-10 * np.abs(model.energy(
        e0 + 0.01 * np.random.default_rng(2).normal(size=e0.shape))).max()


def assemble(K, el, n):
    """Chain assembly of element matrices (node i shared by elements i−1, i)."""
    nd = len(el.node_kinds) * el.dim
    Kg = np.zeros(((n + 1) * nd, (n + 1) * nd))
    for i in range(n):
        s = slice(i * nd, (i + 2) * nd)
        Kg[s, s] += K[i]
    return Kg


def solve_clamped(Kg, fixed, rhs):
    free = np.setdiff1d(np.arange(Kg.shape[0]), fixed)
    u = np.zeros(Kg.shape[0])
    u[free] = np.linalg.solve(Kg[np.ix_(free, free)], rhs[free])
    return u


@pytest.mark.parametrize("El", [Cable2D, Cable3D])
def test_linear_cantilever_tip_load_cable(El):
    # Cubic Hermite interpolation contains the exact cubic deflection: PL³/3EI to round-off.
    el, n, L, P = El(section=SEC), 4, 2.0, 3.0
    l, e0 = straight(el, n, L)
    Kg = assemble(CableEB(el, l, e0, MAT, SEC).tangent(e0), el, n)
    nd = 2 * el.dim
    rhs = np.zeros(Kg.shape[0])
    rhs[n * nd + 1] = P
    u = solve_clamped(Kg, np.arange(nd), rhs)
    exact = P * L**3 / (3 * MAT.E * SEC.iz)
    assert u[n * nd + 1] == pytest.approx(exact, rel=1e-6)
    assert u[n * nd + el.dim + 1] == pytest.approx(P * L**2 / (2 * MAT.E * SEC.iz), rel=1e-6)


@pytest.mark.parametrize(
    "El,fixed,kw,ratio",
    [
        (Beam2D, [0, 1, 3, 4], {}, 0.91),
        (Beam2D, [0, 1, 3, 4], {"rule": "422"}, 0.91),
        (Beam2D, [0, 1, 3, 4], {"poisson_fix": True}, 1.0),
        (Beam3D, [0, 1, 2, 4, 5, 6, 8, 9], {}, 1.3 * 0.4 / 0.7),
        (Beam3D, [0, 1, 2, 4, 5, 6, 8, 9], {"rule": "522"}, 1.3 * 0.4 / 0.7),
        (Beam3D, [0, 1, 2, 4, 5, 6, 8, 9], {"poisson_fix": True}, 1.0),
    ],
)
def test_poisson_locking_pure_bending(El, fixed, kw, ratio):
    # Root: position, slope and section rotation fixed, axial/thickness stretch free. End moment M
    # about z is the generalized force −M on the x component of r_y (virtual work of σ_xx = −My/I).
    el, n, L, M = El(section=Section.rectangle(0.1, 0.1)), 3, 1.0, 1.0
    l, e0 = straight(el, n, L)
    mat = Material(E=1.0e7, nu=0.3)
    Kg = assemble(Continuum(el, l, e0, mat, **kw).tangent(e0), el, n)
    nd = len(el.node_kinds) * el.dim
    rhs = np.zeros(Kg.shape[0])
    rhs[n * nd + 2 * el.dim] = -M
    u = solve_clamped(Kg, fixed, rhs)
    eb = M * L**2 / (2 * mat.E * el.section.iz)
    assert u[n * nd + 1] / eb == pytest.approx(ratio, rel=1e-9)


@pytest.mark.parametrize("El", [Cable2D, Cable3D])
def test_simplified_eb_matches_cable_eb_small_strain(El):
    # Uniform stretch δ plus a transverse bending field of size δ: both models agree to O(δ)
    # relative (the difference is the pointwise vs element-averaged axial strain, O(δ²)).
    el = El(section=SEC)
    l, e0 = straight(el, 3)
    exact, simple = CableEB(el, l, e0, MAT, SEC), SimplifiedEB(el, l, e0, MAT, SEC)
    errs = []
    for delta in (1e-3, 1e-4):
        E = e0.reshape(3, 2, 2, el.dim).copy()
        x = E[:, :, 0, 0].copy()
        E[:, :, 0, 0] *= 1 + delta
        E[:, :, 1, 0] *= 1 + delta
        E[:, :, 0, 1] += delta * x**2
        E[:, :, 1, 1] += delta * 2 * x
        e = E.reshape(e0.shape)
        q1, q2 = exact.forces(e), simple.forces(e)
        errs.append(np.abs(q1 - q2).max() / np.abs(q1).max())
    assert errs[1] < 2e-4
    assert errs[0] / errs[1] == pytest.approx(10.0, rel=0.2)  # first-order agreement


def test_simplified_eb_constant_matrices_closed_form():
    el = Cable2D(section=SEC)
    l = np.array([0.7])
    _, e0 = straight(el, 1, 0.7)
    m = SimplifiedEB(el, l, e0, MAT, SEC)
    L = 0.7
    Sl = np.array([[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
                   [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]]) / (30 * L)
    St = np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                   [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]]) / L**3
    np.testing.assert_allclose(m.Sl[0], Sl, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(m.St[0], St, rtol=1e-13, atol=1e-10)


def test_simplified_eb_refuses_curved_reference():
    el = Cable2D(section=SEC)
    l, e0 = curved(el, 3, stretch=1.0)
    with pytest.raises(SolverError, match="element 0 has a curved reference"):
        SimplifiedEB(el, l, e0, MAT, SEC)


@pytest.mark.parametrize("model,kw", [
    (CableEB, {"damping": (1e3, 2e3)}),
    (CableEB, {"damping": (1e3, 2e3), "damping_model": "viscoelastic"}),
    (ElasticLine, {"damping": 0.01}),
    (Continuum, {"damping": (2e3, 1e3)}),
])
def test_damping_matrix_and_rigid_motion(model, kw):
    el = Cable3D(section=SEC) if model is CableEB else Beam3D(section=SEC)
    l, e0 = curved(el, 2)
    m = model(el, l, e0, MAT, SEC, **kw)
    rng = np.random.default_rng(4)
    e, ed = e0 + 0.02 * rng.normal(size=e0.shape), rng.normal(size=e0.shape)
    C = m.damping_matrix(e)
    np.testing.assert_allclose(m.damping_forces(e, ed), -np.einsum("eij,ej->ei", C, ed),
                               rtol=1e-10, atol=1e-12 * np.abs(C).max())
    # Rigid translation rate dissipates nothing; C is symmetric positive semidefinite.
    trans = np.zeros_like(e).reshape(2, 2, len(el.node_kinds), 3)
    trans[:, :, 0] = [1.0, -2.0, 0.5]
    assert np.abs(m.damping_forces(e, trans.reshape(e.shape))).max() < 1e-10 * np.abs(C).max()
    # A rigid rotation rate ė = W e (W skew, on positions and gradients) is objective: no force.
    W = np.array([[0.0, -0.3, 0.2], [0.3, 0.0, -0.1], [-0.2, 0.1, 0.0]])
    spin = (e.reshape(2, -1, 3) @ W.T).reshape(e.shape)
    assert np.abs(m.damping_forces(e, spin)).max() < 1e-10 * np.abs(C).max()
    assert np.linalg.eigvalsh(C).min() > -1e-10 * np.abs(C).max()


def test_viscoelastic_axial_damping_closed_form():
    # Uniform stretch rate of a straight cable: ε = ½(λ² − 1), ε̇ = λλ̇; the end force of the
    # viscoelastic law is A ν₁ ε̇/(1+2ε) · λ = A ν₁ λ̇ (rate of stretch), of Kelvin–Voigt A ν₁ λ² λ̇.
    el = Cable2D(section=SEC)
    l, e0 = straight(el, 1, 1.0)
    lam, lamdot, nu1 = 1.2, 0.5, 1e3
    e, ed = e0 * lam, e0 * lamdot  # r = λX, r_x = λ (positions at 0 and 1 scale too)
    for model, expected in (("viscoelastic", SEC.area * nu1 * lamdot),
                            ("kelvin-voigt", SEC.area * nu1 * lam**2 * lamdot)):
        m = CableEB(el, l, e0, MAT, SEC, damping=(nu1, 0.0), damping_model=model)
        Qd = m.damping_forces(e, ed)[0]
        assert Qd[4] == pytest.approx(-expected, rel=1e-12)  # x force at node B opposes stretching
        assert Qd[0] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("model,kw,El", [
    (ElasticLine, {"damping": 0.01}, Beam2D),
    (Continuum, {"damping": (2e3, 1e3)}, Beam2D),
    (Continuum, {"damping": (2e3, 1e3)}, Beam3D),
    (NeoHookean, {"damping": (3e3, 5e2)}, Beam3D),
    (CableEB, {"damping": (1e3, 2e3)}, Cable2D),
    (CableEB, {"damping": (1e3, 2e3), "damping_model": "viscoelastic"}, Cable3D),
])
def test_damping_stiffness_fd(model, kw, El):
    el = El(section=SEC)
    l, e0 = curved(el, 2)
    m = model(el, l, e0, MAT, SEC, **kw)
    rng = np.random.default_rng(5)
    e, ed = e0 + 0.02 * rng.normal(size=e0.shape), rng.normal(size=e0.shape)
    Kd, h = m.damping_stiffness(e, ed), 1e-7
    fd = np.zeros_like(Kd)
    for j in range(e.shape[1]):
        ep, em = e.copy(), e.copy()
        ep[:, j] += h
        em[:, j] -= h
        fd[:, :, j] = -(m.damping_forces(ep, ed) - m.damping_forces(em, ed)) / (2 * h)
    assert np.abs(Kd - fd).max() < 1e-6 * np.abs(Kd).max()


def test_gravity_and_loads_closed_form():
    el, L = Cable2D(section=SEC), 0.6
    rhoA = MAT.rho * SEC.area
    Qg = gravity_forces(el, np.array([L]), MAT.rho, [0.0, -9.81])[0]
    expected = rhoA * np.array([0, L / 2, 0, L**2 / 12, 0, L / 2, 0, -L**2 / 12]) * -9.81
    np.testing.assert_allclose(Qg, expected, rtol=1e-13, atol=1e-15)
    q = distributed_load(el, np.array([L]), [2.0, 0.0])[0]
    hermite = np.array([L / 2, L**2 / 12, L / 2, -L**2 / 12])
    np.testing.assert_allclose(q[::2], 2.0 * hermite, rtol=1e-13)
    p = point_load(el, np.array([L]), [L, 0, 0], [0.0, 5.0])[0]
    np.testing.assert_allclose(p, [0, 0, 0, 0, 0, 5.0, 0, 0], atol=1e-14)
    # Gravity of a 3-D beam: total force = m g on the position coordinates.
    b = Beam3D(section=SEC)
    Qb = gravity_forces(b, np.array([L]), MAT.rho, [0, 0, -9.81])[0].reshape(8, 3)
    assert Qb[[0, 4], 2].sum() == pytest.approx(-9.81 * rhoA * L, rel=1e-13)


def test_material_and_model_validation():
    with pytest.raises(SolverError, match="nu"):
        Material(E=1.0, nu=0.5)
    with pytest.raises(SolverError, match="element type 'beam2d' not supported"):
        el = Beam2D(section=SEC)
        CableEB(el, *straight(el, 1), MAT, SEC)
    with pytest.raises(SolverError, match="unknown rule '333'"):
        el = Beam2D(section=SEC)
        Continuum(el, *straight(el, 1), MAT, rule="333")
    with pytest.raises(SolverError, match=r"rule \(5, 3, 3\) needs 2 positive point counts"):
        Continuum(el, *straight(el, 1), MAT, rule=(5, 3, 3))
    with pytest.raises(SolverError, match="unknown law 'hooke'"):
        Continuum(el, *straight(el, 1), MAT, law="hooke")
    with pytest.raises(SolverError, match="reference coordinates have shape"):
        CableEB(Cable2D(section=SEC), np.ones(2), np.zeros((2, 3)), MAT, SEC)


@pytest.mark.parametrize("El", [Beam2D, Beam3D])
def test_neo_hookean_linearises_to_st_venant_kirchhoff(El):
    # Small strains: μ/2(J^{-2/d} tr C − d) + k/2 (J−1)² → μ ε_dev:ε_dev·2/2 + k/2 (tr ε)², i.e. the
    # St VK law with the same μ when the bulk modulus is k = λ + 2μ/d (λ = plane-stress λ* in 2-D).
    el = El(section=SEC)
    l, e0 = curved(el, 2)
    lam = MAT.lam if El.dim == 3 else MAT.lam_plane_stress
    nh = Material(E=MAT.E, nu=MAT.nu, mu_nh=MAT.G, k_nh=lam + 2 * MAT.G / El.dim)
    K_nh = Continuum(el, l, e0, nh, law="neo-hookean").tangent(e0)
    K_sv = Continuum(el, l, e0, MAT).tangent(e0)
    np.testing.assert_allclose(K_nh, K_sv, atol=1e-9 * np.abs(K_sv).max())
    # The named model is the same law.
    e = e0 + 0.01 * np.random.default_rng(6).normal(size=e0.shape)
    np.testing.assert_allclose(NeoHookean(el, l, e0, nh).forces(e),
                               Continuum(el, l, e0, nh, law="neo-hookean").forces(e), rtol=1e-14)


@pytest.mark.parametrize("kw", [{}, {"rule": "422"}, {"law": "neo-hookean"}])
def test_continuum_on_planar_cubic_linear_element(kw):
    from solver.elements import CubicLinear
    from solver.mesh import Mesh

    el = CubicLinear(section=SEC)
    mesh = Mesh.straight(el, 1.0, 2)
    rng = np.random.default_rng(7)
    e0 = mesh.element_coordinates() + 0.02 * rng.normal(size=(2, el.n_coords))  # distorted ref
    m = Continuum(el, mesh.sizes, e0, MAT, **kw)
    kerr, qerr = fd_check(m, e0 + 0.02 * rng.normal(size=e0.shape))
    assert kerr < 1e-6 and qerr < 1e-6
    typical = np.abs(m.forces(e0 + 0.01 * rng.normal(size=e0.shape))).max()
    assert np.abs(m.forces(rigid(el, e0))).max() < 1e-10 * typical
    with pytest.raises(SolverError, match="gradient deficient"):
        el3 = CubicLinear(section=SEC, dim=3)
        Continuum(el3, np.ones(1), np.zeros((1, el3.n_coords)), MAT)


def test_point_contraction_matches_the_einsum_contractions():
    from solver.forces.base import PointContraction, contract_force, contract_tangent

    rng = np.random.default_rng(7)
    for ne, nq, na, ns, d in ((3, 5, 2, 4, 2), (2, 4, 6, 8, 3)):
        G, w = rng.normal(size=(ne, nq, na, ns)), rng.random((ne, nq))
        g, H = rng.normal(size=(ne, nq, na, d)), rng.normal(size=(ne, nq, na, d, na, d))
        E = rng.normal(size=(ne, ns, d))
        pc = PointContraction(G, w, d)
        np.testing.assert_allclose(pc.points(E), np.einsum("eqak,eki->eqai", G, E), rtol=1e-13)
        np.testing.assert_allclose(pc.force(g), contract_force(G, g, w), rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(pc.tangent(H), contract_tangent(G, H, w), rtol=1e-12,
                                   atol=1e-12)


@pytest.mark.parametrize("kind", [("beam2d", {}), ("beam3d", {"rule": "522"}),
                                  ("beam2d", {"poisson_fix": True}),
                                  ("beam3d", {"poisson_fix": True}),
                                  ("beam2d", {"law": "neo-hookean"}),
                                  ("beam3d", {"law": "neo-hookean"})], ids=str)
def test_continuum_matmul_kernels_equal_the_einsum_formulas(kind):
    """The compiled kernels against the 4-operand einsum forms of Eq. 5.1–5.3 (point sets,
    laws and the general 𝒞 contraction from the numpy oracle in tests/solver/forces_oracle)."""
    from tests.solver.forces_oracle import Continuum as NumpyContinuum
    from tests.solver.forces_oracle.continuum import _stvk_material

    el, l, e0, model = make((kind[0], Continuum, kind[1]), True, n=3)
    ref = NumpyContinuum(el, l, e0, MAT, SEC, **kind[1])
    e = e0 + 0.02 * np.random.default_rng(4).normal(size=e0.shape)
    ns, d = el.n_shape, el.dim
    Q, K = np.zeros((3, ns, d)), np.zeros((3, ns, d, ns, d))
    for D, wt, law in ref.sets:
        F, C = ref._kin(D, e)
        _, S, Cm = law(C, True)
        Q -= np.einsum("eq,eqiI,eqIJ,eqJk->eki", wt, F, S, D)
        geo = np.einsum("eq,eqIk,eqIJ,eqJl->ekl", wt, D, S, D)
        K += np.einsum("ekl,ij->ekilj", geo, np.eye(d))
        params = getattr(law, "params", None)
        K += ref._pair(wt, D, F, F, Cm) if params is None else _stvk_material(wt, D, F, *params)
    Q, K = Q.reshape(3, -1), K.reshape(3, ns * d, ns * d)
    np.testing.assert_allclose(model.forces(e), Q, rtol=1e-11, atol=1e-11 * np.abs(Q).max())
    np.testing.assert_allclose(model.tangent(e), K, rtol=1e-11, atol=1e-11 * np.abs(K).max())


@pytest.mark.parametrize("kind", [("beam2d", {}), ("beam3d", {"law": "neo-hookean"}),
                                  ("beam3d", {"poisson_fix": True})], ids=str)
def test_kelvin_voigt_matmul_kernels_equal_the_einsum_formulas(kind):
    """Damping force, matrix and stiffness (matmul kernels) against the explicit einsum forms
    with the 4th-order viscosity tensor 𝒞_v = η_vol I⊗I + η_dev (δ_IK δ_JL + δ_IL δ_JK)."""
    el, l, e0, _ = make((kind[0], Continuum, kind[1]), True, n=3)
    eta_v, eta_d = 3e3, 7e2
    model = Continuum(el, l, e0, MAT, el.section, damping=(eta_v, eta_d), **kind[1])
    rng = np.random.default_rng(6)
    e, ed = e0 + 0.02 * rng.normal(size=e0.shape), rng.normal(size=e0.shape)
    d, n = el.dim, el.n_coords
    D, wt, _ = model.sets[0]  # damping acts on the main point set only
    F = np.einsum("eki,eqIk->eqiI", e.reshape(3, -1, d), D)
    Fd = np.einsum("eki,eqIk->eqiI", ed.reshape(3, -1, d), D)
    Ed = 0.5 * (np.einsum("eqiI,eqiJ->eqIJ", F, Fd) + np.einsum("eqiI,eqiJ->eqIJ", Fd, F))
    I = np.eye(d)
    Sv = eta_v * np.einsum("eqKK,IJ->eqIJ", Ed, I) + 2 * eta_d * Ed
    Cv = eta_v * np.einsum("IJ,KL->IJKL", I, I) + eta_d * (
        np.einsum("IK,JL->IJKL", I, I) + np.einsum("IL,JK->IJKL", I, I))

    def pair(F1, F2):
        K = np.einsum("eq,eqiI,eqJk,IJKL,eqjK,eqLl->ekilj", wt, F1, D, Cv, F2, D)
        return K.reshape(3, n, n)

    Qd = -np.einsum("eq,eqiI,eqIJ,eqJk->eki", wt, F, Sv, D).reshape(3, -1)
    geo = np.einsum("eq,eqIk,eqIJ,eqJl,ij->ekilj", wt, D, Sv, D, I).reshape(3, n, n)
    Cd, Kd = pair(F, F), geo + pair(F, Fd)
    for got, ref in ((model.damping_forces(e, ed), Qd), (model.damping_matrix(e), Cd),
                     (model.damping_stiffness(e, ed), Kd)):
        np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-11 * np.abs(ref).max())


@pytest.mark.parametrize("kind", ["beam2d", "beam3d"])
def test_elastic_line_matmul_hessian_equals_the_einsum_form(kind):
    """K = ∫ Gᵀ [Pvᵀ C Pv + Σ τ_s P_s ⊗ I] G dx (Eq. 5.4–5.12) against the einsum expression."""
    from solver.forces.base import contract_tangent

    el, l, e0, model = make((kind, ElasticLine, {}), True, n=3)
    e = e0 + 0.02 * np.random.default_rng(5).normal(size=e0.shape)
    v = np.einsum("eqak,eki->eqai", model.G, e.reshape(3, -1, el.dim))
    Pv = np.einsum("sab,eqbi->eqsai", model.P, v)
    sigma = 0.5 * np.einsum("eqai,eqsai->eqs", v, Pv)
    tau = (sigma - model.sigma0) @ model.C
    H = np.einsum("eqsai,st,eqtbj->eqaibj", Pv, model.C, Pv)
    H += np.einsum("eqs,sab,ij->eqaibj", tau, model.P, np.eye(el.dim))
    K = contract_tangent(model.G, H, model.w)
    np.testing.assert_allclose(model.tangent(e), K, rtol=1e-12, atol=1e-12 * np.abs(K).max())


@pytest.mark.parametrize("El", [Beam2D, Beam3D])
def test_neo_hookean_refuses_an_inverted_element_as_a_divergence(El):
    # mirroring the section gradient r_y turns det F negative while C = FᵀF (all the law sees)
    # stays that of the reference: only det F can tell, and it must stop the step, not pass
    from solver.errors import DivergenceError

    el = El(section=SEC)
    l, e0 = curved(el, 2)
    nh = Material(E=MAT.E, nu=MAT.nu, mu_nh=MAT.G, k_nh=MAT.lam + MAT.G)
    model = Continuum(el, l, e0, nh, law="neo-hookean")
    d, nk = el.dim, len(el.node_kinds)
    flipped = e0.reshape(e0.shape[0], el.n_nodes, nk, d).copy()
    flipped[:, :, el.node_kinds.index("r_y"), :] *= -1
    flipped = flipped.reshape(e0.shape)
    for method in (model.forces, model.tangent):
        with pytest.raises(DivergenceError, match="inverted element"):
            method(flipped)
    assert np.abs(model.forces(e0)).max() < 1e-6 * MAT.E * SEC.area  # the reference is stress-free
