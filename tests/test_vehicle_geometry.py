"""The tracked vehicle's track pin line (samples/vehicle), its link mesh and the static reference.

References: the parameter sheet (shared/reference/tracked-vehicle.md §1.3) and geometric facts
that do not come from the generator: a belt around circles is convex, touches every circle at its
radius and stays outside all of them; 64 links of pitch 0.15162 m close a loop of 9.70368 m.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icada.io import read

ROOT = Path(__file__).resolve().parents[1]
TRACK = ROOT / "samples" / "vehicle" / "track.step"
PITCH, N_LINKS = 0.15162, 64
#: sheet §1.3: sprocket pitch circle (10 teeth), road wheels and idler rims + 0.04 m pin offset
WHEELS = [(x, -0.2172, 0.345) for x in (-0.6439, -1.3107, -1.9775, -2.6457, -3.3143)]
SPROCKET = (0.0, 0.0, PITCH / (2 * np.sin(np.pi / 10)))


@pytest.fixture(scope="module")
def curve():
    return read(TRACK).entities[0].geometry


def _samples(curve, n=4001):
    a, b = curve.domain
    return curve.evaluate(np.linspace(a, b, n))


def test_track_is_a_closed_planar_loop_of_64_pitches(curve):
    assert curve.degree == 2 and curve.rational
    assert curve.is_closed(1e-12)
    x = _samples(curve)
    assert np.abs(x[:, 1]).max() == 0.0  # the plane y = 0
    assert curve.length() == pytest.approx(N_LINKS * PITCH, rel=1e-12)
    assert SPROCKET[2] == pytest.approx(0.2453, abs=5e-5)  # the sheet's pitch radius


def test_track_is_the_belt_around_sprocket_wheels_and_idler(curve):
    x = _samples(curve)[:, [0, 2]]
    idler_z, idler_r = -0.1344, 0.295
    # idler x is the design choice (tensioner); recover it from the curve's rearmost point
    idler_x = x[:, 0].min() + idler_r
    assert idler_x == pytest.approx(-3.9645, abs=0.01)
    for cx, cz, r, tol in [*(c + (1e-10,) for c in [SPROCKET, *WHEELS]),
                           (idler_x, idler_z, idler_r, 1e-6)]:  # idler centre from samples
        d = np.linalg.norm(x - [cx, cz], axis=1)
        assert d.min() >= r - 1e-12 - tol  # never inside a pin circle
        k = int(np.argmin(d))  # touches: resample around the nearest sample
        u = np.linspace(*np.linspace(*curve.domain, x.shape[0])[[max(k - 1, 0), k + 1]], 2001)
        near = np.linalg.norm(curve.evaluate(u)[:, [0, 2]] - [cx, cz], axis=1).min()
        assert near == pytest.approx(r, abs=tol)
    # convex and traversed clockwise in the (x right, z up) view: positive rotation about +y
    t = np.diff(x, axis=0)
    cross = t[:-1, 0] * t[1:, 1] - t[:-1, 1] * t[1:, 0]
    assert cross.max() <= 1e-15
    assert x[np.argmax(x[:, 1]), 0] < 0 and np.diff(x[:2, 0])[0] > 0  # top span runs forward


def test_committed_track_files_match_the_generator(curve):
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_track", TRACK.with_name("make_track.py"))
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    want = gen.track_curve()
    for got in (curve, read(TRACK.with_suffix(".json")).entities[0].geometry):
        np.testing.assert_allclose(got.knots, want.knots, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.control_points, want.control_points, rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.weights, want.weights, rtol=1e-12)
    assert gen.idler_x() - gen.IDLER_X_CH15 == pytest.approx(0.006366, abs=1e-6)  # docs/vehicle.md


def test_track_arcs_are_exact_circles(curve):
    """Every rational span lies on one of the pin circles to rounding (exact quadratic arcs)."""
    spans, hom = curve.bezier_segments()
    idler_x = _samples(curve)[:, 0].min() + 0.295
    circles = np.array([SPROCKET, *WHEELS, (idler_x, -0.1344, 0.295)])
    n_arcs = 0
    for (a, b), h in zip(spans, hom, strict=True):
        if np.allclose(h[:, -1], 1.0):
            continue  # a line span
        p = curve.evaluate(np.linspace(a, b, 33))[:, [0, 2]]
        d = np.linalg.norm(p[:, None, :] - circles[None, :, :2], axis=2) - circles[None, :, 2]
        assert np.abs(d).max(axis=0).min() <= 1e-6  # idler centre recovered from samples
        k = int(np.argmin(np.abs(d).max(axis=0)))
        if k < len(circles) - 1:
            assert np.abs(d[:, k]).max() <= 1e-12
        n_arcs += 1
    assert n_arcs == 2 + 1 + 1 + 2  # sprocket 154° and idler 167° in two pieces, wheels 1 and 5


# ------------------------------------------------------------------------ links (icada convert)
#: (element, link joint, equations per pin from the thesis: Eq. 2.11 planar pin 2, spherical
#: Eq. 4.1 3, Euler–Bernoulli pin Eq. 4.2 3 + 1, spatial pin Eq. 3.10 3 + 3), coordinates per node
LINK_CASES = [
    ("cable2d", "pin", "pin", 2, 4),
    ("cable3d", "eb_pin", "eb_pin", 4, 6),
    ("cable3d", "pin", "spherical", 3, 6),
    ("beam3d", "spatial_pin", "spatial_pin", 6, 12),
]
TOL = 1e-3  # m: the links that straddle a line-arc tangent point deviate 0.79 mm (docs/vehicle.md)


@pytest.fixture(scope="module")
def track_model():
    return read(TRACK)


def _convert(model, element, joint):
    from icada.conversion import convert

    return convert(model, element=element, links=N_LINKS, link_joint=joint, tol=TOL)


def _hermite(mesh, t):
    """Reference centre line of every element at local t (n_el, m, d), and d/dx there."""
    e = mesh.element_coordinates()
    d = mesh.element.dim
    nk = len(mesh.element.node_kinds)
    v = e.reshape(e.shape[0], 2, nk, d)
    l = mesh.sizes[:, None, None]
    ra, xa, rb, xb = v[:, 0, 0, None], v[:, 0, 1, None], v[:, 1, 0, None], v[:, 1, 1, None]
    t = t[None, :, None]
    h = [2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2]
    dh = [6 * t**2 - 6 * t, 3 * t**2 - 4 * t + 1, -6 * t**2 + 6 * t, 3 * t**2 - 2 * t]
    r = h[0] * ra + h[1] * l * xa + h[2] * rb + h[3] * l * xb
    dr = (dh[0] * ra + dh[1] * l * xa + dh[2] * rb + dh[3] * l * xb) / l
    return r, dr


def _to_cad(points, dim):
    """Mesh points -> CAD (x, z) of the drawing plane (2-D meshes are (x, y) = CAD (x, z))."""
    return points[..., :2] if dim == 2 else points[..., [0, 2]]


def _nearest_on_curve(curve, p, n=20001):
    """Distance and parameter of the closest curve points to p (k, 2): dense samples + Newton."""
    from scipy.spatial import cKDTree

    u = np.linspace(*curve.domain, n)
    s = u[cKDTree(curve.evaluate(u)[:, [0, 2]]).query(p)[1]]
    for _ in range(8):
        c = curve.derivatives(s, 2)[:, :, [0, 2]]
        r = c[0] - p
        f = np.sum(c[1] * r, axis=1)
        df = np.sum(c[2] * r, axis=1) + np.sum(c[1] ** 2, axis=1)
        s = np.clip(s - f / df, *curve.domain)
    return np.linalg.norm(curve.evaluate(s)[:, [0, 2]] - p, axis=1), s


@pytest.mark.parametrize(("element", "joint", "kind", "n_eq", "per_node"), LINK_CASES)
def test_links_mesh_counts_and_closed_loop(track_model, element, joint, kind, n_eq, per_node):
    conv = _convert(track_model, element, joint)
    m = conv.mesh
    assert m.n_elements == N_LINKS and m.n_nodes == 2 * N_LINKS
    assert [j.kind for j in m.joints] == [kind] * N_LINKS
    pairs = {tuple(j.nodes) for j in m.joints}
    conn = m.connectivity
    # closed: the end node of link k is pinned to the start node of link k+1, the last to the first
    assert pairs == {(int(conn[k, 1]), int(conn[(k + 1) % N_LINKS, 0])) for k in range(N_LINKS)}
    assert m.n_coordinates == 2 * N_LINKS * per_node
    assert m.n_coordinates - m.n_dof == N_LINKS * n_eq
    assert all(m.constraints.slaves_of(k).size == n_eq for k in range(N_LINKS))
    assert conv.constraint_counts() == {kind: N_LINKS}


@pytest.mark.parametrize(("element", "joint"), [("cable2d", "pin"), ("beam3d", "spatial_pin")])
def test_links_follow_the_curve_with_pitch_long_elements(track_model, curve, element, joint):
    conv = _convert(track_model, element, joint)
    m = conv.mesh
    np.testing.assert_allclose(m.sizes, PITCH, rtol=1e-12)
    xg, wg = np.polynomial.legendre.leggauss(20)
    _, dr = _hermite(m, (xg + 1) / 2)
    arc = np.sum(np.linalg.norm(dr, axis=2) * wg, axis=1) * m.sizes / 2
    np.testing.assert_allclose(arc, PITCH, rtol=1e-9)  # each link's own length is one pitch
    pins = _to_cad(m.nodes[0::2, 0], m.element.dim)  # start node of every link
    dist, s = _nearest_on_curve(curve, pins)
    assert dist.max() <= 1e-12
    s = np.sort(s)
    gaps = [curve.length(a, b) for a, b in zip(s, np.append(s[1:], s[0] + np.ptp(curve.domain)),
                                                strict=True) if b <= curve.domain[1]]
    np.testing.assert_allclose(gaps, PITCH, rtol=1e-9)  # pins one pitch apart along the CAD curve
    r, _ = _hermite(m, np.linspace(0, 1, 41))
    dev, _ = _nearest_on_curve(curve, _to_cad(r.reshape(-1, r.shape[-1]), m.element.dim))
    dev = dev.reshape(N_LINKS, -1).max(axis=1)
    assert conv.geometry_error == pytest.approx(dev.max(), rel=1e-3)
    assert 5e-4 < dev.max() <= TOL  # the 6 links over a line-arc tangent point
    assert np.sort(dev)[-7] < 1e-6  # all others: arcs 2.4e-7 m, lines to rounding


@pytest.mark.parametrize(("element", "joint"), [("cable3d", "eb_pin"), ("beam3d", "spatial_pin")])
def test_link_pins_are_invariant_under_motions_in_the_track_plane(track_model, element, joint):
    """The joints hold after any rotation about the pin axis y and a translation (Eq. 4.2/3.10)."""
    m = _convert(track_model, element, joint).mesh
    a = 0.7
    rot = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    moved = m.nodes @ rot.T
    moved[:, 0] += [1.0, 2.0, -0.5]
    assert m.constraints.residual(moved.ravel()) <= 1e-12
    if element == "cable3d":  # Eq. 4.2 holds only for rotations about the pin axis
        tilt = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
        assert m.constraints.residual((m.nodes @ tilt.T).ravel()) > 1e-3


@pytest.mark.parametrize(
    ("file", "kwargs", "message"),
    [
        ("vehicle/track.step", {"tol": 1e-4}, "deviate up to 0.000791 m"),
        ("vehicle/track.step", {"tol": None}, "give a tolerance"),
        ("vehicle/track.step", {"tol": TOL, "links": 1}, "integer >= 2"),
        ("vehicle/track.step", {"tol": TOL, "element": "cable2d", "link_joint": "eb_pin"},
         "cable2d uses pin"),
        ("vehicle/track.step", {"tol": TOL, "element": "cable3d", "link_joint": "spatial_pin"},
         "needs the fully parameterised beam3d"),
        ("chain.json", {"tol": TOL, "links": 4}, "needs a closed curve"),
        ("chain.json", {"links": None, "link_joint": "pin"}, "needs links"),
    ],
)
def test_links_refusals_name_the_file(file, kwargs, message):
    from icada.conversion import convert
    from icada.errors import ConversionError

    args = {"links": N_LINKS} | kwargs
    with pytest.raises(ConversionError, match=message) as err:
        convert(read(ROOT / "samples" / file), **args)
    assert file.split("/")[-1] in str(err.value) and "\n" not in str(err.value)


def test_links_of_a_curve_in_the_xy_plane_keep_its_coordinates():
    """belt.json lies in z = 0: cable2d mesh (x, y) = CAD (x, y); C² periodic cubic, 20 links."""
    from icada.conversion import convert

    model = read(ROOT / "samples" / "belt.json")
    curve = model.entities[0].geometry
    conv = convert(model, links=20, tol=1e-5)
    assert conv.element == "cable2d" and conv.mesh.n_dof == 40 * 4 - 20 * 2
    pins = conv.mesh.nodes[0::2, 0]
    u = np.linspace(*curve.domain, 20001)
    x = curve.evaluate(u)[:, :2]
    assert np.linalg.norm(x[None] - pins[:, None], axis=2).min(axis=1).max() < 1e-4
    assert conv.mesh.sizes.sum() == pytest.approx(curve.length(), rel=1e-10)
    assert conv.geometry_error < 1e-5


def test_links_way_back_is_the_link_chain(track_model, curve):
    from scipy.spatial import cKDTree

    from icada.conversion.inverse import to_bsplines

    conv = _convert(track_model, "cable3d", "eb_pin")
    (back,) = to_bsplines(conv)
    assert back.length() == pytest.approx(N_LINKS * PITCH, rel=1e-9)
    x = back.evaluate(np.linspace(*back.domain, 6401))
    dist = cKDTree(curve.evaluate(np.linspace(*curve.domain, 100001))).query(x)[0]
    assert dist.max() == pytest.approx(conv.geometry_error, rel=2e-2)


def test_convert_cli_links(capsys, tmp_path):
    import json

    from icada.cli import main

    out = tmp_path / "track.h5"
    argv = ["convert", str(TRACK), "--links", "64", "--tol", "1e-3", "-o", str(out), "--json"]
    assert main(argv) == 0
    s = json.loads(capsys.readouterr().out)
    assert (s["element"], s["n_elements"], s["n_dof"]) == ("cable3d", 64, 2 * 64 * 6 - 64 * 4)
    assert s["constraints"] == {"eb_pin": 64} and out.is_file()
    assert main(["convert", str(TRACK), "--links", "64", "-o", str(out)]) == 2
    assert "give a tolerance" in capsys.readouterr().err


# ------------------------------------------------------------------------ static reference
@pytest.fixture(scope="module")
def static():
    from tests.references import vehicle_static as vs

    eq = vs.static_equilibrium()
    return vs, eq["free"], eq


def test_reference_belt_length_matches_the_sheet_and_the_cad_curve(static, curve):
    from scipy.spatial import ConvexHull

    vs, _, _ = static
    p = vs.DEFAULTS
    wheels = np.column_stack([p["WHEEL_X"], np.full(5, p["WHEEL_Z"])])
    circ = vs._circles(p, wheels, np.full(5, p["PIN_RADIUS_WHEEL"]), -3.9645)
    assert vs.belt_length(circ)[0] == pytest.approx(9.716, abs=5e-4)  # sheet §1.3 check, CH15
    circ[-1, 0] = p["IDLER_X"]
    length = vs.belt_length(circ)[0]
    assert length == pytest.approx(N_LINKS * PITCH, rel=1e-11)
    assert length == pytest.approx(curve.length(), rel=1e-11)  # the STEP curve
    phi = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    pts = np.concatenate([c[:2] + c[2] * np.column_stack([np.cos(phi), np.sin(phi)]) for c in circ])
    hull = pts[ConvexHull(pts).vertices]
    perimeter = np.linalg.norm(np.diff(np.vstack([hull, hull[:1]]), axis=0), axis=1).sum()
    assert perimeter == pytest.approx(length, rel=1e-7)  # polygon of the circles' hull


def test_reference_pins_are_the_scenes(static, track_model):
    """The reference's own loop pins (its belt cut at 64 equal arcs) are the mesh's link starts;
    its chain is every pin on the bottom span (the pin line 0.345 m under the wheels) + 1 each
    side."""
    vs, _, _ = static
    pins, travel = vs.loop_pins()
    mesh = _convert(track_model, "cable2d", "pin").mesh
    np.testing.assert_allclose(pins, _to_cad(mesh.nodes[0::2, 0], 2), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(travel, axis=1), 1.0, rtol=1e-14)
    chain = vs._chain_pins(vs.DEFAULTS)
    assert list(chain["index"]) == list(range(9, 29))
    assert chain["ground"] == pytest.approx(-0.2172 - 0.345, abs=1e-12)
    np.testing.assert_allclose(chain["z"][1:-1], chain["ground"], atol=1e-12)
    assert np.all(chain["z"][[0, -1]] > chain["ground"] + 5e-3)  # on the wrap / rear span


def _quad_loads(vs, p, a, b, wheels):
    """Independent quadrature of the two pressure laws on the straight link a -> b: the force
    on it (2,) and the moment about a, wheels' radial (R − ρ)_+ and the ground's (z_g − z)_+."""
    from scipy.integrate import quad

    length = np.linalg.norm(b - a)
    ground = vs._chain_pins(p)["ground"]

    def at(s):
        return a + (b - a) * s / length

    def density(s):
        r = at(s)
        f = np.array([0.0, p["K_GROUND_PRESSURE"] * max(ground - r[1], 0.0)])
        for c in wheels:
            rho = np.linalg.norm(r - c)
            f = f + p["K_WHEEL_PRESSURE"] * max(p["PIN_RADIUS_WHEEL"] - rho, 0.0) * (r - c) / rho
        return p["SHOE_WIDTH"] * f

    kw = {"limit": 400, "epsabs": 1e-10}
    fx, fz = (quad(lambda s, k=k: density(s)[k], 0, length, **kw)[0] for k in (0, 1))
    m = quad(lambda s: float(vs._cross(at(s) - a, density(s))), 0, length, **kw)[0]
    return np.array([fx, fz]), m


def test_reference_chain_balances(static):
    """Hand statics of the settled chain (with the track tension): the ground carries the whole
    half vehicle and its 64 links; each link's forces (its pin forces, its weight, both pressure
    laws by independent quadrature, the wheels' horizontal part held by friction at its middle)
    balance about its first pin; the wheels carry the vehicle."""
    vs, _, eq = static
    p, g = vs.DEFAULTS, vs.G
    s = eq["settlement"]
    c, pins, wheels = s["pose"]["chain"], s["pose"]["chain"]["pins"], s["pose"]["wheel"]
    n = len(pins) - 1
    total = (vs.CHASSIS_MASS + vs.SPROCKET_MASS + vs.IDLER_MASS + N_LINKS * vs.LINK_MASS
             + 5 * (vs.WHEEL_MASS + vs.ARM_MASS)) * g
    assert s["weight"] == pytest.approx(total, rel=1e-14)
    assert s["ground"] == pytest.approx(total, rel=1e-10)
    rot = vs._rot(s["pitch"])
    lift = s["tension"] * (s["chain"]["end"] - s["chain"]["start"]) @ rot.T  # ends' pulls, up
    off = s["pose"]["off"]  # free spans' halves on the chain's end pins (here the last)
    assert s["wheel_loads"].sum() + n * vs.LINK_MASS * g - lift[1] + (
        off["start"] + off["end"]) * g == pytest.approx(total, rel=1e-10)
    belt, top = s["pose"]["belt"], s["pose"]["top"]
    carried = s["wheel_forces"][:, 1].sum() + belt["sprocket"][1] + belt["idler"][1]
    # the top span's links push on the wheels, sprocket and idler, the front span's lower half
    # on wheel 1, the rear span's on the chain; the rest are sprung masses
    beside = off["wheel1"] + off["wheel5"] + off["start"] + off["end"]
    assert carried == pytest.approx(total - (n + top["links"]) * vs.LINK_MASS * g - beside * g,
                                    rel=1e-10)
    scale = total / 5 * PITCH
    for j in range(n):
        a, b = pins[j], pins[j + 1]
        f, m = _quad_loads(vs, p, a, b, wheels)
        weight = np.array([0.0, -vs.LINK_MASS * g])
        friction = np.array([-f[0], 0.0])  # holds the wheels' horizontal push
        moment = (m + vs._cross((b - a) / 2, weight + friction)
                  + vs._cross(b - a, -c["pin"][j + 1]))
        assert abs(moment) <= 1e-7 * scale, j
        assert c["pin"][j] - c["pin"][j + 1] + f + weight + friction == pytest.approx(
            np.zeros(2), abs=1e-6 * total / 5)
    assert c["pin"][0] == pytest.approx(-s["tension"] * s["chain"]["start"] @ rot.T, rel=1e-14)
    assert abs(s["friction"]) < 0.01 * total  # what the ground's friction must add along x
    for i in range(5):  # each arm: moments about its pivot
        q = s["pose"]
        r = {k: q[k][i] - q["pivot"][i] for k in ("wheel", "arm", "attach")}
        spring = q["attach"][i] - q["anchor"][i]
        arm = (vs._cross(r["wheel"], s["wheel_forces"][i] + [0.0, -vs.WHEEL_MASS * g])
               + vs._cross(r["arm"], np.array([0.0, -vs.ARM_MASS * g]))
               + vs._cross(r["attach"], s["spring_forces"][i] * spring / np.linalg.norm(spring)))
        assert abs(arm) <= 1e-8 * s["wheel_loads"][i]
        compression = vs.SPRING_LENGTH - np.linalg.norm(spring)
        assert s["spring_forces"][i] == pytest.approx(vs.K_SUSPENSION * compression, rel=1e-12)
    assert np.all(s["wheel_loads"] > 0) and np.all(s["spring_forces"] > 0)


def _tangent(c1, r1, c2, r2):
    """Points where the belt's span leaves circle 1 and meets circle 2 (clockwise travel in the
    x–z view, both circles on the span's right): the outer common tangent, by hand."""
    d = np.asarray(c2, float) - c1
    dist = np.linalg.norm(d)
    u = d / dist
    cos_a = (r1 - r2) / dist  # angle between the centre line and the radius to the tangent point
    normal = cos_a * u + np.sqrt(1 - cos_a**2) * np.array([-u[1], u[0]])  # left of travel
    return c1 + r1 * normal, np.asarray(c2, float) + r2 * normal


