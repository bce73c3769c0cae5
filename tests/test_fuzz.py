"""Seeded fuzzing of every reader with mutants of the samples (issue 15).

Each sample file gets ``MUTANTS_PER_FILE`` mutants (truncation, a flipped byte, a duplicated or
deleted line, a count made huge or negative, a number made NaN/inf, two numbers swapped so knots
decrease; binary files: truncation, flipped bytes, a word set to an extreme, a block duplicated or
deleted). For every mutant the reader must either refuse it with one ``CadReadError`` line naming
the file, or return geometry that agrees with an independent look at the file: for JSON the
numbers of ``json.load``, for the other formats the entity count read from the file's text (or the
unmutated sample's, for binary and topology formats) and finite values everywhere.

Readers run in-process (the OpenCascade ones isolate the kernel themselves, with the time limit
lowered here); the pure-Python readers run under a SIGALRM limit. A few mutants also go through
the ``icada`` command (exit 2, exactly one stderr line, no output file).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from icada.errors import CadReadError
from icada.io import read
from icada.io._kernel import KERNEL_LIMITS

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = sorted(p for p in (ROOT / "samples").iterdir()
                 if p.suffix in (".step", ".iges", ".brep", ".3dm", ".dxf", ".json"))
MUTANTS_PER_FILE = 10
TIME_LIMIT_S = 10.0
_NUMBER = re.compile(rb"(?<![A-Za-z_#.\d])-?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?")
_INTEGER = re.compile(rb"(?<![A-Za-z_#.\d-])\d+(?![.\dEe])")


# --------------------------------------------------------------------------- mutations
def _lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True)


def _truncate(rng: np.random.Generator, data: bytes) -> bytes:
    return data[: int(rng.integers(1, len(data)))]


def _flip(rng: np.random.Generator, data: bytes) -> bytes:
    i = int(rng.integers(len(data)))
    return data[:i] + bytes([data[i] ^ (1 << int(rng.integers(8)))]) + data[i + 1:]


def _dup_line(rng: np.random.Generator, data: bytes) -> bytes:
    lines = _lines(data)
    i = int(rng.integers(len(lines)))
    return b"".join(lines[: i + 1] + lines[i:])


def _del_line(rng: np.random.Generator, data: bytes) -> bytes:
    lines = _lines(data)
    i = int(rng.integers(len(lines)))
    return b"".join(lines[:i] + lines[i + 1:])


def _sub_match(rng: np.random.Generator, data: bytes, pattern: re.Pattern,
               values: list[bytes]) -> bytes:
    found = list(pattern.finditer(data))
    if not found:
        return _flip(rng, data)
    m = found[int(rng.integers(len(found)))]
    return data[: m.start()] + values[int(rng.integers(len(values)))] + data[m.end():]


def _count(rng: np.random.Generator, data: bytes) -> bytes:
    return _sub_match(rng, data, _INTEGER, [b"1000000000", b"-1", b"0"])


def _nonfinite(rng: np.random.Generator, data: bytes) -> bytes:
    return _sub_match(rng, data, _NUMBER, [b"NaN", b"inf", b"1e999", b"-Infinity"])


def _swap(rng: np.random.Generator, data: bytes) -> bytes:
    """Swap two neighbouring numbers (decreasing knots where they are knots)."""
    found = list(_NUMBER.finditer(data))
    if len(found) < 2:
        return _flip(rng, data)
    k = int(rng.integers(len(found) - 1))
    a, b = found[k], found[k + 1]
    return (data[: a.start()] + b.group() + data[a.end(): b.start()] + a.group()
            + data[b.end():])


def _word(rng: np.random.Generator, data: bytes) -> bytes:
    i = int(rng.integers(max(len(data) - 4, 1)))
    word = [b"\xff\xff\xff\x7f", b"\xff\xff\xff\xff", b"\x00\x00\x00\x00"][int(rng.integers(3))]
    return data[:i] + word + data[i + 4:]


def _block(rng: np.random.Generator, data: bytes) -> bytes:
    i, n = int(rng.integers(len(data))), int(rng.integers(1, 64))
    return data[:i] + data[i:i + n] * 2 + data[i + n:] if rng.random() < 0.5 else \
        data[:i] + data[i + n:]


TEXT_MUTATIONS: list[Callable[..., bytes]] = [_truncate, _flip, _dup_line, _del_line, _count,
                                               _nonfinite, _swap, _count, _nonfinite, _swap]
BINARY_MUTATIONS: list[Callable[..., bytes]] = [_truncate, _flip, _word, _block, _flip, _word,
                                                 _block, _truncate, _flip, _word]


def mutants(path: Path) -> Iterator[tuple[str, bytes]]:
    """(name, bytes) of the seeded mutants of one sample."""
    data = path.read_bytes()
    kinds = BINARY_MUTATIONS if path.suffix == ".3dm" else TEXT_MUTATIONS
    for k in range(MUTANTS_PER_FILE):
        rng = np.random.default_rng([k, sum(path.name.encode())])
        fn = kinds[k % len(kinds)]
        out = fn(rng, data)
        if out != data:
            yield f"{path.stem}-{k}-{fn.__name__.strip('_')}{path.suffix}", out


# --------------------------------------------------------------------------- expectations
def _outside_strings(text: str) -> str:
    return re.sub(r"'(?:[^']|'')*'", "''", text)


def _independent_count(path: Path, data: bytes) -> int | None:
    """Entities the file's text declares, by a parse of this test's own (None: use the sample's
    count). The samples' STEP files hold curves as TRIMMED_CURVE set members and surfaces as
    ADVANCED_FACE; their IGES files only free B-spline entities 126/128."""
    text = data.decode("latin-1")
    if path.suffix == ".step":
        body = _outside_strings(text)
        return len(re.findall(r"=\s*TRIMMED_CURVE\s*\(", body)) + \
            len(re.findall(r"=\s*ADVANCED_FACE\s*\(", body))
    if path.suffix == ".iges":
        dirs = [x for x in text.splitlines() if len(x) > 72 and x[72] == "D"]
        return sum(x[:8].strip() in ("126", "128") for x in dirs[::2])
    if path.suffix == ".dxf":
        return len(re.findall(r"(?m)^\s*0\r?\n\s*SPLINE\s*$", text))
    return None


def _same_numbers(a: object, b: object) -> bool:
    return np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float))


def _json_disagreement(data: bytes, model) -> str | None:  # type: ignore[no-untyped-def]
    """Where the model differs from an independent ``json.loads`` of the same bytes."""
    doc = json.loads(data.decode("utf-8"))
    ents = doc["entities"]
    if len(ents) != len(model.entities):
        return f"{len(model.entities)} entities, json.load finds {len(ents)}"
    for d, e in zip(ents, model.entities, strict=True):
        g = e.geometry
        surface = d["kind"] == "surface"
        knots = list(g.knots) if surface else g.knots
        want_w = d.get("weights")
        checks = {
            "id": d["id"] == e.id and d["kind"] == e.kind,
            "degree": list(np.atleast_1d(g.degree)) == list(np.atleast_1d(d["degree"])),
            "knots": all(_same_numbers(x, y) for x, y in zip(knots, d["knots"], strict=True))
            if surface else _same_numbers(knots, d["knots"]),
            "control_points": _same_numbers(g.control_points, d["control_points"]),
            "weights": (want_w is None and g.weights is None)
            or (want_w is not None and _same_numbers(g.weights, want_w)),
        }
        bad = [k for k, ok in checks.items() if not ok]
        if bad:
            return f"entity {e.id}: {bad[0]} differs from json.load"
    return None


def _finite(model) -> bool:  # type: ignore[no-untyped-def]
    for e in model.entities:
        g = e.geometry
        arrays = [g.control_points, *(g.knots if e.kind == "surface" else [g.knots])]
        arrays += [] if g.weights is None else [g.weights]
        if not all(np.all(np.isfinite(np.asarray(a, dtype=float))) for a in arrays):
            return False
    return True


class _Alarm(Exception):
    """Raised by the SIGALRM handler: a mutant ran past its time limit."""


def _on_alarm(signum, frame):  # type: ignore[no-untyped-def]
    raise _Alarm


def _read_limited(path: Path):  # type: ignore[no-untyped-def]
    """read(path) under a wall-time limit (the kernel readers enforce their own, lowered)."""
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, TIME_LIMIT_S + 5.0)
    try:
        return read(path)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def check_mutant(path: Path, data: bytes, sample_count: int) -> str | None:
    """None when the reader's outcome is acceptable, else what is wrong."""
    try:
        model = _read_limited(path)
    except CadReadError as exc:
        msg = str(exc)
        if "\n" in msg or not msg.startswith(f"{path}: "):
            return f"refusal is not one line naming the file: {msg!r}"
        return None
    except _Alarm:
        return f"no answer within {TIME_LIMIT_S + 5.0:g} s"
    except Exception as exc:  # noqa: BLE001 - exactly what the fuzzing looks for
        return f"{type(exc).__name__} instead of a CadReadError: {exc}"
    if not _finite(model):
        return "accepted with non-finite values"
    if path.suffix == ".json":
        return _json_disagreement(data, model)
    want = _independent_count(path, data)
    want = sample_count if want is None else want
    if len(model.entities) != want:
        return f"accepted with {len(model.entities)} entities, the file declares {want}"
    return None


