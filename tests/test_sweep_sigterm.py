"""SIGTERM to a study on the local Dask cluster is handled like Ctrl-C (issue 15): the table
marks finished runs complete and the rest pending, and no temporary run files are left."""

from __future__ import annotations

import os
import signal

import pytest

from icada.sweep.api import run_study
from icada.sweep.study import completed, plan
from icada.sweep.table import read_table
from tests.test_sweep import SCENE


def test_sigterm_on_the_local_cluster_keeps_the_table_and_no_temp_files(tmp_path):
    # five runs of t_end = 0.3 s on one worker: when the first one's row arrives and this
    # process sends itself SIGTERM (without handling it, pytest would die), the others are
    # still queued or running, however loaded the machine
    study = plan(SCENE, {"material.E": [2e9, 3e9, 4e9, 6e9, 8e9]}, directory=tmp_path,
                 fixed={"output.t_end": 0.3})

    def terminate_after_one(p):
        if p.executed == 1:
            os.kill(os.getpid(), signal.SIGTERM)

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt):
        run_study(study, scheduler="local", n_workers=1, progress=terminate_after_one)
    assert signal.getsignal(signal.SIGTERM) is before  # restored
    table, _ = read_table(tmp_path)
    status = list(table["status"])
    assert status.count("complete") >= 1 and "pending" in status and "failed" not in status
    for r, s in zip(study.runs, status, strict=True):  # the table says what is on disk
        assert completed(study.path(r), r.id) == (s == "complete")
    assert not list(tmp_path.glob("*.part*")), list(tmp_path.iterdir())
