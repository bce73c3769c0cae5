"""A planned study: the base scene, its parameters and one :class:`Run` per design point.

Each run is named by the SHA-256 of its *resolved* scene document (the base document with the
run's overrides applied, as canonical JSON): two runs with the same parameters on the same scene
share one file, and an edited base scene gives new names instead of stale results. The results file
``<id>.h5`` is complete when its ``status`` is ``"complete"`` and its ``sweep_id`` attribute is the
run's id; :func:`completed` checks that without reading the state arrays.
"""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomllib

from icada.sweep.params import Parameter, SweepError, as_parameters, check_key, design

__all__ = ["ID_LENGTH", "Run", "Study", "completed", "plan", "resolved_document", "run_id"]

#: Hex digits of the SHA-256 kept in run ids and file names (64 bits: collisions need ~4e9 runs).
ID_LENGTH = 16


def _plain(value):
    """JSON-safe Python value (numpy scalars and arrays become numbers and lists)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def resolved_document(doc: dict, overrides: dict) -> dict:
    """Copy of ``doc`` with every dotted key of ``overrides`` set (tables created as needed)."""
    out = copy.deepcopy(doc)
    for key, value in overrides.items():
        parts = key.split(".")
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = _plain(value)
    return out


def run_id(doc: dict, overrides: dict) -> str:
    """Hex id of one run: SHA-256 of the canonical JSON of its resolved scene document."""
    text = json.dumps(resolved_document(doc, overrides), sort_keys=True, separators=(",", ":"),
                      default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:ID_LENGTH]


@dataclass(frozen=True)
class Run:
    """One design point.

    Attributes
    ----------
    index : int
        Position in the study (table row).
    id : str
        :func:`run_id`; the results file is ``<study_dir>/<id>.h5``.
    overrides : dict
        Dotted key → value.
    """

    index: int
    id: str
    overrides: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.index < 0 or len(self.id) != ID_LENGTH:
            raise SweepError(f"run {self.index}: invalid index or id {self.id!r}")

    @property
    def file(self) -> str:
        """File name inside the study directory."""
        return f"{self.id}.h5"


@dataclass(frozen=True)
class Study:
    """A scene, its parameters and runs, and the directory that holds the results.

    Attributes
    ----------
    scene : Path
        The base scene file (absolute).
    document : dict
        Its parsed TOML.
    parameters : tuple of Parameter
    mode : str
        ``"grid"``, ``"zip"`` or ``"samples"``.
    runs : tuple of Run
    directory : Path
        Study directory (absolute).
    """

    scene: Path
    document: dict
    parameters: tuple[Parameter, ...]
    mode: str
    runs: tuple[Run, ...]
    directory: Path

    def __post_init__(self) -> None:
        if not self.runs:
            raise SweepError(f"{self.scene}: the study has no runs")
        ids = [r.id for r in self.runs]
        if len(set(ids)) != len(ids):
            dup = next(r for r in self.runs if ids.count(r.id) > 1)
            hint = (" (lists and integer ranges have few distinct points: use fewer --lhs points "
                    "or "
                    "--grid)" if self.mode == "samples" else " (a value is listed twice)")
            raise SweepError(f"{self.scene}: runs repeat the same parameters {dup.overrides}"
                             + hint)

    @property
    def keys(self) -> tuple[str, ...]:
        """The varied keys, in ``--vary`` order."""
        return tuple(p.key for p in self.parameters)

    def path(self, run: Run) -> Path:
        """Results file of ``run``."""
        return self.directory / run.file


def _read_document(scene: Path) -> dict:
    try:
        return tomllib.loads(scene.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{scene}: no such scene file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepError(f"{scene}: cannot read ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{scene}: not valid TOML: {exc}") from None


def plan(scene, vary, mode: str = "grid", samples: int | None = None, seed: int = 0,
         directory=None, fixed: dict | None = None) -> Study:
    """Read the scene, check the keys and lay out the runs (nothing runs yet).

    Parameters
    ----------
    scene : str or Path
        Scene TOML file.
    vary : mapping or sequence
        ``{key: values}`` or ``["KEY=VALUES", ...]`` (see :mod:`icada.sweep.params`).
    mode, samples, seed
        See :func:`icada.sweep.params.design`.
    directory : str or Path, optional
        Study directory; default ``<scene stem>-study`` in the current directory.
    fixed : dict, optional
        Dotted keys set in every run (``{"output.t_end": 0.2}``); they become part of the base
        document, hence of every run id.

    Raises
    ------
    SweepError
        Unreadable scene, bad ``vary``, a key that names nothing in the scene.
    """
    from icada.scenes.schema import NAMED_TABLES, SCHEMA
    from icada.scenes.system import SYSTEM_SCHEMA, SYSTEM_TABLES

    schema, named = {**SCHEMA, **SYSTEM_SCHEMA}, (*NAMED_TABLES, *SYSTEM_TABLES)
    scene = Path(scene).resolve()
    doc = _read_document(scene)
    for key in fixed or {}:
        check_key(doc, key, schema, named, scene.name)
    doc = resolved_document(doc, fixed or {})
    params = as_parameters(vary)
    for p in params:
        check_key(doc, p.key, schema, named, scene.name)
    points = design(params, mode, samples, seed)
    runs = tuple(Run(i, run_id(doc, ov), ov) for i, ov in enumerate(points))
    directory = Path(directory if directory is not None else f"{scene.stem}-study").resolve()
    return Study(scene, doc, tuple(params), mode, runs, directory)


def completed(path: Path, rid: str) -> bool:
    """True if ``path`` is a complete results file written for run ``rid``."""
    import h5py

    if not path.is_file():
        return False
    try:
        with h5py.File(path, "r") as f:
            return (f.attrs.get("status") == "complete" and f.attrs.get("sweep_id") == rid
                    and "probes" in f and "times" in f)
    except OSError:  # truncated or still flagged by a dead SWMR writer: run it again
        return False
