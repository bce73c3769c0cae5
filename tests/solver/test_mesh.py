"""Mesh: gather/assembly, generators, HDF5 round trip, meshio export, and the kinematics helpers."""

from __future__ import annotations

import json
import os

import h5py
import meshio
import numpy as np
import pytest

from solver.constraints import Joint
from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, CubicLinear, Plate, Section
from solver.errors import SolverError
from solver.kinematics import (
    axial_strain,
    curvature,
    deformation_gradient,
    green_lagrange,
    position,
)
from solver.mesh import FORMAT_VERSION, Mesh

SEC = Section.rectangle(0.02, 0.04)
RNG = np.random.default_rng(3)


def test_straight_mesh_geometry_and_gather():
    m = Mesh.straight(
        Beam3D(SEC),
        2.0,
        4,
        origin=np.array([1.0, 2.0, 3.0]),
        direction=np.array([0.0, 3.0, 4.0]),
        normal=np.array([1.0, 0.0, 0.0]),
    )
    assert m.n_nodes == 5 and m.n_coordinates == 60 and m.n_dof == 60
    np.testing.assert_allclose(m.sizes, 0.5)
    np.testing.assert_allclose(m.nodes[-1, 0], [1.0, 3.2, 4.6], atol=1e-15)
    np.testing.assert_allclose(m.nodes[:, 1], np.tile([0.0, 0.6, 0.8], (5, 1)))
    np.testing.assert_allclose(m.nodes[:, 2], np.tile([1.0, 0.0, 0.0], (5, 1)))
    np.testing.assert_allclose(np.cross(m.nodes[:, 1], m.nodes[:, 2]), m.nodes[:, 3])
    ec = m.element_coordinates()
    assert ec.shape == (4, 24)
    np.testing.assert_array_equal(ec[1, :12], m.nodes[1].ravel())
    np.testing.assert_array_equal(ec[1, 12:], m.nodes[2].ravel())
    # the element centre lines lie on the segment
    x = np.array([[0.1, 0, 0], [0.4, 0, 0]])
    r = position(m.element, ec, m.sizes, x)
    np.testing.assert_allclose(r[2, 1], [1.0, 2.0 + 0.6 * 1.4, 3.0 + 0.8 * 1.4], atol=1e-14)


def test_assembly_counts_and_total_mass():
    m = Mesh.straight(Cable2D(SEC), 3.0, 6)
    counts = m.assemble_vector(np.ones((6, 8)))
    np.testing.assert_array_equal(counts.reshape(7, 2, 2)[[0, -1]], 1.0)
    np.testing.assert_array_equal(counts.reshape(7, 2, 2)[1:-1], 2.0)
    rho = 7850.0
    mm = m.mass_matrix(rho)
    assert mm.shape == (28, 28) and mm.format == "csr"
    u = np.zeros((7, 2, 2))
    u[:, 0, 0] = 1.0  # rigid translation along x
    assert u.ravel() @ mm @ u.ravel() == pytest.approx(rho * SEC.area * 3.0, rel=1e-13)
    ke = RNG.normal(size=(6, 8, 8))
    dense = np.zeros((28, 28))
    for e in range(6):  # reference assembly with an explicit loop (test only)
        np.add.at(dense, np.ix_(m.dof_map[e], m.dof_map[e]), ke[e])
    np.testing.assert_allclose(m.assemble_matrix(ke).toarray(), dense, atol=1e-14)


def test_reduced_mass_is_constant_and_spd():
    m = Mesh.straight(Beam2D(SEC), 1.0, 8, joint="pin").with_joints(
        [Joint("prescribed", (0,), kinds=("r",))]
    )
    e0, q0 = m.reference_coordinates()
    np.testing.assert_allclose(m.constraints.B @ q0 + m.constraints.b, e0, atol=1e-15)
    b = m.constraints.B
    mr = (b.T @ m.mass_matrix(2000.0) @ b).toarray()
    assert mr.shape == (80, 80)
    assert np.linalg.eigvalsh(mr).min() > 0


