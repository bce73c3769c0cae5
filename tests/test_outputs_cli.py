"""``-o`` never destroys an input or a file icada did not write; one flag vocabulary; exits.

Each refusal must come before any work (no results file, the refused path unchanged byte for
byte) in one stderr line with exit code 2.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

from icada.cli import main
from tests.test_plot_cli import SHAKE

SAMPLES = Path(__file__).resolve().parents[1] / "samples"


@pytest.fixture
def scene(tmp_path):
    p = tmp_path / "shake.toml"
    p.write_text(SHAKE)
    return p


def _refused(capsys, argv, match: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("icada: error: ") and match in err, err


def test_output_equal_to_an_input_is_refused(tmp_path, scene, capsys):
    before = scene.read_bytes()
    _refused(capsys, ["simulate", str(scene), "-o", str(scene)], "is an input of this command")
    assert scene.read_bytes() == before
    chain = tmp_path / "chain_swing.toml"
    shutil.copy(SAMPLES / "chain_swing.toml", chain)
    shutil.copy(SAMPLES / "chain.step", tmp_path / "chain.step")
    cad = (tmp_path / "chain.step").read_bytes()
    _refused(capsys, ["simulate", str(chain), "-o", str(tmp_path / "chain.step")],
             "is an input of this command")
    assert (tmp_path / "chain.step").read_bytes() == cad


def test_directory_foreign_file_and_missing_folder_are_refused(tmp_path, scene, capsys):
    _refused(capsys, ["simulate", str(scene), "-o", str(tmp_path)], "is a directory")
    notes = tmp_path / "notes.h5"
    notes.write_text("my notes")
    _refused(capsys, ["simulate", str(scene), "-o", str(notes)], "not a file icada wrote")
    assert notes.read_text() == "my notes"
    _refused(capsys, ["simulate", str(scene), "-o", str(tmp_path / "no" / "r.h5")],
             "does not exist")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.h5", "shake.toml"]


def test_replacing_a_result_is_said_and_stale_partials_are_removed(tmp_path, scene, capsys):
    out = tmp_path / "r.h5"
    assert main(["simulate", str(scene), "-o", str(out), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    stale = tmp_path / f"r.h5.tmp-{dead}"
    stale.write_bytes(b"partial")
    mine = tmp_path / f"r.h5.tmp-{os.getpid()}x"  # not a PID suffix: left alone
    mine.write_bytes(b"x")
    assert main(["simulate", str(scene), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"{out} exists; it is replaced" in err and "removed 1 partial file(s)" in err
    assert not stale.exists() and mine.exists()
    with h5py.File(out) as f:
        assert f.attrs["status"] == "complete"


def test_python_dash_m_icada(tmp_path):
    r = subprocess.run([sys.executable, "-m", "icada", "--version"], capture_output=True,
                       text=True, env={**os.environ, "PYTHONPATH": str(SAMPLES.parent)})
    assert r.returncode == 0 and r.stdout.startswith("icada ")


def test_step_and_output_estimates_refuse_before_the_run(tmp_path, capsys):
    for key, value, match in [
        ("step = 0.01", "step = 1e-300", "[integrator] step = 1e-300 needs"),
        ("step = 0.01", "step = 1e-12", "[integrator] step = 1e-12 needs 2e+11 steps"),
        ("n_outputs = 5", "n_outputs = 1000000000", "[output] n_outputs = 1e+09 is too large"),
        ("n_outputs = 5", "n_outputs = 9223372036854775807", "[output] n_outputs = 9.22337e+18"),
        ("n_outputs = 5", "dt = 1e-300", "[output] dt = 1e-300 gives 2e+299 outputs"),
        ("n_elements = 2", "n_elements = 10000000", "[geometry] n_elements = 1e+07 is too large"),
        ("t_end = 0.2", "t_end = 1e308", "needs inf steps to t_end = 1e+308"),
    ]:
        p = tmp_path / "s.toml"
        p.write_text(SHAKE.replace(key, value))
        _refused(capsys, ["simulate", str(p), "-o", str(tmp_path / "r.h5")], match)
    assert not (tmp_path / "r.h5").exists()


def test_output_memory_estimate_against_the_machine(monkeypatch, tmp_path):
    """n_outputs × 2 n × 8 bytes (kept and buffered) against a quarter of the memory."""
    from icada.commands import _progress
    from icada.errors import IcadaError

    monkeypatch.setattr(_progress, "_budget", lambda: 10**6)
    _progress.check_estimates("s.toml", 1.0, 0.01, 1041, 30)  # 2·1041·60·8 = 999 360 B: fits
    with pytest.raises(IcadaError, match=r"s.toml: \[output\] n_outputs = 1042 keeps"):
        _progress.check_estimates("s.toml", 1.0, 0.01, 1042, 30)


def test_sigterm_keeps_the_complete_result_and_says_where_the_partial_one_is(tmp_path, scene,
                                                                             capsys):
    import signal
    import time

    out = tmp_path / "r.h5"
    assert main(["simulate", str(scene), "-o", str(out), "--quiet"]) == 0
    good = out.read_bytes()
    long = tmp_path / "long.toml"
    long.write_text(SHAKE.replace("t_end = 0.2", "t_end = 500.0").replace("n_outputs = 5",
                                                                          "n_outputs = 50001"))
    proc = subprocess.Popen([sys.executable, "-m", "icada", "simulate", str(long), "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(SAMPLES.parent)})
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not list(tmp_path.glob("r.h5.tmp-*")):
        time.sleep(0.05)
    time.sleep(1.5)  # past the first flush
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    partial = tmp_path / "r.partial.h5"
    assert f"icada: interrupted: {long} (partial results in {partial}; {out} kept)" in err
    assert out.read_bytes() == good and partial.exists()
    assert not list(tmp_path.glob("*.tmp-*"))


def test_progress_bar_only_on_a_terminal_and_never_quiet(monkeypatch):
    """Pipes and --quiet get no bar (no control characters); a terminal gets rich's bar, which
    reaches t_end and is closed cleanly."""
    import io

    from icada.commands._progress import progress_bar

    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert progress_bar(1.0, "t [s]", quiet=False) is None
    monkeypatch.setattr(sys, "stderr", Tty())
    assert progress_bar(1.0, "t [s]", quiet=True) is None
    bar = progress_bar(2.0, "t [s]", quiet=False)
    bar(1.0, 50.0, 3.0)
    bar(2.0, 50.0, 0.0)
    bar.close()
    task = bar._progress.tasks[0]
    assert task.completed == 2.0 and task.total == 2.0 and task.fields["rate"] == "50 steps/s"


@pytest.mark.parametrize(("argv", "message"), [
    (["convert", str(SAMPLES / "circle.json"), "-o", "x.h5", "--tol", "-1"],
     "convert: argument --tol: must be a positive number of metres, got '-1'"),
    (["export", "r.h5", "-o", "r.xdmf", "--samples", "1"],
     "export: argument --samples: must be an integer >= 2, got '1'"),
    (["sweep", "s.toml", "--vary", "a=1", "--workers", "0"],
     "sweep: argument --workers: must be an integer >= 1, got '0'"),
])
def test_argument_errors_name_no_internal_function(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == f"icada: error: {message}\n"


def test_every_command_has_quiet_and_bench_help_is_plain(capsys):
    from icada.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, p in sub.choices.items():
        flags = {s for a in p._actions for s in a.option_strings}
        assert {"-q", "--quiet"} <= flags, name
        if name != "inspect":
            assert {"-o", "--output"} <= flags, name
    with pytest.raises(SystemExit):
        main(["bench", "--help"])
    out = capsys.readouterr().out
    assert "``" not in out and "first stretch of their motion." in out
