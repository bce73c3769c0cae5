"""Energy bookkeeping of the planar half vehicle (samples/vehicle/half_vehicle.toml).

Over a short run in which the vehicle settles and the sprocket starts at once, with the spring
and contact dampers off and the trapezoidal rule (HHT α = 0: no numerical dissipation), the
system energy (the ``energy`` probe: kinetic, mesh strain, springs, gravity) changes by the work
of the sprocket driver plus the work of the contacts (their penalty springs and the friction,
which the probe does not store). Both works are integrated here from the forces and velocities
at every step (the driver's torque × the sprocket's speed relative to the chassis; each contact's
generalized force · the velocities), independently of the integrator. About 15 s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from icada.scenes import load_scene
from icada.scenes.builder import build, run

SCENE = Path(__file__).resolve().parents[1] / "samples" / "vehicle" / "half_vehicle.toml"
T_END, STEP = 0.05, 2e-3  # s
CONTACTS = ("sprocket_teeth", "idler_belt", "ground", *(f"wheel{i}_belt" for i in range(1, 6)))


@pytest.fixture(scope="module")
def balance():
    over = {"output.t_end": T_END, "output.dt": STEP, "integrator.step": STEP,
            "integrator.alpha": 0.0, "forces.tensioner.damping": [0.0],
            # the sprocket starts with the settle: ramp to -4 rad/s over 0.1 s (smooth in the run)
            "drivers.sprocket_drive.velocity": {"type": "ramp", "times": [0.0, 0.1],
                                                "values": [0.0, -4.0]}}
    over.update({f"forces.spring{i}.damping": [0.0] for i in range(1, 6)})
    over.update({f"contacts.{c}.damping": 0.0 for c in CONTACTS})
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
            "contacts": cumulative_trapezoid(contact, res.t, initial=0.0)}


def test_the_system_energy_changes_by_the_driver_and_contact_work(balance):
    """E(t) − E(0) = W_driver(t) + W_contacts(t) at every output, to 5e-3 of the larger work
    (measured 9.1e-4 with the sprocket teeth: 0.31 J of 401 J at 0.05 s; 4e-4 of the peak kinetic
    energy 706 J)."""
    e = balance["energy"]
    change = e[:, 3] - e[0, 3]
    works = balance["driver"] + balance["contacts"]
    scale = max(np.abs(balance["driver"]).max(), np.abs(balance["contacts"]).max())
    assert balance["driver"][-1] > 0.02 * scale  # the driver works (not a vacuous balance)
    np.testing.assert_allclose(change, works, atol=5e-3 * scale)
    # the balance needs every term: without the driver's work it fails
    assert np.abs(change - balance["contacts"]).max() > 10 * 5e-3 * scale
    # the total is the sum of its parts
    np.testing.assert_allclose(e[:, 3], e[:, :3].sum(axis=1), rtol=1e-12)
