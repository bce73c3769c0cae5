"""Design studies (icada.sweep, ``icada sweep``): designs, run ids, the table, and a real study of
a tiny flexible pendulum on the local Dask cluster, on a scheduler + two workers started here as
separate processes on loopback, and resumed after deleting, corrupting or interrupting runs.

References: the rigid-rod pendulum released horizontally, θ'' = 3g cos θ / (2L) (solve_ivp at
rtol 1e-12), which the cable approaches as E grows; Latin-hypercube strata; numpy statistics.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from icada.cli import main
from icada.sweep import SweepError, design, parse_vary, plan, read_table, run_id, run_study, sweep
from icada.sweep.runner import output_columns, parse_outputs, summarise
from icada.sweep.study import completed, resolved_document
from icada.sweep.table import make_table, write_table

SCENE = Path(__file__).resolve().parents[1] / "samples" / "sweeps" / "pendulum.toml"
#: Six stiffnesses, one of them impossible (a bad parameter the study must record and survive).
E_VALUES = [1e9, 2e9, 4e9, -1, 8e9, 1.6e10]
VARY = {"material.E": E_VALUES}
#: Columns that differ between two executions of the same run.
TIMING = ("wall_time",)


def rigid_tip(t_end: float = 0.05, L: float = 1.0, g: float = 9.81) -> np.ndarray:
    """Tip of a rigid rod pinned at one end, released horizontally: (x, y) at t_end (m)."""
    from scipy.integrate import solve_ivp

    s = solve_ivp(lambda t, y: [y[1], 1.5 * g / L * np.cos(y[0])], (0.0, t_end), [0.0, 0.0],
                  rtol=1e-12, atol=1e-14)
    th = s.y[0, -1]
    return np.array([L * np.cos(th), -L * np.sin(th)])


def same_table(a: np.ndarray, b: np.ndarray, rtol: float = 0.0) -> None:
    assert a.dtype.names == b.dtype.names
    for name in a.dtype.names:
        if name in TIMING:
            continue
        if a.dtype[name].kind == "f":
            np.testing.assert_allclose(a[name], b[name], rtol=rtol, atol=0, equal_nan=True,
                                       err_msg=name)
        else:
            assert list(a[name]) == list(b[name]), name


# ------------------------------------------------------------------------------ values, designs
def test_parse_vary_lists_ranges_logs():
    assert parse_vary("geometry.n_elements=2,4,8").values == (2, 4, 8)
    assert parse_vary("a.b=1:2:3").values == (1.0, 1.5, 2.0)
    assert parse_vary("a.b=2:8:4").values == (2, 4, 6, 8)  # integer ends, integer values
    assert parse_vary("a.b=2:9:3").values == (2.0, 5.5, 9.0)  # not all integers: floats
    np.testing.assert_allclose(parse_vary("a.b=log:1e-3:10:5").values, [1e-3, 1e-2, 0.1, 1, 10],
                               rtol=1e-14)
    p = parse_vary("loads.tip.value=[0,-5],[0,-10]")
    assert p.values == ([0, -5], [0, -10])
    assert parse_vary("force.model=cable-eb,simplified-eb").values == ("cable-eb", "simplified-eb")
    assert parse_vary("a.b", [np.float64(1.5), 2]).values == (1.5, 2)
    assert type(parse_vary("a.b", [np.float64(1.5)]).values[0]) is float


@pytest.mark.parametrize("text, match", [
    ("material.E", "expected KEY=VALUES"),
    ("E=1,2", "dotted path"),
    ("a.b=", "no values"),
    ("a.b=1:2:0", "NUM must be an integer >= 1"),
    ("a.b=1:x:3", "'x' is not a number"),
    ("a.b=log:0:1:3", "log range ends must be > 0"),
    ("a.b=1:2:3:4", "a range is START:STOP:NUM"),
])
def test_parse_vary_errors_are_one_line(text, match):
    with pytest.raises(SweepError, match=match) as err:
        parse_vary(text)
    assert "\n" not in str(err.value)


def test_grid_and_zip_designs():
    a, b = parse_vary("x.a=1,2,3"), parse_vary("x.b=10,20")
    grid = design([a, b], "grid")
    assert grid == [{"x.a": i, "x.b": j} for i in (1, 2, 3) for j in (10, 20)]  # last fastest
    c = parse_vary("x.c=7,8,9")
    assert design([a, c], "zip") == [{"x.a": 1, "x.c": 7}, {"x.a": 2, "x.c": 8},
                                      {"x.a": 3, "x.c": 9}]
    with pytest.raises(SweepError, match="x.a has 3, x.b has 2"):
        design([a, b], "zip")
    with pytest.raises(SweepError, match="needs NUM"):
        design([parse_vary("x.a=0:1")], "grid")
    with pytest.raises(SweepError, match="--lhs needs the 'samples' design"):
        design([a], "grid", samples=3)


def test_samples_are_a_latin_hypercube():
    n = 40
    params = [parse_vary("x.lin=-2.0:3.0"), parse_vary("x.log=log:1e-2:1e2"),
              parse_vary("x.int=1:4"), parse_vary("x.pick=a,b")]
    pts = design(params, "samples", samples=n, seed=7)
    lin = np.array([p["x.lin"] for p in pts])
    log = np.array([p["x.log"] for p in pts])
    # one sample in each of the n equal strata of the range (log strata for the log range)
    assert sorted(np.floor((lin + 2.0) / 5.0 * n).astype(int)) == list(range(n))
    assert sorted(np.floor((np.log10(log) + 2.0) / 4.0 * n).astype(int)) == list(range(n))
    ints = [p["x.int"] for p in pts]
    assert all(type(i) is int for i in ints)
    assert np.bincount(ints, minlength=5)[1:].tolist() == [10, 10, 10, 10]  # strata → equal counts
    assert sorted({p["x.pick"] for p in pts}) == ["a", "b"]
    assert design(params, "samples", samples=n, seed=7) == pts
    assert design(params, "samples", samples=n, seed=8) != pts


# --------------------------------------------------------------------------------- plan, run ids
def test_run_id_is_the_hash_of_the_resolved_scene():
    doc = {"material": {"E": 1.0, "rho": 2.0}, "output": {"t_end": 1.0}}
    ov = {"material.E": 3.0, "gravity.g": [0.0, -9.81]}
    want = {"material": {"E": 3.0, "rho": 2.0}, "output": {"t_end": 1.0},
            "gravity": {"g": [0.0, -9.81]}}
    assert resolved_document(doc, ov) == want and doc["material"]["E"] == 1.0
    text = json.dumps(want, sort_keys=True, separators=(",", ":"))
    assert run_id(doc, ov) == hashlib.sha256(text.encode()).hexdigest()[:16]
    assert run_id(doc, dict(reversed(ov.items()))) == run_id(doc, ov)
    assert run_id(doc, {"material.E": np.float64(3.0)}) == run_id(doc, {"material.E": 3.0})
    assert run_id({**doc, "output": {"t_end": 2.0}}, ov) != run_id(doc, ov)  # edited base scene


@pytest.mark.parametrize("key, match", [
    ("materal.E", r"unknown table \[materal\]"),
    ("material.Young", r"'Young' is not a key of \[material\]"),
    ("probes.foo.at", r"the scene has no \[probes.foo\] \(it has: tip, energy\)"),
    ("material", "dotted path"),
    ("probes.tip", "names a whole table"),
])
def test_plan_refuses_keys_naming_nothing(tmp_path, key, match):
    with pytest.raises(SweepError, match=match):
        plan(SCENE, {key: [1, 2]}, directory=tmp_path)


def test_plan_accepts_keys_left_at_their_default(tmp_path):
    study = plan(SCENE, ["material.nu=0,0.3", "joints.pin.kind=r"], directory=tmp_path)
    assert [r.overrides for r in study.runs] == [
        {"material.nu": 0, "joints.pin.kind": "r"}, {"material.nu": 0.3, "joints.pin.kind": "r"}]
    with pytest.raises(SweepError, match="repeat the same parameters"):
        plan(SCENE, {"material.E": [1e9, 1e9]}, directory=tmp_path)


# ------------------------------------------------------------------------------ outputs, table
def test_output_statistics_against_numpy():
    rng = np.random.default_rng(0)
    tip, e = rng.normal(size=(9, 2)), rng.normal(size=(9, 1))
    cols = output_columns({"tip": tip, "e": e}, parse_outputs(["end", "tip.1:max,absmax"]))
    assert cols == {"tip.0.end": tip[-1, 0], "tip.1.end": tip[-1, 1], "tip.1.max": tip[:, 1].max(),
                    "tip.1.absmax": np.abs(tip[:, 1]).max(), "e.end": e[-1, 0]}
    assert output_columns({"e": e}, parse_outputs(["mean"])) == {"e.mean": e.mean()}
    with pytest.raises(SweepError, match="unknown statistic 'median'"):
        parse_outputs(["tip:median"])


def test_table_round_trips_through_csv_and_hdf5(tmp_path):
    study = plan(SCENE, ["material.E=1e9,2e9,3e9", "force.model=cable-eb,simplified-eb"],
                 directory=tmp_path)
    ok = {"status": "complete", "error": "", "steps": 50, "wall_time": 0.25, "t_reached": 0.05,
          "warnings": 2, "outputs": {"tip.1.end": -0.0125}}
    bad = {"status": "failed", "error": "pendulum.toml: [material] E ünicode", "steps": -1,
           "wall_time": float("nan"), "t_reached": float("nan"), "warnings": 0, "outputs": {}}
    table = make_table(study.runs, study.keys, {0: ok, 3: bad})
    assert list(table["status"]) == ["complete", "pending", "pending", "failed", "pending",
                                     "pending"]
    assert table["material.E"].dtype == np.float64 and table["force.model"].dtype.kind == "U"
    write_table(table, tmp_path, {"scene": str(SCENE)})
    back, meta = read_table(tmp_path)
    same_table(table, back)
    assert meta == {"scene": str(SCENE)}
    with open(tmp_path / "study.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["tip.1.end"]) for r in rows[:1]] == [-0.0125]
    assert rows[3]["error"] == bad["error"] and rows[1]["status"] == "pending"
    assert [r["id"] for r in rows] == [r.id for r in study.runs]


def test_summary_of_a_diverged_run_file(tmp_path):
    """A file closed as failed (what simulate does on divergence): failed row, NaN outputs."""
    from solver.results import ResultWriter

    path = tmp_path / "run.h5"
    w = ResultWriter(path)
    w.open(3, {"tip": (2,)})
    for t in (0.0, 0.1, 0.2):
        w.append(t, np.zeros(3), np.zeros(3), {"tip": np.array([1.0, -t])})
    w.close("failed: divergence at t = 0.25: non-finite forces\n(Newton)", {"steps": 7,
                                                                             "wall_time": 0.5})
    row = summarise(path, ["tip"], parse_outputs(["end"]))
    assert row["status"] == "failed" and row["error"] == ("divergence at t = 0.25: non-finite "
                                                          "forces (Newton)")
    assert (row["steps"], row["wall_time"], row["t_reached"]) == (7, 0.5, 0.2)
    assert set(row["outputs"]) == {"tip.0.end", "tip.1.end"}
    assert all(np.isnan(v) for v in row["outputs"].values())
    assert not completed(path, "0" * 16)


# --------------------------------------------------------------------------- real studies (Dask)
@pytest.fixture(scope="module")
def local_study(tmp_path_factory):
    """The six-run study on the default scheduler (a local Dask cluster, one worker per core)."""
    d = tmp_path_factory.mktemp("local")
    seen = []
    table = sweep(SCENE, VARY, directory=d, n_workers=2, progress=seen.append, as_frame=False)
    return d, table, seen


def test_local_study_records_the_failure_and_runs_the_rest(local_study):
    d, table, seen = local_study
    assert len(table) == 6 and list(table["material.E"]) == [float(e) for e in E_VALUES]
    status = list(table["status"])
    assert status == ["complete"] * 3 + ["failed"] + ["complete"] * 2
    bad = table[3]
    assert "[material] E must be > 0" in bad["error"] and "\n" not in bad["error"]
    assert np.isnan(bad["tip.1.end"]) and bad["steps"] == -1
    ok = table[table["status"] == "complete"]
    assert np.all(ok["steps"] == 50) and np.all(ok["t_reached"] == 0.05)
    assert np.all(ok["wall_time"] > 0) and np.all(table["warnings"] == 0)
    # progress: one report per run, counting done / failed, ETA 0 at the end
    assert [p.done for p in seen] == list(range(1, 7)) and seen[-1].failed == 1
    assert seen[-1].eta == 0.0 and seen[-1].executed == 6 and seen[-1].reused == 0
    # files: one per complete run, named by the run id; the table on disk equals the return
    assert sorted(p.name for p in d.glob("*.h5") if p.name != "study.h5") == sorted(
        f"{i}.h5" for i in ok["id"])
    same_table(read_table(d)[0], table)
    with open(d / "study.csv", encoding="utf-8") as fh:
        assert len(list(csv.DictReader(fh))) == 6


def test_local_study_physics_approaches_the_rigid_pendulum(local_study):
    _, table, _ = local_study
    ok = table[table["status"] == "complete"]
    rigid = rigid_tip()
    err = np.abs(ok["tip.1.end"] - rigid[1])
    assert np.all(np.diff(err) < 0)  # stiffer cable, closer to the rigid rod
    assert err[-1] < 3e-3 * abs(rigid[1])  # E = 1.6e10 Pa: within 0.3 % (measured 0.08 %)
    assert abs(ok["tip.0.end"][-1] - rigid[0]) < 1e-5
    # HHT (alpha = -0.05) conserves the total energy (zero at rest) to 1e-4 of the potential
    assert np.all(np.abs(ok["energy.3.end"]) < 1e-4 * np.abs(ok["energy.2.end"]))


def test_study_on_a_scheduler_with_two_worker_processes(local_study, tmp_path):
    """`dask scheduler` + two `dask worker` processes on 127.0.0.1: the same table as locally."""
    from distributed import Client

    _, local_table, _ = local_study
    sched_file = tmp_path / "scheduler.json"
    dask = [sys.executable, "-m", "dask"]
    common = ["--no-dashboard", "--host", "127.0.0.1"]
    procs = [subprocess.Popen([*dask, "scheduler", "--port", "0", "--scheduler-file",
                               str(sched_file), *common], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, "dask scheduler exited"
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(subprocess.Popen(
                [*dask, "worker", address, "--nworkers", "1", "--nthreads", "1", *common,
                 "--local-directory", str(tmp_path / f"w{i}")],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            pids = set(client.run(os.getpid).values())
            assert len(pids) == 2 and os.getpid() not in pids
        remote = sweep(SCENE, VARY, scheduler=address, directory=tmp_path / "study",
                       as_frame=False)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
    same_table(remote, local_table)


def test_resume_runs_only_what_is_missing(local_study, tmp_path):
    d0, local_table, _ = local_study
    d = tmp_path / "study"
    shutil.copytree(d0, d)
    ids = list(local_table["id"])
    (d / f"{ids[1]}.h5").unlink()  # a deleted run
    (d / f"{ids[4]}.h5").write_bytes(b"not hdf5")  # a run killed while its file was moved
    (d / f"{ids[4]}.h5.part").write_bytes(b"junk")  # leftovers of a killed writer
    (d / f"{ids[4]}.h5.part.tmp-99999").write_bytes(b"junk")
    mtimes = {i: (d / f"{i}.h5").stat().st_mtime_ns for i in (ids[0], ids[2], ids[5])}
    table, prog = run_study(plan(SCENE, VARY, directory=d), scheduler="serial")
    assert (prog.reused, prog.executed) == (3, 3)  # runs 1, 4 and the failed run 3
    assert {i: (d / f"{i}.h5").stat().st_mtime_ns for i in mtimes} == mtimes
    same_table(table, local_table, rtol=1e-12)  # serial in this process vs worker processes
    assert completed(d / f"{ids[4]}.h5", ids[4]) and not completed(d / f"{ids[4]}.h5", ids[0])
    assert not list(d.glob("*.part*"))  # the leftovers were removed
    _, again = run_study(plan(SCENE, VARY, directory=d), scheduler="serial")
    assert (again.reused, again.executed) == (5, 1)


def test_interrupted_study_keeps_its_table_and_resumes(tmp_path):
    vary = {"material.E": [2e9, 4e9, 8e9]}

    def stop_after_one(p):
        if p.executed == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep(SCENE, vary, scheduler="serial", directory=tmp_path, progress=stop_after_one)
    partial, _ = read_table(tmp_path)
    assert list(partial["status"]) == ["complete", "pending", "pending"]
    table, prog = run_study(plan(SCENE, vary, directory=tmp_path), scheduler="serial")
    assert (prog.reused, prog.executed, prog.failed) == (1, 2, 0)
    assert list(table["status"]) == ["complete"] * 3
    np.testing.assert_array_equal(table["tip.1.end"][:1], partial["tip.1.end"][:1])
    # the package is callable (icada.sweep(...)); everything is reused now, nothing runs
    import icada.sweep

    seen = []
    again = icada.sweep(SCENE, vary, scheduler="serial", directory=tmp_path, as_frame=False,
                        progress=seen.append)
    same_table(again, table)
    assert seen == [] and (tmp_path / "study.csv").exists()


def test_ctrl_c_on_the_local_cluster_then_resume(tmp_path):
    """SIGINT to a running `icada sweep` (local cluster, one worker) after its first run: exit
    130, a table with the finished runs, and a second study runs only the others. Each run swings
    for 4 s (a few seconds of wall time) so the interrupt lands while the study is running."""
    argv = [sys.executable, "-m", "icada.cli", "sweep", str(SCENE), "--vary",
            "material.E=2e9,4e9,8e9", "--set", "output.t_end=4.0", "--workers", "1", "-o",
            str(tmp_path)]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while not list(tmp_path.glob("*.h5.part")) and not list(tmp_path.glob("[0-9a-f]*.h5")):
            assert proc.poll() is None and time.monotonic() < deadline, "no run started"
            time.sleep(0.1)
        while len([p for p in tmp_path.glob("*.h5") if p.name != "study.h5"]) < 1:
            assert proc.poll() is None and time.monotonic() < deadline, "no run finished"
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 130 and "icada: interrupted" in err
    # no traceback on the way out (an interrupt must not be swallowed nor leave a late cancel)
    assert "Traceback" not in err and "Exception ignored" not in err, err
    partial, _ = read_table(tmp_path)
    n_done = int(np.sum(partial["status"] == "complete"))
    # (the first file may appear just before its result reaches the client: n_done may be 0)
    assert n_done < 3 and set(partial["status"]) <= {"complete", "pending"}
    table, prog = run_study(plan(SCENE, ["material.E=2e9,4e9,8e9"], directory=tmp_path,
                                 fixed={"output.t_end": 4.0}), scheduler="serial")
    # a run the worker was inside when the client stopped may still have been completed by it
    assert prog.reused >= max(n_done, 1) and prog.reused + prog.executed == 3
    assert list(table["status"]) == ["complete"] * 3 and np.all(table["t_reached"] == 4.0)


# ----------------------------------------------------------------------------------------- CLI
def test_cli_json_and_exit_codes(tmp_path, capsys):
    argv = ["sweep", str(SCENE), "--vary", "material.E=2e9,-1", "--scheduler", "serial",
            "--stat", "tip.1:end,min", "-o", str(tmp_path), "--json"]
    assert main(argv) == 1  # one run failed
    out = json.loads(capsys.readouterr().out)
    assert (out["runs"], out["failed"], out["executed"]) == (2, 1, 2)
    rows = out["table"]
    assert [r["status"] for r in rows] == ["complete", "failed"]
    assert rows[1]["tip.1.end"] is None and "E must be > 0" in rows[1]["error"]
    assert rows[0]["tip.1.min"] <= rows[0]["tip.1.end"] < 0
    assert set(rows[0]) >= {"run", "id", "material.E", "steps", "wall_time", "t_reached"}
    assert main(argv[:-1]) == 1  # text mode, everything reused
    text = capsys.readouterr().out
    assert "2 runs: 1 complete, 1 failed, 1 reused, 1 executed" in text and "run 1 (" in text
    assert main(["sweep", str(SCENE), "--vary", "material.Young=1", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("icada: error: ") and "'Young' is not a key" in err
    assert len(err.splitlines()) == 1
    assert main(["sweep", str(SCENE), "--vary", "material.E=1:2:3", "--zip", "--lhs", "2"]) == 2
    assert main(["sweep", str(SCENE), "--vary", "material.E=1", "--scheduler", "lcoal", "-o",
                 str(tmp_path / "typo")]) == 2
    assert "--scheduler 'lcoal': expected local, serial or an address" in capsys.readouterr().err
    assert os.path.isdir(tmp_path)


def test_cli_samples_with_a_key_set_for_every_run(tmp_path, capsys):
    argv = ["sweep", str(SCENE), "--vary", "material.E=log:1e9:1e10", "--lhs", "2",
            "--seed", "3", "--set", "output.t_end=0.01", "--scheduler", "serial", "-o",
            str(tmp_path), "--json"]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)["table"]
    assert [r["t_reached"] for r in rows] == [0.01, 0.01] and [r["steps"] for r in rows] == [10, 10]
    strata = sorted(int(np.floor(2 * (np.log10(r["material.E"]) - 9))) for r in rows)
    assert strata == [0, 1]  # one sample in each half of the log range
    _, meta = read_table(tmp_path)
    assert meta["mode"] == "samples"
    assert meta["parameters"] == {"material.E": "log:1000000000:10000000000"}
    assert main([*argv[:-1], "--set", "output.t_end=0.01,0.02"]) == 2
    assert "--set 'output.t_end=0.01,0.02': give exactly one value" in capsys.readouterr().err


def test_runs_finished_while_interrupted_are_not_pending(tmp_path):
    """A worker may finish a run while the client is interrupted, before its row arrives: the
    table written on the way out reads the complete file and marks that run complete."""
    from icada.sweep.runner import execute, parse_outputs

    study = plan(SCENE, {"material.E": [2e9, 4e9, 8e9]}, directory=tmp_path)
    last = study.runs[2]

    def a_worker_finishes_the_last_then_ctrl_c(p):
        execute(str(study.scene), study.document, last, str(study.path(last)),
                parse_outputs(("end",)))
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(study, scheduler="serial", progress=a_worker_finishes_the_last_then_ctrl_c)
    partial, _ = read_table(tmp_path)
    assert list(partial["status"]) == ["complete", "pending", "complete"]
