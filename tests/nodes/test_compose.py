"""Value-link composition: nested calls, temporaries, literals, uniforms and the conversion rules."""

from __future__ import annotations

import pytest

from codegen.diagnostics import CodegenError
from nodegraph.document import Document, Link, Node
from nodes.compose import GeneratedNames, ImplicitUniform, compose_output, graph_symbols
from nodes.errors import GraphCycleError, GraphFormatError, PinTypeError


def graph(nodes: dict, links: list[tuple[str, str]]) -> Document:
    doc = Document("t")
    for nid, (typ, params) in nodes.items():
        doc.add_node(Node(nid, typ, params))
    for a, b in links:
        doc.add_link(Link.parse(a, b))
    return doc


def fn(code, **extra):
    return ("function", {"code": code, **extra})


MIX = "vec3 mixc(vec3 a, vec3 b, float t) { return mix(a, b, t); }"
NOISE = "vec3 noise(vec2 p) { return vec3(fract(sin(dot(p, vec2(12.9898, 78.233))) * 43758.5453)); }"
GREY = "float grey(vec3 c) { return dot(c, vec3(0.299, 0.587, 0.114)); }"


def test_nested_calls_constants_and_uniforms_compose_into_one_write():
    doc = graph({
        "noise": fn(NOISE),
        "mixer": fn(MIX),
        "tint": ("uniform", {"type": "vec3", "name": "tint_color"}),
        "half": ("constant", {"type": "float", "value": 0.5}),
        "uv": ("varying", {"type": "vec2", "vertex": "vec2 tout_uv() { return texcoord; }"}),
        "out": ("output", {}),
    }, [
        ("uv.varying", "noise.p"),
        ("noise.result", "mixer.a"),
        ("tint.value", "mixer.b"),
        ("half.value", "mixer.t"),
        ("mixer.result", "out.value"),
    ])
    comp = compose_output(doc, "out", "color", "vec4")
    assert comp.code == "color = vec4(mixc(noise(uv), tint_color, 0.5), 1.0);"
    assert comp.functions == ["noise", "mixer"]          # callees before callers
    assert comp.uniforms == ["tint"]
    assert comp.varyings == ["uv"]
    assert comp.value_type == "vec4"


def test_a_value_used_twice_is_computed_once_into_a_temporary():
    doc = graph({
        "noise": fn(NOISE, defaults={"p": "texcoord"}),
        "mixer": fn(MIX, defaults={"t": 0.25}),
        "out": ("output", {}),
    }, [
        ("noise.result", "mixer.a"),
        ("noise.result", "mixer.b"),
        ("mixer.result", "out.value"),
    ])
    comp = compose_output(doc, "out", "color", "vec3")
    assert comp.code == ("vec3 out_noise = noise(texcoord);\n"
                         "color = mixc(out_noise, out_noise, 0.25);")
    assert comp.code.count("noise(texcoord)") == 1


def test_float_splats_to_a_vector_parameter():
    doc = graph({
        "grey": fn(GREY, defaults={"c": [1, 0, 0]}),
        "mixer": fn(MIX, defaults={"b": "vec3(0.0)", "t": 1}),
        "out": ("output", {}),
    }, [("grey.result", "mixer.a"), ("mixer.result", "out.value")])
    comp = compose_output(doc, "out", "color", "vec4")
    assert comp.code == "color = vec4(mixc(vec3(grey(vec3(1.0, 0.0, 0.0))), vec3(0.0), 1.0), 1.0);"


def test_a_mismatch_names_both_pins():
    doc = graph({
        "noise": fn(NOISE, defaults={"p": "texcoord"}),
        "blur_h": fn("vec4 blur(vec2 uv) { return vec4(uv, 0.0, 1.0); }"),
        "out": ("output", {}),
    }, [("noise.result", "blur_h.uv"), ("blur_h.result", "out.value")])
    with pytest.raises(PinTypeError) as info:
        compose_output(doc, "out", "color", "vec4")
    assert str(info.value) == "pin 'uv' of node 'blur_h' expects vec2, got vec3 from 'noise.result'"
    assert info.value.diagnostics[0].node == "blur_h"
    assert info.value.diagnostics[0].pin == "uv"


def test_vec4_does_not_narrow_to_the_output_type():
    doc = graph({"c": ("constant", {"type": "vec4", "value": [1, 1, 1, 1]}), "out": ("output", {})},
                [("c.value", "out.value")])
    with pytest.raises(PinTypeError, match=r"pin 'value' of node 'out' expects vec3, got vec4 from 'c.value'"):
        compose_output(doc, "out", "color", "vec3")


def test_camera_and_light_pins_become_implicit_uniforms():
    doc = graph({
        "cam": ("camera", {}),
        "sun": ("light", {"kind": "directional", "direction": [0, -1, 0]}),
        "f": fn("vec3 f(mat4 vp, vec3 l) { return (vp * vec4(l, 0.0)).xyz; }"),
        "out": ("output", {}),
    }, [("cam.view_projection", "f.vp"), ("sun.direction", "f.l"), ("f.result", "out.value")])
    comp = compose_output(doc, "out", "color", "vec4")
    assert comp.code == "color = vec4(f(cam_view_projection, sun_direction), 1.0);"
    assert comp.implicit_uniforms == [ImplicitUniform("cam_view_projection", "mat4", "cam", "view_projection"),
                                      ImplicitUniform("sun_direction", "vec3", "sun", "direction")]


def test_textures_feed_sampler_parameters_by_name():
    doc = graph({
        "img": ("texture", {"name": "scene_color"}),
        "f": fn("vec4 f(sampler2D src, vec2 uv) { return texture(src, uv); }", defaults={"uv": "texcoord"}),
        "out": ("output", {}),
    }, [("img.read", "f.src"), ("f.result", "out.value")])
    comp = compose_output(doc, "out", "color", "vec4")
    assert comp.code == "color = f(scene_color, texcoord);"
    assert comp.textures == ["img"]


