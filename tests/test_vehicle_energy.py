"""Energy of the planar half vehicle (samples/vehicle/half_vehicle.toml), docs/vehicle.md §6.

Bookkeeping: over a short run in which the vehicle settles and the sprocket starts at once, with
the spring and contact dampers off and the trapezoidal rule (HHT α = 0: no numerical
dissipation), the system energy without the contacts' penalty potentials (the ``energy`` probe:
kinetic, mesh strain, springs, contact potentials, gravity; minus the contacts' ``energy``)
changes by the work of the sprocket driver plus the work of the contacts (their penalty springs
and the friction). Both works are integrated here from the forces and velocities at every step
(the driver's torque × the sprocket's speed relative to the chassis; each contact's generalized
force · the velocities), independently of the integrator. About 7 s at load 1.

Conservation (§6.1): friction, dampers and the drive off (the sprocket locked to the chassis),
the vehicle falls onto its springs and the whole ``energy`` probe stays constant. About 10 s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from benchmarks.scenes.bench_vehicle_energy import conservative, undamped
from icada.scenes import load_scene
from icada.scenes.builder import build, run

SCENE = Path(__file__).resolve().parents[1] / "samples" / "vehicle" / "half_vehicle.toml"
T_END, STEP = 0.05, 2e-3  # s


def _stored(system, res) -> dict:
    """Per output [J]: the contacts' penalty potentials, the force elements' springs and the
    mesh's strain energy (the parts of the probe's elastic column)."""
    out = {"contacts": [], "springs": [], "strain": []}
    view, model, ms = system.view, system.models[0], system.mesh_slices[0]
    for t, q, v in zip(res.t, res.q, res.v, strict=True):
        x, _ = system.expand(t, q, v)
        out["contacts"].append(sum(c.energy(view, t, x)[0] for c in system.contacts))
        out["springs"].append(sum(f.energy(view, t, x)[0] for f in system.force_elements))
        out["strain"].append(model.strain_energy(x[ms], t))
    return {k: np.array(v) for k, v in out.items()}


@pytest.fixture(scope="module")
def balance():
    over = undamped(T_END, STEP)
    # the sprocket starts with the settle: ramp to -4 rad/s over 0.1 s (smooth in the run)
    over["drivers.sprocket_drive.velocity"] = {"type": "ramp", "times": [0.0, 0.1],
                                               "values": [0.0, -4.0]}
    b = build(load_scene(SCENE, over))
    res = run(b, report=None)
    assert res.success, res.message
    system = b.model
    contact = []
    for t, q, v in zip(res.t, res.q, res.v, strict=True):
        x, xd = system.expand(t, q, v)
        power = 0.0
        for item in system.contacts:
            Q = np.zeros_like(x)
            item.add_forces(system.view, t, x, xd, Q)
            power += Q @ xd
        contact.append(power)
    omega = res.probes["sprocket"][:, 5] - res.probes["chassis"][:, 5]
    driver = cumulative_trapezoid(res.probes["drive"][:, 0] * omega, res.t, initial=0.0)
    return {"t": res.t, "energy": res.probes["energy"], "driver": driver,
            "stored": _stored(system, res)["contacts"],
            "contacts": cumulative_trapezoid(contact, res.t, initial=0.0)}


def test_the_system_energy_changes_by_the_driver_and_contact_work(balance):
    """E(t) − E(0) = W_driver(t) + W_contacts(t) at every output, to 5e-3 of the larger work
    (measured 9.1e-4 with the sprocket teeth: 0.31 J of 401 J at 0.05 s; 4e-4 of the peak kinetic
    energy 706 J)."""
    e = balance["energy"]
    total = e[:, 3] - balance["stored"]  # the contacts' springs enter through their work
    change = total - total[0]
    works = balance["driver"] + balance["contacts"]
    scale = max(np.abs(balance["driver"]).max(), np.abs(balance["contacts"]).max())
    assert balance["driver"][-1] > 0.02 * scale  # the driver works (not a vacuous balance)
    np.testing.assert_allclose(change, works, atol=5e-3 * scale)
    # the balance needs every term: without the driver's work it fails
    assert np.abs(change - balance["contacts"]).max() > 10 * 5e-3 * scale
    # the total is the sum of its parts
    np.testing.assert_allclose(e[:, 3], e[:, :3].sum(axis=1), rtol=1e-12)


@pytest.fixture(scope="module")
def conserved():
    b = build(load_scene(SCENE, conservative(T_END, STEP)))
    res = run(b, report=None)
    assert res.success, res.message
    return {"energy": res.probes["energy"], **_stored(b.model, res)}


def test_the_conservative_vehicle_keeps_its_energy(conserved):
    """Friction, dampers and the drive off (the sprocket locked to the chassis), the trapezoidal
    rule: the vehicle falls onto its springs from its design configuration and its energy
    (kinetic + strain + springs + contact penalties + gravity) stays within 1e-3 of the peak
    kinetic energy over 0.05 s at the scene step 2 ms (measured 3.0e-4: 0.20 J of 679 J; the
    1 s drift is in docs/vehicle.md §6.1; the margin covers round-off and Newton-path changes).
    Leaving out a stored energy breaks it by more than ten times that (measured 460×: the
    contacts' potentials, 0.5 → 316 J; 210×: the springs, 200 → 60 J; 1260×: gravity); the
    mesh's strain (0 → 0.29 J: the track hardly stretches yet) is below the tolerance."""
    e, st = conserved["energy"], conserved
    peak = e[:, 0].max()
    assert peak > 500.0  # it falls: a real exchange of energy, not a vacuous constant
    tol = 1e-3 * peak

    def drift(total):
        return np.abs(total - total[0]).max()

    assert drift(e[:, 3]) < tol
    np.testing.assert_allclose(e[:, 1], st["contacts"] + st["springs"] + st["strain"],
                               rtol=1e-12)  # the elastic column is these three
    for part in (st["contacts"], st["springs"], e[:, 2]):
        assert drift(e[:, 3] - part) > 10 * tol
