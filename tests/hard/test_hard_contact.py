"""Stiff contact (k = 1e9 N/m³) and high friction (μ = 1.2…3, slope up to 1e8 N·s/m³) on a cable
pressed onto a turning pulley (tests/hard/contact.py): implicit integrators at and far beyond the
contact period must reach v(t) = min(μ g t, U); explicit ones must either reach it or stop with a
message naming the time (here: the harness's force-evaluation budget, since the adaptive explicit
methods creep at their stability limit). Never NaN; wall time bounded by the budget."""

from __future__ import annotations

import numpy as np
import pytest

from tests.hard.contact import ContactRig, G, build, run_rig

SLIDING = ContactRig(mu=1.2, slope=1.0e6, speed=1.0)  # slides for the whole run (μ g t < U)
STICKING = ContactRig(mu=3.0, slope=1.0e8, speed=0.1)  # sticks at t = U/(μ g) = 3.4 ms


def test_rig_starts_in_static_equilibrium():
    # δ₀ = ρ A g/(k w): the normal pressure balances the weight, so the resultant vertical force
    # (contact + gravity) on the cable is zero to round-off at t = 0 and pressure/(k δ₀) = 1.
    system, q0, v0, probes = build(SLIDING)
    assert SLIDING.delta0 == pytest.approx(1000 * 0.01 * G / 1e9)
    # (the cubic Hermite arc is off the circle by ~1e-10 m, 1e-4 of δ₀)
    assert probes["gap"](0.0, q0, v0)[0] == pytest.approx(1.0, rel=1e-3)
    r = system.contact_state(0.0, q0, v0)
    weight = 1000 * 0.01**2 * SLIDING.length * G
    assert r.force[..., 1].sum() == pytest.approx(weight, rel=1e-3)
    # sliding friction at rest relative to the ground: μ N toward +x (tanh(σ) = 1 to 1e-12)
    assert r.force[..., 0].sum() == pytest.approx(SLIDING.mu * weight, rel=1e-3)


@pytest.mark.parametrize(
    ("rig", "method", "h", "expected"),
    # the contact period 2π/√(k w/ρA) = 0.63 ms: steps 1.6x and 8x beyond it
    [
        (SLIDING, "hht", 1e-3, "correct"),
        (SLIDING, "hht", 5e-3, "correct"),
        (SLIDING, "genalpha", 1e-3, "correct"),
        (STICKING, "hht", 1e-3, "correct"),
        (STICKING, "genalpha", 1e-3, "correct"),
        # at the stick transition (σ drops through 1 with c_t = 1e8) the plain Newton iteration
        # of an 8x-too-large step cycles; the line-search safeguard brings it through
        (STICKING, "hht", 5e-3, "correct"),
        (STICKING, "hht", 1e-2, "correct"),
        # a Newton starved of iterations cannot: a named diagnosis at the stick time
        (STICKING, "hht", 5e-3, "diagnosed"),
    ],
)
def test_implicit_large_steps(rig, method, h, expected):
    starved = {"newton_max_iter": 2} if expected == "diagnosed" else {}
    out = run_rig(rig, method, 0.02, h=h, **starved)
    assert out.status == expected, out
    if expected == "correct":
        assert out.error < 0.02
    else:
        assert "Newton" in out.message
        t_stop = float(out.message.split("t = ")[1].split(":")[0])
        t_stick = rig.speed / (rig.mu * G)  # 3.40 ms
        assert abs(t_stop - t_stick) < 0.1 * t_stick


@pytest.mark.parametrize("method", ["RK45", "DOP853", "adams"])
def test_explicit_stops_with_named_time_not_nan(method):
    out = run_rig(STICKING, method, 0.02, budget=1500, rtol=1e-5, atol=1e-8)
    assert out.status == "diagnosed", out
    assert "t = " in out.message and "1500 force evaluations" in out.message
    t_stop = float(out.message.split("t = ")[1].split(":")[0])
    assert 0.0 < t_stop < 0.02


def test_explicit_reaches_answer_within_budget_on_a_short_run():
    # 0.5 ms of sliding (≈ 170 stable steps of ~3 µs): the same law, within reach explicitly
    out = run_rig(SLIDING, "RK45", 5e-4, budget=20_000, tol=1e-3, rtol=1e-6, atol=1e-9)
    assert out.status == "correct", out
    assert np.isfinite(out.error)


@pytest.mark.parametrize(
    ("method", "options"),
    [
        ("hht", {"h": 5e-3, "newton_max_iter": 2}),
        ("RK45", {"rtol": 1e-5, "atol": 1e-8, "budget": 1500}),
    ],
)
def test_diagnosed_runs_write_only_finite_values(tmp_path, method, options):
    # the results file of a stopped run is closed as "failed: <message>" and holds the outputs
    # before the stop, all finite (nothing from the failed step is written)
    from solver.results import read_results

    path = tmp_path / "run.h5"
    out = run_rig(STICKING, method, 0.02, n_outputs=21, results=path, **options)
    assert out.status == "diagnosed", out
    res = read_results(path)
    assert res.status == f"failed: {out.message}"
    assert 1 <= res.times.size < 21 and res.times[-1] < 0.02
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.v))
    for _, value in res.probes.values():
        assert np.all(np.isfinite(value))
