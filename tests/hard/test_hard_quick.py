"""Quick hard cases (issue 7): each reaches a correct answer or stops with a diagnosis naming the
cause — never silent NaN, never a hang. The long versions and the summary table are
benchmarks/hard/run_hard.py and docs/stability.md."""

from __future__ import annotations

import numpy as np
import pytest

from tests.hard.cases import ROOT, base_doc, run_doc, thin_cantilever

OK = ("correct", "diagnosed")


@pytest.mark.parametrize(
    ("slenderness", "model", "tol"),
    [
        (1e3, "simplified-eb", 1e-4),
        (1e4, "simplified-eb", 1e-4),
        (1e3, "continuum rule=422", 1e-2),
    ],
)
def test_thin_beams_correct_or_diagnosed(slenderness, model, tol):
    # Tip force PL²/EI = 1, 8 elements: the simplified model has no axial–bending coupling in its
    # bending term and reaches the elastica; the reduced continuum element must either reach it
    # or stop with a named cause (it stops: curvature-thickness locking at slenderness 1e3).
    doc, ref = thin_cantilever(slenderness, model)
    out = run_doc(doc, "tip", ref, tol=tol)
    assert out.status in OK, out


@pytest.mark.parametrize(
    ("slenderness", "model", "ratio", "tol32"),
    [
        (1e3, "cable-eb", 8.0, 1e-5),
        (1e4, "cable-eb", 4.0, 3e-4),
    ],
)
def test_thin_beams_lock_but_converge(slenderness, model, ratio, tol32):
    # Membrane locking (exact-strain cable: spurious axial strain of the cubic interpolation,
    # weighted by EA/EI ∝ slenderness²) makes 8 elements far less accurate than for a stocky beam
    # (cable 1e3: 2.6e-3 relative), but refinement converges: each halving divides the error by at
    # least `ratio`. (The fully parameterised beams lock through the transverse normal strain of
    # their linear r_y and scenes stop them with a locking diagnosis: tests/hard/test_hard_thin.py.)
    errors = []
    for n in (8, 16, 32):
        doc, ref = thin_cantilever(slenderness, model, n=n)
        out = run_doc(doc, "tip", ref, tol=np.inf)
        assert out.status == "correct", out
        errors.append(out.error)
    assert errors[1] < errors[0] / ratio and errors[2] < errors[1] / ratio, errors
    assert errors[2] < tol32, errors


def test_poisson_locking_and_its_remedy():
    # Slenderness 20, ν = 0.3, linear range. Planar Poisson locking stiffens pure bending by 1/0.91
    # (ancf-reference quick table #6), so the locked tip deflection is ~9 % short; the centre-line
    # remedy must recover the ν = 0 answer (which carries the same shear/discretisation error).
    runs = {}
    for nu, remedy in ((0.3, "none"), (0.3, "centreline"), (0.0, "none")):
        doc, ref = thin_cantilever(20, "continuum", k=1e-4, nu=nu, remedy=remedy, load_steps=1)
        runs[nu, remedy] = run_doc(doc, "tip", ref, tol=1.0)
    locked, fixed, plain = runs[0.3, "none"], runs[0.3, "centreline"], runs[0.0, "none"]
    assert locked.error == pytest.approx(0.09, abs=0.01)
    assert fixed.error < 5e-3 and abs(fixed.error - plain.error) < 1e-3


def _pendulum(step: float, t_end: float, alpha: float, n_outputs: int = 5) -> dict:
    d = base_doc("pendulum")
    d["integrator"] = {"method": "hht", "step": step, "alpha": alpha}
    d["output"] = {"t_end": t_end, "n_outputs": n_outputs}
    return d


@pytest.mark.parametrize("step", [0.02, 0.05])
def test_hht_large_steps_do_not_gain_energy(step):
    # Steps 20–50x the scene's (far beyond the axial period, ~1e-4 s): HHT (α = −0.3) must either
    # stop with a named cause or finish without gaining energy (it is dissipative).
    out = run_doc(
        _pendulum(step, 0.2, -0.3), "energy", np.zeros(4), tol=np.inf, final_only=False, scale=1.0
    )
    assert out.status in OK, out
    if out.status == "correct":
        from icada.scenes import parse_scene
        from icada.scenes.builder import build, run

        E = run(build(parse_scene(_pendulum(step, 0.2, -0.3), "hard.toml"))).probes["energy"]
        assert np.all(E[:, 3] <= E[0, 3] + 1e-6 * np.abs(E[:, 2]).max())