def test_reference_off_chain_links_hang_where_they_lie(static):
    """The links off the chain and off the top span, by the design loop's pieces computed here
    from the circles' common tangents: the front span's half and the bit of wheel 1's wrap
    before the chain's first pin on wheel 1, the rear span beyond the chain's last pin half on
    that pin; with the wraps on sprocket and idler every link is somewhere, once."""
    vs, _, eq = static
    p = vs.DEFAULTS
    s = eq["settlement"]
    kg = vs.LINK_MASS / PITCH
    sprocket, wheel1 = np.zeros(2), np.array([p["WHEEL_X"][0], p["WHEEL_Z"]])
    wheel5 = np.array([p["WHEEL_X"][-1], p["WHEEL_Z"]])
    idler = np.array([p["IDLER_X"], p["IDLER_Z"]])
    a, b = _tangent(sprocket, p["PIN_RADIUS_SPROCKET"], wheel1, p["PIN_RADIUS_WHEEL"])
    front = np.linalg.norm(b - a)
    pins, _ = vs.loop_pins()
    first, last = pins[s["chain"]["index"][0]], pins[s["chain"]["index"][-1]]
    turn = np.arccos(np.dot(b - wheel1, first - wheel1) / p["PIN_RADIUS_WHEEL"] ** 2)
    _, c = _tangent(wheel5, p["PIN_RADIUS_WHEEL"], idler, p["PIN_RADIUS_IDLER"])
    rear = np.linalg.norm(c - last)  # the chain's last pin lies on the rear span
    off = s["pose"]["off"]
    assert off["wheel1"] == pytest.approx(kg * (front / 2 + p["PIN_RADIUS_WHEEL"] * turn), 1e-9)
    assert off["end"] == pytest.approx(kg * rear / 2, rel=1e-9)
    assert 2.0 < off["wheel1"] / vs.LINK_MASS < 2.6 and 2.0 < off["end"] / vs.LINK_MASS < 2.2
    assert off["start"] == off["wheel5"] == 0.0  # the chain starts on wheel 1, ends on the span
    chain = len(s["chain"]["x"]) - 1
    hung = sum(m for m, _ in vs._sprung(p, s["chain"], s["pose"]["top"]["links"])[1:]) - (
        vs.SPROCKET_MASS + vs.IDLER_MASS)
    beside = off["wheel1"] + off["wheel5"] + off["start"] + off["end"]
    assert (hung + beside) / vs.LINK_MASS + chain + s["pose"]["top"]["links"] == pytest.approx(
        N_LINKS, rel=1e-12)


