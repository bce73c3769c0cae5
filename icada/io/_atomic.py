"""Atomic file writing: a temporary file next to the target, then :func:`os.replace`."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write_text", "atomic_write_with"]


def _tmp_path(path: Path) -> Path:
    # Same directory as the target, so os.replace is a rename on one file system; the suffix is
    # kept last because OpenCascade and rhino3dm choose the format from it.
    return path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")


def atomic_write_with(path: Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp)`` to create a temporary file, then rename it over `path`.

    The temporary file is removed if `write` raises, so a failed write never leaves a partial
    target behind.
    """
    path = Path(path)
    tmp = _tmp_path(path)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    """Write `text` (UTF-8) to `path` atomically."""

    def _write(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())

    return atomic_write_with(path, _write)
