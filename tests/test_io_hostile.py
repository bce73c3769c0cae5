"""Hostile CAD files (issue 15): what crashed, hung or was misread by OpenCascade is refused in one
line, and the isolated kernel turns crashes and hangs into one-line errors.

The files come from tests/data/make_hostile.py; its ``KERNEL_FATE`` says what the bare kernel does
with each, and :func:`test_bare_kernel_fate` checks that claim through the isolated kernel (so a
crash here cannot take pytest with it).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from icada.errors import CadReadError
from icada.io import read
from icada.io._kernel import run_isolated
from tests.data.make_hostile import KERNEL_FATE

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = ROOT / "tests" / "data" / "hostile"
FILES = sorted(HOSTILE.iterdir())
NEEDLES = {
    "pole_count_negative.brep": "pole count -1 is out of range",
    "pole_count_huge.brep": "pole count 1e+09 is out of range",
    "no_vertex_tolerance.brep": "TShapes record at line 15: needs a tolerance line",
    "upper_index_huge.iges": "DE1: degree 3 and upper index 1000000 out of range",
    "record_cut_short.iges": "DE1: the B-spline record has 51 parameters",
    "unknown_entity_type.iges": "DE1: unknown IGES entity type 999",
    "knot_count_off_by_one.iges": "DE1: the B-spline record has 65 parameters",
    "missing_points.iges": "DE1: parameter 56 of the B-spline record is empty",
    "nan_coordinate.iges": "DE1: parameter 36 of the B-spline record 'NaN' is not a finite",
    "duplicate_entity_id.step": "entity #18: is defined twice",
    "self_referencing_trim.step": "entity #16: refers back to itself",
    "reference_loop.step": "entity #16: refers back to itself (a reference loop through #17)",
    "dropped_entity.step": "returned 2 curve(s) but the file's records hold 3",
    "duplicated_subshape_line.brep": "one root shape reference '+k 0' (k in 1..8) must end",
    "infinite_edge_range.brep": "non-numeric or non-finite geometry at line 49",
}


def _kernel(path: Path):  # type: ignore[no-untyped-def]
    from icada.io.occ import _read_brep_kernel, _read_iges_kernel
    from icada.io.step import _read_step_kernel

    return {".brep": _read_brep_kernel, ".iges": _read_iges_kernel,
            ".step": _read_step_kernel}[path.suffix]


def test_every_issue_case_is_kept():
    assert {p.name for p in FILES} == set(KERNEL_FATE) == set(NEEDLES)


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_hostile_file_is_refused_in_one_line(path):
    with pytest.raises(CadReadError) as info:
        read(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{path}: ")
    assert NEEDLES[path.name] in msg, msg


@pytest.mark.parametrize("path", FILES, ids=[p.name for p in FILES])
def test_bare_kernel_fate(path):
    """What OpenCascade does without icada's checks, read in the isolated child."""
    fate = KERNEL_FATE[path.name]
    limits = (1.0 if fate == "hang" else 20.0, 2.0**30)
    try:
        out = run_isolated(str(path), path.suffix, _kernel(path), limits)
        out = out[0] if isinstance(out, tuple) else out
        model = out.model() if hasattr(out, "curves") else out  # a RawModel: built in the parent
    except CadReadError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith(f"{path}: ")
        got = ("crash" if "crashed (signal 11, SIGSEGV)" in msg else
               "hang" if "did not finish" in msg else "refuse")
    else:
        got = "misread"  # the kernel returned geometry for a defective file
        assert model.entities
    assert got == fate


def test_crash_becomes_exit_2_with_one_line(tmp_path):
    """The CLI on a kernel crash, with the record checks switched off to reach the kernel."""
    path = HOSTILE / "pole_count_negative.brep"
    code = textwrap.dedent(f"""
        import sys
        import icada.io.occ as occ
        from icada.io._precheck import FileCounts
        occ.check_brep = lambda file: FileCounts()
        from icada.cli import main
        sys.exit(main(["inspect", {str(path)!r}]))
    """)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120, cwd=tmp_path)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.splitlines() == [
        f"icada: error: {path}: the CAD kernel crashed (signal 11, SIGSEGV) reading the BREP file"]


def _sleep(file: str) -> None:
    time.sleep(30)


def _segfault(file: str) -> None:
    os.kill(os.getpid(), signal.SIGSEGV)


def _hog(file: str) -> bytes:
    return bytes(2**33)  # 8 GiB: over the 256 MiB limit below


def _refuse(file: str) -> None:
    raise CadReadError(f"{file}: entity x: bad")


def test_isolation_reports_timeout_signal_memory_and_errors():
    t0 = time.perf_counter()
    with pytest.raises(CadReadError, match=r"^f\.step: the CAD kernel did not finish reading the "
                                           r"STEP file within 0\.3 s"):
        run_isolated("f.step", "STEP", _sleep, (0.3, 2.0**28))
    assert time.perf_counter() - t0 < 5.0  # killed at the limit, not waited for
    with pytest.raises(CadReadError, match=r"^f\.step: the CAD kernel crashed \(signal 11, "
                                           r"SIGSEGV\) reading the STEP file$"):
        run_isolated("f.step", "STEP", _segfault, (20.0, 2.0**28))
    with pytest.raises(CadReadError, match=r"needed more than its memory limit \(0\.25 GB\)"):
        run_isolated("f.step", "STEP", _hog, (20.0, 2.0**28))
    with pytest.raises(CadReadError, match=r"^f\.step: entity x: bad$"):
        run_isolated("f.step", "STEP", _refuse, (20.0, 2.0**28))
    assert run_isolated("f.step", "STEP", len, (20.0, 2.0**28)) == len("f.step")
