"""icada bench on the drive and mechanism scenes (samples/drives) and on the README chain sample:
step ladders converge at the integrator's order, errors equal independent runs of the scene
builder, the contact axis varies the belt's points, axes that do not apply are one-line errors."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from icada.bench import ladders, run_bench, to_json, to_markdown
from icada.bench.ladders import LADDERS, Ladder
from icada.cli import main

ROOT = Path(__file__).resolve().parents[1]
DRIVES = ROOT / "samples" / "drives"
T_JUNCTION = DRIVES / "t_junction.toml"
PLANAR = DRIVES / "belt_drive_planar.toml"
CHAIN_SWING = ROOT / "samples" / "chain_swing.toml"


@pytest.fixture(scope="module")
def t_result():
    # 20 ms of the T mechanism from rest, HHT (α = −0.2) at 1, 0.5, 0.25 ms against 62.5 µs.
    tiny = Ladder(
        elements=(7,),
        steps=(1e-3, 5e-4, 2.5e-4),
        integrators=("hht", "genalpha"),
        t_end=0.02,
        refine_elements=False,
        probe="point_c",
        from_start=True,
    )
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(ladders.LADDERS, "t_junction", tiny)
        return run_bench(T_JUNCTION, ["steps", "integrator"], repeats=1)


def test_t_mechanism_steps_converge_at_second_order(t_result):
    # HHT is second order. Measured ratios per halving: 3.36 and 3.41 against this reference;
    # against a 15.6 µs reference the sequence 1 ms … 62.5 µs gives 3.38, 3.19, 3.84, 4.35 (the
    # unresolved elastic vibrations of the E = 2e8 members keep the large steps pre-asymptotic).
    steps = [s for s in t_result["samples"] if s.setting.line == "steps"]
    errs = np.array([s.error for s in steps])
    assert all(s.success for s in steps) and np.all(np.isfinite(errs))
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 2.8) & (ratios < 5.0)), ratios
    assert [s.counters["steps"] for s in steps] == [20, 40, 80]  # steps divide the outputs
    gen = np.array(
        [s.error for s in t_result["samples"] if s.setting.line == "integrator=genalpha"]
    )
    assert np.all(np.diff(gen) < 0) and gen[0] / gen[-1] > 8.0


def _run(path, overrides):
    from icada.scenes import load_scene
    from icada.scenes.builder import build, run

    return run(build(load_scene(path, overrides)), report=None)


def test_t_mechanism_report_names_the_reference_and_errors_are_the_loaders(t_result):
    ref = t_result["reference"]
    assert ref["kind"] == "finest" and ref["probe"] == "point_c"
    assert "integrator.step=6.25e-05" in ref["description"]
    md = to_markdown(t_result)
    assert "Reference (finest): finest run beyond the ladder [integrator.step=6.25e-05]" in md
    assert "first 0.02 s" in md
    # Independent of the bench plumbing: the scene builder's own runs, error relative to the
    # motion of point C (it starts at rest, so its position is not the scale).
    over = {"output.t_end": 0.02, "output.dt": 0.002}
    fine = _run(T_JUNCTION, {**over, "integrator.step": 6.25e-5})
    run = _run(T_JUNCTION, {**over, "integrator.step": 1e-3})
    c_ref, c = fine.probes["point_c"], run.probes["point_c"]
    motion = np.max(np.linalg.norm(c_ref - c_ref[0], axis=1))
    assert ref["scale"] == pytest.approx(motion, rel=1e-12)
    err = np.max(np.linalg.norm(c - c_ref, axis=1)) / motion
    assert t_result["samples"][0].error == pytest.approx(err, rel=1e-9)
    # hht is the scene's method: its integrator line is the steps line, run once
    hht = [s for s in t_result["samples"] if s.setting.line == "integrator=hht"]
    assert [s.error for s in hht] == [s.error for s in t_result["samples"][:3]]
    assert [s.time for s in hht] == [s.time for s in t_result["samples"][:3]]
    doc = to_json(t_result)
    assert doc["ladder"]["axes"] == ["steps", "integrator"] and doc["ladder"]["t_end"] == 0.02


def test_contact_axis_varies_the_belt_points():
    # The contact axis sets [contacts.belt] points_per_element, and the reference run takes the
    # most points of the ladder: a run of the scene builder with those keys gives the errors.
    tiny = Ladder(elements=(20,), steps=(1e-3,), integrators=("hht",), contact_points=(3, 8),
                  t_end=0.004, refine_elements=False, probe="tight_tension", target=1e-2)
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(ladders.LADDERS, "belt_drive_planar", tiny)
        res = run_bench(PLANAR, ["contact"], repeats=1)
    assert [s.setting.changes for s in res["samples"]] == [
        (("contacts.belt.points_per_element", 3),), (("contacts.belt.points_per_element", 8),)]
    assert "contacts.belt.points_per_element=8" in res["reference"]["description"]
    over = {"output": {"t_end": 0.004, "n_outputs": 11}}
    fine = _run(PLANAR, {**over, "integrator.step": 2.5e-4, "contacts.belt.points_per_element": 8})
    coarse = _run(PLANAR, {**over, "contacts.belt.points_per_element": 3})
    ref = fine.probes["tight_tension"]
    err = np.max(np.abs(coarse.probes["tight_tension"] - ref)) / np.max(np.abs(ref))
    assert res["samples"][0].error == pytest.approx(err, rel=1e-9)


def test_planar_belt_steps_ladder_on_a_tiny_horizon():
    # 20 ms: the pulley moves and the belt meets the pulleys (gap 0.2 mm) after ~15 ms; errors on
    # the strain field (the 3-D drives' probe) against a quarter of the smallest step.
    tiny = Ladder(
        elements=(20,),
        steps=(2e-3, 1e-3),
        integrators=("hht",),
        t_end=0.02,
        refine_elements=False,
        probe="strains",
        target=1e-2,
    )
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(ladders.LADDERS, "belt_drive_planar", tiny)
        res = run_bench(PLANAR, ["steps"], repeats=1)
    errs = np.array([s.error for s in res["samples"]])
    assert np.all(np.isfinite(errs)) and errs[1] < errs[0]
    assert res["reference"]["probe"] == "strains"
    assert "integrator.step=0.00025" in res["reference"]["description"]
    # the scale is the change of the strain field since t = 0, not the area ratio (≈ 1 at each
    # of the 100 sample points, which would make it ≈ 10)
    assert 0.0 < res["reference"]["scale"] < 1.0


@pytest.mark.parametrize(
    ("scene", "axis", "message"),
    [
        (T_JUNCTION, "elements", "axis elements needs a generated straight geometry"),
        (T_JUNCTION, "contact", "axis contact needs a belt contact"),
        (DRIVES / "chain_drive.toml", "elements", "axis elements needs a generated straight"),
        (DRIVES / "belt_drive_c1.toml", "elements", "axis elements needs a generated straight"),
        (PLANAR, "force-model", "axis force-model needs a generated straight geometry"),
        (T_JUNCTION, "bogus", "unknown axis 'bogus'"),
        (CHAIN_SWING, "elements", "needs a generated straight geometry"),
        (CHAIN_SWING, "contact", "axis contact needs a belt contact"),
    ],
)
def test_axes_that_do_not_apply_are_one_line_errors(capsys, scene, axis, message):
    assert main(["bench", str(scene), "--ladder", axis, "--repeats", "1"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("icada: error: ")


def test_every_drive_scene_has_a_registered_ladder_with_dividing_steps():
    from icada.bench.runner import scene_axes
    from icada.scenes import load_scene

    for path in sorted(DRIVES.glob("*.toml")):
        ladder = LADDERS[path.stem]
        assert ladder.rationale and ladder.t_end is not None and ladder.t_end <= 0.4
        dt = ladder.t_end / 10
        # every rung and the reference step hit the output times exactly
        for h in (*ladder.steps, min(ladder.steps) / 4):
            assert abs(dt / h - round(dt / h)) < 1e-9, (path.stem, h)
        axes = scene_axes(load_scene(path), ladder)
        assert {"steps", "integrator"} <= set(axes) and "force-model" not in axes
        assert ("contact" in axes) == bool(ladder.contact_points)  # belts and chains


def test_chain_swing_reference_is_an_independent_converged_method(monkeypatch):
    # The README sample: the reference is Adams at rtol 1e-10, not HHT at a smaller step. Its
    # own rtol ladder converges onto it (errors fall with rtol), which a reference of the
    # ladder's own fixed-step method would not show: HHT at 62.5 µs is 4e-5 m off over 1 s.
    monkeypatch.setitem(
        ladders.LADDERS,
        "chain_swing",
        replace(
            LADDERS["chain_swing"],
            t_end=0.05,
            steps=(1e-3,),
            integrators=("adams",),
            rtols=(1e-4, 1e-7),
        ),
    )
    res = run_bench(CHAIN_SWING, repeats=1)
    assert res["ladder"]["axes"] == ["steps", "integrator"]
    assert "'method': 'adams', 'rtol': 1e-10" in res["reference"]["description"]
    assert "independent" in res["reference"]["description"]
    adams = [s.error for s in res["samples"] if s.setting.line == "integrator=adams"]
    assert adams[1] < adams[0] / 10
    # scale: the chain's own length (CAD geometry has no geometry.length), not 1 m
    from icada.scenes import load_scene
    from icada.scenes.builder import build

    length = float(np.sum(build(load_scene(CHAIN_SWING)).mesh.sizes))
    assert res["reference"]["scale"] == pytest.approx(length, rel=1e-12)


def test_cli_runs_a_drive_scene_with_json(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(
        ladders.LADDERS,
        "t_junction",
        Ladder(elements=(7,), steps=(1e-3,), t_end=0.01, refine_elements=False),
    )
    out = tmp_path / "t.md"
    assert main(["bench", str(T_JUNCTION), "--json", "--repeats", "1", "-o", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["scene"] == "t_junction" and doc["reference"]["probe"] == "point_c"
    assert [s["line"] for s in doc["samples"]] == ["steps", "integrator=hht"]
    assert out.read_text().startswith("## t_junction") and out.with_suffix(".png").exists()


def test_drive_reference_probes():
    from icada.bench import BenchError
    from icada.bench.references import scene_reference
    from icada.scenes import load_scene

    belt = load_scene(DRIVES / "belt_drive_c1.toml")
    assert LADDERS["belt_drive_c1"].probe == "strains"  # material points, no node switching
    assert scene_reference(belt, "strains").kind == "finest"
    assert scene_reference(load_scene(T_JUNCTION)).probe == "point_c"  # the first position
    with pytest.raises(BenchError, match="no probe named 'point_c'.*tight_tension"):
        scene_reference(belt, "point_c")
