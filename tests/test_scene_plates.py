"""Plate scenes in the scene language (issue 14): supports, pressure, probes and a crease from CAD.

References do not come from the code: Timoshenko & Woinowsky-Krieger's centre deflections of the
square plate under uniform pressure (0.00406 q a⁴/D simply supported, 0.00126 q a⁴/D clamped,
ν = 0.3), and free fall ½ g t² for a panel hinged on a crease.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from icada.errors import SceneError
from icada.scenes import load_scene
from icada.scenes.builder import build, run

SAMPLES = Path(__file__).resolve().parents[1] / "samples" / "plates"
D = 2.0e11 * 0.01**3 / (12.0 * (1.0 - 0.3**2))
Q = 1000.0


@pytest.mark.parametrize("support, coefficient", [("simply", 0.00406), ("clamped", 0.00126)])
def test_square_plate_under_pressure_against_timoshenko(support, coefficient):
    over = {f"joints.{side}.support": support for side in ("left", "right", "bottom", "top")}
    res = run(build(load_scene(SAMPLES / "square_simply.toml", over)), report=None)
    assert res.success
    w = -res.probes["centre"][-1][2]
    assert w / (Q / D) == pytest.approx(coefficient, rel=0.01)


def test_a_distributed_load_equals_the_pressure_on_a_flat_plate():
    """On the flat plate in z = 0 the reference normal is +z: q = (0, 0, −p) is the pressure −p."""
    res = run(build(load_scene(SAMPLES / "square_simply.toml", {
        "loads.pressure.type": "distributed", "loads.pressure.value": [0.0, 0.0, -Q]})),
        report=None)
    w = -res.probes["centre"][-1][2]
    assert w / (Q / D) == pytest.approx(0.00406, rel=0.01)


def test_a_rigid_crease_holds_where_a_hinge_folds():
    """The sheet fixed on one side under gravity: with the crease rigid (the default, fullplate)
    the free panel only sags; as a hinge (kinks = "pin") it falls like a free body."""
    rigid = run(build(load_scene(SAMPLES / "crease.toml")), report=None)
    hinge = run(build(load_scene(SAMPLES / "crease.toml", {
        "geometry.kinks": "pin", "element.type": "plate", "force.model": "plate-kl"})),
        report=None)
    assert rigid.success and hinge.success
    fall = 0.5 * 9.81 * 0.02**2
    w_rigid, w_hinge = -rigid.probes["tip"][-1][2], -hinge.probes["tip"][-1][2]
    assert w_hinge > 0.9 * fall  # the panel swings down about the crease (≈ free fall)
    assert w_rigid < 0.25 * w_hinge  # measured 3.6e-4 m against 2.3e-3 m


@pytest.mark.parametrize(
    "change, message",
    [
        ({"section.width": 0.1}, r"\[section\] a plate's section is its thickness"),
        ({"joints.left.support": "hinged"}, r"\[joints.left\] support = 'hinged' is not one of"),
        ({"joints.left.x": 0.3}, r"\[joints.left\] no reference node lies on x = 0.3"),
        ({"probes.centre.point": [2.0, 0.5, 0.0]}, r"\[probes.centre\] point .* off the plate"),
        ({"loads.pressure.type": "moment"}, r"\[loads.pressure\] type 'moment' does not apply"),
        ({"force.model": "cable-eb"}, r"\[force\] model 'cable-eb' does not work with element"),
    ],
)
def test_plate_scene_nonsense_is_refused(change, message):
    with pytest.raises(SceneError, match=message) as info:
        build(load_scene(SAMPLES / "square_simply.toml", change))
    assert "\n" not in str(info.value)
