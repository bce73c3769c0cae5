"""The explicit Adams–Bashforth–Moulton PECE (solver/integrators/explicit.py) on unconstrained
systems: its weights against the textbook Adams coefficients, its order on a harmonic
oscillator (error ratio on halving a fixed step), the adaptive error against the analytic
solution as the tolerance falls, and the input errors and the evaluation budget."""

from __future__ import annotations

import numpy as np
import pytest

from solver.errors import DivergenceError, SolverError
from solver.integrators import AdamsBashforthMoulton, AdamsVODE
from solver.integrators.explicit import adams_weights
from solver.simulate import METHODS, simulate
from solver.system import LinearSystem

OMEGA = 2.0 * np.pi  # 1 Hz


def _oscillator(zeta: float = 0.0) -> LinearSystem:
    return LinearSystem(np.eye(1), [[OMEGA**2]], [[2.0 * zeta * OMEGA]])


def _error(q: np.ndarray, v: np.ndarray, t: float) -> float:
    """Distance from ``(cos ωt, −ω sin ωt)`` in the energy norm (velocity over ω)."""
    return abs(q[0] - np.cos(OMEGA * t)) + abs(v[0] + OMEGA * np.sin(OMEGA * t)) / OMEGA


def test_weights_are_the_adams_bashforth_and_moulton_coefficients():
    # AB4 and AM4 (3-step) of the textbooks (Hairer, Nørsett & Wanner I, III.1)
    ab = adams_weights(np.array([0.0, -1.0, -2.0, -3.0]))
    am = adams_weights(np.array([1.0, 0.0, -1.0, -2.0]))
    np.testing.assert_allclose(ab, np.array([55.0, -59.0, 37.0, -9.0]) / 24.0, rtol=1e-13)
    np.testing.assert_allclose(am, np.array([9.0, 19.0, -5.0, 1.0]) / 24.0, rtol=1e-13)
    # variable step: the AB2 weights for a previous step half as long, from the Lagrange
    # polynomial through 0 and −1/2 integrated over [0, 1]: 1 + 1/(2·½) = 2 and −1/(2·½) = −1
    np.testing.assert_allclose(adams_weights(np.array([0.0, -0.5])), [2.0, -1.0], rtol=1e-14)


@pytest.mark.parametrize("order", [2, 3, 4, 5, 6])
def test_fixed_step_order_on_an_oscillator(order):
    errors = []
    for n in (40, 80, 160):  # steps per period
        integ = AdamsBashforthMoulton(_oscillator(), 0.0, [1.0], [0.0], 1.0, h=1.0 / n,
                                      order=order)
        q, v = integ.advance_to(1.0)
        errors.append(_error(q, v, 1.0))
        assert integ.steps == n  # the start's adaptive run is one grid step each
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(rates, order, atol=0.15)


def test_adaptive_error_and_work_follow_the_tolerance():
    tols = np.array([1e-5, 1e-6, 1e-7, 1e-8])
    errors, evaluations = [], []
    for tol in tols:
        res = simulate(_oscillator(), (0.0, 3.0), [1.0], [0.0], method="abm", rtol=tol,
                       atol=tol, output_times=[1.0, 2.0, 3.0], order=5)
        assert res.success
        errors.append(max(_error(q, v, t) for t, q, v in zip(res.t, res.q, res.v, strict=True)))
        evaluations.append(res.counters["nfev"])
    errors = np.array(errors)
    assert np.all(errors < 20.0 * tols)  # measured 4.5–5.5 × tol over three periods
    slope = np.polyfit(np.log10(tols), np.log10(errors), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.1)  # the global error is proportional to tol
    # the steps of an order-p method grow as tol^(−1/p): ×10^(1/5) = 1.58 per decade
    work = np.polyfit(np.log10(tols), np.log10(evaluations), 1)[0]
    assert -work == pytest.approx(1.0 / 5.0, abs=0.04)


def test_damped_oscillator_and_output_landing():
    zeta = 0.05
    ts = np.linspace(0.0, 2.0, 9)
    res = simulate(_oscillator(zeta), (0.0, 2.0), [1.0], [0.0], method="abm", rtol=1e-9,
                   atol=1e-12, output_times=ts, order=6)
    wd = OMEGA * np.sqrt(1 - zeta**2)
    exact = np.exp(-zeta * OMEGA * ts) * (np.cos(wd * ts) + zeta / np.sqrt(1 - zeta**2)
                                           * np.sin(wd * ts))
    np.testing.assert_allclose(res.q[:, 0], exact, atol=1e-7)


def test_input_errors_and_budget():
    system = _oscillator()
    with pytest.raises(SolverError, match="`order` must be an integer in 2..8"):
        AdamsBashforthMoulton(system, 0.0, [1.0], [0.0], 1.0, order=9)
    with pytest.raises(SolverError, match="`rtol` must be positive"):
        AdamsBashforthMoulton(system, 0.0, [1.0], [0.0], 1.0, rtol=-1.0)
    with pytest.raises(SolverError, match="`max_evaluations` must be a positive integer"):
        AdamsBashforthMoulton(system, 0.0, [1.0], [0.0], 1.0, max_evaluations=0)
    with pytest.warns(UserWarning, match="ignoring unknown options: `alpha`"):
        AdamsBashforthMoulton(system, 0.0, [1.0], [0.0], 1.0, alpha=0.1)
    integ = AdamsBashforthMoulton(system, 0.0, [1.0], [0.0], 100.0, rtol=1e-10, atol=1e-10,
                                  max_evaluations=200)
    with pytest.raises(DivergenceError, match="200 force evaluations"):
        integ.advance_to(100.0)
    assert METHODS["abm"] is AdamsBashforthMoulton and not AdamsVODE.supports_constraints
