"""``icada sweep SCENE --vary KEY=VALUES [...]``: a design study on Dask (docs/sweeps.md)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from icada.commands._types import count_at_least

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    """Register ``sweep`` on the dispatcher's subparsers."""
    p = subparsers.add_parser(
        "sweep",
        help="run a parameter study of a scene (one simulation per point, in parallel on Dask)",
        description="Vary scene keys (dotted paths such as material.E) over lists or ranges, run "
        "every point on a local Dask cluster or a running scheduler, and collect a study table "
        "(study.csv, study.h5) in the study directory. Runs already complete are skipped.",
    )
    p.add_argument("scene", help="scene TOML file (docs/scenes.md)")
    p.add_argument(
        "--vary", action="append", required=True, metavar="KEY=VALUES",
        help="a key and its values: a,b,c | START:STOP:NUM | log:START:STOP:NUM (repeatable)",
    )
    design = p.add_mutually_exclusive_group()
    design.add_argument("--grid", dest="mode", action="store_const", const="grid",
                        help="every combination of the values (default)")
    design.add_argument("--zip", dest="mode", action="store_const", const="zip",
                        help="the i-th values of every key together (equal lengths)")
    design.add_argument("--lhs", dest="samples", type=count_at_least(1), metavar="N",
                        help="N Latin-hypercube points over START:STOP / log:START:STOP ranges")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="fixed",
                   help="set a scene key in every run, e.g. output.t_end=0.2 (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="seed of --lhs (default 0)")
    p.add_argument(
        "--stat", action="append", dest="stats", metavar="[PROBE[.J]:]STAT",
        help="probe statistics in the table: end, min, max, absmax, mean (default: end of every "
        "probe; repeatable)",
    )
    p.add_argument(
        "--scheduler", default="local", metavar="local|serial|ADDRESS",
        help="local: a Dask cluster with one worker per core (default); serial: in this process; "
        "or a scheduler address such as tcp://host:8786",
    )
    p.add_argument("--workers", type=count_at_least(1), default=None, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    p.add_argument("-o", "--output", default=None, metavar="STUDY_DIR",
                   help="study directory (default: <scene name>-study)")
    p.add_argument("--json", action="store_true",
                   help="print exactly one JSON object: counts and the table rows")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress lines on stderr and no summary on stdout")


def _print_progress(p) -> None:
    print(f"icada sweep: {p.line()}", file=sys.stderr, flush=True)


def _json_value(v):
    v = v.item() if hasattr(v, "item") else v
    return None if isinstance(v, float) and not math.isfinite(v) else v


def run(args: argparse.Namespace) -> int:
    """Plan and run the study, print a summary (or JSON); returns 0, or 1 if any run failed."""
    from icada.sweep.api import run_study
    from icada.sweep.params import SweepError, parse_vary
    from icada.sweep.study import plan
    from icada.sweep.table import TABLE_CSV

    mode = "samples" if args.samples is not None else (args.mode or "grid")
    fixed = {}
    for text in args.fixed:
        p = parse_vary(text)
        if len(p.values) != 1:
            raise SweepError(f"--set {text!r}: give exactly one value")
        fixed[p.key] = p.values[0]
    if args.output is not None:
        out = Path(args.output)
        if out.exists() and not out.is_dir():
            raise SweepError(f"-o {out}: exists and is not a directory; the study writes a folder")
    study = plan(args.scene, args.vary, mode, args.samples, args.seed, args.output, fixed)
    table, prog = run_study(study, tuple(args.stats or ("end",)), args.scheduler, args.workers,
                            None if args.json or args.quiet else _print_progress)
    if args.json:
        rows = [{n: _json_value(rec[n]) for n in table.dtype.names} for rec in table]
        print(json.dumps({"study": str(study.directory), "runs": prog.total,
                          "failed": prog.failed, "reused": prog.reused,
                          "executed": prog.executed, "table": rows}))
    elif not args.quiet:
        print(f"{prog.total} runs: {prog.total - prog.failed} complete, {prog.failed} failed, "
              f"{prog.reused} reused, {prog.executed} executed in {prog.elapsed:.1f} s; "
              f"table {study.directory / TABLE_CSV}")
        for rec in table[table["status"] == "failed"]:
            print(f"  run {rec['run']} ({rec['id']}): {rec['error']}")
    return 1 if prog.failed else 0
