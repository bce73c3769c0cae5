"""``icada simulate SCENE -o RESULT.h5 [--json] [--quiet]``: run a scene file (docs/scenes.md).

Exit codes: 0 the run reached ``t_end``; 2 a user error (scene file, option, CAD file): one line
on stderr, no results file; 3 a numerical failure (divergence, Newton failure at the minimum
step): one line naming the time and the quantity on stderr, and the results file holds every
output up to the failure with ``status = "failed: ..."``; 130 interrupted (Ctrl-C), the file
likewise readable.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np

__all__ = ["EXIT_NUMERICAL", "add_parser", "run"]

#: Exit code of a numerical failure (divergence).
EXIT_NUMERICAL = 3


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
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def _mesh_writer(mesh):
    """Fill ``/mesh`` with the mesh file layout (docs/mesh-format.md): the solver's one writer."""
    return mesh.write_group


def _writer(path: Path, build):
    from icada import __version__
    from solver.results import ResultWriter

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
                    "n_elements": int(build.mesh.n_elements),
                },
            )

    return SceneWriter(path, mesh_writer=_mesh_writer(build.mesh))


class _ProgressBar:
    """One self-overwriting line on stderr: simulated time, steps/s, ETA."""

    def __init__(self, t_end: float, unit: str) -> None:
        self.t_end, self.unit = t_end, unit

    def __call__(self, t: float, rate: float, eta: float) -> None:
        frac = min(max(t / self.t_end, 0.0), 1.0)
        bar = "#" * int(30 * frac)
        eta_s = "--" if not math.isfinite(eta) else f"{eta:.1f} s"
        sys.stderr.write(
            f"\r[{bar:<30}] {self.unit} {t:.4g}/{self.t_end:.4g}  "
            f"{rate:.0f} steps/s  ETA {eta_s}   "
        )
        sys.stderr.flush()

    def close(self) -> None:
        sys.stderr.write("\n")
        sys.stderr.flush()


