"""One spelling of element types, force models and rules: the solver registries' keys.

Every list of choices a user sees (scene schema, ``icada convert --element``, ``icada bench``
force-model lines) is compared with the registries it must be derived from, the samples use the
registry spelling, and the other spellings are refused with the registry's list.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest
import tomllib

from icada.bench.ladders import FORCE_LINES
from icada.conversion import ELEMENT_CHOICES
from icada.errors import SceneError
from icada.scenes import load_scene, parse_scene
from icada.scenes.schema import (
    ELEMENT_DIMS,
    FORCE_ELEMENTS,
    FORCE_RULES,
    RULE_MODELS,
    SCHEMA,
    scene_force_elements,
)
from solver.elements import CURVE_ELEMENTS, ELEMENTS
from solver.forces import FORCE_MODELS, RULES

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "samples" / "verification" / "cantilever_small.toml"
#: Registry models that run on a scene element.
#: Scene elements, written out here: the curve elements and the plates (icada.scenes.plates).
SCENE_ELEMENTS = (*CURVE_ELEMENTS, "plate", "fullplate")
SCENE_MODELS = tuple(
    name
    for name, cls in FORCE_MODELS.items()
    if not cls.accepts or set(cls.accepts) & set(SCENE_ELEMENTS)
)


def test_scene_choices_are_the_registry_keys():
    assert SCHEMA["force"]["model"].choices == SCENE_MODELS
    assert {"cable-eb", "simplified-eb", "continuum", "elastic-line", "neo-hookean"} <= set(
        SCENE_MODELS
    )
    assert SCHEMA["force"]["rule"].choices == tuple(RULES) == FORCE_RULES
    assert SCHEMA["element"]["type"].choices == tuple(ELEMENT_DIMS) == SCENE_ELEMENTS
    # written out here, independently of how the registries are built
    assert set(CURVE_ELEMENTS) == {"cable2d", "beam2d", "cable3d", "beam3d"}
    assert {n: ELEMENTS[n].dim for n in SCENE_ELEMENTS} == ELEMENT_DIMS
    assert {"plate-kl", "simplified-plate", "plate-director"} <= set(SCENE_MODELS)
    assert set(RULE_MODELS) == {"continuum", "neo-hookean"}


def test_force_elements_follow_what_each_solver_model_accepts():
    for name, elements in FORCE_ELEMENTS.items():
        assert elements, name
        accepts = FORCE_MODELS[name].accepts
        assert all(e in accepts for e in elements), name
    assert FORCE_ELEMENTS["cable-eb"] == ("cable2d", "cable3d")
    assert FORCE_ELEMENTS["continuum"] == ("beam2d", "beam3d")


def test_a_model_of_no_scene_element_is_not_a_scene_model():
    class MeshOnly:  # cubiclinear meshes come from icada convert only
        accepts = ("cubiclinear",)

    class AnyElement:
        accepts = ()

    out = scene_force_elements({**FORCE_MODELS, "mesh-only": MeshOnly, "any": AnyElement})
    assert "mesh-only" not in out and out["any"] == tuple(ELEMENT_DIMS)
    assert {k: v for k, v in out.items() if k != "any"} == FORCE_ELEMENTS


def test_convert_element_choices_are_the_element_registry():
    from icada.commands import convert

    assert ELEMENT_CHOICES == ("auto", *ELEMENTS)
    # the CLI's own list (icada/commands/convert.py) names the same elements
    assert set(convert._ELEMENTS) == set(ELEMENT_CHOICES)


def test_every_force_model_and_rule_has_one_bench_line_that_parses():
    doc = tomllib.loads(SMALL.read_text())
    models = {dict(over)["force.model"] for over in FORCE_LINES.values()}
    # the force-model axis of a line scene: every model with a planar curve element
    line_models = {m for m in SCENE_MODELS
                   if any(ELEMENT_DIMS.get(e) == 2 for e in FORCE_ELEMENTS[m])}
    assert models == line_models and {"plate-kl", "plate-director"}.isdisjoint(models)
    assert len(FORCE_LINES) == len(line_models) + len(RULE_MODELS) * (len(RULES) - 1)
    for label, over in FORCE_LINES.items():
        keys = dict(over)
        assert label.split(" ")[0] == keys["force.model"]
        scene = load_scene(SMALL, {**keys, "section.height": 0.01})
        assert scene.force["model"] == keys["force.model"] and scene.force.get("rule") == keys.get(
            "force.rule", "full" if keys["force.model"] in RULE_MODELS else None
        )
    assert doc["force"]["model"] == "cable-eb"


@pytest.mark.parametrize(
    "old", ["cable_eb", "CableEB", "simplified_eb", "continuum_full", "elastic_line", "neo_hookean"]
)
def test_other_spellings_are_refused_with_the_registry_list(old):
    with pytest.raises(SceneError) as err:
        load_scene(SMALL, {"force.model": old})
    msg = str(err.value)
    assert msg.startswith(f"{SMALL}: [force] model = '{old}' is not one of ")
    assert ", ".join(SCENE_MODELS) in msg and "\n" not in msg


def test_every_scene_file_uses_the_registry_spelling():
    files = sorted((ROOT / "samples").rglob("*.toml")) + sorted((ROOT / "docs").rglob("*.toml"))
    checked = 0
    for path in files:
        doc = tomllib.loads(path.read_text())
        scene = parse_scene(doc, path)
        if scene.bodies_only:  # rigid bodies only (the rigid-link vehicle): no force model
            assert "model" not in scene.force, path
            continue
        assert scene.force["model"] in FORCE_MODELS, path
        checked += 1
    assert checked >= 10


def test_solver_model_error_lists_the_registry():
    from solver.elements import Cable2D, Section
    from solver.errors import SolverError
    from solver.forces import Material
    from solver.mesh import Mesh
    from solver.model import AncfModel

    assert "force_model" in inspect.signature(AncfModel).parameters
    mesh = Mesh.straight(Cable2D(Section.rectangle(0.01, 0.01)), 1.0, 2)
    with pytest.raises(SolverError, match="cable-eb"):
        AncfModel(mesh, "cable_eb", Material(E=1e9, rho=1e3))
