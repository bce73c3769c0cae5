"""Run every benchmark and regenerate docs/benchmarks.md.

1. ``icada bench`` ladders of every sample and verification scene (work-precision tables, plots in
   ``--out``), the fastest setting per error level and the recommended default;
2. thesis Table III (:func:`benchmarks.scenes.bench_table3.measure`): per force evaluation, force
   + tangent, cost against size and per simulated second with Newton counters, next to
   1 : 37 : 128 : 57 : 47;
3. every script ``benchmarks/{kernels,scenes,io,tools}/bench_*.py`` in a subprocess with
   ``--json OUT/<folder>.<script>.json`` (its table in ``OUT/<folder>.<script>.txt``), listed in a
   table of the document with its status and time;
4. the Exudyn peers table, if ``benchmarks/peers/results.json`` exists (``python
   benchmarks/peers/run_peers.py`` writes it; Exudyn is installed only for that). The hard cases
   (``benchmarks/hard/run_hard.py``) write docs/stability.md themselves.

``--quick`` is the smoke run that checks everything still works in a few minutes: one small
scene's ladder, Table III on 8 links, every script with ``--quick``; its document goes to
``OUT/benchmarks.md`` unless ``--doc`` says otherwise (the numbers are not measurements).

Usage::

    python benchmarks/run_all.py [--quick] [--out bench-out] [--scenes a.toml b.toml]
        [--repeats 3] [--no-table3] [--no-scripts] [--only kernels,io] [--doc docs/benchmarks.md]
        [--json all.json]
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root

from benchmarks.harness import ROOT, parser  # noqa: E402

HERE = ROOT / "benchmarks"
#: Folders of benchmark scripts, by purpose (docs/architecture.md, "Benchmarks").
FOLDERS = ("kernels", "scenes", "io", "tools")
#: Rendered into the document by :func:`main` itself rather than run as a script.
IN_DOCUMENT = ("scenes/bench_table3.py",)
#: A quick script that runs longer than this (s) is stopped and reported as failed.
QUICK_TIMEOUT = 900


def _scenes(quick: bool) -> list[Path]:
    if quick:
        return [ROOT / "samples" / "verification" / "cantilever_small.toml"]
    # The drive ladders dominate the run (icada/bench/ladders.py benchmarks their first 0.06-0.4 s).
    # Wall times measured on the shared 2 cores: t_junction 1 min, chain_swing 4 min and
    # belt_drive_planar 11 min (load average 7-8), belt_drive_c1 / belt_drive_c0c1 / chain_drive
    # 6-7 min each (load 5; 16-19 min at load 8); the others under a minute.
    return (
        sorted((ROOT / "samples" / "verification").glob("*.toml"))
        + sorted((ROOT / "samples" / "sweeps").glob("*.toml"))
        + [ROOT / "samples" / "chain_swing.toml"]
        + sorted((ROOT / "samples" / "drives").glob("*.toml"))
        # the half tracked vehicle: 0.2 s of its settle, about 5 min (docs/vehicle.md §4.5)
        + [ROOT / "samples" / "vehicle" / "half_vehicle.toml"]
    )


def scripts(only: list[str] | None = None) -> list[Path]:
    """The benchmark scripts run by :func:`run_scripts`, folder by folder."""
    out = []
    for folder in only or FOLDERS:
        for path in sorted((HERE / folder).glob("bench_*.py")):
            if f"{folder}/{path.name}" not in IN_DOCUMENT:
                out.append(path)
    return out


def _purpose(path: Path) -> str:
    """First line of a script's docstring (without importing it)."""
    import ast

    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return doc.strip().splitlines()[0].rstrip(".") if doc.strip() else ""


def run_scripts(paths: list[Path], out: Path, quick: bool) -> list[dict]:
    """Run each script in a fresh interpreter; one row per script (status, seconds, files)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    rows = []
    for path in paths:
        name = f"{path.parent.name}.{path.stem}"
        cmd = [sys.executable, str(path), "--json", str(out / f"{name}.json")]
        cmd += ["--quick"] if quick else []
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, env=env,
                                  timeout=QUICK_TIMEOUT if quick else None)
            rc, text = proc.returncode, proc.stdout + proc.stderr
        except subprocess.TimeoutExpired as exc:
            rc, text = "timeout", f"{exc}"
        wall = time.perf_counter() - t0
        (out / f"{name}.txt").write_text(text, encoding="utf-8")
        last = text.strip().splitlines()[-1] if rc and text.strip() else ""
        rows.append({"script": str(path.relative_to(ROOT)), "purpose": _purpose(path),
                     "ok": rc == 0, "seconds": wall, "output": f"{name}.txt", "error": last})
        print(f"{rows[-1]['script']:48s} {'ok' if rc == 0 else 'FAILED'} {wall:7.1f} s", flush=True)
    return rows


def _scripts_md(rows: list[dict], quick: bool) -> str:
    lines = [
        "## Benchmark scripts",
        "",
        "Each script prints its own table and writes JSON (`--json PATH`); run here"
        + (" with `--quick` (smoke sizes, not measurements)" if quick else "")
        + ", outputs in the `--out` directory.",
        "",
        "| script | what | status | wall [s] |",
        "|---|---|---|---:|",
    ]
    for r in rows:
        status = "ok" if r["ok"] else f"failed: {r['error'][:80]}"
        lines.append(f"| `{r['script']}` | {r['purpose']} | {status} | {r['seconds']:.1f} |")
    return "\n".join(lines) + "\n"


def _peers_md() -> str:
    path = HERE / "peers" / "results.json"
    if not path.exists():
        return (
            "## Peers\n\nNo `benchmarks/peers/results.json` yet "
            "(run benchmarks/peers/run_peers.py).\n"
        )
    spec = importlib.util.spec_from_file_location("run_peers", HERE / "peers" / "run_peers.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.to_markdown(json.loads(path.read_text()))


def _summary_md(results: list[dict]) -> str:
    from icada.bench import recommend
    from icada.bench.report import LEVELS, fastest

    lines = [
        "## Summary: recommended defaults",
        "",
        "| scene | target error | recommended | time [s] | error | reference |",
        "|---|---:|---|---:|---:|---|",
    ]
    for r in results:
        best = recommend(r)
        rec = (
            "none (all failed)"
            if best is None
            else (
                f"{best.setting.line} {best.setting.label}"
                + (" (target not reached: the most accurate)" if best.error > r["target"] else "")
                + f" | {best.time:.3g} | {best.error:.2e}"
            )
        )
        lines.append(
            f"| {r['scene']} | {r['target']:g} | {rec}"
            + (" | |" if best is None else "")
            + f" | {r['reference']['kind']} |"
        )
    lines += [
        "",
        "Fastest setting per error level (— : no setting reached it):",
        "",
        "| scene | " + " | ".join(f"≤ {lv:g}" for lv in LEVELS) + " |",
        "|---|" + "---|" * len(LEVELS),
    ]
    for r in results:
        cells = []
        for lv in LEVELS:
            s = fastest(r["samples"], lv)
            cells.append(
                "—" if s is None else f"{s.setting.line} {s.setting.label} ({s.time:.2g} s)"
            )
        lines.append(f"| {r['scene']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


HEADER = """# Benchmarks

