"""Scene files: schema validation (one-line errors naming file, table, key), the builder, probes,
moments, time functions and the ``icada simulate`` command."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tomllib

from icada.cli import main
from icada.errors import SceneError
from icada.scenes import TimeFunction, load_scene, parse_scene
from icada.scenes.builder import build, run
from icada.scenes.schema import NAMED_TABLES, SCHEMA

ROOT = Path(__file__).resolve().parents[1]
VERIFICATION = ROOT / "samples" / "verification"
SCENES = sorted(VERIFICATION.glob("*.toml"))

BASE = """
[geometry]
type = "straight"
length = 1.0
n_elements = 4

[element]
type = "cable2d"

[material]
E = 1e7
rho = 1000.0

[section]
width = 0.02
height = 0.02

[force]
model = "cable-eb"

[joints.clamp]
type = "clamp"
at = "start"

[integrator]
method = "static"
load_steps = 2

[probes.tip]
quantity = "displacement"
at = "end"
"""


def _doc(extra: str = "", base: str = BASE) -> dict:
    return tomllib.loads(base + extra)


def _error(doc: dict, **kw) -> str:
    with pytest.raises(SceneError) as info:
        parse_scene(doc, "beam.toml", **kw)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("beam.toml:")
    return msg


# ----------------------------------------------------------------------------------- validation
def test_every_sample_scene_parses_and_builds():
    assert {p.name for p in SCENES} >= {
        "cantilever_small.toml",
        "cantilever_elastica.toml",
        "rollup.toml",
        "flexible_pendulum.toml",
        "eight_link_chain.toml",
        "eight_link_chain_stiff.toml",
    }
    for path in SCENES:
        b = build(load_scene(path))
        assert b.mesh.n_dof == b.q0.size == b.v0.size
        for name, probe in b.probes.items():
            assert np.all(np.isfinite(probe(0.0, b.q0, b.v0))), (path.name, name)


def test_chain_reports_the_thesis_dof_count():
    b = build(load_scene(VERIFICATION / "eight_link_chain_stiff.toml"))
    # 16 node copies × (r, r_x, r_y) × 2 = 96 coordinates; 7 pins (14) and the base (2) eliminated.
    assert (b.mesh.n_coordinates, b.mesh.n_dof, b.n_constraints_eliminated) == (96, 80, 16)


def test_unknown_key_suggests_the_closest():
    doc = _doc()
    doc["section"]["widht"] = doc["section"].pop("width")
    msg = _error(doc)
    assert "[section] unknown key 'widht'" in msg and "did you mean 'width'" in msg


def test_unknown_table_suggests_the_closest():
    doc = _doc()
    doc["integrater"] = doc.pop("integrator")
    assert "unknown table [integrater]" in _error(doc) and "'integrator'" in _error(doc)


@pytest.mark.parametrize(
    ("table", "key", "value", "expected"),
    [
        ("material", "E", "steel", "[material] E must be a finite number, got string 'steel'"),
        ("material", "rho", -1.0, "[material] rho must be > 0"),
        ("geometry", "n_elements", 2.5, "[geometry] n_elements must be an integer >= 1"),
        ("force", "model", "cable_EB", "model = 'cable_EB' is not one of"),
        ("integrator", "method", "hhtt", "did you mean 'hht'"),
    ],
)
def test_wrong_types_and_values(table, key, value, expected):
    doc = _doc()
    doc[table][key] = value
    assert expected in _error(doc)


@pytest.mark.parametrize(
    ("patch", "expected"),
    [
        (
            {"force": {"model": "continuum"}},
            "model 'continuum' does not work with element 'cable2d'",
        ),
        (
            {"element": {"type": "beam2d"}, "force": {"model": "cable-eb"}},
            "does not work with element 'beam2d'",
        ),
        ({"material": {"E": 1e7, "rho": 1.0, "mu": 3.0}}, "Neo-Hookean parameter"),
        ({"gravity": {"g": [0.0, 0.0, -9.81]}}, "[gravity] g has 3 components, the element is 2-D"),
        ({"section": {"width": 0.1, "A": 0.01, "I": 1e-6}}, "either width and height or A and I"),
        ({"integrator": {"method": "hht"}}, "method 'hht' needs key 'step'"),
        (
            {"integrator": {"method": "genalpha", "step": 1e-3, "alpha": -0.1}},
            "key 'alpha' does not apply to method 'genalpha'",
        ),
        ({"output": {"t_end": 1.0, "dt": 0.3}}, "dt = 0.3 does not divide t_end"),
        ({"initial": {"velocity": [1.0, 0.0]}}, "mean nothing to method 'static'"),
        ({"probes": {"r": {"quantity": "reaction", "joint": "clmap"}}}, "did you mean 'clamp'"),
        ({"probes": {"p": {"quantity": "position"}}}, "needs a location"),
        (
            {"probes": {"p": {"quantity": "energy", "at": "end"}}},
            "key 'at' does not apply to quantity 'energy'",
        ),
        (
            {"joints": {"j": {"type": "prescribed", "at": "end"}}},
            "prescribed needs at least one of x, y",
        ),
        ({"joints": {"j": {"type": "pin", "element": 1}}}, "unknown key 'element'"),
        (
            {"joints": {"j": {"type": "prescribed", "at": "end", "x": "wobble"}}},
            "names no [functions.wobble]",
        ),
        (
            {"loads": {"m": {"type": "moment", "at": "end", "value": [1.0, 2.0]}}},
            "value must be the moment about z",
        ),
        (
            {"functions": {"f": {"type": "sine", "amplitude": 1.0}}},
            "type 'sine' needs key 'frequency'",
        ),
        (
            {"functions": {"f": {"type": "ramp", "times": [0.0, 0.0], "values": [0.0, 1.0]}}},
            "strictly increasing",
        ),
        (
            {"geometry": {"type": "straight", "length": 1.0}},
            "type 'straight' needs key 'n_elements'",
        ),
        ({"geometry": {"type": "cad", "file": "nowhere.step"}}, "file 'nowhere.step' not found"),
    ],
)
def test_impossible_combinations(patch, expected):
    doc = _doc()
    for table, body in patch.items():
        if table in NAMED_TABLES:
            doc.setdefault(table, {}).update(body)
        else:
            doc[table] = body
    assert expected in _error(doc)


def test_simplified_eb_refuses_a_curved_cad_reference(tmp_path):
    doc = _doc()
    doc["geometry"] = {
        "type": "cad",
        "file": str(ROOT / "samples" / "circle.json"),
        "tolerance": 1e-5,
    }
    doc["force"] = {"model": "simplified-eb"}
    doc["probes"] = {}
    scene = parse_scene(doc, tmp_path / "s.toml")
    with pytest.raises(
        SceneError, match=r"\[force\] model 'simplified-eb' needs a straight reference"
    ):
        build(scene)


def test_cad_geometry_builds_through_the_converter():
    doc = _doc()
    doc["geometry"] = {
        "type": "cad",
        "file": str(ROOT / "samples" / "circle.json"),
        "tolerance": 1e-5,
    }
    doc["probes"] = {}
    b = build(parse_scene(doc, "circle_scene.toml"))
    r = b.mesh.nodes[:, 0]
    radius = np.linalg.norm(r - r.mean(axis=0), axis=1)
    assert b.mesh.n_elements >= 4 and np.ptp(radius) < 1e-4


def test_mesh_dependent_indices_are_checked_at_build():
    doc = _doc('\n[probes.p]\nquantity = "position"\nelement = 9\nxi = 0.5\n')
    with pytest.raises(SceneError, match=r"\[probes.p\] element 9 is not in the mesh \(0..3\)"):
        build(parse_scene(doc, "beam.toml"))


def test_overrides_replace_values_before_validation():
    s = load_scene(VERIFICATION / "flexible_pendulum.toml", {"output.t_end": 0.25})
    assert s.output.t_end == 0.25 and s.output.times[-1] == pytest.approx(0.25)
    with pytest.raises(SceneError, match="t_end must be > 0"):
        load_scene(VERIFICATION / "flexible_pendulum.toml", {"output.t_end": -1.0})


def test_docs_describe_every_key():
    from icada.scenes.system import SYSTEM_SCHEMA

    text = (ROOT / "docs" / "scenes.md").read_text()
    tables = {**SCHEMA, **SYSTEM_SCHEMA}
    missing = [f"{t}.{k}" for t, keys in tables.items() for k in keys if f"`{k}`" not in text]
    assert not missing and all(f"[{t}" in text for t in tables)


# ------------------------------------------------------------------------------ time functions
def test_time_functions_and_their_derivatives():
    f = TimeFunction("sine", amplitude=-0.01, frequency=0.05, phase=0.3, offset=0.2)
    t = np.linspace(0.0, 3.0, 7)
    assert f(t) == pytest.approx(0.2 - 0.01 * np.sin(0.1 * np.pi * t + 0.3), abs=1e-15)
    h = 1e-4
    assert f(t, 1) == pytest.approx((f(t + h) - f(t - h)) / (2 * h), rel=1e-7)
    assert f(t, 2) == pytest.approx((f(t + h) - 2 * f(t) + f(t - h)) / h**2, rel=1e-5)
    ramp = TimeFunction("ramp", times=(0.0, 1.0, 3.0), values=(0.0, 2.0, 1.0))
    assert ramp(np.array([-1.0, 0.5, 2.0, 5.0])) == pytest.approx([0.0, 1.0, 1.5, 1.0])
    assert ramp(np.array([-1.0, 0.5, 2.0, 5.0]), 1) == pytest.approx([0.0, 2.0, -0.5, 0.0])


# ------------------------------------------------------------------------------------- moments
def test_moment_load_tangent_matches_finite_differences():
    doc = _doc(
        '\n[loads.m]\ntype = "moment"\nat = "end"\nvalue = [3.0]\n'
        '[loads.f]\ntype = "force"\nelement = 1\nxi = 0.3\nvalue = [1.0, -2.0]\n'
    )
    b = build(parse_scene(doc, "beam.toml"))
    rng = np.random.default_rng(3)
    q = b.q0 + 0.05 * rng.standard_normal(b.q0.size)
    v = np.zeros_like(q)
    K = b.model.tangent(0.7, q, v)[0].toarray()
    h = 1e-6
    fd = np.stack(
        [
            -(b.model.forces(0.7, q + h * d, v) - b.model.forces(0.7, q - h * d, v)) / (2 * h)
            for d in np.eye(q.size)
        ],
        axis=1,
    )
    assert np.abs(K - fd).max() < 1e-6 * np.abs(K).max()


def test_moment_does_the_work_of_a_rotation():
    # 2-D: Q_a = M (−a_y, a_x)/|a|² is the gradient of M·atan2(a_y, a_x)
    from icada.scenes.model import PointMoment

    b = build(parse_scene(_doc(), "beam.toml"))
    mo = PointMoment(3, 0.25, [2.5], None)
    mo.bind(b.mesh)
    e = b.mesh.e0 + 0.1 * np.random.default_rng(1).standard_normal(b.mesh.n_coordinates)
    idx, q = mo.forces(0.0, e)

    def work(ee):
        a = mo.g @ ee[idx]
        return 2.5 * math.atan2(a[1], a[0])

    h = 1e-7
    grad = np.zeros_like(q)
    for i in np.ndindex(q.shape):
        d = np.zeros_like(e)
        d[idx[i]] = h
        grad[i] = (work(e + d) - work(e - d)) / (2 * h)
    assert q == pytest.approx(grad, rel=1e-6, abs=1e-9)


# ------------------------------------------------------------------------------- icada simulate
def _write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_simulate_json_and_results_file(tmp_path, capsys):
    from solver.results import read_results

    scene = _write(
        tmp_path, BASE + '\n[loads.tip]\ntype = "force"\nat = "end"\nvalue = [0.0, -1.0]\n'
    )
    out = tmp_path / "r.h5"
    assert main(["simulate", str(scene), "-o", str(out), "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary) == {
        "scene",
        "n_elements",
        "n_dof",
        "n_constraints_eliminated",
        "wall_time_s",
        "steps",
        "newton_iterations",
        "function_evaluations",
        "t_end",
        "probes",
    }
    assert (summary["n_elements"], summary["n_dof"], summary["n_constraints_eliminated"]) == (
        4,
        17,
        3,
    )
    assert summary["t_end"] == 1.0 and summary["steps"] == 2
    tip = summary["probes"]["tip"]
    assert tip["t"] == [0.0, 0.5, 1.0] and len(tip["value"][0]) == 2
    res = read_results(out)
    assert res.status == "complete" and res.q.shape == (3, 17)
    assert res.probes["tip"][1].tolist() == tip["value"]
    assert res.settings["scene"]["loads"]["tip"]["value"] == [0.0, -1.0]
    import h5py

    with h5py.File(out) as f:
        assert f["mesh"].attrs["format"] == "icada-ancf-mesh" and f["mesh/nodes"].shape == (5, 2, 2)


def test_simulate_user_error_is_one_line_exit_2(tmp_path, capsys):
    scene = _write(tmp_path, BASE.replace("E = 1e7", "Young = 1e7"))
    code = main(["simulate", str(scene), "-o", str(tmp_path / "r.h5")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("icada: error: ") and "[material] unknown key 'Young'" in err
    assert not (tmp_path / "r.h5").exists()


DIVERGING = (
    BASE.replace(
        'method = "static"\nload_steps = 2', 'method = "hht"\nstep = 0.01\nmax_iterations = 2'
    )
    + """
