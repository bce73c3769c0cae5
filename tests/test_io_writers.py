"""Writers: arbitrary models (rational curves and surfaces, unclamped, 2-D, millimetres) survive
STEP, IGES, BREP, 3dm and DXF, and the OpenCascade readers print nothing on stdout."""

from __future__ import annotations

import numpy as np
import pytest

from icada.errors import CadReadError
from icada.geometry.curve import BSplineCurve
from icada.geometry.model import CadModel, Entity
from icada.geometry.surface import BSplineSurface
from icada.io import read, write_3dm, write_brep, write_dxf, write_iges, write_json, write_step

#: relative precision of the files' number formats: BREP, DXF and JSON are exact (17 digits),
#: 3dm stores w*P (one rounding), OpenCascade prints STEP reals with ~12 and IGES reals with
#: 9-10 significant digits.
PRECISION = {"brep": 0.0, "3dm": 1e-15, "dxf": 0.0, "json": 0.0, "step": 1e-11, "iges": 1e-8}
WRITERS = {"step": write_step, "iges": write_iges, "brep": write_brep, "3dm": write_3dm,
           "json": write_json}


def _model(with_surface=True):
    rng = np.random.default_rng(7)
    knots = np.concatenate([[0.0] * 4, np.sort(rng.random(4)) * 10, [10.0] * 4])
    rational = BSplineCurve(3, knots, rng.standard_normal((8, 3)) * 100, rng.random(8) + 0.2)
    unclamped = BSplineCurve(2, np.arange(9.0), rng.standard_normal((6, 3)) * 50)
    ents = [Entity("rational", rational), Entity("unclamped", unclamped)]
    if with_surface:
        ku, kv = np.array([0, 0, 0, 0, 0.4, 1, 1, 1, 1.0]), np.array([0, 0, 0.5, 1, 1.0])
        surf = BSplineSurface((3, 1), (ku, kv), rng.standard_normal((5, 3, 3)) * 20,
                              rng.random((5, 3)) + 0.5)
        ents.append(Entity("surface", surf))
    return CadModel("random", "json", "mm", 1e-3, tuple(ents))


def _by_kind(model):
    """Curves, then surfaces, each in file order (BREP/IGES list edges before faces)."""
    return sorted(model.entities, key=lambda e: e.kind == "surface")


def _compare(got, want, rtol):
    if got.format == "brep":  # BREP declares no unit: read as metres
        assert (got.length_unit, got.metres_per_unit) == ("m", 1.0)
    else:
        assert (got.length_unit, got.metres_per_unit) == (want.length_unit, want.metres_per_unit)
    for a, b in zip(_by_kind(got), _by_kind(want), strict=True):
        assert a.kind == b.kind
        ga, gb = a.geometry, b.geometry
        assert np.array_equal(np.atleast_1d(ga.degree), np.atleast_1d(gb.degree))
        for ka, kb in zip(*(np.atleast_2d(g.knots) if a.kind == "curve" else g.knots
                            for g in (ga, gb)), strict=True):
            if got.format == "3dm":  # Rhino keeps no end knots: unclamped ends come back clamped
                ka, kb = ka[1:-1], kb[1:-1]
            np.testing.assert_allclose(ka, kb, rtol=rtol, atol=0)
        if a.kind == "curve":  # the end knots do not change the curve on its domain
            u = np.linspace(*gb.domain, 17)
            scale = np.abs(gb.control_points).max()
            np.testing.assert_allclose(ga.evaluate(u), gb.evaluate(u), rtol=0,
                                       atol=max(rtol, 1e-14) * 10 * scale)
        scale = np.abs(gb.control_points).max()
        np.testing.assert_allclose(ga.control_points, gb.control_points, rtol=0,
                                   atol=rtol * scale)
        assert (ga.weights is None) == (gb.weights is None)
        if gb.weights is not None:
            np.testing.assert_allclose(ga.weights, gb.weights, rtol=rtol, atol=0)


@pytest.mark.parametrize("fmt", sorted(WRITERS))
def test_writer_round_trip(tmp_path, fmt):
    model = _model()
    path = WRITERS[fmt](model, tmp_path / f"m.{fmt}")
    _compare(read(path), model, PRECISION[fmt])
    assert sorted(p.name for p in tmp_path.iterdir()) == [f"m.{fmt}"]  # no temporary left


def test_dxf_round_trip_and_refuses_surfaces(tmp_path):
    _compare(read(write_dxf(_model(False), tmp_path / "c.dxf")), _model(False), 0.0)
    with pytest.raises(CadReadError, match="DXF has no NURBS surfaces"):
        write_dxf(_model(), tmp_path / "s.dxf")
    assert not (tmp_path / "s.dxf").exists()


@pytest.mark.parametrize("fmt", ["step", "iges", "brep"])
def test_opencascade_prints_nothing(tmp_path, capfd, fmt):
    path = WRITERS[fmt](_model(), tmp_path / f"m.{fmt}")
    read(path)
    bad = tmp_path / f"bad.{fmt}"
    bad.write_text(path.read_text()[:300])
    with pytest.raises(CadReadError):
        read(bad)
    out, _ = capfd.readouterr()
    assert out == ""
