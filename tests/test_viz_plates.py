"""Pictures and fields of plates (``plate``, ``fullplate``): membrane strains and bending curvature
changes on the mid-surface, element by element.

References: rigid motions (every strain and curvature change is zero), a flat plate whose nodes
are set on a cylinder of radius R (``kxx = 1/R`` within the cubic Hermite interpolation error
``a²/(12 R³)`` of a second derivative, order 2 under refinement; ``kyy = kxy = 0`` exactly), the
creased sample under a static edge load (the Green strain along the crease is the same on both
sides, since both elements share r and r_y there, while the crossing components jump), and the
colour map's own colours for an unlit, flat plate with ``exx`` known in closed form.
"""

from __future__ import annotations

import numpy as np
import pytest

from icada.cli import main
from icada.conversion import convert
from icada.errors import IcadaError
from icada.io import read
from icada.viz import FIELDS, available_fields, field_values, render_configurations
from icada.viz._fields import FieldSampler
from solver.elements import FullPlate, Plate
from solver.mesh import Mesh

SAMPLE = "samples/crease.json"
PLATE_FIELDS = ("exx", "eyy", "exy", "kxx", "kyy", "kxy")
WHITE = np.array([255, 255, 255])


def grid(mesh: Mesh, n: int = 5) -> np.ndarray:
    """Local points ``(n_el, n², 3)`` of an n×n grid on every element (corners included)."""
    u = np.linspace(0.0, 1.0, n)
    gu, gv = np.meshgrid(u, u, indexing="ij")
    x = np.zeros((mesh.n_elements, n * n, 3))
    x[..., 0] = gu.ravel()[None] * mesh.sizes[:, 0:1]
    x[..., 1] = gv.ravel()[None] * mesh.sizes[:, 1:2]
    return x


def rotation(axis, angle: float) -> np.ndarray:
    """Rodrigues' rotation matrix about ``axis`` by ``angle`` rad."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def cylinder(mesh: Mesh, R: float) -> np.ndarray:
    """Nodes of a flat x-y plate set on the cylinder r = (R sin(x/R), y, R(1 − cos(x/R))),
    bent about y towards +z (the normal r_x × r_y), lengths kept."""
    nodes = mesh.nodes.copy()
    x, y = mesh.nodes[:, 0, 0], mesh.nodes[:, 0, 1]
    c, s = np.cos(x / R), np.sin(x / R)
    nodes[:, 0] = np.stack([R * s, y, R * (1 - c)], axis=1)
    nodes[:, 1] = np.stack([c, 0 * c, s], axis=1)
    nodes[:, 2] = [0.0, 1.0, 0.0]
    nodes[:, 3] = 0.0
    if mesh.element.name == "fullplate":
        nodes[:, 4] = np.stack([-s, 0 * s, c], axis=1)
    return nodes.ravel()


def test_plate_fields_are_registered_with_units():
    for el in (Plate(thickness=0.01), FullPlate(thickness=0.01)):
        names = available_fields(el)
        assert set(PLATE_FIELDS) <= set(names) and "kappa" not in names
    assert {"ezz", "exz", "eyz"} <= set(available_fields(FullPlate(thickness=0.01)))
    assert "ezz" not in available_fields(Plate(thickness=0.01))
    assert FIELDS["kxx"].unit == "1/m" and FIELDS["exx"].unit == "-"
    assert FIELDS["kxy"].plain_title == "curvature change k_xy [1/m]"
    mesh = Mesh.rectangle(Plate(thickness=0.01), 1.0, 1.0, 1, 1)
    with pytest.raises(IcadaError, match="field 'kappa' is not defined for plate elements"):
        field_values(mesh, mesh.e0, "kappa", grid(mesh))


@pytest.mark.parametrize("kinks", ["structural", "pin"])
def test_rigid_motion_gives_zero_strain_fields(kinks):
    mesh = convert(read(SAMPLE), kinks=kinks).mesh  # curved bicubic reference, crease
    assert mesh.element.name == ("fullplate" if kinks == "structural" else "plate")
    e = mesh.rigidly_moved(rotation((1.0, -2.0, 0.5), 1.1), np.array([0.3, -1.0, 2.0]))
    sampler = FieldSampler(mesh, grid(mesh, 6))
    names = [n for n in available_fields(mesh.element) if n[0] in "ek" and n != "element"]
    assert len(names) == (9 if kinks == "structural" else 6)
    for name, v in sampler.many(e, names).items():
        assert np.abs(v).max() < 1e-12, name
    # the reference itself is curved: the test compares a non-trivial r_,ab·n
    assert np.abs(sampler._b0).max() > 0.1


@pytest.mark.parametrize("element", [Plate(thickness=0.01), FullPlate(thickness=0.01)])
def test_cylindrical_bending_gives_the_curvature_of_the_cylinder(element):
    R, errs, sizes = 0.8, [], []
    for n in (2, 4, 8):
        mesh = Mesh.rectangle(element, 1.0, 0.4, n, 2)
        f = FieldSampler(mesh, grid(mesh, 7)).many(cylinder(mesh, R), PLATE_FIELDS)
        a = 1.0 / n
        err = np.abs(f["kxx"] - 1.0 / R).max()
        # cubic Hermite interpolation of a second derivative: |f'' − p''| ≤ a²/12 max|f⁗|
        assert err <= a**2 / (12 * R**3) * (1 + 1e-6)
        assert np.abs(f["kyy"]).max() < 1e-12 and np.abs(f["kxy"]).max() < 1e-12
        assert np.abs(f["exx"]).max() < 0.1 * err * a  # bending without stretching, O(a⁴)
        errs.append(err)
        sizes.append(a)
    order = np.polyfit(np.log(sizes), np.log(errs), 1)[0]
    assert abs(order - 2.0) < 0.1


@pytest.fixture(scope="module")
def crease_static():
    """The creased sample (h = 2 mm, steel), first patch's far edge fixed, 10 N/m along −z on the
    second patch's free edge, static equilibrium of ``plate-director``."""
    from solver.forces import Material
    from solver.forces.plate_loads import EdgeLoad
    from solver.integrators.static import StaticLoadStepping
    from solver.model import AncfModel
    from solver.plate_edges import edge_nodes, edge_supports
    from solver.simulate import simulate

    mesh = convert(read(SAMPLE), thickness=0.002).mesh
    mesh = mesh.with_joints(edge_supports(mesh, [(edge_nodes(mesh, 0, -0.15), "r_y", "fixed")]))
    load = EdgeLoad((0.0, 0.0, -10.0), ((1, 1),), scale=lambda t: t)
    model = AncfModel(mesh, "plate-director", Material(E=2.0e11, nu=0.3, rho=7800.0),
                      loads=[load])
    res = simulate(model, (0.0, 1.0), mesh.q0, None, method=StaticLoadStepping,
                   output_times=[1.0], h=1.0)
    assert res.success, res.message
    return mesh, model.coordinates(1.0, res.q[-1])[0]


