"""Results files as untrusted input, the format-2 series (/outputs, /bodies) and kept results.

Each hostile file is a valid results file changed with h5py the way an attacker (or a damaged
disk) would; the reader must refuse it in one line naming the file, never follow it into another
file, never hang. References: the functions the series were written from (closed forms).
"""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest

from solver.errors import SolverError
from solver.h5safe import MAX_JSON_DEPTH, json_attribute
from solver.results import DrawnBody, ResultWriter, is_complete, read_results

N = 4


def good(path, status="complete", k=5, **kwargs):
    w = ResultWriter(path, **kwargs)
    w.open(N, {"tip": (2,)}, {"method": "HHT", "h": 0.01})
    for i in range(k):
        t = 0.1 * i
        w.append(t, np.full(N, t), np.zeros(N), {"tip": np.array([t, -t])})
    w.close(status)
    return w


def refused(path, match: str) -> str:
    with pytest.raises(SolverError, match=match) as info:
        read_results(path)
    msg = str(info.value)
    assert "\n" not in msg and str(path) in msg
    return msg


def test_outputs_and_bodies_round_trip(tmp_path):
    """b(t) = (sin t, …) and a disc moving along x at 2 m/s turning at 3 rad/s come back exactly."""
    body = DrawnBody("driving", 0.058, 0.01, (0.0, 0.0, 1.0),
                     centre=lambda t, q, v: np.array([2.0 * t, 0.0, 0.0]),
                     angle=lambda t, q, v: 3.0 * t)
    b = (lambda t, q, v: np.sin(t) * np.arange(6.0), (6,))
    good(tmp_path / "r.h5", outputs={"b": b}, bodies=[body])
    r = read_results(tmp_path / "r.h5")
    t = 0.1 * np.arange(5)
    assert r.version == 2
    assert np.array_equal(r.outputs["b"], np.sin(t)[:, None] * np.arange(6.0))
    d = r.bodies["driving"]
    assert d["radius"] == 0.058 and d["width"] == 0.01 and d["axis"].tolist() == [0, 0, 1]
    assert np.array_equal(d["centre"][:, 0], 2.0 * t) and np.array_equal(d["angle"], 3.0 * t)


def test_output_of_a_wrong_shape_is_refused(tmp_path):
    w = ResultWriter(tmp_path / "r.h5", outputs={"b": (lambda t, q, v: np.zeros(3), (4,))})
    w.open(N)
    with pytest.raises(SolverError, match=r"outputs/b has shape \(3,\)"):
        w.append(0.0, np.zeros(N), np.zeros(N))
    w.close()


def test_external_link_and_virtual_dataset_are_not_followed(tmp_path):
    secret = tmp_path / "secret.h5"
    with h5py.File(secret, "w") as f:
        f["times"] = np.arange(3.0)
    for kind in ("elink", "vds", "external"):
        p = tmp_path / f"{kind}.h5"
        good(p)
        with h5py.File(p, "a") as f:
            del f["times"]
            if kind == "elink":
                f["times"] = h5py.ExternalLink(str(secret), "times")
            elif kind == "vds":
                layout = h5py.VirtualLayout((3,), "f8")
                layout[:] = h5py.VirtualSource(str(secret), "times", (3,))
                f.create_virtual_dataset("times", layout)
            else:
                raw = tmp_path / "raw.bin"
                raw.write_bytes(np.arange(5.0).tobytes())
                f.create_dataset("times", (5,), "f8", external=[(str(raw), 0, 40)])
        refused(p, {"elink": "external link", "vds": "virtual dataset",
                    "external": "external files"}[kind])


def test_soft_link_loop_is_refused(tmp_path):
    p = tmp_path / "loop.h5"
    good(p)
    with h5py.File(p, "a") as f:
        f["probes/a"] = h5py.SoftLink("/probes/b")
        f["probes/b"] = h5py.SoftLink("/probes/a")
    refused(p, "soft link")


def test_scalar_times_and_huge_declared_datasets_are_refused(tmp_path):
    p = tmp_path / "scalar.h5"
    good(p)
    with h5py.File(p, "a") as f:
        del f["times"]
        f["times"] = 1.0
    refused(p, "/times must be a 1-D numeric array")
    p = tmp_path / "huge.h5"
    good(p)
    with h5py.File(p, "a") as f:  # chunked and never written: a few bytes on disk, 80 PB declared
        f.create_dataset("outputs/b", (10**13, 1000), "f8", chunks=(1, 1000))
    refused(p, r"declares .* GiB, more than a quarter")


