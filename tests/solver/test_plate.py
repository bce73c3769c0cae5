"""Thin ANCF plate forces (Kirchhoff–Love exact and simplified), loads and edge supports against
plate theory: Navier's series and Timoshenko's tables for the square plate, the beam and the
elastica for a plate strip, the natural frequencies of a simply supported plate, central
differences for the analytic tangents, rigid-motion invariance and the constant mass matrix."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg as spla
from scipy.spatial.transform import Rotation

from solver.elements import FullPlate, Plate
from solver.errors import SolverError
from solver.forces import FORCE_MODELS, Material, PlateKL, SimplifiedPlate
from solver.forces.plate_loads import EdgeLoad, FollowerPressure, Pressure, SurfaceLoad
from solver.integrators.static import StaticLoadStepping
from solver.mesh import Mesh
from solver.model import AncfModel, LoadedModel
from solver.plate_edges import edge_nodes, edge_supports, rectangle_supports
from solver.simulate import simulate
from tests.references.elastica import extensible_elastica
from tests.references.plates import (
    CLAMPED_SQUARE_CENTRE,
    flexural_rigidity,
    follower_cantilever,
    navier_centre,
    ss_frequency,
)

A, H, E, NU, RHO = 1.0, 0.01, 2.0e11, 0.3, 7800.0
D = flexural_rigidity(E, H, NU)
MAT = Material(E=E, nu=NU, rho=RHO)
MODELS = ("plate-kl", "simplified-plate")
FORCE_MODELS_BY_ELEMENT = {"plate": "plate-kl", "fullplate": "plate-director"}
def square(n: int, support: str) -> Mesh:
    m = Mesh.rectangle(Plate(thickness=H), A, A, n, n)
    return m.with_joints(rectangle_supports(m, support))


def node_at(mesh: Mesh, x: float, y: float) -> int:
    r = mesh.nodes[:, 0]
    return int(np.flatnonzero((np.abs(r[:, 0] - x) < 1e-12) & (np.abs(r[:, 1] - y) < 1e-12))[0])


def linear_solution(model: AncfModel, t: float = 1.0) -> np.ndarray:
    """Mesh coordinates of the small-deflection solution ``K̄(q0) Δq = Q̄(t, q0)``."""
    q0 = model.mesh.q0
    v = np.zeros_like(q0)
    K, _ = model.tangent(t, q0, v)
    dq = spla.spsolve(K.tocsc(), model.forces(t, q0, v))
    return model.coordinates(t, q0 + dq)[0]


def centre_deflection(model_name: str, n: int, support: str) -> float:
    mesh = square(n, support)
    e = linear_solution(AncfModel(mesh, model_name, MAT, loads=[Pressure(1.0)]))
    return e.reshape(mesh.nodes.shape)[node_at(mesh, A / 2, A / 2), 0, 2] / (A**4 / D)


def test_force_models_are_registered():
    assert FORCE_MODELS["plate-kl"] is PlateKL
    assert FORCE_MODELS["simplified-plate"] is SimplifiedPlate


@pytest.mark.parametrize("model_name", MODELS)
def test_simply_supported_square_plate_converges_to_navier_at_order_four(model_name):
    ref = navier_centre()
    assert ref == pytest.approx(0.00406, abs=5e-6)  # Timoshenko's table
    ns = np.array([2, 4, 8])
    w = np.array([centre_deflection(model_name, n, "simply") for n in ns])
    err = np.abs(w - ref) / ref
    order = np.polyfit(np.log(1.0 / ns), np.log(err), 1)[0]  # err ∝ h^order
    print(f"{model_name} simply supported: errors {err}, observed order {order:.2f}")
    assert abs(w[-1] / 0.00406 - 1) < 0.01 and err[-1] < 1e-4
    assert order > 3.5  # Bogner–Fox–Schmit bicubic element: O(h⁴) for the deflection


@pytest.mark.parametrize("model_name", MODELS)
def test_clamped_square_plate_matches_the_table(model_name):
    ns = np.array([2, 4, 8])
    w = np.array([centre_deflection(model_name, n, "clamped") for n in ns])
    err = np.abs(w - CLAMPED_SQUARE_CENTRE) / CLAMPED_SQUARE_CENTRE
    order = np.polyfit(np.log(ns), -np.log(err), 1)[0]
    print(f"{model_name} clamped: errors {err}, observed order {order:.2f}")
    assert abs(w[-1] / 0.00126 - 1) < 0.01 and err[-1] < 2e-4
    assert order > 2.0 and err[-1] < err[1] < err[0]


def test_nonlinear_model_agrees_with_the_linear_one_for_a_small_load():
    # w/h = 4e-4: membrane stiffening ~ (w/h)² is far below the compared digits
    mesh = square(4, "simply")
    model = AncfModel(mesh, "plate-kl", MAT, loads=[Pressure(1.0, scale=lambda t: t)])
    res = simulate(model, (0.0, 1.0), mesh.q0, None, method=StaticLoadStepping,
                   output_times=[1.0], h=1.0)
    assert res.success, res.message
    e = model.coordinates(1.0, res.q[-1])[0].reshape(mesh.nodes.shape)
    e_lin = linear_solution(model).reshape(mesh.nodes.shape)
    c = node_at(mesh, A / 2, A / 2)
    assert e[c, 0, 2] == pytest.approx(e_lin[c, 0, 2], rel=1e-6)


def strip(n: int, model_name: str, P: float, b: float = 0.1, L: float = 1.0):
    """Cantilevered plate strip L × b (ν = 0), clamped at x = 0, tip line load P/b along −z."""
    mat = Material(E=E, nu=0.0, rho=RHO)
    m = Mesh.rectangle(Plate(thickness=H), L, b, n, 1)
    m = m.with_joints(edge_supports(m, [(edge_nodes(m, 0, 0.0), "r_y", "clamped")]))
    load = EdgeLoad((0.0, 0.0, -P / b), ((n - 1, 1),), scale=lambda t: t)
    return m, AncfModel(m, model_name, mat, loads=[load])


def tip(mesh: Mesh, e: np.ndarray, L: float = 1.0) -> np.ndarray:
    x = e.reshape(mesh.nodes.shape)[[node_at(mesh, L, 0.0), node_at(mesh, L, 0.1)], 0]
    return x.mean(axis=0) - np.array([L, 0.05, 0.0])


@pytest.mark.parametrize("model_name", MODELS)
def test_plate_strip_cantilever_matches_the_beam(model_name):
    b, P = 0.1, 1.0
    EI = E * b * H**3 / 12
    mesh, model = strip(4, model_name, P)
    w = tip(mesh, linear_solution(model))[2]
    assert w == pytest.approx(-P / (3 * EI), rel=1e-9)  # cubic Hermite: exact for a tip load


@pytest.mark.parametrize("model_name", MODELS)
def test_plate_strip_large_deflection_matches_the_elastica(model_name):
    # large rotation at small strain: also inside the simplified model's range
    b, L = 0.1, 1.0
    EI, EA = E * b * H**3 / 12, E * b * H
    P = 3.0 * EI / L**2  # PL²/EI = 3: tip rotation ≈ 70°
    mesh, model = strip(8, model_name, P)
    res = simulate(model, (0.0, 1.0), mesh.q0, None, method=StaticLoadStepping,
                   output_times=[1.0], h=0.25)
    assert res.success, res.message
    u = tip(mesh, model.coordinates(1.0, res.q[-1])[0])
    ref = extensible_elastica(L, EA, EI, P).displacement  # (x, y) with the force along −y
    print(model_name, "strip tip", u, "elastica", ref)
    assert u[1] == pytest.approx(0.0, abs=1e-12)
    assert np.abs(u[[0, 2]] - ref).max() < 5e-4 * L


@pytest.mark.parametrize("model_name", MODELS)
def test_simply_supported_plate_frequencies(model_name):
    mesh = square(6, "simply")
    model = AncfModel(mesh, model_name, MAT)
    q0 = mesh.q0
    K = model.tangent(0.0, q0, np.zeros_like(q0))[0].toarray()
    M = model.M.toarray()
    # flat plate, linearised: bending (z components) decouples from the in-plane motion, so the
    # eigenproblem splits; the bending block is a third of the size (and of BLAS threads' cost)
    B = model.B.tocsc()
    z = np.array([np.all(B.indices[B.indptr[j]:B.indptr[j + 1]] % 3 == 2)
                  for j in range(B.shape[1])])
    assert np.abs(K[np.ix_(z, ~z)]).max() < 1e-12 * np.abs(K).max()
    assert np.abs(M[np.ix_(z, ~z)]).max() == 0.0
    w2 = scipy.linalg.eigh(K[np.ix_(z, z)], M[np.ix_(z, z)], eigvals_only=True,
                           subset_by_index=[0, 3])
    omega = np.sqrt(w2)
    ref = np.array([ss_frequency(m, n, A, A, D, RHO * H) for m, n in ((1, 1), (1, 2), (2, 1),
                                                                       (2, 2))])
    print(model_name, "ω/ω_mn − 1:", omega / ref - 1)
    assert np.abs(omega / ref - 1).max() < 1e-2


def curved_reference(n: int = 2) -> tuple[Mesh, np.ndarray]:
    """A doubly curved reference that is not parameterised by arc length: X = 1.3 x, Y = y,
    z = 0.2 (X² − 0.5 Y²) over x ∈ [0, 1], y ∈ [0, 0.8] (exactly bicubic in x, y)."""
    m = Mesh.rectangle(Plate(thickness=H), 1.0, 0.8, n, n)
    nodes = np.array(m.nodes)
    x, y = nodes[:, 0, 0].copy(), nodes[:, 0, 1].copy()
    nodes[:, 0] = np.stack([1.3 * x, y, 0.2 * (1.69 * x * x - 0.5 * y * y)], 1)
    nodes[:, 1] = np.stack([1.3 + 0 * x, 0 * x, 0.676 * x], 1)  # r_x
    nodes[:, 2] = np.stack([0 * x, 1 + 0 * x, -0.2 * y], 1)  # r_y (r_xy = 0)
    return Mesh(m.element, nodes, m.connectivity, m.sizes), nodes


@pytest.mark.parametrize("model_name", MODELS)
def test_tangent_matches_central_differences(model_name):
    rng = np.random.default_rng(3)
    if model_name == "plate-kl":
        mesh, _ = curved_reference()
    else:
        mesh = Mesh.rectangle(Plate(thickness=H), 1.0, 0.8, 2, 2)
    f = FORCE_MODELS[model_name](mesh.element, mesh.sizes, mesh.element_coordinates(),
                                 Material(E=1e3, nu=0.3))
    e = mesh.element_coordinates() + 0.05 * rng.standard_normal((4, 48))
    Q, K = f.forces(e), f.tangent(e)
    step = 1e-6
    Qfd, Kfd = np.zeros_like(Q), np.zeros_like(K)
    for k in range(48):
        dp, dm = e.copy(), e.copy()
        dp[:, k] += step
        dm[:, k] -= step
        Qfd[:, k] = -(f.energy(dp) - f.energy(dm)) / (2 * step)
        Kfd[:, :, k] = -(f.forces(dp) - f.forces(dm)) / (2 * step)
    assert np.abs(Q - Qfd).max() < 1e-8 * np.abs(Q).max()
    assert np.abs(K - Kfd).max() < 1e-8 * np.abs(K).max()
    assert np.abs(K - np.swapaxes(K, 1, 2)).max() < 1e-13 * np.abs(K).max()


@pytest.mark.parametrize("model_name", MODELS)
def test_rigid_motion_gives_zero_strain_and_force(model_name):
    if model_name == "plate-kl":
        mesh, _ = curved_reference()
    else:
        mesh = Mesh.rectangle(Plate(thickness=H), 1.0, 0.8, 2, 2)
    f = FORCE_MODELS[model_name](mesh.element, mesh.sizes, mesh.element_coordinates(), MAT)
    R = Rotation.from_rotvec([0.3, -1.1, 0.9]).as_matrix()
    e = mesh.element_coordinates(mesh.rigidly_moved(R, [1.0, -2.0, 3.0]))
    scale = E * H * np.abs(mesh.element_coordinates()).max()  # N, a membrane force unit
    assert np.abs(f.forces(e)).max() < 1e-13 * scale
    assert np.abs(f.energy(e)).max() < 1e-15 * E * H  # J, round-off of a 1 m² membrane energy
    if model_name == "plate-kl":
        eps, kap = f.strains(e)
        assert np.abs(eps).max() < 1e-14 and np.abs(kap).max() < 1e-13
        # the curved reference carries curvature: a deformed state does not
        assert np.abs(f.strains(mesh.element_coordinates() * 1.01)[0]).max() > 1e-3


def test_simplified_plate_refuses_a_curved_reference():
    mesh, _ = curved_reference()
    with pytest.raises(SolverError, match="element 0 has a curved.*plate-kl"):
        SimplifiedPlate(mesh.element, mesh.sizes, mesh.element_coordinates(), MAT)


def test_mass_matrix_is_constant_and_carries_the_rigid_body_inertia():
    a, b = 1.2, 0.8
    mesh = Mesh.rectangle(Plate(thickness=H), a, b, 3, 2)
    m_total = RHO * H * a * b
    M = mesh.mass_matrix(RHO)
    v = np.zeros(mesh.nodes.shape)
    v[:, 0] = [0.3, -0.2, 0.5]  # translation: only r moves
    assert v.ravel() @ M @ v.ravel() == pytest.approx(m_total * 0.38, rel=1e-13)
    # in-plane rotation ω about the plate centre: ṙ = ω × (r − c), ṙ_x = ω × e_x, ṙ_y = ω × e_y
    w = np.array([0.0, 0.0, 1.0])
    c = np.array([a / 2, b / 2, 0.0])
    v = np.cross(w, mesh.nodes - np.array([c, np.zeros(3), np.zeros(3), np.zeros(3)]))
    assert v.ravel() @ M @ v.ravel() == pytest.approx(m_total * (a * a + b * b) / 12, rel=1e-13)
    # constant: a rigidly rotated reference has the same mass matrix (up to the block rotation)
    R = Rotation.from_rotvec([0.4, 0.2, -0.7]).as_matrix()
    Mr = mesh.moved(R, [1.0, 2.0, 3.0]).mass_matrix(RHO)
    assert abs(Mr - M).max() < 1e-15 * abs(M).max()
    model = AncfModel(mesh, "plate-kl", MAT)
    q = mesh.q0 + 0.1
    model.forces(0.0, q, np.zeros_like(q))
    assert abs(model.M - M).max() < 1e-15 * abs(M).max()


def test_pressure_and_surface_load_resultants():
    mesh, nodes = curved_reference(3)
    # resultant of a fixed vector load per reference area: q × area, the area by an independent
    # 40×40 Gauss quadrature of √(1 + z_X² + z_Y²) over the physical 1.3 × 0.8 rectangle
    Qs = mesh.assemble_vector(SurfaceLoad((0.0, 0.0, 2.0)).element_forces(mesh))
    total = Qs.reshape(nodes.shape)[:, 0].sum(axis=0)
    g = np.polynomial.legendre.leggauss(40)
    X, wX = 0.65 * (g[0] + 1), 0.65 * g[1]
    Y, wY = 0.4 * (g[0] + 1), 0.4 * g[1]
    zX, zY = np.meshgrid(0.4 * X, -0.2 * Y, indexing="ij")  # z = 0.2 (X² − 0.5 Y²)
    dA = np.sqrt(1 + zX**2 + zY**2)
    area = float(np.einsum("i,j,ij->", wX, wY, dA))
    assert total == pytest.approx([0.0, 0.0, 2.0 * area], rel=1e-6, abs=1e-12)
    # a pressure on a flat plate: resultant p·a·b along the normal
    flat = Mesh.rectangle(Plate(thickness=H), 1.2, 0.5, 3, 2)
    Qp = flat.assemble_vector(Pressure(-3.0).element_forces(flat))
    assert Qp.reshape(flat.nodes.shape)[:, 0].sum(axis=0) == pytest.approx([0, 0, -1.8])


def test_edge_supports_and_their_errors():
    mesh = Mesh.rectangle(Plate(thickness=H), 1.0, 1.0, 2, 2)
    edge = edge_nodes(mesh, 1, 0.0)
    joints = edge_supports(mesh, [(edge, "r_x", "clamped"), (edge_nodes(mesh, 0, 0.0), "r_y",
                                                              "simply")])
    corner = [j for j in joints if j.nodes == (0,)]
    assert {(j.kinds, j.components) for j in corner} == {
        (("r",), (0, 1, 2)), (("r_x",), (0, 1, 2)), (("r_y",), (0, 1, 2)), (("r_xy",), (2,))}
    free = mesh.with_joints(joints)
    assert free.n_dof == mesh.n_coordinates - sum(len(j.components) for j in joints)
    with pytest.raises(SolverError, match="unknown support 'glued'"):
        edge_supports(mesh, [(edge, "r_x", "glued")])
    tilted = mesh.moved(Rotation.from_rotvec([0.3, 0.0, 0.0]).as_matrix(), [0, 0, 0])
    with pytest.raises(SolverError, match="not a coordinate axis; clamp it as 'fixed'"):
        edge_supports(tilted, [(np.array([0]), "r_x", "clamped")])
    with pytest.raises(SolverError, match="no node with r"):
        edge_nodes(mesh, 0, 5.0)


def quarter_circle_strip(n: int, R: float = 1.0, b: float = 0.1) -> Mesh:
    """A curved reference: the quarter-cylinder strip r = (R cos θ, y, R sin θ), θ = x/R ∈ [0, π/2],
    nodes with the exact position and unit tangent (Hermite arcs in between), clamped at θ = 0."""
    m = Mesh.rectangle(Plate(thickness=H), np.pi * R / 2, b, n, 1)
    nodes = np.array(m.nodes)
    th, y = nodes[:, 0, 0] / R, nodes[:, 0, 1].copy()
    nodes[:, 0] = np.stack([R * np.cos(th), y, R * np.sin(th)], 1)
    nodes[:, 1] = np.stack([-np.sin(th), 0 * th, np.cos(th)], 1)
    m = Mesh(m.element, nodes, m.connectivity, m.sizes)
    return m.with_joints(edge_supports(m, [(edge_nodes(m, 2, 0.0), "r_y", "clamped")]))


def test_curved_strip_matches_castigliano():
    # quarter-circle cantilever (ν = 0), tip line load P/b along −z at θ = π/2: Castigliano with
    # M(θ) = P R cos θ gives δ_z = −π P R³/(4EI), δ_x = −P R³/(2EI) (axial strain energy is
    # h²/(12R²) ≈ 1e-5 of it and ignored)
    R, b, P = 1.0, 0.1, 1.0
    EI = E * b * H**3 / 12
    err = []
    for n in (4, 8, 16):
        mesh = quarter_circle_strip(n, R, b)
        load = EdgeLoad((0.0, 0.0, -P / b), ((n - 1, 1),))
        model = AncfModel(mesh, "plate-kl", Material(E=E, nu=0.0), loads=[load])
        e = linear_solution(model).reshape(mesh.nodes.shape)
        tip = np.flatnonzero(np.abs(mesh.nodes[:, 0, 0]) < 1e-12)
        u = (e[tip, 0] - mesh.nodes[tip, 0]).mean(axis=0)
        ref = np.array([-P * R**3 / (2 * EI), 0.0, -np.pi * P * R**3 / (4 * EI)])
        err.append(np.abs(u - ref).max() / np.abs(ref).max())
    print("curved strip errors", err)
    assert err[2] < 1e-4 and err[2] < err[1] < err[0]


@pytest.mark.parametrize("element", [Plate(thickness=H), FullPlate(thickness=H)])
def test_gravity_resultant_is_the_weight(element):
    mesh = Mesh.rectangle(element, 1.2, 0.5, 3, 2)
    model = AncfModel(mesh, FORCE_MODELS_BY_ELEMENT[element.name], MAT, gravity=[0, 0, -9.81])
    total = model.Q_gravity.reshape(mesh.nodes.shape)[:, 0].sum(axis=0)
    assert total == pytest.approx([0.0, 0.0, -9.81 * RHO * H * 1.2 * 0.5], rel=1e-13, abs=1e-12)


def test_follower_pressure_tangent_matches_central_differences():
    mesh, _ = curved_reference()
    fp = FollowerPressure(3.0, scale=lambda t: 2 * t)
    fp.bind(mesh)
    e = mesh.e0 + 0.05 * np.random.default_rng(4).standard_normal(mesh.n_coordinates)
    dof, K = fp.tangent(0.5, e)
    step = 1e-6
    for el in range(mesh.n_elements):
        fd = np.zeros((48, 48))
        for k, c in enumerate(dof[el]):
            dp, dm = e.copy(), e.copy()
            dp[c] += step
            dm[c] -= step
            fd[:, k] = -(fp.forces(0.5, dp)[1][el] - fp.forces(0.5, dm)[1][el]) / (2 * step)
        assert np.abs(K[el] - fd).max() < 1e-8 * np.abs(K[el]).max()
    # at the reference the follower and the fixed-direction pressure agree
    Qf = mesh.assemble_vector(fp.forces(0.5, mesh.e0)[1])
    assert np.abs(Qf - mesh.assemble_vector(Pressure(3.0).element_forces(mesh))).max() < 1e-14


def test_plate_strip_under_follower_pressure_matches_the_follower_beam():
    b, L, n = 0.1, 1.0, 16
    EI = E * b * H**3 / 12
    p = 6.0 * EI / (b * L**3)  # q L³/EI = 6: tip rotation ≈ 1.4 rad
    mesh = Mesh.rectangle(Plate(thickness=H), L, b, n, 1)
    mesh = mesh.with_joints(edge_supports(mesh, [(edge_nodes(mesh, 0, 0.0), "r_y", "clamped")]))
    mat = Material(E=E, nu=0.0, rho=RHO)
    model = LoadedModel(mesh, "plate-kl", mat, followers=[FollowerPressure(p, scale=lambda t: t)])
    res = simulate(model, (0.0, 1.0), mesh.q0, None, method=StaticLoadStepping,
                   output_times=[1.0], h=0.25)
    assert res.success, res.message
    u = tip(mesh, model.coordinates(1.0, res.q[-1])[0])
    ref = follower_cantilever(L, EI, p * b)
    dead = AncfModel(mesh, "plate-kl", mat, loads=[Pressure(p, scale=lambda t: t)])
    res_dead = simulate(dead, (0.0, 1.0), mesh.q0, None, method=StaticLoadStepping,
                        output_times=[1.0], h=0.25)
    u_dead = tip(mesh, dead.coordinates(1.0, res_dead.q[-1])[0])
    print("follower tip", u[[0, 2]], "reference", ref, "dead load tip", u_dead[[0, 2]])
    assert np.abs(u[[0, 2]] - ref).max() < 1e-4 * L
    assert np.abs(u_dead[[0, 2]] - ref).max() > 2e-2 * L  # a dead pressure is a different load
