"""AncfModel: constant reduced mass, forces = −∂(U + V_g)/∂q, sparse tangents vs finite
differences, linear cantilever through the model, nonlinear statics with reactions, prescribed
motion."""

from __future__ import annotations

import numpy as np
import pytest

from solver.constraints import Joint
from solver.elements import Beam2D, Cable2D, Cable3D, Section
from solver.errors import SolverError
from solver.forces import Material
from solver.mesh import Mesh
from solver.model import AncfModel, DistributedLoad, PointLoad, PrescribedMotion

SEC = Section.rectangle(0.02, 0.01)
MAT = Material(E=2.0e9, nu=0.3, rho=1000.0)


def clamped(El, n=4, L=2.0):
    mesh = Mesh.straight(El(section=SEC), L, n)
    return mesh.with_joints([Joint("prescribed", nodes=(0,))])


def test_reduced_mass_is_constant_and_exact():
    mesh = Mesh.straight(Cable3D(section=SEC), 1.5, 3)
    model = AncfModel(mesh, "cable-eb", MAT)
    ut = np.zeros(mesh.n_coordinates)
    ut[0::6] = 1.0  # rigid translation along x of every position vector
    assert ut @ (model.M @ ut) == pytest.approx(MAT.rho * SEC.area * 1.5, rel=1e-13)
    assert model.kinetic(2.0 * ut) == pytest.approx(0.5 * MAT.rho * SEC.area * 1.5 * 4.0, rel=1e-13)
    cm = clamped(Cable3D, 3, 1.5)
    cmodel = AncfModel(cm, "cable-eb", MAT)
    B = cm.constraints.B
    np.testing.assert_allclose(cmodel.M.toarray(), (B.T @ cm.mass_matrix(MAT.rho) @ B).toarray())
    L = cmodel.cholesky()
    np.testing.assert_allclose(L @ L.T, cmodel.M.toarray(), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("El,model", [(Cable2D, "cable-eb"), (Cable3D, "simplified-eb"),
                                      (Beam2D, "continuum"), (Beam2D, "elastic-line")])
def test_forces_are_minus_potential_gradient_and_tangent_fd(El, model):
    mesh = clamped(El, 3, 1.0)
    g = [0.0, -9.81] if El.dim == 2 else [0.0, 0.0, -9.81]
    m = AncfModel(mesh, model, MAT, gravity=g)
    rng = np.random.default_rng(0)
    q = mesh.q0 + 1e-3 * rng.normal(size=m.n)
    v = np.zeros(m.n)
    Q = m.forces(0.0, q, v)
    K = m.tangent(0.0, q, v)[0].toarray()
    h = 1e-7
    fdQ, fdK = np.zeros(m.n), np.zeros((m.n, m.n))
    for j in range(m.n):
        dq = np.zeros(m.n)
        dq[j] = h
        fdQ[j] = -(m.potential(q + dq) - m.potential(q - dq)) / (2 * h)
        fdK[:, j] = -(m.forces(0.0, q + dq, v) - m.forces(0.0, q - dq, v)) / (2 * h)
    assert np.abs(Q - fdQ).max() < 1e-6 * np.abs(Q).max()
    assert np.abs(K - fdK).max() < 1e-6 * np.abs(K).max()


def test_damping_tangents_fd():
    mesh = clamped(Beam2D, 2, 1.0)
    m = AncfModel(mesh, "elastic-line", MAT, damping=0.01)
    rng = np.random.default_rng(1)
    q, v = mesh.q0 + 1e-3 * rng.normal(size=m.n), rng.normal(size=m.n)
    K, C = (x.toarray() for x in m.tangent(0.0, q, v))
    h = 1e-7
    fdK, fdC = np.zeros_like(K), np.zeros_like(C)
    for j in range(m.n):
        d = np.zeros(m.n)
        d[j] = h
        fdK[:, j] = -(m.forces(0.0, q + d, v) - m.forces(0.0, q - d, v)) / (2 * h)
        fdC[:, j] = -(m.forces(0.0, q, v + d) - m.forces(0.0, q, v - d)) / (2 * h)
    assert np.abs(K - fdK).max() < 1e-6 * np.abs(K).max()
    assert np.abs(C - fdC).max() < 1e-6 * np.abs(C).max()


@pytest.mark.parametrize("El", [Cable2D, Cable3D])
def test_linear_cantilever_through_model(El):
    mesh, P, L = clamped(El, 4, 2.0), 3.0, 2.0
    load = PointLoad(3, (0.5, 0, 0), (0.0, P) + (0.0,) * (El.dim - 2))
    m = AncfModel(mesh, "cable-eb", MAT, loads=[load])
    q0, v = mesh.q0, np.zeros(mesh.n_dof)
    u = np.linalg.solve(m.tangent(0.0, q0, v)[0].toarray(), m.forces(0.0, q0, v))
    tip = mesh.constraints.masters.tolist().index(4 * 2 * El.dim + 1)
    assert u[tip] == pytest.approx(P * L**3 / (3 * MAT.E * SEC.iz), rel=1e-6)


def test_nonlinear_statics_reactions_balance_the_load():
    # Newton on Q̄(q) = 0 for a moderate tip load and a distributed load; the loads transmitted to
    # the clamp balance them: Σ F_y = P + wL, moment about the root = P·x_tip + ∫ w x dx.
    mesh, L = clamped(Cable2D, 6, 1.0), 1.0
    P, w = 20.0, -15.0
    m = AncfModel(mesh, "cable-eb", MAT,
                  loads=[PointLoad(5, (L / 6, 0, 0), (0.0, P)), DistributedLoad((0.0, w))])
    q, v = mesh.q0.copy(), np.zeros(mesh.n_dof)
    for _ in range(30):
        r = m.forces(1.0, q, v)
        if np.abs(r).max() < 1e-9:
            break
        q += np.linalg.solve(m.tangent(1.0, q, v)[0].toarray(), r)
    assert np.abs(m.forces(1.0, q, v)).max() < 1e-9
    idx, R = m.reactions(1.0, q, v)
    np.testing.assert_array_equal(idx, [0, 1, 2, 3])
    # The clamp coordinates carry the load (Q there = what the support must resist).
    assert R[1] == pytest.approx(P + w * L, rel=1e-9)
    assert R[0] == pytest.approx(0.0, abs=1e-9 * abs(P))
    # Moment about the root (r0 = 0): the gradient force R_rx acts through r_x × R_rx, and it
    # balances ∫ r × q dx + r_tip × P evaluated on the deformed centre line (Gauss, 5 points).
    e, _ = m.coordinates(1.0, q)
    el = mesh.element
    xi, wq = np.polynomial.legendre.leggauss(5)
    x = np.zeros((5, 3))
    x[:, 0] = 0.5 * (xi + 1) * L / 6
    S = el.shape(x, mesh.sizes)  # (n_el, 5, 4)
    r = np.einsum("eqk,eki->eqi", S, e[mesh.dof_map].reshape(6, 4, 2))
    int_x = np.sum(0.5 * wq * L / 6 * r[:, :, 0])
    tip = e[mesh.dof_map[5]].reshape(4, 2)[2]
    moment = tip[0] * P + w * int_x
    rx0 = e[2:4]
    assert rx0[0] * R[3] - rx0[1] * R[2] == pytest.approx(moment, rel=1e-9)
    assert abs(tip[1]) > 1e-3  # genuinely (geometrically nonlinear) deflected


def test_prescribed_motion_enters_as_minus_M_bddot():
    # A free cable whose first node follows x(t) = A sin(ωt), the rest carried rigidly along: the
    # elastic forces vanish, so Q̄ = −Bᵀ M b̈ with b̈ nonzero only at the prescribed coordinate.
    A, om, t = 0.1, 3.0, 0.4
    mesh = Mesh.straight(Cable2D(section=SEC), 1.0, 3).with_joints(
        [Joint("prescribed", nodes=(0,), kinds=("r",))])
    pm = PrescribedMotion((0, 1), lambda t: np.array([A * np.sin(om * t), 0.0]),
                          lambda t: np.array([A * om * np.cos(om * t), 0.0]),
                          lambda t: np.array([-A * om**2 * np.sin(om * t), 0.0]))
    m = AncfModel(mesh, "cable-eb", MAT, prescribed=[pm])
    masters = mesh.constraints.masters
    shift = np.zeros(mesh.n_coordinates)
    shift[0::4] = A * np.sin(om * t)
    q = (mesh.e0 + shift)[masters]
    e, _ = m.coordinates(t, q)
    np.testing.assert_allclose(e, mesh.e0 + shift, atol=1e-15)
    v = np.zeros(mesh.n_coordinates)
    v[0::4] = A * om * np.cos(om * t)
    Q = m.forces(t, q, v[masters])
    expected = -(mesh.mass_matrix(MAT.rho)[:, 0].toarray()[:, 0] * (-A * om**2 * np.sin(om * t)))
    scale = np.abs(expected).max()
    np.testing.assert_allclose(Q, expected[masters], atol=1e-8 * scale)
    # Finite-difference default for the time derivatives gives the same to O(h²).
    m2 = AncfModel(mesh, "cable-eb", MAT, prescribed=[PrescribedMotion((0, 1), pm.position)])
    np.testing.assert_allclose(m2.forces(t, q, v[masters]), Q, atol=1e-6 * scale)


def test_model_input_errors():
    mesh = clamped(Cable2D, 2, 1.0)
    with pytest.raises(SolverError, match="unknown force model 'nope'"):
        AncfModel(mesh, "nope", MAT)
    with pytest.raises(SolverError, match="not eliminated by a 'prescribed' joint"):
        AncfModel(mesh, "cable-eb", MAT, prescribed=[PrescribedMotion((8,), lambda t: [0.0])])
    with pytest.raises(SolverError, match=r"SimplifiedEB does not take \['damping'\]"):
        AncfModel(mesh, "simplified-eb", MAT, damping=(1.0, 1.0))
    with pytest.raises(SolverError, match=r"CableEB does not take \['rule'\]"):
        AncfModel(mesh, "cable-eb", MAT, options={"rule": "422"})
    with pytest.raises(SolverError, match="PointLoad: element 5"):
        AncfModel(mesh, "cable-eb", MAT, loads=[PointLoad(5, (0, 0, 0), (1.0, 0.0))])


@pytest.mark.parametrize("model,tol", [("cable-eb", 1e-4), ("simplified-eb", 1e-4)])
def test_large_deflection_cantilever_matches_elastica(model, tol):
    # Dead tip load k = PL²/EI = 3 on a slender cable (EA/(EI/L²) = 4.8e5, axial strain ~ 6e-6):
    # inextensible elastica (Mattiasson 1981 / ancf-reference §4.1) u/L = 0.25442, w/L = 0.60325.
    L, n, sec = 2.0, 16, Section.rectangle(0.01, 0.01)
    mat = Material(E=2.07e11, rho=7800.0)
    P = 3.0 * mat.E * sec.iz / L**2
    mesh = Mesh.straight(Cable2D(section=sec), L, n).with_joints([Joint("prescribed", nodes=(0,))])
    m = AncfModel(mesh, model, mat, loads=[PointLoad(n - 1, (L / n, 0, 0), (0.0, -P), scale=float)])
    q, v = mesh.q0.copy(), np.zeros(mesh.n_dof)
    for lam in np.linspace(0.1, 1.0, 10):  # load stepping with full Newton
        for _ in range(30):
            r = m.forces(lam, q, v)
            if np.abs(r).max() < 1e-8 * P:
                break
            q += np.linalg.solve(m.tangent(lam, q, v)[0].toarray(), r)
        assert np.abs(m.forces(lam, q, v)).max() < 1e-8 * P
    e, _ = m.coordinates(1.0, q)
    tip = e[mesh.dof_map[-1]].reshape(4, 2)[2]
    assert (L - tip[0]) / L == pytest.approx(0.25442, abs=tol)
    assert -tip[1] / L == pytest.approx(0.60325, abs=tol)


@pytest.mark.parametrize("model,ref", [
    ("simplified-eb", [(1.17896, -0.19620), (0.84266, -0.78333)]),
    ("cable-eb", [(1.17903, -0.19614), (0.84332, -0.78283)]),
])
def test_berzeri_flexible_pendulum_through_hht(model, ref):
    # Berzeri–Shabana pendulum (L = 1.2 m, A = 0.0018 m², I = 1.215e-8 m⁴, ρ = 5540, E = 0.7 MPa),
    # pinned, released horizontally; tip (x, y) at t = 0.2, 0.4 s from ancf-reference §4.6
    # (independent DOP853 code, 16 elements; Berzeri resp. Green strain + exact curvature).
    from solver.simulate import simulate

    sec = Section(area=0.0018, iz=1.215e-8, iy=1.215e-8)
    mesh = Mesh.straight(Cable2D(section=sec), 1.2, 16).with_joints(
        [Joint("prescribed", nodes=(0,), kinds=("r",))])
    m = AncfModel(mesh, model, Material(E=0.7e6, rho=5540.0), gravity=[0.0, -9.81])
    res = simulate(m, (0.0, 0.4), mesh.q0, method="hht", output_times=[0.2, 0.4], h=2e-3)
    assert res.success
    for q, (x, y) in zip(res.q, ref, strict=True):
        tip = m.coordinates(0.0, q)[0][-4:-2]
        assert np.abs(tip - [x, y]).max() < 5e-4  # m; HHT h = 2 ms vs the converged reference


def test_l_frame_rigid_corner_linear():
    # Column L1 clamped at its base, arm L2 rigidly joined (mesh gradient-transformation joint),
    # load P at the arm tip parallel to the column (ancf-reference §4.8):
    # δ_∥ = PL2³/3EI + PL2²L1/EI + PL1/EA, δ_⊥ = PL2L1²/2EI. The cable corner joint
    # r_x,j = A r_x,i also ties the two axial stretches at the corner, which costs ~1e-6 here.
    L1, L2, P = 1.0, 0.7, 5.0
    mesh = Mesh.polyline(Cable2D(section=SEC), np.array([[0.0, 0.0], [0.0, L1], [L2, L1]]), 2,
                         corner="rigid").with_joints([Joint("prescribed", nodes=(0,))])
    m = AncfModel(mesh, "cable-eb", MAT,
                  loads=[PointLoad(mesh.n_elements - 1, (L2 / 2, 0, 0), (0.0, -P))])
    q, v = mesh.q0, np.zeros(mesh.n_dof)
    u = np.linalg.solve(m.tangent(0.0, q, v)[0].toarray(), m.forces(0.0, q, v))
    d = m.coordinates(0.0, q + u)[0] - mesh.e0
    tip = d[mesh.dof_map[-1]].reshape(4, 2)[2]
    EI, EA = MAT.E * SEC.iz, MAT.E * SEC.area
    assert -tip[1] == pytest.approx(P * L2**3 / (3 * EI) + P * L2**2 * L1 / EI + P * L1 / EA,
                                    rel=1e-5)
    assert tip[0] == pytest.approx(P * L2 * L1**2 / (2 * EI), rel=1e-5)


@pytest.mark.parametrize("model,order", [("continuum", 2), ("elastic-line", 4)])
def test_shear_deformable_cantilever_convergence(model, order):
    # Nachbagauer/ancf-reference §4.3 beam (L = 2, h = 0.5, w = 0.1, F = 62500 N), ν = 0:
    # continuum mechanics converges to Timoshenko with k_s = 1, FL³/3EI + FL/GA, at O(h²) (r_y
    # linear in x); the elastic line measures bending on the centre line (κ = r_y·r0_xx), so shear
    # does not add to the deflection and it converges to Euler–Bernoulli FL³/3EI at O(h⁴).
    sec, mat, L, F = Section.rectangle(0.1, 0.5), Material(E=2.07e11, nu=0.0), 2.0, 62500.0
    EI, GA = mat.E * sec.iz, mat.G * sec.area
    exact = F * L**3 / (3 * EI) + (F * L / GA if model == "continuum" else 0.0)
    errs = []
    for n in (2, 4, 8):
        mesh = Mesh.straight(Beam2D(section=sec), L, n)
        mesh = mesh.with_joints([Joint("prescribed", nodes=(0,))])
        m = AncfModel(mesh, model, mat, loads=[PointLoad(n - 1, (L / n, 0, 0), (0.0, F))])
        q, v = mesh.q0, np.zeros(mesh.n_dof)
        u = np.linalg.solve(m.tangent(0.0, q, v)[0].toarray(), m.forces(0.0, q, v))
        tip = (m.coordinates(0.0, q + u)[0] - mesh.e0)[mesh.dof_map[-1]].reshape(2, 3, 2)[1, 0, 1]
        errs.append(abs(tip / exact - 1))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - order) < 0.5), rates
    assert errs[-1] < (5e-3 if order == 2 else 2e-4)


