"""Cable belt drive scenes (samples/drives/belt_drive_cable.toml) and the material-point span
tension probe: prestretch state, capstan / torque balance of the steady transmission, the peer
problem's parameters (benchmarks/peers/belt_drive.py), loader errors."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.belt_probes import strain_profile, tension, tension_field
from icada.scenes.builder import build
from icada.scenes.builder import run as run_scene

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "samples" / "drives" / "belt_drive_cable.toml"
EA, PRE = 2.0e3, 0.02  # N, initial stretch of the sample scene
R = 0.05  # m, the belt's centre line on the pulleys (the wheels' contact radius)


def _build(overrides=None):
    return build(load_scene(SCENE, overrides))


def _mid(b, q, side: int, at=None) -> np.ndarray:
    """The middle of the upper (+1) or lower span between the pulley centres, or ``at``."""
    if at is not None:
        return np.asarray(at, dtype=float)
    s = b.model
    c = [s.body_coordinates(w, 0.0, q, np.zeros_like(q))[0][:2] for w in ("driving", "driven")]
    return 0.5 * (c[0] + c[1]) + np.array([0.0, side * R])


def _point(b, t, q, side, v=None, at=None) -> float:
    ms = b.model.mesh_slice
    return tension_field(b.model.model, t, q[ms], _mid(b, q, side, at),
                         None if v is None else v[ms])


def _node(b, t, q, side, v=None) -> float:
    ms = b.model.mesh_slice
    return tension(b.model.model, t, q[ms], _mid(b, q, side), None if v is None else v[ms])


def test_prestretch_is_uniform_and_probe_equals_EA_eps():
    """At rest on the pulleys the belt is (1 + prestretch) × its stress-free loop: the axial Green
    strain is ½((1.02)² − 1) = 0.0202 at every sample of every element (spans and wraps), and the
    material-point probe gives EA ε on both spans to round-off (T0 = 40.4 N ≈ EA·0.02 + 1 %)."""
    b = _build()
    eps = 0.5 * ((1.0 + PRE) ** 2 - 1.0)
    s = strain_profile(b.model.model, 0.0, b.q0[b.model.mesh_slice], 7)
    np.testing.assert_allclose(s[..., 0], eps, rtol=1e-12)
    for side in (+1, -1):
        T = _point(b, 0.0, b.q0, side, b.v0)
        assert T == pytest.approx(EA * eps, rel=1e-12)
        assert T == pytest.approx(EA * PRE, rel=0.015)
    # the node probe (consistent nodal forces) includes the wraps' bending and stays near it
    assert _node(b, 0.0, b.q0, +1) == pytest.approx(EA * eps, rel=0.05)


def test_scene_has_the_peer_parameters():
    """The scene is the Exudyn peer belt: EA, EI, ρA, radii, span and contact law of BELT."""
    sys.path.insert(0, str(ROOT / "benchmarks" / "peers"))
    try:
        from belt_drive import BELT
    finally:
        sys.path.pop(0)
    b = _build()
    system, model = b.model, b.model.model
    sec, mat = b.mesh.element.section, model.material
    assert mat.E * sec.area == pytest.approx(BELT["EA"], rel=1e-12)
    assert mat.E * sec.iz == pytest.approx(BELT["EI"], rel=1e-12)
    assert mat.rho * sec.area == pytest.approx(BELT["rhoA"], rel=1e-12)
    assert model.elastic.eta[0] == pytest.approx(BELT["axial_damping"], rel=1e-12)
    contact = system.contacts[0]
    for w in contact.wheels:  # the belt's centre line on both pulleys
        assert w.radius == pytest.approx(BELT["R"], rel=1e-12)
    centre = system.body_coordinates("driven", 0.0, b.q0, np.zeros_like(b.q0))[0]
    assert centre[0] == pytest.approx(BELT["d"])
    assert b.scene.prestretch == BELT["prestretch"]
    law = contact.law
    assert (law.stiffness, law.damping, law.mu, law.slope) == pytest.approx(
        (BELT["k"], BELT["c_d"], BELT["mu"], BELT["c_t"])
    )
    L = 2 * BELT["d"] + 2 * math.pi * BELT["R"]
    # stress-free arc length ∫|X_x| dx (16 cubic Hermite elements approximate the circle arcs)
    from solver import kinematics as kin

    xq, wq = np.polynomial.legendre.leggauss(8)
    x = np.zeros((b.mesh.n_elements, 8, 3))
    x[..., 0] = b.mesh.sizes[:, None] * 0.5 * (xq + 1)
    gx = kin.gradient(b.mesh.element, b.mesh.element_coordinates(), b.mesh.sizes, x)[..., 0]
    arc = (0.5 * b.mesh.sizes[:, None] * wq * np.linalg.norm(gx, axis=-1)).sum()
    # measured −4.5e-4: the Hermite elements cut the 0.89 rad arcs slightly short (the CAD
    # loop itself is that much shorter than the exact stadium; the prestretch is exact on it)
    assert arc == pytest.approx(L / (1 + PRE), rel=1e-3)


@pytest.fixture(scope="module")
def run():
    res = run_scene(_build({"output.dt": 0.002}), report=None)
    assert res.success, res.message
    return res


def test_steady_tensions_balance_the_torque(run):
    """Steady window t ≥ 0.3 s: (T_tight − T_slack) R equals the resisting torque 0.5 N·m
    (measured 0.493) and the driven pulley's contact torque, T_tight/T_slack is within the capstan
    limit e^{μπ} = 2.57 (measured 1.39), and the driven speed is the driving one less creep."""
    late = run.t >= 0.3 - 1e-9
    Tt = run.probes["tight_tension_point"][late, 0].mean()
    Ts = run.probes["slack_tension_point"][late, 0].mean()
    assert (Tt - Ts) * R == pytest.approx(0.5, rel=0.04)
    assert (Tt - Ts) * R == pytest.approx(run.probes["driven_torque"][late, 0].mean(), rel=0.04)
    assert 1.0 < Tt / Ts <= math.exp(0.3 * math.pi)
    # speed loss = elastic creep 1 − (1 + ε_s)/(1 + ε_t) (stretches of the Green strains) plus
    # the regularised friction's slip: the traction (T_t − T_s)/(π R w) stays below μ p on the
    # whole wrap, so it slips at traction / c_t on each pulley, relative to the belt speed ω1 R
    stretch = lambda T: math.sqrt(1.0 + 2.0 * T / EA)  # noqa: E731
    creep = 1.0 - stretch(Ts) / stretch(Tt)
    viscous = 2.0 * (Tt - Ts) / (math.pi * R * 0.01 * 1.0e6) / (50.0 * R)
    ratio = run.probes["driven_omega"][late, 0].mean() / 50.0
    assert 1.0 - ratio == pytest.approx(creep + viscous, abs=1e-3)  # measured 0.0099 vs 0.0098


def test_point_probe_is_continuous_along_the_span():
    """Slide the probed point along the upper span of a running belt (state at t = 0.3 s) in
    0.5 mm steps across three element joints: the material-point probe is continuous. Its
    largest change is within 3× its median change (measured 0.036 vs 0.020 N, 1.7×; a projection
    that froze at clipped element ends gave 0.20 N, 10×, at each joint) and within 2 % of its
    range along the span (measured 1.0 %)."""
    b = _build({"output": {"t_end": 0.3, "dt": 0.3}})
    res = run_scene(b, report=None)
    assert res.success, res.message
    q, v = res.q[-1], res.v[-1]
    xs = np.linspace(0.04, 0.16, 241)
    p = np.array([_point(b, 0.3, q, +1, v, at=(x, 0.05)) for x in xs])
    steps = np.abs(np.diff(p))
    assert steps.max() <= 3.0 * np.median(steps)
    assert steps.max() <= 0.02 * np.ptp(p)
    # at mid-span the probe agrees with the node probe (consistent nodal forces) to ~1 N
    mid = _point(b, 0.3, q, +1, v)
    assert mid == pytest.approx(_node(b, 0.3, q, +1, v), abs=1.5)


def test_point_probe_time_history_has_no_switching_jumps(run):
    """While the belt runs (t ≥ 0.1 s, 2 ms samples) the probe has no jumps larger than its own
    variation: its largest sample-to-sample change is below 0.6 × its range (measured 0.46 and
    0.35; the changes are the spans' axial waves, period 2L/c ≈ 7 ms, not node switches), and both
    probes see the same span force on average."""
    m = run.t >= 0.1
    for side in ("tight", "slack"):
        p = run.probes[f"{side}_tension_point"][m, 0]
        node = run.probes[f"{side}_tension"][m, 0]
        assert np.abs(np.diff(p)).max() < 0.6 * np.ptp(p)
        assert p[-50:].mean() == pytest.approx(node[-50:].mean(), rel=0.05)


@pytest.mark.parametrize(
    "overrides, match",
    [
        ({"force": {"model": "simplified-eb"}},
         r"\[force\] model 'simplified-eb' needs a straight reference but geometry cad is curved"),
        ({"force.model": "neo-hookean"},
         r"\[force\] model 'neo-hookean' does not work with element 'cable2d'"),
        ({"material.mu": 1e6}, r"\[material\] key 'mu' is a Neo-Hookean parameter"),
        ({"element.type": "cable3d"}, r"\[bodies.driving\] position must have 2 components|"
                                      r"\[section\] a cable3d has one bending stiffness"),
        ({"element.type": "beam2d"}, r"\[force\] model 'cable-eb' does not work with element "
                                     "'beam2d'"),
        ({"initial.prestretch": 1.5}, r"\[initial\] prestretch is a cable's initial stretch in "
                                      r"\[0, 1\)"),
        ({"element.type": "beam2d", "force.model": "neo-hookean", "material.mu": 1e6},
         r"\[initial\] prestretch is a cable's initial stretch .* on beam2d"),
    ],
)
def test_loader_errors_name_the_key(overrides, match):
    with pytest.raises(SceneError, match=match) as info:
        build(load_scene(SCENE, overrides))
    assert "\n" not in str(info.value)