def test_reference_loop_sinks_into_sprocket_and_idler_and_rocks(static):
    """The loop path for the tension: the pin line sinks into the sprocket's tooth gaps by the
    tooth law under each wrapped pin's push ``2 T sin(φ/2)`` and into the idler by the belt law
    under the radial pressure ``T / R``; the path shrinks by sink × wrap angle (the angles from
    the circles' common tangents, here). The bottom chain's rigid links rocking on the bed take
    ``Σ p (1 − cos α)`` more: checked on a zigzag."""
    vs, _, eq = static
    p = vs.DEFAULTS
    t = 6.5e3
    ds, di = vs._sinks(p, t)
    assert ds == pytest.approx(2 * t * np.sin(PITCH / p["PIN_RADIUS_SPROCKET"] / 2) / 2e6, 1e-12)
    assert di * p["PIN_RADIUS_IDLER"] * 5.487e7 * 0.38 == pytest.approx(t, rel=1e-3)
    wheels = np.column_stack([p["WHEEL_X"], np.full(5, p["WHEEL_Z"])])
    centres = [np.zeros(2), wheels[0], wheels[-1], np.array([p["IDLER_X"], p["IDLER_Z"]])]
    radii = [p["PIN_RADIUS_SPROCKET"], p["PIN_RADIUS_WHEEL"], p["PIN_RADIUS_WHEEL"],
             p["PIN_RADIUS_IDLER"]]
    # wrap angles: sprocket from the top span (idler -> sprocket) to the front span, idler from
    # the rear span to the top span (the straight design tangents)
    top_in = _tangent(centres[3], radii[3], centres[0], radii[0])
    front = _tangent(centres[0], radii[0], centres[1], radii[1])
    rear = _tangent(centres[2], radii[2], centres[3], radii[3])

    def angle(a, b, c):
        u, w = a - c, b - c
        return np.arccos(np.dot(u, w) / np.linalg.norm(u) / np.linalg.norm(w))

    theta_s = angle(top_in[1], front[0], centres[0])  # both wraps are less than half a turn
    theta_i = angle(rear[1], top_in[0], centres[3])
    full = vs._loop(p, wheels, np.full(5, p["PIN_RADIUS_WHEEL"]), p["IDLER_X"], None)[0]
    sunk = vs._loop(p, wheels, np.full(5, p["PIN_RADIUS_WHEEL"]), p["IDLER_X"], None,
                    (ds, di))[0]
    assert full - sunk == pytest.approx(ds * theta_s + di * theta_i, rel=1e-3)  # dL/dr = wrap
    assert 2.5 < theta_s < 2.9 and 2.7 < theta_i < 3.1
    # rocking: a zigzag of tilted links against the same pins in a line
    alpha = np.array([0.05, -0.08, 0.03])
    design = {"x": np.array([0.0, 1.0, 2.0, 3.0]) * PITCH, "z": np.zeros(4)}
    pins = np.column_stack([np.concatenate([[0.0], np.cumsum(PITCH * np.cos(alpha))]),
                            np.concatenate([[0.0], np.cumsum(PITCH * np.sin(alpha))])])
    s = {"chain": design, "pose": {"chain": {"pins": pins}}}
    assert vs._rocking(s) == pytest.approx(PITCH * np.sum(1 - np.cos(alpha)), rel=1e-9)
    settled = eq["settlement"]
    assert 0.5e-3 < vs._rocking(settled) < 3e-3  # a few mm: pins within ±10 mm of the line


