"""Thesis Table III runner (benchmarks/scenes/bench_table3.py): counters, tangents, hourglass modes,
rendering."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks import harness
from benchmarks.scenes import bench_table3 as table3
from benchmarks.scenes.bench_table3 import MODELS, THESIS


@pytest.fixture(scope="module")
def sim_rows():
    # h = 2⁻¹⁰ s and t_end = 4h are exact binary fractions: exactly 4 steps, no landing sliver
    return table3.per_simulated_second(n_elements=4, t_end=4 / 1024, step=1 / 1024, repeats=1)


def test_per_simulated_second_counts_every_model(sim_rows):
    assert [r["model"] for r in sim_rows] == list(MODELS)
    # 4 cable2d elements pinned at the start: 5 nodes × 4 coordinates − 2; beam2d 5 × 6 − 2.
    assert [r["n_dof"] for r in sim_rows] == [18, 28, 28, 28, 28]
    for r in sim_rows:
        assert r["success"] and r["wall_per_sim_s"] > 0 and r["cpu_per_sim_s"] > 0
        assert r["steps"] == 4 and r["halvings"] == 0
        # full Newton: at least one iteration per step and one tangent per iteration
        assert r["newton"] >= r["steps"] and r["tangents"] == r["newton"]
        assert r["newton_per_step"] == pytest.approx(r["newton"] / r["steps"])
        assert 0 < r["kernel_share"] <= 1
    assert sim_rows[0]["relative"] == 1.0
    assert [r["thesis"] for r in sim_rows] == [1, 37, 128, 57, 47]


def test_reduced_rules_keep_the_chain_spectrum(sim_rows):
    # At the straight reference the linearised strain is quadratic along the axis (cubic shapes)
    # and linear through the section, so the linearised energy density is quartic in x and
    # quadratic in y: 3 × 2 Gauss points integrate the stiffness exactly and CM 522 / 422 have
    # the spectrum of CM full (no stiffer, no softer chain). A 2 × 2 rule is inexact and a 4 × 1
    # rule has hourglass modes: both change the spectrum, so the comparison can fail.
    import scipy.linalg as sl

    from solver.forces import Continuum

    w = {r["model"]: r["omega_max"] for r in sim_rows}
    assert w["CM 522"] == pytest.approx(w["CM full"], rel=1e-9)
    assert w["CM 422"] == pytest.approx(w["CM full"], rel=1e-9)

    def spectrum(rule):
        b = table3._build("CM full", 4, 4 / 1024, 1 / 1024)
        el, m = b.model.elastic, b.model
        m.elastic = Continuum(el.element, el.size, el.e0, m.material, None, rule)
        K = m.tangent(0.0, b.q0, np.zeros_like(b.q0))[0].toarray()
        return sl.eigh(0.5 * (K + K.T), m.M.toarray(), eigvals_only=True)[1:]  # drop the swing

    full = spectrum("full")
    for rule in ("522", "422"):
        assert np.abs(spectrum(rule) / full - 1).max() < 1e-8
    for rule in ((2, 2), (4, 1)):
        assert np.abs(spectrum(rule) / full - 1).max() > 1e-3


@pytest.mark.parametrize("name", ["CM full", "CM 522", "CM 422"])
def test_continuum_tangent_matches_finite_differences_on_the_swung_chain(name):
    # 8 links pinned at the start, swung for 50 ms under gravity (the Table III configuration):
    # the assembled K must be −∂Q/∂q. Central differences (δ = 1e-6 relative) agree to ≈1e-10
    # here; dropping the geometric (stress) term leaves 1.9e-6 — the gravity prestress is small —
    # and a 0.1 % error in the material term 1e-3, so 1e-8 separates right from wrong.
    assert table3.tangent_fd_error(name, n_elements=8, t_end=0.05) < 1e-8


@pytest.mark.parametrize("dim", [2, 3])
def test_reduced_rules_have_no_hourglass_modes(dim):
    # A free straight element has exactly the rigid-body zero modes of the linearised stiffness
    # (2-D: 2 translations + 1 rotation; 3-D: 3 + 3). One section point per direction would add
    # zero-energy modes (bending through the section unsampled): the count detects them.
    from solver.elements import Beam2D, Beam3D, Section
    from solver.forces import Continuum, Material

    sec, mat = Section.rectangle(0.02, 0.02), Material(E=2e9, nu=0.3)
    el = (Beam2D if dim == 2 else Beam3D)(section=sec)
    nk, L = len(el.node_kinds), 1.0 / 64
    E0 = np.zeros((1, 2, nk, dim))
    E0[0, 1, 0, 0] = L
    for j in range(1, nk):
        E0[0, :, j, j - 1] = 1.0
    e0 = E0.reshape(1, -1)

    def zero_modes(rule):
        K = Continuum(el, np.array([L]), e0, mat, sec, rule).tangent(e0)[0]
        w = np.linalg.eigvalsh(0.5 * (K + K.T))
        return int(np.sum(np.abs(w) < 1e-9 * w.max()))

    rigid = 3 if dim == 2 else 6
    assert [zero_modes(r) for r in ("full", "522", "422")] == [rigid] * 3
    assert zero_modes((4,) + (1,) * (dim - 1)) > rigid


@pytest.mark.parametrize("dim", [2, 3])
def test_chain_case_reference_is_stress_free(dim):
    for name in MODELS:
        force, e = table3.chain_case(name, 5, dim)
        assert e.shape == force.e0.shape
        Q0 = force.forces(force.e0)
        Q = force.forces(e)
        # straight reference: no force there; the perturbed state strains every element
        assert np.abs(Q0).max() <= 1e-9 * np.abs(Q).max()


def test_unknown_model_is_a_one_line_error():
    from icada.errors import IcadaError

    with pytest.raises(IcadaError, match=r"^table3: unknown model 'CM 333', expected one of"):
        table3.chain_case("CM 333", 4)


def test_per_evaluation_rows():
    rows = table3.per_evaluation(n_elements=4, dim=2, repeats=1)
    assert [r["model"] for r in rows] == list(MODELS)
    for r in rows:
        assert 0 < r["force_us"] < r["newton_us"]
        assert r["force_us_el"] == pytest.approx(r["force_us"] / 4)
    assert rows[0]["force_rel"] == 1.0 and rows[0]["newton_rel"] == 1.0


def test_fit_linear_cost_recovers_fixed_and_per_element_cost():
    n = np.array([10, 30, 100, 300, 1000])
    a, b = table3.fit_linear_cost(n, 25.0 + 0.75 * n)
    assert a == pytest.approx(25.0, rel=1e-12) and b == pytest.approx(0.75, rel=1e-12)
    with pytest.raises(ValueError, match="two distinct sizes"):
        table3.fit_linear_cost([10, 10], [1.0, 2.0])


def test_single_blas_thread_pins_and_restores():
    libs = harness._openblas_setters()
    if not libs:
        pytest.skip("no OpenBLAS found in /proc/self/maps")
    before = [get() for get, _ in libs]
    with harness.single_blas_thread() as n:
        assert n == len(libs) and [get() for get, _ in libs] == [1] * n
    assert [get() for get, _ in libs] == before


def test_size_sweep_and_markdown():
    sw = table3.size_sweep(sizes=(2, 6), dim=2, repeats=1)
    assert sw["sizes"] == [2, 6] and [r["model"] for r in sw["rows"]] == list(MODELS)
    assert all(len(r["force_us"]) == 2 and len(r["newton_us"]) == 2 for r in sw["rows"])
    assert sw["rows"][0]["force_rel_el"] == pytest.approx(1.0)

    def ev(i, m):
        return {
            "model": m,
            "n_elements": 128,
            "dim": 3,
            "force_us": 128.0 * (1 + i),
            "force_us_el": 1.0 + i,
            "newton_us_el": 2.0 + i,
            "force_rel": 1.0 + i,
            "newton_rel": 1.0 + 2 * i,
        }

    per_eval = [ev(i, m) for i, m in enumerate(MODELS)]

    def sim(i, m, tol):
        return {
            "model": m,
            "n_elements": 64,
            "connection": "c1",
            "step": 1e-3,
            "t_end": 0.05,
            "n_dof": 388,
            "success": True,
            "cpu_per_sim_s": 2.0 * (i + 1),
            "cpu_relative": i + 1.0,
            "newton_per_step": 2.0 + i,
            "tangents": 100 + i,
            "halvings": i,
            "kernel_share": 0.25,
            "steps": 50,
            "omega_max": 1.5e5,
            "floor": 3e-8,
            "newton_tol": tol,
        }

    per_sim = [sim(i, m, 1e-8) for i, m in enumerate(MODELS)]
    loose = [sim(0, m, 1e-6) for m in MODELS]
    md = table3.to_markdown(per_eval, per_sim, sw, load=(1.5, 1.2), per_sim_loose=loose)
    lines = md.splitlines()
    assert lines[0] == "## Thesis Table III on a chain of straight links"
    rows = [ln for ln in lines if ln.startswith("| CM 422 |")]
    assert len(rows) == 2  # main table and size sweep
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[1] == "4 2 2" and cells[-1] == str(THESIS["CM 422"])
    # force µs/el, ratio, F+K µs/el, ratio, s/sim s, ratio, Newton/step, tangents, halvings, loose
    assert cells[2:11] == ["5.00", "5.0", "6.00", "9.0", "10.0", "5.0", "6.00", "104", "4"]
    assert cells[11:15] == ["2.00", "1.0", "2.00", "0"]
    assert "1.20–1.50" in md and "OpenBLAS" in md and "newton_tol = 1e-06" in md
    header = next(ln for ln in lines if ln.startswith("| model | points"))
    assert header.count("|") == rows[0].count("|") == lines[lines.index(header) + 1].count("|")
    sweep_header = next(ln for ln in lines if ln.startswith("| model | n=2"))
    assert sweep_header.count("|") == rows[1].count("|")


def test_roundoff_floor_grows_like_n_squared():
    # The elastic forces cancel terms of size E·A·|r|/l to the gravity load: their round-off,
    # relative to the load, grows like n². 4× the elements -> ≈16× the floor; it crosses HHT's
    # default Newton test (1e-8) between 16 and 64 links, where Newton starts to stagnate.
    with table3.single_blas_thread():
        f16 = table3.roundoff_floor(table3._build("CM full", 16, 0.05, 1e-3))
        f64 = table3.roundoff_floor(table3._build("CM full", 64, 0.05, 1e-3))
    assert 8 < f64 / f16 < 32
    assert f16 < 1e-8 < f64


def test_perturbation_keeps_the_strain_level_at_any_size():
    # 1 mm links: a 1e-3 m position perturbation would be 100 % strain (and invert Neo-Hookean
    # elements); positions move by 1e-3·l, gradients by 1e-3.
    from solver.elements import Beam3D, Section
    from solver.forces import Continuum, Material

    el = Beam3D(section=Section.rectangle(0.02, 0.01))
    force, e = table3.chain_case("CM full", 1000, 3)
    d = (e - force.e0).reshape(1000, 2, 4, 3)
    assert np.std(d[:, :, 0]) == pytest.approx(1e-6, rel=0.1)
    assert np.std(d[:, :, 1:]) == pytest.approx(1e-3, rel=0.1)
    nh = Continuum(el, force.size, force.e0, Material(E=2e9, nu=0.3), None, law="neo-hookean")
    assert np.isfinite(nh.forces(e)).all()
