"""``icada convert FILE -o MESH.h5 [...]``: CAD curves -> ANCF mesh (docs/conversion.md)."""

from __future__ import annotations

import argparse
import json
import sys

from icada.commands._output import MESH, check_output
from icada.commands._types import positive_float

__all__ = ["add_parser", "run"]

_ELEMENTS = ("auto", "cable2d", "cable3d", "beam2d", "beam3d", "plate", "fullplate", "cubiclinear")
_JOINTS = ("structural", "pin", "error")


def add_parser(subparsers) -> None:
    """Register ``convert`` on the dispatcher's subparsers."""
    p = subparsers.add_parser(
        "convert",
        help="convert the B-spline/NURBS curves and surfaces of a CAD file to an ANCF mesh (HDF5)",
        description="Convert CAD curves and surfaces to an ANCF mesh by linear transformation "
        "(exact for cubic and lower-degree B-splines, within --tol for NURBS and higher degrees) "
        "and write it to HDF5.",
    )
    p.add_argument("file", help="CAD file: .step/.stp, .iges/.igs, .brep, .3dm, .dxf or .json")
    p.add_argument(
        "-o", "--output", required=True, metavar="MESH.h5", help="mesh file to write (atomic)"
    )
    p.add_argument(
        "--element",
        default="auto",
        choices=_ELEMENTS,
        help="element type (auto: fewest coordinates that represent the geometry)",
    )
    p.add_argument(
        "--tol",
        type=positive_float("metres"),
        default=None,
        metavar="T",
        help="geometric tolerance in metres for NURBS and degree > 3 curves and surfaces",
    )
    p.add_argument(
        "--kinks",
        default="structural",
        choices=_JOINTS,
        help="joint model at C0 kinks of curves and creases of surfaces",
    )
    p.add_argument(
        "--junctions", default="structural", choices=_JOINTS, help="joint model where curves meet"
    )
    p.add_argument(
        "--relax-c2", action="store_true", help="C2 knots become plain C1 nodes (more DOF)"
    )
    p.add_argument(
        "--links",
        type=int,
        default=None,
        metavar="N",
        help="cut one closed curve into N equal links, one element each (needs --tol)",
    )
    p.add_argument(
        "--link-joint",
        default=None,
        choices=("pin", "eb_pin", "spatial_pin"),
        help="joint at the link ends (default: pin 2-D, eb_pin cable3d, spatial_pin beam3d)",
    )
    p.add_argument(
        "--json", action="store_true", help="print exactly one JSON object (docs/conversion.md)"
    )
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")


def run(args: argparse.Namespace) -> int:
    """Read, convert, save, print the summary; returns 0. User errors raise IcadaError (exit 2)."""
    from icada.conversion import convert
    from icada.errors import ConversionError
    from icada.io import read
    from solver.errors import SolverError

    if not str(args.output).endswith((".h5", ".hdf5")):
        raise ConversionError(f"output {args.output}: the mesh file must end in .h5 or .hdf5")
    check_output(args.output, (args.file,), kinds=(MESH,), quiet=args.quiet)
    model = read(args.file)
    conv = convert(
        model,
        element=args.element,
        tol=args.tol,
        kinks=args.kinks,
        junctions=args.junctions,
        relax_c2=args.relax_c2,
        links=args.links,
        link_joint=args.link_joint,
    )
    try:
        conv.mesh.save(args.output)
    except SolverError as exc:  # already names the file and the cause
        raise ConversionError(str(exc)) from None
    except OSError as exc:
        raise ConversionError(f"{args.output}: cannot write the mesh ({exc.strerror})") from None
    summary = conv.summary()
    if args.json:
        json.dump(summary, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    elif not args.quiet:
        print(_table(summary, args.output))
    return 0


def _table(s: dict, output: str) -> str:
    lines = [
        f"{s['file']} -> {output}",
        f"  element        {s['element']}",
        f"  elements       {s['n_elements']}   nodes {s['n_nodes']}",
        f"  coordinates    {s['n_coordinates']}   dof after constraints {s['n_dof']}",
        f"  geometry error {s['geometry_error']:.3e} m ({'exact' if s['exact'] else 'approximate'}"
        + (f", tol {s['tolerance']:g} m)" if s["tolerance"] is not None else ")"),
        "  constraints    "
        + (", ".join(f"{k} {v}" for k, v in s["constraints"].items()) or "none"),
    ]
    for j in s["junctions"]:
        lines.append(f"  junction       {j['kind']} {' / '.join(j['entities'])} -> {j['joint']}")
    for f in s["flags"]:
        lines.append(f"  flag           {f}")
    return "\n".join(lines)
