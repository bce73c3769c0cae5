"""``icada inspect`` end to end: the committed samples in every format, and malformed files.

Expected numbers come from the control polygons in samples/make_samples.py, worked by hand:
chain joints (P3-P2, P4-P3) = ((.05,-.01), (.05,.05)) -> atan(1.5); (P6-P5, P7-P6) =
((.05,.05), (.05,-.03)) -> atan(4). The crease: at the apex row of the roof (the control point the
u = 0.5 line interpolates) the legs (a, 0, ±b) and the line tangent (0, 1, c) give normals
(∓b, -ac, a), so cos θ = (a² c² + a² - b²)/(a² c² + a² + b²); the bend's slope c grows with v, so
the jump is largest at v = 0, where c is the first leg of the apex row (read from crease.json).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from icada.cli import main

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "samples"
MALFORMED = sorted((ROOT / "tests" / "data" / "malformed").glob("*"))
CURVE_EXT = ("step", "iges", "brep", "3dm", "dxf", "json")
SURFACE_EXT = ("step", "iges", "brep", "3dm", "json")
CHAIN_ANGLES = [math.degrees(math.atan(1.5)), math.degrees(math.atan(4.0))]


def inspect_json(path: Path, capsys) -> dict:
    assert main(["inspect", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.count("\n") == 1  # exactly one JSON object on one line
    return json.loads(out)


def sample(name: str, ext: str) -> Path:
    path = SAMPLES / f"{name}.{ext}"
    assert path.exists(), f"{path} is missing (python samples/make_samples.py regenerates it)"
    return path


def codes(data: dict) -> list[tuple[str, str]]:
    return [(f["code"], f["entity"]) for f in data["flags"]]


@pytest.mark.parametrize("ext", CURVE_EXT)
def test_chain(ext, capsys):
    data = inspect_json(sample("chain", ext), capsys)
    assert data["format"] == ext.upper() and data["metres_per_unit"] == pytest.approx(1.0)
    (e,) = data["entities"]
    assert (e["kind"], e["degree"], e["rational"], e["closed"]) == ("curve", [3], False, False)
    bps = e["breakpoints"]
    assert [(b["u"], b["multiplicity"], b["continuity"], b["tangent_continuous"]) for b in bps] == [
        (pytest.approx(1.0), 3, 0, False),
        (pytest.approx(2.0), 3, 0, False),
    ]
    np.testing.assert_allclose([b["kink_angle_deg"] for b in bps], CHAIN_ANGLES, atol=1e-7)
    sd = [f for f in data["flags"] if f["code"] == "structural-discontinuity"]
    assert [f["severity"] for f in sd] == ["warning", "warning"]
    assert data["junctions"] == []


@pytest.mark.parametrize("ext", CURVE_EXT)
def test_tframe(ext, capsys):
    data = inspect_json(sample("tframe", ext), capsys)
    (j,) = data["junctions"]
    assert j["kind"] == "T"
    np.testing.assert_allclose(j["point"], [0, 0, 0], atol=1e-9)
    # Ids are the file's names or the file order (left, right, leg as written).
    left, right, leg = (e["id"] for e in data["entities"])
    members = sorted((m["entity"], m["at"]) for m in j["members"])
    assert members == sorted([(left, "end"), (leg, "start"), (right, "start")])
    assert [c for c in codes(data) if c[0] == "t-junction"] == [("t-junction", leg)]


@pytest.mark.parametrize("ext", CURVE_EXT)
def test_circle(ext, capsys):
    data = inspect_json(sample("circle", ext), capsys)
    (e,) = data["entities"]
    assert e["rational"] and e["closed"] and e["degree"] == [2]
    assert [
        (b["multiplicity"], b["continuity"], b["tangent_continuous"]) for b in e["breakpoints"]
    ] == [(2, 0, True)] * 3
    assert e["length"] == pytest.approx(2 * math.pi * 0.058, rel=1e-7)
    assert "structural-discontinuity" not in {c for c, _ in codes(data)}
    assert ("rational", e["id"]) in codes(data) and data["junctions"] == []


@pytest.mark.parametrize("ext", CURVE_EXT)
def test_belt_reports_declared_periodic(ext, capsys):
    data = inspect_json(sample("belt", ext), capsys)
    (e,) = data["entities"]
    assert e["periodic"] is True and e["closed"] is True
    assert all(b["tangent_continuous"] for b in e["breakpoints"])
    # BREP declares no unit, so a unit flag may appear; nothing else is worth saying.
    assert [c for c in codes(data) if c[0] != "unit"] == [] and data["junctions"] == []


def crease_angle() -> float:
    """Largest normal jump along the crease, by hand from the JSON sample's control net."""
    net = np.array(
        json.loads(sample("crease", "json").read_text())["entities"][0]["control_points"]
    )
    apex = net[3]  # u-knot 0.5 of multiplicity 3 in a 7-row cubic: the curve passes through row 3
    legs_y, legs_z = np.diff(apex[:, 1]), np.diff(apex[:, 2])
    assert np.all(np.diff(legs_z / legs_y) > 0)  # the slope c grows with v: maximum at v = 0
    a, b = net[3, 0, 0] - net[2, 0, 0], net[3, 0, 2] - net[2, 0, 2]
    assert np.allclose(net[4, 0] - net[3, 0], [a, 0, -b])  # a symmetric ridge
    c = legs_z[0] / legs_y[0]
    return math.degrees(
        math.acos((a * a * c * c + a * a - b * b) / (a * a * c * c + a * a + b * b))
    )