def test_long_run_energy_drift_trapezoidal():
    # α = 0 (trapezoidal rule) conserves energy up to the Newton tolerance: 400 steps of 1 ms.
    from icada.scenes import parse_scene
    from icada.scenes.builder import build, run

    res = run(build(parse_scene(_pendulum(1e-3, 0.4, 0.0, 9), "hard.toml")))
    assert res.success
    E = res.probes["energy"]
    drift = np.abs(E[:, 3] - E[0, 3]).max() / np.abs(E[:, 2]).max()
    assert drift < 1e-3


def test_same_model_in_mm_and_m():
    from icada.conversion import convert
    from icada.io import read

    m, mm = read(ROOT / "samples" / "chain.step"), read(ROOT / "samples" / "chain_mm.step")
    assert mm.metres_per_unit == 1e-3 and m.metres_per_unit == 1.0
    a, b = convert(m, element="cable2d").mesh, convert(mm, element="cable2d").mesh
    assert a.n_dof == b.n_dof
    np.testing.assert_allclose(b.nodes, a.nodes, rtol=1e-9, atol=1e-12)


def _curve_model(curve):
    from icada.geometry.model import CadModel, Entity

    return CadModel(
        file="hard.json",
        format="json",
        length_unit="m",
        metres_per_unit=1.0,
        entities=(Entity("c1", curve, {}),),
    )


@pytest.mark.parametrize("w", [1e-3, 1e-8, 1e-14])
def test_nurbs_weight_near_zero_is_finite_or_refused(w):
    from icada.conversion import convert
    from icada.errors import IcadaError
    from icada.geometry import BSplineCurve

    c = BSplineCurve(
        2,
        np.array([0, 0, 0, 1, 1, 1.0]),
        np.array([[0, 0], [1, 1], [2, 0.0]]),
        weights=np.array([1.0, w, 1.0]),
    )
    # A rational quadratic with middle weight w has its apex at height w/(1+w) at u = 1/2.
    assert c.evaluate(0.5)[1] == pytest.approx(w / (1 + w), rel=1e-9)
    with pytest.raises(IcadaError, match="c1: a rational"):
        convert(_curve_model(c), element="cable2d")
    with pytest.raises(IcadaError, match="weights must be finite and > 0"):
        BSplineCurve(2, c.knots, c.control_points, weights=np.array([1.0, 0.0, 1.0]))


@pytest.mark.parametrize("gap", [1e-6, 1e-12, 0.0])
def test_nearly_coincident_knots(gap):
    from icada.conversion import convert
    from icada.errors import IcadaError
    from icada.geometry import BSplineCurve

    P = np.array([[0, 0], [1, 1], [2, 0], [3, 1], [4, 0], [5, 1.0]])
    c = BSplineCurve(3, np.array([0, 0, 0, 0, 0.5, 0.5 + gap, 1, 1, 1, 1.0]), P)
    try:
        mesh = convert(_curve_model(c), element="cable2d").mesh
    except IcadaError as exc:
        assert "c1" in str(exc) and "\n" not in str(exc)
        return
    assert np.all(np.isfinite(mesh.nodes)) and np.all(mesh.sizes > 0)


@pytest.mark.parametrize(
    "points",
    [
        np.ones((4, 2)),  # every control point the same: no curve at all
        np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]),  # doubled end: zero end tangent
    ],
)
def test_degenerate_control_polygon_is_refused_cleanly(points):
    from icada.conversion import convert
    from icada.errors import IcadaError
    from icada.geometry import BSplineCurve

    c = BSplineCurve(3, np.array([0, 0, 0, 0, 1, 1, 1, 1.0]), points)
    with pytest.raises(IcadaError, match="no tangent at u = 0") as info:
        convert(_curve_model(c), element="cable2d")
    assert "\n" not in str(info.value)
