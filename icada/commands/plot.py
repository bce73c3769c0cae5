"""``icada plot FILE... -o OUT``: pictures, line plots and animations of meshes and results.

* ``icada plot MESH.h5 -o mesh.png``: a converted mesh coloured by element, joints marked.
* ``icada plot RESULT.h5 --field exx --time 1.9 -o strain.png``: the configuration coloured by a
  field (``--snapshots N`` or ``--times a,b,c`` for several times on one picture, ``--magnify``).
* ``icada plot RESULT.h5 --probe tip -o tip.png``: a probe against time (several files: one axis).
* ``icada plot A.h5 B.h5 --along exx --time 1.9 -o cmp.png``: a field along the arc length.
* ``-o run.gif`` / ``run.mp4`` with a results file: an animation over the output times.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from icada.commands._output import check_file_output
from icada.commands._types import (
    count_at_least,
    finite_float,
    finite_floats,
    picture_size,
    positive_float,
)

__all__ = ["add_parser", "run"]

_PICTURES = (".png",)
_PLOTS = (".png", ".pdf", ".svg")
_MOVIES = (".gif", ".mp4")


def add_parser(subparsers) -> None:
    """Register ``plot`` on the dispatcher's subparsers."""
    p = subparsers.add_parser(
        "plot", help="draw a mesh or results: strain pictures, probe/strain plots, animations",
        description="Draw meshes and results (off-screen; PNG pictures 800x500 by default).")
    p.add_argument("files", nargs="+", metavar="FILE", help="mesh (.h5 from convert) or results "
                   "(.h5 from simulate); several only with --probe or --along")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="picture .png, plot .png/.pdf/.svg, or animation .gif/.mp4")
    what = p.add_mutually_exclusive_group()
    what.add_argument("--field", action=_Once, metavar="NAME",
                      help="colour by this field: exx eyy ezz exy exz "
                      "eyz area_ratio kappa disp ux uy uz element (default: exx; meshes: element)")
    what.add_argument("--probe", action=_Once, metavar="NAME",
                      help="plot this probe against time")
    what.add_argument("--along", action=_Once, metavar="NAME",
                      help="plot this field along the arc length")
    when = p.add_mutually_exclusive_group()
    when.add_argument("--time", type=finite_float, action=_Once, metavar="T",
                      help="output time (nearest; default last)")
    when.add_argument("--times", type=finite_floats, metavar="T1,T2,...",
                      help="several output times on one picture")
    when.add_argument("--snapshots", type=count_at_least(1), metavar="N",
                      help="N evenly spaced output times on one picture")
    p.add_argument("--component", type=count_at_least(0), metavar="I",
                   help="probe component (with --probe; default: all)")
    p.add_argument("--labels", type=lambda s: s.split(","), metavar="A,B,...",
                   help="legend entries, one per file")
    p.add_argument("--magnify", type=finite_float, default=1.0, metavar="M",
                   help="displacement magnification of pictures (default 1)")
    p.add_argument("--samples", type=count_at_least(2), default=9, metavar="N",
                   help="points per element (>= 2)")
    p.add_argument("--size", type=picture_size, default=(800, 500), metavar="WxH",
                   help="picture size in pixels")
    p.add_argument("--fps", type=positive_float(), default=10.0,
                   help="animation frames per second")
    p.add_argument("--max-frames", type=count_at_least(1), default=100,
                   help="animation frames at most")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")


class _Once(argparse.Action):
    """An option that may be given once (a repeated ``--probe`` would silently keep the last)."""

    def __call__(self, parser, namespace, values, option_string=None):
        if getattr(namespace, self.dest, None) is not None:
            parser.error(f"{option_string} given twice; give it once")
        setattr(namespace, self.dest, values)


