"""``icada export RESULT.h5 -o out.xdmf``: results (or a mesh) for ParaView.

``.xdmf`` writes a time series of every output time (``out-data.h5`` beside it; geometry =
reference, point data ``displacement`` plus the strain fields: apply *Warp By Vector* in
ParaView); ``.vtu`` / ``.vtk`` write the deformed configuration at ``--time`` (default: the last
output; ``--time`` with ``.xdmf`` is refused).
"""

from __future__ import annotations

import argparse

from icada.commands._output import check_file_output
from icada.commands._types import count_at_least, finite_float

__all__ = ["add_parser", "run"]


def add_parser(subparsers) -> None:
    """Register ``export`` on the dispatcher's subparsers."""
    p = subparsers.add_parser(
        "export", help="export a mesh or results for ParaView (XDMF/HDF5 time series, VTU)",
        description="Export every element on its own sample points (discontinuities stay visible) "
        "with displacement and strain fields for ParaView.")
    p.add_argument("file", help="results (.h5 from simulate) or mesh (.h5 from convert)")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help=".xdmf, .vtu or .vtk")
    p.add_argument("--samples", type=count_at_least(2), default=9, metavar="N",
                   help="points per element axis (>= 2)")
    p.add_argument("--fields", type=lambda s: [v for v in s.split(",") if v], metavar="A,B,...",
                   help="point fields to write (default: all strain fields, area_ratio, kappa, "
                   "disp, element)")
    p.add_argument("--surface", action="store_true",
                   help="write section surfaces (quads with fibre strains) instead of centre lines")
    p.add_argument("--time", type=finite_float, metavar="T",
                   help="output time for .vtu/.vtk (refused for .xdmf, which writes every output)")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")


def run(args: argparse.Namespace) -> int:
    """Export; prints the files written, returns 0 (IcadaError → exit 2)."""
    from icada.viz.data import load_run
    from icada.viz.export import export_run

    check_file_output(args.output, (args.file,), args.quiet)
    r = load_run(args.file)
    files = export_run(r, args.output, args.samples, args.fields, args.surface, args.time)
    if not args.quiet:
        print(f"{args.file} -> {', '.join(str(f) for f in files)} ({r.times.size} output(s), "
              f"{r.mesh.n_elements} elements)")
    return 0
