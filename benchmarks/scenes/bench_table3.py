"""Thesis Table III (simplified EB : elastic line : CM full : CM 522 : CM 422) measured, explained.

Three measurements of the same five force models on straight links along x:

* :func:`per_evaluation`: CPU µs of one elastic force call and of one force + tangent call (what a
  Newton iteration evaluates) on a chain of ``n`` elements, default the thesis's vehicle: two track
  chains of 64 spatial links, 128 elements in 3-D;
* :func:`size_sweep`: the same for 10 … 1000 elements; :func:`sweep_fit` separates the fixed
  per-call cost ``a`` (Python and numpy dispatch) from the asymptotic per-element cost ``b``;
* :func:`per_simulated_second`: the pinned planar chain under gravity with HHT, wall and CPU
  seconds per simulated second with the integrator's work counters (Newton iterations per step,
  tangent evaluations, step halvings), the round-off floor of the force residual
  (:func:`roundoff_floor`) and the highest natural frequency of the chain.

:func:`to_markdown` renders the docs/benchmarks.md section with the explanation
(:data:`EXPLANATION` plus the run's numbers); ``python benchmarks/scenes/bench_table3.py [--quick]
[--json out.json]`` measures everything and prints it.

All timings run with OpenBLAS pinned to one thread (:func:`benchmarks.harness.single_blas_thread`).
On this 2-core machine shared by other jobs, a multi-threaded 196…640-unknown LU or batched matmul waits for a
descheduled peer thread: the same 20-step run took 0.12 s or 4.2 s (elastic line, 5 repeats, load
1.7). That, not the rules, is the likely source of the earlier "CM 522 / CM 422 are 2.5× / 7×
slower per simulated second" at 32 links, where the counters of the three rules are identical.
At 64 links they differ because Newton's default test sits below the force round-off floor
(see :func:`roundoff_floor` and the explanation :func:`to_markdown` emits).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from benchmarks.harness import (  # noqa: E402
    cpu_per_call_interleaved,
    load_average,
    parser,
    single_blas_thread,
    timed,
    write_json,
)

__all__ = [
    "EXPLANATION",
    "MODELS",
    "THESIS",
    "THESIS_POINTS",
    "chain_case",
    "measure",
    "fit_linear_cost",
    "per_evaluation",
    "per_simulated_second",
    "perturbed",
    "roundoff_floor",
    "size_sweep",
    "sweep_fit",
    "tangent_fd_error",
    "to_markdown",
]

#: Thesis Table III relative simulation times (tracked vehicle, EB = 1).
THESIS = {"simplified EB": 1, "elastic line": 37, "CM full": 128, "CM 522": 57, "CM 422": 47}
#: Thesis Table III integration points (x, y, z); "-" where the model has none / no section rule.
THESIS_POINTS = {
    "simplified EB": "- - -",
    "elastic line": "7 - -",
    "CM full": "5 3 3",
    "CM 522": "5 2 2",
    "CM 422": "4 2 2",
}
#: Axial Gauss points of the elastic line, as in Table III (the solver's default is 5).
ELASTIC_LINE_POINTS = 7
#: Table III row -> (scene force model, element type, extra [force] keys).
MODELS = {
    "simplified EB": ("simplified-eb", "cable", {}),
    "elastic line": ("elastic-line", "beam", {"n_gauss": ELASTIC_LINE_POINTS}),
    "CM full": ("continuum", "beam", {"rule": "full"}),
    "CM 522": ("continuum", "beam", {"rule": "522"}),
    "CM 422": ("continuum", "beam", {"rule": "422"}),
}


# ------------------------------------------------------------------------- per evaluation
def chain_case(name: str, n_elements: int, dim: int = 3, seed: int = 0):
    """Elastic force object of a Table III model on ``n_elements`` straight links of 1/n m each.

    Returns
    -------
    force : solver.forces.ElasticForce
        Steel-like E = 2 GPa, ν = 0.3, section 0.02 × 0.01 m.
    e : ndarray (n_elements, n_coords)
        Reference coordinates plus a random perturbation with strains ~1e-3 (:func:`perturbed`),
        so every strain term is active.
    """
    from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D, Section
    from solver.forces import Continuum, ElasticLine, Material, SimplifiedEB

    if name not in MODELS:
        from icada.errors import IcadaError

        raise IcadaError(f"table3: unknown model {name!r}, expected one of {list(MODELS)}")
    sec, mat = Section.rectangle(0.02, 0.01), Material(E=2e9, nu=0.3)
    kind = MODELS[name][1]
    El = {("cable", 2): Cable2D, ("cable", 3): Cable3D, ("beam", 2): Beam2D, ("beam", 3): Beam3D}[
        (kind, dim)
    ]
    el = El(section=sec)
    nk = len(el.node_kinds)
    E0 = np.zeros((n_elements, 2, nk, dim))
    for a in range(2):
        E0[:, a, 0, 0] = (np.arange(n_elements) + a) / n_elements
        for j in range(1, nk):
            E0[:, a, j, j - 1] = 1.0  # r_x = e_x, r_y = e_y, r_z = e_z
    e0 = E0.reshape(n_elements, -1)
    size = np.full(n_elements, 1.0 / n_elements)
    if name == "simplified EB":
        force = SimplifiedEB(el, size, e0, mat, sec)
    elif name == "elastic line":
        force = ElasticLine(el, size, e0, mat, sec, n_gauss=ELASTIC_LINE_POINTS)
    else:
        force = Continuum(el, size, e0, mat, sec, name.split()[1])
    return force, perturbed(e0, el, size, seed)


def perturbed(e0: np.ndarray, element, size: np.ndarray, seed: int = 0) -> np.ndarray:
    """``e0`` plus a random perturbation giving strains ~1e-3 at any element size.

    Gradients (``r_x``, ``r_y``, ``r_z``: O(1)) move by 1e-3, positions by 1e-3 · l, so the
    strain level, not the element count, is fixed (1e-3 m on 1 mm elements would invert them).
    """
    n, d, nk = e0.shape[0], element.dim, len(element.node_kinds)
    noise = 1e-3 * np.random.default_rng(seed).normal(size=(n, element.n_nodes, nk, d))
    noise[:, :, 0, :] *= np.asarray(size, float)[:, None, None]
    return e0 + noise.reshape(e0.shape)


def per_evaluation(n_elements: int = 128, dim: int = 3, repeats: int = 5) -> list[dict]:
    """CPU cost of one force call and of one force + tangent call per Table III model.

    Parameters
    ----------
    n_elements : int
        Default 128: the thesis's tracked vehicle has two chains of 64 links.
    dim : {2, 3}
        The thesis's vehicle is spatial.

    Returns
    -------
    list of dict
        ``model, n_elements, dim, force_us, newton_us`` (µs per call, force + tangent),
        ``force_us_el, newton_us_el`` (µs per element per call) and ``force_rel, newton_rel``
        (relative to simplified EB).
    """
    rows = []
    with single_blas_thread():
        cases = [chain_case(name, n_elements, dim) for name in MODELS]
        fns = [lambda f=f, e=e: f.forces(e) for f, e in cases]
        fns += [lambda f=f, e=e: (f.forces(e), f.tangent(e)) for f, e in cases]
        times = cpu_per_call_interleaved(fns, repeats)
        for i, name in enumerate(MODELS):
            tf, tn = times[i], times[len(MODELS) + i]
            rows.append(
                {
                    "model": name,
                    "n_elements": n_elements,
                    "dim": dim,
                    "force_us": tf * 1e6,
                    "newton_us": tn * 1e6,
                    "force_us_el": tf * 1e6 / n_elements,
                    "newton_us_el": tn * 1e6 / n_elements,
                }
            )
    for key in ("force", "newton"):
        base = rows[0][f"{key}_us"]
        for r in rows:
            r[f"{key}_rel"] = r[f"{key}_us"] / base
    return rows


def fit_linear_cost(n: Sequence[int], t: Sequence[float]) -> tuple[float, float]:
    """Fit ``t = a + b·n`` weighting relative errors equally; returns ``(a, b)`` in ``t``'s units.

    ``a`` is the fixed cost of a call, ``b`` the cost per element (the asymptotic slope).
    """
    n, t = np.asarray(n, float), np.asarray(t, float)
    if n.size < 2 or np.unique(n).size < 2:
        raise ValueError("fit_linear_cost: need at least two distinct sizes")
    w = 1.0 / t  # least squares on t/t_i − 1: the small sizes are not drowned by the large ones
    A = np.stack([np.ones_like(n), n], axis=1) * w[:, None]
    a, b = np.linalg.lstsq(A, t * w, rcond=None)[0]
    return float(a), float(b)


def size_sweep(
    sizes: Sequence[int] = (10, 30, 100, 300, 1000),
    dim: int = 3,
    repeats: int = 3,
    case: Callable[[str, int, int], tuple] | None = None,
    models: Sequence[str] | None = None,
) -> dict:
    """Force and force + tangent CPU time against the number of elements, with the linear fit.

    Parameters
    ----------
    sizes : sequence of int
        Element counts.
    case : callable ``(model, n, dim) -> (force, e)``, optional
        Default :func:`chain_case`; ``benchmarks/kernels/bench_forces.py`` passes its own models.
    models : sequence of str, optional
        Default the Table III models.

    Returns
    -------
    dict
        ``sizes``, ``dim`` and ``rows``: per model ``force_us``/``newton_us`` (lists over sizes,
        µs per call) and from :func:`sweep_fit` ``force_fixed_us, force_us_el, newton_fixed_us,
        newton_us_el, force_rel_el, newton_rel_el``.
    """
    case = chain_case if case is None else case
    models = list(MODELS) if models is None else list(models)
    rows = [{"model": name, "force_us": [], "newton_us": []} for name in models]
    with single_blas_thread():
        for n in sizes:  # all models of one size together (interleaved): see cpu_per_call_...
            cases = [case(name, n, dim) for name in models]
            fns = [lambda f=f, e=e: f.forces(e) for f, e in cases]
            fns += [lambda f=f, e=e: (f.forces(e), f.tangent(e)) for f, e in cases]
            times = cpu_per_call_interleaved(fns, repeats)
            for i, r in enumerate(rows):
                r["force_us"].append(1e6 * times[i])
                r["newton_us"].append(1e6 * times[len(models) + i])
    return sweep_fit({"sizes": list(sizes), "dim": dim, "rows": rows})


def sweep_fit(sweep: dict) -> dict:
    """Add the fixed cost and the asymptotic per-element cost to :func:`size_sweep` rows.

    ``*_fixed_us`` is the intercept of :func:`fit_linear_cost` over the three smallest sizes
    (where the fixed cost shows), ``*_us_el`` the slope of the least-squares line through the
    three largest sizes (the asymptotic µs per element: at 1000 elements the per-element work
    is memory-bound and one fit over all sizes would bend the intercept negative), ``*_rel_el``
    that slope relative to the first model. Returns ``sweep`` (modified).
    """
    n = np.asarray(sweep["sizes"], float)
    for r in sweep["rows"]:
        for key in ("force", "newton"):
            t = np.asarray(r[f"{key}_us"], float)
            r[f"{key}_fixed_us"] = fit_linear_cost(n[:3], t[:3])[0]
            r[f"{key}_us_el"] = float(np.polyfit(n[-3:], t[-3:], 1)[0])
    for key in ("force", "newton"):
        base = sweep["rows"][0][f"{key}_us_el"]
        for r in sweep["rows"]:
            r[f"{key}_rel_el"] = r[f"{key}_us_el"] / base
    return sweep


# -------------------------------------------------------------------- per simulated second
def _doc(
    n_elements: int,
    t_end: float,
    step: float,
    model: str,
    element: str,
    extra: dict | None = None,
    connection: str = "c1",
) -> dict:
    return {
        "scene": {"name": "table3_chain"},
        "geometry": {
            "type": "straight",
            "length": 1.0,
            "n_elements": n_elements,
            "connection": connection,
        },
        "element": {"type": element},
        "material": {"E": 2e9, "rho": 7850.0},
        "section": {"width": 0.02, "height": 0.02},
        "force": {"model": model, **(extra or {})},
        "gravity": {"g": [0.0, -9.81]},
        "joints": {"pin": {"type": "pin", "at": "start"}},
        "integrator": {"method": "hht", "step": step, "alpha": -0.05},
        "output": {"t_end": t_end, "n_outputs": 3},
    }


def _build(
    name: str,
    n_elements: int,
    t_end: float,
    step: float,
    connection: str = "c1",
    newton_tol: float | None = None,
):
    from icada.scenes import parse_scene
    from icada.scenes.builder import build

    model, kind, extra = MODELS[name]
    doc = _doc(n_elements, t_end, step, model, f"{kind}2d", extra, connection)
    if newton_tol is not None:
        doc["integrator"]["newton_tol"] = newton_tol
    return build(parse_scene(doc, "table3.toml"))


def roundoff_floor(b, samples: int = 8, ulps: float = 4.0, seed: int = 0) -> float:
    """Round-off level of the force residual at the chain's reference, relative to ``max |Q|``.

    Perturbs every coordinate by ``±ulps`` units of round-off and measures what the linearisation
    does not explain, ``max |Q(q + δ) − Q(q) + K δ|∞ / |Q(q)|∞`` (worst of ``samples``). The
    elastic forces are sums of terms of size ``E·A·|r|/l`` that cancel to the gravity load, so
    the level grows like ``n²`` with the number of elements ``n``; HHT's Newton test
    ``|r|∞ ≤ newton_tol · max(|M a|∞, |Q|∞)`` cannot be met once it exceeds ``newton_tol``.
    """
    m, q = b.model, b.q0
    v = np.zeros_like(q)
    Q0 = m.forces(0.0, q, v)
    K = m.tangent(0.0, q, v)[0]
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(samples):
        dq = q * (ulps * np.finfo(float).eps) * rng.choice([-1.0, 1.0], size=q.size)
        worst = max(worst, float(np.abs(m.forces(0.0, q + dq, v) - Q0 + K @ dq).max()))
    return worst / float(np.abs(Q0).max())


def _omega_max(b) -> float:
    """Highest natural frequency (rad/s) of the chain linearised at rest, ``K φ = ω² M φ``."""
    import scipy.linalg as sl

    m = b.model
    K = m.tangent(0.0, b.q0, np.zeros_like(b.q0))[0]
    K = K.toarray() if hasattr(K, "toarray") else np.asarray(K)
    M = m.M.toarray() if hasattr(m.M, "toarray") else np.asarray(m.M)
    n = K.shape[0]
    w2 = sl.eigh(0.5 * (K + K.T), M, eigvals_only=True, subset_by_index=[n - 1, n - 1])
    return float(np.sqrt(w2[-1]))


def per_simulated_second(
    n_elements: int = 64,
    t_end: float = 0.05,
    step: float = 1e-3,
    repeats: int = 3,
    connection: str = "c1",
    newton_tol: float | None = None,
) -> list[dict]:
    """Seconds per simulated second of the pinned planar chain under gravity, per Table III model.

    The chain is a straight 1 m beam of ``n_elements`` links (steel-like, E = 2 GPa, 0.02 × 0.02 m)
    pinned at its start, ``connection="c1"`` (continuous, the default) or ``"pin"`` (links joined
    by pins); HHT α = −0.05 with a fixed step ``step`` (s) to ``t_end`` (s) and the integrator's
    Newton tolerance (``newton_tol=None``: its default 1e-8).

    Returns
    -------
    list of dict
        ``model, n_dof, success, wall_per_sim_s, cpu_per_sim_s`` (median of ``repeats``, one BLAS
        thread), ``steps, newton, newton_per_step, tangents`` (tangent evaluations), ``nfev,
        halvings`` (rejected step attempts), ``omega_max`` (rad/s, reference configuration),
        ``floor`` (:func:`roundoff_floor`, compare with ``newton_tol``), ``kernel_share``
        (fraction of the CPU time spent in the elastic force / tangent kernels, estimated from
        the call counts and the kernels' cost at rest),
        ``relative`` / ``cpu_relative`` (wall / CPU, relative to simplified EB) and ``thesis``.
    """
    from icada.scenes.builder import run

    rows = []
    with single_blas_thread():
        builds = [_build(m, n_elements, t_end, step, connection, newton_tol) for m in MODELS]
        results = [run(b) for b in builds]  # untimed warm-up: imports, einsum planning
        walls, cpus = [[] for _ in builds], [[] for _ in builds]
        for _ in range(repeats):  # round-robin, so a load change hits every model alike
            for i, b in enumerate(builds):
                t = timed(lambda b=b: run(b))
                results[i] = t.value
                walls[i].append(t.wall)
                cpus[i].append(t.cpu)
        for name, b, res, wall, cpu in zip(MODELS, builds, results, walls, cpus, strict=True):
            c = res.counters
            # CPU share of the elastic kernels: nfev force and njev tangent calls at rest cost
            el, e = b.model.elastic, b.model.coordinates(0.0, b.q0)[0][b.model.dof_map]
            tf, tk = cpu_per_call_interleaved(
                [lambda el=el, e=e: el.forces(e), lambda el=el, e=e: el.tangent(e)], 3, 0.02
            )
            cpu_run = float(np.median(cpu))
            rows.append(
                {
                    "model": name,
                    "n_elements": int(n_elements),
                    "connection": connection,
                    "step": float(step),
                    "t_end": float(t_end),
                    "n_dof": int(b.mesh.n_dof),
                    "success": bool(res.success),
                    "wall_per_sim_s": float(np.median(wall)) / t_end,
                    "cpu_per_sim_s": cpu_run / t_end,
                    "steps": int(c["steps"]),
                    "newton": int(c["n_newton"]),
                    "newton_per_step": c["n_newton"] / max(int(c["steps"]), 1),
                    "tangents": int(c["njev"]),
                    "nfev": int(c["nfev"]),
                    "halvings": int(c["n_rejected"]),
                    "kernel_share": min(1.0, (c["nfev"] * tf + c["njev"] * tk) / cpu_run),
                    "omega_max": _omega_max(b),
                    "floor": roundoff_floor(b),
                    "newton_tol": 1e-8 if newton_tol is None else float(newton_tol),
                }
            )
    base, base_cpu = rows[0]["wall_per_sim_s"], rows[0]["cpu_per_sim_s"]
    for r in rows:
        r["relative"] = r["wall_per_sim_s"] / base
        r["cpu_relative"] = r["cpu_per_sim_s"] / base_cpu
        r["thesis"] = THESIS[r["model"]]
    return rows


def tangent_fd_error(
    name: str, n_elements: int = 8, t_end: float = 0.05, step: float = 1e-3, rel_step: float = 1e-6
) -> float:
    """Relative error of the assembled tangent against central differences of the forces.

    Runs the pinned chain of :func:`per_simulated_second` to ``t_end`` (s) and compares, at the
    final state, ``K = −∂Q/∂q`` with ``−(Q(q + δ e_j) − Q(q − δ e_j)) / 2δ`` column by column
    (``δ = rel_step · max(1, |q_j|)``). Returns ``max |K − K_fd| / max |K|``.
    """
    from icada.scenes.builder import run

    b = _build(name, n_elements, t_end, step)
    res = run(b)
    if not res.success:
        raise RuntimeError(f"table3: {name} chain did not reach t = {t_end}: {res.message}")
    q, m = res.q[-1], b.model
    v = np.zeros_like(q)
    K = m.tangent(t_end, q, v)[0]
    K = K.toarray() if hasattr(K, "toarray") else np.asarray(K)
    Kfd = np.empty_like(K)
    for j in range(q.size):  # one column per coordinate: a check, not a hot path
        d = np.zeros_like(q)
        d[j] = rel_step * max(1.0, abs(q[j]))
        Kfd[:, j] = -(m.forces(t_end, q + d, v) - m.forces(t_end, q - d, v)) / (2 * d[j])
    return float(np.abs(K - Kfd).max() / np.abs(K).max())


# ---------------------------------------------------------------------------------- markdown
#: What is measured where (static part of the explanation; the numbers come from the run).
EXPLANATION = """\
**What the thesis timed.** Table III (thesis §5.4) is the whole simulation of the 3-D tracked
vehicle (two chains of 64 spatial links joined by ANCF pins, sprockets, idlers, road wheels,
contact, HHT) for each force model, relative to simplified EB, in compiled code: there the cost
is the arithmetic per integration point. The simplified EB force is a constant stiffness product
per element; the others evaluate strains and stresses at 7 (elastic line) or 45 / 20 / 16 points.
We time the elastic force kernels alone (per evaluation) and a pinned chain with nothing else
(per simulated second); the kernels are compiled (numba, solver/_jit.py), the rest of a step is
interpreted numpy/scipy.
"""


def _explain(
    per_eval: list[dict], per_sim: list[dict], sweep: dict | None, per_sim_loose: list[dict] | None
) -> str:
    """The explanation paragraphs with this run's numbers."""
    ev = {r["model"]: r for r in per_eval}
    sim = {r["model"]: r for r in per_sim}
    cm = ("CM full", "CM 522", "CM 422")
    nps = " / ".join(f"{sim[m]['newton_per_step']:.2f}" for m in cm)
    halv = " / ".join(str(sim[m]["halvings"]) for m in cm)
    floors = ", ".join(f"{m} {sim[m]['floor']:.1e}" for m in MODELS)
    kern = {r["model"]: r for r in (per_sim_loose or per_sim)}
    tol = per_sim[0]["newton_tol"]
    n = per_sim[0]["n_elements"]
    text = [
        f"**Why CM 522 / CM 422 looked slower than CM full.** Not the reduced rules. (1) Timing: "
        "with OpenBLAS threaded, a 200–600-unknown LU or batched matmul on the shared 2-core "
        "machine waits for a descheduled peer thread; the same 20-step run took 0.12 s or 4.2 s "
        "from one repeat to the next (elastic line, load 1.7), and the earlier table (CM 522 / 422 "
        "2.5× / 7× CM full at 32 links, where all three rules take exactly 40 Newton iterations, "
        "40 tangents and no halvings in 20 steps) most likely measured that. Every timing here "
        f"pins OpenBLAS to one thread. (2) Newton: the force residual cannot get below its "
        f"round-off floor ({floors}, relative to the force scale of the test): the elastic "
        "forces cancel terms of size E·A·|r|/l to the gravity load, so the floor grows like n² "
        "(CM full: 1.5e-9 at 16 links, 7.5e-9 at 32, 3.3e-8 at 64, 1.5e-7 at 128) and passes "
        "the default newton_tol = 1e-8 at about 64 links. Newton converged quadratically to "
        "~2e-8 and then stagnated until its iteration limit, so which steps passed was luck: "
        "before HHT accepted iterates at that floor (`roundoff_tol`, solver/integrators/"
        "generalized_alpha.py) the 64-link chain took 18.85 / 3.14 / 4.06 / 5.15 / 8.14 "
        "iterations per step and 53 / 0 / 1 / 2 / 10 halvings, and a 128-link chain collapsed "
        f"its step. Now at {n} links the three rules take {nps} iterations per step and "
        f"{halv} step halvings at newton_tol = {tol:g}."
    ]
    if per_sim_loose:
        lo = {r["model"]: r for r in per_sim_loose}
        text[-1] += (
            f" With newton_tol = {per_sim_loose[0]['newton_tol']:g} every model takes "
            + " / ".join(f"{lo[m]['newton_per_step']:.2f}" for m in MODELS)
            + " iterations per step, "
            + " / ".join(str(lo[m]["halvings"]) for m in MODELS)
            + " halvings."
        )
    text[-1] += (
        " The tangents are right (assembled K = central differences of the forces to "
        "~1e-9 on the swung chain, `tests/test_bench_table3.py`), a 4×2 / 4×2×2 rule has no "
        "hourglass modes on these elements (a free element keeps exactly its 3 / 6 rigid "
        "modes; 4×1×1 adds 1 / 3), and the spectrum is the same for the three rules "
        "(at the straight reference the linearised energy is quartic along the axis and "
        "quadratic through the section, so 3 × 2 points already integrate it exactly)."
    )
    para = (
        "**How the ratios compare with the thesis's.** A force call costs a fixed part (the "
        "call into the compiled kernel and its array set-up, a few µs) plus a per-element part. "
    )
    if sweep is not None:
        sw = {r["model"]: r for r in sweep["rows"]}
        para += (
            "Per element, asymptotically, the force costs "
            + " : ".join(f"{sw[m]['force_rel_el']:.0f}" for m in MODELS)
            + " (force + tangent "
            + " : ".join(f"{sw[m]['newton_rel_el']:.0f}" for m in MODELS)
            + f") against the thesis's "
            "1 : 37 : 128 : 57 : 47, and the three CM rules scale as "
            f"{sw['CM full']['force_us_el'] / sw['CM 422']['force_us_el']:.2f} : "
            f"{sw['CM 522']['force_us_el'] / sw['CM 422']['force_us_el']:.2f} : 1 (thesis "
            "2.72 : 1.21 : 1). "
        )
    e = ev
    para += (
        f"At {per_eval[0]['n_elements']} elements the simplified EB call takes "
        f"{e['simplified EB']['force_us']:.0f} µs, and the per-evaluation ratios are "
        + " : ".join(f"{e[m]['force_rel']:.0f}" for m in MODELS)
        + ". Per simulated second they "
        "compress further: each Newton iteration also pays the model-independent work "
        "(assembly into the reduced sparse matrix, sparse LU of the chain, residual, "
        "constraints), the same for every model; the elastic kernels take only "
        + ", ".join(f"{kern[m]['kernel_share']:.0%}" for m in MODELS)
        + " of the CPU time per simulated second (same order)."
    )
    return "\n\n".join([EXPLANATION.rstrip(), *text, para])


def _fmt(x: float) -> str:
    if x >= 100:
        return f"{x:.0f}"
    if x >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}" if x >= 1 else f"{x:.3g}"


