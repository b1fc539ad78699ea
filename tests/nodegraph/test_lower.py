"""Lowering a scheduled document to the pass IR: origins, sizes, paths, sources and errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from codegen.diagnostics import CodegenError
from codegen.ir import Size, UniformSource
from nodegraph.document import Document, Link, Node
from nodegraph.expand import expand_macros
from nodegraph.fileformat import load
from nodegraph.lower import lower
from nodegraph.schedule import schedule
from nodes.errors import GraphFormatError, PinTypeError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def build(nodes: dict, links: list[tuple[str, str]], path: Path | None = None, **settings) -> Document:
    doc = Document("t", settings={"size": [640, 480], "glsl": "330", **settings})
    doc.path = path
    for nid, (typ, params) in nodes.items():
        doc.add_node(Node(nid, typ, params))
    for a, b in links:
        doc.add_link(Link.parse(a, b))
    return doc


def lowered(doc: Document):
    doc = expand_macros(doc)
    return lower(doc, schedule(doc))


def post(extra_nodes=None, extra_links=(), out_params=None, tex_params=None, **kw) -> Document:
    """A 2D pass writing texture 'result' (shown) through output 'out'."""
    nodes = {
        "post": ("pass2d", {}),
        "out": ("output", out_params if out_params is not None else {"code": "result = vec4(texcoord, 0.0, 1.0);"}),
        "result": ("texture", tex_params or {}),
        "screen": ("screen", {}),
        **(extra_nodes or {}),
    }
    links = [("post.outputs", "out.pass"), ("out.target", "result.write"), ("result.read", "screen.image"),
             *extra_links]
    return build(nodes, links, **kw)


@pytest.fixture(scope="module")
def shadow():
    return lowered(load(EXAMPLES / "shadow_mapping.json"))


def test_shadow_mapping_passes_come_in_schedule_order_with_node_origins(shadow):
    assert [p.name for p in shadow.passes] == ["shadow_pass", "surface"]
    pre, surface = shadow.passes
    assert (pre.origin, pre.semantics, pre.kind) == ("shadow_pass", "pre", "3d")
    assert pre.state.cull == "front"
    assert pre.depth.origin == "shadow_map" and pre.depth.format == "depth32f"
    assert pre.depth.size == Size(1024, 1024)
    assert pre.outputs == ()
    assert surface.lights == 1 and surface.materials is True
    assert surface.attributes == ("position", "normal", "texcoord")
    assert [(i.texture.name, i.origin, i.stage) for i in surface.inputs] == [("shadow_map", "shadow_map", "fragment")]
    assert [(f.name, f.origin) for f in surface.functions] == [("shadow", "shadow_fn"), ("shading", "shading_fn")]
    assert [(v.name, v.origin) for v in surface.varyings] == [("lposition", "lposition")]
    (out,) = surface.outputs
    assert (out.origin, out.texture.name, out.texture.semantic) == ("color_out", "color_buffer", "surface")
    assert out.code == "color_buffer = vec4(shading(), 1.0);"
    assert out.texture.size == Size()


def test_uniform_linked_from_a_camera_pin_takes_its_source(shadow):
    (u,) = shadow.passes[1].uniforms
    assert (u.name, u.type, u.stage, u.origin) == ("light_vp_matrix", "mat4", "vertex", "light_vp_matrix")
    assert u.source == UniformSource("light_cam", "view_projection")


def test_cameras_lights_and_scenes_fill_the_effect_tables(shadow):
    cam = shadow.cameras["light_cam"]
    assert (cam.mode, cam.light, cam.near, cam.far) == ("light", "light", 1.0, 31.0)
    assert cam.fov_deg == 60.0                       # twice the spot's 30 degree cutoff
    assert cam.position == (10.0, 10.0, 10.0)
    viewer = shadow.cameras["viewer"]
    assert (viewer.position, viewer.fov_deg, viewer.near, viewer.far) == ((0.0, 1.5, 5.0), 60.0, 0.01, 100.0)
    light = shadow.lights["light"]
    assert (light.kind, light.cutoff_deg) == ("spot", 30.0)
    assert light.direction == pytest.approx((-3 ** -0.5,) * 3)
    assert shadow.scenes["scene"].lights == ("light",)
    assert shadow.scenes["scene"].models[0].source == "builtin:default"
    assert shadow.passes[0].camera is cam and shadow.passes[1].camera is viewer
    assert shadow.screen == "color_buffer"
    assert shadow.lifetimes == {"shadow_map": (0, 1), "color_buffer": (1, 1)}
    assert sorted(shadow.textures) == ["color_buffer", "shadow_map"]
    assert (shadow.name, shadow.size, shadow.glsl) == ("Shadow mapping", (800, 600), "330")


@pytest.mark.parametrize("size, expected", [
    ("viewport", Size()),
    ([320, 200], Size(320, 200)),
    ({"scale": 0.5}, Size(scale=0.5)),
])
def test_texture_sizes_lower_to_ir_sizes(size, expected):
    effect = lowered(post(tex_params={"size": size}))
    assert effect.textures["result"].size == expected


def test_name_params_are_the_glsl_identifiers():
    effect = lowered(post(tex_params={"name": "final_color"},
                          out_params={"code": "final_color = vec4(1.0);"}))
    assert effect.screen == "final_color"
    assert effect.passes[0].outputs[0].texture.name == "final_color"
    assert effect.passes[0].outputs[0].texture.origin == "result"


def test_a_2d_pass_has_no_culling_or_depth_and_clears_only_colour():
    state = lowered(post()).passes[0].state
    assert (state.cull, state.depth_test, state.depth_write, state.stencil) == ("none", False, False, None)
    assert state.clear.depth is None and state.clear.color == (0.0, 0.0, 0.0, 1.0)


def image_graph(tmp_path: Path, image_path: str, **settings) -> Document:
    return post({"pic": ("image", {"path": image_path})}, [("pic.read", "post.textures")],
                out_params={"code": "result = texture(pic, texcoord);"}, path=tmp_path / "g.json", **settings)


def test_image_paths_resolve_relative_to_the_graph_file(tmp_path):
    (tmp_path / "img").mkdir()
    effect = lowered(image_graph(tmp_path, "img/wood.png"))
    pic = effect.textures["pic"]
    assert pic.image == str((tmp_path / "img" / "wood.png").resolve())
    assert Path(pic.image).is_absolute()
    assert effect.passes[0].inputs[0].texture.image == pic.image


def test_paths_leaving_the_graph_folder_are_refused(tmp_path):
    with pytest.raises(GraphFormatError) as info:
        lowered(image_graph(tmp_path, "../secret.png"))
    assert "image path '../secret.png' of node 'pic' leaves the graph's folder" in str(info.value)
    assert info.value.diagnostics[0].node == "pic"
    assert info.value.diagnostics[0].node_type == "image"


def test_paths_outside_are_allowed_when_the_settings_say_so(tmp_path):
    effect = lowered(image_graph(tmp_path, "../shared.png", allow_outside_paths=True))
    assert effect.textures["pic"].image == str((tmp_path.parent / "shared.png").resolve())


def test_model_paths_resolve_and_builtins_stay(tmp_path):
    doc = build({
        "scene": ("scene", {"models": [{"source": "models/bunny.obj", "scale": 2}, {"source": "builtin:plane"}]}),
        "cam": ("camera", {}),
        "p": ("pass3d", {}),
        "out": ("output", {"code": "c = vec4(1.0);"}),
        "c": ("texture", {}),
        "screen": ("screen", {}),
    }, [("scene.scene", "p.scene"), ("cam.camera", "p.camera"), ("p.outputs", "out.pass"),
        ("out.target", "c.write"), ("c.read", "screen.image")], path=tmp_path / "g.json")
    models = lowered(doc).scenes["scene"].models
    assert models[0].source == str((tmp_path / "models" / "bunny.obj").resolve())
    assert models[0].scale == (2.0, 2.0, 2.0)
    assert models[1].source == "builtin:plane"


def test_camera_pins_into_a_function_make_an_implicit_uniform_of_the_pass():
    doc = post({
        "cam": ("camera", {"position": [1, 2, 3]}),
        "f": ("function", {"code": "vec3 f(vec3 eye) { return normalize(eye); }"}),
    }, [("cam.position", "f.eye"), ("f.result", "out.value")], out_params={})
    p = lowered(doc).passes[0]
    (u,) = p.uniforms
    assert (u.name, u.type, u.stage, u.origin) == ("cam_position", "vec3", "fragment", "cam")
    assert u.source == UniformSource("cam", "position")
    assert p.outputs[0].code == "result = vec4(f(cam_position), 1.0);"
    assert [f.origin for f in p.functions] == ["f"]


def test_a_vertex_uniform_used_by_a_fragment_output_is_shared_by_both_stages():
    doc = post({
        "k": ("uniform", {"type": "float", "stage": "vertex", "value": 0.5}),
        "f": ("function", {"code": "vec4 f(float k) { return vec4(k); }"}),
    }, [("k.value", "post.uniforms"), ("k.value", "f.k"), ("f.result", "out.value")], out_params={})
    (u,) = lowered(doc).passes[0].uniforms
    assert (u.stage, u.value) == ("both", (0.5,))


def test_a_uniform_source_of_another_type_is_refused_naming_both_pins():
    doc = post({"cam": ("camera", {}), "u": ("uniform", {"type": "mat3"})},
               [("cam.view", "u.value"), ("u.value", "post.uniforms")])
    with pytest.raises(PinTypeError, match=r"pin 'value' of node 'u' expects mat3, got mat4 from 'cam.view'"):
        lowered(doc)


def test_an_output_needs_code_or_a_value_but_not_both():
    with pytest.raises(GraphFormatError, match="output 'out' has no code and no value linked"):
        lowered(post(out_params={}))
    both = post({"c": ("constant", {"type": "vec4", "value": [1, 1, 1, 1]})}, [("c.value", "out.value")])
    with pytest.raises(GraphFormatError, match="output 'out' has both code and a linked value"):
        lowered(both)


def test_output_code_must_write_its_target():
    with pytest.raises(CodegenError, match="never writes 'result'"):
        lowered(post(out_params={"code": "other = vec4(1.0);"}))


def test_a_sampler_used_only_by_vertex_code_is_a_vertex_input():
    doc = post({
        "height": ("texture", {"format": "r32f", "size": [64, 64], "keep": True}),
        "hp": ("pass2d", {}), "ho": ("output", {"code": "height = 1.0;"}),
        "lift": ("function", {"code": "float lift() { return texture(height, vec2(0.5)).r; }", "stage": "vertex"}),
    }, [("hp.outputs", "ho.pass"), ("ho.target", "height.write"), ("height.read", "post.textures"),
        ("lift.result", "post.functions")])
    effect = lowered(doc)
    post_pass = [p for p in effect.passes if p.name == "post"][0]
    assert [(i.texture.name, i.stage) for i in post_pass.inputs] == [("height", "vertex")]


def test_two_textures_with_one_glsl_name_are_refused():
    doc = post({"other": ("texture", {"name": "result"}), "o2": ("output", {"code": "result = vec4(0.0);"})},
               [("post.outputs", "o2.pass"), ("o2.target", "other.write")])
    with pytest.raises(CodegenError, match="textures 'result' and 'other' both have the GLSL name 'result'"):
        lowered(doc)


def test_a_3d_pass_without_camera_is_refused_naming_the_pin():
    doc = build({"scene": ("scene", {}), "p": ("pass3d", {}), "out": ("output", {"code": "c = vec4(1.0);"}),
                 "c": ("texture", {}), "screen": ("screen", {})},
                [("scene.scene", "p.scene"), ("p.outputs", "out.pass"), ("out.target", "c.write"),
                 ("c.read", "screen.image")])
    with pytest.raises(GraphFormatError) as info:
        lowered(doc)
    assert str(info.value) == "pin 'camera' of node 'p' must be linked"
    assert info.value.diagnostics[0].pin == "camera"


def test_blur_macro_lowers_to_two_2d_passes_reading_each_other():
    effect = lowered(load(EXAMPLES / "blur.json"))
    assert [p.name for p in effect.passes] == ["surface", "blur_h", "blur_v"]
    h, v = effect.passes[1:]
    assert [i.texture.name for i in h.inputs] == ["scene_color"]
    assert [i.texture.name for i in v.inputs] == ["blur_tmp"]
    assert h.outputs[0].code == "blur_tmp = blur_blur_h(scene_color, texcoord);"
    assert v.outputs[0].code == "blur = blur_blur_v(blur_tmp, texcoord);"
    assert effect.screen == "blur"
    assert [f.origin for f in h.functions] == ["blur_h_fn"]


def test_the_allow_outside_paths_setting_works_from_a_saved_file(tmp_path):
    from nodegraph.fileformat import save

    doc = image_graph(tmp_path, "../shared.png", allow_outside_paths=True)
    save(doc, tmp_path / "g.json")
    effect = lowered(load(tmp_path / "g.json"))
    assert effect.textures["pic"].image == str((tmp_path.parent / "shared.png").resolve())