def _wheel_law_delta(vs, p, load):
    """Depth (m) a wheel sinks into a straight level line under ``load`` (N): the pressure law's
    vertical resultant over the chord, by quadrature, inverted."""
    from scipy.integrate import quad
    from scipy.optimize import brentq

    big_r, k = p["PIN_RADIUS_WHEEL"], p["K_WHEEL_PRESSURE"] * p["SHOE_WIDTH"]

    def force(delta):
        d = big_r - delta
        return 2 * k * quad(lambda u: (big_r - np.hypot(d, u)) * d / np.hypot(d, u), 0,
                            np.sqrt(big_r**2 - d**2), epsabs=1e-12)[0]

    return brentq(lambda x: force(x) - load, 1e-7, 0.05, xtol=1e-15)


def test_reference_single_link_is_the_series_answer(static):
    """One link alone (no neighbours, no tension) under a wheel over its middle: it sinks level
    by (W + m g) / 2e6 (one flat link is Table II's spring) and the wheel into it by the wheel
    law's depth for W: the one-link model's answer, exactly."""
    from scipy.optimize import fsolve

    vs, _, _ = static
    p = vs.DEFAULTS
    ground, x = -0.5622, np.array([-1.0, -1.0 - PITCH])
    for height in (ground + 0.345 - 0.006, ground + 0.345 - 0.010):
        wheel = np.array([[x.mean(), height]])

        def res(z, wheel=wheel):
            return vs._chain_forces(p, z, x, wheel, (np.zeros(2), np.zeros(2)), ground)[
                "residual"]

        z = fsolve(res, np.full(2, ground - 1e-3), xtol=1e-12)
        out = vs._chain_forces(p, z, x, wheel, (np.zeros(2), np.zeros(2)), ground)
        load = -out["wheels"][0, 1]
        assert z[0] == pytest.approx(z[1], abs=1e-12)  # level
        sink = (load + vs.LINK_MASS * vs.G) / vs.K_CONTACT
        assert ground - z[0] == pytest.approx(sink, rel=1e-9)
        assert 0.345 - (height - z[0]) == pytest.approx(_wheel_law_delta(vs, p, load), rel=1e-8)
        # the scene's parabola law k_p w (4/3) sqrt(2R) δ^1.5, exact to O(δ/R)
        delta = 0.345 - (height - z[0])
        parabola = p["K_WHEEL_PRESSURE"] * 0.38 * 4 / 3 * np.sqrt(0.69) * delta**1.5
        assert load == pytest.approx(parabola, rel=0.02)


