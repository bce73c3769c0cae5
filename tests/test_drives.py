"""Drive scenes (issue 5) in the one scene language: the §2.6.2 T mechanism against an independent
rigid-body model, CAD → converter → belt and chain meshes against the generator of the CAD files,
and shortened belt/chain drive runs checked for the physics statements of thesis §3.4 (slip,
tension difference vs torque, strain continuity at element interfaces); nonsense refused."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from icada.cli import main
from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run
from tests.references.t_mechanism import point_trajectories

SAMPLES = Path(__file__).resolve().parents[1] / "samples" / "drives"
RC = 0.058 + 0.5 * 0.004 + 2.0e-4  # belt centre line on the pulleys at rest [m]


def _generator():
    """samples/drives/make_drive_samples.py, the generator of the CAD files (a script)."""
    spec = importlib.util.spec_from_file_location("make_drive_samples",
                                                  SAMPLES / "make_drive_samples.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def t_reference():
    ts = np.linspace(0.0, 1.0, 11)
    return ts, point_trajectories(ts)


def _run_t(E):
    over = {"material.E": E, "output.t_end": 1.0, "output.dt": 0.1}
    res = run(build(load_scene(SAMPLES / "t_junction.toml", over)), report=None)
    assert res.success, res.message
    return res


def test_stiff_t_mechanism_agrees_with_rigid_body_model(t_reference):
    """E = 2e11: the one-mesh ANCF mechanism (4 pins + ground pin eliminated linearly, rigid T
    junction) follows the minimal-coordinate rigid model within 0.5 mm over 1 s of ~2 m motion."""
    ts, ref = t_reference
    res = _run_t(2e11)
    assert res.t.size == ts.size
    for name in ("point_c", "point_b"):
        err = np.linalg.norm(res.probes[name] - ref[name], axis=1)
        assert err.max() < 5e-4
    assert np.linalg.norm(ref["point_b"][-1] - ref["point_b"][0]) > 1.5  # large motion


def test_flexible_t_mechanism_departs_from_rigid_model(t_reference):
    """E = 2e8 (the thesis's flexible case): the deformation is visible (> 2 cm at point B)."""
    ts, ref = t_reference
    res = _run_t(2e8)
    assert np.linalg.norm(res.probes["point_b"] - ref["point_b"], axis=1).max() > 0.02


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"joints.t_junction.point": [1.1, -1.65]}, r"\[joints.t_junction\] no pin of the "
         r"converter at point"),
        ({"joints.t_junction.point": [0.3, -0.55]}, r"\[joints.t_junction\] no node at point"),
        ({"probes.point_c.point": [0.3, -0.4]}, r"\[probes.point_c\] point \[0.3, -0.4\] is "
         r"0.15 m off the mesh"),
        ({"geometry.junctions": "structural"}, r"\[joints.t_junction\] no pin of the converter"),
    ],
)
def test_t_mechanism_layout_is_checked(overrides, match):
    with pytest.raises(SceneError, match=match) as info:
        build(load_scene(SAMPLES / "t_junction.toml", overrides))
    assert "\n" not in str(info.value)


def _expected_nodes(name: str):
    """Nodes (n, 4, 3) of the stadium the CAD file holds, with the drive frame (t, e_z, t × e_z),
    and the element lengths: per element start then end copies for c0c1 / chain."""
    chain = name == "chain_drive"
    r, tA, tB, lengths = _generator().stadium_loop(RC, 0.128 if chain else 0.12, 20, chain)

    def frames(p, t):
        z = np.zeros((p.shape[0], 1))
        ez = np.tile([0.0, 0.0, 1.0], (p.shape[0], 1))
        return np.stack([np.c_[p, z], np.c_[t, z], ez, np.c_[t[:, 1], -t[:, 0], z]], axis=1)

    if name == "belt_drive_c1":
        return frames(r, tA), lengths
    return np.concatenate([frames(r, tA), frames(np.roll(r, -1, axis=0), tB)]), lengths


