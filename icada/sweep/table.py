"""The study table: one row per run, as a numpy structured array, ``study.csv`` and ``study.h5``.

Columns, in order: ``run`` (index), ``id`` (results file ``<id>.h5``), one column per varied key
(named by the key, e.g. ``material.E``), ``status`` (``complete``, ``failed`` or ``pending``),
``error`` (one line, empty unless failed), ``steps``, ``wall_time`` [s] (integration), ``t_reached``
[s] (last output time written), ``warnings`` (numerical warnings collected during the run), then
the probe statistics (``tip.1.end``, ``energy.3.max``, ...;
NaN for a failed or pending run).

``study.h5`` holds the table as the compound dataset ``/table`` (strings UTF-8 encoded) with the
study's scene, design and parameters as JSON attributes; both files are replaced atomically.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["FIXED", "TABLE_CSV", "TABLE_H5", "make_table", "read_table", "to_frame", "write_table"]

TABLE_CSV = "study.csv"
TABLE_H5 = "study.h5"
#: Columns after the parameters, with their dtypes.
FIXED = (("status", "U8"), ("error", None), ("steps", "i8"), ("wall_time", "f8"),
         ("t_reached", "f8"), ("warnings", "i8"))


def _param_dtype(values: Sequence) -> tuple[str, list]:
    """dtype of a parameter column and its values (arrays and mixed types as JSON text)."""
    if all(isinstance(v, bool) for v in values):
        return "?", list(values)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "i8", list(values)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return "f8", [float(v) for v in values]
    text = [v if isinstance(v, str) else json.dumps(v) for v in values]
    return f"U{max(1, *map(len, text))}", text


def make_table(runs, keys: Sequence[str], rows: dict[int, dict]) -> np.ndarray:
    """Build the table.

    Parameters
    ----------
    runs : sequence of Run
        Every run of the study, in order.
    keys : sequence of str
        The varied keys.
    rows : dict run index -> row
        Rows of the finished runs (:func:`icada.sweep.runner.summarise` form); others are pending.

    Returns
    -------
    ndarray (n_runs,), structured
    """
    outputs: dict[str, None] = {}
    for i in sorted(rows):  # columns in order of first appearance
        outputs.update(dict.fromkeys(rows[i].get("outputs", {})))
    pending = {"status": "pending", "error": "", "steps": -1, "wall_time": math.nan,
               "t_reached": math.nan, "warnings": 0, "outputs": {}}
    full = [rows.get(r.index, pending) for r in runs]
    errors = [row["error"] for row in full]
    fields, columns = [("run", "i8"), ("id", f"U{len(runs[0].id)}")], [
        [r.index for r in runs], [r.id for r in runs]]
    for key in keys:
        dt, col = _param_dtype([r.overrides[key] for r in runs])
        fields.append((key, dt))
        columns.append(col)
    for name, dt in FIXED:
        fields.append((name, dt or f"U{max(1, *map(len, errors))}"))
        columns.append([row[name] for row in full])
    for name in outputs:
        fields.append((name, "f8"))
        columns.append([row["outputs"].get(name, math.nan) for row in full])
    table = np.empty(len(runs), dtype=fields)
    for (name, _), col in zip(fields, columns, strict=True):
        table[name] = col
    return table


def _csv_text(table: np.ndarray) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = table.dtype.names
    w.writerow(names)
    for rec in table:
        w.writerow([repr(float(v)) if isinstance(v, np.floating) else
                    ("true" if v else "false") if isinstance(v, np.bool_) else v for v in rec])
    return buf.getvalue()


def write_table(table: np.ndarray, directory: Path, meta: dict) -> None:
    """Write ``study.csv`` and ``study.h5`` into ``directory`` (each atomically).

    Parameters
    ----------
    table : ndarray, structured
    directory : Path
    meta : dict
        JSON-serialisable study description stored as attributes of ``/table``.
    """
    import h5py

    # icada.io's package imports the CAD readers: take only its atomic-write helpers, lazily
    from icada.io._atomic import atomic_write_text, atomic_write_with

    atomic_write_text(directory / TABLE_CSV, _csv_text(table))
    # HDF5 compound types take fixed-length byte strings: encode the text columns as UTF-8.
    enc = [(n, f"S{max(1, table.dtype[n].itemsize)}") if table.dtype[n].kind == "U"
           else (n, table.dtype[n]) for n in table.dtype.names]
    data = np.empty(table.shape, dtype=enc)
    for n in table.dtype.names:
        data[n] = np.char.encode(table[n], "utf-8") if table.dtype[n].kind == "U" else table[n]

    def _write(tmp: Path) -> None:
        with h5py.File(tmp, "w") as f:
            ds = f.create_dataset("table", data=data)
            for key, value in meta.items():
                ds.attrs[key] = json.dumps(value, default=str)

    atomic_write_with(directory / TABLE_H5, _write)


def read_table(path) -> tuple[np.ndarray, dict]:
    """Read ``study.h5`` (or a study directory): ``(table, meta)`` with text columns decoded."""
    import h5py

    path = Path(path)
    if path.is_dir():
        path = path / TABLE_H5
    with h5py.File(path, "r") as f:
        data = f["table"][()]
        meta = {k: json.loads(v) for k, v in f["table"].attrs.items()}
    dec = [(n, f"U{max(1, data.dtype[n].itemsize)}") if data.dtype[n].kind == "S"
           else (n, data.dtype[n]) for n in data.dtype.names]
    table = np.empty(data.shape, dtype=dec)
    for n in data.dtype.names:
        table[n] = np.char.decode(data[n], "utf-8") if data.dtype[n].kind == "S" else data[n]
    return table, meta


def to_frame(table: np.ndarray):
    """The table as a pandas DataFrame if pandas is installed, else unchanged."""
    try:
        import pandas as pd
    except ImportError:
        return table
    return pd.DataFrame.from_records(table, index="run")
