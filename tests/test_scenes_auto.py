"""``[integrator] method = "auto"`` (icada.scenes.auto): schema, the Richardson estimate, the
accuracy of the chosen step against independent references, and what the results file records.

Accuracy: each scene runs with its ``[integrator]`` removed (shortened through the loader's
overrides) and is compared with a run of the same model by a *different* integrator — the scene's
own DOP853 (rtol 1e-7) for the flexible pendulum, generalized-α at a step far below the auto step
for the others — so the error is the time-integration error the choice controls. The error
measure is the auto one (largest node distance over the outputs / centre-line length), checked
here against a direct computation from the expanded mesh coordinates.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import tomllib

from icada.cli import main
from icada.errors import SceneError
from icada.scenes import load_scene, parse_scene
from icada.scenes.auto import DEFAULT_ALPHA, DEFAULT_TOLERANCE, _estimate, position_error
from icada.scenes.builder import build, choose, run

ROOT = Path(__file__).resolve().parents[1]
PENDULUM = ROOT / "samples" / "sweeps" / "pendulum.toml"
FLEXIBLE = ROOT / "samples" / "verification" / "flexible_pendulum.toml"
CHAIN = ROOT / "samples" / "verification" / "eight_link_chain.toml"

#: Allowed ratio of the measured error to the tolerance. The choice scales pilot errors measured
#: at other steps (the error growth at the coarsest, the order between two window passes), so it
#: is a prediction, not a bound; the largest ratio measured is 1.2 (the 1 s flexible pendulum at
#: tolerance 1e-4, whose error grows faster at finer steps); here 0.08-0.6, and a 10× tighter
#: tolerance gives 8-20× less error.
SAFETY_FACTOR = 3.0


def _doc(path: Path, **changes) -> dict:
    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    doc.pop("integrator", None)
    for dotted, value in changes.items():
        table, key = dotted.split(".")
        doc.setdefault(table, {})[key] = value
    return doc


def _auto(path: Path, t_end: float, tolerance: float | None = None):
    changes = {"output.t_end": t_end}
    if tolerance is not None:
        changes["integrator.tolerance"] = tolerance
    b = build(parse_scene(_doc(path, **changes), path))
    r = run(b, report=None)
    assert r.success, r.message
    return b, r


def _reference(path: Path, t_end: float, integrator: dict):
    b = build(load_scene(path, {"output.t_end": t_end, "integrator": integrator}))
    r = run(b)
    assert r.success, r.message
    return r


# ------------------------------------------------------------------------------------- schema
def test_a_scene_without_integrator_is_auto_with_the_default_tolerance():
    scene = parse_scene(_doc(PENDULUM), PENDULUM)
    assert scene.integrator.method == "auto" and scene.integrator.auto and not scene.static
    assert scene.integrator.option("tolerance") == DEFAULT_TOLERANCE == 1e-3
    b = build(scene)
    assert b.method == "hht" and b.options == {"alpha": DEFAULT_ALPHA}
    assert b.auto.tolerance == 1e-3 and b.auto.max_step is None and b.choice is None
    doc = _doc(PENDULUM)
    doc["integrator"] = {"tolerance": 1e-4, "max_step": 2e-3, "alpha": -0.1}  # method defaults
    b = build(parse_scene(doc, PENDULUM))
    assert (b.auto.tolerance, b.auto.max_step, b.auto.alpha) == (1e-4, 2e-3, -0.1)


@pytest.mark.parametrize("value", [0, -1e-3, 1.0, 2.5])
def test_a_bad_tolerance_is_one_line_naming_the_key(value):
    doc = _doc(PENDULUM)
    doc["integrator"] = {"method": "auto", "tolerance": value}
    with pytest.raises(SceneError) as exc:
        parse_scene(doc, "p.toml")
    msg = str(exc.value)
    assert msg.startswith("p.toml: [integrator] tolerance must lie in (0, 1)") and "\n" not in msg


@pytest.mark.parametrize(
    ("table", "expected"),
    [
        ({"method": "auto", "tolerence": 1e-3}, "key 'tolerence' (did you mean 'tolerance'?)"),
        ({"method": "auto", "max_stp": 1e-3}, "unknown key 'max_stp' (did you mean 'max_step'?)"),
        ({"method": "auto", "step": 1e-3}, "key 'step' does not apply to method 'auto'"),
        ({"method": "hht", "step": 1e-3, "tolerance": 1e-3}, "key 'tolerance' does not apply"),
        ({"method": "auto", "max_step": 0.0}, "[integrator] max_step must be > 0"),
        ({"method": "auto", "tolerance": "fine"}, "[integrator] tolerance must be a finite number"),
        ({"method": "atuo"}, "did you mean 'auto'"),
    ],
)
def test_auto_key_errors_name_the_key(table, expected):
    doc = _doc(PENDULUM)
    doc["integrator"] = table
    with pytest.raises(SceneError, match=None) as exc:
        parse_scene(doc, "p.toml")
    assert expected in str(exc.value) and "\n" not in str(exc.value)


def test_statics_stay_explicit_and_choose_refuses_a_fixed_method():
    b = build(load_scene(ROOT / "samples" / "verification" / "cantilever_small.toml"))
    assert b.scene.static and b.auto is None
    with pytest.raises(SceneError, match=r"\[integrator\] method 'static' is not 'auto'"):
        choose(b)


# ---------------------------------------------------------------------------- the estimate
def test_position_error_is_the_largest_node_distance_over_the_length():
    b = build(parse_scene(_doc(PENDULUM), PENDULUM))
    mesh = b.mesh
    rng = np.random.default_rng(7)
    qa = b.q0 + 1e-3 * rng.standard_normal((3, b.q0.size))
    qb = b.q0 + 1e-3 * rng.standard_normal((3, b.q0.size))
    # independent: expand both to mesh coordinates, take the r rows of every node
    ea = mesh.constraints.expand(qa.T).T.reshape(3, mesh.n_nodes, -1, 2)[:, :, 0]
    eb = mesh.constraints.expand(qb.T).T.reshape(3, mesh.n_nodes, -1, 2)[:, :, 0]
    expected = np.linalg.norm(ea - eb, axis=2).max(axis=1) / 1.0  # the pendulum is 1 m long
    assert mesh.element.node_kinds[0] == "r"
    np.testing.assert_allclose(position_error(mesh, qa, qb), expected, rtol=1e-12)


def test_the_richardson_estimate_matches_the_true_error_of_the_coarse_pilot():
    # second order: 4/3 |r_h - r_h/2| is the error of the h run; checked against a fine run
    b = build(parse_scene(_doc(PENDULUM), PENDULUM))
    h0, times, estimate, window = _estimate(b, 1e-2, 0.01, DEFAULT_ALPHA)
    # 5 % of t_end is less than two coarse steps, which do not fit in: h0 = t_end / 2
    assert h0 == 5e-3 and times == pytest.approx([5e-3, 1e-2]) and window == (1e-2, 2)
    # a later pass keeps the window and its samples, with whole steps in each sample interval
    h0, times, estimate, window = _estimate(b, 1.1e-3, 0.01, DEFAULT_ALPHA, window=window)
    assert h0 == pytest.approx(1e-3) and times == pytest.approx([5e-3, 1e-2])
    h0, times, estimate, (_, k) = _estimate(b, 1.25e-3, 0.1, DEFAULT_ALPHA, full=True)
    # the window: 4 coarse steps; then 20 samples on coarse step ends up to t_end
    assert h0 == 1.25e-3 and k == 4 and times[:4] == pytest.approx(1.25e-3 * np.arange(1, 5))
    assert len(times) == 24 and times[-1] == pytest.approx(0.1)
    assert np.allclose(times / h0, np.round(times / h0), rtol=0, atol=1e-9)
    outputs = {"output": {"t_end": 0.1, "times": [float(t) for t in times]}}
    runs = []
    for h in (h0, h0 / 16):  # the fine run's own error is 1/256 of the coarse one
        b = build(
            load_scene(
                PENDULUM,
                {**outputs, "integrator": {"method": "hht", "step": h, "alpha": DEFAULT_ALPHA}},
            )
        )
        runs.append(run(b, t_end=float(times[-1])))
    true = position_error(b.mesh, runs[0].q, runs[1].q)
    ratio = estimate / true
    # measured: 0.57-2.2 per sample (the error oscillates with the cable's vibration); 1.07 and
    # 1.12 for the largest over the window and over the run, which is what the choice uses
    assert np.all(ratio > 0.4) and np.all(ratio < 3.0), ratio
    assert 0.8 < estimate[:k].max() / true[:k].max() < 1.25
    assert 0.8 < estimate.max() / true.max() < 1.25


# ------------------------------------------------------------------------------- accuracy
def h_ref_ok(reference: dict, h: float) -> bool:
    """A fixed-step reference must be much finer than the step it checks."""
    return "step" not in reference or reference["step"] <= h / 2.5


@pytest.mark.parametrize(
    ("path", "t_end", "tolerances", "reference"),
    [
        # DOP853 rtol 1e-7 as the scene file gives it: an independent (explicit RK) integrator
        (FLEXIBLE, 0.3, (1e-3, 1e-4), {"method": "DOP853", "rtol": 1e-9, "atol": 1e-12}),
        (PENDULUM, 0.05, (1e-5, 1e-6), {"method": "genalpha", "rho_inf": 0.8, "step": 2e-5}),
        (CHAIN, 0.15, (1e-3, 1e-4), {"method": "genalpha", "rho_inf": 0.8, "step": 1e-4}),
    ],
    ids=["flexible_pendulum", "pendulum", "eight_link_chain"],
)
def test_auto_meets_the_tolerance_and_a_tighter_one_reduces_the_error(
    path, t_end, tolerances, reference
):
    ref = _reference(path, t_end, reference)
    errors = []
    for tol in tolerances:
        b, r = _auto(path, t_end, tol)
        np.testing.assert_allclose(r.t, ref.t)
        err = float(position_error(b.mesh, r.q, ref.q).max())
        c = b.choice
        assert c.predicted_error <= tol * (1 + 1e-9)
        if c.limited_by == "tolerance":
            assert c.predicted_error == pytest.approx(tol, rel=1e-9)
        elif c.limited_by == "output spacing":  # a loose tolerance: the spacing is smaller
            assert c.h == pytest.approx(np.diff(b.times).max(), rel=1e-12)
        else:  # at most twice the last pilot's step (the error scaling is trusted that far)
            assert (c.limited_by, c.h) == ("pilot step", pytest.approx(2 * c.pilot_step))
        assert r.counters["steps"] >= t_end / c.h * (1 - 1e-9)
        assert err <= SAFETY_FACTOR * tol, (tol, err, c)
        assert h_ref_ok(reference, c.h)
        errors.append(err)
    assert errors[0] / errors[1] >= 5.0, errors


def test_max_step_and_output_spacing_bound_the_step():
    doc = _doc(PENDULUM)
    doc["integrator"] = {"max_step": 1e-3, "tolerance": 0.5}
    b = build(parse_scene(doc, PENDULUM))
    c = choose(b)
    assert c.h == 1e-3 and c.limited_by == "max_step" and b.options["h"] == 1e-3
    b = build(parse_scene(_doc(PENDULUM, **{"integrator.tolerance": 0.5}), PENDULUM))
    c = choose(b)  # 11 outputs over 0.05 s: 5 ms apart
    assert c.h == pytest.approx(5e-3) and c.limited_by == "output spacing"


def test_the_choice_is_made_once_per_end_time_and_reported_in_one_line():
    b = build(parse_scene(_doc(PENDULUM), PENDULUM))
    lines: list[str] = []
    r1 = run(b, report=lines.append)
    first = b.choice
    r2 = run(b, report=lines.append)
    assert b.choice is first and len(lines) == 1
    np.testing.assert_array_equal(r1.q, r2.q)
    assert lines[0].startswith(f"icada: integrator auto: hht h = {first.h:.3g} s")
    assert "pilot error estimate" in lines[0] and "took" in lines[0] and "\n" not in lines[0]
    run(b, t_end=0.02, report=lines.append)  # another end time: chosen again
    assert len(lines) == 2 and b.choice.t_end == 0.02


# ------------------------------------------------------------------------------ results file
def test_simulate_reports_the_choice_and_records_it_in_settings(tmp_path, capsys):
    from solver.results import read_results

    doc = _doc(PENDULUM)
    scene = tmp_path / "auto.toml"
    text = PENDULUM.read_text(encoding="utf-8")
    start = text.index("[integrator]")
    scene.write_text(text[:start] + text[text.index("[output]") :], encoding="utf-8")
    assert "integrator" not in tomllib.loads(scene.read_text(encoding="utf-8")) and doc
    out = tmp_path / "auto.h5"
    assert main(["simulate", str(scene), "-o", str(out)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("icada: integrator auto: hht h = ")
    assert main(["simulate", str(scene), "-o", str(tmp_path / "quiet.h5"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""  # --quiet: not even the choice
    res = read_results(out)
    integ = res.settings["integrator"]
    auto = integ["auto"]
    assert integ["method"] == "HHT" and integ["h"] == auto["h"] and integ["alpha"] == -0.2
    assert auto["tolerance"] == 1e-3 and auto["t_end"] == 0.05 and auto["limited_by"]
    assert f"{auto['h']:.3g}" in err[0]
    assert json.loads(json.dumps(auto)) == auto  # plain JSON
    # a rerun with the recorded step reproduces the run
    doc["integrator"] = {"method": "hht", "step": auto["h"], "alpha": auto["alpha"]}
    again = run(build(parse_scene(doc, PENDULUM)))
    np.testing.assert_allclose(again.q, res.q, rtol=0, atol=1e-12)


def test_a_structure_at_rest_takes_the_output_spacing():
    # no gravity, no load: both pilot runs stay in the reference configuration, the error
    # estimate is round-off and nothing but the output spacing bounds the step
    doc = _doc(PENDULUM, **{"output.t_end": 0.05})
    del doc["gravity"]
    b = build(parse_scene(doc, PENDULUM))
    c = choose(b)
    assert c.pilot_error < 1e-14 and c.predicted_error < 1e-14
    assert c.limited_by == "output spacing" and c.h == pytest.approx(5e-3)
