"""Verification scenes (samples/verification) against independent references (tests/references).

Runs are shortened for CI by overriding the scene's ``output.t_end`` (and, where said, the step or
mesh) through ``load_scene(path, overrides)``; benchmarks/scenes/bench_verification.py runs them
in full.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from icada.scenes import load_scene
from icada.scenes.builder import build, run
from tests.references import RigidChain, extensible_elastica, inextensible_elastica, rollup_circle

SCENES = Path(__file__).resolve().parents[1] / "samples" / "verification"

# Cantilever data shared by cantilever_small / cantilever_elastica: L = 2, E = 2.07e11, b = h = 0.1.
L, E = 2.0, 2.07e11
EA, EI = E * 0.01, E * 0.1**4 / 12.0


def _run(name: str, **overrides):
    b = build(load_scene(SCENES / f"{name}.toml", overrides))
    r = run(b)
    assert r.success, r.message
    return b, r


def _at(r, name: str, t: float) -> np.ndarray:
    k = int(np.argmin(np.abs(r.t - t)))
    assert abs(r.t[k] - t) < 1e-9
    return r.probes[name][k]


# ------------------------------------------------------------------------- the references first
def test_inextensible_elastica_reproduces_mattiasson():
    # Mattiasson (1981) Table 1 as quoted in ancf-reference §4.1: k -> (w/L, u/L)
    for k, w, u in (
        (1, 0.30172, 0.05643),
        (2, 0.49346, 0.16064),
        (5, 0.71379, 0.38763),
        (10, 0.81061, 0.55500),
    ):
        d = inextensible_elastica(L, EI, k * EI / L**2).displacement / L
        assert d == pytest.approx([-u, -w], abs=6e-6)


def test_extensible_shooting_reproduces_exudyn_converged_tip():
    # Exudyn ANCFCable2D cantilever (k = 3, N = EA(|r'|-1)), converged 64-element tip [F]
    d = extensible_elastica(L, EA, EI, 3 * EI / L**2, law="engineering").displacement
    assert d == pytest.approx([-0.508537304326, -1.207239854550], abs=2e-10)


def test_rigid_chain_reference_conserves_energy_and_swings_at_the_compound_period():
    l, m, h = 0.125, 0.9, 0.01
    one = RigidChain(1, l, m, h)
    omega = math.sqrt(m * 9.81 * l / 2 / (one.inertia + m * l * l / 4))
    th0 = -math.pi / 2 + 1e-4  # hanging, tiny amplitude
    period = 2 * math.pi / omega
    th, _ = one.solve(np.array([period / 2, period]), theta0=[th0])
    assert th[:, 0] - (-math.pi / 2) == pytest.approx([-1e-4, 1e-4], rel=1e-5)
    eight = RigidChain(8, l, m, h)
    ts = np.linspace(0.0, 1.0, 5)
    th, om = eight.solve(ts)
    energies = [eight.energy(t, np.concatenate([a, b])) for t, a, b in zip(ts, th, om, strict=True)]
    assert np.ptp(energies) < 1e-8 * m * 9.81 * 0.5


# --------------------------------------------------------------------------------------- statics
def test_cantilever_small_matches_linear_theory_and_balances_reactions():
    b, r = _run("cantilever_small")
    P = 1e-4 * EI / L**2
    tip = _at(r, "tip", 1.0)
    assert tip[1] == pytest.approx(-P * L**3 / (3 * EI), rel=1e-6)
    # support force on the structure balances the load; the r_x,y entry is the clamp moment P·L
    reaction = _at(r, "reaction", 1.0)
    assert reaction[:2] == pytest.approx([0.0, P], abs=1e-7 * P)
    assert reaction[2] == pytest.approx(P * L, rel=1e-6)


def test_cantilever_elastica_matches_the_extensible_elastica_and_converges():
    ref = extensible_elastica(L, EA, EI, 5 * EI / L**2)
    # sanity: the inextensible limit is ancf-reference §4.1 (w/L 0.71379, u/L 0.38763)
    inext = inextensible_elastica(L, EI, 5 * EI / L**2).displacement / L
    assert inext == pytest.approx([-0.38763, -0.71379], abs=6e-6)
    errors = {}
    for n in (4, 8, 16, 32):
        b, r = _run("cantilever_elastica", **{"geometry.n_elements": n})
        errors[n] = np.linalg.norm(_at(r, "tip", 1.0) - ref.displacement) / L
        if n == 16:  # the scene as written
            assert errors[n] < 1e-5
            assert _at(r, "reaction", 1.0)[:2] == pytest.approx([0.0, 5 * EI / L**2], abs=1e-3)
    rates = [math.log2(errors[n] / errors[2 * n]) for n in (4, 8, 16)]
    # measured 5.1, 5.3, 4.8: faster than the O(h^4) of the cubic interpolation
    assert min(rates) > 4.0, (errors, rates)


def test_rollup_closes_the_circle_within_the_geometric_error():
    A, I = 0.1 * 0.01, 0.1 * 0.01**3 / 12
    M = 2 * math.pi * E * I / L
    exact = rollup_circle(L, E * A, E * I, M, np.array([L, L / 2]))
    lam = math.sqrt(1 + 2 * M * M / (E * I * E * A))
    # the same-energy circle: tip within (λ²−1)·L of the clamp, midpoint near (0, L/(πλ))
    assert np.linalg.norm(exact[0]) < 2 * math.pi * (lam**2 - 1) * L / (2 * math.pi) * 1.01
    assert exact[1] == pytest.approx([0.0, L / (math.pi * lam)], abs=(lam**2 - 1) * L)
    err = {}
    for n in (16, 32):
        b, r = _run("rollup", **{"geometry.n_elements": n})
        tip, mid = _at(r, "tip", 1.0), _at(r, "midpoint", 1.0)
        err[n] = max(np.linalg.norm(tip - exact[0]), np.linalg.norm(mid - exact[1])) / L
        if n == 16:
            assert np.linalg.norm(tip) / L < 2e-4  # back at the clamp
            assert mid == pytest.approx([0.0, L / math.pi], abs=1e-3 * L)
    # measured 1.1e-4 -> 6.2e-6 (ratio 17): O(h⁴) as the Hermite circle of ancf-reference §1.5
    assert err[16] < 2e-4 and err[16] / err[32] > 2**3.5, err


# -------------------------------------------------------------------------------------- dynamics
# ancf-reference §4.6, self-computed table, "Green ε + κ" model, 16 elements: tip (x, y) in m
PENDULUM_TABLE = {0.2: (1.17903, -0.19614), 0.4: (0.84332, -0.78283), 0.6: (-0.36484, -1.20281),
                  0.8: (-0.91560, -0.77462), 1.0: (-1.16146, -0.11259)}


def test_flexible_pendulum_matches_the_table_and_conserves_energy():
    b, r = _run("flexible_pendulum", **{"output.dt": 0.002})
    for t, xy in PENDULUM_TABLE.items():
        # the table is converged to ~5e-3 m only (ancf-reference §4.6); measured 4e-6 (0.2 s),
        # 3e-6 (0.4 s), 2e-5 (0.6 s), 2.4e-4 (0.8 s), 9.2e-4 (1.0 s)
        assert np.linalg.norm(_at(r, "tip", t) - xy) < 2e-3
    energy = r.probes["energy"]
    drift = np.abs(energy[:, 3] - energy[0, 3]).max() / energy[:, 0].max()
    assert drift < 1e-4
    # momentum balance: pin reaction + weight = dp/dt, p = Σ_k (∫ρ S_k dV) ė_k (central differences)
    from solver.forces.loads import gravity_forces

    mesh, model = b.mesh, b.model
    m = 5540 * 0.0018 * 1.2
    unit = [
        mesh.assemble_vector(gravity_forces(mesh.element, mesh.sizes, 5540.0, g))
        for g in ([1.0, 0.0], [0.0, 1.0])
    ]
    k = int(np.argmin(np.abs(r.t - 0.2)))
    p = [
        np.array([u @ model.coordinates(r.t[i], r.q[i], r.v[i])[1] for u in unit])
        for i in (k - 1, k + 1)
    ]
    dpdt = (p[1] - p[0]) / (r.t[k + 1] - r.t[k - 1])
    assert r.probes["reaction"][k] + [0.0, -m * 9.81] == pytest.approx(dpdt, abs=2e-3 * m * 9.81)


def _rigid_chain(ts: np.ndarray):
    l = 0.125
    m = 7200 * 0.01 * 0.01 * l
    w = 0.1 * math.pi
    chain = RigidChain(
        8,
        l,
        m,
        0.01,
        9.81,
        base_acc=lambda t: 0.01 * w * w * math.sin(w * t),
        base_pos=lambda t: -0.01 * math.sin(w * t),
    )
    th, _ = chain.solve(ts)
    return chain.points(ts, th, 1.0), chain.points(ts, th, 0.5), th[:, 7] - th[:, 6]


def test_stiff_chain_follows_the_rigid_chain_and_converges_in_the_step():
    ts = np.array([0.5, 1.0])
    tip, centre, rel = _rigid_chain(ts)
    b, r = _run("eight_link_chain_stiff", **{"output.t_end": 1.0, "integrator.step": 2e-3})
    assert b.mesh.n_dof == 80
    errs = []
    for k, t in enumerate(ts):
        e_tip = np.linalg.norm(_at(r, "link8_tip", t) - tip[k])
        e_cen = np.linalg.norm(_at(r, "link8_center", t) - centre[k])
        d_rel = (_at(r, "relative_rotation_7_8", t)[0] - rel[k] + math.pi) % (2 * math.pi) - math.pi
        assert max(e_tip, e_cen) < 2e-3 and abs(d_rel) < 3e-2, (t, e_tip, e_cen, d_rel)
        errs.append(e_tip)
    # a coarser step is further from the rigid chain (measured 2.6e-4 at h = 2e-3, 6.5e-5 at 1e-3)
    b4, r4 = _run("eight_link_chain_stiff", **{"output.t_end": 0.5, "integrator.step": 4e-3})
    e4 = np.linalg.norm(_at(r4, "link8_tip", 0.5) - tip[0])
    assert e4 > 2.5 * errs[0], (e4, errs[0])


# ------------------------------------------------------------------------------------ invariants
def test_mass_matrix_is_constant_and_reproduces_rigid_inertia_in_any_configuration():
    b = build(load_scene(SCENES / "eight_link_chain_stiff.toml"))
    mesh, model = b.mesh, b.model
    l, h = 0.125, 0.01
    m = 7200 * h * h * l
    w = 1.7  # rad/s about the origin
    centres = (np.arange(8) + 0.5) * l
    exact = 0.5 * w * w * np.sum(m * (l * l + h * h) / 12 + m * centres**2)
    for angle in (0.0, 0.6):
        c, s = math.cos(angle), math.sin(angle)
        nodes = mesh.rigidly_moved(np.array([[c, -s], [s, c]]), np.zeros(2)).reshape(
            mesh.nodes.shape
        )
        ed = w * np.stack([-nodes[..., 1], nodes[..., 0]], axis=-1).reshape(-1)
        assert 0.5 * ed @ (model.M_full @ ed) == pytest.approx(exact, rel=1e-12)


@pytest.mark.parametrize("name", ["cantilever_elastica", "flexible_pendulum", "eight_link_chain"])
def test_rigid_motion_gives_zero_elastic_force(name):
    b = build(load_scene(SCENES / f"{name}.toml"))
    mesh, el = b.mesh, b.model.elastic
    c, s = math.cos(1.1), math.sin(1.1)
    e = mesh.rigidly_moved(np.array([[c, -s], [s, c]]), np.array([0.3, -2.0]))
    ee = mesh.element_coordinates(e)
    # force scale: the elastic force of a 1 % stretch
    stretched = mesh.element_coordinates(mesh.e0 * 1.01)
    scale = np.abs(el.forces(stretched)).max()
    assert np.abs(el.forces(ee)).max() < 1e-9 * scale
    assert abs(el.energy(ee).sum()) < 1e-12 * abs(el.energy(stretched).sum())


def test_flexible_chain_strains_decrease_along_the_chain_with_poisson_contraction():
    # thesis §2.6.1 (Figs. 15-16): ε_xx largest in the first links, which carry the most weight;
    # plane-stress uniaxial tension gives ε_yy ≈ −ν ε_xx with ν = 0.3 (small strains)
    b, r = _run("eight_link_chain", **{"output.t_end": 0.2})
    assert b.mesh.n_dof == 80
    exx1, exx8 = r.probes["strain_link1"][1:, 0], r.probes["strain_link8"][1:, 0]
    eyy1 = r.probes["strain_yy_link1"][1:, 0]
    assert np.all(exx1 > 5 * exx8) and np.all(exx8 > 0)
    # after the first transient (t < 0.05 s: thickness vibration) measured −0.302 ... −0.312
    late = r.t[1:] >= 0.05
    assert eyy1[late] / exx1[late] == pytest.approx(-0.3, abs=0.015)


def test_spatial_cable_reproduces_the_planar_cantilever():
    over = {"geometry.n_elements": 8}
    _, r2 = _run("cantilever_elastica", **over)
    b3, r3 = _run(
        "cantilever_elastica",
        **over,
        **{"element.type": "cable3d", "loads.tip.value": [0.0, -5 * EI / L**2, 0.0]},
    )
    assert b3.mesh.n_dof == 8 * 6 + 6 - 5  # clamp: r (3) and r_x,y, r_x,z
    assert _at(r3, "tip", 1.0) == pytest.approx([*_at(r2, "tip", 1.0), 0.0], abs=1e-9 * L)
