"""``icada plot``: every mode through icada.cli.main in-process, outputs checked for content."""

from __future__ import annotations

import numpy as np
import pytest

from icada.cli import main
from tests.test_viz import jump_mesh, stretched, write_results


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("plot")
    mesh = jump_mesh()
    mesh.save(d / "mesh.h5")
    times = np.array([0.0, 0.5, 1.0])
    es = [stretched(mesh, (1 + t * 0.01, 1 + t * 0.03)) for t in times]
    omega = np.stack([times, -times], axis=1)
    write_results(d / "run.h5", mesh, es, times, {"driven_omega": omega[:, :1],
                                                  "tip": omega})
    return d


def _png(path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def test_field_picture_at_a_time(files, capsys):
    out = files / "strain.png"
    assert main(["plot", str(files / "run.h5"), "--field", "exx", "--time", "0.4",
                 "-o", str(out), "--size", "400x250"]) == 0
    assert "exx at t = 0.5 s" in capsys.readouterr().out  # nearest output time
    img = _png(out)
    assert img.shape == (250, 400, 3)
    row = img[125]
    fg = np.flatnonzero(np.any(row != 255, axis=-1))
    mid = 0.5 * (fg[0] + fg[-1])
    left, right = row[int(fg[0] + mid) // 2], row[int(mid + fg[-1]) // 2]
    assert np.abs(left.astype(int) - right.astype(int)).max() > 40  # the jump shows


def test_mesh_picture_and_snapshots(files, capsys):
    assert main(["plot", str(files / "mesh.h5"), "-o", str(files / "mesh.png")]) == 0
    assert "mesh of 2 cable2d elements" in capsys.readouterr().out
    assert np.any(_png(files / "mesh.png") != 255)
    assert main(["plot", str(files / "run.h5"), "--snapshots", "2", "--magnify", "10",
                 "--field", "disp", "-o", str(files / "snap.png"), "--size", "300x200"]) == 0
    assert "disp at t = 0, 1 s" in capsys.readouterr().out


def test_probe_and_along_plots(files, capsys):
    run = str(files / "run.h5")
    assert main(["plot", run, "--probe", "driven_omega", "-o", str(files / "w.png")]) == 0
    assert _png(files / "w.png").shape == (500, 800, 3)
    assert main(["plot", run, run, run, "--along", "exx", "--time", "1.0", "--labels",
                 "C1,C0,chain", "-o", str(files / "cmp.svg")]) == 0
    svg = (files / "cmp.svg").read_text()
    assert svg.count("<path") > 10 and all(k in svg for k in ("C1", "C0", "chain"))
    assert "exx along the arc length, t = 1 s" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--field", "eyy"], "field 'eyy' is not defined for cable2d elements"),
        (["--probe", "nope"], "no probe 'nope' (probes: driven_omega, tip)"),
        (["--time", "9"], "time 9 is outside the output times 0 .. 1 s"),
        (["--field", "exx", "-o", "x.jpg"], "pictures are written as .png"),
        (["-o", "x.mp4"], "MP4 needs the package 'imageio'"),
    ],
)
def test_errors_are_one_line(files, capsys, argv, message):
    import importlib.util

    if "mp4" in argv[-1] and importlib.util.find_spec("imageio_ffmpeg") is not None:
        pytest.skip("imageio-ffmpeg is installed")
    if "-o" not in argv:
        argv = [*argv, "-o", str(files / "err.png")]
    else:
        argv = [a if a not in ("x.jpg", "x.mp4") else str(files / a) for a in argv]
    assert main(["plot", str(files / "run.h5"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("icada: error: ") and message in err and err.count("\n") == 1


def test_two_files_need_a_line_plot(files, capsys):
    run = str(files / "run.h5")
    assert main(["plot", run, run, "-o", str(files / "two.png")]) == 2
    assert "pictures take one file, got 2" in capsys.readouterr().err


SHAKE = """
[geometry]
type = "straight"
length = 1.0
n_elements = 2
[element]
type = "cable2d"
[material]
E = 2e7
rho = 1000.0
[section]
width = 0.01
height = 0.01
[force]
model = "cable-eb"
[functions.shake]
type = "sine"
amplitude = 0.05
frequency = 2.0
[joints.base]
type = "prescribed"
at = "start"
x = "shake"
y = 0.0
[integrator]
method = "hht"
step = 0.01
[output]
t_end = 0.2
n_outputs = 5
[probes.base]
quantity = "position"
at = "start"
"""


def test_simulated_base_excitation_is_drawn_where_the_probe_saw_it(tmp_path, capsys):
    """icada simulate records q (without the prescribed base) and a position probe of the base;
    the reader's e(t) = B q + b(t) must put the base where the probe recorded it."""
    from icada.viz import load_run

    (tmp_path / "shake.toml").write_text(SHAKE)
    assert main(["simulate", str(tmp_path / "shake.toml"), "-o", str(tmp_path / "r.h5"),
                 "--quiet"]) == 0
    run = load_run(tmp_path / "r.h5")
    t, base = run.probe("base")
    assert run.notes == () and np.ptp(base[:, 0]) > 0.04  # the base really moves
    assert np.allclose(run.e[:, :2], base, atol=1e-12)
    assert np.allclose(base[:, 0], 0.05 * np.sin(4 * np.pi * t), atol=1e-12)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--snapshots", "0"], "argument --snapshots: must be an integer >= 1, got '0'"),
        (["--along", "exx", "--component", "1"], "--component selects a probe component"),
        (["--probe", "tip", "--probe", "driven_omega"], "--probe given twice"),
        (["--probe", "tip", "--time", "0.5"], "--probe plots every output time"),
        (["--size", "big"], "argument --size: must be WIDTHxHEIGHT in pixels"),
        (["--magnify", "nan"], "argument --magnify: must be a finite number, got 'nan'"),
    ],
)
def test_ignored_options_are_refused_with_readable_names(files, capsys, argv, message):
    out = files / "never.png"
    assert main(["plot", str(files / "run.h5"), *argv, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "_size" not in err, err
    assert not out.exists()


def test_probe_plot_has_units_component_names_and_an_envelope_when_crowded(tmp_path):
    """Recorded unit and component names label the plot; 400 unnamed values become one band
    whose edges are the per-time min and max and whose line is the mean (numpy reference)."""
    from icada.viz import load_run, probe_figure
    from tests.test_viz import jump_mesh

    mesh = jump_mesh()
    times = np.linspace(0.0, 1.0, 4)
    rng = np.random.default_rng(0)
    many = rng.normal(size=(4, 400))
    info = {"tip": {"unit": "m", "components": ["x", "y"]}, "many": {"unit": "-"}}
    path = write_results(tmp_path / "r.h5", mesh, [mesh.e0] * 4, times,
                         {"tip": np.stack([times, -times], 1), "many": many}, probe_info=info)
    run = load_run(path)
    ax = probe_figure([run], "tip").axes[0]
    assert ax.get_ylabel() == "tip [m]"
    assert [ln.get_label() for ln in ax.lines] == ["r x", "r y"]
    ax = probe_figure([run], "many").axes[0]
    assert len(ax.lines) == 1 and np.allclose(ax.lines[0].get_ydata(), many.mean(axis=1))
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    assert np.isclose(band.max(), many.max()) and np.isclose(band.min(), many.min())
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["r mean of 400", "r min..max"]


def test_crafted_results_are_refused_by_plot_and_export(tmp_path, capsys):
    """An external link into another file, a truncated file: one line, exit 2, nothing drawn."""
    import h5py

    from tests.test_viz import jump_mesh

    mesh = jump_mesh()
    secret = tmp_path / "secret.h5"
    with h5py.File(secret, "w") as f:
        f["q"] = np.zeros((1, mesh.n_dof))
    linked = write_results(tmp_path / "l.h5", mesh, [mesh.e0], [0.0])
    with h5py.File(linked, "a") as f:
        f["mesh/extra"] = h5py.ExternalLink(str(secret), "q")
    cut = tmp_path / "cut.h5"
    data = write_results(tmp_path / "full.h5", mesh, [mesh.e0] * 3, [0.0, 0.5, 1.0]).read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    for path, match in [(linked, "/mesh/extra is an external link"), (cut, "truncated file")]:
        for argv in (["plot", str(path), "-o", str(tmp_path / "p.png")],
                     ["export", str(path), "-o", str(tmp_path / "p.xdmf")]):
            assert main(argv) == 2
            err = capsys.readouterr().err
            assert err.count("\n") == 1 and match in err, err
    assert not (tmp_path / "p.png").exists() and not (tmp_path / "p.xdmf").exists()