def test_hdf5_round_trip_is_exact(tmp_path):
    elements = [
        Cable2D(SEC),
        Beam2D(SEC),
        Cable3D(Section(1e-4, 2e-9, 3e-9)),
        Beam3D(SEC),
        CubicLinear(SEC, dim=3),
    ]
    for el in elements:
        pts = RNG.normal(size=(3, el.dim))
        m = Mesh.polyline(
            el, pts, 2, corner="pin" if el.dim == 2 or el.name != "beam3d" else "spatial_pin"
        )
        m = m.with_joints([Joint("prescribed", (0,), kinds=("r",), name="base")])
        path = tmp_path / f"{el.name}.h5"
        m.save(path)
        back = Mesh.load(path)
        assert back.element == el
        for key in ("nodes", "connectivity", "sizes"):
            np.testing.assert_array_equal(getattr(back, key), getattr(m, key))
        assert back.joints == m.joints
        assert (back.constraints.B != m.constraints.B).nnz == 0
        np.testing.assert_array_equal(back.constraints.b, m.constraints.b)
        with h5py.File(path) as f:
            assert f.attrs["format_version"] == FORMAT_VERSION
            assert f["constraints/masters"].shape == (m.n_dof,)
    plate = Mesh.rectangle(Plate(thickness=0.003), 1.0, 2.0, 2, 3)
    plate.save(tmp_path / "plate.h5")
    back = Mesh.load(tmp_path / "plate.h5")
    assert back.element == plate.element and np.array_equal(back.nodes, plate.nodes)
    assert sorted(os.listdir(tmp_path)) == sorted([f"{e.name}.h5" for e in elements] + ["plate.h5"])


def _tree(group) -> dict:
    """Every attribute and dataset below an HDF5 group, by path."""
    out = {f"@{k}": group.attrs[k] for k in group.attrs}
    for key, item in group.items():
        if isinstance(item, h5py.Group):
            out.update({f"{key}/{k}": v for k, v in _tree(item).items()})
        else:
            out[key] = item[()]
    return out


def test_mesh_group_of_a_results_file_is_the_mesh_file_layout(tmp_path):
    # One writer (solver.mesh.write_group) for the mesh file and a results file's /mesh: the
    # group holds exactly the docs/mesh-format.md keys, and its content equals the mesh file's.
    from solver.results import ResultWriter

    m = Mesh.polyline(Beam2D(SEC), RNG.normal(size=(3, 2)), 2, corner="pin")
    m = m.with_joints([Joint("prescribed", (0,), kinds=("r",), name="base")])
    m.save(tmp_path / "m.h5")
    with ResultWriter(tmp_path / "r.h5", mesh_writer=m.write_group) as w:
        w.open(m.n_dof)
        w.append(0.0, m.q0, np.zeros(m.n_dof))
    with h5py.File(tmp_path / "m.h5") as f, h5py.File(tmp_path / "r.h5") as r:
        a, b = _tree(f), _tree(r["mesh"])
    documented = {
        "@format", "@format_version", "@joints", "nodes", "connectivity", "sizes",
        "element/@name", "element/@dim", "element/@node_kinds", "element/@area", "element/@iy",
        "element/@iz", "element/@width", "element/@height", "constraints/B_data",
        "constraints/B_indices", "constraints/B_indptr", "constraints/@B_shape", "constraints/b",
        "constraints/masters", "constraints/slave_joint",
    }
    assert set(a) == set(b) == documented
    for key in documented:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert b["@format"] == "icada-ancf-mesh" and b["element/@width"] == SEC.width
    # the group rebuilds the mesh: element, nodes, joints, and B from the joint records
    back = Mesh(m.element, b["nodes"], b["connectivity"], b["sizes"],
                tuple(Joint.from_dict(d) for d in json.loads(b["@joints"])))
    assert (back.constraints.B != m.constraints.B).nnz == 0
    assert b["constraints/@B_shape"].tolist() == [m.n_coordinates, m.n_dof]