def test_crease_strain_jumps_across_the_crease_in_the_element_values(crease_static):
    from solver.kinematics import gradient

    mesh, e = crease_static
    assert mesh.element.name == "fullplate" and mesh.n_elements == 2
    # the crease: the far edge x = a of element 0 and the near edge x = 0 of element 1
    t = np.linspace(0.0, 1.0, 7)
    x = np.zeros((2, t.size, 3))
    x[0, :, 0] = mesh.sizes[0, 0]
    x[:, :, 1] = t[None] * mesh.sizes[:, 1:2]
    f = FieldSampler(mesh, x).many(e, PLATE_FIELDS)
    # Green strain along the crease from the element's components: the frame (e1 ∥ R_x, e2 ⊥ in
    # the tangent plane) is rebuilt here from the reference gradients
    g = gradient(mesh.element, mesh.element_coordinates(), mesh.sizes, x)
    rx, ry = g[..., 0], g[..., 1]
    e1 = rx / np.linalg.norm(rx, axis=-1, keepdims=True)
    e2 = ry - np.sum(ry * e1, -1, keepdims=True) * e1
    e2 /= np.linalg.norm(e2, axis=-1, keepdims=True)
    d = ry / np.linalg.norm(ry, axis=-1, keepdims=True)
    c1, c2 = np.sum(d * e1, -1), np.sum(d * e2, -1)
    along = c1**2 * f["exx"] + 2 * c1 * c2 * f["exy"] + c2**2 * f["eyy"]
    scale = max(np.abs(f[k]).max() for k in ("exx", "eyy", "exy"))
    assert scale > 1e-6  # the load strains the sheet
    assert np.abs(along[0] - along[1]).max() < 1e-9 * scale
    # the crossing components are those of two differently oriented panels: they jump
    for name, jump in (("exx", 0.3), ("exy", 0.3), ("kxy", 1.0)):
        v = f[name]
        assert np.abs(v[0] - v[1]).max() > jump * np.abs(v).max(), name


