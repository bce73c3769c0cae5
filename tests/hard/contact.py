"""Stiff-contact / high-friction rig (issue 7): a short planar cable lying on top of a large
pulley that turns under it, pressed on by gravity.

With the pulley radius ``R`` large against the cable length, the contact patch at the top is flat
to ``L/R``; the cable slides on the pulley surface (speed ``U = |ω| R``) and Coulomb friction
accelerates it horizontally at ``μ g`` until it reaches ``U``, then it sticks:
``v(t) = min(μ g t, U)``. The regularised law (slope ``c_t``) replaces the stick by a creep of
order ``μ p / c_t`` (p the gravity pressure), far below the tolerances used here. The cable starts
at rest on its static penetration ``δ₀ = ρ A g / (k w)`` so the stiff normal spring is not set
ringing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from tests.hard.cases import CAUSES, Outcome

G = 9.81


@dataclass(frozen=True)
class ContactRig:
    """Parameters of the rig (SI units)."""

    stiffness: float = 1.0e9  # k [N/m³]
    damping: float = 2.0e3  # c_d [N·s/m³]
    mu: float = 1.2
    slope: float = 1.0e6  # c_t [N·s/m³]
    speed: float = 1.0  # pulley surface speed U [m/s] (cable driven toward +x)
    radius: float = 10.0  # pulley R [m]
    length: float = 0.1  # cable L [m]
    n_elements: int = 2
    section: float = 0.01  # square section side (width = height) [m]
    E: float = 1.0e9
    rho: float = 1000.0

    def __post_init__(self) -> None:
        for key in ("stiffness", "mu", "slope", "speed", "radius", "length", "section", "E"):
            if not float(getattr(self, key)) > 0:
                raise ValueError(f"ContactRig: {key} must be > 0")

    @property
    def delta0(self) -> float:
        """Static penetration under the cable's weight [m]."""
        return self.rho * self.section**2 * G / (self.stiffness * self.section)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        """Reference horizontal velocity of the cable [m/s]."""
        return np.minimum(self.mu * G * np.asarray(t, dtype=float), self.speed)


def build(rig: ContactRig):
    """``(system, q0, v0, probes)``: probes ``vx`` (mean horizontal velocity, m/s), ``gap``
    (largest penetration / δ₀) and ``energy`` (kinetic, J)."""
    from solver.contact import BeltContact, ContactLaw
    from solver.elements import Cable2D, Section
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel
    from solver.multibody import MultibodySystem
    from solver.presets import pulley

    a = rig.section
    el = Cable2D(Section.rectangle(a, a))
    # centre line on the arc of radius R − δ₀ about the pulley centre (0, −R), centred on the top:
    # a straight cable would stand off by the sagitta L²/8R ≫ δ₀ and start out of contact
    rc = rig.radius - rig.delta0
    th = np.linspace(-0.5, 0.5, rig.n_elements + 1) * rig.length / rc
    nodes = np.stack(
        [
            np.stack([rc * np.sin(th), rc * np.cos(th) - rig.radius], 1),
            np.stack([np.cos(th), -np.sin(th)], 1),
        ],
        1,
    )
    conn = np.stack([np.arange(rig.n_elements), np.arange(1, rig.n_elements + 1)], 1)
    mesh = Mesh(el, nodes, conn, np.full(rig.n_elements, rig.length / rig.n_elements))
    model = AncfModel(mesh, "cable-eb", Material(E=rig.E, nu=0.0, rho=rig.rho), gravity=[0.0, -G])
    # ω about +z: the top surface moves at ω a × d = −ω R x̂, so ω = −U/R drives toward +x
    parts = pulley(
        "pulley", 1.0, rig.radius, (0.0, -rig.radius, 0.0), width=a, omega=-rig.speed / rig.radius
    )
    law = ContactLaw(rig.stiffness, rig.damping, rig.mu, rig.slope)
    contact = BeltContact(mesh, parts.wheels, law, surface=0.0, n_points=4)
    system = MultibodySystem(model, parts.bodies, contacts=[contact], drivers=parts.drivers)
    q0, v0 = system.initial_state()
    M = model.M_full
    # r-translation vector: unit x on position coordinates only (gradients unchanged)
    kinds = mesh.element.node_kinds
    per_node = np.concatenate([[1.0, 0.0] if k == "r" else [0.0, 0.0] for k in kinds])
    tx = np.tile(per_node, mesh.n_nodes)
    mom = M @ tx  # v_x mean = tx·M·v / (tx·M·tx)
    mtt = float(tx @ mom)

    def vx(t, q, v):
        _, ed = model.coordinates(t, q[system.mesh_slice], v[system.mesh_slice])
        return np.array([mom @ ed / mtt])

    def gap(t, q, v):
        r = system.contact_state(t, q, v)
        return np.array([r.pressure.max() / (rig.stiffness * rig.delta0)])

    def energy(t, q, v):
        return np.array([0.5 * v @ (system.M @ v)])

    return system, q0, v0, {"vx": vx, "gap": gap, "energy": energy}


class BudgetExceeded(Exception):
    """Raised by the evaluation budget of :func:`run_rig` (converted to a DivergenceError)."""


def run_rig(
    rig: ContactRig,
    method: str,
    t_end: float,
    n_outputs: int = 5,
    budget: int = 20_000,
    tol: float = 0.02,
    results=None,
    **options,
) -> Outcome:
    """Run the rig and classify it against ``v(t)`` (error relative to ``U``).

    ``budget`` bounds the number of force evaluations: the adaptive explicit methods have no
    step limit of their own, and on the stiff friction law (stick rate ``c_t w/(ρ A)``) they would
    otherwise creep along at the explicit stability limit for hours. Exceeding it stops the run
    with a message naming the time and the step count, which counts as a diagnosis.
    ``results``: optional HDF5 path the run streams its outputs to (solver.results).
    """
    from solver.errors import DivergenceError, SolverError
    from solver.results import ResultWriter
    from solver.simulate import simulate

    system, q0, v0, probes = build(rig)
    count = [0]
    forces = system._forces

    def limited(t, q, v):
        count[0] += 1
        if count[0] > budget:
            raise DivergenceError(
                f"divergence at t = {t:.9g}: step budget of {budget} force evaluations exhausted "
                "(explicit stability limit of the stiff contact)"
            )
        return forces(t, q, v)

    system._forces = limited  # instance attribute: the harness's budget, not a solver feature
    ts = np.linspace(0.0, t_end, n_outputs)
    t0 = time.perf_counter()
    try:
        res = simulate(
            system,
            (0.0, t_end),
            q0,
            v0,
            method=method,
            output_times=ts,
            probes=probes,
            writer=None if results is None else ResultWriter(results),
            **options,
        )
    except SolverError as exc:
        return Outcome("diagnosed", np.nan, time.perf_counter() - t0, str(exc))
    dt = time.perf_counter() - t0
    if not (
        np.all(np.isfinite(res.q)) and all(np.all(np.isfinite(p)) for p in res.probes.values())
    ):
        return Outcome("nan", np.nan, dt, res.message)
    if not res.success:
        named = any(c in res.message for c in CAUSES) and "t = " in res.message
        return Outcome("diagnosed" if named else "wrong", np.nan, dt, res.message)
    err = float(np.max(np.abs(res.probes["vx"][:, 0] - rig.velocity(res.t))) / rig.speed)
    return Outcome("correct" if err <= tol else "wrong", err, dt, f"{count[0]} force evaluations")
