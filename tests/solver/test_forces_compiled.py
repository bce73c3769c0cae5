"""The compiled element kernels equal the numpy kernels they replaced (frozen copies in
``tests/solver/forces_oracle``) to 1e-12 relative: forces, tangents, energies, damping forces,
damping matrices and stiffnesses and the fused ``tangents`` of every element/force-model pair."""

from __future__ import annotations

import numpy as np
import pytest

import tests.solver.forces_oracle as oracle
from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, CubicLinear, Section
from solver.forces import CableEB, Continuum, ElasticLine, Material, NeoHookean, SimplifiedEB

SEC = Section.rectangle(0.02, 0.01)
MAT = Material(E=2.0e9, nu=0.3, rho=1000.0)
RTOL = 1e-12


def _reference(el, n, curved):
    """Straight (arc length) or quarter-circle (gradients of length 1.3) reference: (l, e0)."""
    d, nk = el.dim, len(el.node_kinds)
    phi = np.linspace(0, np.pi / 2, n + 1) if curved else np.zeros(n + 1)
    L = 0.8 * np.pi / 2 if curved else 1.0
    E0 = np.zeros((n, 2, nk, d))
    for a in range(2):
        p = phi[a : a + n]
        if curved:
            E0[:, a, 0, :2] = 0.8 * np.stack([np.cos(p), np.sin(p)], -1)
            E0[:, a, 1, :2] = 1.3 * np.stack([-np.sin(p), np.cos(p)], -1)
            if nk > 2:
                E0[:, a, 2, :2] = -np.stack([np.cos(p), np.sin(p)], -1)
        else:
            E0[:, a, 0, 0] = (np.arange(n) + a) * L / n
            E0[:, a, 1, 0] = 1.0
            if nk > 2:
                E0[:, a, 2, 1] = 1.0
        if nk > 3:
            E0[:, a, 3, 2] = 1.0
    return np.full(n, L / n), E0.reshape(n, -1)


CASES = [
    ("cable2d", CableEB, oracle.CableEB, {}, True),
    ("cable2d", CableEB, oracle.CableEB, {"damping": (1e3, 2e3)}, True),
    ("cable2d", CableEB, oracle.CableEB,
     {"damping": (1e3, 2e3), "damping_model": "viscoelastic"}, False),
    ("cable3d", CableEB, oracle.CableEB, {}, True),
    ("cable3d", CableEB, oracle.CableEB, {"damping": (1e3, 2e3)}, False),
    ("cable3d", CableEB, oracle.CableEB,
     {"damping": (1e3, 2e3), "damping_model": "viscoelastic"}, True),
    ("cable2d", SimplifiedEB, oracle.SimplifiedEB, {}, False),
    ("cable3d", SimplifiedEB, oracle.SimplifiedEB, {}, False),
    ("beam2d", Continuum, oracle.Continuum, {}, True),
    ("beam3d", Continuum, oracle.Continuum, {"damping": (2e3, 1e3)}, True),
    ("beam2d", Continuum, oracle.Continuum, {"rule": "522", "damping": (2e3, 1e3)}, True),
    ("beam3d", Continuum, oracle.Continuum, {"rule": "422"}, False),
    ("beam3d", Continuum, oracle.Continuum, {"rule": "522"}, True),
    ("beam2d", Continuum, oracle.Continuum, {"poisson_fix": True, "damping": (2e3, 1e3)}, True),
    ("beam3d", Continuum, oracle.Continuum, {"poisson_fix": True, "damping": (2e3, 1e3)}, True),
    ("beam2d", Continuum, oracle.Continuum, {"law": "neo-hookean"}, True),
    ("beam3d", Continuum, oracle.Continuum, {"law": "neo-hookean", "damping": (3e3, 5e2)}, True),
    ("cubiclinear", Continuum, oracle.Continuum, {"rule": "422"}, True),
    ("beam2d", ElasticLine, oracle.ElasticLine, {"damping": 1e-3}, True),
    ("beam3d", ElasticLine, oracle.ElasticLine, {"damping": 1e-3}, True),
    ("beam3d", ElasticLine, oracle.ElasticLine, {"n_gauss": 7}, False),
]
IDS = [f"{c[0]}-{c[1].__name__}-{'-'.join(f'{k}={v}' for k, v in c[3].items())}-"
       f"{'curved' if c[4] else 'straight'}" for c in CASES]
ELEMENTS = {"cable2d": Cable2D, "cable3d": Cable3D, "beam2d": Beam2D, "beam3d": Beam3D,
            "cubiclinear": CubicLinear}


