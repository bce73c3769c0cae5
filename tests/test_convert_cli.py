"""``icada convert`` on the committed samples: JSON summary, mesh file, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from icada.cli import main
from solver.mesh import Mesh

KEYS = {
    "file",
    "element",
    "n_elements",
    "n_nodes",
    "n_coordinates",
    "n_dof",
    "geometry_error",
    "exact",
    "tolerance",
    "constraints",
    "junctions",
    "flags",
}


def run_json(capsys, *argv):
    assert main(["convert", *argv, "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    return json.loads(out)


@pytest.mark.parametrize(
    "name", ["belt.json", "belt.dxf", "chain.json", "chain.3dm", "tframe.json", "circle.json"]
)
def test_samples_json(tmp_path, capsys, name):
    out = tmp_path / "m.h5"
    s = run_json(capsys, f"samples/{name}", "-o", str(out), "--tol", "1e-5")
    assert set(s) == KEYS
    mesh = Mesh.load(out)
    assert (s["n_dof"], s["n_nodes"], s["n_elements"]) == (
        mesh.n_dof,
        mesh.n_nodes,
        mesh.n_elements,
    )
    assert s["n_coordinates"] == mesh.n_coordinates
    assert s["element"] == mesh.element.name == "cable2d"
    if name.startswith("circle"):
        assert not s["exact"] and s["geometry_error"] <= 1e-5
    else:
        assert s["exact"] and s["geometry_error"] < 1e-12


def test_expected_numbers(tmp_path, capsys):
    belt = run_json(capsys, "samples/belt.json", "-o", str(tmp_path / "b.h5"))
    assert belt["n_dof"] == 2 * 8 and belt["constraints"] == {"c2": 8}  # 8 distinct control points
    relaxed = run_json(capsys, "samples/belt.json", "-o", str(tmp_path / "b.h5"), "--relax-c2")
    assert relaxed["n_dof"] == 4 * 8 and relaxed["constraints"] == {"c1": 8}
    chain = run_json(capsys, "samples/chain.json", "-o", str(tmp_path / "c.h5"), "--kinks", "pin")
    assert chain["n_dof"] == 2 * 10 and chain["constraints"] == {"pin": 2}
    beam = run_json(
        capsys, "samples/chain.json", "-o", str(tmp_path / "c.h5"), "--element", "beam3d"
    )
    assert beam["element"] == "beam3d" and beam["constraints"] == {"rigid": 2}
    frame = run_json(
        capsys, "samples/tframe.json", "-o", str(tmp_path / "t.h5"), "--junctions", "pin"
    )
    assert sorted(j["joint"] for j in frame["junctions"]) == [
        "pin",
        "rigid",
    ]  # the smooth pair stays rigid


def test_surface_samples(tmp_path, capsys):
    strip = run_json(capsys, "samples/strip.step", "-o", str(tmp_path / "s.h5"))
    assert strip["element"] == "beam3d" and strip["exact"]
    assert any("reduced element" in f for f in strip["flags"])
    crease = run_json(capsys, "samples/crease.json", "-o", str(tmp_path / "c.h5"), "--kinks", "pin")
    assert crease["element"] == "plate" and crease["constraints"] == {"belt": 2} and crease["exact"]
    assert Mesh.load(tmp_path / "c.h5").n_dof == crease["n_dof"] == 84


def test_mm_file_is_converted_to_metres(tmp_path, capsys):
    m = run_json(capsys, "samples/chain.json", "-o", str(tmp_path / "a.h5"))
    mm = run_json(capsys, "samples/chain_mm.step", "-o", str(tmp_path / "b.h5"))
    a, b = Mesh.load(tmp_path / "a.h5"), Mesh.load(tmp_path / "b.h5")
    np.testing.assert_allclose(b.sizes, a.sizes, rtol=1e-9)
    assert mm["n_dof"] == m["n_dof"]


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["samples/circle.json"], "give a tolerance"),
        (["samples/circle.json", "--tol", "-1"], "--tol"),
        (["samples/chain.json", "--kinks", "glue"], "--kinks"),
        (["samples/chain.json", "--kinks", "error"], "kink discontinuity"),
        (["samples/chain.json", "--element", "cable3d"], "beam3d"),
        (["samples/crease.json", "--element", "plate"], "structural crease"),
        (["samples/strip.json", "--element", "cable2d"], "cannot represent a surface"),
        (["samples/missing.json"], "no such file"),
    ],
)
def test_errors_are_one_line_exit_2(tmp_path, capsys, argv, needle):
    assert main(["convert", *argv, "-o", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("icada: error: ") and err.count("\n") == 1 and needle in err
    assert not (tmp_path / "x.h5").exists()


def test_output_suffix_and_table(tmp_path, capsys):
    assert main(["convert", "samples/chain.json", "-o", str(tmp_path / "x.txt")]) == 2
    assert "must end in .h5" in capsys.readouterr().err
    assert main(["convert", "samples/chain.json", "-o", str(tmp_path / "x.h5")]) == 0
    text = capsys.readouterr().out
    assert "cable2d" in text and "rigid 2" in text


def test_subprocess_entry_point(tmp_path):
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "icada.cli",
            "convert",
            "samples/belt.json",
            "-o",
            str(tmp_path / "m.h5"),
            "--json",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["n_dof"] == 16


def test_several_surfaces_in_one_file(capsys, tmp_path):
    from icada.geometry import BSplineCurve, BSplineSurface
    from icada.geometry.model import CadModel, Entity
    from icada.io import read
    from icada.io.json import write_json

    crease = read("samples/crease.json").entities[0].geometry
    net, k = crease.control_points, [0.0] * 4 + [1.0] * 4
    halves = [BSplineSurface((3, 3), (k, k), net[rows]) for rows in (slice(0, 4), slice(3, 7))]
    ents = tuple(Entity(f"half{i}", h) for i, h in enumerate(halves))
    path = write_json(CadModel("two", "json", "m", 1.0, ents), tmp_path / "two.json")
    out = run_json(capsys, str(path), "-o", str(tmp_path / "two.h5"))
    assert out["element"] == "plate" and out["exact"] and out["n_dof"] == 2 * 48
    assert any("half0 and half1 touch but are not joined" in f for f in out["flags"])
    assert Mesh.load(tmp_path / "two.h5").n_elements == 2
    line = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0, 1], [1, 0, 1], [2, 1, 1], [3, 1, 1]])
    mixed = write_json(
        CadModel("mix", "json", "m", 1.0, ents[:1] + (Entity("line", line),)), tmp_path / "m.json"
    )
    assert main(["convert", str(mixed), "-o", str(tmp_path / "m.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "convert curves (line) and surface half0 separately" in err


def test_nurbs_surface_needs_and_meets_the_tolerance(capsys, tmp_path):
    from icada.geometry import BSplineSurface
    from icada.geometry.model import CadModel, Entity
    from icada.io.json import write_json

    arc = np.array([[2.0, 0], [2.0, 2.0], [0, 2.0]])
    cps = np.stack([np.column_stack([arc, np.full(3, z)]) for z in (0.0, 1.5)], axis=1)
    w = np.array([[1, 1], [np.sqrt(0.5)] * 2, [1, 1]])
    cyl = BSplineSurface((2, 1), ([0, 0, 0, 1, 1, 1], [0, 0, 1, 1]), cps, w)
    path = write_json(CadModel("cyl", "json", "m", 1.0, (Entity("cyl", cyl),)), tmp_path / "c.json")
    assert main(["convert", str(path), "-o", str(tmp_path / "c.h5")]) == 2
    assert "give a tolerance" in capsys.readouterr().err
    out = run_json(capsys, str(path), "-o", str(tmp_path / "c.h5"), "--tol", "1e-5")
    assert out["element"] == "beam3d" and not out["exact"] and out["tolerance"] == 1e-5
    assert out["geometry_error"] <= 1e-5 and out["n_elements"] == 16
    assert any("reduced element" in f for f in out["flags"])
    mesh = Mesh.load(tmp_path / "c.h5")
    rho = np.hypot(mesh.nodes[:, 0, 0], mesh.nodes[:, 0, 1])
    np.testing.assert_allclose(rho, 2.0, atol=1e-12)  # Hermite nodes lie on the cylinder
    plate = run_json(
        capsys, str(path), "-o", str(tmp_path / "p.h5"), "--tol", "1e-5", "--element", "plate"
    )
    assert plate["element"] == "plate" and plate["n_dof"] == 2 * out["n_dof"]