def _textbook(m, t, q, v):
    """Q̄ and K̄, C̄ from the definitions: Bᵀ(Σ Q_e + Q_ext − M b̈) and Bᵀ (Σ K_e) B (COO sums)."""
    mesh, B = m.mesh, m.mesh.constraints.B
    b, bd, bdd = m.prescribed_state(t)
    e, ed = B @ q + b, B @ v + bd
    ee, eed = e[mesh.dof_map], ed[mesh.dof_map]
    Qe, Ke = m.elastic.forces(ee), m.elastic.tangent(ee)
    Ce = np.zeros_like(Ke)
    if m.damped:
        Qe = Qe + m.elastic.damping_forces(ee, eed)
        Ke = Ke + m.elastic.damping_stiffness(ee, eed)
        Ce = m.elastic.damping_matrix(ee)
    Q = mesh.assemble_vector(Qe) + m.external_forces(t) - mesh.mass_matrix(MAT.rho) @ bdd
    K = (B.T @ mesh.assemble_matrix(Ke) @ B).toarray()
    return B.T @ Q, K, (B.T @ mesh.assemble_matrix(Ce) @ B).toarray()


def _fast_cases():
    sec = Section.rectangle(0.02, 0.01)
    kinked = np.array([[0.0, 0.0], [0.6, 0.1], [0.9, 0.7]])
    rigid = Mesh.polyline(Cable2D(section=sec), kinked, 2, joint="rigid")
    rigid = rigid.with_joints([Joint("prescribed", nodes=(0,), kinds=("r",))])
    chain = Mesh.straight(Beam2D(sec), 1.0, 3, joint="pin")
    chain = chain.with_joints([Joint("prescribed", (0,), kinds=("r",))])
    base = PrescribedMotion((0, 1), lambda t: np.array([0.1 * np.sin(3 * t), 0.02 * t]))
    return [
        ("rigid corners (coupled B)", rigid, "cable-eb", {"damping": (1e3, 1e2)}, ()),
        ("pins + moving base", chain, "continuum", {"damping": (1e3, 2e3)}, (base,)),
        ("selection + loads", clamped(Cable2D, 3), "simplified-eb",
         {"loads": [PointLoad(2, (0.3, 0, 0), (1.0, -2.0), scale=lambda t: 2 * t)]}, ()),
    ]


