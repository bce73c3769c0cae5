"""Drive scenes (issue 5): the §2.6.2 T mechanism against an independent rigid-body model, CAD →
converter → drive meshes, and shortened belt/chain drive runs checked for the physics statements
of thesis §3.4 (slip, tension difference vs torque, strain continuity at element interfaces)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from icada.errors import SceneError
from icada.scenes.drive_probes import strain_profile
from icada.scenes.drives import (
    DriveSpec,
    build_drive,
    drive_mesh,
    load_drive_scene,
    mesh_from_cad,
)
from icada.scenes.mechanism import t_mechanism_model
from solver.simulate import simulate
from tests.references.t_mechanism import point_trajectories

SAMPLES = Path(__file__).resolve().parents[1] / "samples" / "drives"


@pytest.fixture(scope="module")
def t_reference():
    ts = np.linspace(0.0, 1.0, 11)
    return ts, point_trajectories(ts)


def _run_t(E, ts):
    model, probes = t_mechanism_model(SAMPLES / "t_mechanism.json", E=E)
    res = simulate(
        model,
        (0.0, ts[-1]),
        model.mesh.q0,
        None,
        method="hht",
        h=1e-3,
        output_times=ts,
        probes=probes,
    )
    assert res.success, res.message
    return res


def test_stiff_t_mechanism_agrees_with_rigid_body_model(t_reference):
    """E = 2e11: the one-mesh ANCF mechanism (4 pins + ground pin eliminated linearly, rigid T
    junction) follows the minimal-coordinate rigid model within 0.5 mm over 1 s of ~2 m motion."""
    ts, ref = t_reference
    res = _run_t(2e11, ts)
    assert res.t.size == ts.size
    for name in ("point_c", "point_b"):
        err = np.linalg.norm(res.probes[name] - ref[name], axis=1)
        assert err.max() < 5e-4
    assert np.linalg.norm(ref["point_b"][-1] - ref["point_b"][0]) > 1.5  # large motion


def test_flexible_t_mechanism_departs_from_rigid_model(t_reference):
    """E = 2e8 (the thesis's flexible case): the deformation is visible (> 2 cm at point B)."""
    ts, ref = t_reference
    res = _run_t(2e8, ts)
    assert np.linalg.norm(res.probes["point_b"] - ref["point_b"], axis=1).max() > 0.02


def test_t_mechanism_cad_layout_is_checked(tmp_path):
    with pytest.raises(SceneError, match="T mechanism layout"):
        t_mechanism_model(SAMPLES / "belt.json")


@pytest.mark.parametrize(
    "joint_model, name, span",
    [("c1", "belt", 0.12), ("c0c1", "belt", 0.12), ("chain", "chain", 0.128)],
)
@pytest.mark.parametrize("fmt", ["json", "step"])
def test_cad_files_convert_to_the_drive_meshes(joint_model, name, span, fmt):
    spec = DriveSpec(joint_model=joint_model, span=span)
    a, b = mesh_from_cad(spec, SAMPLES / f"{name}.{fmt}"), drive_mesh(spec)
    assert a.n_elements == 20 and a.n_dof == b.n_dof
    np.testing.assert_allclose(a.nodes, b.nodes, atol=1e-9)
    np.testing.assert_allclose(a.sizes, b.sizes, atol=1e-9)
    n_dof = {"c1": 20 * 12, "c0c1": 20 * 18, "chain": 20 * 18}[joint_model]  # shared r, r_y
    assert a.n_dof == n_dof


def test_chain_links_are_not_smooth_at_rest():
    mesh = drive_mesh(DriveSpec(joint_model="chain", span=0.128))
    n = mesh.n_elements
    rx = mesh.nodes[:, 1]
    jump = np.linalg.norm(rx[n + np.arange(n)] - rx[(np.arange(n) + 1) % n], axis=1)
    assert np.count_nonzero(jump > 0.1) >= 10  # the links turn at the joints on the pulleys


def _short(**kw) -> DriveSpec:
    """Compressed time scales: pretension over 20 ms, ω ramp 20–60 ms to 20 rad/s, torque
    −0.2 N·m, so a CI run covers pretension, ramp and a short steady phase. The driven pulley's
    inertia is cut to 1e-4 kg·m² so that its torsional mode on the belt spans (≈ √(2 EA R²/(L J))
    ≈ 300 rad/s) is fast against the run."""
    base = dict(
        ramp_time=0.02, omega=(0.02, 0.06, 20.0), torque=(0.02, 0.06, -0.2), inertia_driven=1e-4
    )
    base.update(kw)
    return DriveSpec(**base)


@pytest.fixture(scope="module")
def planar_run():
    b = build_drive(_short(dim=2, joint_model="c1"))
    ts = np.linspace(0.0, 0.1, 11)
    probes = {k: v for k, v in b.probes.items() if k != "strains"}
    res = simulate(
        b.system, (0.0, 0.1), b.q0, b.v0, method="hht", h=5e-4, output_times=ts, probes=probes
    )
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
    assert np.mean(dT) * b.spec.centre_radius == pytest.approx(np.mean(transmitted), rel=0.05)
    np.testing.assert_allclose(dT * b.spec.centre_radius, transmitted, rtol=0.2)
    assert np.mean(tau_out) == pytest.approx(0.2, rel=0.15)


def _pretensioned_3d(joint_model, span):
    spec = _short(joint_model=joint_model, span=span, ramp_time=0.01)
    b = build_drive(spec)
    # half-way through the pretension ramp the belt is stretched by ~5 %: enough to tell
    # continuous from discontinuous strains, and only 10 steps
    res = simulate(
        b.system, (0.0, 0.005), b.q0, b.v0, method="hht", h=5e-4, output_times=[0.0, 0.005]
    )
    assert res.success, res.message
    return strain_profile(b, res.t[-1], res.q[-1])


def _jumps(prof):
    """|value at the start of element k+1 − value at the end of element k| per component."""
    return np.abs(np.roll(prof[:, 0], -1, axis=0) - prof[:, -1]).max(axis=0)


@pytest.mark.parametrize("joint_model, span", [("c1", 0.12), ("c0c1", 0.12), ("chain", 0.128)])
def test_strain_continuity_at_element_interfaces(joint_model, span):
    """C¹ belt: ε_xx, ε_yy, ε_zz, ε_xz and the area ratio continuous at every node; C⁰/C¹ belt and
    chain: only ε_yy (r_y shared) — the others jump by much more than round-off."""
    prof = _pretensioned_3d(joint_model, span)
    scale = np.abs(prof[..., :4]).max(axis=(0, 1))
    jumps = _jumps(prof)
    assert scale[0] > 1e-3  # the belt is stretched
    if joint_model == "c1":
        assert np.all(jumps[:4] <= 1e-9 * (1 + scale)) and jumps[4] < 1e-9
    else:
        assert jumps[1] <= 1e-9 * (1 + scale[1])
        assert jumps[0] > 1e-3 * scale[0] and jumps[2] > 1e-3 * scale[2]
        assert jumps[4] > 1e-6  # the Nanson area ratio jumps too


def test_scene_file_runs_and_writes_results(tmp_path):
    """The t_junction scene through the file loader, the CAD file and the results writer."""
    from icada.scenes.drives import main
    from solver.results import read_results

    out = tmp_path / "t.h5"
    code = main([str(SAMPLES / "t_junction.toml"), "-o", str(out), "--t-end", "0.05"])
    assert code == 0
    r = read_results(out)
    assert r.status == "complete" and r.times[-1] == pytest.approx(0.05)
    assert set(r.probes) == {"point_c", "point_b"}


@pytest.mark.parametrize(
    "name", ["belt_drive_c1", "belt_drive_c0c1", "chain_drive", "belt_drive_planar"]
)
def test_drive_scene_files_load(name):
    scene = load_drive_scene(SAMPLES / f"{name}.toml")
    spec = scene.spec
    assert spec.omega == (0.3, 1.0, 100.0) and spec.torque == (0.3, 1.0, -1.1)  # Eq. 3.12, 3.13
    assert (spec.radius, spec.width, spec.span_final, spec.inertia_driven) == (
        0.058,
        0.01,
        0.18,
        0.0075,
    )
    assert (spec.stiffness, spec.damping, spec.friction, spec.slope) == (9e7, 2e3, 1.2, 1e6)
    assert scene.times[-1] == 2.0 and scene.cad.exists()


def test_scene_errors_are_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    text = (SAMPLES / "belt_drive_c1.toml").read_text().replace("mu = 1.2", "muu = 1.2")
    bad.write_text(text)
    with pytest.raises(SceneError, match=r"bad.toml: \[drive.contact\] unknown key 'muu'"):
        load_drive_scene(bad)
    bad.write_text(
        text.replace("muu = 1.2", "mu = 1.2").replace('method = "hht"', 'method = "RK45"')
    )
    with pytest.raises(SceneError, match="method must be 'hht' or 'genalpha'"):
        load_drive_scene(bad)
    bad.write_text(text.replace("muu = 1.2", "mu = 1.2") + "\n[gravity]\ng = [0, -9.81, 0]\n")
    with pytest.raises(SceneError, match=r"unknown table \[gravity\] in a drive scene"):
        load_drive_scene(bad)


def test_composite_tangent_matches_central_differences():
    """K = −∂Q/∂q and C = −∂Q/∂v of mesh + free rotor + contact (couplings included)."""
    b = build_drive(DriveSpec(dim=2, n_elements=12))
    s = b.system
    rng = np.random.default_rng(1)
    q = b.q0 + 2e-4 * rng.standard_normal(s.n)  # some points penetrate, some do not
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
        (("radius = 0.058\nwidth = 0.01\ninertia = 0.0075\ntorque",
          "radius = 0.07\nwidth = 0.01\ninertia = 0.0075\ntorque"),
         r"\[drive.driven\] radius = 0.07 differs from \[drive.driving\] radius = 0.058"),
        (("rho = 3500.0", 'rho = "3500"'), r"\[material\] rho must be a positive number"),
        (("rho = 3500.0", "rho = nan"), r"\[material\] rho must be a positive number"),
        (('name = "belt_drive_planar"', 'name = "x"\nnmae = "y"'),
         r"\[scene\] unknown key 'nmae'"),
        (("span = 0.12\n", "span = 0.2\n"), r"\[drive\] the belt (runs|passes) .* wheel 'driven'"),
    ],
)
def test_drive_nonsense_is_refused(tmp_path, change, message):
    """Values the dialect used to take (a string for a number, NaN, a second pulley radius that
    silently won, a span the CAD belt does not have) are refused in one line."""
    from icada.scenes.drives import build_drive_scene

    bad = tmp_path / "bad.toml"
    text = (SAMPLES / "belt_drive_planar.toml").read_text()
    assert change[0] in text
    bad.write_text(text.replace(*change, 1))
    (tmp_path / "belt.step").write_bytes((SAMPLES / "belt.step").read_bytes())
    with pytest.raises(SceneError, match=message) as info:
        build_drive_scene(load_drive_scene(bad))
    assert "\n" not in str(info.value)