@pytest.mark.parametrize("name", ["belt_drive_c1", "belt_drive_c0c1", "chain_drive"])
@pytest.mark.parametrize("fmt", ["json", "step"])
def test_cad_files_convert_to_the_drive_meshes(name, fmt):
    """The scene's mesh (converter → [geometry] axis frames, c0c1 interfaces) equals the generated
    stadium the CAD files were written from; r and r_y shared at every c0c1 interface."""
    cad = {"chain_drive": "chain"}.get(name, "belt")
    b = build(load_scene(SAMPLES / f"{name}.toml", {"geometry.file": f"{cad}.{fmt}"}))
    nodes, lengths = _expected_nodes(name)
    assert b.mesh.n_elements == 20
    np.testing.assert_allclose(b.mesh.nodes, nodes, atol=1e-9)
    np.testing.assert_allclose(b.mesh.sizes, lengths, atol=1e-9)
    n_dof = {"belt_drive_c1": 20 * 12}.get(name, 20 * 18)  # c0c1: only r, r_y shared
    assert b.mesh.n_dof == n_dof


def test_chain_links_are_not_smooth_at_rest():
    mesh = build(load_scene(SAMPLES / "chain_drive.toml")).mesh
    n = mesh.n_elements
    rx = mesh.nodes[:, 1]
    jump = np.linalg.norm(rx[n + np.arange(n)] - rx[(np.arange(n) + 1) % n], axis=1)
    assert np.count_nonzero(jump > 0.1) >= 10  # the links turn at the joints on the pulleys


def _short(**kw) -> dict:
    """Compressed time scales: pretension over 20 ms, ω ramp 20–60 ms to 20 rad/s, torque
    −0.2 N·m, so a CI run covers pretension, ramp and a short steady phase. The driven pulley's
    inertia is cut to 1e-4 kg·m² so that its torsional mode on the belt spans (≈ √(2 EA R²/(L J))
    ≈ 300 rad/s) is fast against the run."""
    over = {
        "drivers.driving_x.position.times": [0.0, 0.02],
        "drivers.driving_omega.velocity": {"type": "ramp", "times": [0.02, 0.06],
                                           "values": [0.0, 20.0]},
        "forces.resistance.value": [-0.2],
        "forces.resistance.function.times": [0.02, 0.06],
        "bodies.driven.inertia": 1e-4,
    }
    over.update(kw)
    return over


@pytest.fixture(scope="module")
def planar_run():
    over = _short(**{"integrator.step": 5e-4, "output.t_end": 0.1, "output.dt": 0.01})
    b = build(load_scene(SAMPLES / "belt_drive_planar.toml", over))
    res = run(b, report=None)
    assert res.success, res.message
    return b, res


def test_planar_drive_follows_with_small_slip(planar_run):
    b, res = planar_run
    w1, w2 = res.probes["driving_omega"][:, 0], res.probes["driven_omega"][:, 0]
    assert w1[-1] == pytest.approx(20.0)
    late = res.t >= 0.08
    assert abs(1.0 - np.mean(w2[late]) / np.mean(w1[late])) < 0.03  # creep slip only
    tight, slack = res.probes["tight_tension"][:, 0], res.probes["slack_tension"][:, 0]
    assert np.all(tight[late] > 10.0) and np.all(slack[late] > 0.0)  # pretensioned, no slack span


def test_planar_tension_difference_is_torque_over_radius(planar_run):
    """(T_tight − T_slack) R is the torque the spans transmit: the mean of the torque the driver
    applies and the torque the driven pulley receives (they differ by the belt's bending
    hysteresis at the two wraps, shared between them). The driven torque balances the
    resistance moment."""
    b, res = planar_run
    late = res.t >= 0.08
    dT = res.probes["tight_tension"][late, 0] - res.probes["slack_tension"][late, 0]
    tau_in = res.probes["driving_torque"][late, 0]
    tau_out = res.probes["driven_torque"][late, 0]
    assert np.mean(tau_in) > np.mean(tau_out) > 0  # losses, not gains
    # instantaneous values carry the spans' axial waves (c = √(EA/ρA) ≈ 40 m/s): compare the
    # window means tightly and each output loosely
    transmitted = 0.5 * (tau_in + tau_out)
    assert np.mean(dT) * RC == pytest.approx(np.mean(transmitted), rel=0.05)
    np.testing.assert_allclose(dT * RC, transmitted, rtol=0.2)
    assert np.mean(tau_out) == pytest.approx(0.2, rel=0.15)