@pytest.mark.parametrize("name,mesh,model,kw,prescribed", _fast_cases(),
                         ids=[c[0] for c in _fast_cases()])
def test_precomputed_maps_reproduce_the_textbook_assembly(name, mesh, model, kw, prescribed):
    m = AncfModel(mesh, model, MAT, gravity=[0.0, -9.81], prescribed=prescribed, **kw)
    if name.startswith("rigid"):  # the fast path must also handle B rows with couplings
        assert not m._gather.select
    else:
        assert m._gather.select
    rng = np.random.default_rng(3)
    q, v, t = m.mesh.q0 + 1e-3 * rng.normal(size=m.n), 0.1 * rng.normal(size=m.n), 0.7
    Q_ref, K_ref, C_ref = _textbook(m, t, q, v)
    K, C = m.tangent(t, q, v)
    np.testing.assert_allclose(m.forces(t, q, v), Q_ref, rtol=1e-12, atol=1e-12 * abs(Q_ref).max())
    np.testing.assert_allclose(K.toarray(), K_ref, rtol=1e-12, atol=1e-12 * abs(K_ref).max())
    np.testing.assert_allclose(C.toarray(), C_ref, atol=1e-12 * max(abs(C_ref).max(), 1.0))
    assert K.shape == C.shape == (m.n, m.n)
    # the dense Newton path's hook: the same sums in the same order, so equal to the last bit
    Kd, Cd = m.dense_tangent(t, q, v)
    assert isinstance(Kd, np.ndarray) and Kd.shape == (m.n, m.n)
    np.testing.assert_array_equal(Kd, K.toarray())
    np.testing.assert_array_equal(Cd if isinstance(Cd, np.ndarray) else Cd.toarray(), C.toarray())


