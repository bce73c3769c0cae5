"""icada.viz: fields against closed forms, pictures checked pixel by pixel, plots by their lines.

References: uniform stretches/shears of straight elements (strains ½(λ²−1), Nanson ratio √(1+γ²)),
the kinematics module's global Green–Lagrange strain for an axis-aligned beam, the arc length of a
straight element with a non-unit gradient and of a circle of radius 0.058 m, and the colour map's
own colours for the rendered pixels (unlit planar ribbons show the colour-map colour exactly).
"""

from __future__ import annotations

import numpy as np
import pytest

from icada.errors import IcadaError
from icada.viz import (
    FIELDS,
    Body,
    Pulley,
    along_figure,
    available_fields,
    field_values,
    load_run,
    local_strain,
    probe_figure,
    render_configurations,
    render_mesh,
    write_frames,
    write_mesh_group,
)
from icada.viz._fields import arc_length
from solver.elements import Beam2D, Beam3D, Cable2D, Plate, Section
from solver.kinematics import green_lagrange
from solver.mesh import Mesh
from solver.results import ResultWriter

LAMBDA = (1.01, 1.03)  # stretches of the two pinned elements
EPS = tuple(0.5 * (lam**2 - 1.0) for lam in LAMBDA)  # 0.01005, 0.03045
WHITE = np.array([255, 255, 255])


# ------------------------------------------------------------------------------------ helpers
def jump_mesh(element=None) -> Mesh:
    """Two 1 m cables joined by a pin (own node copies), ribbon height 0.1 m."""
    el = element or Cable2D(Section.rectangle(0.1, 0.1))
    return Mesh.straight(el, 2.0, 2, joint="pin")


def stretched(mesh: Mesh, lams=LAMBDA) -> np.ndarray:
    """Element k uniformly stretched by lams[k] along x, elements still pinned end to end."""
    nodes = mesh.nodes.copy()
    x0 = 0.0
    for k, lam in enumerate(lams):
        a, b = mesh.connectivity[k]
        nodes[a, 0], nodes[b, 0] = [x0, 0.0], [x0 + lam * mesh.sizes[k], 0.0]
        nodes[[a, b], 1] = [lam, 0.0]
        x0 += lam * mesh.sizes[k]
    return nodes.ravel()


def write_results(path, mesh: Mesh, es: list[np.ndarray], times, probes=None, settings=None,
                  **writer):
    """A results file through solver.results with the mesh in /mesh (write_mesh_group)."""
    w = ResultWriter(path, mesh_writer=lambda g: write_mesh_group(mesh, g), **writer)
    shapes = {k: np.shape(v[0]) for k, v in (probes or {}).items()}
    w.open(mesh.n_dof, shapes, settings or {"method": "HHT"})
    for k, (t, e) in enumerate(zip(times, es, strict=True)):
        q = mesh.constraints.reduce(e)
        w.append(t, q, 0 * q, {n: v[k] for n, v in (probes or {}).items()})
    w.close()
    return path


def _foreground(img: np.ndarray) -> np.ndarray:
    return np.any(img != WHITE, axis=-1)


def _cmap_rgb(name: str, value: float, lo: float, hi: float) -> np.ndarray:
    import matplotlib

    return 255.0 * np.array(matplotlib.colormaps[name]((value - lo) / (hi - lo))[:3])


# ------------------------------------------------------------------------------------- fields
def test_local_strain_matches_global_for_axis_aligned_beam():
    mesh = Mesh.straight(Beam2D(Section.rectangle(0.1, 0.2)), 1.0, 3)
    rng = np.random.default_rng(1)
    e = mesh.e0 + 0.05 * rng.standard_normal(mesh.n_coordinates)
    x = np.array([[0.1, 0.03, 0.0], [0.25, -0.05, 0.0]])
    ee, e0 = mesh.element_coordinates(e), mesh.element_coordinates()
    ref = green_lagrange(mesh.element, ee, e0, mesh.sizes, x)
    assert np.allclose(local_strain(mesh.element, ee, e0, mesh.sizes, x), ref, atol=1e-13)