def test_reference_limits_of_the_chain(static):
    """Ground 100x stiffer: the chain stays level, and wheels 2-4 (on the straight span) drop by
    the wheel law's depth for their load plus a ground sink of about 1 %. No tension and wheel 3
    over a link's middle: that link stays level, but its neighbours, whose shared pins it pushes
    into the ground, must carry part of the load (a rigid link pressed at one end presses the
    ground there: moment-free pins do not make the one-link answer): the drop lies between the
    one-link answer and the three-links-flat bound, measured 10 % below the former."""
    vs, _, _ = static
    p = vs.DEFAULTS
    stiff = vs.settlement({"K_GROUND_PRESSURE": 100 * vs.K_GROUND_PRESSURE}, tension=6.0e3)
    for i in (1, 2, 3):
        delta = _wheel_law_delta(vs, p, stiff["wheel_loads"][i])
        assert stiff["wheel_drop"][i] == pytest.approx(delta * 1.01, rel=0.005)
    x = vs._chain_pins(p)["x"]
    shift = 0.0
    for _ in range(3):  # put wheel 3 (settled) over the middle of the link under it
        s = vs.settlement({"PIN_SHIFT": shift}, tension=0.0)
        mids = (x[:-1] + x[1:]) / 2 + shift
        j = int(np.argmin(np.abs(mids - s["pose"]["wheel"][2, 0])))
        shift += s["pose"]["wheel"][2, 0] - mids[j]
    assert abs(s["pose"]["wheel"][2, 0] - mids[j]) < 1e-6
    pins = s["pose"]["chain"]["pins"]
    assert pins[j, 1] == pytest.approx(pins[j + 1, 1], abs=1e-7)  # level
    load, weight = s["wheel_loads"][2], vs.LINK_MASS * vs.G
    delta = _wheel_law_delta(vs, p, load)
    one = delta + (load + weight) / vs.K_CONTACT
    three = delta + (load + 3 * weight) / (3 * vs.K_CONTACT)
    assert three < s["wheel_drop"][2] < one
    assert s["wheel_drop"][2] == pytest.approx(0.90 * one, rel=0.02)
    shear = s["pose"]["chain"]["pin"][[j, j + 1], 1]
    assert shear[0] == pytest.approx(-shear[1], rel=1e-3)  # symmetric: each neighbour ~ 10 %
    assert 0.05 * load < shear[0] < 0.15 * load