@pytest.mark.parametrize("ext", SURFACE_EXT)
def test_crease(ext, capsys):
    data = inspect_json(sample("crease", ext), capsys)
    (e,) = data["entities"]
    assert e["kind"] == "surface" and e["degree"] == [3, 3]
    (ku,) = e["breakpoints_u"]
    assert (ku["multiplicity"], ku["continuity"], ku["tangent_plane_continuous"]) == (3, 0, False)
    assert ku["u"] == pytest.approx(0.5) and ku["kink_angle_deg"] == pytest.approx(
        crease_angle(), abs=1e-7
    )
    assert ("structural-discontinuity", e["id"]) in codes(data)


@pytest.mark.parametrize("ext", SURFACE_EXT)
def test_strip_is_smooth(ext, capsys):
    data = inspect_json(sample("strip", ext), capsys)
    (e,) = data["entities"]
    assert e["n_bezier_segments"] == [2, 1]
    assert [b["tangent_plane_continuous"] for b in e["breakpoints_u"]] == [True]


def test_chain_in_millimetres(capsys):
    data = inspect_json(sample("chain_mm", "step"), capsys)
    assert data["length_unit"].lower() in ("mm", "millimetre") and data[
        "metres_per_unit"
    ] == pytest.approx(1e-3)
    assert ("unit", "") in codes(data)
    np.testing.assert_allclose(
        [b["kink_angle_deg"] for b in data["entities"][0]["breakpoints"]], CHAIN_ANGLES, atol=1e-7
    )


def test_table_output(capsys):
    assert main(["inspect", str(sample("tframe", "json"))]) == 0
    out = capsys.readouterr().out
    assert "junctions" in out and "t-junction" in out and "leg" in out


def test_written_json_model(tmp_path, capsys):
    """Independent of the sample files: a model written with write_json and read back."""
    from icada.geometry import BSplineCurve
    from icada.geometry.model import CadModel, Entity
    from icada.io import write_json

    c = BSplineCurve(1, [0, 0, 1, 2, 2], [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    path = write_json(
        CadModel("l.json", "json", "mm", 1e-3, (Entity("ell", c),)), tmp_path / "l.json"
    )
    data = inspect_json(path, capsys)
    (b,) = data["entities"][0]["breakpoints"]
    assert (b["u"], b["continuity"], b["kink_angle_deg"]) == (
        1.0,
        0,
        pytest.approx(90.0, abs=1e-12),
    )
    assert data["entities"][0]["length"] == pytest.approx(2e-3)


def test_malformed_files_are_there():
    # Guards the parametrisation below against silently collecting nothing.
    assert len(MALFORMED) >= 10


@pytest.mark.parametrize("path", MALFORMED, ids=lambda p: p.name)
def test_malformed_one_line_exit_2(path, capsys):
    assert main(["inspect", str(path), "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("icada: error: ")
    assert path.name in err  # the message names the file


@pytest.mark.parametrize("argv", [["missing.step"], ["x.unknownsuffix"]])
def test_bad_paths_exit_2(argv, capsys, tmp_path):
    if argv[0].endswith("suffix"):
        (tmp_path / argv[0]).write_text("x")
    assert main(["inspect", str(tmp_path / argv[0])]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and str(tmp_path / argv[0]) in err


def test_subprocess_has_no_traceback():
    # Subprocesses are slow (a fresh interpreter imports OpenCascade): one error, one clean run.
    bad = ROOT / "tests" / "data" / "malformed" / "truncated.iges"
    proc = subprocess.run(
        [sys.executable, "-m", "icada.cli", "inspect", str(bad)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


def test_subprocess_json_is_the_only_stdout():
    # The OpenCascade readers print progress from C++ to fd 1; --json must stay one clean object.
    path = sample("chain", "iges")
    proc = subprocess.run(
        [sys.executable, "-m", "icada.cli", "inspect", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0 and proc.stdout.count("\n") == 1
    data = json.loads(proc.stdout)
    np.testing.assert_allclose(
        [b["kink_angle_deg"] for b in data["entities"][0]["breakpoints"]], CHAIN_ANGLES, atol=1e-7
    )