@pytest.fixture(autouse=True)
def _short_kernel_limit(monkeypatch):
    monkeypatch.setitem(KERNEL_LIMITS, "timeout_s", TIME_LIMIT_S)
    monkeypatch.setitem(KERNEL_LIMITS, "memory_bytes", 2.0 * 2**30)


@pytest.mark.parametrize("sample", SAMPLES, ids=[p.name for p in SAMPLES])
def test_mutants_are_refused_in_one_line_or_read_correctly(tmp_path, capfd, sample):
    count = len(read(sample).entities)
    problems = []
    for name, data in mutants(sample):
        path = tmp_path / name
        path.write_bytes(data)
        why = check_mutant(path, data, count)
        printed = capfd.readouterr()  # the CLI adds one line; a reader must print nothing
        if printed.out or printed.err:
            why = why or f"the reader printed {(printed.out + printed.err)[:80]!r}"
        if why:
            problems.append(f"{name}: {why}")
    assert not problems, "\n".join(problems)


def test_the_suite_has_a_few_hundred_distinct_mutants_some_of_them_readable(tmp_path):
    """As big as documented; both outcomes occur (the agreement checks are exercised)."""
    names = [n for s in SAMPLES for n, _ in mutants(s)]
    assert 250 <= len(names) <= 400 and len(set(names)) == len(names)
    outcomes = {"read": 0, "refused": 0}
    for sample in SAMPLES[::5]:
        for name, data in mutants(sample):
            (tmp_path / name).write_bytes(data)
            try:
                read(tmp_path / name)
                outcomes["read"] += 1
            except CadReadError:
                outcomes["refused"] += 1
    assert outcomes["read"] > 0 and outcomes["refused"] > 0


