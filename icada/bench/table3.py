"""Thesis Table III per simulated second: the same pendulum chain of straight links run with each
force model (simplified EB on cables; elastic line and the three continuum rules on fully
parameterised beams), HHT with a fixed step, wall time per simulated second.

The per-evaluation ratios come from ``benchmarks/bench_forces.py``; ``benchmarks/run_all.py``
prints both next to the thesis's 1 : 37 : 128 : 57 : 47.
"""

from __future__ import annotations

import time

import numpy as np

__all__ = ["MODELS", "THESIS", "per_simulated_second"]

THESIS = {"simplified EB": 1, "elastic line": 37, "CM full": 128, "CM 522": 57, "CM 422": 47}
#: Table III row -> (scene force model, element type).
MODELS = {
    "simplified EB": ("simplified_eb", "cable2d"),
    "elastic line": ("elastic_line", "beam2d"),
    "CM full": ("continuum_full", "beam2d"),
    "CM 522": ("continuum_522", "beam2d"),
    "CM 422": ("continuum_422", "beam2d"),
}


def _doc(n_elements: int, t_end: float, step: float, model: str, element: str) -> dict:
    return {
        "scene": {"name": "table3_chain"},
        "geometry": {"type": "straight", "length": 1.0, "n_elements": n_elements},
        "element": {"type": element},
        "material": {"E": 2e9, "rho": 7850.0},
        "section": {"width": 0.02, "height": 0.02},
        "force": {"model": model},
        "gravity": {"g": [0.0, -9.81]},
        "joints": {"pin": {"type": "pin", "at": "start"}},
        "integrator": {"method": "hht", "step": step, "alpha": -0.05},
        "output": {"t_end": t_end, "n_outputs": 3},
    }


def per_simulated_second(
    n_elements: int = 32, t_end: float = 0.02, step: float = 1e-3, repeats: int = 3
) -> list[dict]:
    """Wall seconds per simulated second for each Table III model (median of ``repeats``).

    Returns
    -------
    list of dict
        ``model, n_dof, wall_per_sim_s, newton, nfev, relative`` (relative to simplified EB).
    """
    from icada.scenes import parse_scene
    from icada.scenes.builder import build, run

    rows = []
    for name, (model, element) in MODELS.items():
        b = build(parse_scene(_doc(n_elements, t_end, step, model, element), "table3.toml"))
        res, walls = run(b), []  # untimed warm-up: first calls pay imports and einsum planning
        for _ in range(repeats):
            t0 = time.perf_counter()
            res = run(b)
            walls.append(time.perf_counter() - t0)
        rows.append(
            {
                "model": name,
                "n_dof": int(b.mesh.n_dof),
                "success": bool(res.success),
                "wall_per_sim_s": float(np.median(walls)) / t_end,
                "newton": int(res.counters["n_newton"]),
                "nfev": int(res.counters["nfev"]),
            }
        )
    base = rows[0]["wall_per_sim_s"]
    for r in rows:
        r["relative"] = r["wall_per_sim_s"] / base
        r["thesis"] = THESIS[r["model"]]
    return rows
