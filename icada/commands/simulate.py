"""``icada simulate SCENE -o RESULT.h5 [--json] [--quiet]``: run a scene file (docs/scenes.md).

Exit codes: 0 the run reached ``t_end``; 2 a user error (scene file, option, CAD file, an output
that would overwrite an input, a directory or a file icada did not write): one line on stderr, no
results file; 3 a numerical failure (divergence, Newton failure at the minimum step): one line
naming the time, the quantity and where the partial results are, ``status = "failed: ..."``; 130
interrupted (Ctrl-C or SIGTERM), the file likewise readable. A run that does not complete never
replaces a complete result already at ``-o R.h5``: it is written to ``R.partial.h5`` beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from icada.commands._output import check_output
from icada.commands._progress import check_document, check_estimates, progress_bar
from icada.commands._types import key_value

__all__ = ["EXIT_NUMERICAL", "add_parser", "run"]

#: Exit code of a numerical failure (divergence).
EXIT_NUMERICAL = 3
#: Exit code of an interrupted run (Ctrl-C, SIGTERM), as the shell's 128 + SIGINT.
EXIT_INTERRUPTED = 130
INTERRUPTED = "interrupted"


def add_parser(subparsers) -> None:
    """Register ``simulate`` on the dispatcher's subparsers."""
    p = subparsers.add_parser(
        "simulate",
        help="build and run a scene file, streaming results to HDF5",
        description="Build the model of a scene file (TOML, docs/scenes.md), integrate it and "
        "stream "
        "times, reduced coordinates and probes to an HDF5 results file.",
    )
    p.add_argument("scene", help="scene file (.toml)")
    p.add_argument("-o", "--output", required=True, help="results file to write (.h5)")
    p.add_argument("--json", action="store_true", help="print one JSON summary object on stdout")
    p.add_argument("--set", action="append", default=[], type=key_value, metavar="KEY=VALUE",
                   help="change a scene value without editing the file, e.g. output.t_end=0.5 "
                        "or contacts.belt.mu=0.8 (repeatable; the value is TOML)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar, notes or summary on stderr/stdout")


def _mesh_writer(mesh):
    """Fill ``/mesh`` with the mesh file layout (docs/mesh-format.md): the solver's one writer;
    None (no ``/mesh`` group) for a scene of rigid bodies only."""
    return None if mesh is None else mesh.write_group


def _n_elements(build) -> int:
    """Elements of the first part (0 for a scene of rigid bodies only)."""
    return 0 if build.mesh is None else int(build.mesh.n_elements)


#: Units and component names of the scene probe quantities (icada/scenes/probes.py).
_QUANTITIES = {"position": ("m", "xyz"), "displacement": ("m", "xyz"), "velocity": ("m/s", "xyz"),
               "energy": ("J", ("kinetic", "elastic", "potential", "total")),
               "relative_rotation": ("rad", ("angle",)), "tension": ("N", ("N",)),
               "tension_field": ("N", ("N",)), "slip": ("m/s", ("slip",)),
               "strain_profile": ("-", ("exx", "eyy", "ezz", "exz", "area_ratio"))}