def test_dense_tangent_keeps_the_tangent_terms_of_point_moments():
    """LoadedModel adds the moment's configuration-dependent tangent: the dense hook has it too
    (checked against central differences of the forces)."""
    from solver.forces.loads import PointMoment
    from solver.model import LoadedModel

    m = LoadedModel(clamped(Cable2D, 3), "cable-eb", MAT, moments=[PointMoment(2, 0.5, [3.0])])
    rng = np.random.default_rng(5)
    q, v = m.mesh.q0 + 1e-2 * rng.normal(size=m.n), np.zeros(m.n)
    Kd, _ = m.dense_tangent(0.0, q, v)
    eps, fd = 1e-6, np.zeros((m.n, m.n))
    for j in range(m.n):
        dq = np.zeros(m.n)
        dq[j] = eps
        fd[:, j] = -(m.forces(0.0, q + dq, v) - m.forces(0.0, q - dq, v)) / (2 * eps)
    np.testing.assert_allclose(Kd, fd, atol=1e-6 * abs(fd).max())
    Km = Kd - m._project.dense(m._element_tangents(0.0, q, v)[0])
    assert abs(Km).max() > 1e-3  # the moment's own tangent is in it, not only the elastic one


def test_scatter_add_sums_like_bincount():
    from solver.model import scatter_add

    rng = np.random.default_rng(2)
    pos, x, wt = rng.integers(0, 7, size=50), rng.normal(size=50), rng.normal(size=50)
    add = rng.normal(size=7)
    for unit in (True, False):
        out = np.zeros(7)
        scatter_add(out, pos, x, wt, unit, np.zeros(0))
        summed = np.bincount(pos, x if unit else x * wt, minlength=7)
        np.testing.assert_array_equal(out, summed)
        out = np.zeros(7)
        scatter_add(out, pos, x, wt, unit, add)  # the external forces after the sums
        np.testing.assert_array_equal(out, summed + add)


