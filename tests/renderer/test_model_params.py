"""Per-model parameters on llvmpipe: uniform values, material overrides, culling, flipped normals, subsets.

The test scene is two unit cubes side by side seen head on by a static
camera: ``left`` at x = -1 (tag ``red``) and ``right`` at x = +1 (tag
``blue``), nothing in between. The one 3D pass writes ``object_color``
(its own value blue) scaled by 1 on faces whose world normal points at the
camera and by 0.5 on the others, so each pixel tells which object, which
face and which side of it was drawn.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from codegen.diagnostics import PassgraphError
from nodegraph.compiler import compile_document
from nodegraph.document import Document, Link, Node

SIZE = (160, 120)
LEFT, RIGHT, GAP = (60, 50), (60, 110), (60, 80)     # (row, column) of each cube's centre and of the gap
FACING = "object_color * (normal.z > 0.0 ? 1.0 : 0.5)"


def graph(models: list[dict], pass_params: dict | None = None, code: str = FACING) -> Document:
    doc = Document("objects", settings={"size": list(SIZE), "glsl": "330"})
    nodes = {
        "scene": ("scene", {"models": models}),
        "cam": ("camera", {"mode": "static", "position": [0.0, 0.0, 6.0], "target": [0.0, 0.0, 0.0],
                           "fov_deg": 40.0}),
        "object_color": ("uniform", {"type": "vec3", "value": [0.0, 0.0, 1.0]}),
        "surface": ("pass3d", {"attributes": ["normal"], "materials": True,
                               "clear": {"color": [0.0, 0.0, 0.0, 1.0]}, **(pass_params or {})}),
        "out": ("output", {"code": f"color = vec4({code}, 1.0);"}),
        "color": ("texture", {"format": "rgba8"}),
        "screen": ("screen", {}),
    }
    for nid, (typ, params) in nodes.items():
        doc.add_node(Node(nid, typ, params))
    for a, b in [("scene.scene", "surface.scene"), ("cam.camera", "surface.camera"),
                 ("object_color.value", "surface.uniforms"), ("surface.outputs", "out.pass"),
                 ("out.target", "color.write"), ("color.read", "screen.image")]:
        doc.add_link(Link.parse(a, b))
    return doc


def cubes(left: dict | None = None, right: dict | None = None) -> list[dict]:
    return [{"source": "builtin:cube", "name": "left", "tags": ["red"], "translate": [-1.0, 0.0, 0.0], **(left or {})},
            {"source": "builtin:cube", "name": "right", "tags": ["blue"], "translate": [1.0, 0.0, 0.0],
             **(right or {})}]


def render(ctx, doc: Document) -> np.ndarray:
    from renderer.effect_renderer import EffectRenderer

    r = EffectRenderer(ctx, compile_document(doc).effect, size=SIZE)
    try:
        r.build()
        r.frame(0.0)
        return r.read()[..., :3].astype(int)
    finally:
        r.release()


def at(image: np.ndarray, where: tuple[int, int]) -> list[int]:
    return image[where].tolist()


@pytest.mark.gl
def test_a_models_uniform_value_colours_only_that_model(ctx):
    image = render(ctx, graph(cubes(left={"uniforms": {"object_color": [1.0, 0.0, 0.0]}})))
    assert at(image, LEFT) == [255, 0, 0]          # the model's own value
    assert at(image, RIGHT) == [0, 0, 255]         # the pass's value: the left cube's did not stay set
    assert at(image, GAP) == [0, 0, 0]
    red = (image[..., 0] > 200) & (image[..., 2] < 50)
    assert red[:, :80].sum() > 500 and red[:, 80:].sum() == 0


@pytest.mark.gl
def test_every_model_gets_its_own_value_in_every_frame(ctx):
    from renderer.effect_renderer import EffectRenderer

    doc = graph(cubes(left={"uniforms": {"object_color": [1.0, 0.0, 0.0]}},
                      right={"uniforms": {"object_color": [0.0, 1.0, 0.0]}}))
    r = EffectRenderer(ctx, compile_document(doc).effect, size=SIZE)
    try:
        r.build()
        for t in (0.0, 0.5):
            r.frame(t)
            image = r.read()[..., :3].astype(int)
            assert at(image, LEFT) == [255, 0, 0] and at(image, RIGHT) == [0, 255, 0]
    finally:
        r.release()


@pytest.mark.gl
def test_a_material_override_changes_that_models_material_only(ctx):
    doc = graph(cubes(left={"material": {"diffuse": [0.0, 1.0, 0.0], "emissive": [1.0, 0.0, 0.0]}}),
                code="get_diffuse() + get_emissive()")
    image = render(ctx, doc)
    assert at(image, LEFT) == [255, 255, 0]
    plain = round(0.8 * 255)                       # the built-in cube's own grey diffuse, no emission
    assert all(abs(c - plain) <= 1 for c in at(image, RIGHT))


@pytest.mark.gl
@pytest.mark.parametrize("selection, drawn", [
    ({"tags": ["red"]}, {"left"}),
    ({"names": ["right"]}, {"right"}),
    ({"names": ["right"], "tags": ["red"]}, {"left", "right"}),
])
def test_a_pass_draws_exactly_the_models_it_selects(ctx, selection, drawn):
    image = render(ctx, graph(cubes(), {"models": selection}))
    for name, where in (("left", LEFT), ("right", RIGHT)):
        assert (at(image, where) == [0, 0, 255]) == (name in drawn), name
    assert at(image, GAP) == [0, 0, 0]


@pytest.mark.gl
def test_flip_normals_turns_only_that_models_normals(ctx):
    image = render(ctx, graph(cubes(left={"flip_normals": True})))
    assert at(image, LEFT) == [0, 0, 128]          # its front face now points away from the camera
    assert at(image, RIGHT) == [0, 0, 255]


@pytest.mark.gl
def test_a_models_cull_replaces_the_passes_for_that_model(ctx):
    # front faces culled: the left cube shows the inside of its far face (normal away from the camera)
    image = render(ctx, graph(cubes(left={"cull": "front"})))
    assert at(image, LEFT) == [0, 0, 128] and at(image, RIGHT) == [0, 0, 255]
    # both culled: nothing of it; the pass culling front faces, a model with "back" keeps its front
    assert at(render(ctx, graph(cubes(left={"cull": "both"}))), LEFT) == [0, 0, 0]
    image = render(ctx, graph(cubes(right={"cull": "back"}), {"cull": "front"}))
    assert at(image, LEFT) == [0, 0, 128] and at(image, RIGHT) == [0, 0, 255]


def _problem(doc: Document) -> PassgraphError:
    with pytest.raises(PassgraphError) as info:
        compile_document(doc)
    return info.value


@pytest.mark.parametrize("right, expected", [
    ({"uniforms": {"object_colour": [1, 0, 0]}},
     "scene 'scene': models[1].uniforms.object_colour: no pass drawing model 1 declares a uniform 'object_colour' "
     "(the passes drawing scene 'scene' declare: object_color)"),
    ({"uniforms": {"object_color": 1.0}},
     "scene 'scene': models[1].uniforms.object_color does not fit uniform 'object_color' (vec3) of pass 'surface': "
     "a vec3 value must be a list of 3 numbers, got 1.0"),
    ({"uniforms": {"object_color": [1, 0]}},
     "scene 'scene': models[1].uniforms.object_color does not fit uniform 'object_color' (vec3) of pass 'surface': "
     "a vec3 value must have 3 numbers, got 2 in [1, 0]"),
])
def test_a_bad_model_uniform_names_the_scene_and_the_model(right, expected):
    error = _problem(graph(cubes(right=right)))
    assert expected in str(error)
    assert error.diagnostics[0].node == "scene"


def test_a_uniform_of_a_pass_that_does_not_draw_the_model_is_refused():
    error = _problem(graph(cubes(right={"uniforms": {"object_color": [1, 0, 0]}}), {"models": {"tags": ["red"]}}))
    assert "models[1].uniforms.object_color: no pass drawing model 1 declares" in str(error)


@pytest.mark.parametrize("selection, expected", [
    ({"tags": ["emissive"]}, "pass 'surface': models selects tag 'emissive', which no model of scene 'scene' has "
                             "(its models' tags: blue, red)"),
    ({"names": ["middle"]}, "pass 'surface': models selects name 'middle', which no model of scene 'scene' has "
                            "(its models' names: left, right)"),
])
def test_a_pass_selecting_an_unknown_tag_or_name_is_refused(selection, expected):
    error = _problem(graph(cubes(), {"models": selection}))
    assert expected in str(error)
    assert error.diagnostics[0].node == "surface"


@pytest.mark.parametrize("right, expected", [
    ({"cull": "sideways"}, "models[1].cull must be one of back, front, none, both or null, got 'sideways'"),
    ({"flip_normals": "yes"}, "models[1].flip_normals must be true or false, got 'yes'"),
    ({"tags": "red"}, "models[1].tags must be a list of non-empty strings, got 'red'"),
    ({"uniforms": {"object_color": "red"}}, "models[1].uniforms.object_color must be a number, a boolean or a list"),
    ({"material": {"colour": [1, 0, 0]}}, "models[1].material has unknown key 'colour' (expected ambient, diffuse"),
    ({"material": {"diffuse": [1, 0]}}, "models[1].material.diffuse must be [r, g, b], got [1, 0]"),
    ({"material": {"textures": {"glow": "a.png"}}}, "models[1].material.textures has unknown kind 'glow'"),
    ({"colour": [1, 0, 0]}, "models[1] has unknown key 'colour'"),
])
def test_a_malformed_model_entry_names_the_node_and_the_model(right, expected):
    error = _problem(graph(cubes(right=right)))
    assert expected in str(error)
    assert error.diagnostics[0].node == "scene"


def test_a_malformed_selection_names_the_pass():
    error = _problem(graph(cubes(), {"models": {"tag": ["red"]}}))
    assert "models has unknown key 'tag' (expected names, tags)" in str(error)
    assert error.diagnostics[0].node == "surface"


def test_the_plan_records_each_models_values_and_each_passes_subset(tmp_path):
    from nodegraph.plan import build_plan

    doc = graph(cubes(left={"uniforms": {"object_color": [1.0, 0.0, 0.0]}, "cull": "front", "flip_normals": True,
                            "material": {"diffuse": [0.0, 1.0, 0.0]}}), {"models": {"tags": ["red", "blue"]}})
    result = compile_document(doc)
    plan = json.loads(json.dumps(build_plan(result.effect, result.sources, directory=tmp_path).data))
    (scene,) = plan["scenes"].values()
    left, right = scene["models"]
    assert (left["name"], left["tags"], left["uniforms"], left["cull"], left["flip_normals"], left["material"]) == \
        ("left", ["red"], {"object_color": [1.0, 0.0, 0.0]}, "front", True, {"diffuse": [0.0, 1.0, 0.0]})
    assert (right["uniforms"], right["cull"], right["flip_normals"], right["material"]) == ({}, None, False, {})
    assert sorted(m["model"] for m in scene["meshes"]) == [0, 1]
    (p,) = plan["passes"]
    assert p["models"] == [0, 1]
    assert p["model_uniforms"] == [{"name": "object_color", "data": [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]}]
    assert p["model_cull"] == ["front", "back"]
    # the override and the flip are in the geometry the plan ships: the left cube's material is green
    by_model = sorted(scene["meshes"], key=lambda m: m["model"])
    materials = [scene["materials"][m["material"]]["diffuse"] for m in by_model]
    assert materials == [[0.0, 1.0, 0.0], [0.8, 0.8, 0.8]]


@pytest.mark.gl
def test_the_plan_driver_draws_per_model_values_culling_and_subsets_as_the_renderer_does(ctx, tmp_path):
    import runpy
    from pathlib import Path

    from nodegraph.cli import _write_outputs
    from nodegraph.plan import build_plan

    models = cubes(left={"uniforms": {"object_color": [1.0, 0.0, 0.0]}, "cull": "front"},
                   right={"flip_normals": True, "material": {"diffuse": [0.0, 1.0, 0.0]}})
    models.append({"source": "builtin:sphere", "name": "hidden", "translate": [0.0, 0.0, 0.0]})
    doc = graph(models, {"models": {"names": ["left", "right"]}}, code=f"{FACING} + 0.25 * get_diffuse()")
    result = compile_document(doc)
    _write_outputs(tmp_path, result.sources, build_plan(result.effect, result.sources, directory=tmp_path))
    driver_module = runpy.run_path(str(Path(__file__).resolve().parents[2] / "docs" / "plan_driver.py"))
    driver = driver_module["PlanDriver"](ctx, tmp_path, SIZE)
    driver.frame(0.0, 0)
    driven = driver.read()[..., :3].astype(int)
    reference = render(ctx, doc)
    assert np.abs(driven - reference).max() <= 1
    assert at(reference, GAP) == [0, 0, 0]                     # the sphere in the gap is not drawn
    assert at(reference, LEFT) == [178, 51, 51]                # half red (the far face inside), grey diffuse
    assert at(reference, RIGHT) == [0, 64, 128]                # flipped: half blue, plus the green diffuse