def test_hdf5_write_is_atomic(tmp_path, monkeypatch):
    import solver.mesh as mesh_module

    good = Mesh.straight(Cable2D(SEC), 1.0, 2)
    path = tmp_path / "m.h5"
    good.save(path)
    before = path.read_bytes()

    def broken(el):
        raise RuntimeError("disk full")

    monkeypatch.setattr(mesh_module, "_element_attrs", broken)
    with pytest.raises(RuntimeError, match="disk full"):
        Mesh.straight(Cable2D(SEC), 2.0, 3).save(path)
    assert path.read_bytes() == before and os.listdir(tmp_path) == ["m.h5"]
    with pytest.raises(SolverError, match="does not exist"):
        good.save(tmp_path / "missing" / "m.h5")


def test_hdf5_errors(tmp_path):
    m = Mesh.straight(Cable2D(SEC), 1.0, 2)
    path = tmp_path / "m.h5"
    m.save(path)
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = 99
    with pytest.raises(SolverError, match="format_version 99"):
        Mesh.load(path)
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = 1
    with pytest.raises(SolverError, match="not an icada-ancf-mesh"):
        Mesh.load(tmp_path / "other.h5")
    with pytest.raises(SolverError, match="no such mesh file"):
        Mesh.load(tmp_path / "missing.h5")


def test_meshio_export_keeps_element_copies(tmp_path, monkeypatch):
    # pinned chain: each element k stretched uniformly by lam[k] (gradients jump at the pins)
    m = Mesh.straight(Cable2D(SEC), 2.0, 4, joint="pin")
    lam = np.array([1.0, 1.1, 1.2, 1.3])
    stretch = m.nodes.copy()
    start = 0.0
    for k, (a, b) in enumerate(m.connectivity):  # 4 elements, test-only loop
        stretch[a, 0, 0], stretch[b, 0, 0] = start, start + lam[k] * 0.5
        stretch[[a, b], 1, 0] = lam[k]
        start += lam[k] * 0.5
    q = stretch.reshape(-1)
    assert m.constraints.residual(q) < 1e-12
    for suffix in ("vtu", "xdmf"):
        path = tmp_path / f"chain.{suffix}"
        monkeypatch.chdir(tmp_path)  # meshio writes XDMF heavy data into the current directory
        m.export(path.name, e=q, n_samples=5)
        back = meshio.read(path)
        assert back.points.shape == (4 * 5, 3)
        assert back.cells[0].type == "line" and back.cells[0].data.shape == (16, 2)
        eps = back.point_data["axial_strain"].reshape(4, 5)
        np.testing.assert_allclose(eps, np.repeat(0.5 * (lam**2 - 1), 5).reshape(4, 5), atol=1e-12)
        np.testing.assert_array_equal(back.point_data["element"].reshape(4, 5)[:, 0], np.arange(4))
    plate = Mesh.rectangle(Plate(thickness=0.01), 1.0, 1.0, 2, 2)
    plate.export(tmp_path / "plate.vtu", n_samples=3, point_data={"t": np.ones((4, 9))})
    back = meshio.read(tmp_path / "plate.vtu")
    assert back.cells[0].type == "quad" and back.points.shape == (36, 3)


