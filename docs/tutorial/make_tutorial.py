"""Regenerate the pictures of docs/tutorial.md by running the tutorial's commands.

Usage (from the repository root): ``python docs/tutorial/make_tutorial.py [--work DIR]``.
``--only plates`` makes only the plate picture of docs/plates.md (:func:`crease_picture`).

Every step is an ``icada`` command line run through :func:`icada.cli.main` in this process (the same
code path as the shell, without an interpreter start per command); meshes and results go to
``--work`` (default: a temporary folder), the PNGs (800 × 500) to docs/tutorial/. The command output
is printed so the tutorial text can be checked against it.
"""

from __future__ import annotations

import argparse
import shlex
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent


def steps(work: Path) -> list[list[str]]:
    """The tutorial's command lines (paths relative to the repository root)."""
    w = lambda name: str(work / name)  # noqa: E731 - a short path helper
    png = lambda name: str((HERE / name).relative_to(ROOT))  # noqa: E731
    return [
        ["inspect", "samples/chain.json"],
        ["convert", "samples/chain.json", "--kinks", "pin", "-o", w("chain_mesh.h5")],
        ["plot", w("chain_mesh.h5"), "-o", png("mesh.png")],
        ["simulate", "docs/tutorial/chain_swing.toml", "-o", w("swing.h5"), "--quiet"],
        ["simulate", "docs/tutorial/chain_swing_rigid.toml", "-o", w("swing_rigid.h5"),
         "--quiet"],
        ["plot", w("swing.h5"), "--field", "exx", "--time", "0.5", "-o", png("strain.png")],
        ["plot", w("swing.h5"), "--field", "exx", "--snapshots", "5", "-o",
         png("snapshots.png")],
        ["plot", w("swing.h5"), w("swing_rigid.h5"), "--probe", "tip", "--labels",
         "pins,rigid corners", "-o", png("tip.png")],
        ["plot", w("swing.h5"), w("swing_rigid.h5"), "--along", "exx", "--time", "0.5",
         "--labels", "pins,rigid corners", "-o", png("along.png")],
        ["simulate", "samples/verification/cantilever_small.toml", "-o", w("cantilever.h5"),
         "--quiet"],
        ["plot", w("cantilever.h5"), "--field", "exx", "--snapshots", "2", "--magnify", "2000",
         "-o", png("magnified.png")],
        ["simulate", "samples/verification/rollup.toml", "-o", w("rollup.h5"), "--quiet"],
        ["plot", w("rollup.h5"), "--field", "exx", "--snapshots", "5", "-o", png("rollup.png")],
        ["export", w("swing.h5"), "-o", w("swing_paraview.xdmf")],
    ]


def crease_picture() -> Path:
    """docs/plates.md: the creased sample (rigid crease, ``fullplate``, h = 2 mm, steel), its first
    patch's far edge fixed, 10 N/m along −z on the second patch's free edge, static equilibrium of
    ``plate-director``, coloured by the twist change κ_xy (displacement ×30).

    Plate scenes do not exist yet (docs/plates.md, Not done), so this step is Python and writes
    only the picture.
    """
    from icada.conversion import convert
    from icada.io import read
    from icada.viz import render_configurations
    from solver.forces import Material
    from solver.forces.plate_loads import EdgeLoad
    from solver.integrators.static import StaticLoadStepping
    from solver.model import AncfModel
    from solver.plate_edges import edge_nodes, edge_supports
    from solver.simulate import simulate

    mesh = convert(read("samples/crease.json"), thickness=0.002).mesh
    mesh = mesh.with_joints(edge_supports(mesh, [(edge_nodes(mesh, 0, -0.15), "r_y", "fixed")]))
    load = EdgeLoad((0.0, 0.0, -10.0), ((1, 1),), scale=lambda t: t)
    model = AncfModel(mesh, "plate-director", Material(E=2.0e11, nu=0.3, rho=7800.0),
                      loads=[load])
    res = simulate(model, (0.0, 1.0), mesh.q0, None, method=StaticLoadStepping,
                   output_times=[1.0], h=1.0)
    if not res.success:
        raise SystemExit(f"crease: static solve failed: {res.message}")
    e = model.coordinates(1.0, res.q[-1])[0]
    out = HERE / "crease.png"
    render_configurations(mesh, [e], "kxy", out=out, magnify=30.0, n_samples=17,
                          title="rigid crease, 10 N/m edge load: twist change, displacement x30")
    print(f"  -> {out.relative_to(ROOT)}", flush=True)
    return out


def main() -> int:
    """Run every step; stop at the first failing one (its exit code)."""
    from icada.cli import main as icada

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, help="folder for meshes and results (default: temp)")
    ap.add_argument("--only", choices=["plates"], help="make only this group of pictures")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.work or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        crease_picture()
        if args.only == "plates":
            return 0
        for argv in steps(work):
            print(f"$ icada {shlex.join(argv)}", flush=True)
            t0 = time.perf_counter()
            code = icada(argv)
            print(f"  ({time.perf_counter() - t0:.1f} s)", flush=True)
            if code:
                return code
    return 0


if __name__ == "__main__":
    import os

    os.chdir(ROOT)
    sys.exit(main())
