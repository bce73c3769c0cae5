"""``icada inspect FILE [--json]``: continuity report of a CAD file (docs/inspect.md)."""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    """Register ``inspect`` on the dispatcher's subparsers."""
    p = subparsers.add_parser(
        "inspect",
        help="report continuity, kinks, junctions and flags of a CAD file",
        description="Report per-entity breakpoints and continuity, junctions between curves and flags "
        "that matter for ANCF conversion.",
    )
    p.add_argument("file", help="CAD file: .step/.stp, .iges/.igs, .brep, .3dm, .dxf or .json")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object (schema in docs/inspect.md)")


def run(args: argparse.Namespace) -> int:
    """Read, analyse and print; returns 0. Read errors propagate as IcadaError (exit code 2)."""
    # Imported here so that `icada --help` stays fast (the readers pull in OpenCascade lazily).
    from icada.analysis import analyse, format_table
    from icada.io import read

    report = analyse(read(args.file))
    if args.json:
        json.dump(report.to_json(), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(format_table(report))
    return 0