def test_deformation_gradient_of_homogeneous_deformation():
    """Nodal data of r = A X + c give F = A and E = ½(AᵀA − I) at every point."""
    for el in (Beam2D(SEC), Beam3D(SEC), CubicLinear(SEC, dim=2)):
        m = Mesh.polyline(el, RNG.normal(size=(3, el.dim)), 2, corner="rigid")
        a = np.eye(el.dim) + 0.2 * RNG.normal(size=(el.dim, el.dim))
        x = m.nodes @ a.T
        x[:, 0] += RNG.normal(size=el.dim)
        assert m.constraints.residual(x.reshape(-1)) < 1e-12  # rigid joints accept it: r_x,r_y → A·
        pts = np.array([[0.1, 0.01, 0.005], [0.3, -0.02, 0.0]])
        f = deformation_gradient(
            el, m.element_coordinates(x.reshape(-1)), m.element_coordinates(), m.sizes, pts
        )
        np.testing.assert_allclose(f, np.broadcast_to(a, f.shape), atol=1e-12)
        e = green_lagrange(
            el, m.element_coordinates(x.reshape(-1)), m.element_coordinates(), m.sizes, pts
        )
        np.testing.assert_allclose(e[0, 0], 0.5 * (a.T @ a - np.eye(el.dim)), atol=1e-12)
    with pytest.raises(SolverError, match="fully parameterised"):
        deformation_gradient(Cable2D(), np.zeros((1, 8)), np.zeros((1, 8)), 1.0, np.zeros((1, 3)))


def test_cable_curvature_and_strain_of_a_parabola():
    """Nodal data of y = c x² (reproduced exactly by cubics): κ = 2c / (1 + 4c²x²)^{3/2}."""
    c = 0.8
    for el in (Cable2D(SEC), Cable3D(SEC)):
        m = Mesh.straight(el, 1.0, 2)
        x = m.nodes.copy()
        x0 = x[:, 0, 0]
        x[:, 0, 1] = c * x0**2
        x[:, 1, 1] = 2 * c * x0
        pts = np.array([[0.1, 0, 0], [0.37, 0, 0]])
        kappa = curvature(el, m.element_coordinates(x.reshape(-1)), m.sizes, pts)
        xs = np.array([[0.1, 0.37], [0.6, 0.87]])
        np.testing.assert_allclose(kappa, 2 * c / (1 + 4 * c**2 * xs**2) ** 1.5, rtol=1e-12)
        eps = axial_strain(
            el, m.element_coordinates(x.reshape(-1)), m.element_coordinates(), m.sizes, pts
        )
        np.testing.assert_allclose(eps, 0.5 * (1 + 4 * c**2 * xs**2 - 1), rtol=1e-12)


def test_plate_mesh_and_membrane_strain():
    m = Mesh.rectangle(Plate(thickness=0.01), 2.0, 1.0, 4, 2)
    assert m.n_nodes == 15 and m.n_dof == 15 * 12
    x = m.nodes.copy()
    x[:, 0, 0] *= 1.1  # uniform stretch 1.1 along x
    x[:, 1, 0] = 1.1
    pts = np.array([[0.2, 0.1, 0.0], [0.4, 0.45, 0.0]])
    e = green_lagrange(
        m.element, m.element_coordinates(x.reshape(-1)), m.element_coordinates(), m.sizes, pts
    )
    expect = np.diag([0.5 * (1.1**2 - 1), 0.0])
    np.testing.assert_allclose(e, np.broadcast_to(expect, e.shape), atol=1e-12)


def test_mesh_validation_messages():
    el = Cable2D(SEC)
    with pytest.raises(SolverError, match=r"nodes must have shape \(n_nodes, 2, 2\)"):
        Mesh(el, np.zeros((2, 3, 2)), np.array([[0, 1]]), np.array([1.0]))
    with pytest.raises(SolverError, match="outside"):
        Mesh(el, np.zeros((2, 2, 2)), np.array([[0, 2]]), np.array([1.0]))
    with pytest.raises(SolverError, match="1 sizes for 2 elements"):
        Mesh(el, np.zeros((3, 2, 2)), np.array([[0, 1], [1, 2]]), np.array([1.0]))
    with pytest.raises(SolverError, match="segment 1 has zero length"):
        Mesh.polyline(el, np.array([[0.0, 0], [1, 0], [1, 0]]))
