"""The sparse Newton matrix of generalized-α / HHT filled on one fixed union pattern.

References: the scipy sparse expression the pattern replaces (``(1−α_m) M + (1−α_f)(γh C +
βh² (K + H))`` with the ``[[S, (1−α_f) Φ_qᵀ], [Φ_q, 0]]`` blocks by ``sp.bmat``), and the dense
LAPACK Newton path of the same integrator (an independent assembly of the same matrix).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import solver.integrators.generalized_alpha as ga
from solver.constraints import Joint
from solver.elements import Cable2D, Section
from solver.forces import Material
from solver.mesh import Mesh
from solver.model import AncfModel
from solver.system import MechanicalSystem


class _TipOnCircle(MechanicalSystem):
    """A damped, pinned Cable2D pendulum whose tip is held on the circle ``|r_tip| = L``.

    The nonlinear constraint ``½(|r_tip|² − L²) = 0`` adds a Lagrange multiplier, a sparse
    ``Φ_q (1, n)`` and ``H = λ I`` on the two tip coordinates. With ``spring_after`` the
    coordinates 0 and ``n − 1`` are tied by a spring ``k_s`` from that time on, whose tangent
    entries appear only then (a tangent whose pattern changes mid-run).
    """

    def __init__(self, n_el: int, spring_after: float | None = None) -> None:
        mesh = Mesh.straight(Cable2D(section=Section.rectangle(0.02, 0.01)), 1.0, n_el)
        mesh = mesh.with_joints([Joint("prescribed", nodes=(0,), kinds=("r",))])
        self.model = AncfModel(mesh, "cable-eb", Material(E=2e7, nu=0.3, rho=2000.0),
                               gravity=[0.0, -9.81], damping=(2e3, 0.0))
        super().__init__(self.model.M, n_constraints=1)
        self.q0 = mesh.q0
        self.tip = np.array([self.n - 4, self.n - 3])  # r of the last node (then r')
        self.L2 = float(self.q0[self.tip] @ self.q0[self.tip])
        self.spring_after, self.k_s = spring_after, 50.0

    def _spring(self, t):
        return self.spring_after is not None and t > self.spring_after

    def _forces(self, t, q, v):
        Q = self.model.forces(t, q, v)
        if self._spring(t):
            d = self.k_s * (q[0] - q[-1])
            Q = Q.copy()
            Q[0] -= d
            Q[-1] += d
        return Q

    def _tangent(self, t, q, v):
        K, C = self.model.tangent(t, q, v)
        if self._spring(t):
            i, j = 0, self.n - 1
            K = K + sp.csr_matrix(
                (self.k_s * np.array([1.0, -1.0, -1.0, 1.0]), ([i, i, j, j], [i, j, i, j])),
                shape=K.shape,
            )
        return K, C

    def constraints(self, t, q):
        r = q[self.tip]
        return np.array([0.5 * (r @ r - self.L2)])

    def constraint_jacobian(self, t, q):
        return sp.csr_matrix((q[self.tip], (np.zeros(2, dtype=int), self.tip)), shape=(1, self.n))

    def constraint_acceleration_rhs(self, t, q, v):
        w = v[self.tip]
        return np.array([-(w @ w)])

    def constraint_force_jacobian(self, t, q, lam):
        return sp.csr_matrix((np.full(2, lam[0]), (self.tip, self.tip)), shape=(self.n, self.n))


def _scipy_newton_matrix(M, C, K, H, P, wm, wf, gh, bh2):
    """The Newton matrix by scipy sparse sums (the expression the pattern replaces)."""
    S = wm * M + wf * (gh * C + bh2 * K)
    S = S + wf * bh2 * H
    return sp.csc_matrix(sp.bmat([[S, wf * sp.csr_matrix(P).T], [P, None]]))


def _state(system, seed=0):
    rng = np.random.default_rng(seed)
    q = system.q0 + 1e-2 * rng.standard_normal(system.n)
    v = 0.3 * rng.standard_normal(system.n)
    return q, v, np.array([7.5])


def test_pattern_matrix_equals_the_scipy_sum_for_a_damped_constrained_mesh():
    """Damped cable-eb mesh (C ≠ 0 on K's pattern) with a nonlinear constraint (Φ_q, H):
    the pattern-filled matrix equals the scipy sum to 1e-14 relative, entry by entry, and
    its LU solves the same system as scipy's spsolve of the reference."""
    system = _TipOnCircle(40)
    q, v, lam = _state(system)
    K, C = system.tangent(0.0, q, v)
    assert C.nnz > 0  # the damping block really is there
    H = system.constraint_force_jacobian(0.0, q, lam)
    P = system.constraint_jacobian(0.0, q)
    wm, wf, gh, bh2 = 1.0 - 0.3, 1.0 - 0.45, 0.9 * 1e-3, 0.6 * 1e-6
    parts = ga._csr_parts(system.M, C, K, H, P)
    pat = ga._NewtonPattern(parts, system.n)
    S = pat.fill(parts, wm, wf, gh, bh2)
    ref = _scipy_newton_matrix(system.M, C, K, H, P, wm, wf, gh, bh2)
    assert S.shape == ref.shape == (system.n + 1, system.n + 1)
    err = abs(S - ref).max() / abs(ref).max()
    assert err <= 1e-14
    # the pattern holds no entry scipy does not (explicit zeros aside) and misses none
    Sd, Rd = S.toarray(), ref.toarray()
    assert np.array_equal(Sd != 0, Rd != 0)
    b = np.random.default_rng(1).standard_normal(S.shape[0])
    x = spla.splu(S).solve(b)
    np.testing.assert_allclose(x, spla.spsolve(ref, b), rtol=1e-9, atol=1e-12 * abs(x).max())
    # a second state on the same pattern: refilled values, same structure
    q2, v2, lam2 = _state(system, seed=2)
    K2, C2 = system.tangent(0.0, q2, v2)
    parts2 = ga._csr_parts(system.M, C2, K2, system.constraint_force_jacobian(0.0, q2, lam2),
                           system.constraint_jacobian(0.0, q2))
    assert pat.matches(parts2)
    ref2 = _scipy_newton_matrix(system.M, C2, K2, parts2[3], parts2[4], wm, wf, gh, bh2)
    assert abs(pat.fill(parts2, wm, wf, gh, bh2) - ref2).max() <= 1e-14 * abs(ref2).max()


def test_a_changed_pattern_is_detected_and_rebuilt():
    """A tangent with an entry outside the pattern does not match it; a new pattern built
    for it reproduces the scipy sum (which the old one cannot hold)."""
    system = _TipOnCircle(20, spring_after=0.5)
    q, v, lam = _state(system)
    H, P = system.constraint_force_jacobian(0.0, q, lam), system.constraint_jacobian(0.0, q)
    K0, C0 = system.tangent(0.0, q, v)
    K1, C1 = system.tangent(1.0, q, v)  # the spring couples coordinates 0 and n − 1
    parts0 = ga._csr_parts(system.M, C0, K0, H, P)
    parts1 = ga._csr_parts(system.M, C1, K1, H, P)
    pat = ga._NewtonPattern(parts0, system.n)
    assert pat.matches(parts0)
    assert not pat.matches(parts1)
    assert not pat.matches(ga._csr_parts(system.M, C0, K0, None, P))  # H left out
    new = ga._NewtonPattern(parts1, system.n)
    assert new.keys.size == pat.keys.size + 2  # (0, n−1) and (n−1, 0)
    args = (0.7, 0.55, 1e-3, 5e-7)
    ref = _scipy_newton_matrix(system.M, C1, K1, H, P, *args)
    assert abs(new.fill(parts1, *args) - ref).max() <= 1e-14 * abs(ref).max()


@pytest.mark.parametrize("spring_after", [None, 0.0105])
def test_sparse_pattern_run_matches_the_dense_newton_path(monkeypatch, spring_after):
    """HHT on the damped constrained mesh (n + m > DENSE_NEWTON_LIMIT: sparse pattern path)
    against the same run on the dense LAPACK path: the states agree to 1e-9 relative, with
    and without a tangent pattern change mid-run (which rebuilds the pattern once)."""
    system = _TipOnCircle(60, spring_after=spring_after)
    assert system.n + 1 > ga.DENSE_NEWTON_LIMIT
    h, steps = 1e-3, 20

    def run():
        integ = ga.HHT(system, 0.0, system.q0, None, 1.0, h)
        sizes = set()
        for _ in range(steps):
            assert integ.step() is None
            if integ._pattern is not None:
                sizes.add(integ._pattern.keys.size)
        return integ, sizes

    sparse, sizes = run()
    assert not sparse._dense
    assert len(sizes) == (1 if spring_after is None else 2)
    monkeypatch.setattr(ga, "DENSE_NEWTON_LIMIT", 10_000)
    dense, _ = run()
    assert dense._dense
    assert abs(sparse.q - system.q0).max() > 1e-6  # it moved
    scale = abs(dense.q).max()
    np.testing.assert_allclose(sparse.q, dense.q, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(sparse.v, dense.v, rtol=0, atol=1e-9 * abs(dense.v).max())
    np.testing.assert_allclose(sparse.lam, dense.lam, rtol=1e-7)


def test_fast_csc_reproduces_scipys_constructor():
    """The validation-free CSC constructor (when picked) gives the matrix scipy builds."""
    rng = np.random.default_rng(3)
    A = sp.random(30, 30, density=0.2, random_state=rng, format="csc") + 5 * sp.identity(30)
    A = sp.csc_matrix(A)
    A.sum_duplicates()
    S = ga._csc(A.data.copy(), A.indices.copy(), A.indptr.copy(), 30)
    assert S.format == "csc" and S.shape == (30, 30)
    assert np.array_equal(S.toarray(), A.toarray())
    b = rng.standard_normal(30)
    np.testing.assert_array_equal(spla.splu(S).solve(b), spla.splu(A).solve(b))


def test_duplicate_and_unsorted_entries_are_summed_like_scipy():
    """Non-canonical CSR blocks (unsorted indices, as the model's M; duplicate entries, as a
    COO-built tangent) are summed on the pattern as scipy sums them."""
    n = 6
    rng = np.random.default_rng(4)
    M = sp.csr_matrix(np.diag(rng.uniform(1.0, 2.0, n)))
    # K: row 0 holds (0, 3) twice and its columns out of order
    K = sp.csr_matrix((np.array([1.0, 2.0, 0.5, 4.0]), np.array([3, 0, 3, 1]),
                       np.array([0, 3, 4, 4, 4, 4, 4])), shape=(n, n))
    assert not K.has_canonical_format
    C = sp.csr_matrix((np.array([0.25, 3.0]), np.array([5, 0]), np.array([0, 2, 2, 2, 2, 2, 2])),
                      shape=(n, n))
    P = sp.csr_matrix(rng.standard_normal((1, n)))
    args = (0.8, 0.6, 2e-3, 3e-6)
    parts = ga._csr_parts(M, C, K, None, P)
    S = ga._NewtonPattern(parts, n).fill(parts, *args)
    ref = _scipy_newton_matrix(M, C, K, sp.csr_matrix((n, n)), P, *args)
    np.testing.assert_allclose(S.toarray(), ref.toarray(), rtol=1e-15, atol=0)
    assert S[0, 3] == pytest.approx(0.6 * 3e-6 * 1.5)  # the duplicate pair summed
