"""Two trimmed faces joined along an edge convert to one mesh (icada.conversion.faces).

References: the sheets' construction (samples/make_samples.py: corners at x = 0, 0.3 and
(0.54, 0.18) for the crease, x = 0.6 for the C1 twin; y in [0, 0.3]), the file's control points
(``map_e`` must reproduce the mesh from them), and the crease angle from the planes' normals.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icada.cli import main
from icada.conversion import convert
from icada.geometry.model import CadModel
from icada.io import read
from icada.io._build import shared_edges

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
CREASE = np.arccos(0.8)  # rad, between normals (0, 0, 1) and (-0.6, 0, 0.8)


def _file_points(model) -> np.ndarray:
    return np.concatenate([np.asarray(e.geometry.control_points).ravel() for e in model.entities])


def _normal_angles(nodes: np.ndarray, pairs) -> np.ndarray:
    out = []
    for i, j in pairs:
        ni, nj = np.cross(nodes[i, 1], nodes[i, 2]), np.cross(nodes[j, 1], nodes[j, 2])
        out.append(np.arctan2(np.linalg.norm(np.cross(ni, nj)), ni @ nj))
    return np.array(out)


@pytest.mark.parametrize("fmt", ["iges", "step"])
def test_creased_sheet_converts_to_one_mesh_rigid_or_pinned(fmt):
    model = read(SAMPLES / f"sheet.{fmt}")
    conv = convert(model)
    assert conv.exact and conv.mesh.n_elements == 2
    assert conv.element == "fullplate" and conv.constraint_counts() == {"rigid": 2}
    assert any("joined into one mesh" in f and "C0 crease of 36.8699" in f for f in conv.flags)
    pairs = [j.nodes for j in conv.mesh.joints]
    assert np.abs(_normal_angles(conv.mesh.nodes, pairs) - CREASE).max() < 1e-12
    corners = {tuple(np.round(n[0], 12)) for n in conv.mesh.nodes}
    want = {(x, y, z) for x, z in ((0.0, 0.0), (0.3, 0.0), (0.54, 0.18)) for y in (0.0, 0.3)}
    assert corners == want
    hinge = convert(model, kinks="pin")
    assert hinge.element == "plate" and hinge.constraint_counts() == {"belt": 2}
    e = (hinge.map_e @ _file_points(model)).reshape(hinge.mesh.nodes.shape)
    assert np.abs(e - hinge.mesh.nodes).max() < 1e-14  # the way from the file's points


def test_c1_sheet_shares_its_edge_nodes_and_gradients():
    model = read(SAMPLES / "sheet_c1.step")
    conv = convert(model)
    assert conv.element == "plate" and conv.exact and conv.constraint_counts() == {}
    nodes = conv.mesh.nodes
    assert nodes.shape[0] == 6  # 3 node columns x 2 rows: the edge nodes are shared
    edge = np.flatnonzero(np.abs(nodes[:, 0, 0] - 0.3) < 1e-12)
    assert edge.size == 2
    r_x = nodes[edge, 1]
    assert np.abs(r_x[:, 1:]).max() < 1e-14 and np.all(r_x[:, 0] > 0)  # along +x, tangent
    e = (conv.map_e @ _file_points(model)).reshape(nodes.shape)
    assert np.abs(e - nodes).max() < 1e-14


def test_faces_that_do_not_match_along_the_edge_stay_apart():
    model = read(SAMPLES / "sheet_c1.step")
    a, b = model.entities
    finer = type(b)(b.id, b.geometry.insert_knot(1, 0.5), trim=b.trim)
    other = CadModel(model.file, "step", "m", 1.0, (a, finer),
                     edges=shared_edges((a, finer), 1e-9))
    conv = convert(other)
    assert any("not joined (the knots along the edge differ)" in f for f in conv.flags)
    assert conv.mesh.n_elements == 3 and conv.mesh.n_nodes == 4 + 6


def test_convert_cli_joins_the_iges_sheet(tmp_path, capsys):
    assert main(["convert", str(SAMPLES / "sheet.iges"), "-o", str(tmp_path / "s.h5")]) == 0
    text = capsys.readouterr().out
    assert "fullplate" in text and "rigid 2" in text and "joined into one mesh" in text


def test_a_trim_inside_the_patch_is_flagged_not_applied():
    model = read(SAMPLES / "sheet.step")
    face = model.entities[0]
    loop = tuple(type(c)(c.id, c.geometry.split(0.5)[0]) for c in face.trim)
    inner = CadModel(model.file, "step", "m", 1.0, (type(face)(face.id, face.geometry, trim=loop),))
    conv = convert(inner)
    assert conv.mesh.n_elements == 1
    assert conv.flags == (f"{face.id}: the trim loop is not the patch boundary; the untrimmed "
                          "patch is converted",)
    plain = convert(read(SAMPLES / "crease.step"))  # a face whose loop is its boundary: no flag
    assert not any("trim loop" in f for f in plain.flags)


def _fold(kinks: str, T: float = 0.03) -> float:
    """Largest crease-angle change (rad) of the joined IGES sheet after T s of a 10 N/m edge load
    (-z) on the bent face's free edge, the flat face's far edge x = 0 fixed (HHT, 15 steps)."""
    from solver.forces import Material
    from solver.forces.plate_loads import EdgeLoad
    from solver.model import AncfModel
    from solver.plate_edges import edge_nodes, edge_supports
    from solver.simulate import simulate

    conv = convert(read(SAMPLES / "sheet.iges"), kinks=kinks, thickness=0.002)
    pairs = [j.nodes for j in conv.mesh.joints]
    mesh = conv.mesh.with_joints(edge_supports(conv.mesh, [(edge_nodes(conv.mesh, 0, 0.0),
                                                            "r_y", "fixed")]))
    force = "plate-director" if mesh.element.name == "fullplate" else "plate-kl"
    model = AncfModel(mesh, force, Material(E=2.0e11, nu=0.3, rho=7800.0),
                      loads=[EdgeLoad((0.0, 0.0, -10.0), ((1, 1),))])
    res = simulate(model, (0.0, T), mesh.q0, None, method="hht", output_times=[T], h=T / 15)
    assert res.success, res.message
    e = model.coordinates(T, res.q[-1])[0].reshape(mesh.nodes.shape)
    tip = edge_nodes(mesh, 0, 0.54)
    assert tip.size == 2 and (e[tip, 0, 2] - mesh.nodes[tip, 0, 2]).max() < -1e-4
    return float(np.abs(_normal_angles(e, pairs) - _normal_angles(mesh.nodes, pairs)).max())


def test_joined_sheet_crease_is_rigid_where_the_pin_folds():
    rigid, hinge = _fold("structural"), _fold("pin")
    print(f"crease angle change: rigid {rigid:.3g} rad, pin {hinge:.3g} rad")
    assert rigid < 1e-6 and hinge > 5e-3  # measured: pin 7.1e-3 rad
