"""ParaView export: XDMF/HDF5 time series (meshio) and single VTU snapshots.

Every element is sampled on its own points (the centre line for line elements, the mid-surface
grid for plates, or with ``surface=True`` the section surface of :mod:`icada.viz._surface`), so
fields that jump at joints stay discontinuous. Every flexible part of the run is written (the
parts one after the other in one point set, with a point field ``part``: 0 the first). meshio's
time series store the geometry once:
the points are the reference configuration and every step carries ``displacement`` (3 components,
m); in ParaView apply *Warp By Vector* (displacement) to see the motion.

meshio 5.3 writes the ``.h5`` of a time series into the current directory under the stem of the
``.xdmf`` (meshio issue #1442), so the files are written from inside a private folder next to the
target and then moved over the targets with :func:`os.replace`. The heavy data go to
``<stem>-data.h5`` (the ``.xdmf`` is rewritten to point there), so ``export r.h5 -o r.xdmf``
works and never touches a ``r.h5``; the data file carries ``format = "icada-xdmf-data"`` so
that a later export may replace it and nothing else.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from icada.errors import IcadaError
from icada.viz._fields import FieldSampler, available_fields
from icada.viz._surface import element_surface, quad_faces

__all__ = ["DATA_FORMAT", "data_file", "export_run", "sample_cells"]

#: ``format`` attribute of the heavy-data file of an XDMF series.
DATA_FORMAT = "icada-xdmf-data"


def data_file(out: str | os.PathLike) -> Path:
    """The heavy-data file of the XDMF series ``out``: ``<stem>-data.h5`` beside it."""
    out = Path(out)
    return out.with_name(f"{out.stem}-data.h5")


def sample_cells(mesh, n_samples: int = 9, surface: bool = False):
    """Local sample points and cells of every element.

    Returns
    -------
    x : ndarray, shape (n_el, n_pts, 3)
        Local points (m) where fields are evaluated.
    cells : (str, ndarray)
        meshio cell block: ``("line", (n, 2))`` or ``("quad", (n, 4))`` point indices into the
        element-by-element flattened points.
    """
    if int(n_samples) != n_samples or n_samples < 2:
        raise IcadaError(f"n_samples must be an integer >= 2, got {n_samples}")
    n, n_el, el = int(n_samples), mesh.n_elements, mesh.element
    if surface or el.size_width == 2:
        surf = element_surface(mesh, mesh.e0, n, limit_section=False)
        quads = quad_faces(n_el, *surf.points.shape[1:3]).reshape(-1, 5)[:, 1:]
        return surf.x, ("quad", quads)
    x = np.zeros((n_el, n, 3))
    x[..., 0] = np.linspace(0.0, 1.0, n)[None] * mesh.sizes[:, None]
    seg = np.stack([np.arange(n - 1), np.arange(1, n)], axis=1)
    lines = (seg[None] + (np.arange(n_el) * n)[:, None, None]).reshape(-1, 2)
    return x, ("line", lines)


def _points(sampler: FieldSampler, e: np.ndarray, surface: bool, n: int) -> np.ndarray:
    """Picture points ``(n_el·n_pts, 3)`` of configuration ``e``."""
    mesh = sampler.mesh
    if surface or mesh.element.size_width == 2:
        return element_surface(mesh, e, n, limit_section=False).points.reshape(-1, 3)
    p = sampler.positions(e).reshape(-1, mesh.element.dim)
    return np.hstack([p, np.zeros((p.shape[0], 3 - p.shape[1]))])


def _fields(run, fields: Sequence[str] | None) -> list[str]:
    """The fields asked for (default: every field but the displacement components), defined
    for the elements of every part."""
    meshes = [run.mesh, *(p.mesh for p in run.parts)]
    names = [f for f in available_fields(run.mesh.element)
             if all(f in available_fields(m.element) for m in meshes[1:])]
    if fields is None:
        return [f for f in names if f not in ("ux", "uy", "uz")]
    for m in meshes:
        have = available_fields(m.element)
        bad = [f for f in fields if f not in have]
        if bad:
            raise IcadaError(f"{run.path}: field {bad[0]!r} is not defined for "
                             f"{m.element.name} elements (choose from {', '.join(have)})")
    return list(fields)


def _layout(run, n_samples: int, surface: bool) -> list:
    """Per part: ``(configurations (k, n), sampler, reference points, cells)``, the cells'
    point indices offset past the parts before it."""
    out, offset = [], 0
    for mesh, e in ((run.mesh, run.e), *((p.mesh, p.e) for p in run.parts)):
        x, (kind, cells) = sample_cells(mesh, n_samples, surface)
        sampler = FieldSampler(mesh, x)
        p0 = _points(sampler, mesh.e0, surface, int(n_samples))
        out.append((e, sampler, p0, (kind, cells + offset)))
        offset += p0.shape[0]
    return out


def _step_data(layout, k: int, names, surface: bool, n: int) -> dict[str, np.ndarray]:
    parts = []
    for e, sampler, p0, _ in layout:
        data = {"displacement": _points(sampler, e[k], surface, n) - p0}
        for name, v in sampler.many(e[k], names).items():
            data[name] = v.reshape(-1)
        parts.append(data)
    data = {key: np.concatenate([d[key] for d in parts]) for key in parts[0]}
    if len(layout) > 1:  # which part a point belongs to (0: the first)
        data["part"] = np.concatenate([np.full(p0.shape[0], float(j))
                                       for j, (_, _, p0, _) in enumerate(layout)])
    return data


@contextlib.contextmanager
def _private_dir(target: Path) -> Iterator[Path]:
    """A fresh folder beside ``target``, the current directory while inside; removed after."""
    if not target.parent.is_dir():
        raise IcadaError(f"{target}: directory {target.parent} does not exist")
    work = target.parent / f".{target.name}.tmp-{os.getpid()}"
    work.mkdir()
    cwd = os.getcwd()
    try:
        os.chdir(work)
        yield work
    finally:
        os.chdir(cwd)
        shutil.rmtree(work, ignore_errors=True)


def _refuse_overwrite(h5: Path, source: Path) -> None:
    """The series' data file may replace only the data file of an earlier export."""
    from solver.h5safe import format_of

    if h5.exists() and Path(source).exists() and os.path.samefile(h5, source):
        raise IcadaError(f"{h5}: exporting to {h5.name} would overwrite the input; choose another "
                         f"output name")
    if h5.is_dir():
        raise IcadaError(f"{h5}: the series' data file would replace a directory")
    if h5.exists() and format_of(h5) != DATA_FORMAT:
        raise IcadaError(f"{h5}: exists and is not the data file of an icada export; not "
                         f"overwritten (remove it or choose another output name)")