def test_local_strain_of_rotated_beam_is_in_its_own_frame():
    t = np.array([np.cos(0.5), np.sin(0.5)])
    n = np.array([-t[1], t[0]])
    mesh = Mesh.straight(Beam2D(Section.rectangle(0.1, 0.2)), 1.0, 2, direction=t)
    lam, mu = 1.2, 0.9
    nodes = mesh.nodes.copy()
    nodes[:, 0] = (nodes[:, 0] @ t)[:, None] * lam * t
    nodes[:, 1], nodes[:, 2] = lam * t, mu * n
    x = np.array([[0.2, 0.04, 0.0]])
    strain = {f: field_values(mesh, nodes.ravel(), f, x) for f in ("exx", "eyy", "exy")}
    assert np.allclose(strain["exx"], 0.5 * (lam**2 - 1))
    assert np.allclose(strain["eyy"], 0.5 * (mu**2 - 1))
    assert np.allclose(strain["exy"], 0.0, atol=1e-14)
    g = green_lagrange(mesh.element, mesh.element_coordinates(nodes.ravel()),
                       mesh.element_coordinates(), mesh.sizes, x)
    assert abs(g[0, 0, 0, 1]) > 1e-2  # the global tensor is not diagonal: the frame matters
    rigid = mesh.rigidly_moved(np.array([[0.6, -0.8], [0.8, 0.6]]), np.array([3.0, -1.0]))
    for f in ("exx", "eyy", "exy", "kappa"):
        assert np.allclose(field_values(mesh, rigid, f, x), 0.0, atol=1e-12)
    assert np.allclose(field_values(mesh, rigid, "area_ratio", x), 1.0)


def test_nanson_area_ratio():
    gamma = 0.3
    mesh = Mesh.straight(Beam2D(Section.rectangle(0.1, 0.2)), 1.0, 1)
    nodes = mesh.nodes.copy()
    nodes[:, 2] = [gamma, 1.0]  # shear: F = [[1, γ], [0, 1]], section line (0,1) -> (γ,1)
    x = np.array([[0.3, 0.05, 0.0]])
    assert np.allclose(field_values(mesh, nodes.ravel(), "area_ratio", x), np.hypot(1, gamma))
    m3 = Mesh.straight(Beam3D(Section.rectangle(0.1, 0.2)), 1.0, 1)
    n3 = m3.nodes.copy()
    n3[:, 1] *= 1.3  # axial stretch does not change the section
    n3[:, 2] *= 0.9
    n3[:, 3] *= 0.8
    assert np.allclose(field_values(m3, n3.ravel(), "area_ratio", x), 0.9 * 0.8)
    plate = Mesh.rectangle(Plate(thickness=0.01), 1.0, 0.5, 2, 1)
    npl = plate.nodes.copy()
    npl[:, 0, :2] *= [1.1, 0.7]
    npl[:, 1] *= 1.1
    npl[:, 2] *= 0.7
    assert np.allclose(field_values(plate, npl.ravel(), "area_ratio", x), 1.1 * 0.7)


def test_fields_of_the_pinned_jump_and_displacement():
    mesh = jump_mesh()
    e = stretched(mesh)
    x = np.array([[0.0, 0, 0], [0.5, 0, 0], [1.0, 0, 0]])
    assert np.allclose(field_values(mesh, e, "exx", x), np.array(EPS)[:, None])
    shift = mesh.rigidly_moved(np.eye(2), np.array([0.3, -0.4]))
    assert np.allclose(field_values(mesh, shift, "disp", x), 0.5)
    assert np.allclose(field_values(mesh, shift, "uy", x), -0.4)
    assert available_fields(mesh.element) == ("exx", "kappa", "disp", "ux", "uy", "element")
    with pytest.raises(IcadaError, match="field 'eyy' is not defined for cable2d"):
        field_values(mesh, e, "eyy", x)
    assert FIELDS["kappa"].unit == "1/m"


def test_arc_length():
    mesh = jump_mesh()
    nodes = mesh.nodes.copy()
    nodes[:, 1] = [2.5, 0.0]  # |R_x| = 2.5: the element of size 1 m is 2.5 m long
    nodes[:, 0, 0] = [0.0, 2.5, 2.5, 5.0]
    curved = Mesh(mesh.element, nodes, mesh.connectivity, mesh.sizes, mesh.joints)
    s = arc_length(curved, np.linspace(0, 1, 5))
    assert np.allclose(s[1], 2.5 + np.linspace(0, 2.5, 5))
    from icada.conversion import convert
    from icada.io import read

    circle = convert(read("samples/circle.json"), tol=1e-6).mesh
    total = arc_length(circle, np.array([0.0, 1.0]))[-1, -1]
    assert abs(total - 2 * np.pi * 0.058) < 1e-5