def _jumps(prof):
    """|value at the start of element k+1 − value at the end of element k| per component."""
    return np.abs(np.roll(prof[:, 0], -1, axis=0) - prof[:, -1]).max(axis=0)


@pytest.mark.parametrize("name", ["belt_drive_c1", "belt_drive_c0c1", "chain_drive"])
def test_strain_continuity_at_element_interfaces(name):
    """C¹ belt: ε_xx, ε_yy, ε_zz, ε_xz and the area ratio continuous at every node; C⁰/C¹ belt and
    chain: only ε_yy (r_y shared) — the others jump by much more than round-off. Half-way
    through a 10 ms pretension the belt is stretched by ~5 %: 10 steps."""
    over = _short(**{"drivers.driving_x.position.times": [0.0, 0.01], "integrator.step": 5e-4,
                     "output.t_end": 0.005, "output.dt": 0.005})
    res = run(build(load_scene(SAMPLES / f"{name}.toml", over)), report=None)
    assert res.success, res.message
    prof = res.probes["strains"][-1]
    scale = np.abs(prof[..., :4]).max(axis=(0, 1))
    jumps = _jumps(prof)
    assert scale[0] > 1e-3  # the belt is stretched
    if name == "belt_drive_c1":
        assert np.all(jumps[:4] <= 1e-9 * (1 + scale)) and jumps[4] < 1e-9
    else:
        assert jumps[1] <= 1e-9 * (1 + scale[1])
        assert jumps[0] > 1e-3 * scale[0] and jumps[2] > 1e-3 * scale[2]
        assert jumps[4] > 1e-6  # the Nanson area ratio jumps too


def test_scene_file_runs_and_writes_results(tmp_path):
    """The t_junction scene through `icada simulate`, its CAD file and the results writer."""
    from solver.results import read_results

    out = tmp_path / "t.h5"
    code = main(["simulate", str(SAMPLES / "t_junction.toml"), "-o", str(out), "-q",
                 "--set", "output.t_end=0.05"])
    assert code == 0
    r = read_results(out)
    assert r.status == "complete" and r.times[-1] == pytest.approx(0.05)
    assert set(r.probes) == {"point_c", "point_b"}


@pytest.mark.parametrize(
    "name", ["belt_drive_c1", "belt_drive_c0c1", "chain_drive", "belt_drive_planar"]
)
def test_drive_scene_files_load(name):
    scene = load_scene(SAMPLES / f"{name}.toml")
    s = scene.system
    omega = s.drivers["driving_omega"]["velocity"]
    assert (omega.type, omega.times, omega.values) == ("ramp", (0.3, 1.0), (0.0, 100.0))  # 3.12
    res = s.forces["resistance"]
    assert res["value"] == (-1.1,) and res["function"].times == (0.3, 1.0)  # Eq. 3.13
    move = s.drivers["driving_x"]["position"]
    assert (move.type, move.times) == ("smooth", (0.0, 0.2))  # the pretension move
    span = s.bodies["driven"]["position"][0]
    assert span - move.values[1] == pytest.approx(0.18)  # the span after it
    for w in ("driving", "driven"):
        assert (s.bodies[w]["radius"], s.bodies[w]["width"], s.bodies[w]["inertia"]) == (
            0.058, 0.01, 0.0075)
    c = s.contacts["belt"]
    assert (c["stiffness"], c["damping"], c["mu"], c["slope"]) == (9e7, 2e3, 1.2, 1e6)
    assert scene.output.t_end == 2.0 and scene.geometry.file.exists()
    assert scene.integrator.option("newton") == "modified"


