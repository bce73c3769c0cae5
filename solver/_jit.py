"""The one place that imports numba and sets how solver kernels are compiled.

Every compiled kernel in ``solver`` is decorated with :func:`njit` from here, so the policy is
set once:

- ``cache=True``: machine code is written to disk on the first call and loaded by later processes
  (the cold start pays compilation once per kernel and signature, a warm start loads it);
- ``error_model="numpy"``: a division by zero gives inf/nan as the numpy kernels did, instead of
  raising ``ZeroDivisionError`` inside a kernel;
- no ``fastmath``: results equal the numpy oracles to round-off, in a reproducible order.

The cache lives outside the source tree. numba's default is a ``__pycache__`` next to each source
file, i.e. inside the working copy (ignored by git, but shared by every checkout that imports the
same files and removed by ``git clean``); unless ``NUMBA_CACHE_DIR`` is set, :data:`CACHE_DIR` is
``$XDG_CACHE_HOME/icada/numba`` (``~/.cache/icada/numba``), or a per-user folder in the temporary
directory when that is not writable. numba keys each entry by the source file's path, so two
worktrees never share (or overwrite) each other's machine code.

numba checks only the timestamp of the file that defines a kernel, not of the files whose
functions it inlines (``solver.forces._contract``): an edit there would leave stale machine code
in the cache. The cache therefore lives in a subfolder named by a hash of numba's version and the
text of every ``solver`` module that uses this policy, so any edit to kernel code starts a fresh
cache (one cold start) and a stale kernel is never loaded.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numba

__all__ = ["CACHE_DIR", "njit"]


def _source_key() -> str:
    """Hash of numba's version and of every solver module that compiles kernels with this policy."""
    h = hashlib.sha1(numba.__version__.encode())
    root = Path(__file__).resolve().parent
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if path.name == "_jit.py" or b"solver._jit" in text:
            h.update(path.relative_to(root).as_posix().encode() + b"\0" + text)
    return h.hexdigest()[:16]


def _cache_dir() -> str:
    """The numba cache folder: ``NUMBA_CACHE_DIR`` (or a user cache outside the repo) / key."""
    key = _source_key()
    if numba.config.CACHE_DIR:
        bases = [Path(numba.config.CACHE_DIR)]
    else:
        home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        bases = [Path(home) / "icada" / "numba",
                 Path(tempfile.gettempdir()) / f"icada-numba-{os.getuid()}"]
    for base in bases:
        path = base / key
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK):
            return str(path)
    return ""  # numba falls back to its own locators (and warns if none is writable)


#: Where compiled kernels are cached (set before any kernel is decorated).
CACHE_DIR = _cache_dir()
numba.config.CACHE_DIR = CACHE_DIR


def njit(fn=None, **options):
    """``numba.njit`` with the solver's policy (``cache=True``, ``error_model="numpy"``).

    Use as ``@njit`` or ``@njit(inline="always")``; keyword options override the policy.
    """
    policy = {"cache": True, "error_model": "numpy", "fastmath": False, **options}
    if fn is None:
        return lambda f: numba.njit(**policy)(f)
    return numba.njit(**policy)(fn)