def to_markdown(
    per_eval: list[dict],
    per_sim: list[dict],
    sweep: dict | None = None,
    load: Sequence[float] | None = None,
    per_sim_loose: list[dict] | None = None,
    explanation: bool = True,
) -> str:
    """The docs/benchmarks.md section "Thesis Table III" from the measurements.

    Parameters
    ----------
    per_eval : rows of :func:`per_evaluation`
    per_sim : rows of :func:`per_simulated_second` (the integrator's default Newton tolerance)
    sweep : result of :func:`size_sweep`, optional
        Adds the cost-against-size table (fixed cost, µs/element, asymptotic ratios).
    load : sequence of float, optional
        1-min load averages during the run (quoted as min–max).
    per_sim_loose : rows of :func:`per_simulated_second` with a looser ``newton_tol``, optional
        Adds its columns: the cost once the Newton test is above the round-off floor.
    explanation : bool
        Append the explanation (:data:`EXPLANATION` and this run's numbers).
    """
    ev = {r["model"]: r for r in per_eval}
    sim = {r["model"]: r for r in per_sim}
    loose = {} if per_sim_loose is None else {r["model"]: r for r in per_sim_loose}
    sw = {} if sweep is None else {r["model"]: r for r in sweep["rows"]}
    e0, s0 = per_eval[0], per_sim[0]
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    ld = "" if not load else f", 1-min load average {min(load):.2f}–{max(load):.2f}"
    tol = f"newton_tol = {s0['newton_tol']:g}"
    out = [
        "## Thesis Table III on a chain of straight links",
        "",
        f"Measured {when} on 2 shared CPUs{ld}, OpenBLAS pinned to one thread, CPU time. "
        f"Per evaluation: one elastic force call, and one force + tangent call (a Newton "
        f"iteration's element work), on {e0['n_elements']} straight links in {e0['dim']}-D (the "
        f"thesis vehicle: two chains of 64 links), E = 2 GPa, 0.02 × 0.01 m, least of 5 "
        f"(per_evaluation of `benchmarks/scenes/bench_table3.py`; "
        f"`benchmarks/kernels/bench_forces.py` has more models). "
        f"Per simulated second: planar chain of {s0['n_elements']} straight links "
        f"({s0['connection']} connections, {s0['n_dof']} / {per_sim[-1]['n_dof']} DOF) pinned at "
        f"its start under gravity, HHT α = −0.05, h = {s0['step']:g} s fixed, "
        f"{s0['t_end']:g} s simulated, median of 3 (per_simulated_second), "
        f"with the integrator's work counters at {tol}"
        + ("" if not loose else f" and at newton_tol = {per_sim_loose[0]['newton_tol']:g}")
        + ". Elastic line with "
        f"{ELASTIC_LINE_POINTS} axial points as in the thesis. "
        f"Regenerate: `python benchmarks/scenes/bench_table3.py`.",
        "",
    ]
    head = (
        "| model | points x y z | force µs/el | ratio | force+tangent µs/el | ratio "
        f"| s per sim. s ({tol}) | ratio | Newton/step | tangents | halvings "
    )
    rule = "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
    if loose:
        head += (
            f"| s per sim. s (newton_tol = {per_sim_loose[0]['newton_tol']:g}) | ratio "
            "| Newton/step | halvings "
        )
        rule += "---:|---:|---:|---:|"
    out += [head + "| thesis |", rule + "---:|"]
    for name in MODELS:
        e, s = ev[name], sim[name]
        row = (
            f"| {name} | {THESIS_POINTS[name]} | {_fmt(e['force_us_el'])} "
            f"| {e['force_rel']:.1f} | {_fmt(e['newton_us_el'])} | {e['newton_rel']:.1f} "
            f"| {_fmt(s['cpu_per_sim_s'])} | {s['cpu_relative']:.1f} "
            f"| {s['newton_per_step']:.2f} | {s['tangents']} | {s['halvings']} "
        )
        if loose:
            lo = loose[name]
            row += (
                f"| {_fmt(lo['cpu_per_sim_s'])} | {lo['cpu_relative']:.1f} "
                f"| {lo['newton_per_step']:.2f} | {lo['halvings']} "
            )
        out.append(row + f"| {THESIS[name]} |")
    out += [
        "",
        "Residual round-off floor (`roundoff_floor`, relative to the force scale of the Newton "
        f"test) and highest natural frequency of the {s0['n_elements']}-link chain at rest: "
        + "; ".join(
            f"{name} {sim[name]['floor']:.1e}, {sim[name]['omega_max']:.4g} rad/s"
            for name in MODELS
        )
        + ". Share of the CPU time spent in the elastic force and tangent kernels"
        + (f" (newton_tol = {per_sim_loose[0]['newton_tol']:g} run): " if loose else ": ")
        + ", ".join(f"{m} {(loose or sim)[m]['kernel_share']:.0%}" for m in MODELS)
        + ".",
    ]
    if not all(r["success"] for r in list(per_sim) + list(per_sim_loose or [])):
        out += ["", "**Some runs did not reach t_end** (see the JSON)."]
    if sweep is not None:
        sizes = sweep["sizes"]
        out += [
            "",
            f"Cost against size ({sweep['dim']}-D, CPU µs per force call at each n; a = fixed "
            "cost per call (intercept of t = a + b·n over the 3 smallest n), b = asymptotic cost "
            "per element (slope over the 3 largest n); F+K = force + tangent call):",
            "",
            "| model | "
            + " | ".join(f"n={n}" for n in sizes)
            + " | a (µs) | b (µs/el) | b ratio | F+K a (µs) | F+K b (µs/el) | F+K b ratio "
            "| thesis |",
            "|---|" + "---:|" * (len(sizes) + 7),
        ]
        for name in MODELS:
            if name not in sw:
                continue
            r = sw[name]
            out.append(
                f"| {name} | "
                + " | ".join(_fmt(t) for t in r["force_us"])
                + f" | {_fmt(r['force_fixed_us'])} | {_fmt(r['force_us_el'])} "
                f"| {r['force_rel_el']:.1f} | {_fmt(r['newton_fixed_us'])} "
                f"| {_fmt(r['newton_us_el'])} | {r['newton_rel_el']:.1f} | {THESIS[name]} |"
            )
    if explanation:
        out += ["", _explain(per_eval, per_sim, sweep, per_sim_loose)]
    return "\n".join(out) + "\n"


