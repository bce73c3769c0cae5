"""Running the CAD kernel (OpenCascade) where its crashes cannot take icada with it.

OpenCascade's readers crash the process (segmentation fault) or hang on some malformed files
(issue 15). Every kernel read therefore runs in a forked child process with a wall-time and an
address-space limit; the child sends its result back through a pipe (pickled: for STEP and BREP a
:class:`~icada.io._batch.RawModel`, the free curves as a few flat arrays that the parent checks
and builds at once; one object per curve made large files slow to send). A crash, hang or
memory blow-up becomes a one-line
:class:`~icada.errors.CadReadError` naming the file and what failed.

Fork is the cheapest isolation measured here (``python benchmarks/io/bench_read_size.py``):
the parent imports the OpenCascade modules once (:func:`preload`), so a child pays neither the
interpreter start nor the ~0.6 s import, only the fork and the pickle of the result. Where
``os.fork`` does not exist the read runs in-process (no isolation).
"""

from __future__ import annotations

import contextlib
import gc
import os
import pickle
import select
import signal
import time
from collections.abc import Callable
from importlib import import_module
from pathlib import Path
from typing import Any

from icada.errors import CadReadError
from icada.io._build import fail

__all__ = ["KERNEL_LIMITS", "kernel_limits", "preload", "run_isolated"]

#: Limits of one kernel read: wall time ``timeout_s + timeout_s_per_mb * size`` and address
#: space ``memory_bytes + memory_per_file_byte * size`` on top of what the child inherits.
#: A STEP file of many small curves reads at ~0.3 s of CPU per MB (~0.7 s per MB of wall time
#: on the loaded 2-core machine, docs/inspect.md, "Speed"), most of it outside the child, so the
#: time limit leaves a wide margin. Tests lower them.
KERNEL_LIMITS: dict[str, float] = {"timeout_s": 30.0, "timeout_s_per_mb": 5.0,
                                   "memory_bytes": 4.0 * 2**30, "memory_per_file_byte": 40.0}

_PRELOAD = ("OCP.BRep", "OCP.BRepTools", "OCP.BRepBuilderAPI", "OCP.Geom", "OCP.GeomConvert",
            "OCP.IFSelect", "OCP.IGESControl", "OCP.IGESGeom", "OCP.Interface", "OCP.Message",
            "OCP.STEPCAFControl", "OCP.TCollection", "OCP.TDataStd", "OCP.TDocStd", "OCP.TopAbs",
            "OCP.TopExp", "OCP.TopoDS", "OCP.XCAFDoc", "OCP.collections", "OCP.gp")


def preload(modules: tuple[str, ...] = _PRELOAD) -> None:
    """Import the kernel modules (default: OpenCascade's the readers use) once, in the parent,
    so that no child pays the import; no kernel call happens here."""
    for name in modules:
        import_module(name)


def kernel_limits(file: str) -> tuple[float, float]:
    """Wall-time (s) and extra address space (bytes) allowed for reading `file`."""
    size = Path(file).stat().st_size
    lim = KERNEL_LIMITS
    return (lim["timeout_s"] + lim["timeout_s_per_mb"] * size / 1e6,
            lim["memory_bytes"] + lim["memory_per_file_byte"] * size)


def _address_space() -> int:
    """Current virtual size of this process in bytes (Linux), 0 where unknown."""
    try:
        pages = int(Path("/proc/self/statm").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return 0
    return pages * os.sysconf("SC_PAGE_SIZE")


def _child(wfd: int, target: Callable[[str], Any], file: str, memory: float) -> None:
    """Body of the forked child: limits, the read, the pickled outcome; never returns."""
    code = 3
    try:
        import faulthandler
        import resource

        faulthandler.disable()  # a kernel crash is reported by the parent, not dumped here
        # Short-lived, and exits without cleanup: a cyclic collection would only walk (and
        # copy, page by page) the heap inherited from the parent.
        gc.disable()
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 1)  # the kernel prints on std::cout / std::cerr
        os.dup2(null, 2)
        if _address_space():
            limit = int(_address_space() + memory)
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        try:
            outcome: tuple[str, Any] = ("ok", target(file))
        except CadReadError as exc:
            outcome = ("error", str(exc))
        except MemoryError:
            outcome = ("memory", "")
        except Exception as exc:  # noqa: BLE001 - OCC raises Standard_Failure subclasses
            outcome = ("failed", f"{type(exc).__name__}: {exc}")
        data = memoryview(pickle.dumps(outcome, protocol=pickle.HIGHEST_PROTOCOL))
        while data:
            data = data[os.write(wfd, data):]
        code = 0
    finally:
        os._exit(code)


