"""The fourth peer problem: a two-pulley planar belt drive with friction contact (issue 7).

One set of physical parameters (:data:`BELT`) and one belt geometry (:func:`belt_geometry`) for
both codes; :func:`icada_belt` runs it in icada (solver API: ``cable2d`` elements with the
``cable-eb`` law, :class:`solver.contact.BeltContact`, two :func:`solver.presets.pulley`) and
``exudyn_cases.belt_drive`` in Exudyn (``ANCFCable2D`` + ``ObjectContactFrictionCircleCable2D``).
Exudyn's contact object needs ANCF cables, so the like-for-like model is a cable with the same
EA, EI and ρA in both codes; ``samples/drives/belt_drive_cable.toml`` is the same problem as a
scene (on the CAD loop scaled by the prestretch, see docs/drives.md).

Problem (SI units). Two pulleys of equal radius, centres ``(0, 0)`` and ``(d, 0)``, the belt's
centre line runs on circles of radius ``R`` (pulley radius plus half the belt thickness; the
cables carry no thickness, so contact acts on the centre line in both codes). The belt is a
closed loop, stress-free on the stadium of span ``d0 < d`` (length ``L0``), started on the
stadium of span ``d`` (length ``L``) with the uniform stretch ``L/L0`` (the pretension
``T0 ≈ EA (L/L0 − 1)``): a short steady phase settles the contact. Then the driving pulley's
angular velocity ramps ``0 → ω1`` (prescribed) and the driven pulley (inertia ``J``) carries a
resisting torque ramp ``0 → −M``; both ramps are linear on ``[t0, t1]``, then held. Gravity off.

Contact law, per unit belt length and width ``w`` (icada's pressure law, mapped onto Exudyn's
per-segment constants by ``k_segment = k w L_segment``): normal pressure ``k δ + c_d δ̇``,
friction with the viscous slope ``c_t`` up to the Coulomb limit ``μ p`` (icada: ``tanh``
transition; Exudyn: linear up to the limit with a stick/slip switch) — the two regularisations
agree for slip speeds far from ``μ p / c_t`` and differ by up to 24 % of the friction force at it.

Physics checks (steady transmission, t ≥ ``T_STEADY``): the speed ratio ``ω2/ω1`` equals the
elastic creep ratio ``(1 + ε_slack)/(1 + ε_tight)`` (belt stretch slack/tight, ``ε = T/EA``)
and ``T_tight/T_slack ≤ e^{μπ}`` (capstan limit, wrap angle π), with ``(T_tight − T_slack) R``
the transmitted torque ``M``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import solve_seconds, timed  # noqa: E402

#: Physical parameters shared by both codes.
BELT = dict(
    R=0.05,  # m, radius of the belt centre line on both pulleys
    d=0.2,  # m, centre distance
    prestretch=0.02,  # L/L0 − 1: pretension T0 ≈ EA · 0.02 = 40 N
    EA=2.0e3,  # N
    rhoA=0.048,  # kg/m (1200 kg/m³ on 10 × 4 mm)
    width=0.01,  # m, contact width w
    thickness=0.004,  # m (sets EI/EA, I/A of icada's section)
    axial_damping=2.0,  # N·s: axial force N_d = d_A ε̇ (icada: ν1 = d_A / A)
    J_driving=1.0e-3,  # kg·m² (not used: ω prescribed)
    J_driven=5.0e-4,  # kg·m²
    omega=50.0,  # rad/s, driving pulley after the ramp
    torque=0.5,  # N·m, resisting torque on the driven pulley after the ramp
    t0=0.05,  # s, start of both ramps (steady pretension phase before)
    t1=0.2,  # s, end of both ramps
    t_end=0.4,  # s
    # contact law of thesis §3.4 (icada's ContactLaw defaults) except μ: 0.3, not 1.2, so that
    # the capstan limit e^{μπ} = 2.57 is a check that can fail
    k=9.0e7,  # N/m³, contact pressure per penetration
    c_d=2.0e3,  # N·s/m³, contact pressure per penetration rate
    mu=0.3,  # dry friction coefficient
    c_t=1.0e6,  # N·s/m³, friction traction per slip speed (regularisation)
    rho_inf=0.8,  # generalized-α spectral radius (both codes)
)
#: EI = E I of the 10 × 4 mm section with E = EA/A: EA h²/12 = 2.67e-3 N·m².
BELT["EI"] = BELT["EA"] * BELT["thickness"] ** 2 / 12

#: Sample times of the driven pulley's angular velocity [s] and start of the steady window.
SAMPLE_T = np.array([0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4])
T_STEADY = 0.3


def _stadium(rc: float, span: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and unit tangents ``(k, 2)`` at arc lengths ``s`` on the counter-clockwise stadium
    around circles of radius ``rc`` at ``(0, 0)`` and ``(span, 0)``; ``s = 0`` at ``(0, −rc)``."""
    arc = math.pi * rc
    s = np.mod(s, 2 * span + 2 * arc)
    p, t = np.zeros((s.size, 2)), np.zeros((s.size, 2))
    bounds = np.array([span, span + arc, 2 * span + arc])
    seg = np.searchsorted(bounds, s, side="right")  # 0 lower span, 1 right arc, 2 upper, 3 left
    u = s - np.r_[0.0, bounds][seg]
    lo, up = seg == 0, seg == 2
    p[lo] = np.c_[u[lo], np.full(lo.sum(), -rc)]
    t[lo] = [1.0, 0.0]
    p[up] = np.c_[span - u[up], np.full(up.sum(), rc)]
    t[up] = [-1.0, 0.0]
    for k, cx, phase in ((1, span, 0.0), (3, 0.0, math.pi)):
        m = seg == k
        phi = -0.5 * math.pi + u[m] / rc + phase
        p[m] = np.c_[cx + rc * np.cos(phi), rc * np.sin(phi)]
        t[m] = np.c_[-np.sin(phi), np.cos(phi)]
    return p, t


