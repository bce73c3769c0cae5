"""Evaluation budgets of the scipy-based integrators: a stiff run past the explicit stability
limit stops with a diagnosis naming the time and the count; a non-stiff run is not affected."""

from __future__ import annotations

import numpy as np
import pytest

from solver.errors import SolverError
from solver.integrators import DOP853, LSODA, RK45, AdamsVODE
from solver.integrators.scipy_ivp import MAX_EVALUATIONS
from solver.simulate import simulate
from solver.system import LinearSystem

OMEGA = 1.0e4  # rad/s, the stiff mode


def stiff_pair() -> LinearSystem:
    # Two uncoupled unit masses, ω = 1 and ω = 1e4 rad/s; the stiff one starts at 1e-9 (far below
    # atol), so accuracy allows steps of ~0.1 s but explicit stability needs h ≲ 3.3/ω
    # (Dormand–Prince on the imaginary axis): any larger step amplifies the stiff mode.
    return LinearSystem(np.eye(2), np.diag([1.0, OMEGA**2]))


@pytest.mark.parametrize("method", ["RK45", "DOP853", "adams"])
def test_explicit_run_past_the_stability_limit_stops_on_the_budget(method):
    system = stiff_pair()
    n0 = system.nfev
    res = simulate(system, (0.0, 10.0), [1.0, 1e-9], None, method=method,
                   output_times=np.linspace(0, 10, 11), rtol=1e-2, atol=1e-3,
                   max_evaluations=3000)
    assert not res.success
    assert "explicit stability limit" in res.message and "(3000 force evaluations" in res.message
    assert system.nfev - n0 == 3000  # the 3001st call is refused before the forces are evaluated
    t_fail = float(res.message.split("t = ")[1].split(":")[0])
    # stability-bound steps (≲ 3.3/ω): 3000 evaluations get well under 0.3 s of the 10 s, which
    # accuracy alone would cover in 46 evaluations (measured with the stiff mode exactly at rest)
    assert 0.0 < t_fail < 0.3


def test_the_same_run_finishes_with_a_larger_budget_or_an_implicit_method():
    # Budget large enough: RK45 reaches t = 0.05 s with the slow mode cos t to the tolerance.
    res = simulate(stiff_pair(), (0.0, 0.05), [1.0, 0.0], None, method="RK45",
                   output_times=[0.0, 0.05], rtol=1e-8, atol=1e-10, max_evaluations=20_000)
    assert res.success and res.q[-1, 0] == pytest.approx(np.cos(0.05), rel=1e-7)
    res = simulate(stiff_pair(), (0.0, 10.0), [1.0, 0.0], None, method="LSODA",
                   output_times=[0.0, 10.0], rtol=1e-8, atol=1e-10, max_evaluations=3000)
    assert res.success and res.q[-1, 0] == pytest.approx(np.cos(10.0), abs=1e-5)


def test_default_budget_and_bad_values():
    system = stiff_pair()
    integ = RK45(system, 0.0, [1.0, 0.0], None, 1.0)
    assert integ._rhs.budget == MAX_EVALUATIONS
    for cls in (RK45, DOP853, LSODA, AdamsVODE):
        for bad in (0, -5, 2.5, True):
            with pytest.raises(SolverError, match=f"{cls.__name__}: `max_evaluations`"):
                cls(system, 0.0, [1.0, 0.0], None, 1.0, max_evaluations=bad)
