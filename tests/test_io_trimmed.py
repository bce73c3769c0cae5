"""Trimmed faces (IGES 144/142/126, STEP/BREP faces with wires): one entity per face with its
trim loop, no loop curve as a separate entity, shared edges between faces.

References: the generator's definitions (samples/make_samples.py: ``sheet``, ``sheet_c1``) and
the sheet's construction (the faces meet along the segment x = 0.3, z = 0, y in [0, 0.3]).
IGES prints 10 significant digits, hence the 1e-9 tolerance there.
"""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from icada.errors import CadReadError
from icada.io import read, write_iges, write_step
from icada.io._precheck import check_iges, compare_iges

SAMPLES = Path(__file__).resolve().parents[1] / "samples"
_spec = importlib.util.spec_from_file_location("make_samples", SAMPLES / "make_samples.py")
GEN = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(GEN)
TOL = {"iges": 1e-9, "step": 1e-12, "brep": 1e-12}
FILES = [(name, fmt) for name in ("sheet", "sheet_c1") for fmt in ("iges", "step", "brep")]


def _ends(curve) -> np.ndarray:
    a, b = curve.domain
    return np.asarray(curve.evaluate(np.array([a, b])))


@pytest.mark.parametrize(("name", "fmt"), FILES)
def test_two_face_sheet_is_two_faces_and_one_shared_edge(name, fmt):
    model = read(SAMPLES / f"{name}.{fmt}")
    want = GEN.trimmed()[name]
    assert [e.kind for e in model.entities] == ["surface", "surface"]  # no curve entities
    assert len(model.edges) == 1
    for got, ref in zip(model.entities, want.entities, strict=True):
        np.testing.assert_allclose(got.geometry.control_points, ref.geometry.control_points,
                                   rtol=0, atol=TOL[fmt])
        assert len(got.trim) == 4
        corners = {tuple(np.round(p, 9)) for c in got.trim for p in _ends(c.geometry)}
        ref_c = {tuple(np.round(p, 9)) for c in ref.trim for p in _ends(c.geometry)}
        assert corners == ref_c
    (fa, ka), (fb, kb) = model.edges[0].members
    assert {fa, fb} == set(model.ids)
    ends = _ends(model.entity(fa).trim[ka].geometry)
    assert sorted(map(tuple, np.round(ends, 9))) == [(0.3, 0.0, 0.0), (0.3, 0.3, 0.0)]
    other = _ends(model.entity(fb).trim[kb].geometry)
    assert min(np.abs(other - ends).max(), np.abs(other[::-1] - ends).max()) <= TOL[fmt]


def test_iges_file_holds_the_trim_records():
    """The sample really is 144 -> 142 -> 126 (what CAD systems write for a face)."""
    lines = (SAMPLES / "sheet.iges").read_text().splitlines()
    types = [int(ln[:8]) for ln in lines if ln[72] == "D"][::2]
    assert types.count(144) == 2 and types.count(142) == 2 and types.count(126) == 8


def test_post_check_compares_trim_curves_with_the_file(tmp_path):
    file = str(SAMPLES / "sheet.iges")
    model = read(file)
    face = model.entities[0]
    c = face.trim[1]
    moved = dataclasses.replace(c, geometry=c.geometry.transformed(translation=[0, 0, 1e-6]))
    bad = dataclasses.replace(face, trim=(face.trim[0], moved) + face.trim[2:])
    broken = dataclasses.replace(model, entities=(bad,) + model.entities[1:])
    compare_iges(file, check_iges(file).iges, model)  # the read model matches its records
    with pytest.raises(CadReadError, match=f"{c.id}: the CAD kernel's knots"):
        compare_iges(file, check_iges(file).iges, broken)


def test_step_and_iges_round_trip_keep_the_join(tmp_path):
    model = read(SAMPLES / "sheet.iges")
    again = read(write_iges(read(write_step(model, tmp_path / "s.step")), tmp_path / "s.iges"))
    assert [e.kind for e in again.entities] == ["surface", "surface"]
    assert len(again.edges) == 1
    for a, b in zip(model.entities, again.entities, strict=True):
        np.testing.assert_allclose(a.geometry.control_points, b.geometry.control_points,
                                   atol=1e-9)