def summary(build, result) -> dict:
    """The ``--json`` object (keys documented in docs/scenes.md)."""
    c = result.counters
    return {
        "scene": build.scene.name,
        "n_elements": int(build.mesh.n_elements),
        "n_dof": int(build.mesh.n_dof),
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


def _is_drive_scene(path: str) -> bool:
    """True for scene files with a ``[drive]`` or ``[mechanism]`` table (docs/drives.md)."""
    import tomllib

    try:
        doc = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False  # load_scene reports the problem in one line
    return "drive" in doc or "mechanism" in doc


def _drive_writer(path: Path, scene_path: Path, mesh):
    """Results writer that records the drive scene (pulleys are drawn from it) and the mesh."""
    import tomllib

    from icada import __version__
    from solver.results import ResultWriter

    raw = tomllib.loads(Path(scene_path).read_text(encoding="utf-8"))

    class DriveWriter(ResultWriter):
        def open(self, n, probe_shapes=None, settings=None):
            super().open(n, probe_shapes, {
                "scene": raw,
                "scene_file": str(scene_path),
                "icada_version": __version__,
                "integrator": settings or {},
                "n_elements": int(mesh.n_elements),
            })

    return DriveWriter(path, mesh_writer=_mesh_writer(mesh))


def _run_drive(args: argparse.Namespace, out: Path) -> int:
    """Drive and mechanism scenes: rigid bodies, contact and joints (icada.scenes.drives)."""
    from icada.errors import IcadaError
    from icada.scenes.drives import build_drive_scene, load_drive_scene
    from solver.errors import DivergenceError, SolverError
    from solver.simulate import simulate

    scene = load_drive_scene(args.scene)
    try:
        system, q0, v0, probes = build_drive_scene(scene)
    except SolverError as exc:
        raise IcadaError(f"{scene.path}: {exc}") from None
    mesh = getattr(system, "model", system).mesh  # a MultibodySystem wraps its AncfModel
    t_end = float(scene.times[-1])
    writer = _drive_writer(out, scene.path, mesh)
    bar = _ProgressBar(t_end, "t [s]") if not args.quiet and sys.stderr.isatty() else None
    try:
        result = simulate(system, (0.0, t_end), q0, v0, method=scene.method,
                          output_times=scene.times, probes=probes, writer=writer,
                          progress=bar, **scene.options)
        message = result.message
    except DivergenceError as exc:
        result, message = None, str(exc)
    except SolverError as exc:
        raise IcadaError(f"{scene.path}: {exc}") from None
    finally:
        if bar is not None:
            bar.close()
    if result is None or not result.success:
        print(f"icada: error: {scene.path}: {message} (partial results in {out})", file=sys.stderr)
        return EXIT_NUMERICAL
    c = result.counters
    summary_ = {
        "scene": scene.path.stem,
        "n_elements": int(mesh.n_elements),
        "n_dof": int(q0.size),
        "n_constraints_eliminated": int(mesh.n_coordinates - mesh.n_dof),
        "wall_time_s": float(c.get("wall_time", 0.0)),
        "steps": int(c.get("steps", 0)),
        "newton_iterations": int(c.get("n_newton", 0)),
        "function_evaluations": int(c.get("nfev", 0)),
        "t_end": float(result.t[-1]),
        "probes": {
            name: {"t": result.t.tolist(), "value": np.asarray(v).reshape(len(v), -1).tolist()}
            for name, v in result.probes.items()
        },
    }
    if args.json:
        json.dump(summary_, sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    elif not args.quiet:
        print(f"{scene.path.stem}: {mesh.n_elements} elements, {q0.size} dof, "
              f"{summary_['steps']} steps in {summary_['wall_time_s']:.2f} s -> {os.fspath(out)}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Build, simulate, stream; returns 0, or 3 on a numerical failure."""
    from icada.errors import IcadaError
    from icada.scenes import load_scene
    from icada.scenes.builder import build
    from icada.scenes.builder import run as run_build
    from solver.errors import DivergenceError, SolverError

    out = Path(args.output)
    if out.parent and not out.parent.exists():
        raise IcadaError(f"{out}: output folder {out.parent} does not exist")
    if _is_drive_scene(args.scene):
        return _run_drive(args, out)
    scene = load_scene(args.scene)
    try:
        b = build(scene)
    except SolverError as exc:
        raise IcadaError(f"{scene.path}: {exc}") from None
    show = not args.quiet and sys.stderr.isatty()
    bar = _ProgressBar(scene.output.t_end, "λ" if scene.static else "t [s]") if show else None
    try:
        # Numerical warnings (singular Newton matrices while a step diverges, overflow) are
        # collected, so that a failure stays one line; a successful run reports how many there
        # were. --quiet also silences the one-line report of an automatic step choice.
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            kwargs = {"report": None} if args.quiet else {}
            result = run_build(b, writer=_writer(out, b), progress=bar, **kwargs)
    except DivergenceError as exc:
        result = None
        message = str(exc)
    except SolverError as exc:
        raise IcadaError(f"{scene.path}: {exc}") from None
    finally:
        if bar is not None:
            bar.close()
    if result is not None and not result.success:
        message = result.message
    if result is None or not result.success:
        # (an automatic step choice may fail in its pilot, before the results file exists)
        where = f"partial results in {out}" if out.exists() else "no results written"
        print(f"icada: error: {scene.path}: {message} ({where})", file=sys.stderr)
        return EXIT_NUMERICAL
    if caught and not args.quiet:
        print(
            f"icada: warning: {len(caught)} numerical warning(s) during the run, first: "
            f"{str(caught[0].message).splitlines()[0]}",
            file=sys.stderr,
        )
    if args.json:
        json.dump(summary(b, result), sys.stdout, allow_nan=False)
        sys.stdout.write("\n")
    elif not args.quiet:
        print(
            f"{scene.name}: {b.mesh.n_elements} elements, {b.mesh.n_dof} dof, "
            f"{result.counters.get('steps', 0)} steps in "
            f"{result.counters.get('wall_time', 0):.2f} s "
            f"-> {os.fspath(out)}"
        )
    return 0
