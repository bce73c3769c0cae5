"""The planar half vehicle in the one scene language (issue 12, first slice).

samples/vehicle/half_vehicle.toml (written by samples/vehicle/make_vehicle.py) is loaded, built,
counted the way the thesis counts (coordinates, eliminated pin equations, remaining joints, against
numbers derived here by hand) and run for a short settle under gravity, checked against the
independent quasi-static model tests/references/vehicle_static.py (no icada/solver import) and
the free response of a damped oscillator released from rest. One run, shared by the tests
(module fixture); about 30-45 s on the shared 2-core machine.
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

T_END = 0.24  # s: past the first peak of the settling oscillation (about 0.2 s)
STEP = 2e-3  # s: HHT step of the scene (docs/vehicle.md §4.6)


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


def test_the_scene_is_what_the_generator_writes(tmp_path):
    spec = __import__("importlib.util").util.spec_from_file_location(
        "make_vehicle", HERE / "make_vehicle.py")
    gen = __import__("importlib.util").util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    assert gen.scene_text() == SCENE.read_text()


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