def test_gather_add_equals_the_numpy_expression():
    from solver.model import gather_add

    rng = np.random.default_rng(3)
    x, idx = rng.normal(size=9), rng.integers(0, 9, size=20)
    val, add = rng.normal(size=20), rng.normal(size=20)
    for unit in (True, False):
        out = np.empty(20)
        gather_add(out, x, idx, val, unit, add)
        np.testing.assert_array_equal(out, (x[idx] if unit else x[idx] * val) + add)


def test_tangents_do_not_share_their_sparsity_pattern():
    """Pruning one returned tangent in place must not change the next one."""
    m = AncfModel(clamped(Cable2D, 3), "cable-eb", MAT)
    q, v = m.mesh.q0, np.zeros(m.n)
    K1 = m.tangent(0.0, q, v)[0]
    ref = K1.toarray()
    K1.data[:] = 0.0
    K1.eliminate_zeros()
    np.testing.assert_array_equal(m.tangent(0.0, q, v)[0].toarray(), ref)


def test_energies_of_a_falling_cantilever_under_a_tip_load():
    """``LoadedModel.energies``: ½ ėᵀMė, the strain energy and the potential −Q_gᵀe − F·r_tip of
    gravity and the ramped dead load, each against its definition (the load by the tip
    position, not the load vector)."""
    from solver.model import LoadedModel

    mesh = clamped(Cable2D, 3)
    g, F = np.array([0.0, -9.81]), np.array([0.0, -50.0])
    tip = PointLoad(2, (float(mesh.sizes[2]), 0.0), F, scale=lambda t: 0.5 * t)
    m = LoadedModel(mesh, "cable-eb", MAT, gravity=g, loads=[tip], gravity_scale=lambda t: 2 * t)
    rng = np.random.default_rng(4)
    q, v, t = m.mesh.q0 + 1e-2 * rng.normal(size=m.n), rng.normal(size=m.n), 0.8
    kinetic, elastic, potential = m.energies(t, q, v)
    e, ed = m.coordinates(t, q, v)
    assert kinetic == pytest.approx(0.5 * ed @ (m.M_full.toarray() @ ed), rel=1e-13)
    assert elastic == pytest.approx(m.strain_energy(q, t), rel=1e-13) and elastic > 0
    r_tip = e[m.dof_map[2]].reshape(-1, 2)[2]  # Cable2D node 2 of the element: r at its end
    expected = 2 * t * float(-m.Q_gravity @ e) - 0.5 * t * float(F @ r_tip)
    assert potential == pytest.approx(expected, rel=1e-12)