#: Units of a body probe's coordinates (``coordinate``: one of them).
_BODY = {"x": "m", "y": "m", "theta": "rad", "vx": "m/s", "vy": "m/s", "omega": "rad/s"}
def scene_probe_info(scene, dim: int) -> dict:
    """``{name: {"unit", "components"}}`` of a scene's probes for the results writer."""
    info = {}
    for p in scene.probes:
        if p.quantity == "body" and p.coordinate is None:
            info[p.name] = _body_info(scene, p.target)
            continue
        if p.quantity == "strain":
            info[p.name] = {"unit": "-", "components": [p.component]}
        elif p.quantity == "reaction":
            info[p.name] = {"unit": "N"}  # N for r, N·m for gradients: one unit is the force
        elif p.quantity == "momentum":
            comps = ["px", "py", "Lz"] if dim == 2 else ["px", "py", "pz", "Lx", "Ly", "Lz"]
            info[p.name] = {"unit": "kg·m/s, kg·m²/s", "components": comps}
        elif p.quantity == "gradients":
            from icada.scenes.probes import gradient_axes
            from solver.elements import ELEMENTS

            name = next((q.element for q in scene.parts if q.name == p.part), scene.element)
            comps = [f"r_{a}{c}" for a in (("x", "y", "z")[k] for k in
                                           gradient_axes(ELEMENTS[name])) for c in "xyz"[:dim]]
            info[p.name] = {"unit": "-", "components": comps}
        elif p.quantity == "joint_force":
            info[p.name] = {"unit": "N"}  # the force on the second marker (+ a fixed joint's row)
        elif p.quantity == "body" and p.coordinate is not None:
            info[p.name] = {"unit": _BODY[p.coordinate], "components": [p.coordinate]}
        elif p.quantity == "pin_force":  # on the first node's element, then the second's
            sides = ("first", "second")
            info[p.name] = {"unit": "N", "components": [f"{s} {c}" for s in sides
                                                        for c in "xyz"[:dim]]}
        elif p.quantity in _QUANTITIES:
            unit, comps = _QUANTITIES[p.quantity]
            info[p.name] = {"unit": unit, "components": list(comps[:dim] if comps == "xyz"
                                                             else comps)}
    return info


def _body_info(scene, name: str) -> dict:
    """Units and components of every coordinate of a body probe: a planar body's x, y, θ and
    rates; a spatial body's natural coordinates r, u, v, w (the frame's columns) and rates."""
    if scene.system.bodies[name]["type"] == "spatial":
        coords = [f"{c}{a}" for c in "ruvw" for a in "xyz"]
        return {"unit": "m, -, m/s, 1/s", "components": coords + [f"d{c}" for c in coords]}
    return {"unit": "m, rad, m/s, rad/s", "components": list(_BODY)}


def _writer(path: Path, build):
    from icada import __version__
    from solver.results import ResultWriter, picture_outputs

    scene = build.scene

    class SceneWriter(ResultWriter):
        """Records the scene (as parsed TOML) and the versions beside the integrator settings."""

        def open(self, n, probe_shapes=None, settings=None):
            super().open(
                n,
                probe_shapes,
                {
                    "scene": scene.raw,
                    "scene_file": str(scene.path),
                    "icada_version": __version__,
                    "integrator": settings or {},
                    "n_elements": _n_elements(build),
                },
            )

    info = scene_probe_info(scene, scene.dim)
    return SceneWriter(path, mesh_writer=_mesh_writer(build.mesh), probe_info=info,
                       **picture_outputs(build.model, [name for name, *_ in build.parts]))


def summary(build, result) -> dict:
    """The ``--json`` object (keys documented in docs/scenes.md)."""
    c = result.counters
    return {
        "scene": build.scene.name,
        "n_elements": _n_elements(build),
        "n_dof": int(build.q0.size),  # the system's (mesh and bodies), after the eliminations
        "n_constraints_eliminated": build.n_constraints_eliminated,
        "wall_time_s": float(c.get("wall_time", 0.0)),
        "steps": int(c.get("steps", 0)),
        "newton_iterations": int(c.get("n_newton", 0)),
        "function_evaluations": int(c.get("nfev", 0)),
        "t_end": float(result.t[-1]) if result.t.size else 0.0,
        "probes": {
            name: {"t": result.t.tolist(), "value": np.asarray(v).reshape(len(v), -1).tolist()}
            for name, v in result.probes.items()
        },
    }


def _check_counts(path: str, overrides: dict | None = None) -> None:
    """The document's counts and step (with the ``--set`` values) checked before anything is
    parsed (:func:`check_document`); an unreadable file is left to the loader's one line."""
    import tomllib

    from icada.scenes.parse import apply_overrides

    try:
        doc = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return
    check_document(path, apply_overrides(doc, overrides or {}))