def belt_geometry(n: int, par: dict = BELT) -> dict:
    """Reference (stress-free) and initial nodal vectors of the closed ``n``-element belt.

    Returns
    -------
    dict with
        ``ref`` (n, 2, 2): nodes ``[r, r_x]`` on the stadium of span ``d0`` at arc lengths
        ``(k + ½) L0/n`` (unit tangents); ``init`` (n, 2, 2): the same material points on the
        stadium of span ``d`` at ``(k + ½) L/n`` with slopes ``(L/L0)·t`` (uniform stretch);
        ``length`` (n,): reference element lengths ``L0/n`` [m]; ``L0``, ``L``, ``d0`` [m].
    """
    R, d = par["R"], par["d"]
    L = 2 * d + 2 * math.pi * R
    L0 = L / (1.0 + par["prestretch"])
    d0 = 0.5 * (L0 - 2 * math.pi * R)
    s = np.arange(n) + 0.5
    p0, t0 = _stadium(R, d0, s * L0 / n)
    p1, t1 = _stadium(R, d, s * L / n)
    return {
        "ref": np.stack([p0, t0], axis=1),
        "init": np.stack([p1, (L / L0) * t1], axis=1),
        "length": np.full(n, L0 / n),
        "L0": L0,
        "L": L,
        "d0": d0,
    }


def span_tensions(nodes: np.ndarray, par: dict = BELT, law: str = "green") -> tuple[float, float]:
    """Mean axial force [N] of the upper and lower spans from the nodal slopes ``(n, 2, 2)``.

    Nodes with ``d/4 < x < 3d/4`` on each span (away from the wraps, where bending and contact
    shift the slope); ``law`` ``"green"`` ``N = EA (|r_x|² − 1)/2`` (icada cable-eb, reference
    slopes of length 1) or ``"stretch"`` ``N = EA (|r_x| − 1)`` (Exudyn ANCFCable2D).
    """
    r, rx = nodes[:, 0], nodes[:, 1]
    m = np.linalg.norm(rx, axis=1)
    eps = 0.5 * (m**2 - 1.0) if law == "green" else m - 1.0
    mid = (r[:, 0] > 0.25 * par["d"]) & (r[:, 0] < 0.75 * par["d"])
    up, lo = mid & (r[:, 1] > 0), mid & (r[:, 1] < 0)
    return float(par["EA"] * eps[up].mean()), float(par["EA"] * eps[lo].mean())


def physics_check(
    t: np.ndarray, omega2: np.ndarray, tensions: np.ndarray, par: dict = BELT, law: str = "green"
) -> dict:
    """Steady-window means and the two checks.

    Parameters
    ----------
    t : ndarray (k,)
        Sample times [s].
    omega2 : ndarray (k,)
        Driven pulley angular velocity [rad/s].
    tensions : ndarray (k, 2)
        Upper and lower span forces [N].

    Returns
    -------
    dict: ``ratio`` ω2/ω1, ``creep`` (1 + ε_slack)/(1 + ε_tight) with ε the belt strain of the
    code's law, ``tight``, ``slack`` [N], ``capstan`` T_tight/T_slack, ``capstan_limit`` e^{μπ},
    ``torque`` (T_tight − T_slack)·R [N·m].
    """
    w = t >= T_STEADY - 1e-9
    up, lo = tensions[w].mean(axis=0)
    tight, slack = max(up, lo), min(up, lo)
    if law == "green":
        strain = lambda T: math.sqrt(1.0 + 2.0 * T / par["EA"]) - 1.0  # noqa: E731 stretch − 1
    else:
        strain = lambda T: T / par["EA"]  # noqa: E731
    return {
        "ratio": float(omega2[w].mean() / par["omega"]),
        "creep": (1.0 + strain(slack)) / (1.0 + strain(tight)),
        "tight": tight,
        "slack": slack,
        "capstan": tight / slack,
        "capstan_limit": math.exp(par["mu"] * math.pi),
        "torque": (tight - slack) * par["R"],
    }


