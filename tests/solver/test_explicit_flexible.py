"""The explicit Adams PECE on a conservative flexible ANCF pendulum: a soft two-element cable
pinned to the ground by a nonlinear pin (a multiplier, projected), released horizontal. Its
energy (kinetic + strain + gravity) is conserved to a bound proportional to the tolerance, and
the error against an independent reference run (scipy's DOP853 at rtol 1e-10, also projected)
falls in proportion to the tolerance."""

from __future__ import annotations

import numpy as np
import pytest

from solver.elements import Cable2D, Section
from solver.forces import Material
from solver.joints import PinJoint
from solver.markers import GroundPoint, MeshPoint
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.multibody import MultibodySystem
from solver.simulate import simulate

T_END = 0.15
TOLS = np.array([1e-5, 1e-6, 1e-7])


@pytest.fixture(scope="module")
def runs():
    # E = 0.1 MPa: the axial modes of the 0.25 m elements stay within a few hundred explicit
    # steps (a steel cable would need µs steps); the cable stretches ~5 % under its swing
    el = Cable2D(section=Section.rectangle(0.02, 0.02))
    model = AncfModel(Mesh.straight(el, 0.5, 2), "cable-eb", Material(E=1e5, rho=1000.0),
                      gravity=(0.0, -9.81))
    system = MultibodySystem(model, joints=[PinJoint(MeshPoint(0, (0.0, 0.0)),
                                                     GroundPoint((0.0, 0.0)))])
    assert system.n_constraints == 2
    q0, v0 = system.initial_state()
    ts = np.linspace(0.0, T_END, 6)
    ref = simulate(system, (0.0, T_END), q0, v0, method="DOP853", rtol=1e-10, atol=1e-12,
                   output_times=ts)
    out = [simulate(system, (0.0, T_END), q0, v0, method="abm", rtol=tol, atol=1e-2 * tol,
                    output_times=ts, order=5) for tol in TOLS]
    assert ref.success and all(r.success for r in out)
    return system, ref, out


def _energy(system, res) -> np.ndarray:
    return np.array([sum(system.energies(t, q, v))
                     for t, q, v in zip(res.t, res.q, res.v, strict=True)])


def test_energy_is_conserved_to_a_bound_proportional_to_the_tolerance(runs):
    system, ref, out = runs
    scale = max(system.energies(t, q, v)[0]
                for t, q, v in zip(ref.t, ref.q, ref.v, strict=True))  # peak kinetic [J]
    assert scale > 0.1  # it swings (0.17 J at 0.15 s)
    drift = np.array([np.abs(e - e[0]).max() for e in (_energy(system, r) for r in out)])
    assert np.all(drift <= 0.02 * TOLS * scale)  # measured 0.0025 tol × peak kinetic
    slope = np.polyfit(np.log10(TOLS), np.log10(drift), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.15)
    e_ref = _energy(system, ref)
    assert np.abs(e_ref - e_ref[0]).max() < 1e-9 * scale


def test_error_against_the_reference_falls_with_the_tolerance(runs):
    system, ref, out = runs
    errors = np.array([np.abs(r.q - ref.q).max() for r in out])
    assert np.all(errors < 0.3 * TOLS)  # measured 0.042 tol (m)
    slope = np.polyfit(np.log10(TOLS), np.log10(errors), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.15)
    for r in out:
        phi = max(np.abs(system.constraints(t, q)).max() for t, q in zip(r.t, r.q, strict=True))
        assert phi < 1e-12
