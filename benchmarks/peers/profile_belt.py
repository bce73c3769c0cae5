"""Where icada's time goes on the peer belt drive (docs/benchmarks.md, "Belt drive now").

Three views of ``belt_drive.icada_belt(n, h)`` (full Newton, as the peer rows run it), in process
CPU seconds after one warm-up run:

* default: the least of ``--repeats`` plain runs and the split of the fastest wrapped run into
  compiled (numba) calls, LAPACK getrf/getrs and the interpreted rest (the timers of
  benchmarks/kernels/bench_step_split.py);
* ``--cprofile``: the functions with the largest cumulative time (cProfile on the process-CPU
  clock; it inflates small Python calls, so read shares, not absolute times);
* ``--contact-pair REV``: what the two contact evaluations of one Newton iteration cost (the
  residual's, then the tangent's with the Jacobian at the same state, two states alternated), the
  belt contact module of git revision ``REV`` against the working tree's, interleaved, on the
  drive scenes ``belt_drive_cable`` and ``belt_drive_planar``; the results are checked equal to
  the last bit first (the mesh Jacobian blocks to 1e-13 of their largest entry: they were summed
  by BLAS before the compiled scatter).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/peers/profile_belt.py [--n 16] [--h 1e-3]
        [--repeats 2] [--cprofile] [--contact-pair REV]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))  # the repository root
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[0] / "kernels"))

import numpy as np  # noqa: E402

from benchmarks.harness import cpu_per_call_interleaved, load_average, single_blas_thread  # noqa: E402


def split(n: int, h: float, repeats: int) -> None:
    """Plain CPU time and the compiled / LAPACK / Python split of one belt run."""
    import bench_step_split as bs
    from belt_drive import icada_belt

    inner = bs._inner_cost()
    best, wrapped = float("inf"), None
    for _ in range(repeats):
        r, cpu = icada_belt(n, h)
        best = min(best, cpu)
        with bs._Split() as sp:
            _, cpu_w = icada_belt(n, h)
        if wrapped is None or cpu_w < wrapped[0]:
            wrapped = (cpu_w, dict(sp.acc), dict(sp.calls))
    c = r["counters"]
    print(f"n={n} h={h:g}: {best:.3f} s CPU, {c['steps']} steps, {c['n_newton']} Newton "
          f"iterations, {c['nfev']} residuals: {best / c['n_newton'] * 1e6:.0f} µs per iteration")
    _, acc, calls = wrapped
    shares = {k: 100 * (acc[k] - calls[k] * inner) / best for k in ("kernels", "lapack")}
    print(f"compiled {shares['kernels']:.0f} %, LAPACK {shares['lapack']:.0f} %, "
          f"Python {100 - sum(shares.values()):.0f} %")


def profile(n: int, h: float) -> None:
    """cProfile of one belt run on the process-CPU clock (top 45 by cumulative time)."""
    import cProfile
    import pstats
    import time

    from belt_drive import icada_belt

    pr = cProfile.Profile(time.process_time)
    pr.enable()
    icada_belt(n, h)
    pr.disable()
    pstats.Stats(pr).sort_stats("cumulative").print_stats(45)


def _iteration(contact, t, states, om, cen):
    """One Newton iteration's contact evaluations, alternating between ``states``."""
    k = [0]

    def f():
        e, ed = states[k[0] % 2]
        k[0] += 1
        return (contact.evaluate(t, e, ed, om, centres=cen),
                contact.evaluate(t, e, ed, om, jacobian=True, centres=cen))

    return f


def contact_pair(rev: str) -> None:
    """Residual + tangent contact evaluations per Newton iteration, ``rev`` against the tree."""
    import bench_contact as bc

    from solver.contact import BeltContact

    for name in ("belt_drive_cable", "belt_drive_planar"):
        system, (t, q, v) = bc._state(name, 0.05)
        x, xd = system.expand(t, q, v)
        view = system.view
        contact = next(c for c in system.contacts if isinstance(c, BeltContact))
        e, edot = view.mesh_state(t, x, xd)
        om, cen = contact.omegas(view, t, x, xd), contact.centres(view, t, x, xd)
        old = bc._rebind(contact, bc._old_contact(rev).BeltContact)
        old._last = None
        states = [(e, edot), (e * (1.0 + 1e-12), edot)]
        f_old = _iteration(old, t, states, om, cen)
        f_new = _iteration(contact, t, states, om, cen)
        for a, b in zip(f_old(), f_new(), strict=True):
            for key in ("Q", "torque", "wheel_force", "pressure", "dtau_de", "dQ_domega"):
                x, y = getattr(a, key), getattr(b, key)
                assert (x is None and y is None) or np.array_equal(x, y), key
            if a.dQ_de is not None:  # the element blocks: summed by a BLAS matmul before 28fdb8b
                for x, y in ((a.dQ_de, b.dQ_de), (a.dQ_dedot, b.dQ_dedot)):
                    x, y = x.toarray(), y.toarray()
                    assert np.abs(x - y).max() <= 1e-13 * np.abs(x).max(), "dQ_de"
        t_old, t_new = cpu_per_call_interleaved([f_old, f_new], 7, 0.2, reduce=np.median)
        print(f"{name}: {t_old * 1e6:.0f} -> {t_new * 1e6:.0f} µs per iteration (median CPU)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=16)
    ap.add_argument("--h", type=float, default=1e-3)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--cprofile", action="store_true")
    ap.add_argument("--contact-pair", metavar="REV")
    args = ap.parse_args(argv)
    os.environ["ICADA_BENCH_CLOCK"] = "cpu"  # read by harness.solve_seconds
    load0 = load_average()
    with single_blas_thread():
        if args.contact_pair:
            contact_pair(args.contact_pair)
        else:
            from belt_drive import icada_belt

            icada_belt(args.n, 2e-3)  # warm-up: load every compiled function
            profile(args.n, args.h) if args.cprofile else split(args.n, args.h, args.repeats)
    print(f"1-min load average {load0:.2f} → {load_average():.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