def icada_belt(n: int, step: float, n_points: int = 4, par: dict = BELT, newton: str = "full"):
    """The belt drive in icada (solver API), generalized-α with ``par["rho_inf"]``.

    Parameters
    ----------
    n : int
        Belt elements (``cable2d``, cable-eb law, Kelvin–Voigt axial damping).
    step : float
        Time step [s].
    n_points : int
        Contact Gauss points per element.

    Returns
    -------
    (dict, float)
        ``t`` (k,) = :data:`SAMPLE_T` up to ``t_end``, ``omega2`` (k,) [rad/s], ``tensions``
        (k, 2) [N] upper and lower span (:func:`span_tensions`, Green law), ``success``; and
        the wall time of ``simulate`` [s] (assembly excluded).
    """
    from solver.bodies import Ramp
    from solver.contact import BeltContact, ContactLaw
    from solver.elements import Cable2D, Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel
    from solver.multibody import MultibodySystem
    from solver.presets import pulley
    from solver.simulate import simulate

    g = belt_geometry(n, par)
    sec = Section.rectangle(par["width"], par["thickness"])
    E = par["EA"] / sec.area
    # EI = E·iz of the section; the thickness is chosen so that this equals par["EI"]
    mat = Material(E=E, rho=par["rhoA"] / sec.area)
    conn = np.c_[np.arange(n), (np.arange(n) + 1) % n]
    mesh = Mesh(Cable2D(section=sec), g["ref"], conn, g["length"])
    model = AncfModel(mesh, "cable-eb", mat, damping=(par["axial_damping"] / sec.area, 0.0))
    t0, t1 = par["t0"], par["t1"]
    parts = pulley(
        "driving", par["J_driving"], par["R"], (0.0, 0.0, 0.0), width=par["width"],
        omega=Ramp(t0, t1, par["omega"]),
    ) + pulley(
        "driven", par["J_driven"], par["R"], (par["d"], 0.0, 0.0), width=par["width"],
        torque=Ramp(t0, t1, -par["torque"]),
    )
    law = ContactLaw(par["k"], par["c_d"], par["mu"], par["c_t"])
    contact = BeltContact(mesh, parts.wheels, law, surface=0.0, n_points=n_points)
    system = MultibodySystem(model, parts.bodies, contacts=[contact], forces=parts.forces,
                             drivers=parts.drivers)
    # no linear joints: the reduced coordinates are the nodal vectors themselves
    q0, v0 = system.initial_state(q_mesh=g["init"].reshape(-1))
    sl = system.mesh_slice

    def omega2(t, q, v):
        return np.array([system.rotor_state("driven", t, q, v)[1]])

    def tensions(t, q, v):
        return np.array(span_tensions(q[sl].reshape(n, 2, 2), par, "green"))

    ts = SAMPLE_T[SAMPLE_T <= par["t_end"] + 1e-12]
    run = timed(
        lambda: simulate(
            system,
            (0.0, par["t_end"]),
            q0,
            v0,
            method="genalpha",
            output_times=np.r_[0.0, ts],
            probes={"omega2": omega2, "T": tensions},
            h=step,
            rho_inf=par["rho_inf"],
            newton=newton,
        )
    )
    res, wall = run.value, solve_seconds(run)
    k = len(ts)
    out = {
        "t": ts,
        "omega2": np.full(k, np.nan),
        "tensions": np.full((k, 2), np.nan),
        "success": bool(res.success),
        "counters": dict(res.counters),
    }
    if res.success:
        out["omega2"] = np.asarray(res.probes["omega2"])[1:, 0]
        out["tensions"] = np.asarray(res.probes["T"])[1:]
    return out, wall


if __name__ == "__main__":  # smoke run: python benchmarks/peers/belt_drive.py [n] [h]
    import sys

    n_, h_ = (int(sys.argv[1]), float(sys.argv[2])) if len(sys.argv) > 2 else (16, 2e-3)
    r, w = icada_belt(n_, h_)
    print(f"icada n={n_} h={h_:g}: {w:.2f} s, {r['counters']}")
    print("omega2", np.round(r["omega2"], 4))
    print("tensions", np.round(r["tensions"], 3))
    if r["success"]:
        print(physics_check(r["t"], r["omega2"], r["tensions"]))
