"""A creased sheet (two bicubic patches meeting at an angle on a C⁰ knot line, samples/crease.*):
by default it converts exactly to fully parameterised plates with the crease a rigid junction
(thesis Eq. 3.7, flagged as a modelled structural discontinuity); ``--kinks pin`` keeps the hinge.
Under an edge load on the free patch the rigid crease keeps its angle while the hinge folds."""

from __future__ import annotations

import numpy as np

from icada.cli import main
from icada.conversion import convert
from icada.io import read
from solver.forces import Material
from solver.forces.plate_loads import EdgeLoad
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.plate_edges import edge_nodes, edge_supports
from solver.simulate import simulate

SAMPLE = "samples/crease.json"
MAT = Material(E=2.0e11, nu=0.3, rho=7800.0)


def crease_angles(nodes: np.ndarray, pairs) -> np.ndarray:
    """Angle (rad) between the two patches' normals r_x × r_y at each crease node pair."""
    out = []
    for i, j in pairs:
        ni, nj = np.cross(nodes[i, 1], nodes[i, 2]), np.cross(nodes[j, 1], nodes[j, 2])
        out.append(np.arctan2(np.linalg.norm(np.cross(ni, nj)), ni @ nj))
    return np.array(out)


def test_crease_converts_rigid_by_default_and_pinned_on_request():
    model = read(SAMPLE)
    conv = convert(model)
    assert conv.element == "fullplate" and conv.exact
    assert conv.constraint_counts() == {"rigid": 2}
    assert any("structural discontinuity modelled" in f and "Eq. 3.7" in f for f in conv.flags)
    # 8 node copies × 15 coordinates, minus 12 per rigid junction
    assert conv.mesh.n_dof == 8 * 15 - 2 * 12
    nodes = conv.mesh.nodes
    assert np.abs(np.linalg.norm(nodes[:, 4], axis=1) - 1).max() < 1e-14  # r_z: unit normal
    assert np.abs(np.einsum("ni,ni->n", nodes[:, 4], nodes[:, 1])).max() < 1e-14
    hinge = convert(model, kinks="pin")
    assert hinge.element == "plate" and hinge.constraint_counts() == {"belt": 2}
    # the same mid-surface, node by node
    assert np.abs(nodes[:, :4] - hinge.mesh.nodes).max() < 1e-15


def test_convert_cli_writes_the_fullplate_mesh(tmp_path, capsys):
    out = tmp_path / "c.h5"
    assert main(["convert", SAMPLE, "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "fullplate" in text and "rigid 2" in text and "structural discontinuity" in text
    mesh = Mesh.load(out)
    assert mesh.element.name == "fullplate" and mesh.n_dof == 96
    assert mesh.element.thickness == convert(read(SAMPLE)).mesh.element.thickness


def folded_by_edge_load(kinks: str, T: float = 0.03) -> float:
    """Largest crease-angle change (rad) after T seconds of a 10 N/m edge load (−z) on the free
    edge of the second patch, the first patch's far edge fixed (HHT, 15 steps)."""
    conv = convert(read(SAMPLE), kinks=kinks, thickness=0.002)
    pairs = [j.nodes for j in conv.mesh.joints]
    mesh = conv.mesh
    mesh = mesh.with_joints(edge_supports(mesh, [(edge_nodes(mesh, 0, -0.15), "r_y", "fixed")]))
    force = "plate-director" if mesh.element.name == "fullplate" else "plate-kl"
    model = AncfModel(mesh, force, MAT, loads=[EdgeLoad((0.0, 0.0, -10.0), ((1, 1),))])
    res = simulate(model, (0.0, T), mesh.q0, None, method="hht", output_times=[T], h=T / 15)
    assert res.success, res.message
    e = model.coordinates(T, res.q[-1])[0].reshape(mesh.nodes.shape)
    tip = e[edge_nodes(mesh, 0, 0.15), 0, 2] - mesh.nodes[edge_nodes(mesh, 0, 0.15), 0, 2]
    assert tip.max() < -5e-4  # the load moved the free edge down in both models
    return float(np.abs(crease_angles(e, pairs) - crease_angles(mesh.nodes, pairs)).max())


def test_rigid_crease_keeps_its_angle_where_the_hinge_folds():
    rigid, hinge = folded_by_edge_load("structural"), folded_by_edge_load("pin")
    print(f"crease angle change: rigid {rigid:.3g} rad, hinge {hinge:.3g} rad")
    assert rigid < 1e-6
    assert hinge > 1e-2