def _collect(rfd: int, pid: int, timeout: float) -> tuple[bytes, int | None]:
    """Read the child's pipe until EOF or `timeout`; return its bytes and wait status (None:
    timed out, the child was killed)."""
    chunks, deadline = [], time.monotonic() + timeout
    done = False
    try:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return b"", None
            ready, _, _ = select.select([rfd], [], [], left)
            if ready:
                chunk = os.read(rfd, 1 << 20)
                if not chunk:
                    break
                chunks.append(chunk)
        done = True
    finally:
        if not done:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        _, status = os.waitpid(pid, 0)
    return b"".join(chunks), status


def _explain(file: str, what: str, status: int, data: bytes, memory: float) -> Any:
    """The child's model, or the CadReadError that says why there is none."""
    gib = f"{memory / 2**30:.3g} GB"
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        name = signal.Signals(sig).name if sig in signal.valid_signals() else "unknown"
        hint = " (over its memory limit?)" if sig in (signal.SIGABRT, signal.SIGKILL) else ""
        raise fail(file, None, f"the CAD kernel crashed (signal {sig}, {name}) reading the "
                               f"{what} file{hint}")
    try:
        kind, value = pickle.loads(data)
    except Exception:  # noqa: BLE001 - an empty or cut pipe: the child died writing it
        raise fail(file, None, f"the CAD kernel exited (status {os.WEXITSTATUS(status)}) "
                               f"without a result reading the {what} file") from None
    if kind == "ok":
        return value
    if kind == "error":
        raise CadReadError(value)
    if kind == "memory":
        raise fail(file, None, f"the CAD kernel needed more than its memory limit ({gib}) "
                               f"reading the {what} file")
    raise fail(file, None, f"the CAD kernel failed reading the {what} file ({value})")


def run_isolated(file: str, what: str, target: Callable[[str], Any],
                 limits: tuple[float, float] | None = None,
                 modules: tuple[str, ...] = _PRELOAD) -> Any:
    """Run ``target(file)`` (a kernel read) in a forked child with a time and memory limit.

    Parameters
    ----------
    file : str
        The CAD file, passed to `target` and named in messages.
    what : str
        Format name for messages (``"STEP"``).
    target : callable
        Reads `file` and returns a picklable result, or raises CadReadError.
    limits : (float, float), optional
        Wall time in s and extra address space in bytes; default :func:`kernel_limits`.
    modules : tuple of str
        Kernel modules imported in the parent first (:func:`preload`).

    Raises
    ------
    CadReadError
        The read's own error, or one line saying the kernel crashed (signal), hung (timeout),
        ran out of memory or failed.
    """
    if not hasattr(os, "fork"):
        return target(file)
    timeout, memory = limits if limits is not None else kernel_limits(file)
    preload(modules)
    rfd, wfd = os.pipe()
    try:
        pid = os.fork()
    except OSError:
        os.close(rfd)
        os.close(wfd)
        raise
    if pid == 0:  # pragma: no cover - the child never returns
        os.close(rfd)
        _child(wfd, target, file, memory)
    os.close(wfd)
    try:
        data, status = _collect(rfd, pid, timeout)
    finally:
        os.close(rfd)
    if status is None:
        raise fail(file, None, f"the CAD kernel did not finish reading the {what} file within "
                               f"{timeout:.3g} s (stopped; it hangs on some malformed files)")
    return _explain(file, what, status, data, memory)
