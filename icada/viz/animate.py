"""Animations of a run: one PyVista frame per output time, written as GIF or MP4.

GIFs are written with Pillow (a matplotlib dependency, so always present); MP4 needs
``imageio`` with ``imageio-ffmpeg``. A missing writer is a one-line :class:`IcadaError` naming the
package to install. All frames share one colour range, so colours compare across time.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from icada.errors import IcadaError
from icada.viz._fields import FieldSampler
from icada.viz._surface import element_surface

__all__ = ["animate_run", "write_frames"]


def _check_writer(out: Path) -> str:
    suffix = out.suffix.lower()
    if suffix == ".gif":
        if importlib.util.find_spec("PIL") is None:
            raise IcadaError(f"{out}: writing GIF needs the package 'pillow' (pip install pillow)")
        return "gif"
    if suffix == ".mp4":
        for pkg, mod in (("imageio", "imageio"), ("imageio-ffmpeg", "imageio_ffmpeg")):
            if importlib.util.find_spec(mod) is None:
                raise IcadaError(f"{out}: writing MP4 needs the package '{pkg}' "
                                 f"(pip install imageio imageio-ffmpeg)")
        return "mp4"
    raise IcadaError(f"{out}: animations are written as .gif or .mp4, not {suffix or 'no suffix'}")


def write_frames(frames: Sequence[np.ndarray], out: str | os.PathLike, fps: float = 10.0) -> Path:
    """Write RGB frames ``(height, width, 3)`` uint8 as GIF or MP4 (by suffix), atomically."""
    out = Path(out)
    kind = _check_writer(out)
    if not frames:
        raise IcadaError(f"{out}: no frames to write")
    if not out.parent.is_dir():
        raise IcadaError(f"{out}: directory {out.parent} does not exist")
    if not (np.isfinite(fps) and fps > 0):
        raise IcadaError(f"{out}: frames per second must be positive, got {fps}")
    tmp = out.with_name(f"{out.stem}.tmp-{os.getpid()}{out.suffix}")
    try:
        if kind == "gif":
            from PIL import Image

            images = [Image.fromarray(np.asarray(f, dtype=np.uint8)) for f in frames]
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=int(round(1000.0 / fps)), loop=0)
        else:
            import imageio.v2 as imageio

            with imageio.get_writer(tmp, fps=fps, macro_block_size=1) as w:
                for f in frames:
                    w.append_data(np.asarray(f, dtype=np.uint8))
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return out


def _frame_times(run, max_frames: int) -> np.ndarray:
    k = run.times.size
    if max_frames < 1:
        raise IcadaError(f"max_frames must be >= 1, got {max_frames}")
    return np.unique(np.linspace(0, k - 1, min(k, max_frames)).round().astype(int))


def animate_run(run, out: str | os.PathLike, field: str = "exx", magnify: float = 1.0,
                fps: float = 10.0, max_frames: int = 100, n_samples: int = 9,
                window_size: tuple[int, int] = (800, 500)) -> Path:
    """Animate a run: one frame per output time (at most ``max_frames``, evenly picked).

    Parameters
    ----------
    run : icada.viz.data.Run
    out : path
        ``.gif`` (Pillow) or ``.mp4`` (imageio + imageio-ffmpeg).
    field, magnify, n_samples, window_size
        As :func:`icada.viz.render.render_configurations`.
    fps : float
        Frames per second.

    Returns
    -------
    Path
        The written file.
    """
    from icada.viz._fields import check_field
    from icada.viz.render import _clim

    run.require_mesh("animations")
    groups = [(run.mesh, run.e), *((p.mesh, p.e) for p in run.parts)]  # every part
    info = [check_field(m.element, field) for m, _ in groups][0]
    _check_writer(Path(out))  # fail before rendering anything
    idx = _frame_times(run, max_frames)
    surfs = [[element_surface(m, e[k], n_samples, magnify) for m, e in groups] for k in idx]
    # the same local points in every frame
    samplers = [FieldSampler(m, s.x) for (m, _), s in zip(groups, surfs[0], strict=True)]
    values = [[f.values(e[k], field) for f, (_, e) in zip(samplers, groups, strict=True)]
              for k in idx]
    pts = np.concatenate([s.points.reshape(-1, 3) for frame in surfs for s in frame])
    bounds = tuple(np.column_stack([pts.min(axis=0), pts.max(axis=0)]).ravel())
    clim = _clim(field, [v for frame in values for v in frame], None)
    unit = "load factor" if run.static else "t"
    titles = [f"{run.path.name}: {unit} = {run.times[k]:.4g}" + ("" if run.static else " s")
              for k in idx]
    extras = [run.pulleys(float(run.times[k])) for k in idx]
    frames = _render_frames([m for m, _ in groups], info, surfs, values, titles, clim, bounds,
                            window_size, extras)
    return write_frames(frames, out, fps)


def _render_frames(meshes, info, surfs, values, titles, clim, bounds, window_size, extras):
    """One plotter for all frames: only the points, scalars, title and pulley positions change.
    ``surfs`` and ``values`` hold per frame one entry per mesh of ``meshes`` (the parts)."""
    from icada.viz.render import (
        _BACKGROUND,
        _DIVERGING,
        _extras,
        _polydata,
        _scalar_bar,
        is_planar,
        pyvista,
        set_camera,
    )

    pv = pyvista()
    planar = all(is_planar(m, [frame[j] for frame in surfs]) for j, m in enumerate(meshes))
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background(_BACKGROUND)
    polys = [_polydata(pv, s, v, info.name) for s, v in zip(surfs[0], values[0], strict=True)]
    for j, poly in enumerate(polys):
        plotter.add_mesh(poly, scalars=info.name, clim=clim, lighting=not planar,
                         cmap="coolwarm" if info.name in _DIVERGING else "viridis",
                         show_scalar_bar=j == 0, scalar_bar_args=_scalar_bar(info))
    text = plotter.add_text(titles[0], position="upper_left", font_size=10, color="black")
    actors = _extras(pv, plotter, extras[0], planar)
    start = [np.asarray(x.centre) for x in extras[0]]
    set_camera(plotter, planar, bounds)
    frames = []
    try:
        for surf, v, title, items in zip(surfs, values, titles, extras, strict=True):
            for actor, item, c0 in zip(actors, items, start, strict=True):
                actor.SetPosition(*(np.asarray(item.centre) - c0))
            for poly, s, vj in zip(polys, surf, v, strict=True):
                poly.points = s.points.reshape(-1, 3)
                poly.point_data[info.name] = vj.reshape(-1)
            _set_text(text, title)
            plotter.render()
            frames.append(plotter.screenshot(None, return_img=True))
    finally:
        plotter.close()
    return frames


def _set_text(actor, text: str) -> None:
    """Replace the text of a pyvista corner text (a vtkCornerAnnotation or a vtkTextActor)."""
    if hasattr(actor, "SetText") and actor.IsA("vtkCornerAnnotation"):
        actor.SetText(2, text)  # 2 = upper left
    else:
        actor.SetInput(text)
