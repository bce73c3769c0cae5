"""``icada export``: XDMF/HDF5 time series read back with meshio and with VTK's XDMF reader."""

from __future__ import annotations

import os

import numpy as np
import pytest

from icada.cli import main
from tests.test_viz import EPS, jump_mesh, stretched, write_results

TIMES = np.array([0.0, 0.5, 1.0])


@pytest.fixture(scope="module")
def run_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("export")
    mesh = jump_mesh()
    es = [stretched(mesh, (1 + t * 0.01, 1 + t * 0.03)) for t in TIMES]
    return write_results(d / "run.h5", mesh, es, TIMES)


def test_xdmf_time_series_reads_back_with_meshio(run_file, tmp_path, monkeypatch, capsys):
    import meshio

    work = tmp_path / "elsewhere"
    work.mkdir()
    monkeypatch.chdir(work)  # meshio issue #1442: the .h5 must not land in the cwd
    out = tmp_path / "paraview" / "out.xdmf"
    out.parent.mkdir()
    assert main(["export", str(run_file), "-o", str(out), "--samples", "5"]) == 0
    assert "3 output(s), 2 elements" in capsys.readouterr().out
    assert sorted(os.listdir(out.parent)) == ["out-data.h5", "out.xdmf"]
    assert os.listdir(work) == [] and os.getcwd() == str(work)
    with meshio.xdmf.TimeSeriesReader(str(out)) as r:
        points, cells = r.read_points_cells()
        assert points.shape == (10, 3) and cells[0].type == "line" and len(cells[0].data) == 8
        assert r.num_steps == 3
        t, data, _ = r.read_data(2)
    assert t == 1.0
    assert np.allclose(data["exx"][:5], EPS[0]) and np.allclose(data["exx"][5:], EPS[1])
    # points are the reference; displacement moves element 2's end to 1.01 + 1.03
    assert np.allclose(points[-1] + data["displacement"][-1], [2.04, 0.0, 0.0])
    assert np.allclose(data["element"], np.repeat([0.0, 1.0], 5))


def test_xdmf_reads_with_vtk(run_file, tmp_path):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXdmf2 import vtkXdmfReader

    out = tmp_path / "v.xdmf"
    assert main(["export", str(run_file), "-o", str(out), "--fields", "exx,disp"]) == 0
    reader = vtkXdmfReader()
    reader.SetFileName(str(out))
    reader.UpdateInformation()
    info = reader.GetOutputInformation(0)
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as sddp

    steps = info.Get(sddp.TIME_STEPS())
    assert np.allclose(steps, TIMES)
    reader.UpdateTimeStep(1.0)
    grid = reader.GetOutputDataObject(0)
    if grid.IsA("vtkMultiBlockDataSet"):  # meshio's layout: the time series + its static mesh
        name = grid.GetMetaData(0).Get(grid.NAME())
        assert name == "TimeSeries_meshio"
        grid = grid.GetBlock(0)
    exx = vtk_to_numpy(grid.GetPointData().GetArray("exx"))
    assert grid.GetNumberOfPoints() == 18 and np.allclose(exx, np.repeat(EPS, 9))
    assert grid.GetPointData().GetArray("eyy") is None  # only what --fields asked for


def test_vtu_snapshot_and_surface(run_file, tmp_path):
    import meshio

    out = tmp_path / "s.vtu"
    assert main(["export", str(run_file), "-o", str(out), "--surface", "--time", "0.5",
                 "--samples", "3"]) == 0
    m = meshio.read(out)
    assert m.cells[0].type == "quad" and len(m.cells[0].data) == 2 * 2
    assert np.isclose(m.points[:, 0].max(), 2.02)  # deformed at t = 0.5: 1.005 + 1.015
    assert np.allclose(np.ptp(m.points[:, 1]), 0.1)  # the ribbon has the section height


def test_export_errors(run_file, tmp_path, capsys):
    assert main(["export", str(run_file), "-o", str(tmp_path / "x.csv")]) == 2
    assert "export writes .xdmf (time series), .vtu or .vtk" in capsys.readouterr().err
    assert main(["export", str(run_file), "-o", str(tmp_path / "no" / "x.xdmf")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["export", str(run_file), "-o", str(tmp_path / "x.xdmf"), "--fields", "eyy"]) == 2
    assert "field 'eyy' is not defined for cable2d" in capsys.readouterr().err


def test_export_next_to_the_results_never_overwrites_them(run_file, tmp_path, capsys):
    """``export r.h5 -o r.xdmf`` works (the heavy data go to r-data.h5) and leaves r.h5 as it
    was; an unrelated X-data.h5, an HDF5 target and --time with .xdmf are refused in one line."""
    import meshio

    before = run_file.read_bytes()
    out = run_file.with_suffix(".xdmf")
    assert main(["export", str(run_file), "-o", str(out), "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    assert run_file.read_bytes() == before
    with meshio.xdmf.TimeSeriesReader(str(out)) as r:
        r.read_points_cells()
        assert r.num_steps == 3
    assert main(["export", str(run_file), "-o", str(out)]) == 0  # its own data file: replaced
    assert f"{out} exists; it is replaced" in capsys.readouterr().err
    (tmp_path / "x-data.h5").write_bytes(b"precious")
    for argv, match in [(["-o", str(tmp_path / "x.xdmf")], "not the data file of an icada export"),
                        (["-o", str(run_file)], "is an input of this command"),
                        (["-o", str(tmp_path / "y.xdmf"), "--time", "0.5"],
                         "a time applies to .vtu/.vtk snapshots"),
                        (["-o", str(tmp_path)], "is a directory")]:
        assert main(["export", str(run_file), *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and match in err, err
    assert (tmp_path / "x-data.h5").read_bytes() == b"precious"
    assert run_file.read_bytes() == before
