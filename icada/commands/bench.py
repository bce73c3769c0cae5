"""``icada bench SCENE [--ladder AXES] [-o report.md] [--json]``: work-precision benchmark of a
scene over a ladder of discretisations and settings (docs/benchmarks.md); drive and mechanism scenes
(samples/drives) over a short first stretch of their run (icada/bench/ladders.py)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from icada.commands._output import check_file_output
from icada.commands._types import count_at_least, key_value

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    """Register ``bench``."""
    p = subparsers.add_parser(
        "bench", help="error against wall time over a ladder of settings",
        description="Work-precision benchmark of a scene: the error against wall time over a "
        "ladder of discretisations and settings (docs/benchmarks.md). Drive and mechanism "
        "scenes (samples/drives) run over a short first stretch of their motion.")
    p.add_argument("scene", help="scene .toml file")
    p.add_argument("--ladder", default=None,
                   help="comma-separated axes: elements, steps, force-model, integrator, contact "
                        "(default: every axis that applies to the scene)")
    p.add_argument("-o", "--output", default=None,
                   help="Markdown report path; the plot is written next to it as .png")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    p.add_argument("--set", action="append", default=[], type=key_value, metavar="KEY=VALUE",
                   help="change a scene value before the ladder runs, as in icada simulate")
    p.add_argument("--repeats", type=count_at_least(1), default=3,
                   help="timed repeats per setting (median)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress lines on stderr and no table on stdout")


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
    if args.output is not None:
        out = Path(args.output)
        for path in (out, out.with_suffix(".png")):
            check_file_output(path, (args.scene,), args.quiet)
    show = sys.stderr.isatty() and not args.quiet
    result = run_bench(args.scene, axes, repeats=args.repeats,
                       progress=_progress if show else None, overrides=dict(args.set))
    plot_name = None
    if args.output is not None:
        out = Path(args.output)
        png = plot(result, out.with_suffix(".png"))
        plot_name = png.name
        out.write_text(to_markdown(result, plot_name), encoding="utf-8")
    if args.json:
        json.dump(to_json(result), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    elif not args.quiet:
        sys.stdout.write(to_markdown(result, plot_name))
    return 0
