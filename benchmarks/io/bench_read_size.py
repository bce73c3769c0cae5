"""Read and inspect time against entity count and file size; the cost of isolating the kernel.

``python benchmarks/io/bench_read_size.py [--quick] [--big] [--repeats N] [--json PATH]`` prints
three tables (issue 15):

1. *isolation*: one read of a small sample through the bare kernel in this process, through the
   forked child icada uses (``icada.io._kernel``), through a ``multiprocessing`` forkserver
   child (OpenCascade preloaded in the server) and through a fresh ``python`` subprocess; the
   overhead per read is the difference to the bare kernel (median of N, ms);
2. *entities*: read and ``analyse`` (the work of ``icada inspect``) of N cubic curves in JSON
   and STEP, N = 250 ... 2000 (4000 without ``--quick``): linear time doubles with N;
3. *file size*: a STEP file of 1 ... 50 MB (200 MB with ``--big``), each read in a fresh
   ``python``: the record checks, the whole read (checks, isolated kernel, building the model)
   (wall and CPU time of the process and its child; the imports before) and the peak memory
   of the reading process and of its kernel child (``ru_maxrss``).
   ``--sizes MB ...`` prints only this table; ``--icada DIR`` reads with another checkout's
   icada (``--icada /work/main`` for a before/after). ``--analyse N ...`` prints only the
   ``analyse`` time of N JSON curves in a fresh ``python`` (least of 2; also with ``--icada``).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from benchmarks.harness import parser, print_table  # noqa: E402
from benchmarks.harness import write_json as write_table_json  # noqa: E402
from icada.analysis import analyse  # noqa: E402
from icada.geometry import BSplineCurve  # noqa: E402
from icada.geometry.model import CadModel, Entity  # noqa: E402
from icada.io import read, write_json  # noqa: E402
from icada.io._kernel import _PRELOAD, preload, run_isolated  # noqa: E402

_HEADER = """ISO-10303-21;
HEADER;
FILE_DESCRIPTION(('icada benchmark'),'2;1');
FILE_NAME('bench','2026-01-01T00:00:00',('icada'),('icada'),'icada','icada','');
FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));
ENDSEC;
DATA;
#1 = APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',2000,#2);
#2 = APPLICATION_CONTEXT('core data for automotive mechanical design processes');
#3 = SHAPE_DEFINITION_REPRESENTATION(#4,#10);
#4 = PRODUCT_DEFINITION_SHAPE('','',#5);
#5 = PRODUCT_DEFINITION('design','',#6,#9);
#6 = PRODUCT_DEFINITION_FORMATION('','',#7);
#7 = PRODUCT('bench','bench','',(#8));
#8 = PRODUCT_CONTEXT('',#2,'mechanical');
#9 = PRODUCT_DEFINITION_CONTEXT('part definition',#2,'design');
#11 = ( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#15))
GLOBAL_UNIT_ASSIGNED_CONTEXT((#12,#13,#14)) REPRESENTATION_CONTEXT('Context #1','3D') );
#12 = ( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT($,.METRE.) );
#13 = ( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) );
#14 = ( NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT() );
#15 = UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),#12,'distance_accuracy_value','');
"""


def _curves(n: int, n_cp: int = 10, seed: int = 0) -> list[np.ndarray]:
    """Control points of `n` cubic curves, end to end along a random walk (junctions)."""
    rng = np.random.default_rng(seed)
    out, x = [], np.zeros(3)
    for _ in range(n):
        pts = x + np.cumsum(rng.normal(scale=0.1, size=(n_cp, 3)), axis=0)
        pts[0] = x
        out.append(pts)
        x = pts[-1]
    return out


def _knots(n_cp: int) -> np.ndarray:
    return np.concatenate([[0.0] * 4, np.arange(1.0, n_cp - 3), [float(n_cp - 3)] * 4])


def step_text(n: int, n_cp: int = 10) -> str:
    """A STEP AP214 file of `n` cubic B-spline curves in one curve set."""
    inner = n_cp - 4
    knots = "(" + ",".join(f"{float(i)!r}" for i in range(inner + 2)) + ")"
    mults = "(4," + "1," * inner + "4)"
    parts, members, k = [_HEADER], [], 100
    for pts in _curves(n, n_cp):
        ids = range(k + 1, k + 1 + n_cp)
        parts.extend(f"#{i} = CARTESIAN_POINT('',({p[0]!r},{p[1]!r},{p[2]!r}));\n"
                     for i, p in zip(ids, pts.tolist(), strict=True))
        parts.append(f"#{k} = B_SPLINE_CURVE_WITH_KNOTS('',3,({','.join(f'#{i}' for i in ids)})"
                     f",.UNSPECIFIED.,.F.,.F.,{mults},{knots},.UNSPECIFIED.);\n")
        t = k + n_cp + 1
        parts.append(f"#{t} = TRIMMED_CURVE('',#{k},(PARAMETER_VALUE(0.)),(PARAMETER_VALUE("
                     f"{float(inner + 1)!r})),.T.,.PARAMETER.);\n")
        members.append(t)
        k += n_cp + 2
    parts.append(f"#16 = GEOMETRIC_CURVE_SET('',({','.join(f'#{m}' for m in members)}));\n")
    parts.append("#10 = GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION('',(#16),#11);\n")
    parts.append("ENDSEC;\nEND-ISO-10303-21;\n")
    return "".join(parts)


def json_model(n: int) -> CadModel:
    ents = tuple(Entity(f"c{i}", BSplineCurve(3, _knots(p.shape[0]), p))
                 for i, p in enumerate(_curves(n)))
    return CadModel("bench.json", "json", "m", 1.0, ents)


def _median_ms(fn, repeat: int) -> float:  # type: ignore[no-untyped-def]
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def _forkserver_read(conn, path: str) -> None:  # type: ignore[no-untyped-def]
    from icada.io.step import _read_step_kernel

    conn.send(_read_step_kernel(path))
    conn.close()


def isolation_rows(repeat: int) -> list[dict]:
    """Milliseconds per read of samples/chain.step by each way of running the kernel."""
    from icada.io.step import _read_step_kernel

    path = str(ROOT / "samples" / "chain.step")
    preload()
    bare = _median_ms(lambda: _read_step_kernel(path), repeat)
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["icada.io.step", *_PRELOAD])  # OpenCascade imported once

    def forkserver() -> None:
        a, b = ctx.Pipe(False)
        p = ctx.Process(target=_forkserver_read, args=(b, path))
        p.start()
        b.close()
        a.recv()
        p.join()

    code = f"from icada.io import read; read({path!r})"
    ways = {
        "bare kernel, in-process (no isolation)": lambda: _read_step_kernel(path),
        "forked child (icada.io._kernel)": lambda: run_isolated(path, "STEP", _read_step_kernel),
        "icada.io.read (checks + forked child)": lambda: read(path),
        "multiprocessing forkserver child": forkserver,
        "fresh python subprocess": lambda: subprocess.run([sys.executable, "-c", code],
                                                          check=True, cwd=ROOT),
    }
    rows = []
    for name, fn in ways.items():
        ms = bare if name.startswith("bare") else _median_ms(fn, max(1, repeat // 3)
                                                            if "subprocess" in name else repeat)
        rows.append({"way": name, "ms_per_read": ms, "overhead_ms": ms - bare})
    return rows


def entity_rows(counts: list[int], tmp: Path) -> list[dict]:
    """Read and analyse time of N curves, JSON and STEP."""
    rows = []
    for n in counts:
        jpath, spath = tmp / f"n{n}.json", tmp / f"n{n}.step"
        write_json(json_model(n), jpath)
        spath.write_text(step_text(n))
        for fmt, path in (("json", jpath), ("step", spath)):
            t0 = time.perf_counter()
            model = read(path)
            t1 = time.perf_counter()
            analyse(model)
            t2 = time.perf_counter()
            assert len(model.entities) == n
            rows.append({"format": fmt, "curves": n, "MB": path.stat().st_size / 1e6,
                         "read_s": t1 - t0, "analyse_s": t2 - t1})
    return rows


_MEASURE = """
import json, resource, sys, time
from icada.io import read
from icada.io._kernel import preload
from icada.io._precheck import check_step
preload()  # the imports are not the read's


def cpu():
    return sum(r.ru_utime + r.ru_stime for r in map(resource.getrusage, (
        resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)))


t0 = time.perf_counter()
check_step(sys.argv[1])
t1, c1 = time.perf_counter(), cpu()
try:
    got = len(read(sys.argv[1]).entities)
except Exception as exc:  # e.g. over the kernel's time limit: say so in the table
    got = str(exc).rsplit(": ", 1)[-1][:40]
t2, c2 = time.perf_counter(), cpu()
peak = [resource.getrusage(w).ru_maxrss * 1024 / 2**30
        for w in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)]
print(json.dumps([t1 - t0, t2 - t1, c2 - c1, *peak, got]))
"""


def size_rows(sizes_mb: list[float], tmp: Path, icada_dir: Path = ROOT) -> list[dict]:
    """Record checks, whole read and peak memory (the reading process and its kernel child)
    for big STEP files, each read in a fresh ``python`` importing icada from `icada_dir`."""
    per_curve = len(step_text(10)) / 10
    rows = []
    for mb in sizes_mb:
        n = max(1, int(mb * 1e6 / per_curve))
        path = tmp / f"big{mb:g}.step"
        path.write_text(step_text(n))
        run = subprocess.run([sys.executable, "-c", _MEASURE, str(path)], check=True,
                             capture_output=True, text=True, cwd=icada_dir,
                             env={**os.environ, "PYTHONPATH": str(icada_dir)})
        checks, whole, cpu, parent, child, got = json.loads(run.stdout.splitlines()[-1])
        rows.append({"MB": path.stat().st_size / 1e6, "curves": n, "checks_s": checks,
                     "read_s": whole, "read_cpu_s": cpu, "parent_peak_GB": parent,
                     "child_peak_GB": child,
                     "entities": got})
        path.unlink()
    return rows


_ANALYSE = """
import json, sys, time
from icada.analysis import analyse
from icada.io import read
model = read(sys.argv[1])
best = [float("inf")] * 2
for _ in range(2):
    t0, c0 = time.perf_counter(), time.process_time()
    analyse(model)
    best = [min(best[0], time.perf_counter() - t0), min(best[1], time.process_time() - c0)]
print(json.dumps(best))
"""


def analyse_rows(counts: list[int], tmp: Path, icada_dir: Path = ROOT) -> list[dict]:
    """``analyse`` (the work of ``icada inspect``) of N cubic curves in JSON, in a fresh
    ``python`` importing icada from `icada_dir`: least of 2 wall and CPU times, per curve."""
    rows = []
    for n in counts:
        path = tmp / f"n{n}.json"
        write_json(json_model(n), path)
        run = subprocess.run([sys.executable, "-c", _ANALYSE, str(path)], check=True,
                             capture_output=True, text=True, cwd=icada_dir,
                             env={**os.environ, "PYTHONPATH": str(icada_dir)})
        wall, cpu = json.loads(run.stdout.splitlines()[-1])
        rows.append({"curves": n, "analyse_s": wall, "analyse_cpu_s": cpu,
                     "cpu_ms_per_curve": 1e3 * cpu / n})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = parser(__doc__, repeats=9)
    ap.add_argument("--big", action="store_true", help="add a 200 MB STEP file")
    ap.add_argument("--sizes", type=float, nargs="+", metavar="MB",
                    help="only the file-size table, for these sizes")
    ap.add_argument("--icada", type=Path, default=ROOT, metavar="DIR",
                    help="read the files with the icada of this checkout (before/after)")
    ap.add_argument("--analyse", type=int, nargs="+", metavar="N",
                    help="only analyse (inspect) of N curves, in a fresh python (with --icada)")
    args = ap.parse_args(argv)
    if args.analyse:
        with tempfile.TemporaryDirectory() as tmp:
            rows = analyse_rows(args.analyse, Path(tmp), args.icada.resolve())
        print_table(rows, [(k, k, ".3f" if isinstance(rows[0][k], float) else "")
                           for k in rows[0]], title=f"analyse against curves ({args.icada})")
        write_table_json(args.json, {"analyse": rows}, "bench_read_size")
        return 0
    if args.sizes:
        with tempfile.TemporaryDirectory() as tmp:
            rows = size_rows(args.sizes, Path(tmp), args.icada.resolve())
        print_table(rows, [(k, k, ".3f" if isinstance(rows[0][k], float) else "")
                           for k in rows[0]], title=f"STEP read against file size ({args.icada})")
        write_table_json(args.json, {"file_size": rows}, "bench_read_size")
        return 0
    counts = [250, 500, 1000, 2000] + ([] if args.quick else [4000])
    sizes = [1.0, 10.0] + ([] if args.quick else [50.0]) + ([200.0] if args.big else [])
    with tempfile.TemporaryDirectory() as tmp:
        out = {"isolation": isolation_rows(args.repeats),
               "entities": entity_rows(counts, Path(tmp)),
               "file_size": size_rows(sizes, Path(tmp))}
    for title, key in (("isolation of the kernel (samples/chain.step, ms per read)", "isolation"),
                       ("read + analyse against the number of curves", "entities"),
                       ("STEP read against file size", "file_size")):
        rows = out[key]
        print_table(rows, [(k, k, ".3f" if isinstance(rows[0][k], float) else "")
                           for k in rows[0]], title="\n" + title)
    write_table_json(args.json, out, "bench_read_size")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