Generated by `python benchmarks/run_all.py{mode}` ({date}, {machine}); do not edit by hand.
Timings are wall times on a shared 2-core machine with other jobs running, so ratios are more
reliable than absolute numbers. Each scene is run by `icada bench SCENE` over the ladder of
`icada/bench/ladders.py`; the error is the largest norm of the reference probe's deviation divided
by the reference's size (at least the length for position probes), against an analytic solution
where `icada/bench/references.py` has one, else against a finer run. A setting "reaches" an error
level when its error is at or below it; failed runs keep their message in the tables.

Command: `icada bench SCENE [--ladder elements,steps,force-model,integrator] [-o report.md]
[--json] [--repeats N]` (the Markdown report gets a work-precision plot, error against wall time,
log–log, one line per setting, next to it as PNG). The recommended default per scene is the
fastest setting that reaches the scene's target error: what `icada simulate` could pick when the
user does not choose. Long scenes are benchmarked over a shorter stretch (`t_end` of the ladder).
Drive and mechanism scenes (`samples/drives/`) are benchmarked over their first 0.06–0.4 s with
one timed run per setting (a 3-D drive rung takes tens of seconds); the others take the median
of `--repeats`.

"""



def _ladders(paths: list[Path], out: Path, repeats: int) -> tuple[list[dict], list[str]]:
    """``icada bench`` of every scene: results and the per-scene Markdown sections."""
    from icada.bench import plot, run_bench, to_markdown

    results, sections = [], []
    for path in paths:
        t0 = time.perf_counter()
        r = run_bench(
            path,
            repeats=1 if "drives" in path.parts else repeats,
            progress=lambda s: print(
                f"  {s.setting.line:28s} {s.setting.label:16s} {s.error:10.3e} {s.time:8.3f} s",
                flush=True,
            ),
        )
        png = plot(r, out / f"{r['scene']}.png")
        (out / f"{r['scene']}.md").write_text(to_markdown(r, png.name))
        print(
            f"{r['scene']}: {len(r['samples'])} runs, {time.perf_counter() - t0:.1f} s", flush=True
        )
        results.append(r)
        sections.append(to_markdown(r).replace("## ", "### ", 1))
    return results, sections


def _table3_md(quick: bool) -> str:
    from benchmarks.scenes.bench_table3 import measure, to_markdown

    if quick:
        return to_markdown(**measure(n_eval=8, n_sim=8, t_end=4e-3, sizes=(4, 8)))
    return to_markdown(**measure())


def main(argv=None) -> int:
    ap = parser(__doc__, repeats=3)
    ap.add_argument("--out", default="bench-out", help="directory for reports, plots, JSON")
    ap.add_argument("--scenes", nargs="*", default=None)
    ap.add_argument("--no-table3", action="store_true")
    ap.add_argument("--no-scripts", action="store_true")
    ap.add_argument("--only", default=None, help="script folders to run, e.g. kernels,io")
    ap.add_argument("--doc", default=None, help="document to write (default docs/benchmarks.md; "
                    "--quick: OUT/benchmarks.md)")
    args = ap.parse_args(argv)
    from icada.bench import to_json

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [Path(p) for p in args.scenes] if args.scenes is not None else _scenes(args.quick)
    results, sections = _ladders(paths, out, 1 if args.quick else args.repeats)
    doc = [
        HEADER.format(
            mode=" --quick" if args.quick else "",
            date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            machine=f"{sys.platform}, Python {sys.version.split()[0]}",
        ),
        _summary_md(results),
    ]
    if not args.no_table3:
        doc.append(_table3_md(args.quick))
    if not args.no_scripts:
        only = args.only.split(",") if args.only else None
        doc.append(_scripts_md(run_scripts(scripts(only), out, args.quick), args.quick))
    doc.append(_peers_md())
    doc.append("## Work-precision tables per scene\n\n" + "\n".join(sections))
    target = Path(args.doc) if args.doc else (
        out / "benchmarks.md" if args.quick else ROOT / "docs" / "benchmarks.md")
    target.write_text("\n".join(doc), encoding="utf-8")
    if args.json:
        Path(args.json).write_text(json.dumps([to_json(r) for r in results], indent=1))
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