CLI_CASES = [("chain.step", 0, "inspect"), ("chain.iges", 4, "inspect"),
             ("circle.json", 5, "convert"), ("strip.brep", 0, "convert")]


@pytest.mark.parametrize(("sample", "k", "command"), CLI_CASES)
def test_cli_on_a_refused_mutant_exits_2_with_one_line(tmp_path, sample, k, command):
    name, data = [m for m in mutants(ROOT / "samples" / sample) if f"-{k}-" in m[0]][0]
    path = tmp_path / name
    path.write_bytes(data)
    out = tmp_path / "out.h5"
    argv = [path.as_posix()] + (["-o", str(out)] if command == "convert" else [])
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    run = subprocess.run([sys.executable, "-m", "icada.cli", command, *argv], capture_output=True,
                         text=True, env=env, timeout=120, cwd=tmp_path)
    assert run.returncode == 2, (run.returncode, run.stderr)
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"icada: error: {path}: ")
    assert run.stdout == "" and not out.exists()


def test_a_corrupt_3dm_that_hangs_opennurbs_is_stopped(tmp_path, monkeypatch):
    """Mutant 16 of circle.3dm (a duplicated byte block) makes rhino3dm loop forever in C++;
    the isolated read stops it at the time limit with one line."""
    monkeypatch.setattr(sys.modules[__name__], "MUTANTS_PER_FILE", 17)
    monkeypatch.setitem(KERNEL_LIMITS, "timeout_s", 2.0)
    name, data = [m for m in mutants(ROOT / "samples" / "circle.3dm") if "-16-" in m[0]][0]
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(CadReadError) as info:
        read(path)
    assert re.fullmatch(re.escape(f"{path}: the CAD kernel did not finish reading the 3dm file "
                                  "within ") + r"2\.0\d s \(stopped; it hangs on some malformed "
                        r"files\)", str(info.value)), str(info.value)
