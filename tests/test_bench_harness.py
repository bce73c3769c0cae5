"""The shared benchmark harness (benchmarks/harness.py) and the rule that every script uses it."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import harness
from benchmarks.run_all import FOLDERS, IN_DOCUMENT, scripts

ROOT = Path(__file__).resolve().parents[1]


def test_format_table_aligns_and_leaves_missing_cells_empty():
    rows = [{"case": "a", "n": 3, "t": 0.5}, {"case": "long name", "n": 12, "t": None}]
    cols = [("case", "case", ""), ("n", "n", "d"), ("t", "t [s]", ".2f")]
    text = harness.format_table(rows, cols)
    assert text.splitlines() == [
        "case        n  t [s]",
        "---------  --  -----",
        "a           3   0.50",
        "long name  12",
    ]
    # a bare key: header = key, floats to four significant digits
    assert harness.format_table([{"x": 1 / 3}], ["x"]).splitlines()[-1] == "0.3333"


def test_write_json_adds_the_name_and_load_and_converts_numpy(tmp_path):
    path = tmp_path / "r.json"
    harness.write_json(path, [{"v": np.float64(1.5), "a": np.arange(3)}], "demo")
    doc = json.loads(path.read_text())
    assert doc["benchmark"] == "demo" and doc["rows"] == [{"v": 1.5, "a": [0, 1, 2]}]
    assert doc["load_average_1min"] >= 0
    harness.write_json(path, {"rows": [], "n": 2}, "demo")
    assert json.loads(path.read_text())["n"] == 2
    harness.write_json(None, {"x": 1})  # no path: nothing written, no error


def test_timers_count_calls_and_keep_values():
    calls = []
    t = harness.cpu_per_call(lambda: calls.append(sum(range(2000))), repeats=2, min_time=0.002)
    assert t > 0 and len(calls) >= 3  # the untimed first call plus at least one per batch
    best = harness.best_of(lambda: len(calls), repeats=3)
    assert best.value == len(calls) and best.cpu >= 0 and best.wall >= 0
    a, b = harness.cpu_per_call_interleaved(
        [lambda: sum(range(100)), lambda: sum(range(20000))], repeats=3, min_time=0.005
    )
    assert 0 < a < b  # 200x the work costs more per call


def test_parser_has_the_common_options(tmp_path):
    args = harness.parser("Title line.\n\nMore.").parse_args(["--json", str(tmp_path / "x.json")])
    assert args.json == tmp_path / "x.json" and not args.quick and args.repeats == 5
    assert not hasattr(harness.parser(None, repeats=None).parse_args([]), "repeats")


def _names(path: Path) -> tuple[set[str], set[str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    modules = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    attrs = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    calls = {
        n.func.id
        for n in ast.walk(tree)
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
    }
    return modules, attrs | calls


def test_every_script_uses_the_harness():
    found = scripts()
    assert {p.parent.name for p in found} == set(FOLDERS)
    assert all(f"{p.parent.name}/{p.name}" not in IN_DOCUMENT for p in found)
    for path in found + [ROOT / "benchmarks" / name for name in IN_DOCUMENT]:
        modules, names = _names(path)
        rel = path.relative_to(ROOT)
        assert "benchmarks.harness" in modules, rel
        assert "parser" in names, f"{rel}: common --json/--quick options (harness.parser)"
        assert not names & {"process_time", "getloadavg", "ArgumentParser"}, rel


@pytest.mark.parametrize("folder", FOLDERS)
def test_folders_are_packages(folder):
    assert (ROOT / "benchmarks" / folder / "__init__.py").exists()
