"""Reference solutions the benchmark errors are measured against.

A :class:`Reference` names the probe it applies to and gives either closed-form values
(``kind="analytic"``: small-deflection cantilever, roll-up circle, the extensible elastica solved
here to 1e-11 by shooting) or nothing (``kind="finest"``), in which case
:mod:`icada.bench.runner` runs a refinement beyond the finest ladder rung and uses that run.

The elastica is solved for the constitutive law of ``cable-eb`` (thesis Eq. 4.8–4.10): Green axial
strain ``ε = (λ² − 1)/2`` and curvature per *deformed* length ``κ = θ'/λ`` (``'`` = d/dX along the
reference, ``λ = |r'|``), energy ``½∫(EA ε² + EI κ²) dX``. Its Euler–Lagrange equations with a dead
tip force ``P`` (no distributed load, so the section force is ``P`` everywhere) are

    m = EI θ'/λ²,   m' = λ (P_x sin θ − P_y cos θ),
    λ (EA (λ² − 1)/2 − m²/EI) = P · t̂,   t̂ = (cos θ, sin θ),
    θ(0) = 0, m(L) = 0,

with ``r' = λ t̂``. The inextensible limit reproduces Mattiasson's table (w/L = 0.71379 at
PL²/EI = 5); the Exudyn law (``N = EA(λ − 1)``, ``M = EI θ'``) is :func:`elastica` with
``law="exudyn"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from icada.errors import IcadaError

__all__ = ["BenchError", "Reference", "elastica", "scene_reference"]


class BenchError(IcadaError):
    """A benchmark request that cannot be run (unknown axis, no reference, bad ladder)."""


@dataclass(frozen=True)
class Reference:
    """What a scene's runs are compared with.

    Parameters
    ----------
    probe : str
        Probe of the scene whose values are compared.
    kind : str
        ``"analytic"`` (``values`` given) or ``"finest"`` (a refined run supplies them).
    values : ndarray (k, c) or None
        Reference probe values at the scene's output times (analytic static scenes: one row, the
        final load factor).
    description : str
        One line saying where the values come from.
    final_only : bool
        Compare the last output only (statics) instead of every output time.
    """

    probe: str
    kind: str
    values: np.ndarray | None = None
    description: str = ""
    final_only: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ("analytic", "finest"):
            raise BenchError(f"reference for probe {self.probe}: kind must be analytic or finest")
        if self.kind == "analytic" and self.values is None:
            raise BenchError(f"reference for probe {self.probe}: analytic reference needs values")


def _stretch(EA: float, EI: float, m: float, axial: float, law: str) -> float:
    """λ from the axial equilibrium (Newton from λ = 1; the load is far below buckling of λ)."""
    lam = 1.0
    for _ in range(50):
        if law == "exudyn":
            return 1.0 + axial / EA
        f = lam * (0.5 * EA * (lam * lam - 1.0) - m * m / EI) - axial
        df = 0.5 * EA * (3.0 * lam * lam - 1.0) - m * m / EI
        step = f / df
        lam -= step
        if abs(step) < 1e-15:
            break
    return lam


def _rhs(EA: float, EI: float, P: np.ndarray, law: str):
    def f(_s, y):
        theta, m = y[0], y[1]
        c, s = math.cos(theta), math.sin(theta)
        lam = _stretch(EA, EI, m, P[0] * c + P[1] * s, law)
        dtheta = m * lam * lam / EI if law == "cable-eb" else m / EI
        return [dtheta, lam * (P[0] * s - P[1] * c), lam * c, lam * s]

    return f


def elastica(L: float, EA: float, EI: float, P, law: str = "cable-eb") -> np.ndarray:
    """Tip displacement ``(u_x, u_y)`` (m) of a cantilever along +x clamped at X = 0 under a dead
    tip force ``P = (P_x, P_y)`` (N), extensible elastica, shooting on the root moment.

    Parameters
    ----------
    L : float
        Length (m).
    EA, EI : float
        Axial (N) and bending (N·m²) stiffness.
    P : array_like (2,)
    law : str
        ``"cable-eb"`` (Green strain, curvature per deformed length) or ``"exudyn"``
        (``N = EA(λ − 1)``, ``M = EI dθ/dX``).

    Returns
    -------
    ndarray (2,)
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    P = np.asarray(P, dtype=float)
    f = _rhs(EA, EI, P, law)

    def shoot(m0: float) -> np.ndarray:
        sol = solve_ivp(f, (0.0, L), [0.0, m0, 0.0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]

    # The root moment of the linear solution is −(P × L e_x)_z; the elastica's lies between 0 and
    # it.
    m_lin = L * P[1] - 0.0 * P[0]
    lo, hi = sorted((1e-9 * m_lin, 1.05 * m_lin))
    m0 = brentq(lambda m: shoot(m)[1], lo, hi, xtol=1e-14 * abs(m_lin), rtol=1e-14)
    y = shoot(m0)
    return np.array([y[2] - L, y[3]])


def _section(scene) -> tuple[float, float]:
    s = scene.section
    if "width" in s:
        return s["width"] * s["height"], s["width"] * s["height"] ** 3 / 12.0
    return s["A"], s["I"]


def _tip_load(scene, kind: str) -> np.ndarray:
    loads = [ld for ld in scene.loads if ld.type == kind]
    if len(loads) != 1:
        raise BenchError(f"{scene.path}: the analytic reference needs exactly one {kind} load")
    return np.asarray(loads[0].value, dtype=float)


def _cantilever_small(scene) -> Reference:
    A, I = _section(scene)
    E, L = scene.material["E"], scene.geometry.length
    # The linear Euler–Bernoulli value P L³/3EI differs from the cable's exact solution by the
    # second-order axial shortening (2e-5 of the deflection at PL²/EI = 1e-4), so the small case is
    # measured against the elastica too; PL³/3EI is its limit (checked in tests/test_bench_cli.py).
    P = _tip_load(scene, "force")
    u = elastica(L, E * A, E * I, P, law="cable-eb")
    return Reference(
        "tip",
        "analytic",
        u[None],
        "extensible elastica (cable-eb law); linear "
        f"limit PL³/3EI = {P[1] * L**3 / (3 * E * I):.6e} m",
        final_only=True,
    )


def _cantilever_elastica(scene) -> Reference:
    A, I = _section(scene)
    E, L = scene.material["E"], scene.geometry.length
    u = elastica(L, E * A, E * I, _tip_load(scene, "force"), law="cable-eb")
    return Reference(
        "tip",
        "analytic",
        u[None],
        "extensible elastica (cable-eb law), shooting to 1e-12",
        final_only=True,
    )


def _rollup(scene) -> Reference:
    A, I = _section(scene)
    E, L = scene.material["E"], scene.geometry.length
    M = float(_tip_load(scene, "moment")[0])
    a = M * L / (E * I)
    # Constant curvature M/EI, no axial force (λ = 1): tip at (L sin a / a, L (1 − cos a)/a).
    tip = L * np.array([math.sin(a) / a, (1.0 - math.cos(a)) / a])
    return Reference(
        "tip",
        "analytic",
        tip[None],
        f"exact circle of curvature M/EI (a = {a:.6g})",
        final_only=True,
    )


#: Scene name -> builder of its analytic reference.
ANALYTIC = {
    "cantilever_small": _cantilever_small,
    "cantilever_elastica": _cantilever_elastica,
    "rollup": _rollup,
}


def scene_reference(scene, probe: str | None = None) -> Reference:
    """The reference of ``scene``: analytic where one is registered for its name, else the finest
    run of the scene's first position/displacement probe (or ``probe``)."""
    if scene.name in ANALYTIC and probe is None:
        return ANALYTIC[scene.name](scene)
    names = [p.name for p in scene.probes if p.quantity in ("position", "displacement")]
    if probe is None:
        if not names:
            raise BenchError(
                f"{scene.path}: no position or displacement probe to measure errors on"
            )
        probe = names[0]
    elif probe not in {p.name for p in scene.probes}:
        every = ", ".join(p.name for p in scene.probes)
        raise BenchError(f"{scene.path}: no probe named {probe!r} (probes: {every})")
    return Reference(probe, "finest", None, "finest run beyond the ladder", final_only=scene.static)