# ----------------------------------------------------------------------------------- pictures
def test_strain_picture_shows_the_jump_in_colour(tmp_path):
    mesh = jump_mesh()
    img = render_configurations(mesh, [stretched(mesh)], "exx", out=tmp_path / "jump.png")
    assert (tmp_path / "jump.png").stat().st_size > 1000
    fg = _foreground(img)
    assert 0.05 < fg.mean() < 0.5  # not blank, not flooded
    h, w, _ = img.shape
    row = img[h // 2]
    cols = np.flatnonzero(fg[h // 2])
    mid = 0.5 * (cols[0] + cols[-1])
    left = row[cols[(cols > cols[0] + 5) & (cols < mid - 5)]].astype(float)
    right = row[cols[(cols > mid + 5) & (cols < cols[-1] - 5)]].astype(float)
    m = max(EPS)
    for side, eps in ((left, EPS[0]), (right, EPS[1])):
        assert np.abs(side - side[0]).max() <= 1  # uniform strain: one colour per element
        assert np.abs(side[0] - _cmap_rgb("coolwarm", eps, -m, m)).max() < 4
    assert np.abs(left[0] - right[0]).max() > 60  # the two colours are far apart


def test_mesh_picture_colours_elements_and_marks_the_pin(tmp_path):
    import matplotlib

    mesh = jump_mesh()
    img = render_mesh(mesh, tmp_path / "mesh.png")
    tab = 255 * np.array(matplotlib.colormaps["tab20"].colors)[:2]
    flat = img.reshape(-1, 3).astype(float)
    for c in tab:  # each element (1 m × 0.1 m of a 2 m wide view) covers ~1.5 % of the picture
        assert np.mean(np.abs(flat - c).max(axis=1) < 3) > 0.01
    red = (img[..., 0] > 200) & (img[..., 1] < 40) & (img[..., 2] < 40)
    ys, xs = np.nonzero(red)
    h, w = red.shape
    near_pin = (np.abs(xs - w / 2) < 20) & (np.abs(ys - h / 2) < 20)
    assert near_pin.sum() > 20  # the pin marker sits at the joint, the middle of the picture


def test_snapshots_magnification_and_pulley_3d_not_blank():
    mesh = Mesh.straight(Beam3D(Section.rectangle(0.1, 0.1)), 2.0, 4)
    nodes = mesh.nodes.copy()
    nodes[:, 0, 2] += 0.02 * nodes[:, 0, 0] ** 2
    nodes[:, 1, 2] += 0.04 * nodes[:, 0, 0]
    img = render_configurations(mesh, [mesh.e0, nodes.ravel()], "disp", magnify=5.0,
                                extras=[Pulley((2.0, 0.0, -0.3), 0.2, (0, 1, 0), 0.05),
                                        Body((0.0, 0.0, 0.0), (0.2, 0.3, 0.3), 0.4)],
                                window_size=(320, 200))
    assert img.shape == (200, 320, 3)
    assert 0.03 < _foreground(img).mean() < 0.9
    with pytest.raises(IcadaError, match="magnification"):
        render_configurations(mesh, [mesh.e0], "disp", magnify=0.0)
    with pytest.raises(IcadaError, match="cannot draw str: expected Pulley or Body"):
        render_configurations(mesh, [mesh.e0], "disp", extras=["wheel"])
    with pytest.raises(IcadaError, match="Pulley: radius must be positive"):
        Pulley((0.0, 0.0, 0.0), -1.0)


# -------------------------------------------------------------------------------------- plots
def _runs(tmp_path):
    mesh = jump_mesh()
    times = np.array([0.0, 0.5, 1.0])
    es = [stretched(mesh, (1 + t * (LAMBDA[0] - 1), 1 + t * (LAMBDA[1] - 1))) for t in times]
    tip = np.stack([[e[-4], e[-3]] for e in es])
    a = write_results(tmp_path / "a.h5", mesh, es, times, {"tip": tip, "energy": times**2})
    b = write_results(tmp_path / "b.h5", mesh, es[::-1], times, {"tip": 2 * tip,
                                                                "energy": times})
    return load_run(a), load_run(b)


def test_run_reads_back_the_configurations(tmp_path):
    a, _ = _runs(tmp_path)
    assert a.kind == "results" and a.status == "complete"
    t, e = a.configuration(0.9)
    assert t == 1.0 and np.allclose(e, stretched(a.mesh))
    with pytest.raises(IcadaError, match="outside the output times"):
        a.configuration(5.0)
    with pytest.raises(IcadaError, match=r"no probe 'omega' \(probes: energy, tip\)"):
        a.probe("omega")


def test_probe_figure_lines(tmp_path):
    a, b = _runs(tmp_path)
    fig = probe_figure([a, b], "tip")
    ax = fig.axes[0]
    assert len(ax.lines) == 4  # 2 files × (x, y)
    assert [ln.get_label() for ln in ax.lines] == ["a x", "a y", "b x", "b y"]
    assert np.allclose(ax.lines[2].get_ydata(), 2 * a.probe("tip")[1][:, 0])
    fig = probe_figure([a, b], "energy", labels=["C1", "C0"])
    assert len(fig.axes[0].lines) == 2
    assert np.allclose(fig.axes[0].lines[0].get_ydata(), [0.0, 0.25, 1.0])
    assert fig.axes[0].get_xlabel() == "time t [s]"


def test_along_figure_shows_the_jump(tmp_path):
    a, b = _runs(tmp_path)
    fig = along_figure([a, b, a], "exx", time=1.0, labels=["C1", "chain", "again"])
    ax = fig.axes[0]
    data = [ln for ln in ax.lines if ln.get_gid() != "joint"]
    joints = [ln for ln in ax.lines if ln.get_gid() == "joint"]
    assert len(data) == 3 and len(joints) == 1
    assert np.allclose(joints[0].get_xdata(), 1.0)  # end of element 0 (reference arc length)
    s, y = data[0].get_xdata(), data[0].get_ydata()
    n = 17
    assert np.isnan(y[n]) and np.isnan(y[-1])  # a break after every element
    assert np.allclose(y[:n], EPS[0]) and np.allclose(y[n + 1 : -1], EPS[1])
    assert np.allclose(s[:n], np.linspace(0, 1, n)) and np.allclose(s[n + 1 : -1], 1 + s[:n])
    assert np.allclose(data[1].get_ydata()[:n], 0.0)  # b runs backwards: unstrained at t = 1
    assert ax.get_title() == "t = 1 s" and ax.get_ylabel() == "strain ε_xx [-]"


def test_gif_frames_and_missing_mp4_writer(tmp_path):
    from PIL import Image

    frames = [np.full((40, 60, 3), c, dtype=np.uint8) for c in (0, 120, 250)]
    out = write_frames(frames, tmp_path / "a.gif", fps=5)
    with Image.open(out) as im:
        assert im.n_frames == 3 and im.size == (60, 40)
        im.seek(1)
        assert abs(np.asarray(im.convert("RGB"))[0, 0, 0] - 120) <= 2
    import importlib.util

    if importlib.util.find_spec("imageio_ffmpeg") is None:
        with pytest.raises(IcadaError, match=r"MP4 needs the package 'imageio"):
            write_frames(frames, tmp_path / "a.mp4")
    with pytest.raises(IcadaError, match=r"\.gif or \.mp4"):
        write_frames(frames, tmp_path / "a.avi")


def test_animation_of_a_run(tmp_path):
    from PIL import Image

    from icada.viz import animate_run

    a, _ = _runs(tmp_path)
    out = animate_run(a, tmp_path / "run.gif", "exx", max_frames=2, window_size=(240, 150))
    with Image.open(out) as im:
        assert im.n_frames == 2 and im.size == (240, 150)
        first = np.asarray(im.convert("RGB")).astype(int)
        im.seek(1)
        last = np.asarray(im.convert("RGB")).astype(int)
    # t = 0 is unstrained (near-white ribbon), t = 1 carries the two strains: the frames differ
    assert np.abs(first - last).max() > 60
    assert _foreground(last.astype(np.uint8)).mean() > 0.02


def test_mesh_file_and_bad_files(tmp_path):
    mesh = jump_mesh()
    mesh.save(tmp_path / "m.h5")
    r = load_run(tmp_path / "m.h5")
    assert r.kind == "mesh" and r.times.tolist() == [0.0] and np.allclose(r.e[0], mesh.e0)
    assert [j.kind for j in r.mesh.joints] == ["pin"]
    (tmp_path / "x.h5").write_text("not hdf5")
    with pytest.raises(IcadaError, match="x.h5: not an HDF5 file"):
        load_run(tmp_path / "x.h5")
    with pytest.raises(IcadaError, match="nope.h5: no such file"):
        load_run(tmp_path / "nope.h5")


def test_sampler_matches_the_kinematics_module():
    from icada.viz._fields import FieldSampler
    from solver.kinematics import curvature

    mesh = Mesh.straight(Beam2D(Section.rectangle(0.1, 0.2)), 1.0, 3)
    rng = np.random.default_rng(7)
    e = mesh.e0 + 0.03 * rng.standard_normal(mesh.n_coordinates)
    x = np.array([[0.05, 0.0, 0.0], [0.2, 0.0, 0.0]])
    ee, e0 = mesh.element_coordinates(e), mesh.element_coordinates()
    sampler = FieldSampler(mesh, x)
    kappa = curvature(mesh.element, ee, mesh.sizes, x) - curvature(mesh.element, e0, mesh.sizes, x)
    assert np.allclose(sampler.values(e, "kappa"), kappa, rtol=1e-12, atol=1e-12)
    many = sampler.many(e, ["exx", "exy", "disp"])
    for name, v in many.items():
        assert np.allclose(v, field_values(mesh, e, name, x), atol=1e-15)


def test_prescribed_motion_stored_by_the_scene_writer(tmp_path):
    """A base excitation x(t) = 0.01 sin(2π t) is not in q: the writer stores b(t) (/outputs/b),
    the reader adds it; a format-1 file of the same scene is refused with a re-run message."""
    import h5py

    from icada.scenes import parse_scene
    from icada.scenes.builder import build
    from solver.results import picture_outputs

    doc = {
        "geometry": {"type": "straight", "length": 1.0, "n_elements": 2},
        "element": {"type": "cable2d"},
        "material": {"E": 2e7, "rho": 1000.0},
        "section": {"width": 0.01, "height": 0.01},
        "force": {"model": "cable-eb"},
        "functions": {"shake": {"type": "sine", "amplitude": 0.01, "frequency": 1.0}},
        "joints": {"base": {"type": "prescribed", "at": "start", "x": "shake", "y": 0.0}},
        "integrator": {"method": "hht", "step": 0.01},
        "output": {"t_end": 1.0, "n_outputs": 5},
    }
    b = build(parse_scene(doc, tmp_path / "s.toml"))
    mesh = b.mesh
    times = np.array([0.0, 0.25, 0.5])
    es = [mesh.e0] * 3  # q stays at q0; only b(t) moves the base
    settings = {"method": "HHT", "scene": doc}
    path = write_results(tmp_path / "r.h5", mesh, es, times, settings=settings,
                         **picture_outputs(b.model))
    run = load_run(path)
    assert run.notes == () and run.pulleys() == []
    assert np.allclose(run.e[:, 0], 0.01 * np.sin(2 * np.pi * times), atol=1e-15)
    assert np.allclose(run.e[:, 2:], mesh.e0[2:])
    old = write_results(tmp_path / "old.h5", mesh, es, times, settings=settings)
    with h5py.File(old, "a") as f:
        del f["outputs"], f["bodies"]
        f.attrs["format_version"] = 1
    with pytest.raises(IcadaError, match=r"old.h5: written by an older icada .* re-run the scene"):
        load_run(old)


def test_viz_never_imports_the_scenes():
    """Pictures come from the results file alone: no module of icada.viz imports icada.scenes."""
    import ast
    import pathlib

    import icada.viz

    for p in pathlib.Path(icada.viz.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(p.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.startswith("icada.scenes") for n in names), p.name


def test_bent_cable_ribbon_has_euler_bernoulli_fibre_strains():
    """A 1 m cable bent onto an arc of radius R (arc length kept): ε(y) = ε(0) − y / R."""
    from icada.viz._surface import element_surface

    R, n = 2.0, 8
    mesh = Mesh.straight(Cable2D(Section.rectangle(0.01, 0.02)), 1.0, n)
    s = mesh.nodes[:, 0, 0]
    th = s / R
    nodes = mesh.nodes.copy()
    nodes[:, 0] = np.stack([R * np.sin(th), R * (1 - np.cos(th))], axis=1)
    nodes[:, 1] = np.stack([np.cos(th), np.sin(th)], axis=1)
    x = np.array([[0.06, 0.01, 0.0], [0.06, 0.0, 0.0], [0.06, -0.01, 0.0]])
    eps = field_values(mesh, nodes.ravel(), "exx", x)
    assert np.allclose(eps[:, 1], 0.0, atol=2e-6)  # inextensible up to the cubic's arc error
    # the nodal interpolation of the arc has a curvature within ~2e-4 of 1/R (l/R = 1/16)
    assert np.allclose(eps[:, 0] - eps[:, 1], -0.01 / R, rtol=1e-3)
    assert np.allclose(eps[:, 2] - eps[:, 1], 0.01 / R, rtol=1e-3)
    assert np.allclose(field_values(mesh, nodes.ravel(), "kappa", x), 1 / R, rtol=1e-3)
    surf = element_surface(mesh, nodes.ravel(), 5)
    v = surf.values(mesh, nodes.ravel(), "exx")  # (n_el, n_u, 2): fibres y = -h/2, +h/2
    assert np.allclose(v[..., 1] - v[..., 0], -0.02 / R, rtol=1e-3)


def test_partial_results_of_a_crashed_run(tmp_path):
    """A writer that never closed leaves RESULT.h5.tmp-<pid>: readable up to the last flush."""
    mesh = jump_mesh()
    w = ResultWriter(tmp_path / "r.h5", mesh_writer=lambda g: write_mesh_group(mesh, g), block=2)
    w.open(mesh.n_dof, {}, {"method": "HHT"})
    for t in (0.0, 0.1, 0.2):
        w.append(t, mesh.q0, 0 * mesh.q0)
    run = load_run(w.partial_path)  # two outputs flushed, the third still buffered
    assert run.status == "running" and run.times.tolist() == [0.0, 0.1]
    w.close()


def test_drive_pulleys_stored_by_the_writer(tmp_path):
    """The driving pulley's axis moves along −x by 0.5 m over a 0.2 s ramp (3τ²−2τ³) while it
    turns at 7 rad/s: the writer stores each wheel's centre and angle at each output
    (/bodies), the reader draws them there."""
    from solver.bodies import VectorRamp
    from solver.contact import BeltContact
    from solver.forces import Material
    from solver.model import AncfModel
    from solver.multibody import MultibodySystem
    from solver.presets import pulley
    from solver.results import picture_outputs

    mesh = jump_mesh()
    parts = pulley("driving", 1e-3, 0.3, width=0.01, omega=7.0,
                   motion=VectorRamp((-0.5, 0.0, 0.0), 0.0, 0.2))
    parts += pulley("driven", 1e-3, 0.2, (2.0, 0.0), omega=0.0)
    model = AncfModel(mesh, "cable-eb", Material(E=1e7, rho=1000.0))
    system = MultibodySystem(model, parts.bodies, contacts=[BeltContact(mesh, parts.wheels)],
                             drivers=parts.drivers)
    assert system.n == model.n  # every pulley coordinate is driven: q is the mesh's
    times = np.array([0.0, 0.1, 0.2])
    run = load_run(write_results(tmp_path / "d.h5", mesh, [mesh.e0] * 3, times,
                                 **picture_outputs(system)))
    p0, p1 = run.pulleys(0.1)
    assert np.allclose(p0.centre, [-0.25, 0, 0]) and p0.radius == 0.3  # s(½) = ½
    assert np.allclose(p1.centre, [2.0, 0, 0]) and p1.radius == 0.2 and p1.width == 0.0
    assert np.allclose(run.pulleys(None)[0].centre, [-0.5, 0, 0])
    assert np.allclose(run.bodies["driving"]["angle"], 7.0 * times)
    img = render_configurations(mesh, [mesh.e0], "exx", extras=run.pulleys(0.2),
                                window_size=(400, 250))
    h, w, _ = img.shape
    row = img[h // 2].astype(int)
    fg = np.flatnonzero(_foreground(img[h // 2]))
    disc, ribbon = row[fg[0] + 5], row[w // 2]  # left edge of the view: the driving pulley
    # along the middle row: the driving disc (x ∈ [−0.8, −0.2]), a white gap, then the ribbon
    # (from x = 0, the colour of zero strain), and the discs are grey, not the ribbon's colour
    assert np.abs(disc - ribbon).max() > 10 and np.all(disc < 250)
    gap = np.all(row[fg[0] : w // 2] == 255, axis=-1)
    assert 0 < gap.sum() < 0.2 * w
    assert load_run(write_results(tmp_path / "n.h5", mesh, [mesh.e0], [0.0])).pulleys() == []


def test_package_doctest():
    import doctest

    import icada.viz

    result = doctest.testmod(icada.viz)
    assert result.attempted >= 4 and result.failed == 0
