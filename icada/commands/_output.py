"""The commands' output guard: ``-o`` never destroys an input or a file icada did not write.

:func:`check_output` runs before any work: it refuses an output equal to an input (the scene, its
CAD file, the results being exported), an existing directory, a missing folder and an existing
file that is not an icada file of the expected kind, and it removes the partial files
``NAME.tmp-PID`` (and ``.NAME.tmp-PID`` folders) left by processes that no longer exist. It says
on stderr (one line, unless ``quiet``) when an existing result will be replaced.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Iterable
from pathlib import Path

from icada.errors import IcadaError

__all__ = [
    "MESH", "RESULTS", "check_file_output", "check_output", "icada_format", "remove_stale",
    "stale_partials",
]

#: ``format`` attributes of the HDF5 files icada writes.
RESULTS, MESH = "icada-results", "icada-ancf-mesh"


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return a.resolve() == b.resolve()


def icada_format(path: Path) -> str | None:
    """The ``format`` of an HDF5 file icada wrote, None for anything else (data unread)."""
    from solver.h5safe import format_of

    fmt = format_of(path)
    return fmt if fmt in (RESULTS, MESH) else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def stale_partials(out: Path) -> list[Path]:
    """``OUT.tmp-PID`` files and ``.OUT.tmp-PID`` folders beside ``out`` whose process is gone."""
    found = []
    for prefix in (f"{out.name}.tmp-", f".{out.name}.tmp-"):
        for p in out.parent.glob(f"{prefix}*"):
            pid = p.name[len(prefix):]
            if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
                found.append(p)
    return sorted(found)


def remove_stale(out: Path, quiet: bool) -> None:
    """Remove :func:`stale_partials` of ``out``, saying so on stderr unless ``quiet``."""
    stale = stale_partials(out)
    for p in stale:
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)
    if stale and not quiet:
        names = ", ".join(p.name for p in stale)
        print(f"icada: note: removed {len(stale)} partial file(s) of runs that no longer exist "
              f"({names})", file=sys.stderr)


def check_output(out, inputs: Iterable = (), kinds: tuple[str, ...] = (RESULTS,),
                 quiet: bool = False, option: str = "-o", first: bool = False) -> Path:
    """Check the output path ``out`` before any work; returns it as a Path.

    Parameters
    ----------
    out : path-like
    inputs : iterable of path-like
        Files the command reads (must not be overwritten).
    kinds : tuple of str
        icada ``format`` values an existing ``out`` may have (it is then replaced); ``()``
        refuses every existing file.
    quiet : bool
        No note on stderr about replaced results or removed partial files.
    option : str
        The option name for messages.
    first : bool
        Only the checks that need no input read yet (equal to ``inputs``, a directory, a missing
        folder); the command calls again with every input once it knows them.

    Raises
    ------
    IcadaError
        One line naming the path and what is wrong.
    """
    out = Path(out)
    for src in inputs:
        if src is not None and _same(out, Path(src)):
            raise IcadaError(f"{option} {out}: is an input of this command ({src}); choose "
                             f"another output name")
    if out.is_dir():
        raise IcadaError(f"{option} {out}: is a directory; give a file name")
    if not out.parent.is_dir():
        raise IcadaError(f"{option} {out}: folder {out.parent} does not exist")
    if first:
        return out
    if out.exists() or out.is_symlink():
        fmt = icada_format(out) if out.is_file() else None
        if fmt not in kinds:
            what = f"an {fmt} file" if fmt else "not a file icada wrote"
            raise IcadaError(f"{option} {out}: exists and is {what}; not overwritten (remove it "
                             f"or choose another name)")
        if not quiet:
            print(f"icada: note: {out} exists; it is replaced when the command completes",
                  file=sys.stderr)
    remove_stale(out, quiet)
    return out


def check_file_output(out, inputs: Iterable = (), quiet: bool = False) -> Path:
    """Outputs that are not HDF5 (pictures, plots, ParaView files, reports): the checks of
    :func:`check_output` that need no format, an existing HDF5 file refused (a result or mesh
    named by mistake), any other existing file replaced with a note; stale partials removed."""
    out = check_output(out, inputs, first=True)
    remove_stale(out, quiet)
    if not out.exists():
        return out
    from solver.h5safe import is_hdf5

    if is_hdf5(out):
        raise IcadaError(f"-o {out}: exists and is an HDF5 file; not overwritten")
    if not quiet:
        print(f"icada: note: {out} exists; it is replaced", file=sys.stderr)
    return out
