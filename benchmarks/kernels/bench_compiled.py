"""Compiled (numba) element kernels against the numpy kernels they replaced; cold and warm start.

Part 1 — µs per call (least CPU time of 5 batches, one BLAS thread) of ``forces``, ``tangent``
and, for damped models, the fused ``tangents(e, ė)`` and ``damping_forces``, for every element/model
pair the scenes use at 8, 64 and 512 elements: the numpy kernels (the frozen oracle copies in
``tests/solver/forces_oracle``) next to the production compiled kernels, with the speed-up and the
largest difference relative to the largest entry (must stay at round-off, ≤ 1e-12).

Part 2 — start-up cost of the compiled kernels, each in a fresh subprocess:

* ``cold``: an empty ``NUMBA_CACHE_DIR``, so every kernel the command calls is compiled;
* ``warm``: the same cache directory again (machine code loaded from disk);

for (a) the README main command's simulation (``icada simulate samples/chain_swing.toml``, planar
cable-eb), timing the first call of each kernel it uses inside the run (the compile or cache-load
cost itself) and the whole command; (b) every kernel of every pair (what a test run compiles once).
CPU seconds of the child process are reported next to wall seconds (the machine is shared).

Usage::

    OPENBLAS_NUM_THREADS=1 python benchmarks/kernels/bench_compiled.py [--quick] [--json PATH]
        [--skip-kernels] [--skip-start]
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # the harness, and the oracle copies in the test tree
    sys.path.insert(0, str(ROOT))

from benchmarks.harness import cpu_per_call, parser, single_blas_thread, write_json  # noqa: E402

SIZES = (8, 64, 512)


def pairs():
    """``(name, element class, production class, oracle class, kwargs)`` of every pair used."""
    import tests.solver.forces_oracle as oracle
    from solver.elements import Beam2D, Beam3D, Cable2D, Cable3D
    from solver.forces import CableEB, Continuum, ElasticLine, NeoHookean, SimplifiedEB

    nh = {"law": "neo-hookean"}
    return [
        ("cable2d cable-eb", Cable2D, CableEB, oracle.CableEB, {}),
        ("cable2d cable-eb damped", Cable2D, CableEB, oracle.CableEB, {"damping": (5e4, 1e3)}),
        ("cable3d cable-eb", Cable3D, CableEB, oracle.CableEB, {}),
        ("cable2d simplified-eb", Cable2D, SimplifiedEB, oracle.SimplifiedEB, {}),
        ("cable3d simplified-eb", Cable3D, SimplifiedEB, oracle.SimplifiedEB, {}),
        ("beam2d continuum full", Beam2D, Continuum, oracle.Continuum, {}),
        ("beam2d continuum poisson", Beam2D, Continuum, oracle.Continuum, {"poisson_fix": True}),
        ("beam3d continuum full", Beam3D, Continuum, oracle.Continuum, {}),
        ("beam3d continuum 522", Beam3D, Continuum, oracle.Continuum, {"rule": "522"}),
        ("beam3d continuum 422", Beam3D, Continuum, oracle.Continuum, {"rule": "422"}),
        ("beam3d continuum poisson", Beam3D, Continuum, oracle.Continuum, {"poisson_fix": True}),
        ("beam3d continuum damped", Beam3D, Continuum, oracle.Continuum,
         {"damping": (1e-4 * 2e9, 5e-5 * 2e9)}),
        ("beam2d elastic-line", Beam2D, ElasticLine, oracle.ElasticLine, {}),
        ("beam3d elastic-line", Beam3D, ElasticLine, oracle.ElasticLine, {}),
        ("beam3d neo-hookean", Beam3D, NeoHookean, oracle.Continuum, nh),
        ("beam3d neo-hookean damped", Beam3D, NeoHookean, oracle.Continuum,
         {**nh, "damping": (2e3, 1e3)}),
    ]


def _case(El, model, ref_model, kw, n):
    """Both implementations on a perturbed straight chain of ``n`` elements: (new, old, e, ė)."""
    from benchmarks.scenes.bench_table3 import perturbed
    from solver.elements import Section
    from solver.forces import Material
    from solver.mesh import Mesh

    sec, mat = Section.rectangle(0.02, 0.01), Material(E=2e9, nu=0.3)
    el = El(section=sec)
    mesh = Mesh.straight(el, 1.0, n)
    e0 = mesh.element_coordinates()
    new_kw = {k: v for k, v in kw.items() if not (k == "law" and model.__name__ == "NeoHookean")}
    new = model(el, mesh.sizes, e0, mat, sec, **new_kw)
    old = ref_model(el, mesh.sizes, e0, mat, sec, **kw)
    e = perturbed(e0, el, mesh.sizes)
    ed = np.random.default_rng(n).normal(size=e0.shape)
    return new, old, e, ed


def _calls(m, e, ed, damped):
    calls = {"forces": lambda: m.forces(e), "tangent": lambda: m.tangent(e)}
    if damped:
        calls["damping_forces"] = lambda: m.damping_forces(e, ed)
        calls["tangents"] = lambda: m.tangents(e, ed)
    return calls


def _rel(a, b):
    a = a if isinstance(a, tuple) else (a,)
    b = b if isinstance(b, tuple) else (b,)
    return max(float(np.abs(x - y).max() / np.abs(y).max()) for x, y in zip(a, b, strict=True))


def kernel_rows(sizes, min_time):
    """Part 1 rows (one per pair, size and call)."""
    rows = []
    for name, El, model, ref_model, kw in pairs():
        for n in sizes:
            new, old, e, ed = _case(El, model, ref_model, kw, n)
            damped = "damping" in kw
            for call, fn in _calls(new, e, ed, damped).items():
                ref_fn = _calls(old, e, ed, damped)[call]
                t_new = cpu_per_call(fn, repeats=5, min_time=min_time) * 1e6
                t_old = cpu_per_call(ref_fn, repeats=5, min_time=min_time) * 1e6
                row = {"pair": name, "n_el": n, "call": call, "numpy_us": t_old,
                       "compiled_us": t_new, "speedup": t_old / t_new,
                       "rel_diff": _rel(fn(), ref_fn())}
                rows.append(row)
                print(f"{name:28s} {n:4d} {call:15s} {t_old:10.1f} {t_new:10.1f} "
                      f"{row['speedup']:7.1f} {row['rel_diff']:9.1e}", flush=True)
    return rows


_PROBE = r"""
import json, sys, time
t0, c0 = time.perf_counter(), time.process_time()
from icada.scenes import load_scene
from icada.scenes.builder import build
b = build(load_scene(sys.argv[1]))
t1, c1 = time.perf_counter(), time.process_time()
m = b.model
el = m.elastic
ee = (m._gather(b.q0) + m._b_el).reshape(m.dof_map.shape)
first = {}
for name, fn in (("forces", el.forces), ("tangent", el.tangent), ("energy", el.energy)):
    t, c = time.perf_counter(), time.process_time()
    fn(ee)
    first[name] = [time.perf_counter() - t, time.process_time() - c]