def test_reference_settlement_is_the_thesis(static):
    """With the track tension the chassis settles 28.3 mm (thesis Fig. 44: 0.03 m, one figure,
    read here to ±2 mm); the tension adds 1.7 mm (wheel 1 pulled up, nose down)."""
    _, free, eq = static
    s = eq["settlement"]
    assert s["residual"] < 1e-10
    assert s["settlement"] == pytest.approx(0.03, abs=0.002)
    assert free["settlement"] < s["settlement"] and s["pitch"] < free["pitch"]
    assert s["penetration"] == pytest.approx(s["wheel_drop"] / 2, rel=0.25)  # half the drop


def test_reference_tension_is_consistent(static):
    vs, _, eq = static
    for t in (eq["design_tension"], eq["tension"]):
        assert t["spring_force"] == pytest.approx(t["tension"] * t["pull"], rel=1e-12)
        assert t["length"] == pytest.approx(N_LINKS * PITCH * (1 + t["tension"] / vs.LINK_EA),
                                            rel=1e-12)
        assert t["spring_force"] == pytest.approx(
            vs.K_TENSIONER * (t["free_length"] - vs.TENSIONER_LENGTH - t["idler_shift"]),
            rel=1e-9)
    s = eq["settlement"]
    assert s["tension"] == pytest.approx(eq["tension"]["tension"], rel=1e-8)  # fixed point
    assert s["ground"] == pytest.approx(eq["free"]["ground"], rel=1e-10)  # tension is internal
    forces = vs._belt_forces(vs.DEFAULTS, s["tension"], s["pitch"])
    net = forces["sprocket"] + forces["wheels"].sum(axis=0) + forces["idler"]
    assert np.abs(net).max() <= 1e-9 * s["tension"]  # a closed belt exerts no net force
    assert 0 < eq["tension"]["tension"] < eq["design_tension"]["tension"]  # settling slackens


