"""The scene-file schema: every table, key, type and default (documented in docs/scenes.md).

A scene is a TOML file. Fixed tables (``[geometry]``, ``[material]``, ...) have fixed keys; the
named tables ``[joints.<name>]``, ``[functions.<name>]``, ``[loads.<name>]`` and ``[probes.<name>]``
hold one entry each. :data:`SCHEMA` lists, per table, the keys with a :class:`Field` each; the
validator in :mod:`icada.scenes.parse` walks it, so the documentation test can check that every key
is documented.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

from solver.elements import CURVE_ELEMENTS, ELEMENTS
from solver.forces import FORCE_MODELS as _SOLVER_FORCE_MODELS
from solver.forces import RULES

__all__ = [
    "ELEMENT_DIMS",
    "FORCE_ELEMENTS",
    "FORCE_MODELS",
    "FORCE_RULES",
    "RULE_MODELS",
    "JOINT_TYPES",
    "LOAD_TYPES",
    "METHODS",
    "NAMED_TABLES",
    "PART_TABLES",
    "PROBE_QUANTITIES",
    "SCHEMA",
    "Field",
    "scene_force_elements",
]


@dataclass(frozen=True)
class Field:
    """One scene key.

    Parameters
    ----------
    kind : str
        ``"number"`` (int or float), ``"positive"`` (> 0), ``"nonnegative"``, ``"int"``,
        ``"posint"``, ``"str"``, ``"bool"``, ``"vector"`` (2 or 3 numbers), ``"numbers"`` (list),
        ``"points"`` (list of vectors), ``"ints"`` (list of int), ``"function"`` (a number, the
        name of a ``[functions.<name>]`` table or an inline function table), ``"table"`` (a
        sub-table, validated by its own schema).
    required : bool
    default : object
        Value used when the key is absent (None: absent).
    choices : tuple of str
        Allowed values of a ``"str"`` key (empty: any).
    """

    kind: str
    required: bool = False
    default: object = None
    choices: tuple[str, ...] = ()


# Names users see are the solver registries' keys (solver.elements.ELEMENTS,
# solver.forces.FORCE_MODELS, solver.forces.RULES); nothing here spells a name of its own.

#: Element type -> spatial dimension: the curve elements and the plates (icada.scenes.plates;
#: cubiclinear meshes come from ``icada convert`` only).
ELEMENT_DIMS: dict[str, int] = {
    name: ELEMENTS[name].dim for name in (*CURVE_ELEMENTS, "plate", "fullplate")
}



def scene_force_elements(models: dict[str, type]) -> dict[str, tuple[str, ...]]:
    """Force model -> the scene element types it works with (its class's ``accepts``).

    Models that accept none of the curve elements (plates) are not scene models.
    """
    out = {}
    for name, cls in models.items():
        elements = tuple(e for e in ELEMENT_DIMS if not cls.accepts or e in cls.accepts)
        if elements:
            out[name] = elements
    return out


#: Scene force model -> element types (from ``solver.forces.FORCE_MODELS``).
FORCE_ELEMENTS: dict[str, tuple[str, ...]] = scene_force_elements(_SOLVER_FORCE_MODELS)
#: Scene force models: the keys of ``solver.forces.FORCE_MODELS`` that work on curve elements.
FORCE_MODELS = tuple(FORCE_ELEMENTS)
#: Gauss rules of the continuum models (``[force] rule``): the keys of ``solver.forces.RULES``.
FORCE_RULES = tuple(RULES)
#: Scene force models that take a ``rule`` (their class has a ``rule`` parameter).
RULE_MODELS = tuple(
    name
    for name in FORCE_MODELS
    if "rule" in inspect.signature(_SOLVER_FORCE_MODELS[name]).parameters
)

#: Scene integrator methods; ``"auto"`` (the default) is HHT with a step chosen by a pilot run
#: (icada.scenes.auto).
METHODS = (
    "auto",
    "hht",
    "genalpha",
    "adams",
    "abm",
    "RK45",
    "DOP853",
    "Radau",
    "BDF",
    "LSODA",
    "static",
)
#: Joints on mesh nodes, then the joints between markers (icada.scenes.system).
JOINT_TYPES = ("clamp", "pin", "prescribed", "rigid", "revolute", "prismatic", "fixed", "spherical",
               "edge")
LOAD_TYPES = ("force", "moment", "distributed", "pressure")
PROBE_QUANTITIES = (
    "position",
    "displacement",
    "velocity",
    "strain",
    "energy",
    "reaction",
    "pin_force",
    "relative_rotation",
    "body",
    "force",
    "contact",
    "driver",
    "tension",
    "tension_field",
    "slip",
    "strain_profile",
    "momentum",
    "joint_force",
    "gradients",
)
FUNCTION_TYPES = ("sine", "ramp", "constant", "smooth")
#: Tables whose sub-tables are user-named entries.
NAMED_TABLES = ("joints", "functions", "loads", "probes", "parts")
#: The tables of one flexible part: the top-level ones of the first part, the sub-tables of each
#: ``[parts.<name>]`` of the others (``joints``: its mesh joints, ``[parts.<name>.joints.*]``).
PART_TABLES = ("geometry", "element", "material", "section", "force", "joints")

_LOCATION = {
    "at": Field("str", choices=("start", "end")),
    "node": Field("int"),
    "element": Field("int"),
    "xi": Field("number"),
    "fraction": Field("number"),
    "point": Field("vector"),
    "part": Field("str"),
}

SCHEMA: dict[str, dict[str, Field]] = {
    "scene": {
        "name": Field("str"),
        "description": Field("str", default=""),
    },
    "geometry": {
        "type": Field("str", required=True,
                      choices=("straight", "polyline", "cad", "mesh", "rectangle")),
        "length": Field("positive"),
        "n_elements": Field("posint"),
        "origin": Field("vector"),
        "direction": Field("vector"),
        "connection": Field("str", default="c1", choices=("c1", "pin", "c0c1")),
        "axis": Field("vector"),
        "points": Field("points"),
        "n_per_segment": Field("posint", default=1),
        "corner": Field("str", default="rigid", choices=("rigid", "pin")),
        "file": Field("str"),
        "omit_joints": Field("strs"),  # type "mesh": joints of the file left out, by name
        "tolerance": Field("positive"),
        "kinks": Field("str", default="structural", choices=("structural", "pin", "error")),
        "junctions": Field("str", default="structural", choices=("structural", "pin", "error")),
        "relax_c2": Field("bool", default=False),
        "lengths": Field("numbers"),
        "divisions": Field("ints"),
    },
    "element": {
        "type": Field("str", required=True, choices=tuple(ELEMENT_DIMS)),
    },
    "material": {
        "E": Field("positive", required=True),
        "nu": Field("number", default=0.0),
        "rho": Field("positive", required=True),
        "mu": Field("positive"),
        "k": Field("positive"),
    },
    "section": {
        "width": Field("positive"),
        "height": Field("positive"),
        "A": Field("positive"),
        "I": Field("positive"),
        "Iy": Field("positive"),
        "thickness": Field("positive"),
    },
    "force": {
        "model": Field("str", required=True, choices=FORCE_MODELS),
        "rule": Field("str", default="full", choices=FORCE_RULES),
        # default: "centreline" when nu != 0 (icada.scenes.builder._force_options)
        "poisson_remedy": Field("str", choices=("none", "centreline")),
        "n_gauss": Field("posint"),
        "damping": Field("numbers"),
        # cable-eb: f = 1 (Kelvin–Voigt) or 1/(1 + 2ε) (viscoelastic, thesis Eq. 4.16–4.21)
        "damping_model": Field("str", choices=("kelvin-voigt", "viscoelastic")),
    },
    "gravity": {
        "g": Field("vector", required=True),
    },
    "initial": {
        "velocity": Field("vector"),
        "angular_velocity": Field("rate"),
        "prestretch": Field("nonnegative"),
    },
    "integrator": {
        "method": Field("str", default="auto", choices=METHODS),
        "step": Field("positive"),
        "alpha": Field("number"),
        "rho_inf": Field("number"),
        "rtol": Field("positive"),
        "atol": Field("positive"),
        "load_steps": Field("posint"),
        "newton_tol": Field("positive"),
        "max_iterations": Field("posint"),
        "newton": Field("str", choices=("full", "modified")),
        "tolerance": Field("number"),
        "max_step": Field("positive"),
    },
    "output": {
        "t_end": Field("positive"),
        "n_outputs": Field("posint"),
        "dt": Field("positive"),
        "times": Field("numbers"),
    },
    # named tables: one schema per entry
    "joints": {
        "type": Field("str", required=True, choices=JOINT_TYPES),
        "at": _LOCATION["at"],
        "node": _LOCATION["node"],
        "point": _LOCATION["point"],
        "kind": Field("str", default="r", choices=("r", "r_x", "r_y", "r_z")),
        "x": Field("function"),
        "y": Field("function"),
        "z": Field("function"),
        "support": Field("str", choices=("pinned", "simply", "clamped", "fixed")),
    },
    "parts": {
        "geometry": Field("table", required=True),
        "element": Field("table", required=True),
        "material": Field("table", required=True),
        "section": Field("table", required=True),
        "force": Field("table", required=True),
        "joints": Field("table", default={}),
    },
    "functions": {
        "type": Field("str", required=True, choices=FUNCTION_TYPES),
        "amplitude": Field("number"),
        "frequency": Field("number"),
        "phase": Field("number", default=0.0),
        "offset": Field("number", default=0.0),
        "times": Field("numbers"),
        "values": Field("numbers"),
        "value": Field("number"),
    },
    "loads": {
        "type": Field("str", required=True, choices=LOAD_TYPES),
        **_LOCATION,
        "value": Field("numbers", required=True),
        "elements": Field("ints"),
        "function": Field("function"),
        "point": Field("vector"),
    },
    "probes": {
        "quantity": Field("str", required=True, choices=PROBE_QUANTITIES),
        **_LOCATION,
        "component": Field("str", default="xx", choices=("xx", "yy", "zz", "xy", "xz", "yz")),
        "joint": Field("str"),
        "elements": Field("ints"),
        "xis": Field("numbers"),
        "body": Field("str"),
        "item": Field("str"),
        "coordinate": Field("str", choices=("x", "y", "theta", "vx", "vy", "omega")),
        "between": Field("strs"),
        "offset": Field("vector"),
    },
}

#: Keys each function type needs and allows (beyond ``type``).
FUNCTION_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "sine": (("amplitude", "frequency"), ("phase", "offset")),
    "ramp": (("times", "values"), ()),
    "constant": (("value",), ()),
    "smooth": (("times", "values"), ()),
}
