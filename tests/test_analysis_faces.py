"""Faces joined along a shared edge: the continuity across it (icada.analysis.faces).

References: the sheets' construction (a flat face z = 0 and a plane face rising along
(0.8, 0, 0.6): crease angle atan2(0.6, 0.8) from the planes' normals (0, 0, 1) and
(-0.6, 0, 0.8)), and in-test faces built to be C1, only G1, or trimmed inside the patch.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from icada.analysis import analyse, format_table
from icada.geometry.model import CadModel, Entity
from icada.geometry.surface import BSplineSurface
from icada.io import read
from icada.io._build import shared_edges

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
_spec = importlib.util.spec_from_file_location("make_samples", SAMPLES / "make_samples.py")
GEN = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(GEN)
CREASE_DEG = np.degrees(np.arccos(np.dot([0, 0, 1], [-0.6, 0, 0.8])))  # 36.8698976...


@pytest.mark.parametrize("fmt", ["iges", "step"])
def test_creased_sheet_reports_one_c0_join_with_its_angle(fmt):
    report = analyse(read(SAMPLES / f"sheet.{fmt}"))
    (join,) = report.edges
    assert join.continuity == "C0"
    assert join.angle_deg == pytest.approx(CREASE_DEG, abs=1e-9)
    codes = [f.code for f in report.flags]
    assert codes == ["structural-discontinuity"]
    data = report.to_json()
    assert data["edges"][0]["continuity"] == "C0" and len(data["entities"]) == 2
    assert [len(e["trim"]) for e in data["entities"]] == [4, 4]
    assert data["edges"][0]["curves"][0] in data["entities"][0]["trim"]
    assert "shared edges" in format_table(report) and "36.8699" in format_table(report)


@pytest.mark.parametrize("fmt", ["iges", "step"])
def test_tangent_sheet_reports_a_c1_join(fmt):
    report = analyse(read(SAMPLES / f"sheet_c1.{fmt}"))
    (join,) = report.edges
    assert join.continuity == "C1" and join.angle_deg < 1e-9
    assert [f.code for f in report.flags] == ["face-join"]


def _face(name, cp, k=(0, 0, 0, 0, 1, 1, 1, 1), loop_v=(0.0, 1.0)) -> Entity:
    k = np.array(k, dtype=float)
    s = BSplineSurface((3, 3), (k, k), np.asarray(cp, dtype=float))
    v0, v1 = loop_v  # the trim loop's v range (a trim inside the patch when not (0, 1))
    edges = [s.isocurve(1, 0.0), s.isocurve(1, 1.0)]
    if (v0, v1) != (0.0, 1.0):
        edges = [s.isocurve(1, 0.0).split(v0)[1].split(v1)[0],
                 s.isocurve(1, 1.0).split(v0)[1].split(v1)[0]]
    return Entity(name, s, trim=tuple(Entity(f"{name}{i}", c) for i, c in enumerate(edges)))


def _net(x_rows, z_rows):
    y = np.linspace(0.0, 0.3, 4)
    return np.stack(np.broadcast_arrays(np.asarray(x_rows)[:, None] + 0 * y,
                                        y[None, :] + 0 * np.asarray(x_rows)[:, None],
                                        np.asarray(z_rows)[:, None] + 0 * y), axis=-1)


def _model(*faces) -> CadModel:
    return CadModel("t", "json", "m", 1.0, faces, edges=shared_edges(faces, 1e-9))


def test_g1_only_when_the_cross_derivative_ratio_varies_along_the_edge():
    flat = _face("a", _net([0.0, 0.1, 0.2, 0.3], [0.0] * 4))
    net = _net([0.3, 0.4, 0.5, 0.6], [0.0, 0.0, 0.02, 0.06])
    net[1, :, 0] = 0.3 + 0.1 * (1.0 + np.linspace(0.0, 1.0, 4))  # tangent, longer legs along y
    (join,) = analyse(_model(flat, _face("b", net))).edges
    assert join.continuity == "G1" and join.angle_deg < 1e-9


def test_edge_inside_a_patch_is_joined_but_not_classified():
    a = _face("a", _net([0.0, 0.1, 0.2, 0.3], [0.0] * 4), loop_v=(0.25, 0.75))
    b = _face("b", _net([0.3, 0.4, 0.5, 0.6], [0.0] * 4), loop_v=(0.25, 0.75))
    model = _model(a, b)
    assert len(model.edges) == 1
    report = analyse(model)
    assert report.edges[0].continuity == "-"
    assert [f.code for f in report.flags] == ["face-join"]