def _parabola_reactions(x: np.ndarray, z: np.ndarray, w: float, h: float) -> np.ndarray:
    """Vertical reactions (N) of the inner supports of a heavy string (w N/m, horizontal tension
    h N, parabolic between point supports at ``(x, z)`` in increasing x): each takes half of its
    two spans' weight and the chord slopes' difference times h."""
    span, slope = np.diff(x), np.diff(z) / np.diff(x)
    return w * (span[:-1] + span[1:]) / 2 + h * (slope[:-1] - slope[1:])


def test_reference_top_span_rests_on_the_wheels(static):
    """Hand statics of the settled top span (the heavy belt idler top -> wheel tops -> sprocket
    top): its forces on sprocket, wheels and idler add up to its weight (1e-10); the wheels it
    rests on are pushed down by the point-support string's reactions at their pin-line tops (1 %:
    tangent chords against point supports, sin against tan); the wheel it misses lies below the
    parabola through its neighbours. The free span would sag w L^2 / (8 T) = 0.3 m: far more
    than the wheels' 30-100 mm below the sprocket-idler tangent, so it must rest on them."""
    vs, _, eq = static
    p, s = vs.DEFAULTS, eq["settlement"]
    top, t = s["pose"]["top"], s["tension"]
    w = vs.LINK_MASS * vs.G / PITCH
    rc = vs._rot(s["pitch"])
    wheels = (s["pose"]["wheel"] - [0.0, s["dz"]]) @ rc  # chassis frame
    down = np.array([0.0, -1.0]) @ rc
    net = top["sprocket"] + top["wheels"].sum(axis=0) + top["idler"]
    assert net == pytest.approx(top["weight"] * down, abs=1e-10 * top["weight"])
    span = np.hypot(-p["IDLER_X"], p["IDLER_Z"])
    gap = (np.interp(wheels[:, 0], [p["IDLER_X"], 0.0], [p["IDLER_Z"] + p["PIN_RADIUS_IDLER"],
                                                         p["PIN_RADIUS_SPROCKET"]])
           - wheels[:, 1] - p["PIN_RADIUS_WHEEL"])
    assert w * span**2 / (8 * t) > 3 * gap.max() > 0
    on = top["contact"]
    assert list(on) == [False, True, True, True, True]  # wheel 1: the rise to the sprocket
    tops = wheels + [0.0, p["PIN_RADIUS_WHEEL"]]
    ends = [np.array([p["IDLER_X"], p["IDLER_Z"]]) + p["PIN_RADIUS_IDLER"] * np.array(
        [-top["first"][1], top["first"][0]]), vs.PIN_RADIUS_SPROCKET * np.array(
        [-top["last"][1], top["last"][0]])]  # tangent points: the chords' left normals
    pts = np.vstack([ends[0], tops[on][::-1], ends[1]])
    # its links: the polygon through its ends and the tops it rests on (the tangent chords
    # overlap near each top, the belt's negative wraps take that back)
    assert top["weight"] == pytest.approx(w * np.linalg.norm(np.diff(pts, axis=0), axis=1).sum(),
                                          rel=1e-4)
    hand = _parabola_reactions(pts[:, 0], pts[:, 1], w, t)
    assert top["wheels"][on][::-1] @ down == pytest.approx(hand, rel=0.01)
    assert np.all(top["wheels"][~on] == 0.0)
    # wheel 1 is missed: the string from wheel 2's top to the sprocket passes above its top
    a, b = tops[1], ends[1]
    u = tops[0, 0] - a[0]
    string = a[1] + (b[1] - a[1]) * u / (b[0] - a[0]) - w * u * (b[0] - a[0] - u) / (2 * t)
    assert string > tops[0, 1] + 0.005


def test_reference_top_span_lifted_off_is_the_hanging_span(static):
    """Wheels 83 mm lower and a tension that lifts the top span off every wheel top (its sag
    below the gaps): the span's weight goes half to the sprocket, half to the idler and its
    tension along the sprocket-idler tangent, the earlier model (``TOP_SPAN = "hanging"``), to
    rounding. (At 150 kN on the declared geometry wheel 1 is pulled up through the span.)"""
    vs, _, _ = static
    low, t = {"WHEEL_Z": -0.30}, 3.0e4
    lifted = vs.settlement(low, tension=t)
    hanging = vs.settlement(low | {"TOP_SPAN": "hanging"}, tension=t)
    assert not lifted["pose"]["top"]["contact"].any()
    assert vs.settlement(low, tension=6.0e3)["pose"]["top"]["contact"].sum() >= 3  # it sags
    assert lifted["pose"]["top"]["links"] > 25  # its links are on the span, not hanging
    for k in ("settlement", "pitch"):
        assert lifted[k] == pytest.approx(hanging[k], rel=1e-9)
    for k in ("spring_forces", "wheel_loads", "arm_angles"):
        assert lifted[k] == pytest.approx(hanging[k], rel=1e-9)
