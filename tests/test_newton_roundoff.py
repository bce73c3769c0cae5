"""HHT's Newton on long chains: the assembled elastic forces cancel terms of size E·A·|r|/l down
to the gravity load, so the residual has a round-off floor that grows like n² with the number of
links and passes the default newton_tol = 1e-8 at about 64 links. Newton then stalls at the floor
until its iteration limit and the step is halved for nothing; on 128 links the step size collapsed
(2104 rejected attempts, 199 s) before the round-off acceptance (``roundoff_tol``)."""

from __future__ import annotations

import numpy as np
import pytest

from icada.scenes import parse_scene
from icada.scenes.builder import build
from solver.simulate import simulate


def _chain(n: int, connection: str):
    doc = {
        "scene": {"name": "long_chain"},
        "geometry": {"type": "straight", "length": 1.0, "n_elements": n, "connection": connection},
        "element": {"type": "cable2d"},
        "material": {"E": 2e9, "rho": 7850.0},
        "section": {"width": 0.02, "height": 0.02},
        "force": {"model": "simplified-eb"},
        "gravity": {"g": [0.0, -9.81]},
        "joints": {"pin": {"type": "pin", "at": "start"}},
        "integrator": {"method": "hht", "step": 1e-3, "alpha": -0.05},
        "output": {"t_end": 0.01, "n_outputs": 3},
    }
    return build(parse_scene(doc, "long_chain.toml"))


def _run(b, t_end: float, **options):
    return simulate(b.model, (0.0, t_end), b.q0, np.zeros_like(b.q0), method="hht", h=1e-3,
                    alpha=-0.05, output_times=np.array([0.0, t_end]), **options)


@pytest.mark.parametrize("connection", ["c1", "pin"])
def test_long_chain_steps_without_halving_and_agrees_with_a_looser_tolerance(connection):
    b = _chain(128, connection)
    res = _run(b, 0.01)
    c = res.counters
    assert res.success and c["n_rejected"] == 0 and c["steps"] == 10, c
    assert c["n_newton"] <= 4 * c["steps"] and c["n_floor"] > 0, c
    # the floor-accepted states are the converged ones: a run that converges at 1e-6 (above the
    # floor, no acceptance needed) agrees to 1e-7 of the motion (measured 1e-8: its own tolerance)
    loose = _run(b, 0.01, newton_tol=1e-6, roundoff_tol=0.0)
    assert loose.success and loose.counters["n_floor"] == 0
    motion = np.abs(res.q[-1] - b.q0).max()
    assert motion > 1e-4  # it did move (the free end swings down)
    assert np.abs(res.q[-1] - loose.q[-1]).max() < 1e-7 * motion


def test_without_the_acceptance_newton_stalls_at_the_floor():
    # the same first step without it: Newton cannot meet newton_tol = 1e-8 (no halving allowed,
    # min_step = h, so the run stops at the first failure instead of halving for nothing)
    b = _chain(128, "c1")
    res = _run(b, 0.001, roundoff_tol=0.0, min_step=1e-3)
    assert not res.success and "Newton did not converge" in res.message, res.message
    assert res.counters["n_floor"] == 0


def test_roundoff_tol_is_validated():
    from solver.errors import SolverError

    b = _chain(4, "c1")
    with pytest.raises(SolverError, match="roundoff_tol"):
        _run(b, 0.002, roundoff_tol=1.5)