[functions.yank]
type = "ramp"
times = [0.0, 0.1, 0.1001]
values = [0.0, 0.0, 1e9]

[joints.end]
type = "prescribed"
at = "end"
x = "yank"

[output]
t_end = 0.5
dt = 0.02
"""
)


def test_simulate_divergence_exit_3_leaves_the_outputs_so_far(tmp_path):
    from solver.results import read_results

    scene = _write(tmp_path, DIVERGING)
    out = tmp_path / "r.h5"
    proc = subprocess.run(
        [sys.executable, "-m", "icada.cli", "simulate", str(scene), "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 3, proc.stderr
    assert proc.stderr.count("\n") == 1 and "divergence at t = 0.1" in proc.stderr
    res = read_results(out)
    assert res.status.startswith("failed: divergence")
    assert res.times.tolist() == pytest.approx([0.0, 0.02, 0.04, 0.06, 0.08, 0.1])


def test_simulate_ctrl_c_leaves_a_readable_file(tmp_path):
    import signal
    import time

    from solver.results import read_results

    out = tmp_path / "r.h5"
    # the pendulum swung for 100 s: long enough that the interrupt always arrives mid-run
    scene = tmp_path / "long_pendulum.toml"
    text = (VERIFICATION / "flexible_pendulum.toml").read_text()
    assert "t_end = 1.0\n" in text
    scene.write_text(text.replace("t_end = 1.0\n", "t_end = 100.0\n"))
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "icada.cli",
            "simulate",
            str(scene),
            "-o",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    deadline = time.monotonic() + 60
    # the first flush happens one second of wall time after the first output
    while time.monotonic() < deadline and not list(tmp_path.glob("r.h5.tmp-*")):
        time.sleep(0.05)
    time.sleep(2.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    res = read_results(out)
    assert res.status.startswith("failed: KeyboardInterrupt")
    assert res.times.size >= 1 and res.times[0] == 0.0 and np.all(np.diff(res.times) > 0)


def test_distributed_load_and_gravity_in_statics_match_beam_theory():
    # cantilever L = 1, EI = 1e7 · 0.02⁴/12; uniform load w: tip deflection w L⁴ / (8 EI)
    EI = 1e7 * 0.02**4 / 12
    w = 1e-3 * 8 * EI  # small: linear range
    dist = _doc(f'\n[loads.q]\ntype = "distributed"\nvalue = [0.0, {-w}]\n')
    tip_q = run(build(parse_scene(dist, "q.toml"))).probes["tip"][-1]
    rho = w / (9.81 * 0.02**2)  # same load per length from gravity
    grav = _doc("\n[gravity]\ng = [0.0, -9.81]\n")
    grav["material"]["rho"] = rho
    res = run(build(parse_scene(grav, "g.toml")))
    assert tip_q[1] == pytest.approx(-w / (8 * EI), rel=1e-5)
    assert res.probes["tip"][-1] == pytest.approx(tip_q, rel=1e-9, abs=1e-12)
    # load stepping ramps gravity with the load factor: half the load at λ = 0.5
    assert res.probes["tip"][1][1] == pytest.approx(0.5 * tip_q[1], rel=1e-3)


def test_step_halving_that_never_recovers_stops_with_a_diagnosis():
    # one Newton iteration against a 1e-12 tolerance only converges at h/2**12: without the
    # attempt budget this run crawled on for more than ten minutes
    scene = load_scene(
        ROOT / "samples" / "sweeps" / "pendulum.toml",
        overrides={"integrator.max_iterations": 1, "integrator.newton_tol": 1e-12},
    )
    result = run(build(scene))
    assert not result.success
    assert "step size collapsed" in result.message
    nominal = int(np.ceil(scene.output.t_end / scene.integrator.option("step")))
    attempts = result.counters["steps"] + result.counters["n_rejected"]
    assert attempts <= 64 * nominal + 1000


def test_elastic_line_clamp_converges_to_euler_bernoulli():
    # the elastic line bends through r_xx of the centre line only: a clamp that fixed just the
    # section gradients left a root hinge of stiffness GA·l_e, and the tip deflection grew with
    # refinement (+1.7 %, +5.3 %, +8.8 %, +15 % at 4/8/16/32 elements)
    E, h, L, P = 2.07e11, 0.1, 2.0, 43.125
    exact = P * L**3 / (3 * E * h**4 / 12)
    errors = []
    for n in (4, 8, 16, 32):
        scene = load_scene(
            VERIFICATION / "cantilever_small.toml",
            overrides={
                "element.type": "beam2d",
                "force.model": "elastic-line",
                "geometry.n_elements": n,
                "material.nu": 0.0,
            },
        )
        tip = run(build(scene)).probes["tip"][-1]
        errors.append(abs(-tip[1] - exact) / exact)
    assert all(b < a / 4 for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 2e-5


def test_newton_key_selects_modified_newton_with_the_same_answer():
    # [integrator] newton = "modified" keeps factorisations (fewer LUs) and converges to the
    # same states as full Newton (both to newton_tol); a misspelt value is one line naming it
    doc = tomllib.loads((VERIFICATION / "eight_link_chain_stiff.toml").read_text())
    doc["output"] = {"t_end": 0.1, "n_outputs": 3}
    runs = {}
    for newton in ("full", "modified"):
        doc["integrator"]["newton"] = newton
        b = build(parse_scene(doc, "chain.toml"))
        assert b.options["newton"] == newton
        runs[newton] = run(b)
    full, mod = runs["full"], runs["modified"]
    assert full.success and mod.success
    assert mod.counters["nlu"] < full.counters["nlu"] / 2
    np.testing.assert_allclose(mod.q, full.q, rtol=0, atol=1e-8)
    doc["integrator"]["newton"] = "modifed"
    assert "newton" in _error(doc) and "modifed" in _error(doc)



def test_force_damping_model_reaches_the_cable_eb_links(tmp_path):
    """``[force] damping_model = "viscoelastic"`` (thesis Eq. 4.16–4.21) reaches the links'
    cable-eb force (its physics: tests/solver); the key without ``damping`` or misspelt is
    refused naming it."""
    from icada.scenes import load_scene
    from icada.scenes.builder import build

    src = (ROOT / "samples/chain_swing.toml").read_text(encoding="utf-8")
    assert 'model = "cable-eb"' in src
    (tmp_path / "chain.step").write_bytes((ROOT / "samples/chain.step").read_bytes())
    scene = tmp_path / "s.toml"
    cases = {'damping = [1e5, 0.0]\ndamping_model = "viscoelastic"': True,
             "damping = [1e5, 0.0]": False}
    for extra, visco in cases.items():
        scene.write_text(src.replace('model = "cable-eb"', f'model = "cable-eb"\n{extra}'),
                         encoding="utf-8")
        model = build(load_scene(scene)).model
        elastic = (model.models[0] if hasattr(model, "models") else model).elastic
        assert elastic.viscoelastic is visco and elastic.eta[0] > 0
    for bad in ('damping_model = "viscoelastic"', 'damping = [1e5, 0.0]\ndamping_model = "visco"'):
        scene.write_text(src.replace('model = "cable-eb"', f'model = "cable-eb"\n{bad}'),
                         encoding="utf-8")
        with pytest.raises(SceneError, match="damping_model"):
            load_scene(scene)