def test_an_unlinked_parameter_without_default_is_an_error_naming_the_pin():
    doc = graph({"noise": fn(NOISE), "out": ("output", {})}, [("noise.result", "out.value")])
    with pytest.raises(GraphFormatError) as info:
        compose_output(doc, "out", "color", "vec3")
    assert str(info.value) == "pin 'p' of node 'noise' (vec2 parameter of noise()) is not linked and has no default"
    assert info.value.diagnostics[0].pin == "p"


def test_an_unlinked_value_pin_is_an_error():
    doc = graph({"out": ("output", {})}, [])
    with pytest.raises(GraphFormatError, match="pin 'value' of node 'out' is not linked"):
        compose_output(doc, "out", "color", "vec4")


def test_function_results_feeding_each_other_are_a_cycle():
    doc = graph({
        "a": fn("vec3 fa(vec3 x) { return x; }"),
        "b": fn("vec3 fb(vec3 x) { return x; }"),
        "out": ("output", {}),
    }, [("a.result", "b.x"), ("b.result", "a.x"), ("a.result", "out.value")])
    with pytest.raises(GraphCycleError) as info:
        compose_output(doc, "out", "color", "vec3")
    assert info.value.cycle == ["a", "b", "a"]


def test_a_vertex_stage_function_cannot_feed_a_fragment_output():
    doc = graph({"f": fn("vec3 f() { return vec3(1.0); }", stage="vertex"), "out": ("output", {})},
                [("f.result", "out.value")])
    with pytest.raises(CodegenError, match="its stage is 'vertex'"):
        compose_output(doc, "out", "color", "vec3")


# ---- made-up names -------------------------------------------------------------------------------


def test_an_implicit_uniform_keeps_its_first_choice_when_free_and_the_same_name_when_asked_again():
    names = GeneratedNames()
    assert names.implicit_uniform("cam", "view_projection") == "cam_view_projection"
    assert names.implicit_uniform("cam", "view_projection") == "cam_view_projection"


def test_an_implicit_uniform_never_takes_a_built_in_uniform_s_name():
    # a camera whose id is 'camera' linked by its 'position' pin
    assert GeneratedNames().implicit_uniform("camera", "position") == "camera_position_2"
    assert GeneratedNames().implicit_uniform("tex_offset", "hor") == "tex_offset_hor_2"


def test_two_implicit_uniforms_whose_first_choices_agree_get_two_names():
    # 'cam' + 'view_projection' and 'cam_view' + 'projection' both read cam_view_projection
    names = GeneratedNames()
    assert names.implicit_uniform("cam", "view_projection") == "cam_view_projection"
    assert names.implicit_uniform("cam_view", "projection") == "cam_view_projection_2"
    assert names.implicit_uniform("cam", "view_projection") == "cam_view_projection"


def test_made_up_names_avoid_the_graph_s_symbols_and_glsl_reserved_forms():
    names = GeneratedNames({"sun_direction", "sun_direction_2"})
    assert names.implicit_uniform("sun", "direction") == "sun_direction_3"
    assert names.implicit_uniform("gl", "position") == "u_gl_position"     # GLSL owns gl_*
    assert names.implicit_uniform("lamp_", "position") == "lamp_position"  # and names with '__'
    assert names.temporary("atomic", "uint") == "atomic_uint_2"            # a GLSL type
    assert names.temporary("gl", "f") == "t_gl_f"


def test_a_temporary_never_takes_an_implicit_uniform_s_name():
    names = GeneratedNames()
    assert names.implicit_uniform("out", "shade") == "out_shade"
    assert names.temporary("out", "shade") == "out_shade_2"


def test_graph_symbols_lists_what_nodes_declare_and_what_defaults_name():
    doc = graph({
        "tint": ("uniform", {"type": "vec3", "name": "tint_color"}),
        "uv": ("varying", {"type": "vec2", "vertex": "vec2 tout_uv() { return texcoord; }"}),
        "img": ("texture", {}),
        "noise": fn(NOISE, defaults={"p": "offset * 2.0"}),
        "out": ("output", {}),
    }, [])
    assert graph_symbols(doc) == {"tint_color", "uv", "vs_uv", "tout_uv", "tin_uv", "img", "noise", "offset"}


def test_a_temporary_does_not_hide_the_output_variable_it_would_be_named_after():
    doc = graph({"noise": fn(NOISE, defaults={"p": "texcoord"}), "mixer": fn(MIX, defaults={"t": 0.25}),
                 "out": ("output", {})},
                [("noise.result", "mixer.a"), ("noise.result", "mixer.b"), ("mixer.result", "out.value")])
    comp = compose_output(doc, "out", "out_noise", "vec3")
    assert comp.code == ("vec3 out_noise_2 = noise(texcoord);\n"
                         "out_noise = mixc(out_noise_2, out_noise_2, 0.25);")


def test_a_temporary_does_not_hide_a_uniform_or_a_function_the_expression_uses():
    doc = graph({
        "noise": fn(NOISE, defaults={"p": "texcoord"}),
        "mixer": fn(MIX),
        "k": ("uniform", {"type": "float", "name": "out_noise"}),
        "out": ("output", {}),
    }, [("noise.result", "mixer.a"), ("noise.result", "mixer.b"), ("k.value", "mixer.t"),
        ("mixer.result", "out.value")])
    comp = compose_output(doc, "out", "color", "vec3")
    assert comp.code == ("vec3 out_noise_2 = noise(texcoord);\n"
                         "color = mixc(out_noise_2, out_noise_2, out_noise);")