print(json.dumps({"build": [t1 - t0, c1 - c0], "first_calls": first}))
"""

_ALL = r"""
import importlib.util, json, sys, time
spec = importlib.util.spec_from_file_location("bench_compiled", sys.argv[1])
bc = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bc)
_calls, _case, pairs = bc._calls, bc._case, bc.pairs
t, c = time.perf_counter(), time.process_time()
for name, El, model, ref_model, kw in pairs():
    new, _, e, ed = _case(El, model, ref_model, kw, 2)
    for fn in _calls(new, e, ed, hasattr(new, "tangents")).values():
        fn()
    new.energy(e)
print(json.dumps({"all_kernels": [time.perf_counter() - t, time.process_time() - c]}))
"""


def _child(args, cache):
    """Run ``python args`` with ``NUMBA_CACHE_DIR=cache``: (parsed last stdout line or None,
    wall s, child CPU s)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT),
           "OPENBLAS_NUM_THREADS": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    out = subprocess.run([sys.executable, *args], env=env, cwd=ROOT, capture_output=True,
                         text=True, check=False)
    if out.returncode:
        raise RuntimeError(f"child failed: {out.stderr.strip().splitlines()[-1:]}")
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    lines = out.stdout.strip().splitlines()
    parsed = json.loads(lines[-1]) if lines and lines[-1].startswith("{") else None
    return parsed, wall, cpu