def _point_to(xdmf: Path, old: str, new: str) -> None:
    """Make the series' DataItems name the renamed data file."""
    text = xdmf.read_text(encoding="utf-8")
    xdmf.write_text(text.replace(f">{old}:/", f">{new}:/"), encoding="utf-8")


def export_run(run, out: str | os.PathLike, n_samples: int = 9, fields: Sequence[str] | None = None,
               surface: bool = False, time: float | None = None) -> list[Path]:
    """Write a run for ParaView.

    Parameters
    ----------
    run : icada.viz.data.Run
    out : path
        ``.xdmf``: time series of every output (with ``<stem>-data.h5`` beside it);
        ``.vtu``/``.vtk``: the deformed configuration at ``time`` (nearest output, default last).
    n_samples : int
        Points per element axis.
    fields : sequence of str, optional
        Point fields (default: every field of the element except the displacement components).
    surface : bool
        Write the section surfaces (quads, fibre strains) instead of centre lines.
    time : float, optional
        Output time for single-file formats.

    Returns
    -------
    list of Path
        The files written.
    """
    import meshio

    run.require_mesh("exports")
    out = Path(out).resolve()
    names = _fields(run, fields)
    layout = _layout(run, n_samples, surface)
    p0 = np.concatenate([p for _, _, p, _ in layout])
    cells = [c for _, _, _, c in layout]
    suffix = out.suffix.lower()
    if suffix in (".vtu", ".vtk"):
        k = run.index(time)
        data = _step_data(layout, k, names, surface, int(n_samples))
        with _private_dir(out) as work:
            meshio.write(out.name, meshio.Mesh(p0 + data["displacement"], cells, point_data=data))
            os.replace(work / out.name, out)
        return [out]
    if suffix != ".xdmf":
        raise IcadaError(f"{out}: export writes .xdmf (time series), .vtu or .vtk, not {suffix}")
    if time is not None:
        raise IcadaError(f"{out}: a time applies to .vtu/.vtk snapshots; .xdmf writes every "
                         f"output")
    h5 = data_file(out)
    _refuse_overwrite(h5, run.path)
    with _private_dir(out) as work:
        with meshio.xdmf.TimeSeriesWriter(out.name) as w:
            w.write_points_cells(p0, cells)
            for k, t in enumerate(run.times):
                w.write_data(float(t), point_data=_step_data(layout, k, names, surface,
                                                             int(n_samples)))
        import h5py

        with h5py.File(work / f"{out.stem}.h5", "a") as f:
            f.attrs["format"] = DATA_FORMAT
        _point_to(work / out.name, f"{out.stem}.h5", h5.name)
        os.replace(work / f"{out.stem}.h5", h5)  # data first: the .xdmf never points at nothing
        os.replace(work / out.name, out)
    return [out, h5]