def _where(writer, out: Path) -> str:
    """Where a run that did not complete left its outputs (for the one-line message)."""
    written = getattr(writer, "written", None)
    if writer is not None and getattr(writer, "closed", False) and written is not None:
        kept = f"; {out} kept" if written != out else ""
        return f"partial results in {written}{kept}"
    return "no results written"


def _integrate(label, writer, out: Path, call):
    """Run ``call()`` with numerical warnings collected; returns ``(result, message, caught)``.

    A numerical failure gives ``(None or result, message, ...)``; an interrupt (Ctrl-C, SIGTERM)
    prints where the partial results are and gives ``(None, INTERRUPTED, [])``.
    """
    from icada.errors import IcadaError
    from solver.errors import DivergenceError, SolverError

    try:
        # Numerical warnings (singular Newton matrices while a step diverges, overflow) are
        # collected, so that a failure stays one line; a successful run reports how many.
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = call()
    except DivergenceError as exc:
        return None, str(exc), []
    except SolverError as exc:
        raise IcadaError(f"{label}: {exc}") from None
    except KeyboardInterrupt:
        print(f"icada: interrupted: {label} ({_where(writer, out)})", file=sys.stderr)
        return None, INTERRUPTED, []
    return result, result.message, caught


def _failed(label, result, message, writer, out: Path) -> int | None:
    """Exit code 3 (130 interrupted) with one line if the run did not reach its end, else None."""
    if result is not None and result.success:
        return None
    if message is INTERRUPTED:  # (the line is printed)
        return EXIT_INTERRUPTED
    print(f"icada: error: {label}: {message} ({_where(writer, out)})", file=sys.stderr)
    return EXIT_NUMERICAL


def _report(args, summary_: dict, caught: list, out: Path) -> None:
    if caught and not args.quiet:
        print(f"icada: warning: {len(caught)} numerical warning(s) during the run, first: "
              f"{str(caught[0].message).splitlines()[0]}", file=sys.stderr)
    if args.json:
        json.dump(summary_, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    elif not args.quiet:
        print(f"{summary_['scene']}: {summary_['n_elements']} elements, {summary_['n_dof']} dof, "
              f"{summary_['steps']} steps in {summary_['wall_time_s']:.2f} s -> {os.fspath(out)}")


def run(args: argparse.Namespace) -> int:
    """Build, simulate, stream; returns 0, or 3 on a numerical failure."""
    from icada.errors import IcadaError
    from icada.scenes import load_scene
    from icada.scenes.builder import build
    from icada.scenes.builder import run as run_build
    from solver.errors import SolverError

    out = check_output(args.output, (args.scene,), first=True)  # before reading the scene
    _check_counts(args.scene, dict(args.set))
    scene = load_scene(args.scene, dict(args.set))
    inputs = (args.scene,) if scene.geometry is None else (args.scene, scene.geometry.file)
    check_output(out, inputs, quiet=args.quiet)
    try:
        b = build(scene)
    except SolverError as exc:
        raise IcadaError(f"{scene.path}: {exc}") from None
    check_estimates(scene.path, scene.output.t_end, b.options.get("h"), b.times.size,
                    b.q0.size, b.probes)
    bar = progress_bar(scene.output.t_end, "λ" if scene.static else "t [s]", args.quiet)
    writer = _writer(out, b)
    # --quiet also silences the one-line report of an automatic step choice.
    kwargs = {"report": None} if args.quiet else {}
    try:
        result, message, caught = _integrate(scene.path, writer, out, lambda: run_build(
            b, writer=writer, progress=bar, **kwargs))
    finally:
        if bar is not None:
            bar.close()
    # (an automatic step choice may fail in its pilot, before the results file exists)
    code = _failed(scene.path, result, message, writer, out)
    if code is not None:
        return code
    _report(args, summary(b, result), caught, out)
    return 0