def test_scene_errors_are_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    text = (SAMPLES / "belt_drive_c1.toml").read_text()
    bad.write_text(text.replace("mu = 1.2", "muu = 1.2"))
    (tmp_path / "belt.step").write_bytes((SAMPLES / "belt.step").read_bytes())
    with pytest.raises(SceneError, match=r"bad.toml: \[contacts.belt\] unknown key 'muu' "
                                         r"\(did you mean 'mu'\?\)"):
        load_scene(bad)
    bad.write_text(text + "\n[gravity]\ng = [0, -9.81]\n")
    with pytest.raises(SceneError, match=r"\[gravity\] g has 2 components, the element is 3-D"):
        load_scene(bad)
    bad.write_text(text.replace('connection = "c0c1"\n', "").replace(
        "axis = [0.0, 0.0, 1.0]", 'connection = "c0c1"'))
    with pytest.raises(SceneError, match=r"\[geometry\] connection 'c0c1' shares r_y: give the "
                                         "axis"):
        load_scene(bad)


def test_composite_tangent_matches_central_differences():
    """K = −∂Q/∂q and C = −∂Q/∂v of mesh + free rotor + contact (couplings included)."""
    b = build(load_scene(SAMPLES / "belt_drive_planar.toml"))
    s = b.model
    rng = np.random.default_rng(1)
    q = b.q0 + 4e-4 * rng.standard_normal(s.n)  # some points penetrate, some do not
    v = 0.3 * rng.standard_normal(s.n)
    t = 0.1
    r = s.contact_state(t, q, v)
    assert np.count_nonzero(r.pressure) > 10 and np.ptp(r.slip[r.pressure > 0]) > 0
    K, C = (A.toarray() for A in s.tangent(t, q, v))

    def fd(fun, x0, h):
        return np.array([(fun(x0 + h * e) - fun(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)]).T

    Kf = -fd(lambda x: s.forces(t, x, v), q, 1e-8)
    Cf = -fd(lambda x: s.forces(t, q, x), v, 1e-5)
    assert np.abs(K - Kf).max() <= 1e-6 * np.abs(Kf).max()
    assert np.abs(C - Cf).max() <= 1e-6 * np.abs(Cf).max()
    i = int(s.body_index["driven"][2])  # the pulley's row and column are coupled to the mesh
    assert (
        np.abs(C[i, : s.mesh_slice.stop]).max() > 0 and np.abs(C[: s.mesh_slice.stop, i]).max() > 0
    )


@pytest.mark.parametrize(
    "change, message",
    [
        (("position = [0.12, 0.0]\nradius = 0.058", "position = [0.12, 0.0]\nradius = 0.07"),
         r"\[contacts.belt\] the belt runs .* inside wheel 'driven'"),
        (("position = [0.12, 0.0]", "position = [0.05, 0.0]"),
         r"\[contacts.belt\] wheels 'driving' and 'driven' overlap"),
        (("rho = 3500.0", 'rho = "3500"'), r"\[material\] rho must be a finite number"),
        (("rho = 3500.0", "rho = nan"), r"\[material\] rho must be a finite number"),
        (('name = "belt_drive_planar"', 'name = "x"\nnmae = "y"'),
         r"\[scene\] unknown key 'nmae'"),
        (("position = [0.12, 0.0]", "position = [0.2, 0.0]"),
         r"\[contacts.belt\] the belt (runs|passes) .* wheel 'driven'"),
    ],
)
def test_drive_nonsense_is_refused(tmp_path, capsys, change, message):
    """A string for a number, NaN, a pulley larger than the belt wraps, overlapping pulleys, a
    span the CAD belt does not have: refused in one line, exit 2, nothing written."""
    bad = tmp_path / "bad.toml"
    text = (SAMPLES / "belt_drive_planar.toml").read_text()
    assert change[0] in text
    bad.write_text(text.replace(*change, 1))
    (tmp_path / "belt.step").write_bytes((SAMPLES / "belt.step").read_bytes())
    out = tmp_path / "r.h5"
    assert main(["simulate", str(bad), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("icada: error: ")
    import re

    assert re.search(message, err), err
    assert not out.exists()