def start_rows():
    """Part 2: cold and warm start of the README simulation and of all kernels."""
    scene = str(ROOT / "samples" / "chain_swing.toml")
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "numba"
        out = Path(tmp) / "chain_swing.h5"
        for state in ("cold", "warm"):  # the cold run fills the cache the warm run reads
            probe, wall, cpu = _child(["-c", _PROBE, scene], cache)
            rows[f"probe_{state}"] = {**probe, "wall": wall, "cpu": cpu}
            cmd = ["-c", "import sys; from icada.cli import main; sys.exit(main(sys.argv[1:]))",
                   "simulate", scene, "-o", str(out)]
            _, wall2, cpu2 = _child(cmd, Path(tmp) / "numba-sim")
            rows[f"simulate_{state}"] = {"wall": wall2, "cpu": cpu2}
        cache_all = Path(tmp) / "numba-all"
        for state in ("cold", "warm"):
            res, wall, cpu = _child(["-c", _ALL, str(Path(__file__).resolve())], cache_all)
            rows[f"all_{state}"] = {**res, "wall": wall, "cpu": cpu}
    return rows


def print_start(rows):
    print("\nstart-up (fresh subprocess each; s wall / s CPU)")
    for state in ("cold", "warm"):
        p = rows[f"probe_{state}"]
        first = sum(v[0] for v in p["first_calls"].values())
        first_cpu = sum(v[1] for v in p["first_calls"].values())
        calls = ", ".join(f"{k} {v[0]:.2f}" for k, v in p["first_calls"].items())
        print(f"  README scene, first kernel calls {state:4s}: {first:6.2f} / {first_cpu:6.2f} "
              f"({calls})")
    for state in ("cold", "warm"):
        s = rows[f"simulate_{state}"]
        print(f"  icada simulate samples/chain_swing.toml {state:4s}: {s['wall']:6.2f} / "
              f"{s['cpu']:6.2f}")
    cold, warm = rows["simulate_cold"], rows["simulate_warm"]
    print(f"  cold − warm (compilation the README command pays once): "
          f"{cold['wall'] - warm['wall']:.2f} / {cold['cpu'] - warm['cpu']:.2f}")
    for state in ("cold", "warm"):
        a = rows[f"all_{state}"]
        print(f"  every kernel of every pair, first calls {state:4s}: {a['all_kernels'][0]:6.2f} / "
              f"{a['all_kernels'][1]:6.2f}")


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=None)
    ap.add_argument("--skip-kernels", action="store_true")
    ap.add_argument("--skip-start", action="store_true")
    args = ap.parse_args(argv)
    result = {"cpus": os.cpu_count()}
    with single_blas_thread():
        if not args.skip_kernels:
            print(f"{'pair':28s} {'n_el':>4s} {'call':15s} {'numpy µs':>10s} {'numba µs':>10s} "
                  f"{'speedup':>7s} {'rel diff':>9s}")
            sizes = SIZES[:2] if args.quick else SIZES
            result["kernels"] = kernel_rows(sizes, 0.02 if args.quick else 0.05)
    if not args.skip_start:
        result["start"] = start_rows()
        print_start(result["start"])
    write_json(args.json, result, "bench_compiled")
    return 0


if __name__ == "__main__":
    sys.exit(main())
