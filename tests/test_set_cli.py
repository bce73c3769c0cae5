"""``--set KEY=VALUE`` on simulate and bench: one dotted key syntax for every scene (issue 11)."""

from __future__ import annotations

import argparse

import h5py
import numpy as np
import pytest

from icada.cli import main
from icada.commands._types import key_value

SAMPLES = __import__("pathlib").Path(__file__).resolve().parents[1] / "samples"


def test_key_value_reads_toml_values():
    assert key_value("output.t_end=0.5") == ("output.t_end", 0.5)
    assert key_value("gravity.g=[0.0, -1.62]") == ("gravity.g", [0.0, -1.62])
    assert key_value("geometry.connection=pin") == ("geometry.connection", "pin")
    assert key_value('force.model="cable-eb"') == ("force.model", "cable-eb")
    for bad in ("t_end", "=1", "output..t_end=1", "output.t_end=nan"):
        with pytest.raises(argparse.ArgumentTypeError):
            key_value(bad)


def test_simulate_set_changes_the_scene_not_the_file(tmp_path, capsys):
    scene = SAMPLES / "chain_swing.toml"
    before = scene.read_text()
    out = tmp_path / "r.h5"
    code = main(["simulate", str(scene), "-o", str(out), "-q", "--set", "output.t_end=0.05",
                 "--set", "output.n_outputs=6", "--set", "gravity.g=[0.0, -1.62]"])
    assert code == 0 and scene.read_text() == before
    with h5py.File(out) as f:
        t = f["times"][:]
        assert t[-1] == pytest.approx(0.05) and t.size == 6
    # a drive scene takes the same syntax; its results draw with no scene file present
    work = tmp_path / "work"
    work.mkdir()
    for name in ("belt_drive_planar.toml", "belt.step"):
        (work / name).write_bytes((SAMPLES / "drives" / name).read_bytes())
    out2 = tmp_path / "d.h5"
    assert main(["simulate", str(work / "belt_drive_planar.toml"), "-o", str(out2), "-q",
                 "--set", "output.t_end=0.002", "--set", "output.dt=0.001"]) == 0
    with h5py.File(out2) as f:
        assert np.asarray(f["times"])[-1] == pytest.approx(0.002)
    for p in work.iterdir():
        p.unlink()
    work.rmdir()
    png = tmp_path / "d.png"
    assert main(["plot", str(out2), "--field", "exx", "-o", str(png), "-q"]) == 0
    assert png.stat().st_size > 1000


def test_set_with_a_misspelt_key_is_refused_in_one_line(tmp_path, capsys):
    scene = SAMPLES / "chain_swing.toml"
    code = main(["simulate", str(scene), "-o", str(tmp_path / "r.h5"), "--set",
                 "output.t_edn=0.05"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert "[output] unknown key 't_edn' (did you mean 't_end'?)" in err
    assert not (tmp_path / "r.h5").exists()