@pytest.mark.parametrize("value, match", [("{not json", "not valid JSON"),
                                          ("[" * 100_000 + "]" * 100_000, "nested deeper"),
                                          ("[" * 100 + "]" * 100, "nested deeper")])
def test_bad_settings_are_refused_in_one_line(tmp_path, value, match):
    p = tmp_path / "s.h5"
    good(p)
    with h5py.File(p, "a") as f:
        f["settings"].attrs["scene"] = value
    refused(p, match)


def test_json_depth_limit_is_exact():
    deep = "[" * MAX_JSON_DEPTH + "]" * MAX_JSON_DEPTH
    assert json_attribute(deep, "x") is not None
    with pytest.raises(SolverError):
        json_attribute("[" + deep + "]", "x")


def test_truncated_file_is_refused_at_once(tmp_path):
    """A SWMR read of a truncated file retries for minutes in HDF5: it must not be reached."""
    p = tmp_path / "r.h5"
    good(p, k=200)
    data = p.read_bytes()
    cuts = (700, len(data) // 2, len(data) - 1)
    for cut in cuts:
        (tmp_path / f"cut{cut}.h5").write_bytes(data[:cut])
    # one child process for all cuts: a hang would be killed by the timeout, not hang the suite
    code = ("from solver.results import read_results\n"
            f"for cut in {cuts!r}:\n"
            "    try:\n"
            f"        read_results({str(tmp_path)!r} + f'/cut{{cut}}.h5')\n"
            "    except ValueError as exc:\n"
            "        print(exc)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    lines = r.stdout.splitlines()
    assert r.returncode == 0 and len(lines) == 3, r.stderr
    for cut, line in zip(cuts, lines, strict=True):
        assert line.endswith(f"cut{cut}.h5: truncated file ({cut} of {len(data)} bytes)")


def test_damaged_metadata_gives_one_line(tmp_path):
    p = tmp_path / "r.h5"
    good(p)
    data = bytearray(p.read_bytes())
    hits = 0
    for pos in range(48, 3000, 97):  # one flipped byte at a time, across the metadata
        m = bytearray(data)
        m[pos] ^= 0xFF
        t = tmp_path / "flip.h5"
        t.write_bytes(bytes(m))
        try:
            read_results(t)
        except SolverError as exc:
            hits += 1
            assert "\n" not in str(exc) and str(t) in str(exc)
    assert hits > 5


def test_failed_run_keeps_the_complete_result(tmp_path):
    p = tmp_path / "r.h5"
    good(p, k=5)
    w = good(p, status="failed: divergence at t = 0.2", k=2)
    assert w.written == tmp_path / "r.partial.h5"
    assert read_results(p).times.size == 5 and is_complete(p)
    assert read_results(w.written).status.startswith("failed")
    w = good(tmp_path / "new.h5", status="failed: x", k=2)  # nothing to keep: the file itself
    assert w.written == tmp_path / "new.h5" and not is_complete(w.written)


def test_sigterm_is_handled_like_ctrl_c_and_keeps_the_complete_result(tmp_path):
    """SIGTERM (``timeout``, batch systems) stops the run at the next output like SIGINT: the
    partial run is closed as failed beside the complete result of an earlier run, the handler is
    restored and no ``.tmp-PID`` file is left."""
    import signal

    from solver.simulate import simulate
    from tests.solver.test_integrators import oscillator

    path = tmp_path / "run.h5"
    good(path, k=7)
    before = signal.getsignal(signal.SIGTERM)

    def probe(t, q, v):
        if t >= 0.5:
            signal.raise_signal(signal.SIGTERM)
        return q[:1]

    writer = ResultWriter(path)
    with pytest.raises(KeyboardInterrupt):
        simulate(oscillator(), (0.0, 2.0), [1.0], [0.0], method="hht", h=0.01,
                 output_times=np.linspace(0.0, 2.0, 21), probes={"x": probe}, writer=writer)
    assert signal.getsignal(signal.SIGTERM) is before
    assert writer.written == tmp_path / "run.partial.h5"
    part = read_results(writer.written)
    assert part.status.startswith("failed: KeyboardInterrupt")
    assert np.allclose(part.times, np.linspace(0.0, 0.4, 5))
    assert read_results(path).times.size == 7 and is_complete(path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5", "run.partial.h5"]