def _pair(kind, model, ref_model, kw, curved, n=3):
    el = ELEMENTS[kind](section=SEC)
    if kind == "cubiclinear":  # a distorted straight strip
        from solver.mesh import Mesh

        mesh = Mesh.straight(el, 1.0, n)
        l = mesh.sizes
        e0 = mesh.element_coordinates() + 0.02 * np.random.default_rng(7).normal(
            size=(n, el.n_coords))
    else:
        l, e0 = _reference(el, n, curved)
    ref_kw = {**kw, "law": "neo-hookean"} if model is NeoHookean else kw
    return el, e0, model(el, l, e0, MAT, SEC, **kw), ref_model(el, l, e0, MAT, SEC, **ref_kw)


def _close(got, ref):
    ref = np.asarray(ref)
    assert got.shape == ref.shape
    scale = np.abs(ref).max()
    assert scale > 0  # a zero reference would make the comparison toothless
    assert np.abs(got - ref).max() <= RTOL * scale


@pytest.mark.parametrize("kind,model,ref_model,kw,curved", CASES, ids=IDS)
def test_compiled_kernels_equal_the_numpy_oracle(kind, model, ref_model, kw, curved):
    el, e0, m, ref = _pair(kind, model, ref_model, kw, curved)
    rng = np.random.default_rng(17)
    # near the reference and far from it (large curvature, stretch; Neo-Hookean: not inverted)
    for amp in (0.01, 0.03 if kw.get("law") or model is NeoHookean else 0.08):
        e = e0 + amp * rng.normal(size=e0.shape) * np.abs(e0).max()
        _close(m.forces(e), ref.forces(e))
        _close(m.tangent(e), ref.tangent(e))
        _close(m.energy(e), ref.energy(e))
    if "damping" not in kw:
        return
    ed = rng.normal(size=e0.shape)
    _close(m.damping_forces(e, ed), ref.damping_forces(e, ed))
    _close(m.damping_matrix(e), ref.damping_matrix(e))
    _close(m.damping_stiffness(e, ed), ref.damping_stiffness(e, ed))
    fused = getattr(m, "tangents", None)
    if fused is not None:
        K, C, Kd = fused(e, ed)
        _close(K, ref.tangent(e))
        _close(C, ref.damping_matrix(e))
        _close(Kd, ref.damping_stiffness(e, ed))


def test_neo_hookean_class_equals_the_oracle_law():
    el, e0, m, ref = _pair("beam3d", NeoHookean, oracle.Continuum, {"damping": (3e3, 5e2)}, True)
    e = e0 + 0.01 * np.random.default_rng(3).normal(size=e0.shape)
    _close(m.forces(e), ref.forces(e))
    _close(m.tangent(e), ref.tangent(e))


@pytest.mark.parametrize("kind", ["cable2d", "cable3d"])
def test_cable_at_a_straight_configuration_equals_the_oracle(kind):
    # κ = 0 exactly: the spatial curvature's square root and its guarded derivatives
    el, e0, m, ref = _pair(kind, CableEB, oracle.CableEB, {"damping": (1e3, 2e3)}, False)
    e = e0 * 1.01
    ed = np.random.default_rng(4).normal(size=e0.shape)
    _close(m.forces(e), ref.forces(e))
    _close(m.damping_forces(e, ed), ref.damping_forces(e, ed))
    _close(m.damping_stiffness(e, ed), ref.damping_stiffness(e, ed))
    if kind == "cable2d":
        _close(m.tangent(e), ref.tangent(e))
        return
    # The oracle's spatial κ0 = √(m s − p²)/m^{3/2} of this straight reference is round-off
    # (≈ 4e-23 1/m at one point), which its density treats as curved: its tangent is off by 2 %
    # there. The compiled model takes κ0 from |a×b| (exactly 0): check it against differences.
    assert np.all(m.kappa0 == 0.0) and np.any(ref.kappa0 != 0.0)
    K, h = m.tangent(e), 1e-6
    Kfd = np.empty_like(K)
    for j in range(e.shape[1]):
        ep, em = e.copy(), e.copy()
        ep[:, j] += h
        em[:, j] -= h
        Kfd[:, :, j] = -(m.forces(ep) - m.forces(em)) / (2 * h)
    assert np.abs(K - Kfd).max() <= 1e-6 * np.abs(K).max()


def test_kernel_cache_lives_outside_the_repository_under_a_source_key():
    from pathlib import Path

    from solver import _jit

    repo = Path(__file__).resolve().parents[2]
    cache = Path(_jit.CACHE_DIR).resolve()
    assert cache.name == _jit._source_key() and len(cache.name) == 16
    assert repo not in cache.parents  # machine code never lands in the working tree