def test_flat_plate_picture_has_the_colour_map_colours(tmp_path):
    import matplotlib
    from PIL import Image

    alpha = 0.04  # u_x = α x²/2: exx = ½((1 + α x)² − 1), exact in the cubic Hermite space
    mesh = Mesh.rectangle(Plate(thickness=0.01), 2.0, 0.5, 2, 1)
    nodes = mesh.nodes.copy()
    x0 = mesh.nodes[:, 0, 0]
    nodes[:, 0, 0] = x0 + 0.5 * alpha * x0**2
    nodes[:, 1, 0] = 1 + alpha * x0
    out = tmp_path / "plate.png"
    img = render_configurations(mesh, [nodes.ravel()], "exx", out=out, n_samples=17)
    assert np.array_equal(np.asarray(Image.open(out).convert("RGB")), img)
    fg = np.any(img != WHITE, axis=-1)
    assert 0.1 < fg.mean() < 0.6
    h = img.shape[0]
    row = h // 2
    cols = np.flatnonzero(fg[row])
    lo, hi = cols[0] + 3, cols[-1] - 3
    X = np.linspace(0.0, 2.0 + alpha * 2.0, cols[-1] - cols[0] + 1)  # deformed x per column
    m = 0.5 * ((1 + 2 * alpha) ** 2 - 1)
    cmap = matplotlib.colormaps["coolwarm"]
    errs = []
    for c in range(lo, hi, 7):
        xr = (np.sqrt(1 + 2 * alpha * X[c - cols[0]]) - 1) / alpha  # reference x of column c
        eps = 0.5 * ((1 + alpha * xr) ** 2 - 1)
        want = 255.0 * np.array(cmap((eps + m) / (2 * m))[:3])
        errs.append(np.abs(img[row, c].astype(float) - want).max())
    assert max(errs) < 6
    assert np.abs(img[row, lo].astype(float) - img[row, hi]).max() > 60  # 0 against the max


def test_crease_picture_renders_headless(tmp_path, crease_static):
    from PIL import Image

    mesh, e = crease_static
    out = tmp_path / "crease.png"
    img = render_configurations(mesh, [e], "kxy", out=out, magnify=20.0, window_size=(400, 300))
    png = np.asarray(Image.open(out).convert("RGB")).astype(float)
    assert np.array_equal(png, img)
    fg = np.any(png != WHITE, axis=-1)
    assert png.shape == (300, 400, 3) and 0.1 < fg.mean() < 0.8
    # coloured, not grey: the diverging map's blue and red both appear on the surface
    red = (png[..., 0] - png[..., 2] > 40) & fg
    blue = (png[..., 2] - png[..., 0] > 40) & fg
    assert red.mean() > 0.005 and blue.mean() > 0.005
    assert png[fg].std(axis=0).max() > 10


def test_plot_cli_draws_a_plate_mesh_field(tmp_path, capsys):
    from PIL import Image

    mesh_file, out = tmp_path / "crease.h5", tmp_path / "k.png"
    assert main(["convert", SAMPLE, "--kinks", "pin", "-o", str(mesh_file)]) == 0
    assert main(["plot", str(mesh_file), "--field", "kxx", "-o", str(out), "--size",
                 "320x200"]) == 0
    assert "kxx at t = 0" in capsys.readouterr().out
    img = np.asarray(Image.open(out).convert("RGB"))
    fg = np.any(img != WHITE, axis=-1)
    assert img.shape == (200, 320, 3) and 0.05 < fg.mean() < 0.8
    assert main(["plot", str(mesh_file), "--field", "kappa", "-o", str(out)]) == 2
    assert "field 'kappa' is not defined for plate elements" in capsys.readouterr().err


def test_plate_results_animate_and_plot(tmp_path, capsys):
    from PIL import Image

    from icada.viz import animate_run, load_run, write_mesh_group
    from solver.results import ResultWriter

    mesh = Mesh.rectangle(Plate(thickness=0.01), 1.0, 0.4, 4, 2)
    bent = cylinder(mesh, 0.8)
    path = tmp_path / "bend.h5"
    w = ResultWriter(path, mesh_writer=lambda g: write_mesh_group(mesh, g))
    w.open(mesh.n_dof, {}, {"method": "static"})
    for t in (0.0, 0.5, 1.0):  # load factors: flat, half way, the cylinder
        q = mesh.constraints.reduce(mesh.e0 + t * (bent - mesh.e0))
        w.append(t, q, 0 * q, {})
    w.close()
    run = load_run(path)
    out = animate_run(run, tmp_path / "bend.gif", "kxx", max_frames=2, window_size=(240, 150))
    with Image.open(out) as im:
        assert im.n_frames == 2 and im.size == (240, 150)
        first = np.asarray(im.convert("RGB")).astype(int)
        im.seek(1)
        last = np.asarray(im.convert("RGB")).astype(int)
    assert np.abs(first - last).max() > 60  # flat (κ = 0) against the bent plate (κ = 1/R)
    # flat at the reference, bent later: drawn in 3-D, not seen from above
    from icada.viz._surface import element_surface
    from icada.viz.render import is_planar

    flat, curved = (element_surface(mesh, e, 5) for e in (mesh.e0, bent))
    assert is_planar(mesh, [flat]) and not is_planar(mesh, [flat, curved])
    png = tmp_path / "snap.png"
    assert main(["plot", str(path), "--field", "kxx", "--snapshots", "3", "-o", str(png)]) == 0
    assert "kxx at load factor = 0, 0.5, 1" in capsys.readouterr().out
    img = np.asarray(Image.open(png).convert("RGB"))
    assert 0.05 < np.any(img != WHITE, axis=-1).mean() < 0.8