def _check_combinations(args) -> None:
    from icada.errors import IcadaError

    if args.component is not None and not args.probe:
        raise IcadaError("--component selects a probe component; it needs --probe")
    if (args.times or args.snapshots) and (args.probe or args.along):
        raise IcadaError("--times/--snapshots draw several configurations on a picture; "
                         "line plots take --time (--along) or no time (--probe)")
    if args.time is not None and args.probe:
        raise IcadaError("--probe plots every output time; --time applies to pictures and "
                         "--along")


def _check_suffix(out: Path, allowed: tuple[str, ...], what: str) -> None:
    from icada.errors import IcadaError

    if out.suffix.lower() not in allowed:
        raise IcadaError(f"output {out}: {what} are written as {', '.join(allowed)}")


def run(args: argparse.Namespace) -> int:
    """Load the files, draw, write ``args.output``; returns 0 (IcadaError → exit 2)."""
    from icada.viz.data import load_run

    _check_combinations(args)
    out = check_file_output(args.output, args.files, args.quiet)
    runs = [load_run(f) for f in args.files]
    for r in runs:
        for note in r.notes:
            print(f"icada: note: {r.path}: {note}", file=sys.stderr)
    if args.probe or args.along:
        text = _line_plot(runs, args, out)
    else:
        text = _picture(runs, args, out)
    if not args.quiet:
        print(f"{out}: {text}")
    return 0


def _line_plot(runs, args, out: Path) -> str:
    from icada.viz.plots import along_figure, probe_figure, save_figure

    _check_suffix(out, _PLOTS, "plots")
    if args.probe:
        fig = probe_figure(runs, args.probe, args.component, args.labels)
        what = f"probe {args.probe} of {len(runs)} file(s)"
    else:
        fig = along_figure(runs, args.along, args.time, args.labels, args.samples)
        what = f"{args.along} along the arc length, {fig.axes[0].get_title()}"
    save_figure(fig, out)
    return what


def _times(r, args) -> list[int]:
    if args.times:
        return [r.index(t) for t in args.times]
    if args.snapshots is not None:
        n = min(args.snapshots, r.times.size)
        return sorted(set(np.linspace(0, r.times.size - 1, n).round().astype(int).tolist()))
    return [r.index(args.time)]


def _picture(runs, args, out: Path) -> str:
    from icada.errors import IcadaError
    from icada.viz.animate import animate_run
    from icada.viz.render import render_configurations, render_mesh

    if len(runs) != 1:
        raise IcadaError(f"pictures take one file, got {len(runs)} (use --probe or --along to "
                         "compare files)")
    r = runs[0]
    r.require_mesh("animations" if out.suffix.lower() in _MOVIES else "pictures")
    if out.suffix.lower() in _MOVIES:
        animate_run(r, out, args.field or "exx", args.magnify, args.fps, args.max_frames,
                    args.samples, args.size)
        return f"animation of {args.field or 'exx'} over {r.times.size} outputs"
    _check_suffix(out, _PICTURES, "pictures")
    if r.kind == "mesh" and args.field in (None, "element"):
        render_mesh(r.mesh, out, args.samples, title=r.path.name, window_size=args.size)
        return f"mesh of {r.mesh.n_elements} {r.mesh.element.name} elements"
    field = args.field or "exx"
    idx = _times(r, args)
    times = ", ".join(f"{r.times[k]:.4g}" for k in idx)
    unit = "" if r.static else " s"
    label = "load factor" if r.static else "t"  # ASCII: VTK's font has no Greek letters
    title = f"{r.path.name}: {label} = {times}{unit}" + (
        f", displacement x{args.magnify:g}" if args.magnify != 1 else "")
    render_configurations(r.mesh, [r.e[k] for k in idx], field, out, args.magnify, args.samples,
                          title=title, window_size=args.size,
                          extras=r.pulleys(float(r.times[idx[-1]])),
                          parts=[(p.mesh, [p.e[k] for k in idx]) for p in r.parts])
    return f"{field} at {label} = {times}{unit}"
