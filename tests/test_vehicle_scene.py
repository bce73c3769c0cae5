"""The planar half vehicle in the one scene language (issue 12, first slice).

samples/vehicle/half_vehicle.toml (written by samples/vehicle/make_vehicle.py) is loaded, built,
counted the way the thesis counts (coordinates, eliminated pin equations, remaining joints, against
numbers derived here by hand) and run for a short settle under gravity, checked against the
independent quasi-static model tests/references/vehicle_static.py (no icada/solver import) and
the free response of a damped oscillator released from rest. One run, shared by the tests
(module fixture); about 40-55 s on the shared 2-core machine.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import trapezoid

from icada.scenes import load_scene
from icada.scenes.builder import build, run
from tests.references import vehicle_static as vs

HERE = Path(__file__).resolve().parents[1] / "samples" / "vehicle"
SCENE = HERE / "half_vehicle.toml"
sys.path.insert(0, str(HERE))

import vehicle_results as vr  # noqa: E402

T_END = 0.36  # s: the first peak (about 0.16 s) and the trough after it (about 0.32 s)
STEP = 2e-3  # s: HHT step of the scene (docs/vehicle.md §4.5)


@pytest.fixture(scope="module")
def built():
    return build(load_scene(SCENE, {"output.t_end": T_END, "output.dt": 0.01,
                                    "integrator.step": STEP}))


@pytest.fixture(scope="module")
def settled(built):
    res = run(built, report=None)
    assert res.success, res.message
    return res


@pytest.fixture(scope="module")
def reference():
    return vs.static_equilibrium()


def test_the_scene_is_what_the_generator_writes():
    import make_vehicle

    assert make_vehicle.scene_text() == SCENE.read_text()


def test_the_link_mesh_is_what_icada_convert_writes(tmp_path):
    """track_links.h5 = ``icada convert`` of track.step (64 cable2d links, pins), rewritten."""
    import make_vehicle

    from solver.mesh import Mesh

    summary = make_vehicle.write_mesh(tmp_path / "links.h5")
    assert summary["constraints"] == {"pin": 64} and summary["n_elements"] == 64
    new, old = Mesh.load(tmp_path / "links.h5"), Mesh.load(HERE / "track_links.h5")
    np.testing.assert_array_equal(new.e0, old.e0)
    assert new.element.section.area == old.element.section.area == pytest.approx(0.015237, 1e-4)
    assert len(new.constraints.joints) == len(old.constraints.joints) == 64


def test_counts_as_the_thesis_reports_them(built):
    """By hand: 64 one-element cable2d links, 2 nodes each with r and r_x (2 components): 64 × 2
    × 4 = 512 coordinates; 64 planar pins (r only: 2 equations) close the loop: 128 linear
    equations eliminated, 384 left. 14 planar bodies (chassis, sprocket, 5 arms, 5 wheels, idler
    carrier, idler) add 42; the sprocket driver (relative to the chassis) eliminates 1: 425.
    Remaining joints, the thesis's 13 per track (sprocket 1, arm–chassis 5, wheel–arm 5, idler
    2): 12 revolute + 1 prismatic, 2 equations each: 26. DOF 425 − 26 = 399."""
    model, mesh = built.model, built.mesh
    counts = {
        "coordinates": mesh.n_coordinates + 3 * len(model.bodies),
        "pin joints eliminated": len(mesh.constraints.joints),
        "pin equations eliminated": built.n_constraints_eliminated,
        "drivers eliminated": len(model.drivers),
        "coordinates after elimination": model.n,
        "remaining joints": len(model.joints),
        "remaining equations": model.n_constraints,
        "degrees of freedom": model.n - model.n_constraints,
    }
    print("half vehicle:", counts)
    assert counts == {
        "coordinates": 512 + 42, "pin joints eliminated": 64, "pin equations eliminated": 128,
        "drivers eliminated": 1, "coordinates after elimination": 425, "remaining joints": 13,
        "remaining equations": 26, "degrees of freedom": 399,
    }
    kinds = sorted(type(j).__name__ for j in model.joints)
    assert kinds.count("PrismaticJoint") == 1 and kinds.count("PinJoint") == 12


def test_contact_laws_are_table_ii_per_contact(built):
    """The pressure laws integrate back to Table II's 2e6 N/m: a link flat on the ground
    (exactly), a straight link under a road wheel at the static wheel load (secant)."""
    kg = built.scene.raw["contacts"]["ground"]["stiffness"]
    kw = built.scene.raw["contacts"]["wheel1_belt"]["stiffness"]
    w, pitch, r = 0.38, 0.15162, 0.345
    assert kg * w * pitch == pytest.approx(2e6, rel=1e-12)
    delta = 15e3 / 2e6  # the linear law's penetration at the static wheel load
    # the pressure k δ(s), δ(s) = δ0 − s²/(2R), integrated over the chord and the width
    s = np.linspace(-np.sqrt(2 * r * delta), np.sqrt(2 * r * delta), 20001)
    force = kw * w * trapezoid(delta - s**2 / (2 * r), s)
    assert force == pytest.approx(15e3, rel=1e-6)


def _chassis_drop(res) -> np.ndarray:
    c = res.probes["chassis"]
    return c[0, 1] - c[:, 1]


def _extremes(res) -> tuple[int, int]:
    """Indices of the first maximum of the drop and of the minimum after it (the trough)."""
    vy = res.probes["chassis"][:, 4]
    peak = int(np.flatnonzero((vy[:-1] < 0) & (vy[1:] >= 0))[0])  # downward -> upward
    peak += int(np.argmax(_chassis_drop(res)[peak : peak + 2]))
    trough = peak + int(np.argmin(_chassis_drop(res)[peak:]))
    return peak, trough


def test_the_vehicle_settles_down_on_compressed_springs(settled, reference):
    drop = _chassis_drop(settled)
    assert np.all(drop[1:] > 0), "the chassis must go down (gravity -y)"
    peak, trough = _extremes(settled)
    assert 0 < peak < trough < len(drop) - 1, "the run must pass the peak and turn back up"
    for k in (peak, trough, -1):
        springs = np.array([settled.probes[f"spring{i}"][k, 0] for i in range(1, 6)])
        assert np.all(springs < 0), f"suspension springs compressed (tension < 0): {springs}"
        assert settled.probes["tensioner"][k, 0] < 0  # the tensioner stays compressed
    # at the peak the springs carry more than the static load (overshoot), summed over the arms
    at_peak = -sum(settled.probes[f"spring{i}"][peak, 0] for i in range(1, 6))
    assert at_peak > reference["settlement"]["spring_forces"].sum()


def test_the_damped_settling_tends_to_the_static_reference(settled, reference):
    """A damped oscillator released from rest at the unloaded position, equilibrium s: the first
    peak is s (1 + r), the trough after it s (1 − r²) with 0 < r < 1 the decay per half period.
    So s < peak < 2 s and trough < s, and the two extremes give s = peak² / (2 peak − trough).
    The reference's settlement with the track tension is 28.29 mm: the bottom span as pinned
    rigid links on the scene's ground and wheel pressure laws under the loop tension, the top
    span resting on wheels 2–5, the free spans' weight half on each end, the loop path with the
    pin line's sink into sprocket and idler and the chain's rocking (docs/vehicle.md §3). The
    estimate here is 27.78 mm, 1.8 % below it; the scene at rest
    (benchmarks/scenes/bench_vehicle_settle.py --rest) is 27.92 mm, 1.3 % below, so the
    estimate's own error is 0.5 %: the issue's 2 % (5 % before the reference's spans' statics
    and loop path, 7 % before the top span was modelled)."""
    s_ref = reference["settlement"]["settlement"]
    drop = _chassis_drop(settled)
    peak, trough = _extremes(settled)
    d1, d2 = drop[peak], drop[trough]
    assert s_ref < d1 < 2 * s_ref
    assert 0 < d2 < s_ref
    s = d1**2 / (2 * d1 - d2)
    r = d1 / s - 1
    print(f"settle: peak {1e3 * d1:.2f} mm at {settled.t[peak]:.2f} s, trough {1e3 * d2:.2f} mm "
          f"at {settled.t[trough]:.2f} s, s = {1e3 * s:.2f} mm (reference {1e3 * s_ref:.2f}), "
          f"r = {r:.2f}")
    assert 0.2 < r < 0.9  # damped, not overdamped: ζ ≈ 0.1-0.45
    assert s == pytest.approx(s_ref, rel=0.02)  # issue 12's 2 %
    # the drop at the end is on its way back from the trough towards s
    assert abs(drop[-1] - s) < abs(d2 - s)


def test_ground_impulse_equals_weight_and_momentum(built, settled):
    """Only gravity and the ground act from outside: ∫ F_ground,y dt − W T = P_y(T) (the
    system's vertical momentum, P_y(0) = 0), with P_y = u_yᵀ M v for the vertical translation
    u_y of the reduced coordinates. Trapezoid over the 0.01 s outputs (0.3 % of an oscillation
    of 0.3 s period)."""
    model, mesh = built.model, built.mesh
    u = np.zeros(model.n)
    translation = np.zeros(mesh.n_coordinates)
    translation.reshape(mesh.n_nodes, -1, 2)[:, 0, 1] = 1.0  # the r_y of every node
    u[model.mesh_slice] = translation[mesh.constraints.masters]
    for name in model.body_index:
        u[model.body_index[name][1]] = 1.0
    masses = sum(b.mass for b in model.bodies) + 64 * 18.02
    weight = 9.81 * masses
    momentum = u @ (model.M @ settled.v[-1])
    assert u @ (model.M @ u) == pytest.approx(masses, rel=1e-3)  # the link mass: ρ A L = 18.02
    impulse = trapezoid(settled.probes["ground"][:, 1], settled.t)
    assert impulse - weight * settled.t[-1] == pytest.approx(momentum, abs=0.01 * weight
                                                             * settled.t[-1])


def test_the_spans_carry_the_tensioner_preload(built, settled, reference):
    """The track is stress-free at t = 0; the tensioner's 20 kN preload tensions it. At the end
    of the short run every span is in tension, of the order of the reference's loop tension
    (7.7 kN settled, 10.1 kN at the design geometry). The idler carrier balances the tensioner
    with the tension of the two spans at the idler times the pull factor of its wrap (the
    reference's 1.98): on average over the run, where the carrier's inertia drops out (it
    oscillates on its spring during the settle)."""
    spans = vr.span_tensions(built, settled.t[-1], settled.q[-1])
    low, high = reference["tension"]["tension"], reference["design_tension"]["tension"]
    for name, (force, count) in spans.items():
        assert count >= 3, name
        assert 0.5 * low < force < 1.5 * high, (name, force)
    near = []
    for t, q in zip(settled.t, settled.q, strict=True):
        force, mid = vr.link_tensions(built, t, q)
        near.append(force[np.hypot(mid[:, 0] + 3.958, mid[:, 1] + 0.1344) < 0.6].mean())
    pull = reference["tension"]["pull"]
    tensioner = trapezoid(-settled.probes["tensioner"][:, 0], settled.t)
    print("spans [kN]:", {n: round(1e-3 * f, 2) for n, (f, _) in spans.items()},
          f"tensioner mean {1e-3 * tensioner / settled.t[-1]:.2f} kN, pull x tension at the idler "
          f"{1e-3 * pull * trapezoid(near, settled.t) / settled.t[-1]:.2f} kN")
    assert tensioner == pytest.approx(pull * trapezoid(near, settled.t), rel=0.1)


def test_loop_geometry_of_a_shrunk_chain(built):
    """``vehicle_results.loop_geometry`` (what bench_vehicle_settle --rest compares with the
    reference's loop path): at the design configuration the pins lie on the sprocket's and the
    idler's pin circles (no sink) and the chain has not rocked; the whole chain shrunk about the
    sprocket axis by a factor 1 − ε puts the wrapped pins ε R_s inside the sprocket's circle and
    leaves a straight run straight (its rocking: ε times the design's end offsets, ≈ 0)."""
    system, mesh = built.model, built.mesh
    chain = vs._chain_pins(vs.DEFAULTS)["index"]
    wheels = {"sprocket": vs.PIN_RADIUS_SPROCKET, "idler": vs.PIN_RADIUS_IDLER}
    q0, _ = system.initial_state()
    design = vr.loop_geometry(built, 0.0, q0, wheels, chain)
    assert abs(design["sprocket"][0]) < 1e-9 and abs(design["idler"][0]) < 1e-9
    assert design["sprocket"][2] >= 3 and design["idler"][2] >= 4  # pins on the wraps
    assert abs(design["rocking"]) < 1e-12
    eps = 1e-3
    e = mesh.e0.copy().reshape(len(mesh.e0) // 2, 2)
    e[0::2] *= 1 - eps  # node positions (r, r_x per node): shrunk about the origin, the axis
    ms = system.mesh_slice
    B = mesh.constraints.B.toarray()
    q = q0.copy()
    q[ms] = np.linalg.lstsq(B, e.ravel(), rcond=None)[0]
    shrunk = vr.loop_geometry(built, 0.0, q, wheels, chain)
    assert shrunk["sprocket"][0] == pytest.approx(eps * vs.PIN_RADIUS_SPROCKET, rel=1e-6)
    assert abs(shrunk["rocking"]) < 1e-5
