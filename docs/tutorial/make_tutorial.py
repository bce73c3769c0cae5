"""Regenerate the pictures of docs/tutorial.md by running the tutorial's commands.

Usage (from the repository root): ``python docs/tutorial/make_tutorial.py [--work DIR]``.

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


def main() -> int:
    """Run every step; stop at the first failing one (its exit code)."""
    from icada.cli import main as icada

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, help="folder for meshes and results (default: temp)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = args.work or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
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