def measure(
    n_eval: int = 128,
    n_sim: int = 64,
    t_end: float = 0.05,
    sizes: Sequence[int] = (10, 30, 100, 300, 1000),
    loose_tol: float | None = 1e-6,
) -> dict:
    """Run every Table III measurement; returns the keyword arguments of :func:`to_markdown`.

    ``loose_tol=None`` skips the second per-simulated-second run. Takes a few minutes.
    """
    load = [load_average()]
    ev = per_evaluation(n_eval)
    load.append(load_average())
    sw = size_sweep(sizes) if sizes else None
    load.append(load_average())
    sim = per_simulated_second(n_sim, t_end)
    load.append(load_average())
    lo = None if loose_tol is None else per_simulated_second(n_sim, t_end, newton_tol=loose_tol)
    load.append(load_average())
    return {"per_eval": ev, "per_sim": sim, "sweep": sw, "load": load, "per_sim_loose": lo}


def main(argv: Sequence[str] | None = None) -> int:
    """Measure everything and print the markdown section (``--json`` also writes the rows)."""
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--elements", type=int, default=128, help="per-evaluation chain (3-D)")
    ap.add_argument("--sim-elements", type=int, default=64, help="per-simulated-second chain")
    ap.add_argument("--t-end", type=float, default=0.05)
    ap.add_argument("--sizes", default="10,30,100,300,1000", help="size sweep ('' to skip)")
    ap.add_argument(
        "--loose-tol",
        type=float,
        default=1e-6,
        help="second per-simulated-second run at this Newton tolerance (0 to skip)",
    )
    args = ap.parse_args(argv)
    if args.quick:  # smoke size: 8 links, 4 steps, two sweep sizes
        args.elements, args.sim_elements, args.t_end, args.sizes = 8, 8, 4e-3, "4,8"
    sizes = [int(x) for x in args.sizes.split(",") if x]
    data = measure(args.elements, args.sim_elements, args.t_end, sizes, args.loose_tol or None)
    print(to_markdown(**data), end="")
    write_json(args.json, {**data, "thesis": THESIS}, "table3")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
