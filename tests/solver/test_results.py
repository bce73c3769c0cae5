"""HDF5 results: exact round trip, crash safety (killed writer), failure and interrupt status."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest

from solver.errors import SolverError
from solver.results import FORMAT_VERSION, ResultWriter, read_results
from solver.simulate import simulate
from solver.system import LinearSystem
from tests.references.toy_systems import chain_system


def test_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(1)
    times = np.cumsum(rng.random(300))
    q, v, p = rng.normal(size=(300, 5)), rng.normal(size=(300, 5)), rng.normal(size=(300, 2, 3))
    path = tmp_path / "r.h5"
    with ResultWriter(
        path, mesh_writer=lambda g: g.create_dataset("nodes", data=np.eye(3)), block=64
    ) as w:
        w.open(5, {"tip": (2, 3)}, {"method": "HHT", "h": 1e-3, "alpha": -0.2})
        for k in range(300):
            w.append(times[k], q[k], v[k], {"tip": p[k]})
        assert w.partial_path.exists() and not path.exists()
    assert path.exists() and not w.partial_path.exists()
    r = read_results(path)
    assert r.status == "complete" and r.attrs["format_version"] == FORMAT_VERSION
    np.testing.assert_array_equal(r.times, times)
    np.testing.assert_array_equal(r.q, q)
    np.testing.assert_array_equal(r.v, v)
    np.testing.assert_array_equal(r.probes["tip"][0], times)
    np.testing.assert_array_equal(r.probes["tip"][1], p)
    assert r.settings == {"method": "HHT", "h": 1e-3, "alpha": -0.2}
    with h5py.File(path) as f:
        np.testing.assert_array_equal(f["mesh/nodes"], np.eye(3))
        assert f["q"].chunks == (256, 5) and f["q"].compression is None


def test_simulate_writes_a_complete_file(tmp_path):
    path = tmp_path / "sim.h5"
    system = chain_system(4, damping=0.05)
    q0 = np.array([0.0, 0.0, 0.0, 0.1])
    res = simulate(
        system,
        (0.0, 2.0),
        q0,
        None,
        "hht",
        output_times=np.linspace(0, 2, 41),
        writer=ResultWriter(path, block=16),
        probes={"tip": lambda t, q, v: q[-1]},
        h=0.01,
    )
    r = read_results(path)
    assert r.status == "complete"
    np.testing.assert_array_equal(r.times, res.t)
    np.testing.assert_array_equal(r.q, res.q)
    np.testing.assert_array_equal(r.probes["tip"][1], res.q[:, -1])
    assert r.attrs["steps"] == res.counters["steps"] == 200
    assert r.settings["method"] == "HHT" and r.settings["h"] == 0.01


class Breaks(LinearSystem):
    def _forces(self, t, q, v):
        return super()._forces(t, q, v) * (np.inf if t > 0.5 else 1.0)


def test_failed_run_is_labelled_and_holds_no_nonfinite_values(tmp_path):
    path = tmp_path / "fail.h5"
    res = simulate(
        Breaks(np.eye(2), np.diag([1.0, 4.0])),
        (0.0, 1.0),
        [1.0, 1.0],
        None,
        "genalpha",
        output_times=np.linspace(0, 1, 11),
        writer=ResultWriter(path),
        h=0.01,
    )
    assert not res.success
    r = read_results(path)
    # Non-finite forces also halve the step (down to the minimum) before the run gives up.
    assert r.status.startswith("failed: divergence at t = 0.5000")
    assert "non-finite forces" in r.status and "minimum" in r.status
    np.testing.assert_array_equal(r.times, np.linspace(0, 0.5, 6))
    assert np.all(np.isfinite(r.q)) and np.all(np.isfinite(r.v))


def test_interrupt_leaves_a_labelled_final_file(tmp_path):
    path = tmp_path / "int.h5"

    def probe(t, q, v):
        if t > 0.35:
            raise KeyboardInterrupt
        return q

    with pytest.raises(KeyboardInterrupt):
        simulate(
            chain_system(2),
            (0.0, 1.0),
            [0.0, 1.0],
            None,
            "hht",
            output_times=np.linspace(0, 1, 11),
            writer=ResultWriter(path),
            probes={"q": probe},
            h=0.01,
        )
    r = read_results(path)
    assert r.status == "failed: KeyboardInterrupt: "
    np.testing.assert_allclose(r.times, [0.0, 0.1, 0.2, 0.3])


WRITER = textwrap.dedent("""
    import sys, time
    import numpy as np
    from solver.results import ResultWriter
    w = ResultWriter(sys.argv[1], block=10, flush_interval=1e9)
    w.open(3, {"p": (2,)}, {"dt": 0.1})
    print(w.partial_path, flush=True)
    for k in range(10**7):
        w.append(0.1 * k, np.full(3, k), -np.full(3, k), {"p": [k, 2 * k]})
        if k == 45:
            print("ready", flush=True)
        time.sleep(1e-4)
""")


def test_file_is_readable_after_the_writer_is_killed(tmp_path):
    path = tmp_path / "crash.h5"
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True
    )
    partial = proc.stdout.readline().strip()
    assert proc.stdout.readline().strip() == "ready"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.stdout.close()
    assert not path.exists()
    r = read_results(partial)
    assert r.status == "running"
    k = r.times.size
    assert k >= 40 and k % 10 == 0  # whole blocks only, at least those flushed before "ready"
    np.testing.assert_array_equal(r.q, np.repeat(np.arange(k, dtype=float)[:, None], 3, axis=1))
    np.testing.assert_array_equal(r.v, -r.q)
    np.testing.assert_array_equal(r.probes["p"][1][:, 1], 2.0 * np.arange(k))
    assert r.settings == {"dt": 0.1}


def test_writer_refuses_nonfinite_values(tmp_path):
    w = ResultWriter(tmp_path / "nan.h5")
    w.open(2)
    with pytest.raises(SolverError, match="non-finite v at t = 0.5"):
        w.append(0.5, np.zeros(2), np.array([0.0, np.nan]))
    w.close()
    assert read_results(tmp_path / "nan.h5").times.size == 0


def test_unwritable_location_is_a_one_line_error(tmp_path):
    with pytest.raises(SolverError, match="no-such-dir/r.h5: cannot create the file"):
        ResultWriter(tmp_path / "no-such-dir" / "r.h5").open(2)


def test_reader_rejects_other_files(tmp_path):
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f.attrs["format"] = "something"
    with pytest.raises(SolverError, match="other.h5: not an icada-results file"):
        read_results(tmp_path / "other.h5")
    with pytest.raises(SolverError, match="no such file"):
        read_results(tmp_path / "missing.h5")
