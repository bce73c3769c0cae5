"""icada bench: references (elastica against Mattiasson and Exudyn's converged cantilever), ladder
settings, work-precision samples on the small cantilever, and the command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from icada.bench import BenchError, elastica, ladder_for, run_bench, settings_for, to_json
from icada.bench.report import fastest, recommend
from icada.cli import main
from icada.scenes import load_scene

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "samples" / "verification" / "cantilever_small.toml"
E, B, H, L = 2.07e11, 0.1, 0.1, 2.0
EA, EI = E * B * H, E * B * H**3 / 12


def test_elastica_inextensible_limit_matches_mattiasson():
    # Mattiasson (1981) Table 1, k = PL²/EI = 5: u/L = 0.38763, w/L = 0.71379 (ancf-reference §4.1).
    u = elastica(L, 1e8 * EA, EI, [0.0, -5 * EI / L**2], law="exudyn") / L
    assert u == pytest.approx([-0.38763, -0.71379], abs=6e-6)


def test_elastica_exudyn_law_matches_exudyn_converged_cantilever():
    # Exudyn ANCFcantileverTest (k = 3), 64 elements converged: (-0.508537304326, -1.207239854550).
    u = elastica(L, EA, EI, [0.0, -3 * EI / L**2], law="exudyn")
    assert u == pytest.approx([-0.508537304326, -1.207239854550], abs=2e-9)


def test_elastica_cable_law_has_the_linear_limit():
    P = 1e-6 * EI / L**2
    u = elastica(L, EA, EI, [0.0, -P])
    assert u[1] == pytest.approx(-P * L**3 / (3 * EI), rel=1e-9)


def test_settings_cover_every_axis_with_valid_scene_documents():
    scene = load_scene(SMALL)
    doc = __import__("tomllib").loads(SMALL.read_text())
    ladder = ladder_for(scene)
    settings = settings_for(scene, doc, ladder, ["elements", "steps", "force-model", "integrator"])
    n = len(ladder.elements)
    assert len(settings) == n + len(ladder.steps) + n * len(ladder.force_models) + len(ladder.steps)
    assert {s.line for s in settings} >= {"elements", "steps", "force-model=elastic-line"}
    with pytest.raises(BenchError, match="unknown axis 'mesh'"):
        settings_for(scene, doc, ladder, ["mesh"])


@pytest.fixture(scope="module")
def small_result():
    return run_bench(SMALL, ["elements"], repeats=1)


def test_cable_cantilever_is_exact_on_every_rung(small_result):
    # Cubic Hermite cables reproduce the linear tip-loaded cantilever exactly, so every rung's
    # error is at the Newton tolerance (1e-7 relative residual), nowhere near the 1e-6 target.
    errs = [s.error for s in small_result["samples"]]
    assert all(s.success for s in small_result["samples"])
    assert max(errs) < 1e-6
    assert small_result["reference"]["kind"] == "analytic"
    assert small_result["reference"]["scale"] == pytest.approx(6.666666e-05, rel=1e-6)


def test_fastest_and_recommended_pick_from_successful_samples(small_result):
    best = recommend(small_result)
    assert best is not None and best.error <= small_result["target"]
    assert fastest(small_result["samples"], 1e-30) is None
    doc = to_json(small_result)
    assert doc["recommended"] == f"{best.setting.line} {best.setting.label}"
    assert all(math.isfinite(s["error"]) for s in doc["samples"])


def _write_scene(tmp_path: Path) -> Path:
    text = (ROOT / "samples" / "sweeps" / "pendulum.toml").read_text()
    text = text.replace('name = "pendulum"', 'name = "bench_test_pendulum"')
    text = text.replace("n_elements = 4", "n_elements = 2").replace("t_end = 0.05", "t_end = 0.2")
    path = tmp_path / "p.toml"
    path.write_text(text)
    return path


def test_finest_reference_and_second_order_hht(tmp_path, monkeypatch):
    # Steps 20, 10, 5 ms against a run with a quarter of the smallest step and twice the elements.
    # HHT is second order (α = −0.05 only adds O(h²) damping), so while the time error dominates
    # each halving divides the error by about 4; the space error (2 vs 4 cubic elements) is the floor.
    from icada.bench import ladders

    monkeypatch.setitem(
        ladders.LADDERS,
        "bench_test_pendulum",
        ladders.Ladder(elements=(2,), steps=(2e-2, 1e-2, 5e-3)),
    )
    res = run_bench(_write_scene(tmp_path), ["steps"], repeats=1)
    assert res["reference"]["kind"] == "finest"
    errs = np.array([s.error for s in res["samples"]])
    assert 3.0 < errs[0] / errs[1] < 5.0


def test_steps_ladder_of_a_scene_without_integrator(tmp_path, monkeypatch):
    # A scene that leaves the integrator to icada (method auto) is benchmarked with HHT at the
    # rung's step (auto's method): the same second-order error ratios as the explicit scene.
    from icada.bench import ladders

    monkeypatch.setitem(
        ladders.LADDERS,
        "bench_test_pendulum",
        ladders.Ladder(elements=(2,), steps=(2e-2, 1e-2, 5e-3)),
    )
    text = _write_scene(tmp_path).read_text()
    start = text.index("[integrator]")
    path = tmp_path / "auto.toml"
    path.write_text(text[:start] + text[text.index("[output]") :])
    assert load_scene(path).integrator.auto
    res = run_bench(path, ["steps"], repeats=1)
    errs = np.array([s.error for s in res["samples"]])
    assert np.all(np.isfinite(errs)) and 3.0 < errs[0] / errs[1] < 5.0


def test_cli_json_and_report(tmp_path, capsys):
    out = tmp_path / "r.md"
    assert (
        main(["bench", str(SMALL), "--ladder", "steps", "--json", "--repeats", "1", "-o", str(out)])
        == 0
    )
    doc = json.loads(capsys.readouterr().out)
    assert doc["scene"] == "cantilever_small" and len(doc["samples"]) == 2
    assert out.read_text().startswith("## cantilever_small")
    assert out.with_suffix(".png").stat().st_size > 1000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--ladder", "bogus"], "unknown axis 'bogus'"),
        (["--repeats", "0"], "argument --repeats: must be an integer >= 1, got '0'"),
        (["-o", "/nonexistent/dir/r.md"], "does not exist"),
    ],
)
def test_cli_errors_are_one_line(capsys, argv, message):
    assert main(["bench", str(SMALL), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_refused_setting_is_a_failed_sample_and_t_end_shortens(tmp_path, monkeypatch):
    # The eight-link chain probes element 7 (link 8): a 4-element rung is refused by the scene
    # builder, and must come back as a failed sample naming the probe, not abort the ladder.
    from icada.bench import ladders

    text = (ROOT / "samples" / "verification" / "eight_link_chain.toml").read_text()
    path = tmp_path / "chain.toml"
    path.write_text(text.replace('name = "eight_link_chain"', 'name = "bench_test_chain"'))
    monkeypatch.setitem(
        ladders.LADDERS,
        "bench_test_chain",
        ladders.Ladder(elements=(4, 8), steps=(4e-3,), t_end=0.02, refine_elements=False),
    )
    res = run_bench(path, ["elements"], repeats=1)
    bad, good = res["samples"]
    assert not bad.success and "link8_tip" in bad.message and "not in the mesh" in bad.message
    # n = 8 is the scene itself at the reference's resolution in space: only the time error of
    # h = 1 ms against 0.25 ms remains, far below the 1e-3 target.
    assert good.success and good.error < 1e-4
    assert good.counters["steps"] == 20  # t_end 0.02 s at the scene's 1 ms step
