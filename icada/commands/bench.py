"""``icada bench SCENE [--ladder AXES] [-o report.md] [--json]``: work-precision benchmark of a
scene over a ladder of discretisations and settings (docs/benchmarks.md); drive and mechanism scenes
(samples/drives) over a short first stretch of their run (icada/bench/ladders.py)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    """Register ``bench``."""
    p = subparsers.add_parser("bench", help="error against wall time over a ladder of settings",
                              description=__doc__.splitlines()[0])
    p.add_argument("scene", help="scene .toml file")
    p.add_argument("--ladder", default=None,
                   help="comma-separated axes: elements, steps, force-model, integrator, contact "
                        "(default: every axis that applies to the scene)")
    p.add_argument("-o", "--output", default=None,
                   help="Markdown report path; the plot is written next to it as .png")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    p.add_argument("--repeats", type=int, default=3, help="timed repeats per setting (median)")


def _progress(sample) -> None:
    """One line per finished setting on a terminal (a drive ladder runs for minutes)."""
    err = "failed" if sample.error != sample.error else f"{sample.error:.2e}"
    print(f"  {sample.setting.line} {sample.setting.label}: error {err}, {sample.time:.3g} s",
          file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and write the table (stdout), report, plot and JSON."""
    from icada.bench import BenchError, plot, run_bench, to_json, to_markdown

    axes = None
    if args.ladder is not None:
        axes = [a.strip() for a in args.ladder.split(",") if a.strip()]
        if not axes:
            raise BenchError("--ladder: give at least one axis")
    if args.repeats < 1:
        raise BenchError(f"--repeats must be >= 1, got {args.repeats}")
    if args.output is not None and not Path(args.output).parent.is_dir():
        raise BenchError(f"-o {args.output}: directory {Path(args.output).parent} does not exist")
    result = run_bench(args.scene, axes, repeats=args.repeats,
                       progress=_progress if sys.stderr.isatty() else None)
    plot_name = None
    if args.output is not None:
        out = Path(args.output)
        png = plot(result, out.with_suffix(".png"))
        plot_name = png.name
        out.write_text(to_markdown(result, plot_name), encoding="utf-8")
    if args.json:
        json.dump(to_json(result), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(to_markdown(result, plot_name))
    return 0
