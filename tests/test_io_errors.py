"""Malformed files of every format raise CadReadError with one line that names the file."""

from __future__ import annotations

from pathlib import Path

import pytest

from icada.errors import CadReadError
from icada.io import read

MALFORMED = Path(__file__).resolve().parent / "data" / "malformed"
FILES = sorted(p for p in MALFORMED.iterdir() if p.is_file())
NEEDLES = {"truncated": ("truncated", "not a readable", "not valid JSON"),
           "wrong_knot_count": ("knot count",), "decreasing_knots": ("knots decrease",),
           "zero_weight": ("weights must be positive",),
           "negative_weight": ("weights must be positive",), "unknown_suffix": ("suffix",)}


def test_every_defect_exists_for_the_cli_tests():
    names = {p.name for p in FILES}
    required = {"truncated.step", "truncated.iges", "truncated.brep", "truncated.3dm",
                "truncated.dxf", "truncated.json", "wrong_knot_count.json",
                "wrong_knot_count.dxf", "wrong_knot_count.step", "decreasing_knots.dxf",
                "decreasing_knots.json", "decreasing_knots.step", "zero_weight.3dm",
                "zero_weight.json", "zero_weight.dxf", "zero_weight.step",
                "negative_weight.json", "negative_weight.dxf", "negative_weight.3dm"}
    assert required <= names


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_malformed_file_raises_one_line(path):
    with pytest.raises(CadReadError) as info:
        read(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{path}: ")
    assert any(n in msg for n in NEEDLES[path.stem]), msg


def test_entity_is_named_when_an_entity_is_bad():
    msg = ""
    try:
        read(MALFORMED / "zero_weight.json")
    except CadReadError as exc:
        msg = str(exc)
    path = MALFORMED / "zero_weight.json"
    assert msg == f"{path}: circle: weight 1 is 0.0, weights must be positive"


@pytest.mark.parametrize("suffix", [".step", ".iges", ".brep", ".3dm", ".dxf", ".json"])
def test_missing_file(tmp_path, suffix):
    with pytest.raises(CadReadError, match="no such file"):
        read(tmp_path / f"nothing{suffix}")


@pytest.mark.parametrize("suffix", [".step", ".iges", ".brep", ".3dm", ".dxf", ".json"])
def test_empty_file(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    with pytest.raises(CadReadError) as info:
        read(path)
    assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)
