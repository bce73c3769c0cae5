"""``icada inspect FILE [--json]``: continuity report of a CAD file (docs/inspect.md)."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from collections.abc import Iterator

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register ``inspect`` on the dispatcher's subparsers."""
    p = subparsers.add_parser(
        "inspect",
        help="report continuity, kinks, junctions and flags of a CAD file",
        description="Report per-entity breakpoints and continuity, junctions between curves "
        "and flags that matter for ANCF conversion.",
    )
    p.add_argument("file", help="CAD file: .step/.stp, .iges/.igs, .brep, .3dm, .dxf or .json")
    p.add_argument(
        "--json",
        action="store_true",
        help="print exactly one JSON object (schema in docs/inspect.md)",
    )
    p.add_argument("-q", "--quiet", action="store_true",
                   help="print nothing: the exit code says whether the file reads (0) or not (2)")


def run(args: argparse.Namespace) -> int:
    """Read, analyse and print; returns 0. Read errors propagate as IcadaError (exit code 2)."""
    # Imported here so that `icada --help` stays fast (the readers pull in OpenCascade lazily).
    from icada.analysis import analyse, format_table
    from icada.io import read

    with _quiet_stdout():
        model = read(args.file)
    report = analyse(model)
    if args.json:
        json.dump(report.to_json(), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    elif not args.quiet:
        print(format_table(report))
    return 0


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Send file descriptor 1 to the null device while the CAD kernel runs.

    OpenCascade's readers print progress ("Total number of loaded entities ...") from C++ straight
    to fd 1, which would corrupt the single JSON object of ``--json``; Python-level redirection
    cannot catch that.
    """
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (embedded interpreter): nothing to protect
        yield
        return
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
