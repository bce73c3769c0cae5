"""Seeing results: PyVista pictures, matplotlib plots, animations and ParaView export.

PyVista and matplotlib are imported only inside the functions that draw, so ``import icada.viz``
stays light. Pictures render off-screen without a display or environment variables.

>>> from icada.viz import FIELDS, available_fields
>>> from solver.elements import Cable2D
>>> available_fields(Cable2D())[:2]
('exx', 'kappa')
>>> FIELDS["exx"].title
'strain ε_xx [-]'
"""

from __future__ import annotations

from icada.viz._fields import FIELDS, FieldInfo, available_fields, field_values, local_strain
from icada.viz.animate import animate_run, write_frames
from icada.viz.data import Run, load_run, mesh_from_group, write_mesh_group
from icada.viz.export import export_run
from icada.viz.plots import along_figure, along_values, probe_figure, save_figure
from icada.viz.render import Body, Pulley, render_configurations, render_mesh

__all__ = [
    "FIELDS",
    "Body",
    "FieldInfo",
    "Pulley",
    "Run",
    "along_figure",
    "along_values",
    "animate_run",
    "available_fields",
    "export_run",
    "field_values",
    "load_run",
    "local_strain",
    "mesh_from_group",
    "probe_figure",
    "render_configurations",
    "render_mesh",
    "save_figure",
    "write_frames",
    "write_mesh_group",
]
